"""``dilatancy plane-shear``, ``annular-shear`` and every other flow of the registry: solve
one steady case (any model) and write its profile."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dilatancy.cli.arguments import add_options, check_points, merged_options, model_options
from dilatancy.flows.registry import flow
from dilatancy.parameters import OUTPUT_OPTIONS

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The options of the flow ``name``, the models', ``--case``, ``--points``, ``--output``."""
    declared = flow(name)
    add_options(parser, declared.options, required=declared.required)
    add_options(parser, model_options())
    add_options(parser, OUTPUT_OPTIONS)
    parser.add_argument(
        "--case",
        type=Path,
        metavar="FILE.toml",
        help="read options from TOML (keys as the options: friction-ratio or friction_ratio)",
    )
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help=f"profile file: .csv (columns {declared.coordinate},u,phi,...) or .nc (NetCDF), "
        "any case (required)",
    )


def run(args: argparse.Namespace) -> None:
    """Solve the case and write the profile."""
    from dilatancy.io import check_output_file
    from dilatancy.models import solve_model
    from dilatancy.solution import PROFILE_FORMATS

    options = merged_options(args, args.command)
    points = check_points(options.pop("points", 201))
    form = check_output_file(args.output, PROFILE_FORMATS)
    solution = solve_model(options, args.command)
    path = solution.write(args.output, points=points, format=form)
    print(f"wrote {path}")
    case = getattr(solution, "case", None)  # the rate-dependent models have no ell
    if case is not None:
        a, b = case.span
        if case.ell > b - a:
            print(
                f"dilatancy: warning: ell = {case.ell:g} exceeds the width {b - a:g} of the "
                "layer: the model assumes ell well below the flow's size",
                file=sys.stderr,
            )
