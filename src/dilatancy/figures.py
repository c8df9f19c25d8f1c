"""The model curves of figures 2 and 3 of Dsouza & Nott (2020), and of an annular cell
with the same walls: data and plots."""

from __future__ import annotations

import os
from pathlib import Path

from dilatancy.presets import (
    FIGURE2_HALF_WALL_PHI,
    FIGURE2_WALL_PHI,
    FIGURE3_WALL_PHI,
    annular_cases,
    figure2_cases,
    figure3_cases,
)
from dilatancy.simulation import solve_steady

__all__ = ["figure_files", "write_figures"]

LABELS = {
    "dw_dp": r"$d_w=d_p$: $K=1.65$, $\mu_w/\mu=0.33$",
    "dw_half_dp": r"$d_w=d_p/2$: $K=0.95$, $\mu_w/\mu=0.1$",
    "dw_half_dp_constant_phi": r"$d_w=d_p/2$, constant $\phi$",
    "fully_rough": r"fully rough, $\mu_w/\mu=1$",
    "base_at_W": r"base conditions at $y=W$",
    "base_at_ell": r"base conditions at $y=\ell$",
    "annulus": r"annulus: $K=1.65$, $\mu_w/\mu=0.33$",
    "annulus_constant_phi": r"annulus, constant $\phi$",
}


def _figure_cases(
    figure2_wall_phi: float, figure2_half_wall_phi: float, figure3_wall_phi: float
) -> dict[str, dict]:
    """The cases of each figure, by figure name."""
    return {
        "figure2": figure2_cases(figure2_wall_phi, figure2_half_wall_phi),
        "figure3": figure3_cases(figure3_wall_phi),
        "annular": annular_cases(figure2_wall_phi),
    }


def figure_files(
    figure2_wall_phi: float = FIGURE2_WALL_PHI,
    figure2_half_wall_phi: float = FIGURE2_HALF_WALL_PHI,
    figure3_wall_phi: float = FIGURE3_WALL_PHI,
    figure_format: str = "png",
) -> list[str]:
    """The names of the files :func:`write_figures` writes (nothing solved), the figures'
    in ``figure_format`` (``png``, ``pdf`` or ``svg``)."""
    from dilatancy.plotting import figure_suffix

    suffix = figure_suffix(figure_format)
    cases = _figure_cases(figure2_wall_phi, figure2_half_wall_phi, figure3_wall_phi)
    return [
        name for figure, keys in cases.items() for name in
        (*(f"{figure}_{key}.csv" for key in keys), f"{figure}{suffix}")
    ]  # fmt: skip


def write_figures(
    output: str | os.PathLike[str],
    figure2_wall_phi: float = FIGURE2_WALL_PHI,
    figure2_half_wall_phi: float = FIGURE2_HALF_WALL_PHI,
    figure3_wall_phi: float = FIGURE3_WALL_PHI,
    points: int = 201,
    figure_format: str = "png",
) -> list[Path]:
    """Solve every case of figures 2 and 3 and of the annular cell
    (:func:`~dilatancy.presets.annular_cases`, with ``figure2_wall_phi``) and write
    ``figure2.png``, ``figure3.png``, ``annular.png`` (or ``.pdf``, ``.svg``: the
    ``figure_format``) and one CSV per case (``figure2_<case>.csv``, ``figure3_<case>.csv``,
    ``annular_<case>.csv``) into ``output``.

    Returns the paths written.

    Raises
    ------
    ParameterError
        For a ``figure_format`` other than ``png``, ``pdf`` or ``svg`` (before any solve).
    """
    from dilatancy.plotting import figure_suffix, plot_profiles, save_figure

    suffix = figure_suffix(figure_format)
    out = Path(output)
    written: list[Path] = []
    cases = _figure_cases(figure2_wall_phi, figure2_half_wall_phi, figure3_wall_phi)
    figures = {
        "figure2": (
            cases["figure2"],
            rf"Plane shear without gravity: $W=40$, $\bar\phi=0.585$, $\ell=10$; "
            rf"$\phi_0={figure2_wall_phi:g}$ ($d_w=d_p$), ${figure2_half_wall_phi:g}$ ($d_p/2$)",
        ),
        "figure3": (
            cases["figure3"],
            rf"Plane shear with gravity: $W=23$, $N=23\rho_p g d_p$, $\phi_0={figure3_wall_phi:g}$",
        ),
        "annular": (
            cases["annular"],
            rf"Annular shear: $R_i=20$, $R_o=60$, $\bar\phi=0.585$ (area mean), $\ell=10$, "
            rf"$\phi_0={figure2_wall_phi:g}$; band at the inner wall",
        ),
    }
    for name, (cases, title) in figures.items():
        profiles = {}
        for key, case in cases.items():
            solution = solve_steady(case)
            written.append(solution.write(out / f"{name}_{key}.csv", points=points))
            profiles[key] = solution.to_dataset(points)
        fig = plot_profiles(profiles, LABELS, title, coordinate=solution.coordinate)
        written.append(save_figure(fig, out / f"{name}{suffix}"))
    return written
