"""DEM profiles beside the model fitted to them, in the layout of figures 2 and 3 of
Dsouza & Nott (2020): the ``figures`` command."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEM_FIGURES", "dem_figure_files", "read_dem_runs", "write_dem_figures"]


#: The paper's figures a DEM run can be drawn beside: plane shear without gravity at a
#: fixed gap (figure 2) and with gravity (figure 3).
DEM_FIGURES = ("figure2", "figure3")


def dem_figure_files(
    runs: Mapping[str, Sequence[str | os.PathLike[str]]], figure_format: str = "png"
) -> list[str]:
    """The names of the files :func:`write_dem_figures` writes for ``runs`` (nothing
    read), the figures in ``figure_format`` (``png``, ``pdf`` or ``svg``)."""
    from dilatancy.plotting import figure_suffix

    figure_kind = figure_suffix(figure_format)
    return [
        f"{figure}_dem_{Path(run).name}{suffix}"
        for figure, directories in runs.items()
        for run in directories
        for suffix in (figure_kind, ".json")
    ]


def _fitted_label(fit: Any, ell: float | None) -> str:
    """The legend of a fitted model: its wall parameters and ``ell``, each to the
    significant figures of its error (:func:`dilatancy.plotting.value_with_error`; a value
    at a bound says so), then chi2/dof."""
    from dilatancy.plotting import SYMBOLS, value_with_error

    def shown(name: str) -> str:
        value = fit.values[name]
        if name in fit.at_bound:
            return f"{SYMBOLS[name.replace('-', '_')]} = {value:.2g} (at its bound)"
        error = fit.stderr.get(name)
        return f"{SYMBOLS[name.replace('-', '_')]} = {value_with_error(value, error)}"

    parts = [shown("slip"), shown("friction_ratio")]
    parts.append(shown("ell") + " fitted" if ell is None else rf"$\ell/d_p$ = {ell:g}")
    return ", ".join(parts) + rf"; $\chi^2$/dof = {fit.chi2 / fit.dof:.3g}"


def read_dem_runs(runs: Mapping[str, Sequence[str | os.PathLike[str]]]) -> dict[tuple, Any]:
    """The runs of :func:`write_dem_figures` by ``(figure, run name)``, read and checked.

    Raises
    ------
    ParameterError
        For a figure name other than those of :data:`DEM_FIGURES`, or a run without
        gravity given for figure 3 (or with gravity for figure 2).
    DemError
        For a directory that is not a collected run with its closure.
    """
    from dilatancy.dem.model_fit import read_run
    from dilatancy.errors import ParameterError

    loaded = {}
    for figure, directories in runs.items():
        if figure not in DEM_FIGURES:
            raise ParameterError(f"figure must be one of {', '.join(DEM_FIGURES)}, got {figure!r}")
        for directory in directories:
            run = read_run(directory)
            if run.gravity != (figure == "figure3"):
                wanted = "with" if figure == "figure3" else "without"
                raise ParameterError(
                    f"{figure} is plane shear {wanted} gravity; the run {directory} is not"
                )
            loaded[figure, run.directory.name] = run
    return loaded


def write_dem_figures(
    output: str | os.PathLike[str],
    runs: Mapping[str, Sequence[str | os.PathLike[str]]],
    points: int = 201,
    progress: Callable[[str], None] | None = None,
    figure_format: str = "png",
) -> list[Path]:
    """DEM profiles beside the model fitted to them, in the layout of the paper's figures
    (phi and u against ``y``).

    Parameters
    ----------
    output : path
        Directory for ``<figure>_dem_<run>.png`` (or ``.pdf``, ``.svg``) and
        ``<figure>_dem_<run>.json`` (the fits).
    runs : mapping
        ``"figure2"`` (fixed gap or stress-controlled, no gravity) and/or ``"figure3"``
        (gravity) -> run directories (:func:`dilatancy.dem.model_fit.read_run`).
    points : int
        Points of each model curve over the gap.
    progress : callable, optional
        Called with a line before each fit.
    figure_format : str
        ``png``, ``pdf`` or ``svg``.

    Each run is fitted twice (:func:`dilatancy.dem.model_fit.fit_run`): with ``ell = 10``,
    as in the paper, and with ``ell`` free.

    Returns the paths written.

    Raises
    ------
    ParameterError, DemError
        As :func:`read_dem_runs`, or for an unknown ``figure_format``, before any fit.
    """
    from dilatancy.conventions import provenance
    from dilatancy.dem.model_fit import fit_run
    from dilatancy.io import write_json
    from dilatancy.plotting import figure_suffix, plot_comparison, save_figure

    suffix = figure_suffix(figure_format)
    out = Path(output)
    written: list[Path] = []
    for (figure, name), run in read_dem_runs(runs).items():
        y = np.linspace(0.0, float(run.summary["gap"]), points)
        curves: dict[str, Any] = {}
        fits = {}
        for ell in (10.0, None):
            key = "ell = 10" if ell else "ell free"
            if progress is not None:
                progress(f"fitting the model ({key}) to {run.directory}")
            fit = fit_run(run, ell)
            fits[key] = fit.to_json()
            curves[_fitted_label(fit, ell)] = {"y": y, **fit.solution.fields(y)}
        title = f"{run.label}; the model fitted to u and phi (bins of {run.bin_width:g} d_p)"
        written.append(
            save_figure(
                plot_comparison(run.profile, curves, title), out / f"{figure}_dem_{name}{suffix}"
            )
        )
        written.append(
            write_json(
                {
                    "provenance": provenance(
                        "write_dem_figures",
                        {"run": str(run.directory), "bin_width": run.bin_width, "figure": figure},
                    ),
                    "run": run.directory.name,
                    "fits": fits,
                },
                out / f"{figure}_dem_{name}.json",
            )
        )
    return written
