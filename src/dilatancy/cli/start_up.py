"""``dilatancy start-up``: unsteady plane shear from rest, written as NetCDF (and drawn)."""

from __future__ import annotations

import argparse
from pathlib import Path

from dilatancy.cli.arguments import add_options, check_points, require_matplotlib
from dilatancy.progress import ProgressBar

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The start-up options, ``--case``, ``--output`` and ``--figure``."""
    from dilatancy.start_up_options import REQUIRED, START_UP_OPTIONS

    add_options(parser, START_UP_OPTIONS, required=REQUIRED)
    parser.add_argument(
        "--case", type=Path, metavar="FILE.toml", help="read options from TOML (keys as options)"
    )
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE.nc",
        help="NetCDF with dimensions t (strain) and y (required)",
    )
    parser.add_argument(
        "--figure",
        type=Path,
        metavar="FILE.png|.pdf|.svg",
        help="also draw the profiles (the format follows the suffix)",
    )


class StrainBar(ProgressBar):
    """The start-up's progress: strain done and the time taken."""

    def __init__(self) -> None:
        super().__init__("start-up")

    def __call__(self, done: float, total: float) -> None:
        self.update(done / total, f"strain {done:7.3f}/{total:g}  {self.elapsed():6.1f} s")


def run(args: argparse.Namespace) -> None:
    """Integrate from rest, write the NetCDF and the figure, print the final state."""
    from dilatancy.flows.start_up import solve_start_up
    from dilatancy.io import check_output_file
    from dilatancy.start_up_options import (
        START_UP_OPTIONS,
        read_start_up_case,
        start_up_from_options,
    )

    options = read_start_up_case(args.case) if args.case else {}
    for name in START_UP_OPTIONS:
        value = getattr(args, name, None)
        if value is not None:
            options[name] = value
    outputs = options.pop("outputs", 40)
    points = check_points(options.pop("points", 201))
    check_output_file(args.output, {".nc": "netcdf"})
    if args.figure is not None:
        from dilatancy.plotting import FIGURE_FORMATS

        check_output_file(args.figure, FIGURE_FORMATS, "--figure")
        require_matplotlib("start-up --figure")
    case = start_up_from_options(options)
    bar = StrainBar()
    try:
        solution = solve_start_up(case, outputs=outputs, points=points, progress=bar)
    finally:
        bar.finish()
    # The initial profile as given (a number, a file, or "hydrostatic"), not "profile".
    solution.dataset.attrs["initial_phi"] = str(options["initial_phi"])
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
