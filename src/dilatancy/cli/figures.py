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
        help="directory for figure2.png, figure3.png, annular.png (or .pdf, .svg: --format) "
        "and one CSV per curve (required)",
    )
    parser.add_argument(
        "--format",
        default="png",
        metavar="png|pdf|svg",
        help="the figures' format (default png)",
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
        "--dem-figure2",
        metavar="DIR[,DIR]",
        help="DEM plane-shear runs without gravity (collected, with closure.toml; e.g. "
        "docs/data/ps_dw1) drawn beside the model fitted to them: figure2_dem_<run>.png, .json",
    )
    parser.add_argument(
        "--dem-figure3",
        metavar="DIR[,DIR]",
        help="DEM plane-shear runs with gravity (e.g. docs/data/ps_gravity), the same: "
        "figure3_dem_<run>.png, .json",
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
    from dilatancy.dem.figures import dem_figure_files, read_dem_runs, write_dem_figures
    from dilatancy.figures import figure_files, write_figures
    from dilatancy.io import check_output_directory
    from dilatancy.plotting import figure_suffix
    from dilatancy.rheology.closures import NottJackson1992

    figure_suffix(args.format, "--format")  # an unknown format: refused before any work
    closure = NottJackson1992()
    for name in ("figure2_wall_phi", "figure2_half_wall_phi", "figure3_wall_phi"):
        value = getattr(args, name)
        if not closure.phi_min < value < closure.phi_max:
            raise ParameterError(
                f"--{name.replace('_', '-')} must be in ({closure.phi_min:g}, "
                f"{closure.phi_max:g}) (inside the closure (3.5) of the paper), got {value!r}"
            )
    check_points(args.points)
    runs = {
        figure: [Path(d) for d in directories.split(",") if d]
        for figure, directories in (("figure2", args.dem_figure2), ("figure3", args.dem_figure3))
        if directories is not None
    }
    for figure, directories in runs.items():
        if not directories:
            raise ParameterError(f"--dem-{figure} names no run directory")
    files = figure_files(
        args.figure2_wall_phi, args.figure2_half_wall_phi, args.figure3_wall_phi, args.format
    )
    files += dem_figure_files(runs, args.format)
    check_output_directory(args.output, files=files)
    require_matplotlib("figures")
    read_dem_runs(runs)  # a directory that is not a run of its figure: refused before any work
    for path in write_figures(
        args.output,
        args.figure2_wall_phi,
        args.figure2_half_wall_phi,
        args.figure3_wall_phi,
        args.points,
        args.format,
    ):
        print(f"wrote {path}")
    if runs:
        for path in write_dem_figures(
            args.output, runs, args.points, progress=print, figure_format=args.format
        ):
            print(f"wrote {path}")
