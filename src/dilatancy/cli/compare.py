"""``dilatancy compare``: fit several models to one profile and rank them."""

from __future__ import annotations

import argparse
from pathlib import Path

from dilatancy.cli.arguments import (
    add_options,
    add_profile_arguments,
    merged_options,
    model_options,
    require_matplotlib,
)
from dilatancy.errors import DilatancyError, ParameterError
from dilatancy.parameters import parameter_name

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The profile, ``--flow``, every flow's options, ``--models``, ``--free``, output."""
    add_profile_arguments(parser)
    add_options(parser, {k: v for k, v in model_options().items() if k != "model"})
    parser.add_argument(
        "--models",
        default="dsouza-nott,constant-phi,ngf,bouzid,local",
        metavar="A,B,..",
        help="models to fit (default: all: dsouza-nott,constant-phi,ngf,bouzid,local)",
    )
    parser.add_argument(
        "--free",
        action="append",
        default=[],
        metavar="MODEL:A,B",
        help="a model's free parameters instead of its default set (repeatable)",
    )
    parser.add_argument(
        "--bin-width",
        type=float,
        default=None,
        metavar="W",
        help="compare with the models averaged over bins of width W (d_p), as DEM profiles are",
    )
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="where comparison.csv, .json, .md and the figure go (required)",
    )
    parser.add_argument(
        "--format",
        default="png",
        metavar="png|pdf|svg",
        help="the figure's format: comparison.png, .pdf or .svg (default png)",
    )


def run(args: argparse.Namespace) -> None:
    """Fit every model, write the table and the figure, print the verdict."""
    from dilatancy.cli.messages import cli_message
    from dilatancy.compare import compare_models, comparison_files, verdict, write_comparison
    from dilatancy.fitting import read_profile
    from dilatancy.flows.registry import flow
    from dilatancy.io import check_output_directory, profile_dimension
    from dilatancy.plotting import figure_suffix

    figure_suffix(args.format, "--format")  # an unknown format: refused before any work
    files = comparison_files(args.format)
    options = merged_options(args, args.flow)
    options.pop("model", None)
    check_output_directory(args.output, files=files)
    require_matplotlib("compare")
    data = read_profile(args.profile, flow(args.flow).coordinate)
    models = [name.strip() for name in args.models.split(",") if name.strip()]
    if not models:
        raise ParameterError("--models names no model")
    free: dict[str, list[str]] = {}
    for item in args.free:
        model, sep, names = item.partition(":")
        if not sep or not names.strip():
            raise ParameterError(f"--free must be MODEL:A,B,..., got {item!r}")
        free[model.strip()] = [parameter_name(n) for n in names.split(",") if n.strip()]
    fits = compare_models(data, options, models, args.flow, free, args.bin_width)
    rows = write_comparison(
        fits,
        data,
        args.flow,
        args.output,
        args.bin_width,
        dimension=profile_dimension(args.profile),
        figure_format=args.format,
    )
    for row in rows:
        if row["status"] == "ok":
            acceptable = {True: "acceptable", False: "not acceptable", None: "no errors"}
            print(
                f"{row['model']:>13s}: AIC {row['aic']:.4g}, chi2/dof {row['reduced_chi2']:.3g} "
                f"({acceptable[row['acceptable']]}), rms u {row['rms_u']:.3g}"
            )
        else:
            print(f"{row['model']:>13s}: fit failed: {cli_message(row['reason'])}")
    print(f"verdict: {verdict(rows)}")
    print(f"wrote {args.output}/comparison.csv, .json, .md, {Path(files[-1]).suffix}")
    failed = [row["model"] for row in rows if row["status"] != "ok"]
    if failed:
        raise DilatancyError(
            f"{', '.join(failed)} could not be fitted (the reasons are in comparison.md)"
        )
