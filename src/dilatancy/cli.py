"""Command line: ``dilatancy plane-shear``, ``annular-shear``, ``sweep``, ``fit``,
``figures`` and ``dem``.

Every failure the user can cause (bad or missing option, value out of range, a solve
that does not converge) prints one line ``dilatancy: error: ...`` and exits non-zero,
without a traceback.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from dilatancy import presets
from dilatancy.errors import DilatancyError, ParameterError
from dilatancy.io import check_output_directory, check_output_file
from dilatancy.models import MODEL_OPTIONS
from dilatancy.options import (
    ANNULAR_SHEAR_OPTIONS,
    FLOWS,
    OUTPUT_OPTIONS,
    PLANE_SHEAR_OPTIONS,
    case_from_options,
    cli_message,
    field_name,
    option_name,
    read_case_file,
)
from dilatancy.progress import ProgressBar
from dilatancy.rheology.closures import NottJackson1992
from dilatancy.solution import PROFILE_FORMATS
from dilatancy.start_up_options import REQUIRED as START_UP_REQUIRED
from dilatancy.start_up_options import START_UP_OPTIONS

__all__ = ["build_parser", "main"]

EXIT_USAGE = 2
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are a single line (no usage block)."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> object:
        # Python 3.11's argparse takes "--" (the end of options) as the value of an
        # option that needs one and hands it an empty list; refuse it as a missing value.
        if action.nargs is None and action.option_strings and arg_strings in ([], ["--"]):
            self.error(f"argument {'/'.join(action.option_strings)}: expected one argument")
        return super()._get_values(action, arg_strings)


class _UsageError(Exception):
    pass


def _add_options(
    parser: argparse.ArgumentParser,
    options: dict[str, tuple[type, str]],
    values_as_text: bool = False,
    required: Sequence[str] = (),
) -> None:
    """One ``--name`` per option; ``values_as_text`` keeps numbers as text (sweep ranges);
    the help of the ``required`` ones says so."""
    for name, (kind, text) in options.items():
        if name in required:
            text = f"{text} (required, here or in --case)"
        if kind is bool:
            parser.add_argument(
                f"--{name}", action="store_const", const=True, default=None, help=text
            )
        elif kind is str:
            metavar = {"model": "NAME", "oscillate": "A,T", "initial-phi": "X|FILE"}.get(
                name, "FILE"
            )
            parser.add_argument(f"--{name}", default=None, metavar=metavar, help=text)
        elif values_as_text:
            parser.add_argument(
                f"--{name}",
                default=None,
                metavar="X|A:B:N|A,B,..",
                help=f"{text}; A:B:N is N values from A to B (at most 10^6 cases in all)",
            )
        else:
            parser.add_argument(f"--{name}", type=kind, default=None, metavar="X", help=text)


def _merged_help(
    plane: dict[str, tuple[type, str]], annular: dict[str, tuple[type, str]]
) -> dict[str, tuple[type, str]]:
    """Every option of both flows; where the two mean different things, the help says both."""
    out = {}
    for name in {**plane, **annular}:
        texts = {
            flow: spec[name][1]
            for flow, spec in (("plane", plane), ("annular", annular))
            if name in spec
        }
        kind = (plane.get(name) or annular[name])[0]
        if len(set(texts.values())) == 1:
            text = next(iter(texts.values()))
            if len(texts) == 1:
                text = f"{text} ({next(iter(texts))} shear only)"
        else:
            text = f"plane shear: {texts['plane']}; annular shear: {texts['annular']}"
        out[name] = (kind, text)
    return out


#: Every option of every flow (sweep and fit take the flow as --flow).
ALL_FLOW_OPTIONS = _merged_help(PLANE_SHEAR_OPTIONS, ANNULAR_SHEAR_OPTIONS)


def _add_flow_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--flow",
        choices=list(FLOWS),
        default="plane-shear",
        help="the flow (default plane-shear); it takes the options of its own command, and "
        "needs those that command requires",
    )


def _add_input_options(
    parser: argparse.ArgumentParser, kind: type, help_texts: dict[str, str]
) -> None:
    """One ``--name`` per field of the dataclass ``kind`` that has a help text: flags for
    booleans, comma-separated lists for tuples, numbers otherwise."""
    from dataclasses import fields

    for f in fields(kind):
        if f.name not in help_texts:
            continue
        name, text = "--" + f.name.replace("_", "-"), help_texts[f.name]
        if f.type in ("bool", bool):
            parser.add_argument(name, action="store_const", const=True, default=None, help=text)
        elif str(f.type).startswith("tuple"):
            parser.add_argument(name, default=None, metavar="A,B,..", help=text)
        else:
            number = int if f.type in ("int", int) else float
            parser.add_argument(name, type=number, default=None, metavar="X", help=text)


def _input_overrides(
    args: argparse.Namespace, kind: type, help_texts: dict[str, str]
) -> dict[str, Any]:
    """The fields of ``kind`` given on the command line (lists parsed)."""
    from dataclasses import fields

    overrides: dict[str, Any] = {}
    for f in fields(kind):
        value = getattr(args, f.name, None) if f.name in help_texts else None
        if value is None:
            continue
        if str(f.type).startswith("tuple"):
            value = _number_list(f.name.replace("_", "-"), value)
        overrides[f.name] = value
    return overrides


def _number_list(option: str, text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(
            f"--{option} must be numbers separated by commas, got {text!r}"
        ) from None
    if not values:
        raise ParameterError(f"--{option} needs at least one value")
    return values


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    """``--np``, ``--resume`` and ``--export`` of the DEM flow commands."""
    parser.add_argument("--np", type=int, default=1, metavar="N", help="MPI ranks (default 1)")
    parser.add_argument("--resume", action="store_true", help="continue a killed run in --output")
    parser.add_argument(
        "--export",
        type=Path,
        default=None,
        metavar="DIR",
        help="write the LAMMPS deck and a SLURM job script instead of running",
    )


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dilatancy")
    except PackageNotFoundError:  # a source tree on the path, not installed
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dilatancy`` command."""
    from dilatancy.dem.annular import ANNULAR_OPTION_HELP, DemAnnularShear
    from dilatancy.dem.calibration import CALIBRATION_HELP, DemCalibration
    from dilatancy.dem.config import OPTION_HELP, DemPlaneShear

    parser = _OneLineParser(
        prog="dilatancy",
        description="Non-local critical-state model with dilatancy (Dsouza & Nott 2020).",
    )
    parser.add_argument(
        "--version", action="version", version=f"dilatancy {_version()}", help="print the version"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)

    flow_help = {
        "plane-shear": "steady plane Couette flow, with or without gravity",
        "annular-shear": "steady annular (cylindrical Couette) shear, the inner wall moving",
    }
    for flow, spec in FLOWS.items():
        fp = sub.add_parser(flow, help=flow_help[flow])
        _add_options(fp, spec.options, required=spec.required)
        _add_options(fp, MODEL_OPTIONS)
        _add_options(fp, OUTPUT_OPTIONS)
        fp.add_argument(
            "--case",
            type=Path,
            metavar="FILE.toml",
            help="read options from TOML (keys as the options: friction-ratio or friction_ratio)",
        )
        fp.add_argument(
            "--output",
            type=Path,
            required=True,
            metavar="FILE",
            help=f"profile file: .csv (columns {spec.coordinate},u,phi,...) or .nc (NetCDF), "
            "any case (required)",
        )

    su = sub.add_parser(
        "start-up", help="unsteady plane shear from rest: dilation and relaxation to steady"
    )
    _add_options(su, START_UP_OPTIONS, required=START_UP_REQUIRED)
    su.add_argument(
        "--case", type=Path, metavar="FILE.toml", help="read options from TOML (keys as options)"
    )
    su.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE.nc",
        help="NetCDF with dimensions t (strain) and y (required)",
    )
    su.add_argument("--figure", type=Path, metavar="FILE.png", help="also draw the profiles")

    sw = sub.add_parser("sweep", help="a flow over a grid of parameters, summarised")
    _add_flow_option(sw)
    _add_options(sw, ALL_FLOW_OPTIONS, values_as_text=True)
    _add_options(sw, MODEL_OPTIONS, values_as_text=True)
    sw.add_argument("--case", type=Path, metavar="FILE.toml", help="fixed options from TOML")
    sw.add_argument(
        "--workers", type=int, default=None, metavar="N", help="processes (default: all cores)"
    )
    sw.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help="summary: .nc (parameters as dimensions) or .csv (a row per case) (required)",
    )

    ft = sub.add_parser("fit", help="fit a flow's parameters to a measured profile")
    ft.add_argument(
        "profile",
        type=Path,
        metavar="PROFILE.csv",
        help="columns y,u [,phi,u_err,phi_err] (annular shear: r instead of y)",
    )
    _add_flow_option(ft)
    _add_options(ft, ALL_FLOW_OPTIONS)
    _add_options(ft, MODEL_OPTIONS)
    ft.add_argument("--case", type=Path, metavar="FILE.toml", help="options from TOML")
    ft.add_argument(
        "--free",
        required=True,
        metavar="A,B,..",
        help="options to fit, e.g. slip,friction-ratio[,wall-phi,mid-velocity] (required; "
        "friction_ratio spelling accepted)",
    )
    ft.add_argument(
        "--bin-width",
        type=float,
        default=None,
        metavar="W",
        help="compare with the model averaged over bins of width W (d_p) centred "
        "on the data's y, as DEM profiles are (default: point values)",
    )
    ft.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FIT.json",
        help="fit report: values, errors, correlation, chi2 (JSON; required)",
    )
    ft.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="FIT.png",
        help="plot of data and fit (default: the output name with .png)",
    )

    cp = sub.add_parser(
        "compare", help="fit several models to one profile: chi2, AIC, BIC, table and figure"
    )
    cp.add_argument(
        "profile",
        type=Path,
        metavar="PROFILE.csv",
        help="columns y,u [,phi,u_err,phi_err] (annular shear: r instead of y)",
    )
    _add_flow_option(cp)
    _add_options(cp, ALL_FLOW_OPTIONS)
    _add_options(cp, {k: v for k, v in MODEL_OPTIONS.items() if k != "model"})
    cp.add_argument(
        "--models",
        default="dsouza-nott,constant-phi,ngf,bouzid,local",
        metavar="A,B,..",
        help="models to fit (default: all: dsouza-nott,constant-phi,ngf,bouzid,local)",
    )
    cp.add_argument(
        "--free",
        action="append",
        default=[],
        metavar="MODEL:A,B",
        help="a model's free parameters instead of its default set (repeatable)",
    )
    cp.add_argument(
        "--bin-width",
        type=float,
        default=None,
        metavar="W",
        help="compare with the models averaged over bins of width W (d_p), as DEM profiles are",
    )
    cp.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="where comparison.csv, .json, .md and .png go (required)",
    )

    dem = sub.add_parser("dem", help="DEM simulations with LAMMPS (pip install 'dilatancy[dem]')")
    dem_sub = dem.add_subparsers(dest="dem_command", required=True, parser_class=_OneLineParser)
    dps = dem_sub.add_parser("plane-shear", help="DEM plane shear: run, resume or export")
    dps.add_argument(
        "--preset",
        choices=["smoke", "quick", "paper"],
        required=True,
        help="smoke: seconds, tests the pipeline; quick: 10 x 10 x 40, minutes; "
        "paper: 60 x 40 x 40, for a cluster (required)",
    )
    _add_input_options(dps, DemPlaneShear, OPTION_HELP)
    dps.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="run directory (profiles: DIR/profile.csv, .nc, summary.json)",
    )
    _add_run_options(dps)
    das = dem_sub.add_parser(
        "annular-shear",
        help="DEM annular (cylindrical Couette) shear, 2-D discs or 3-D spheres: run, "
        "resume or export",
    )
    das.add_argument(
        "--preset",
        choices=["smoke", "quick", "paper"],
        required=True,
        help="smoke: seconds, tests the pipeline; quick: 2-D, R_i = 15, R_o = 40, under 1 h; "
        "paper: R_i = 20, R_o = 60, I = 1e-3, for a cluster (required)",
    )
    _add_input_options(das, DemAnnularShear, ANNULAR_OPTION_HELP)
    das.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="run directory (profiles: DIR/profile.csv with r,u,phi,..., .nc, summary.json)",
    )
    _add_run_options(das)
    dca = dem_sub.add_parser(
        "calibrate",
        help="homogeneous shear at controlled pressure: measure phi(p, I), mu(I), fit the closure",
    )
    dca.add_argument(
        "--preset",
        choices=["smoke", "quick"],
        required=True,
        help="smoke: 120 spheres, seconds; quick: 1000 spheres, 15 cases, about 1 h (required)",
    )
    _add_input_options(dca, DemCalibration, CALIBRATION_HELP)
    dca.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="run directory (DIR/closure.toml, calibration.csv, calibration.png)",
    )
    dca.add_argument("--np", type=int, default=1, metavar="N", help="MPI ranks (default 1)")
    dca.add_argument(
        "--resume", action="store_true", help="continue a killed calibration in --output"
    )
    dfc = dem_sub.add_parser(
        "fit-closure",
        help="fit one closure to the pooled cases of calibration runs (same contact law)",
    )
    dfc.add_argument(
        "directories",
        type=Path,
        nargs="+",
        metavar="DIR",
        help=(
            "finished calibrations of one contact law and cell size; runs of other --seed "
            "are pooled as independent packings, a re-run with the same --seed replaces "
            "the earlier run's cases at its pressures (list it last)"
        ),
    )
    dfc.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="where closure.toml, calibration.csv and calibration.png go (required)",
    )
    dco = dem_sub.add_parser("collect", help="profiles from the raw output of DEM runs")
    dco.add_argument(
        "directories",
        type=Path,
        nargs="+",
        metavar="DIR",
        help="a run directory, or several runs (e.g. seeds) to combine",
    )
    dco.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="where the profile goes: needed for several runs (combined); for one run "
        "default the run directory (another one collects a run still going, untouched)",
    )

    fig = sub.add_parser("figures", help="the model curves of figures 2 and 3 of the paper")
    fig.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="directory for figure2.png, figure3.png, annular.png and one CSV per curve (required)",
    )
    fig.add_argument(
        "--figure2-wall-phi",
        type=float,
        default=presets.FIGURE2_WALL_PHI,
        metavar="X",
        help="phi_0 = phi_1 for d_w = d_p in figure 2 "
        f"(not printed in the paper; default {presets.FIGURE2_WALL_PHI})",
    )
    fig.add_argument(
        "--figure2-half-wall-phi",
        type=float,
        default=presets.FIGURE2_HALF_WALL_PHI,
        metavar="X",
        help=f"phi_0 = phi_1 for d_w = d_p/2 in figure 2 (default {presets.FIGURE2_HALF_WALL_PHI})",
    )
    fig.add_argument(
        "--figure3-wall-phi",
        type=float,
        default=presets.FIGURE3_WALL_PHI,
        metavar="X",
        help=f"phi_0 in figure 3 (default {presets.FIGURE3_WALL_PHI})",
    )
    fig.add_argument(
        "--points",
        type=int,
        default=201,
        metavar="N",
        help=f"points per curve, uniform over the gap (2 to {MAX_POINTS}; default 201)",
    )
    return parser


def merged_options(args: argparse.Namespace, flow: str = "plane-shear") -> dict[str, Any]:
    """Options from ``--case`` overridden by those given on the command line (any flow's
    options: :func:`case_from_options` refuses those of another flow)."""
    options = read_case_file(args.case, flow) if getattr(args, "case", None) else {}
    for name in {**ALL_FLOW_OPTIONS, **MODEL_OPTIONS, **OUTPUT_OPTIONS}:
        value = getattr(args, field_name(name), None)
        if value is not None:
            options[name] = value
    return options


def _steady_flow(args: argparse.Namespace) -> None:
    from dilatancy.models import solve_model

    options = merged_options(args, args.command)
    points = _check_points(options.pop("points", 201))
    form = check_output_file(args.output, PROFILE_FORMATS)
    solution = solve_model(options, args.command)
    path = solution.write(args.output, points=points, format=form)
    print(f"wrote {path}")


def _start_up(args: argparse.Namespace) -> None:
    from dilatancy.flows.start_up import solve_start_up
    from dilatancy.start_up_options import read_start_up_case, start_up_from_options

    options = read_start_up_case(args.case) if args.case else {}
    for name in START_UP_OPTIONS:
        value = getattr(args, field_name(name), None)
        if value is not None:
            options[name] = value
    outputs = options.pop("outputs", 40)
    points = _check_points(options.pop("points", 201))
    check_output_file(args.output, {".nc": "netcdf"})
    if args.figure is not None:
        check_output_file(args.figure, {".png": "png", ".pdf": "pdf", ".svg": "svg"}, "--figure")
        _require_matplotlib("start-up --figure")
    case = start_up_from_options(options)
    bar = _StrainBar()
    try:
        solution = solve_start_up(case, outputs=outputs, points=points, progress=bar)
    finally:
        bar.finish()
    # The initial profile as given (a number, a file, or "hydrostatic"), not "profile".
    solution.dataset.attrs["initial_phi"] = str(options["initial-phi"])
    print(f"wrote {solution.write(args.output)}")
    if args.figure is not None:
        from dilatancy.plotting import plot_start_up, save_figure

        print(f"wrote {save_figure(plot_start_up(solution.dataset), args.figure)}")
    s = solution.summary()
    print(
        f"strain {s['strain']:g}: gap {s['final_gap']:.6g}, normal stress "
        f"{s['final_normal_stress']:.6g}, u(W/2) {s['final_mid_velocity']:.6f}, mean phi "
        f"{s['final_mean_phi']:.6f}; {s['steps']:.0f} steps ({s['rejected']:.0f} rejected), "
        f"mass drift {s['mass_drift']:.1e}"
    )


class _StrainBar(ProgressBar):
    """The start-up's progress: strain done and the time taken."""

    def __init__(self) -> None:
        super().__init__("start-up")

    def __call__(self, done: float, total: float) -> None:
        self.update(done / total, f"strain {done:7.3f}/{total:g}  {self.elapsed():6.1f} s")


def _figures(args: argparse.Namespace) -> None:
    from dilatancy.figures import write_figures

    for name in ("figure2_wall_phi", "figure2_half_wall_phi", "figure3_wall_phi"):
        NottJackson1992().check_volume_fraction(getattr(args, name), name)
    _check_points(args.points)
    check_output_directory(args.output)
    _require_matplotlib("figures")
    for path in write_figures(
        args.output,
        args.figure2_wall_phi,
        args.figure2_half_wall_phi,
        args.figure3_wall_phi,
        args.points,
    ):
        print(f"wrote {path}")


def _sweep(args: argparse.Namespace) -> None:
    from dilatancy.models import model_spec, rate_model_inputs
    from dilatancy.sweep import (
        SWEEP_FORMATS,
        SweepProgress,
        check_swept_values,
        parse_values,
        run_sweep,
        write_sweep,
    )

    fixed = read_case_file(args.case, args.flow) if args.case else {}
    axes = {}
    for name, (kind, _) in {**ALL_FLOW_OPTIONS, **MODEL_OPTIONS}.items():
        value = getattr(args, field_name(name), None)
        if value is None:
            continue
        if kind is bool:
            fixed[name] = True
            continue
        if kind is str:
            fixed[name] = value
            continue
        values = parse_values(name, value)
        if values.size == 1 and ":" not in value:
            fixed[name] = float(values[0])
        else:
            fixed.pop(name, None)
            axes[name] = values
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    check_output_file(args.output, SWEEP_FORMATS)
    # The options (those of another flow or model) and every swept value are checked
    # before the grid: a value that no combination of the others makes valid is an input
    # error, not a case of the sweep.
    spec = model_spec(fixed.get("model", "dsouza-nott"))
    options = dict(fixed)
    if not spec.rate_dependent:
        options.pop("model", None)
        if spec.name == "constant-phi":
            options["constant-phi"] = True

    def check(case: dict) -> None:
        if spec.rate_dependent:
            rate_model_inputs(case, args.flow)
        else:
            case_from_options(case, args.flow)

    check_swept_values(options, axes, check)
    bar = SweepProgress()
    try:
        ds = run_sweep(fixed, axes, workers=args.workers, progress=bar, flow=args.flow)
    finally:
        bar.finish()
    write_sweep(ds, args.output)
    failed = ds.attrs["failed"]
    print(f"wrote {args.output}: {ds.attrs['cases']} cases, {failed} failed (see status)")


def _fit(args: argparse.Namespace) -> None:
    from dilatancy.fitting import fit_profile, fit_rate_profile, read_profile
    from dilatancy.io import write_json
    from dilatancy.models import model_spec
    from dilatancy.plotting import plot_fit, save_figure

    options = merged_options(args, args.flow)
    spec = model_spec(options.get("model", "dsouza-nott"))
    check_output_file(args.output, {".json": "json"})
    plot = args.plot or args.output.with_suffix(".png")
    check_output_file(plot, {".png": "png"}, "--plot")
    _require_matplotlib("fit")
    coordinate = FLOWS[args.flow].coordinate
    data = read_profile(args.profile, coordinate)
    free = [option_name(name) for name in args.free.split(",") if name.strip()]
    if not free:
        raise ParameterError("--free names no parameter")
    if spec.rate_dependent:
        result = fit_rate_profile(data, options, free, bin_width=args.bin_width, flow=args.flow)
    else:
        options.pop("model", None)
        if spec.name == "constant-phi":
            options["constant-phi"] = True
        result = fit_profile(data, options, free, bin_width=args.bin_width, flow=args.flow)
    report = result.to_json()
    report["model"] = spec.name
    report["flow"] = args.flow
    report["profile"] = str(args.profile)
    report["bin_width"] = args.bin_width

    def stated(name: str, value: float) -> str:
        if name in result.at_bound:
            return f"{name} = {value:.6g} (at its bound)"
        text = f"{name} = {value:.6g} +- {result.stderr[name]:.2g}"
        return text + (" (error exceeds the value)" if name in result.error_exceeds_value else "")

    summary = ", ".join(stated(k, v) for k, v in result.values.items())
    span = result.solution.loading.domain if spec.rate_dependent else result.solution.span
    model = dict(result.solution.fields(np.linspace(*span, 401)))
    if "phi" not in model and "mean-phi" in options:  # a model with phi uniform
        model["phi"] = np.full(401, float(options["mean-phi"]))
    # Plot first, then the report: if either cannot be written, neither is left behind.
    title = f"{args.profile.name}: {summary}"
    save_figure(plot_fit(result.data, model, title, coordinate), plot)
    try:
        write_json(report, args.output)
    except BaseException:
        plot.unlink(missing_ok=True)
        raise
    print(f"{summary}; chi2/dof = {result.chi2:.4g}/{result.dof}")
    print(f"wrote {args.output} and {plot}")


def _compare(args: argparse.Namespace) -> None:
    from dilatancy.compare import compare_models, write_comparison
    from dilatancy.fitting import read_profile

    options = merged_options(args, args.flow)
    options.pop("model", None)
    check_output_directory(args.output)
    _require_matplotlib("compare")
    data = read_profile(args.profile, FLOWS[args.flow].coordinate)
    models = [name.strip() for name in args.models.split(",") if name.strip()]
    if not models:
        raise ParameterError("--models names no model")
    free: dict[str, list[str]] = {}
    for item in args.free:
        model, sep, names = item.partition(":")
        if not sep or not names.strip():
            raise ParameterError(f"--free must be MODEL:A,B,..., got {item!r}")
        free[model.strip()] = [option_name(n) for n in names.split(",") if n.strip()]
    fits = compare_models(data, options, models, args.flow, free, args.bin_width)
    rows = write_comparison(fits, data, args.flow, args.output, args.bin_width)
    from dilatancy.compare import verdict

    for row in rows:
        if row["status"] == "ok":
            acceptable = {True: "acceptable", False: "not acceptable", None: "no errors"}
            print(
                f"{row['model']:>13s}: AIC {row['aic']:.4g}, chi2/dof {row['reduced_chi2']:.3g} "
                f"({acceptable[row['acceptable']]}), rms u {row['rms_u']:.3g}"
            )
        else:
            print(f"{row['model']:>13s}: fit failed: {row['reason']}")
    print(f"verdict: {verdict(rows)}")
    print(f"wrote {args.output}/comparison.csv, .json, .md, .png")
    failed = [row["model"] for row in rows if row["status"] != "ok"]
    if failed:
        raise DilatancyError(
            f"{', '.join(failed)} could not be fitted (the reasons are in comparison.md)"
        )


def _dem(args: argparse.Namespace) -> None:

    from dilatancy.dem import preset
    from dilatancy.dem.collect import collect, combine
    from dilatancy.dem.config import OPTION_HELP, DemPlaneShear
    from dilatancy.dem.pipeline import DemProgress, export_run, run_shear

    if args.dem_command == "calibrate":
        _dem_calibrate(args)
        return
    if args.dem_command == "fit-closure":
        from dilatancy.dem.calibration import pool_calibrations

        check_output_directory(args.output)
        _report_closure(pool_calibrations(args.directories, args.output), args.output)
        return
    if args.dem_command == "collect":
        if len(args.directories) == 1:
            target = args.output or args.directories[0]
            if args.output is not None:
                check_output_directory(target)
            summary = collect(args.directories[0], target)
            print(
                f"wrote {target / 'profile.csv'} (steady: {summary['steady']}, "
                f"strain averaged {summary['strain_averaged']:.3g})"
            )
            return
        if args.output is None:
            raise ParameterError("dem collect with several runs needs --output DIR")
        check_output_directory(args.output)
        summary = combine(args.directories, args.output)
        print(
            f"wrote {args.output / 'profile.csv'}: {len(summary['runs'])} runs combined, "
            f"{summary['steady_runs']} steady"
        )
        return
    if args.dem_command == "annular-shear":
        from dilatancy.dem.annular import ANNULAR_OPTION_HELP, DemAnnularShear, annular_preset

        overrides = _input_overrides(args, DemAnnularShear, ANNULAR_OPTION_HELP)
        config: Any = annular_preset(args.preset, **overrides)
        if "normal_stress" in overrides and not config.stress_controlled:
            raise ParameterError("--normal-stress applies only with --stress-controlled")
        if "depth" in overrides and config.dimension == 2:
            raise ParameterError("--depth applies only with --dimension 3 (discs have none)")
        deck_name = "in.annular_shear"
    else:
        overrides = _input_overrides(args, DemPlaneShear, OPTION_HELP)
        config = preset(args.preset, **overrides)
        # (Refused for new runs; a run started with them before resumes as it was.)
        if config.gravity and config.stress_controlled and not args.resume:
            raise ParameterError(
                "--stress-controlled applies without gravity (with --gravity the top wall "
                "already carries --normal-stress and moves freely)"
            )
        fixed_gap = not (config.gravity or config.stress_controlled)
        if "normal_stress" in overrides and fixed_gap and not args.resume:
            raise ParameterError(
                "--normal-stress applies only with --gravity or --stress-controlled (a fixed "
                "gap sets no normal stress)"
            )
        deck_name = "in.plane_shear"
    if args.np < 1:
        raise ParameterError(f"--np must be >= 1, got {args.np}")
    if args.export is not None and (args.output is not None or args.resume):
        raise ParameterError("--export writes a deck to run elsewhere: without --output, --resume")
    if args.export is not None:
        check_output_directory(args.export, "--export")
        path = export_run(config, args.export, ranks=max(args.np, 1))
        print(f"wrote {path}/{deck_name} and {path}/job.slurm ({config.particles} particles)")
        return
    if args.output is None:
        raise ParameterError(f"dem {args.dem_command} needs --output DIR (or --export DIR)")
    check_output_directory(args.output)
    bar = DemProgress()
    try:
        summary = run_shear(config, args.output, ranks=args.np, resume=args.resume, progress=bar)
    finally:  # the progress line ends, also when a run fails or is interrupted
        bar.finish()
    state = "steady" if summary["steady"] else "NOT steady (averaged the last part)"
    print(
        f"wrote {args.output / 'profile.csv'}: {state}, "
        f"{summary['strain_averaged']:.3g} strain units averaged"
    )


def _dem_calibrate(args: argparse.Namespace) -> None:

    from dilatancy.dem.calibration import (
        CALIBRATION_HELP,
        DemCalibration,
        calibration_preset,
        run_calibration,
        write_calibration,
    )
    from dilatancy.dem.pipeline import DemProgress

    overrides = _input_overrides(args, DemCalibration, CALIBRATION_HELP)
    config = calibration_preset(args.preset, **overrides)
    if args.np < 1:
        raise ParameterError(f"--np must be >= 1, got {args.np}")
    check_output_directory(args.output)
    bar = DemProgress()
    try:
        results = run_calibration(
            config, args.output, ranks=args.np, resume=args.resume, progress=bar
        )
    finally:
        bar.finish()
    _report_closure(write_calibration(results, config, args.output), args.output)


def _why_not(fit: dict[str, Any]) -> str:
    """Why a closure fit is not acceptable (see :mod:`dilatancy.closure_fit`)."""
    reasons = []
    if fit["dof"] <= 0:
        reasons.append("no degrees of freedom left to test it")
    elif not fit["probability"] > 0.01:
        reasons.append(f"chi2 probability {fit['probability']:.2g} < 0.01")
    if fit.get("at_bound"):
        reasons.append(f"{', '.join(fit['at_bound'])} at a bound of the fit")
    return "; ".join(reasons) or "see closure.toml"


def _report_closure(report: dict[str, Any], output: Path) -> None:
    """Print the chosen closure, the other fits and where the files went."""
    closure = report["closure"]
    form = closure["form"]
    fit = report["fits"][form]
    values = ", ".join(
        f"{k} = {closure[k]:.4g}"
        + (f" +- {closure['stderr'][k]:.2g}" if k in closure["stderr"] else " (fixed)")
        for k in closure
        if k not in ("form", "stderr")
    )
    verdict = "acceptable" if fit["acceptable"] else f"NOT acceptable: {_why_not(fit)}"
    loose = [k for k, e in closure["stderr"].items() if not math.isfinite(e)]
    if loose:  # the data do not determine them (any value fits as well)
        verdict += f"; {', '.join(loose)} not determined by the data"
    print(f"closure {form}: {values}; chi2/dof = {fit['chi2']:.3g}/{fit['dof']} ({verdict})")
    others = [k for k in report["fits"] if k != form and "chi2" in report["fits"][k]]
    for k in others:
        other = report["fits"][k]
        state = "acceptable" if other["acceptable"] else f"not acceptable: {_why_not(other)}"
        print(f"  also fitted {k}: chi2/dof = {other['chi2']:.3g}/{other['dof']} ({state})")
    if "packings" in report:
        packings = report["packings"]
        test = f"chi2/dof = {packings['chi2_without_scatter']:.3g}/{packings['dof']}"
        if packings["scatter"] > 0:
            print(
                f"  packings (seeds) scatter by {packings['scatter']:.2g} in phi beyond their "
                f"own errors ({test} without it); added to every pressure's error"
            )
        else:
            print(f"  packings (seeds) agree within their own errors ({test})")
    left_out = report["calibration"]["excluded_as_drifting"]
    if left_out:
        print(f"  left out as drifting: {', '.join(left_out)}")
    alone = report["calibration"].get("excluded_as_alone", [])
    if alone:
        print(f"  left out, the only inertia number of their packing: {', '.join(alone)}")
    for line in report.get("replaced", []):
        print(f"  re-run: {line}")
    steady = report["calibration"]["steady_cases"]
    cases = report["calibration"]["cases"]
    others = ", the others averaged over their last units" if steady < cases else ""
    figure = ", calibration.png" if (output / "calibration.png").exists() else ""
    print(
        f"wrote {output / 'closure.toml'} ({steady} of {cases} cases steady{others}), "
        f"calibration.toml, calibration.csv{figure}"
    )


#: Most output points a profile command accepts (a profile of 10^5 points is 10 MB of CSV).
MAX_POINTS = 100_000


def _check_points(points: int) -> int:
    if not 2 <= points <= MAX_POINTS:
        raise ParameterError(f"--points must be an integer in [2, {MAX_POINTS}], got {points!r}")
    return points


def _require_matplotlib(command: str) -> None:
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise ParameterError(
            f"{command} draws a figure and needs matplotlib: pip install 'dilatancy[plot]'"
        )


COMMANDS = {
    "plane-shear": _steady_flow,
    "annular-shear": _steady_flow,
    "dem": _dem,
    "sweep": _sweep,
    "fit": _fit,
    "compare": _compare,
    "figures": _figures,
    "start-up": _start_up,
}


def _terminate(signum: int, frame: object) -> NoReturn:
    raise SystemExit(128 + signum)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dilatancy`` console script; returns the exit status."""
    # SIGTERM unwinds like Ctrl-C, so a running LAMMPS child is stopped as well.
    signal.signal(signal.SIGTERM, _terminate)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"dilatancy: error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    try:
        # Floating-point overflow is not reported as numpy's warnings (several lines on
        # stderr): the solvers check that what they return is finite and say so.
        with np.errstate(all="ignore"):
            COMMANDS[args.command](args)
    except DilatancyError as exc:
        print(f"dilatancy: error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_FAILURE
    except OSError as exc:  # a file the user named that cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"dilatancy: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        # Children (LAMMPS, workers) are stopped where they were started; finished work
        # (DEM segments, restart files) is kept for --resume.
        print("dilatancy: error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
