"""The fields of a solved Couette cell: evaluation anywhere, a gridded Dataset, NetCDF."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.fem.cell import CouetteCell
from dilatancy.io import check_output_file, write_netcdf

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["CouetteCellSolution", "SecondaryFlowSolution"]

Array = NDArray[np.float64]

#: The title of the NetCDF file of a cell.
TITLE = "axisymmetric Couette cell: fields on a uniform (r, z) grid"

#: The gridded fields: name -> (units, long name).
VARIABLES: dict[str, tuple[str, str]] = {
    "u_r": ("u_w", "radial velocity (meridional flow)"),
    "u_theta": ("u_w", "azimuthal velocity (swirl)"),
    "u_z": ("u_w", "vertical velocity (meridional flow)"),
    "phi": ("1", "solid volume fraction"),
    "p": ("rho_p g d_p", "pressure p = -tr(sigma)/3"),
    "p_c": ("rho_p g d_p", "critical-state pressure (2.9b)"),
    "shear_rate": ("u_w/d_p", "shear rate gdot = sqrt(2 D':D') of the projected strain rate S"),
    "streamfunction": (
        "u_w d_p^2",
        "Stokes stream function of the meridional mass flux (r phi u_z = d psi/dr, "
        "r phi u_r = -d psi/dz), zero on the inner cylinder",
    ),
}
#: Stresses are in ``rho_p g d_p`` with gravity, in the closure's unit without.


@dataclass(frozen=True, eq=False)
class CouetteCellSolution:
    """A solved Couette cell (from :func:`dilatancy.fem.solve_couette_cell`).

    Attributes
    ----------
    case : CouetteCell
        The inputs.
    mesh : ngsolve.Mesh
        The meridional mesh.
    state : ngsolve.GridFunction
        The swirl block: ``u_theta, S_rt, S_tz, Lam_rt, Lam_tz`` and the wall multipliers.
    traction : ngsolve.GridFunction
        The shear traction over ``mu`` of the Dirichlet walls (outer cylinder: ``sigma_rt``;
        rigid base: ``sigma_tz``), the weak reaction of the momentum residual (meaningful
        on those walls only).
    phi_field : ngsolve.GridFunction or None
        ``phi(r)`` for variable phi (None: uniform).
    critical_pressure : float or None
        The uniform ``p_c = P`` without gravity (None with gravity: hydrostatic).
    history : tuple of dict
        One record per Newton step (stage, iteration, relative increment, residual, step,
        seconds, eps).
    mesh_info : dict
        Resolution, elements in r and z, orders, degrees of freedom, grading.
    eps : float
        The final regularisation of ``gdot``, relative to ``u_w/d_p``.
    seconds : float
        Wall time of the solve.
    """

    case: CouetteCell
    mesh: Any
    state: Any
    traction: Any
    phi_field: Any
    critical_pressure: float | None
    history: tuple[dict[str, Any], ...]
    mesh_info: dict[str, Any]
    eps: float
    seconds: float

    #: The meridional flow is not computed: it vanishes exactly in the cases accepted.
    SECONDARY_FLOW: ClassVar[str] = (
        "none: u_r = u_z = 0 is exact for this case (no gravity, or uniform phi; MODEL.md 10.1)"
    )

    # ------------------------------------------------------------------ evaluation
    def _points(self, r: ArrayLike, z: ArrayLike) -> tuple[Array, Array, Any]:
        r, z = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(z, dtype=float))
        case, tol = self.case, 1e-9 * self.case.outer_radius
        inside = (
            (r >= case.inner_radius - tol)
            & (r <= case.outer_radius + tol)
            & (z >= -tol)
            & (z <= case.height + tol)
        )
        if not np.all(inside):
            raise ParameterError(
                f"points must lie in the cell, r in [{case.inner_radius:g}, "
                f"{case.outer_radius:g}] and z in [0, {case.height:g}]"
            )
        rr = np.clip(r, case.inner_radius, case.outer_radius).ravel()
        zz = np.clip(z, 0.0, case.height).ravel()
        return r, z, self.mesh(rr, zz)

    def _evaluate(self, field: Any, points: Any, shape: tuple[int, ...]) -> Array:
        return np.asarray(field(points), dtype=float).reshape(shape)

    def fields(self, r: ArrayLike, z: ArrayLike) -> dict[str, Array]:
        """Every field of :data:`VARIABLES` at the points ``(r, z)`` (broadcast together),
        each of the broadcast shape; ``r`` and ``z`` in ``d_p``."""
        import ngsolve as ng

        r, z, points = self._points(r, z)
        shape = r.shape
        case = self.case
        w, a, c = (self.state.components[k] for k in range(3))
        if case.gravity:
            p = case.normal_stress + case.uniform_phi * (case.height - z)
        else:
            p = np.full(shape, float(self.critical_pressure))
        if self.phi_field is None:
            phi = np.full(shape, float(case.uniform_phi))
        else:
            phi = self._evaluate(self.phi_field, points, shape)
        zero = np.zeros(shape)
        return {
            "r": r,
            "z": z,
            "u_r": zero,
            "u_theta": self._evaluate(w, points, shape),
            "u_z": zero.copy(),
            "phi": phi,
            "p": p,
            "p_c": p.copy(),
            "shear_rate": self._evaluate(2 * ng.sqrt(a * a + c * c), points, shape),
            "streamfunction": zero.copy(),
        }

    def _pressure(self, z: Array) -> Array:
        case = self.case
        if case.gravity:
            return case.normal_stress + case.uniform_phi * (case.height - z)
        return np.full(z.shape, float(self.critical_pressure))

    def torque_over_mu(self, z: ArrayLike) -> Array:
        """Torque per unit height over ``2 pi mu`` on the inner cylinder at height ``z``
        (``d_p``), shaped as ``z``: ``(mu_w/mu) p(z) R_i^2``, the friction (3.2b) that the
        moving wall carries (imposed, not an outcome)."""
        z = np.asarray(z, dtype=float)
        return self.case.friction_ratio * self._pressure(z) * self.case.inner_radius**2

    def outer_torque_over_mu(self, z: ArrayLike) -> Array:
        """Torque per unit height over ``2 pi mu`` that the fixed outer cylinder carries at
        height ``z``: ``-R_o^2 sigma_rtheta(R_o, z)/mu`` (positive), from the weak wall
        traction; shaped as ``z``.  Without a rigid base it equals :meth:`torque_over_mu`
        at every height (each horizontal slice is in balance).

        NaN with a rigid base: the discrete stress there carries a spurious mode, a torque
        couple between the outer wall and the base that does no work on any admissible
        velocity (so the velocity converges at its order, docs/couette_cell.md) but gives
        each wall's reaction an arbitrary part (1e7-1e9 against ~1e3 in the documented
        cell); only their sum is determined, :meth:`fixed_walls_torque_over_mu`.
        """
        z = np.asarray(z, dtype=float)
        case = self.case
        if case.base == "rigid":
            self._points(np.full(z.shape, case.outer_radius), z)
            return np.full(z.shape, np.nan)
        _, _, points = self._points(np.full(z.shape, case.outer_radius), z)
        return -(case.outer_radius**2) * self._evaluate(self.traction, points, z.shape)

    def base_torque_over_mu(self) -> float:
        """Torque over ``2 pi mu`` the base carries: 0 for a frictionless base; NaN for a
        rigid one (not determined apart from the outer wall's, see
        :meth:`outer_torque_over_mu`)."""
        return 0.0 if self.case.base != "rigid" else math.nan

    def inner_torque_total_over_mu(self) -> float:
        """The torque over ``2 pi mu`` the inner cylinder puts in over the fill height,
        ``int_0^H torque_over_mu dz`` (friction (3.2b)), in ``rho_p g d_p^4``."""
        case, H = self.case, self.case.height
        if case.gravity:  # int_0^H (N + phi (H - z)) dz
            load = case.normal_stress * H + case.uniform_phi * H**2 / 2
        else:
            load = float(self.critical_pressure) * H
        return float(case.friction_ratio * case.inner_radius**2 * load)

    def fixed_walls_torque_over_mu(self) -> float:
        """The torque over ``2 pi mu`` the fixed walls carry together (outer cylinder and,
        if rigid, the base), from their weak tractions: ``-R_o^2 int t_rt dz - int t_tz
        r^2 dr``.  Steady angular momentum: equal to :meth:`inner_torque_total_over_mu`
        (to the Newton tolerance: ``v = r``, a rigid rotation, does no work on the stress,
        so the reactions balance the friction exactly)."""
        import ngsolve as ng

        case, mesh, t = self.case, self.mesh, self.traction
        order = 2 * self.mesh_info["order"] + 2
        right, bottom = mesh.Boundaries("right"), mesh.Boundaries("bottom")
        total = -(case.outer_radius**2) * ng.Integrate(
            t, mesh, ng.BND, definedon=right, order=order
        )
        if case.base == "rigid":
            total -= ng.Integrate(t * ng.x**2, mesh, ng.BND, definedon=bottom, order=order)
        return float(total)

    def surface_elevation(self, r: ArrayLike) -> Array:
        """The elevation ``h(r)`` (``d_p``) of a free surface above ``z = H``, to first
        order (:meth:`SecondaryFlowSolution.surface_elevation`): zero for the swirl alone,
        whose ``-sigma_zz = p = N`` on the whole top (``sigma'_zz = 0``).  Same shape as
        ``r``."""
        return np.zeros_like(np.asarray(r, dtype=float))

    def surface_elevation_max_abs(self) -> float:
        """The largest ``|h|`` of :meth:`surface_elevation` over the top: zero for the swirl
        alone."""
        return 0.0

    def newton_steps(self) -> int:
        """Newton steps over all stages."""
        return len(self.history)

    # ------------------------------------------------------------------ output
    def to_dataset(self, points: tuple[int, int] = (81, 81)) -> xr.Dataset:
        """The fields on a uniform ``(r, z)`` grid of ``points = (n_r, n_z)`` (walls
        included), dims ``(z, r)``; ``torque_over_mu`` on ``z``; every input, the Newton
        history, the mesh and ``eps`` in the attributes."""
        import xarray as xr

        try:
            n_r, n_z = (int(n) for n in points)
        except (TypeError, ValueError):
            raise ParameterError(
                f"points must be two integers (n_r, n_z), got {points!r}"
            ) from None
        if not (2 <= n_r <= 2001 and 2 <= n_z <= 2001):
            raise ParameterError(f"points must be two integers in [2, 2001], got {points!r}")
        case = self.case
        r = np.linspace(case.inner_radius, case.outer_radius, n_r)
        z = np.linspace(0.0, case.height, n_z)
        values = self.fields(r[None, :], z[:, None])
        data = {
            name: (("z", "r"), values[name], {"units": units, "long_name": text})
            for name, (units, text) in VARIABLES.items()
        }
        data["torque_over_mu"] = (
            ("z",),
            self.torque_over_mu(z),
            {
                "units": "rho_p g d_p^3",
                "long_name": "torque per unit height / (2 pi mu) on the inner cylinder "
                "(friction (3.2b), imposed)",
            },
        )
        data["outer_torque_over_mu"] = (
            ("z",),
            self.outer_torque_over_mu(z),
            {
                "units": "rho_p g d_p^3",
                "long_name": "torque per unit height / (2 pi mu) on the outer cylinder "
                "(weak wall traction)",
            },
        )
        if case.top == "free-surface":
            h = self.surface_elevation(r)
            data["surface_elevation"] = (
                ("r",),
                h,
                {
                    "units": "d_p",
                    "long_name": "elevation of the free surface above z = H (first order: "
                    "(-sigma_zz(r, H) - N) / phi(r, H))",
                },
            )
        ds = xr.Dataset(
            data,
            coords={
                "r": ("r", r, {"units": "d_p", "long_name": "distance from the axis"}),
                "z": ("z", z, {"units": "d_p", "long_name": "height above the base"}),
            },
        )
        ds.attrs.update(case.inputs())
        ds.attrs.update({f"mesh_{k}": v for k, v in self.mesh_info.items()})
        ds.attrs["eps"] = self.eps
        ds.attrs["eps_meaning"] = "gdot_eps = sqrt(2 S:S + (eps u_w/d_p)^2)"
        ds.attrs["newton_history"] = list(self.history)
        ds.attrs["newton_steps"] = self.newton_steps()
        ds.attrs["seconds"] = round(self.seconds, 2)
        ds.attrs["secondary_flow"] = self.SECONDARY_FLOW
        ds.attrs["base_torque_over_mu"] = self.base_torque_over_mu()
        ds.attrs["inner_torque_total_over_mu"] = self.inner_torque_total_over_mu()
        ds.attrs["fixed_walls_torque_total_over_mu"] = self.fixed_walls_torque_over_mu()
        if self.critical_pressure is not None:
            ds.attrs["critical_pressure"] = self.critical_pressure
        if case.top == "free-surface":
            ds.attrs["surface_elevation_max_abs"] = self.surface_elevation_max_abs()
        return ds

    def write(self, path: str | os.PathLike[str], points: tuple[int, int] = (81, 81)) -> Path:
        """Write :meth:`to_dataset` as NetCDF (``.nc``), atomically."""
        check_output_file(path, {".nc": "netcdf"})
        return write_netcdf(
            self.to_dataset(points),
            path,
            TITLE,
            "CouetteCellSolution.write",
        )


def _gauss(a: Array, b: Array, n: int = 8) -> tuple[Array, Array]:
    """Gauss-Legendre points and weights of ``n`` points on each interval ``[a_j, b_j]``:
    arrays of shape ``(len(a), n)``."""
    x, w = np.polynomial.legendre.leggauss(n)
    half = 0.5 * (np.asarray(b) - np.asarray(a))[:, None]
    return half * x[None, :] + 0.5 * (np.asarray(a) + np.asarray(b))[:, None], half * w[None, :]


@dataclass(frozen=True, eq=False)
class SecondaryFlowSolution(CouetteCellSolution):
    """A Couette cell solved with its secondary flow (gravity with variable phi,
    :mod:`dilatancy.fem.meridional`): every field is a component of ``state``.

    Attributes
    ----------
    field_names : tuple of str
        The components of ``state`` (:data:`dilatancy.fem.meridional.FIELDS`).
    radial_nodes : tuple of float
        The mesh's radial element boundaries, ``d_p`` (the stream function is integrated
        element by element, exactly for the polynomial fields).

    Notes
    -----
    The other attributes are those of :class:`CouetteCellSolution`; ``traction`` is the
    reaction of the coupled momentum residual in its ``u_theta`` rows, over ``mu``.
    """

    field_names: tuple[str, ...] = ()
    radial_nodes: tuple[float, ...] = ()

    SECONDARY_FLOW: ClassVar[str] = (
        "computed: gravity with variable phi drives u_r, u_z (MODEL.md 10.1, 10.3); the lid "
        "holds the mean normal traction at N, the mass is free"
    )

    def component(self, name: str) -> Any:
        """The field ``name`` of :data:`~dilatancy.fem.meridional.FIELDS`, an NGSolve
        GridFunction."""
        return self.state.components[self.field_names.index(name)]

    def fields(self, r: ArrayLike, z: ArrayLike) -> dict[str, Array]:
        """Every field of :data:`VARIABLES` at the points ``(r, z)`` (broadcast together),
        each of the broadcast shape; ``r`` and ``z`` in ``d_p``."""
        r, z, points = self._points(r, z)
        shape = r.shape
        out = {"r": r, "z": z}
        for name in ("u_r", "u_theta", "u_z", "phi", "p", "p_c"):
            out[name] = self._evaluate(self.component(name), points, shape)
        out["shear_rate"] = self._evaluate(self.shear_rate_expression(), points, shape)
        out["streamfunction"] = self.streamfunction(r, z)
        return out

    def shear_rate_expression(self) -> Any:
        """``gdot = sqrt(2 S:S)`` of the projected strain rate (``S_zz = -S_rr - S_tt``)."""
        import ngsolve as ng

        c = {k: self.component(f"S_{k}") for k in ("rr", "tt", "rt", "rz", "tz")}
        SS = (
            c["rr"] ** 2
            + c["tt"] ** 2
            + (c["rr"] + c["tt"]) ** 2
            + 2 * (c["rt"] ** 2 + c["rz"] ** 2 + c["tz"] ** 2)
        )
        return ng.sqrt(2 * SS)

    def _mass_flux(self, r: Array, z: Array) -> Array:
        """``r phi u_z`` at the points ``(r, z)`` (flat arrays)."""
        points = self.mesh(r.ravel(), z.ravel())
        values = self._evaluate(self.component("u_z") * self.component("phi"), points, r.shape)
        return r * values

    def streamfunction(self, r: ArrayLike, z: ArrayLike) -> Array:
        """``psi(r, z) = int_(R_i)^r r' phi u_z dr'`` (``d_p``, ``u_w d_p^2``), broadcast
        shape: Gauss quadrature on the radial elements split at the points, exact for the
        polynomial fields.  ``psi`` vanishes on the inner cylinder, and on the outer one
        to the discretisation error of the mass balance (:meth:`mass_defect`)."""
        r, z, _ = self._points(r, z)
        case = self.case
        r = np.clip(r, case.inner_radius, case.outer_radius)  # points on the walls, to round-off
        z = np.clip(z, 0.0, case.height)
        out = np.empty(r.shape)
        nodes = np.asarray(self.radial_nodes)
        flat_r, flat_z, flat_out = r.ravel(), z.ravel(), out.reshape(-1)
        for height in np.unique(flat_z):
            here = flat_z == height
            edges = np.union1d(nodes, flat_r[here])
            x, w = _gauss(edges[:-1], edges[1:])
            flux = self._mass_flux(x.ravel(), np.full(x.size, height)).reshape(x.shape)
            psi = np.concatenate([[0.0], np.cumsum(np.sum(flux * w, axis=1))])
            flat_out[here] = np.interp(flat_r[here], edges, psi)  # at the edges: exact
        return out

    def mass_defect(self, heights: int = 41) -> float:
        """``max_z |psi(R_o, z)|``: the net mass flux through horizontal slices, zero in
        the continuum (``div(phi u) = 0`` with impermeable walls); ``u_w d_p^2``."""
        z = np.linspace(0.0, self.case.height, heights)
        return float(
            np.max(np.abs(self.streamfunction(np.full(z.shape, self.case.outer_radius), z)))
        )

    def torque_over_mu(self, z: ArrayLike) -> Array:
        """Torque per unit height over ``2 pi mu`` on the inner cylinder at height ``z``,
        shaped as ``z``: ``t_theta R_i^2 / mu``, the friction (3.2b) as the form imposes it
        (:func:`~dilatancy.fem.meridional.inner_wall_friction`: ``mu_w N_n`` along the slip,
        ``N_n = p - mu Lam_rr``)."""
        from dilatancy.fem.meridional import inner_wall_friction

        z = np.asarray(z, dtype=float)
        case = self.case
        _, _, points = self._points(np.full(z.shape, case.inner_radius), z)
        names = ("u_theta", "u_z", "p", "Lam_rr")
        t_theta, _ = inner_wall_friction({n: self.component(n) for n in names}, case)
        return self._evaluate(t_theta, points, z.shape) * case.inner_radius**2 / case.friction

    def outer_torque_over_mu(self, z: ArrayLike) -> Array:
        """NaN, shaped as ``z``: with the meridional flow the weak reaction of the
        ``u_theta`` rows, projected on the outer wall's trace space, is not a usable
        torque per height on the meshes of the documentation (it swings to +-5 times the
        inner wall's torque near the lid and the base at 4 x 4 elements); only its total
        is used, :meth:`fixed_walls_torque_over_mu`, which balances the inner wall's torque
        to round-off."""
        z = np.asarray(z, dtype=float)
        self._points(np.full(z.shape, self.case.outer_radius), z)
        return np.full(z.shape, np.nan)

    def inner_torque_total_over_mu(self) -> float:
        """``int_0^H torque_over_mu dz`` by Gauss quadrature (8 points) on the mesh's rows,
        in ``rho_p g d_p^4``."""
        n_z = self.mesh_info["elements_z"]
        edges = np.linspace(0.0, self.case.height, n_z + 1)
        x, w = _gauss(edges[:-1], edges[1:])
        return float(np.sum(self.torque_over_mu(x.ravel()) * w.ravel()))

    def _on_top(self, r: Array) -> dict[str, Array]:
        """``p``, phi and ``-sigma_zz`` (:func:`~dilatancy.fem.meridional.top_normal_stress`)
        at the radii ``r`` of the top."""
        from dilatancy.fem.meridional import top_normal_stress

        case = self.case
        _, _, points = self._points(r, np.full(r.shape, case.height))
        names = ("p", "phi", "Lam_rr", "Lam_tt")
        fields = {name: self.component(name) for name in names}
        return {
            "p": self._evaluate(fields["p"], points, r.shape),
            "phi": self._evaluate(fields["phi"], points, r.shape),
            "normal_stress": self._evaluate(top_normal_stress(fields, case), points, r.shape),
        }

    def lid_means(self) -> dict[str, float]:
        """Means over the lid weighted by ``r``: ``p`` and ``-sigma_zz = p + mu (Lam_rr +
        Lam_tt)`` (the load condition holds the latter at ``N``)."""
        x, w = _gauss(np.asarray(self.radial_nodes[:-1]), np.asarray(self.radial_nodes[1:]))
        r, weight = x.ravel(), (x * w).ravel()
        top = self._on_top(r)
        total = np.sum(weight)
        return {
            "p": float(np.sum(top["p"] * weight) / total),
            "normal_stress": float(np.sum(top["normal_stress"] * weight) / total),
        }

    def surface_elevation(self, r: ArrayLike) -> Array:
        """The elevation ``h(r)`` (``d_p``) of a free surface above ``z = H``, to first
        order: ``-sigma_zz(r, H + h) = N`` with ``d(-sigma_zz)/dz = -phi`` gives
        ``h = (-sigma_zz(r, H) - N) / phi(r, H)``; the load condition makes its
        phi-weighted mean ``int phi h r dr`` zero (the mass is kept).  Same shape as ``r``."""
        r = np.asarray(r, dtype=float)
        top = self._on_top(r.ravel())
        h = (top["normal_stress"] - self.case.normal_stress) / top["phi"]
        return h.reshape(r.shape)

    def surface_elevation_max_abs(self) -> float:
        """The largest ``|h|`` of :meth:`surface_elevation` over the top, at the Gauss points
        of the mesh's radial elements and at the two walls (not on the output grid, so
        that it does not depend on ``points``), in ``d_p``."""
        nodes = np.asarray(self.radial_nodes)
        x, _ = _gauss(nodes[:-1], nodes[1:])
        r = np.concatenate([nodes[:1], x.ravel(), nodes[-1:]])
        return float(np.max(np.abs(self.surface_elevation(r))))

    def mean_phi(self) -> float:
        """The volume mean of phi, ``int phi r / int r`` (the mass over the volume)."""
        import ngsolve as ng

        order = 2 * self.mesh_info["order"] + 2
        phi = self.component("phi")
        return float(
            ng.Integrate(phi * ng.x, self.mesh, order=order)
            / ng.Integrate(ng.CoefficientFunction(1.0) * ng.x, self.mesh, order=order)
        )

    def vortex(self, points: tuple[int, int] = (161, 81)) -> dict[str, float]:
        """The measures of the meridional flow.

        ``psi_extremum`` (``u_w d_p^2``) and its place ``psi_extremum_r``, ``_z`` (``d_p``):
        the extremum of the stream function, from the largest ``|psi|`` on a grid of
        ``points = (n_r, n_z)`` refined by Nelder-Mead; ``mid_height_flux``: the upward
        mass flux at mid-height, ``max_r |psi(r, H/2)|`` with its sign (refined by a
        bounded search); ``meridional_speed_rms`` (``u_w``):
        ``U_m = (int phi (u_r^2 + u_z^2) r / int r)^(1/2)``, weighted by phi and divided by
        the volume.
        """
        import ngsolve as ng
        from scipy.optimize import minimize, minimize_scalar

        case = self.case
        r = np.linspace(case.inner_radius, case.outer_radius, points[0])
        z = np.linspace(0.0, case.height, points[1])
        psi = self.streamfunction(r[None, :], z[:, None])
        j = np.unravel_index(int(np.argmax(np.abs(psi))), psi.shape)
        sign = float(np.sign(psi[j])) or 1.0
        box = [(case.inner_radius, case.outer_radius), (0.0, case.height)]
        best = minimize(
            lambda x: -sign * float(self.streamfunction(x[0], x[1])),
            x0=[r[j[1]], z[j[0]]],
            method="Nelder-Mead",
            bounds=box,
            options={"xatol": 1e-6, "fatol": 1e-16, "maxiter": 400},
        )
        mid = self.streamfunction(r, np.full(r.size, 0.5 * case.height))
        k = int(np.argmax(np.abs(mid)))
        lo, hi = r[max(k - 1, 0)], r[min(k + 1, r.size - 1)]
        mid_sign = float(np.sign(mid[k])) or 1.0
        flux = minimize_scalar(
            lambda x: -mid_sign * float(self.streamfunction(x, 0.5 * case.height)),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-9},
        )
        order = 3 * self.mesh_info["order"] + 2
        u_r, u_z, phi = (self.component(n) for n in ("u_r", "u_z", "phi"))
        volume = ng.Integrate(ng.CoefficientFunction(1.0) * ng.x, self.mesh, order=order)
        speed = ng.Integrate(phi * (u_r**2 + u_z**2) * ng.x, self.mesh, order=order)
        return {
            "psi_extremum": -sign * float(best.fun),
            "psi_extremum_r": float(best.x[0]),
            "psi_extremum_z": float(best.x[1]),
            "mid_height_flux": -mid_sign * float(flux.fun),
            "meridional_speed_rms": math.sqrt(max(float(speed / volume), 0.0)),
        }

    def to_dataset(self, points: tuple[int, int] = (81, 81)) -> xr.Dataset:
        """As :meth:`CouetteCellSolution.to_dataset`, with the secondary flow's measures in
        the attributes: the vortex (:meth:`vortex`), the mass defect, the mean phi and the
        lid's means."""
        ds = super().to_dataset(points)
        ds.attrs.update(self.vortex())
        ds.attrs["mass_defect"] = self.mass_defect()
        ds.attrs["mean_phi_solved"] = self.mean_phi()
        lid = self.lid_means()
        ds.attrs["lid_mean_p"] = lid["p"]
        ds.attrs["lid_mean_normal_stress"] = lid["normal_stress"]
        ds.attrs["radial_nodes"] = list(self.radial_nodes)
        return ds
