"""The result of a plane-shear solve: interpolants of the fields plus convergence data.

Plain arrays live in the solvers; this object is what users handle.  It evaluates the
fields anywhere in ``[0, W]`` and exports them as an :class:`xarray.Dataset`, CSV or
NetCDF, with every input and the solver's convergence information in the attributes.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.io import check_output_file, write_csv, write_netcdf

if TYPE_CHECKING:  # imported where used: a solve needs neither
    import xarray as xr

__all__ = ["CSV_COLUMNS", "PlaneShearSolution", "VelocityMember"]

#: Relative amount by which a requested mid-plane velocity may exceed the admissible
#: range (roundoff of the two extreme members), never more.
RANGE_SLACK = 1e-12


Array = NDArray[np.float64]
Field = Callable[[Array], Array]

#: Columns of the CSV profile format, in order (units in :data:`UNITS`).
CSV_COLUMNS = ["y", "u", "phi", "p_c", "shear_rate", "sigma_yx_over_mu"]
#: Profile file formats by suffix (matched in any case).
PROFILE_FORMATS = {".csv": "csv", ".nc": "netcdf"}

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


@dataclass(frozen=True)
class VelocityMember:
    """One velocity profile ``u = u(0) + c integral_0^y s`` built on a shear-rate shape ``s``.

    Attributes
    ----------
    shape : CollocationSolution
        The shape ``s`` (``u' = c s``).
    wall_velocity : float
        ``u(0)/u_w``, from the slip condition at the moving wall.
    amplitude : float
        ``c``, from the slip conditions.
    """

    shape: Any
    wall_velocity: float
    amplitude: float

    def velocity(self, y: ArrayLike) -> Array:
        """``u/u_w`` at ``y``."""
        return self.wall_velocity + self.amplitude * self.shape.running_integral(y)

    def shear(self, y: ArrayLike) -> Array:
        """``du/dy``."""
        return self.amplitude * self.shape(y)

    def third_derivative(self, y: ArrayLike) -> Array:
        """``d^3u/dy^3 = c s''``."""
        return self.amplitude * self.shape.derivative(y, 2)


@dataclass
class PlaneShearSolution:
    """Steady plane-shear fields from :func:`dilatancy.solve_plane_shear`.

    Attributes
    ----------
    case : PlaneShear
        The parameters solved for.
    phi, p_c : callable
        Volume fraction and critical-state pressure on the deforming layer
        ``[0, case.extent]``, each mapping ``y`` shape (m,) to shape (m,).
    phi_second_derivative : callable
        ``d^2phi/dy^2`` on the layer.
    members : tuple of VelocityMember
        With gravity the one velocity profile; without, the two extreme members of the
        family (all the shear at the moving wall, then at the stationary wall).
    fraction : float
        The selected member is ``fraction * members[0] + (1 - fraction) * members[1]``.
    shear_stress_over_mu : float
        ``sigma_yx / mu = -(mu_w/mu) p_c(0)``, uniform.
    phi_solution : CollocationSolution or None
        The volume-fraction stage's collocation solution (None for constant phi): a
        warm start for nearby solves.
    convergence : dict
        Per stage (``"phi"``, ``"u"``): collocation points, Newton iterations, residual
        and the Chebyshev coefficient tail (relative truncation error estimate).
    """

    case: PlaneShear
    phi: Field
    p_c: Field
    phi_second_derivative: Field
    members: tuple[VelocityMember, ...]
    fraction: float
    shear_stress_over_mu: float
    phi_solution: Any = None
    convergence: dict[str, dict[str, Any]] = field(default_factory=dict)

    def _mix(self, name: str, y: ArrayLike) -> Array:
        first = getattr(self.members[0], name)(y)
        if len(self.members) == 1:
            return first
        t = self.fraction
        return t * first + (1 - t) * getattr(self.members[1], name)(y)

    def _in_layer(self, y: ArrayLike) -> Array:
        """``y`` as an array, checked to lie in the deforming layer ``[0, extent]``."""
        y = np.asarray(y, dtype=float)
        L = self.case.extent
        if not np.all((y >= 0) & (y <= L)):  # also refuses NaN
            raise ParameterError(f"y must be finite and in [0, {L:g}] (the deforming layer)")
        return y

    def velocity(self, y: ArrayLike) -> Array:
        """``u/u_w`` of the selected member at ``y`` (in the layer), shape (m,)."""
        return self._mix("velocity", self._in_layer(y))

    def shear(self, y: ArrayLike) -> Array:
        """``du/dy`` at ``y`` (negative: the moving wall drags to +x), shape (m,)."""
        return self._mix("shear", self._in_layer(y))

    def velocity_third_derivative(self, y: ArrayLike) -> Array:
        """``d^3u/dy^3`` at ``y``: with :meth:`shear`, ``phi`` and
        :attr:`phi_second_derivative` it is what (2.9) needs to evaluate the stress."""
        return self._mix("third_derivative", self._in_layer(y))

    @cached_property
    def extreme_mid_velocities(self) -> tuple[float, float] | None:
        """``u(W/2)/u_w`` of the two extreme members (no gravity; None with gravity):
        all the shear at the moving wall, then at the stationary wall."""
        if len(self.members) == 1:
            return None
        mid = np.array([self.case.gap / 2])
        m_a, m_b = (float(m.velocity(mid)[0]) for m in self.members)
        return m_a, m_b

    @property
    def mid_velocity_range(self) -> tuple[float, float] | None:
        """Admissible ``u(W/2)/u_w`` of the no-gravity family (None with gravity)."""
        ends = self.extreme_mid_velocities
        return None if ends is None else (min(ends), max(ends))

    def fraction_of(self, mid_velocity: float) -> float:
        """The family coordinate ``t`` of the member with ``u(W/2)/u_w = mid_velocity``.

        Raises :class:`ParameterError` outside the admissible range (where the shear
        rate would change sign), with the range in the message.
        """
        if self.extreme_mid_velocities is None:
            raise ParameterError("the velocity is unique with gravity: there is no family")
        m_a, m_b = self.extreme_mid_velocities
        lo, hi = min(m_a, m_b), max(m_a, m_b)
        slack = RANGE_SLACK * max(1.0, hi - lo)
        if not lo - slack <= mid_velocity <= hi + slack:
            raise ParameterError(
                f"mid_velocity must be in [{lo:.6g}, {hi:.6g}] for these parameters "
                f"(outside, the shear rate would change sign in the layer), got {mid_velocity!r}"
            )
        # Within the slack t may leave [0, 1] by roundoff only; it is used as computed.
        return (mid_velocity - m_b) / (m_a - m_b)

    def member(self, fraction: float) -> PlaneShearSolution:
        """Another member of the no-gravity family, ``0 <= fraction <= 1`` (1: all the
        shear at the moving wall), without solving again."""
        if len(self.members) == 1:
            raise ParameterError("the velocity is unique with gravity: there is no family")
        if not 0 <= fraction <= 1:
            raise ParameterError(f"fraction must be in [0, 1], got {fraction!r}")
        m_a, m_b = self.extreme_mid_velocities
        m = fraction * m_a + (1 - fraction) * m_b
        return replace(
            self,
            case=self.case.replace(mid_velocity=float(m)),
            fraction=float(fraction),
        )

    def with_mid_velocity(self, mid_velocity: float) -> PlaneShearSolution:
        """The member with ``u(W/2)/u_w = mid_velocity``, without solving again."""
        t = self.fraction_of(mid_velocity)
        return replace(self, case=self.case.replace(mid_velocity=mid_velocity), fraction=t)

    def summary(self) -> dict[str, float]:
        """Scalar characteristics of the profile (NaN where one does not apply).

        ``slip_moving_wall`` ``1 - u(0)``; ``slip_stationary_wall`` ``u(W)`` (no gravity);
        ``shear_decay_length`` the distance from the moving wall at which the shear rate
        has fallen to 1/e of its value there (``ell sqrt(mu/(mu - mu_w))`` for constant
        phi and a wide gap; NaN if it never does); ``phi_wall`` ``phi(0)``;
        ``phi_centre`` ``phi(W/2)``; ``shear_stress_over_mu`` ``sigma_yx/mu``;
        ``stress_ratio_at_base_over_mu`` ``|sigma_yx/sigma_yy| / mu`` at the stationary
        wall or base (``mu_w/mu`` without gravity).
        """
        W, L = self.case.gap, self.case.extent
        ends = np.array([0.0, L])
        u = self.velocity(ends)
        decay = self._decay_length()
        p_end = float(self.p_c(ends[1:])[0])
        return {
            "slip_moving_wall": float(1.0 - u[0]),
            "slip_stationary_wall": float(u[1]) if not self.case.gravity else np.nan,
            "shear_decay_length": float(decay),
            "phi_wall": float(self.fields(np.array([0.0]))["phi"][0]),
            "phi_centre": float(self.fields(np.array([W / 2]))["phi"][0]),
            "shear_stress_over_mu": self.shear_stress_over_mu,
            "stress_ratio_at_base_over_mu": abs(self.shear_stress_over_mu) / p_end,
        }

    def _decay_length(self) -> float:
        """Where the shear rate first falls to 1/e of its moving-wall value (NaN: never)."""
        L = self.case.extent
        y = np.linspace(0.0, L, 201)
        rate = np.abs(self.shear(y))
        target = rate[0] / np.e
        below = np.flatnonzero(rate <= target)
        if not below.size or below[0] == 0:
            return np.nan
        i = below[0]
        excess = lambda t: abs(float(self.shear(np.array([t]))[0])) - target  # noqa: E731
        from scipy.optimize import brentq

        return float(brentq(excess, y[i - 1], y[i], xtol=1e-12 * L, rtol=1e-14))

    def fields(self, y: ArrayLike) -> dict[str, Array]:
        """Every field at ``y`` (any points in ``[0, W]``), each of shape (m,).

        Below the base ``y_b`` (gravity case) the material is rigid: ``u = 0``,
        ``phi = phi(y_b)``, and ``p_c`` continues with the hydrostatic gradient ``phi``.
        """
        y = np.atleast_1d(np.asarray(y, dtype=float))
        W, L = self.case.gap, self.case.extent
        if not np.all((y >= 0) & (y <= W)):  # also refuses NaN
            raise ParameterError(f"y must be finite and in [0, {W:g}] (the gap)")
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
        import xarray as xr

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

    def write(
        self, path: str | os.PathLike[str], points: int = 201, format: str | None = None
    ) -> Path:
        """Write the profile: ``format`` ``"netcdf"`` or ``"csv"``; by default from the
        suffix of ``path`` (``.nc`` or ``.csv``, any case).

        Raises
        ------
        ParameterError
            For another suffix (without ``format``) or format.
        """
        if format is None:
            format = check_output_file(path, PROFILE_FORMATS)
        if format not in PROFILE_FORMATS.values():
            raise ParameterError(f"format must be one of csv, netcdf, got {format!r}")
        ds = self.to_dataset(points)
        if format == "netcdf":
            return write_netcdf(ds, path)
        return write_csv(ds, path, CSV_COLUMNS)
