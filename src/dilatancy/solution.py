"""The result of a plane-shear solve: interpolants of the fields plus convergence data.

Plain arrays live in the solvers; this object is what users handle.  It evaluates the
fields anywhere in ``[0, W]`` and exports them as an :class:`xarray.Dataset`, CSV or
NetCDF, with every input and the solver's convergence information in the attributes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.io import write_csv, write_netcdf

__all__ = ["CSV_COLUMNS", "PlaneShearSolution"]

Array = NDArray[np.float64]
Field = Callable[[Array], Array]

#: Columns of the CSV profile format, in order (units in :data:`UNITS`).
CSV_COLUMNS = ["y", "u", "phi", "p_c", "shear_rate", "sigma_yx_over_mu"]

UNITS = {
    "y": "d_p",
    "u": "u_w",
    "phi": "1",
    "p_c": "rho_p g d_p",
    "shear_rate": "u_w / d_p",
    "sigma_yx_over_mu": "rho_p g d_p",
}

DESCRIPTIONS = {
    "y": "distance from the moving wall",
    "u": "streamwise velocity u_x",
    "phi": "particle volume fraction",
    "p_c": "critical-state pressure (= -sigma_yy; below y_b the hydrostatic normal stress)",
    "shear_rate": "shear rate |du/dy|",
    "sigma_yx_over_mu": "shear stress sigma_yx divided by the material friction mu "
    "(only mu_w/mu enters the model)",
}


@dataclass
class PlaneShearSolution:
    """Steady plane-shear fields from :func:`dilatancy.solve_plane_shear`.

    Attributes
    ----------
    case : PlaneShear
        The parameters solved for.
    velocity, shear, phi, p_c : callable
        Field interpolants on the deforming layer ``[0, case.extent]``: ``u/u_w``,
        ``du/dy``, ``phi`` and ``p_c``, each mapping ``y`` shape (m,) to shape (m,).
    shear_stress_over_mu : float
        ``sigma_yx / mu = -(mu_w/mu) p_c(0)``, uniform.
    mid_velocity_range : (float, float) or None
        Admissible ``u(W/2)/u_w`` of the no-gravity family (None with gravity).
    phi_solution : CollocationSolution or None
        The volume-fraction stage's collocation solution (None for constant phi): a
        warm start for nearby solves.
    velocity_third_derivative, phi_second_derivative : callable
        ``d^3u/dy^3`` and ``d^2phi/dy^2`` on the layer: with the fields above they are
        what the non-local stress (2.9) needs, e.g. to check the solution with
        :func:`dilatancy.rheology.nonlocal_stress`.
    convergence : dict
        Per stage (``"phi"``, ``"u"``): collocation points, Newton iterations, residual
        and the Chebyshev coefficient tail (relative truncation error estimate).
    """

    case: PlaneShear
    velocity: Field
    shear: Field
    phi: Field
    p_c: Field
    shear_stress_over_mu: float
    mid_velocity_range: tuple[float, float] | None
    velocity_third_derivative: Field
    phi_second_derivative: Field
    phi_solution: Any = None
    convergence: dict[str, dict[str, Any]] = field(default_factory=dict)

    def fields(self, y: ArrayLike) -> dict[str, Array]:
        """Every field at ``y`` (any points in ``[0, W]``), each of shape (m,).

        Below the base ``y_b`` (gravity case) the material is rigid: ``u = 0``,
        ``phi = phi(y_b)``, and ``p_c`` continues with the hydrostatic gradient ``phi``.
        """
        y = np.atleast_1d(np.asarray(y, dtype=float))
        W, L = self.case.gap, self.case.extent
        if np.any((y < 0) | (y > W)):
            raise ParameterError(f"y must be in [0, {W:g}] (the gap)")
        inside = y <= L
        yi = y[inside]
        out = {name: np.zeros_like(y) for name in CSV_COLUMNS}
        out["y"] = y
        out["u"][inside] = self.velocity(yi)
        out["shear_rate"][inside] = np.abs(self.shear(yi))
        out["phi"][inside] = self.phi(yi)
        out["p_c"][inside] = self.p_c(yi)
        if not np.all(inside):
            end = np.array([L])
            phi_b, p_b = self.phi(end)[0], self.p_c(end)[0]
            out["phi"][~inside] = phi_b
            out["p_c"][~inside] = p_b + phi_b * (y[~inside] - L)
        out["sigma_yx_over_mu"] = np.full_like(y, self.shear_stress_over_mu)
        return out

    def to_dataset(self, points: int = 201) -> xr.Dataset:
        """The fields on ``points`` uniform points from 0 to W inclusive, as a Dataset."""
        if int(points) != points or points < 2:
            raise ParameterError(f"points must be an integer >= 2, got {points!r}")
        y = np.linspace(0.0, self.case.gap, int(points))
        values = self.fields(y)
        data = {
            name: ("y", values[name], {"units": UNITS[name], "long_name": DESCRIPTIONS[name]})
            for name in CSV_COLUMNS
            if name != "y"
        }
        ds = xr.Dataset(
            data, coords={"y": ("y", y, {"units": "d_p", "long_name": DESCRIPTIONS["y"]})}
        )
        ds.attrs.update(self.case.inputs())
        ds.attrs["model"] = "Dsouza & Nott (2020) non-local critical-state model with dilatancy"
        if self.mid_velocity_range is not None:
            ds.attrs["mid_velocity_min"], ds.attrs["mid_velocity_max"] = self.mid_velocity_range
        for stage, info in self.convergence.items():
            for key, value in info.items():
                ds.attrs[f"{stage}_{key}"] = value
        return ds

    def write(self, path: str | os.PathLike[str], points: int = 201) -> Path:
        """Write the profile: NetCDF for a ``.nc`` name, plain CSV otherwise."""
        ds = self.to_dataset(points)
        if str(path).endswith(".nc"):
            return write_netcdf(ds, path)
        return write_csv(ds, path, CSV_COLUMNS)
