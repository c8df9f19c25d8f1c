"""``dilatancy figures``: the model curves of figures 2 and 3 of the paper."""

from __future__ import annotations

import argparse
from pathlib import Path

from dilatancy.cli.arguments import MAX_POINTS, check_points, require_matplotlib
from dilatancy.errors import ParameterError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """``--output`` and the wall volume fractions the paper does not print."""
    from dilatancy import presets

    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="DIR",
        help="directory for figure2.png, figure3.png, annular.png and one CSV per curve (required)",
    )
    parser.add_argument(
        "--figure2-wall-phi",
        type=float,
        default=presets.FIGURE2_WALL_PHI,
        metavar="X",
        help="phi_0 = phi_1 for d_w = d_p in figure 2 "
        f"(not printed in the paper; default {presets.FIGURE2_WALL_PHI})",
    )
    parser.add_argument(
        "--figure2-half-wall-phi",
        type=float,
        default=presets.FIGURE2_HALF_WALL_PHI,
        metavar="X",
        help=f"phi_0 = phi_1 for d_w = d_p/2 in figure 2 (default {presets.FIGURE2_HALF_WALL_PHI})",
    )
    parser.add_argument(
        "--figure3-wall-phi",
        type=float,
        default=presets.FIGURE3_WALL_PHI,
        metavar="X",
        help=f"phi_0 in figure 3 (default {presets.FIGURE3_WALL_PHI})",
    )
    parser.add_argument(
        "--points",
        type=int,
        default=201,
        metavar="N",
        help=f"points per curve, uniform over the gap (2 to {MAX_POINTS}; default 201)",
    )


def run(args: argparse.Namespace) -> None:
    """Solve the paper's cases and write the figures and their curves."""
    from dilatancy.figures import figure_files, write_figures
    from dilatancy.io import check_output_directory
    from dilatancy.rheology.closures import NottJackson1992

    closure = NottJackson1992()
    for name in ("figure2_wall_phi", "figure2_half_wall_phi", "figure3_wall_phi"):
        value = getattr(args, name)
        if not closure.phi_min < value < closure.phi_max:
            raise ParameterError(
                f"--{name.replace('_', '-')} must be in ({closure.phi_min:g}, "
                f"{closure.phi_max:g}) (inside the closure (3.5) of the paper), got {value!r}"
            )
    check_points(args.points)
    files = figure_files(args.figure2_wall_phi, args.figure2_half_wall_phi, args.figure3_wall_phi)
    check_output_directory(args.output, files=files)
    require_matplotlib("figures")
    for path in write_figures(
        args.output,
        args.figure2_wall_phi,
        args.figure2_half_wall_phi,
        args.figure3_wall_phi,
        args.points,
    ):
        print(f"wrote {path}")
