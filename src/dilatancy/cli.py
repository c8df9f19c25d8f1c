"""Command line: ``dilatancy plane-shear``, ``dilatancy figures``.

Every failure the user can cause (bad or missing option, value out of range, a solve
that does not converge) prints one line ``dilatancy: error: ...`` and exits non-zero,
without a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from dilatancy import presets
from dilatancy.errors import DilatancyError, ParameterError
from dilatancy.options import (
    OUTPUT_OPTIONS,
    PLANE_SHEAR_OPTIONS,
    case_from_options,
    cli_message,
    field_name,
    read_case_file,
)
from dilatancy.rheology.closures import NottJackson1992

__all__ = ["build_parser", "main"]

EXIT_USAGE = 2
EXIT_FAILURE = 1


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are a single line (no usage block)."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


class _UsageError(Exception):
    pass


def _add_options(parser: argparse.ArgumentParser, options: dict[str, tuple[type, str]]) -> None:
    for name, (kind, text) in options.items():
        if kind is bool:
            parser.add_argument(
                f"--{name}", action="store_const", const=True, default=None, help=text
            )
        else:
            parser.add_argument(f"--{name}", type=kind, default=None, metavar="X", help=text)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dilatancy`` command."""
    parser = _OneLineParser(
        prog="dilatancy",
        description="Non-local critical-state model with dilatancy (Dsouza & Nott 2020).",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)

    ps = sub.add_parser("plane-shear", help="steady plane Couette flow, with or without gravity")
    _add_options(ps, PLANE_SHEAR_OPTIONS)
    _add_options(ps, OUTPUT_OPTIONS)
    ps.add_argument("--case", type=Path, metavar="FILE.toml", help="read options from TOML")
    ps.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help="profile file: .csv (plain) or .nc (NetCDF)",
    )

    fig = sub.add_parser("figures", help="the model curves of figures 2 and 3 of the paper")
    fig.add_argument("--output", type=Path, required=True, metavar="DIR")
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
    fig.add_argument("--points", type=int, default=201, metavar="N")
    return parser


def merged_options(args: argparse.Namespace) -> dict[str, Any]:
    """Options from ``--case`` overridden by those given on the command line."""
    options = read_case_file(args.case) if getattr(args, "case", None) else {}
    for name in {**PLANE_SHEAR_OPTIONS, **OUTPUT_OPTIONS}:
        value = getattr(args, field_name(name))
        if value is not None:
            options[name] = value
    return options


def _plane_shear(args: argparse.Namespace) -> None:
    from dilatancy.simulation import solve_plane_shear

    options = merged_options(args)
    points = options.get("points", 201)
    if points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    case = case_from_options(options)
    solution = solve_plane_shear(case)
    path = solution.write(args.output, points=points)
    print(f"wrote {path}")


def _figures(args: argparse.Namespace) -> None:
    from dilatancy.figures import write_figures

    for name in ("figure2_wall_phi", "figure2_half_wall_phi", "figure3_wall_phi"):
        NottJackson1992().check_volume_fraction(getattr(args, name), name)
    if args.points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {args.points!r}")
    for path in write_figures(
        args.output,
        args.figure2_wall_phi,
        args.figure2_half_wall_phi,
        args.figure3_wall_phi,
        args.points,
    ):
        print(f"wrote {path}")


COMMANDS = {"plane-shear": _plane_shear, "figures": _figures}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dilatancy`` console script; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"dilatancy: error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    try:
        COMMANDS[args.command](args)
    except DilatancyError as exc:
        print(f"dilatancy: error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_FAILURE
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
