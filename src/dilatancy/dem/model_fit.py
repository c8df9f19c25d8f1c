"""The model fitted to a DEM plane-shear run: the options and free parameters of the fit
that docs/validation.md reports, and the fit itself, from a run's small outputs.

A run directory (``dem plane-shear`` after ``dem collect``, or a committed
``docs/data/ps_*``) holds ``profile.csv`` (bin averages with errors), ``summary.json``
(the wall stresses, the measured mean phi, the gap) and, for the fit, ``closure.toml``
(the calibrated closure of its particles at its working pressure).  The fit is the one of
the verdict (bins of the run's width, the model averaged over each): without gravity the
gap and the measured mean phi are the experiment's, and ``slip``, ``friction_ratio``,
``wall_phi``, ``base_phi`` and the member of the family (``mid_velocity``) are free; with
gravity the measured load on the moving wall ``normal_stress`` is given and ``slip``,
``friction_ratio`` and ``wall_phi`` are free.  ``ell`` is 10 (the paper's) or free.
Stresses are never fitted: the model's pressure and ``mu_w/mu`` are predictions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.closure_file import read_closure_file
from dilatancy.dem.lammps import DemError
from dilatancy.errors import ParameterError
from dilatancy.fitting import FitResult, fit_profile, read_profile
from dilatancy.io import read_json

__all__ = ["BIN_WIDTH", "DemRun", "fit_options", "fit_run", "pooled_summary", "read_run"]

Array = NDArray[np.float64]

#: Bin width in d_p of the profiles collected before the bin width was recorded.
BIN_WIDTH = 2.0
#: How far inside the closure's domain a starting wall phi is moved (the DEM's first bin
#: can be looser than phi_min of the calibrated closure).
_INSIDE = 5e-3


@dataclass(frozen=True)
class DemRun:
    """A DEM plane-shear run's small outputs.

    Attributes
    ----------
    directory : Path
    profile : dict of str to ndarray
        ``y, u, phi, u_err, phi_err`` (shape (n,), ``y`` in d_p from the moving wall).
    summary : dict
        ``summary.json``, seeds pooled (:func:`pooled_summary`).
    closure : Path
        Its ``closure.toml``.
    """

    directory: Path
    profile: dict[str, Array]
    summary: dict[str, Any]
    closure: Path

    @property
    def gravity(self) -> bool:
        return bool(self.summary["inputs"]["gravity"])

    @property
    def bin_width(self) -> float:
        """Width of the profile's bins in d_p."""
        return float(self.summary.get("bin_width") or BIN_WIDTH)

    @property
    def label(self) -> str:
        """``d_w = d_p`` or ``d_w = d_p/2`` (the wall roughness), and the state."""
        inputs = self.summary["inputs"]
        d_w = float(inputs["wall_diameter"])
        wall = "d_w = d_p" if d_w == 1 else f"d_w = {d_w:g} d_p"
        if self.gravity:
            state = f"N = {self.summary['top_wall']['normal_stress']:.3g}"
        elif inputs.get("stress_controlled"):
            state = f"stress-controlled, mean phi {self.summary['mean_phi_measured']:.3f}"
        else:
            state = f"fixed gap, mean phi {self.summary['mean_phi_measured']:.3f}"
        return f"{self.directory.name}: {wall}, W = {self.summary['gap']:.1f}, {state}"


def pooled_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """A run's summary, or for seeds combined by ``dem collect`` the per-run values
    averaged (gap, wall stresses, mean phi, local I), steady only if every run was, the
    strain averaged summed."""
    if "per_run" not in summary:
        return summary
    runs = summary["per_run"]

    def mean(key: str, inner: str | None = None) -> float:
        values = [r[key][inner] if inner else r[key] for r in runs]
        return float(sum(values) / len(values))

    walls = {
        wall: {k: mean(wall, k) for k in runs[0][wall] if isinstance(runs[0][wall][k], float)}
        for wall in ("top_wall", "bottom_wall")
    }
    return {
        **summary,
        **walls,
        "gap": mean("gap"),
        "mean_phi_measured": mean("mean_phi_measured"),
        "inertia_number_local_median": mean("inertia_number_local_median"),
        "inertia_number_local_max": max(r["inertia_number_local_max"] for r in runs),
        "steady": all(r["steady"] for r in runs),
        "strain_averaged": float(summary["strain_averaged_total"]),
    }


def read_run(directory: str | Path) -> DemRun:
    """The run in ``directory`` (``profile.csv``, ``summary.json``, ``closure.toml``).

    Raises
    ------
    DemError
        For a directory without these files, or one of another kind of run.
    """
    directory = Path(directory)
    missing = [
        name
        for name in ("profile.csv", "summary.json", "closure.toml")
        if not (directory / name).is_file()
    ]
    if missing:
        raise DemError(
            f"{directory} is not a collected DEM plane-shear run with its closure: it lacks "
            f"{', '.join(missing)} (dem collect writes the profile and summary; closure.toml "
            "is the calibrated closure of its particles)"
        )
    summary = pooled_summary(read_json(directory / "summary.json"))
    if summary.get("flow", "plane-shear") != "plane-shear" or "top_wall" not in summary:
        raise DemError(f"{directory} holds a {summary.get('flow', 'other')} run, not plane shear")
    return DemRun(
        directory, read_profile(directory / "profile.csv"), summary, directory / "closure.toml"
    )


def fit_options(run: DemRun) -> tuple[dict[str, Any], list[str]]:
    """The options (starting values included) and free parameters of the fit of ``run``
    with its calibrated closure and ``ell = 10`` (module docstring).

    The starting wall phi's are the DEM's first and last bins, moved inside the closure's
    domain.
    """
    closure = read_closure_file(run.closure)
    lo = closure.phi_min + _INSIDE
    phi = run.profile["phi"]
    options: dict[str, Any] = {
        "gap": float(run.summary["gap"]),
        "wall_phi": max(float(phi[0]), lo),
        "closure": str(run.closure),
    }
    if run.gravity:
        options["gravity"] = True
        options["normal_stress"] = run.summary["top_wall"]["normal_stress"]
        return options, ["slip", "friction_ratio", "wall_phi"]
    options["mean_phi"] = run.summary["mean_phi_measured"]
    options["base_phi"] = max(float(phi[-1]), lo)
    return options, ["slip", "friction_ratio", "wall_phi", "base_phi", "mid_velocity"]


def fit_run(run: DemRun, ell: float | None = 10.0) -> FitResult:
    """The model fitted to ``run`` (u and phi over their errors, bin-averaged): ``ell``
    in d_p held, or ``None`` to fit it too.

    Raises
    ------
    ParameterError
        For ``ell`` not > 0.
    ConvergenceError
        If the fit fails (the message says where).
    """
    options, free = fit_options(run)
    if ell is None:
        free = [*free, "ell"]
    elif not ell > 0:
        raise ParameterError(f"ell must be > 0 (in d_p) or None (fitted), got {ell!r}")
    else:
        options["ell"] = float(ell)
    return fit_profile(run.profile, options, free, bin_width=run.bin_width)
