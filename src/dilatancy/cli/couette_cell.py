"""``dilatancy couette-cell``: the 2-D axisymmetric Couette cell (NGSolve), as NetCDF on a
uniform (r, z) grid, and its figure."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dilatancy.cli.arguments import add_options, require_matplotlib
from dilatancy.errors import ParameterError
from dilatancy.parameters import CLOSURE_PARAMETERS

__all__ = ["add_arguments", "run"]

#: Options without which no cell exists.
REQUIRED = ("inner_radius", "outer_radius", "height", "slip", "friction_ratio")


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The cell's options, the discretisation, ``--points``, ``--output``, ``--figure``."""
    from dilatancy.fem.cell import COUETTE_CELL_OPTIONS

    options = {k: v for k, v in COUETTE_CELL_OPTIONS.items() if k not in ("base", "top")}
    add_options(parser, options, required=REQUIRED)
    parser.add_argument(
        "--base",
        choices=("rigid", "frictionless"),
        default="rigid",
        help=COUETTE_CELL_OPTIONS["base"][1],
    )
    parser.add_argument(
        "--top",
        choices=("lid", "free-surface"),
        default="lid",
        help=COUETTE_CELL_OPTIONS["top"][1],
    )
    parser.add_argument(
        "--no-gravity",
        action="store_true",
        help="no gravity: phi(r) and a uniform p_c fixed by --mean-phi (the 1-D annulus's limit)",
    )
    parser.add_argument(
        "--resolution",
        type=int,
        default=16,
        metavar="N",
        help="elements across the gap (2 to 256; the height gets proportionally many; default "
        "16; with gravity and variable phi the coupled secondary flow takes minutes at 8 "
        "and an hour or more at 16 on 2 cores)",
    )
    parser.add_argument(
        "--order", type=int, default=3, metavar="K", help="element order (2 to 6; default 3)"
    )
    parser.add_argument(
        "--points",
        default="81,81",
        metavar="NR,NZ",
        help="output grid, uniform in r and z, walls included (default 81,81)",
    )
    parser.add_argument(
        "--output", type=Path, required=True, metavar="FILE.nc", help="NetCDF (required)"
    )
    parser.add_argument(
        "--figure",
        type=Path,
        metavar="FILE.png|.pdf|.svg",
        help="also draw phi and u_theta over the cell and the torque against depth (the "
        "format follows the suffix)",
    )


def _points(text: str) -> tuple[int, int]:
    try:
        n_r, n_z = (int(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"--points must be two integers NR,NZ, got {text!r}") from None
    return n_r, n_z


def run(args: argparse.Namespace) -> None:
    """Solve the cell, write the NetCDF (and the figure), print a summary."""
    from dilatancy.fem import CouetteCell, solve_couette_cell
    from dilatancy.fem.cell import COUETTE_CELL_OPTIONS
    from dilatancy.io import check_output_file
    from dilatancy.options import closure_from_options

    check_output_file(args.output, {".nc": "netcdf"})
    if args.figure is not None:
        from dilatancy.plotting import FIGURE_FORMATS

        check_output_file(args.figure, FIGURE_FORMATS, "--figure")
        require_matplotlib("couette-cell --figure")
    points = _points(args.points)
    given = {
        k: getattr(args, k) for k in COUETTE_CELL_OPTIONS if getattr(args, k, None) is not None
    }
    closure = closure_from_options(given)
    fields = {k: v for k, v in given.items() if k not in (*CLOSURE_PARAMETERS, "closure")}
    fields["constant_phi"] = bool(fields.get("constant_phi", False))
    case = CouetteCell(gravity=not args.no_gravity, closure=closure, **fields)

    def progress(line: str) -> None:
        print(f"couette-cell: {line}", file=sys.stderr, flush=True)

    solution = solve_couette_cell(
        case, resolution=args.resolution, order=args.order, progress=progress
    )
    dataset = solution.to_dataset(points)
    from dilatancy.fem.solution import TITLE
    from dilatancy.io import write_netcdf

    print(f"wrote {write_netcdf(dataset, args.output, TITLE)}")
    if args.figure is not None:
        from dilatancy.plotting import plot_couette_cell, save_figure

        print(f"wrote {save_figure(plot_couette_cell(dataset), args.figure)}")
    info = solution.mesh_info
    wall = dataset["u_theta"].isel(r=0)
    print(
        f"{info['elements_r']} x {info['elements_z']} elements of order {info['order']}, "
        f"{info['ndof']} dofs, {solution.newton_steps()} Newton steps, "
        f"{solution.seconds:.1f} s; u_theta(R_i) {float(wall.isel(z=-1)):.6f} at the top, "
        f"{float(wall.max()):.6f} at most; {_secondary_flow_summary(dataset)}"
    )
    if "surface_elevation" in dataset:
        print(_surface_summary(dataset))


#: The free surface's largest elevation, in units of ``ell``, for which its flat,
#: first-order form is trusted (the fields vary over ``ell``, or over the depth where ``p``
#: is small near the top; docs/couette_cell.md).
SURFACE_ELEVATION_WARNING = 0.1


def _surface_summary(dataset: object) -> str:
    """The free surface's elevation at the inner cylinder and at mid-gap (the outer
    cylinder's value is the corner's, which does not converge), its largest magnitude, and
    a warning when that is not small against ``ell``."""
    h = dataset["surface_elevation"]  # type: ignore[index]
    largest = dataset.attrs["surface_elevation_max_abs"]  # type: ignore[attr-defined]
    ell = dataset.attrs["ell"]  # type: ignore[attr-defined]
    mid = 0.5 * (float(h.r[0]) + float(h.r[-1]))
    line = (
        f"free surface: elevation {float(h.isel(r=0)):+.3g} d_p at the inner cylinder, "
        f"{float(h.interp(r=mid)):+.3g} at mid-gap, {largest:.3g} in magnitude at most"
    )
    if largest > SURFACE_ELEVATION_WARNING * ell:
        line += (
            f" (warning: above {SURFACE_ELEVATION_WARNING:g} ell: the flat surface of the "
            "first-order form is not accurate there, or the corner of the top and the outer "
            "cylinder, where sigma'_zz does not converge pointwise, is not resolved)"
        )
    return line


def _secondary_flow_summary(dataset: object) -> str:
    """The vortex in words, or that there is none (exact for the case)."""
    attrs = dataset.attrs  # type: ignore[attr-defined]
    if "psi_extremum" not in attrs:
        return "no secondary flow (exact for this case)"
    return (
        f"secondary flow: stream function extremum {attrs['psi_extremum']:.4g} u_w d_p^2 at "
        f"r, z = {attrs['psi_extremum_r']:.3g}, {attrs['psi_extremum_z']:.3g} d_p, rms "
        f"meridional speed {attrs['meridional_speed_rms']:.3g} u_w, mean phi "
        f"{attrs['mean_phi_solved']:.6f}"
    )
