"""``dilatancy dem``: DEM simulations with LAMMPS (plane and annular shear, the critical-state
calibration), their profiles and the closure fit, with the report printed."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from dilatancy.cli.arguments import add_input_options, add_run_options, input_overrides
from dilatancy.cli.program import OneLineParser
from dilatancy.errors import ParameterError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The subcommands ``plane-shear``, ``annular-shear``, ``calibrate``, ``fit-closure``
    and ``collect``."""
    from dilatancy.dem.annular import ANNULAR_OPTION_HELP, DemAnnularShear
    from dilatancy.dem.calibration import CALIBRATION_HELP, DemCalibration
    from dilatancy.dem.config import OPTION_HELP, DemPlaneShear

    dem_sub = parser.add_subparsers(
        dest="dem_command",
        required=True,
        parser_class=OneLineParser,
        metavar="{plane-shear,annular-shear,calibrate,fit-closure,collect}",
    )
    dps = dem_sub.add_parser("plane-shear", help="DEM plane shear: run, resume or export")
    dps.add_argument(
        "--preset",
        choices=["smoke", "quick", "paper"],
        required=True,
        help="smoke: seconds, tests the pipeline; quick: 10 x 10 x 40, minutes; "
        "paper: 60 x 40 x 40, for a cluster (required)",
    )
    add_input_options(dps, DemPlaneShear, OPTION_HELP)
    dps.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="run directory (profiles: DIR/profile.csv, .nc, summary.json)",
    )
    add_run_options(dps)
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
    add_input_options(das, DemAnnularShear, ANNULAR_OPTION_HELP)
    das.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="DIR",
        help="run directory (profiles: DIR/profile.csv with r,u,phi,..., .nc, summary.json)",
    )
    add_run_options(das)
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
    add_input_options(dca, DemCalibration, CALIBRATION_HELP)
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


def run(args: argparse.Namespace) -> None:
    """Run, resume, export, calibrate or collect."""
    from dilatancy.dem import preset
    from dilatancy.dem.collect import collect, combine
    from dilatancy.dem.config import OPTION_HELP, DemPlaneShear
    from dilatancy.dem.pipeline import DemProgress, export_run, run_shear
    from dilatancy.io import check_output_directory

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

        overrides = input_overrides(args, DemAnnularShear, ANNULAR_OPTION_HELP)
        config: Any = annular_preset(args.preset, **overrides)
        if "normal_stress" in overrides and not config.stress_controlled:
            raise ParameterError("--normal-stress applies only with --stress-controlled")
        if "depth" in overrides and config.dimension == 2:
            raise ParameterError("--depth applies only with --dimension 3 (discs have none)")
        deck_name = "in.annular_shear"
    else:
        overrides = input_overrides(args, DemPlaneShear, OPTION_HELP)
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
    from dilatancy.io import check_output_directory

    overrides = input_overrides(args, DemCalibration, CALIBRATION_HELP)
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
