"""The secondary flow of the Couette cell: the coupled system of MODEL.md 10.3.

Gravity with variable phi: the wall value ``phi_0`` makes phi vary with ``r`` and the curl of
the weight, ``phi,r e_theta``, drives a meridional flow ``u_r, u_z`` (MODEL.md 10.1).  All
of (2.9) is solved at once on the meridional half-plane (weight ``r dr dz``), quadrilaterals,
every field in ``H1``:

========================  ===============================================  ==========
field                     meaning                                          order
========================  ===============================================  ==========
``u_r, u_theta, u_z``     velocity                                         ``k``
``S`` (5 components)      the ``L2`` projection of ``D'(u)`` (E_S)         ``k``
``Lam`` (5 components)    ``sigma'/mu`` ((2.9a) times ``gdot``, E_Lam)     ``k``
``th``                    the dilation rate, projection of ``div u``       ``k - 1``
``p``                     pressure ((2.9c) times ``gdot``, E_p)            ``k - 1``
``phi``                   volume fraction (the mass constraint's pair)     ``k - 1``
``p_c``                   critical-state pressure (2.9b) (E_pc)            ``k - 1``
``m_i, m_iz, m_o``        higher-order fluxes at the walls (E_m)           ``k - 1``
``lam_N``                 global multiplier of the lid's load              a number
========================  ===============================================  ==========

The symmetric traceless tensors keep five components, ``zz = -rr - tt``.  Momentum is
``int (mu Lam - p I) : D(v) r + int phi v_z r - int_(R_i) t . v r = 0`` with ``t`` the
friction of the inner cylinder (below); mass is
``div(phi u) = 0`` (``div u`` itself, not ``th``, tested in phi's space: with ``th`` or a
test space of order ``k`` the Jacobian is exactly singular, docs/couette_cell.md).  The lid
stays at ``z = H`` (``u_z = 0``: the steady state of a lid that moved until its load
balanced) and the mass is free: the level of the solution, which the mass equation leaves
undetermined, is fixed by the load, ``int_lid (-sigma_zz - N) r dr = 0`` with
``-sigma_zz = p + mu (Lam_rr + Lam_tt)`` (the whole normal traction the medium puts on the
lid), the row of a global multiplier ``lam_N`` whose column is a uniform source in the mass
equation (it comes out zero: with ``u.n = 0`` on every wall the mass equation tested with 1
holds by itself).

Walls (MODEL.md 10.4): at the inner cylinder ``u_r = 0``, slip (3.2a) as a strain rate in
both tangential directions, ``u_theta - u_w = 2 K d_p S_rt`` and ``u_z = 2 K d_p S_rz``
(multipliers ``m_i``, ``m_iz`` carry the fluxes of ``S_rt``, ``S_rz``), and friction (3.2b)
along the slip, ``t = mu_w N_n (u_w e_theta - u)/|u_w e_theta - u|`` with
``N_n = p - mu Lam_rr`` (:func:`inner_wall_friction`); at the outer cylinder ``u_r = 0``, the
member ``S_rt = 0`` (so ``u_theta = 0``), and zero tangential traction and higher-order flux
in ``z`` (a choice: friction cannot hold at both walls, and (3.2) leaves the second condition
on ``u_z`` open, MODEL.md 10.4 iii); ``u_z = 0`` on base and lid, with zero tangential
traction and zero higher-order flux in ``r`` and ``theta`` (a frictionless lid and base);
``phi = phi_0`` at the inner cylinder (imposed strongly), ``d_n phi = 0`` elsewhere.  A
rigid base (3.3) adds ``u = 0`` and ``d_n u = 0`` there: ``S_tz = S_rz = 0`` by the
multipliers ``m_b``, ``m_bz``.

Staging (each a Newton solve; a failed step of a continuation is retried at half the
stride): the swirl block (:mod:`dilatancy.fem.swirl`, with its ``eps`` continuation for a
rigid base) gives the swirl; with ``phi`` natural at every wall the exact solution of the
full system is then a pure swirl with ``phi = phi(z)`` (stage A, MODEL.md 10.1), whose
column, solved in ``z`` (:func:`pure_swirl_column`), gives the swirl's ``phi`` and ``p_c``
and stage A's start; last,
``phi`` at the inner cylinder is pulled from its stage-A trace to ``phi_0`` (stage B), each
step started from the tangent predictor (the linearised response to the new wall data);
the stride halves on a failure and doubles after an easy step.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from dilatancy.errors import ConvergenceError
from dilatancy.fem.cell import CouetteCell
from dilatancy.fem.closure_forms import closure_expressions
from dilatancy.fem.newton import continue_in_eps, newton, predict

__all__ = [
    "FIELDS",
    "Meridional",
    "hydrostatic_start",
    "inner_wall_friction",
    "pure_swirl_column",
    "top_normal_stress",
]

#: The components of the coupled space, in order (the rigid base appends ``m_b``, ``m_bz``).
FIELDS = (
    *("u_r", "u_theta", "u_z"),
    *("S_rr", "S_tt", "S_rt", "S_rz", "S_tz"),
    *("Lam_rr", "Lam_tt", "Lam_rt", "Lam_rz", "Lam_tz"),
    *("th", "p", "phi", "p_c", "m_i", "m_o", "m_iz", "lam_N"),
)
RIGID_BASE_FIELDS = ("m_b", "m_bz")
#: The smallest load of the start (:func:`start_case`), ``rho_p g d_p``.
START_LOAD = 0.1
#: The swirl block's components and their names here (same mesh, order and dofs).
SWIRL_FIELDS = ("u_theta", "S_rt", "S_tz", "Lam_rt", "Lam_tz", "m_i", "m_o", "m_b")
#: Stage B's first stride of the continuation in ``phi`` at the inner cylinder, and the
#: smallest (below it the continuation has stalled).
FIRST_STRIDE = 0.25
SMALLEST_STRIDE = 1.0 / 256
#: Newton steps at or below which a step of the continuation counts as easy: the stride
#: then doubles (up to the first).
EASY_STEPS = 5
#: The regularisation of stages A and B with a rigid base (relative to ``u_w / d_p``).
RIGID_BASE_EPS = 1e-2
#: The round-off floor of Newton's relative increments on the secondary flow's meshes: the
#: radial grading s^3 makes elements of aspect ratio ~70 at 12 x 12 (first element 0.023
#: d_p), where the increments stalled at 3.7e-7 with the residual at 2e-10, above the
#: swirl's floor of 1e-7.
ROUND_OFF_FLOOR = 1e-6


def _tensor(rr: Any, tt: Any, rt: Any, rz: Any, tz: Any) -> dict[str, Any]:
    return {"rr": rr, "tt": tt, "rt": rt, "rz": rz, "tz": tz}


def _contract(A: dict[str, Any], B: dict[str, Any]) -> Any:
    """``A:B`` of symmetric traceless axisymmetric tensors (``zz = -rr - tt``); entries may
    be gradients, contracted by ``*``."""
    return (
        A["rr"] * B["rr"]
        + A["tt"] * B["tt"]
        + (A["rr"] + A["tt"]) * (B["rr"] + B["tt"])
        + 2 * (A["rt"] * B["rt"] + A["rz"] * B["rz"] + A["tz"] * B["tz"])
    )


def _turning(A: dict[str, Any], B: dict[str, Any]) -> Any:
    """``M(A):M(B)``, the turning-basis terms of the tensor Laplacian (MODEL.md 10.1)."""
    return (
        8 * A["rt"] * B["rt"]
        + 2 * (A["rr"] - A["tt"]) * (B["rr"] - B["tt"])
        + 2 * A["tz"] * B["tz"]
        + 2 * A["rz"] * B["rz"]
    )


def _strain(ng: Any, u_r: Any, u_t: Any, u_z: Any) -> tuple[dict[str, Any], Any]:
    """``D'(u)`` and ``div u`` (MODEL.md 10.1 kinematics, ``d_theta = 0``)."""
    r = ng.x
    div = ng.grad(u_r)[0] + u_r / r + ng.grad(u_z)[1]
    D = _tensor(
        ng.grad(u_r)[0] - div / 3,
        u_r / r - div / 3,
        0.5 * (ng.grad(u_t)[0] - u_t / r),
        0.5 * (ng.grad(u_r)[1] + ng.grad(u_z)[0]),
        0.5 * ng.grad(u_t)[1],
    )
    return D, div


def hydrostatic_start(case: CouetteCell, points: int = 2001) -> tuple[np.ndarray, np.ndarray]:
    """The hydrostatic column below the lid with phi at its critical state,
    ``dp/dz = -Pi^-1(p)``, ``p(H) = N``: ``(z, p)`` on ``points`` heights (the start of
    stage A; ``phi = Pi^-1(p)``)."""
    from scipy.integrate import solve_ivp

    closure, H = case.closure, case.height
    z = np.linspace(0.0, H, points)
    column = solve_ivp(
        lambda depth, p: closure.volume_fraction(p),
        (0.0, H),
        [case.normal_stress],
        t_eval=H - z[::-1],
        rtol=1e-10,
        atol=1e-12,
    )
    if not column.success:  # pragma: no cover - a smooth scalar ODE
        raise ConvergenceError(f"the hydrostatic start failed: {column.message}", math.inf)
    return z, column.y[0][::-1].copy()


def start_case(case: CouetteCell) -> CouetteCell:
    """The cell whose column (:func:`pure_swirl_column`) gives the swirl's ``phi(z)`` and
    ``p_c(z)``, and whose hydrostatic column starts that column's solve: ``case`` under a lid
    loaded with at least :data:`START_LOAD` (a free surface may carry no surcharge,
    ``N = 0``, where ``Pi^-1(0) = phi_min`` and ``Pi'`` vanishes at the top)."""
    return case.replace(top="lid", normal_stress=max(case.normal_stress, START_LOAD))


def pure_swirl_column(
    case: CouetteCell, points: int = 2001
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pure swirl's column ``phi(z)``, ``p(z)``: the exact stage-A solution (MODEL.md
    10.1) as a two-point boundary-value problem in ``z`` (scipy's ``solve_bvp``).

    With ``u_r = u_z = 0`` and phi natural at every wall, ``p = p_c`` (2.9c with
    ``div u = 0``), ``sigma'_zz = 0``, and

    ``dp/dz = -phi`` (the weight),  ``p = Pi(phi) - ell^2 Pi'(phi) phi''`` (2.9b),
    ``phi'(0) = phi'(H) = 0``,  ``p(H) = N``,

    started from the hydrostatic column (:func:`hydrostatic_start`) of :func:`start_case`.

    Returns
    -------
    z, phi, p : ndarray, shape (points,)
        Heights from the base (``d_p``), phi and ``p`` (``rho_p g d_p``) there.

    Raises
    ------
    ConvergenceError
        When ``solve_bvp`` does not converge (with its maximum residual).
    """
    from scipy.integrate import solve_bvp

    closure, ell2 = case.closure, case.ell**2
    z, p = hydrostatic_start(start_case(case), points)
    phi = closure.volume_fraction(p)

    def slopes(_: np.ndarray, y: np.ndarray) -> np.ndarray:
        Pi, dPi, _ = closure.pressure_and_derivatives(y[0])
        return np.vstack([y[1], (Pi - y[2]) / (ell2 * dPi), -y[0]])

    def ends(bottom: np.ndarray, top: np.ndarray) -> np.ndarray:
        return np.array([bottom[1], top[1], top[2] - case.normal_stress])

    with np.errstate(all="ignore"):  # a trial outside the closure's domain fails the solve
        column = solve_bvp(
            slopes, ends, z, np.vstack([phi, np.gradient(phi, z), p]), tol=1e-8,
            max_nodes=100_000,
        )  # fmt: skip
    if not column.success:
        residual = float(np.max(column.rms_residuals)) if column.rms_residuals.size else math.inf
        raise ConvergenceError(f"the pure swirl's column: {column.message}", residual)
    phi, _, p = column.sol(z)
    if not np.all((phi > closure.phi_min) & (phi < closure.phi_max)):
        raise ConvergenceError(
            f"the pure swirl's column leaves the closure's domain (phi from {phi.min():.4g} "
            f"to {phi.max():.4g})",
            float(np.max(column.rms_residuals)),
        )
    return z, phi, p


def column_coefficient(ng: Any, case: CouetteCell, values: np.ndarray) -> Any:
    """A function of ``z`` alone on the cell: ``values`` at equally spaced heights from the
    base to the top (as :func:`pure_swirl_column` returns them), an NGSolve coefficient."""
    box = ((case.inner_radius, 0.0), (case.outer_radius, case.height))
    return ng.VoxelCoefficient(*box, np.column_stack([values, values]))


def top_normal_stress(fields: dict[str, Any], case: CouetteCell) -> Any:
    """``-sigma_zz = p + mu (Lam_rr + Lam_tt)``: the normal traction the medium puts on
    the lid (or on a flat free surface).  ``fields`` maps ``p``, ``Lam_rr`` and ``Lam_tt``
    to coefficient expressions (trial functions or solved fields)."""
    return fields["p"] + case.friction * (fields["Lam_rr"] + fields["Lam_tt"])


def inner_wall_friction(fields: dict[str, Any], case: CouetteCell) -> tuple[Any, Any]:
    """The traction (3.2b) of the inner cylinder on the medium, ``(t_theta, t_z)``:
    ``mu_w N_n`` along the slip ``u_w e_theta - u`` (MODEL.md 10.4), with the normal stress
    ``N_n = -e_r.sigma.e_r = p - mu Lam_rr``.  ``fields`` maps ``u_theta``, ``u_z``, ``p``
    and ``Lam_rr`` to coefficient expressions (trial functions or solved fields)."""
    import ngsolve as ng

    normal = fields["p"] - case.friction * fields["Lam_rr"]
    slip_theta, slip_z = case.wall_velocity - fields["u_theta"], -fields["u_z"]
    speed = ng.sqrt(slip_theta**2 + slip_z**2)
    scale = case.friction_ratio * case.friction * normal / speed
    return scale * slip_theta, scale * slip_z


class Meridional:
    """The coupled system on a mesh: spaces, the residual form and the staged solve."""

    def __init__(self, ng: Any, case: CouetteCell, mesh: Any, order: int) -> None:
        self.ng, self.case, self.mesh, self.order = ng, case, mesh, order
        self.rigid = case.base == "rigid"
        self.names = FIELDS + (RIGID_BASE_FIELDS if self.rigid else ())
        self.eps = ng.Parameter(1e-8)
        #: The round-off floor of Newton's relative increments (:func:`newton`).
        self.floor = ROUND_OFF_FLOOR

    def staged_eps(self, eps: float) -> float:
        """The regularisation of the start and of stages A and B: :data:`RIGID_BASE_EPS`
        with a rigid base (unless ``eps`` is larger), else ``eps``."""
        return max(eps, RIGID_BASE_EPS) if self.rigid else eps

    def index(self, name: str) -> int:
        """The component of the field ``name`` (:data:`FIELDS`)."""
        return self.names.index(name)

    def space(self, phi_dirichlet: bool) -> Any:
        """The product space; ``phi_dirichlet``: phi's dofs on the inner cylinder fixed."""
        ng, mesh, k = self.ng, self.mesh, self.order
        base = "|bottom" if self.rigid else ""
        spaces = [
            ng.H1(mesh, order=k, dirichlet="left|right" + base),  # u_r
            ng.H1(mesh, order=k, dirichlet="right" + base),  # u_theta
            ng.H1(mesh, order=k, dirichlet="bottom|top"),  # u_z
            *[ng.H1(mesh, order=k) for _ in range(10)],  # S, Lam
            ng.H1(mesh, order=k - 1),  # th
            ng.H1(mesh, order=k - 1),  # p
            ng.H1(mesh, order=k - 1, dirichlet="left" if phi_dirichlet else ""),  # phi
            ng.H1(mesh, order=k - 1),  # p_c
            ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("left")),  # m_i
            ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("right")),  # m_o
            ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("left")),  # m_iz
            ng.NumberSpace(mesh),  # lam_N
        ]
        if self.rigid:
            bottom = mesh.Boundaries("bottom")
            spaces += [ng.H1(mesh, order=k - 1, definedon=bottom) for _ in range(2)]
        return ng.FESpace(spaces)

    def form(self, space: Any, source: Callable[[dict[str, Any]], Any] | None = None) -> Any:
        """The residual of E_S, E_Lam, E_u, E_p, E_pc, E_mass, E_m and the load.

        ``source``, if given, is called with the test functions by name (:attr:`names`) and
        returns integrals (``dx``, ``ds``) linear in them that are subtracted from the
        residual: the forcing of a manufactured solution.
        """
        ng, case = self.ng, self.case
        r, dx, ds = ng.x, ng.dx, ng.ds
        U = dict(zip(self.names, space.TrialFunction(), strict=True))
        V = dict(zip(self.names, space.TestFunction(), strict=True))
        mu, mu_b, ell = case.friction, case.bulk_plastic_modulus, case.ell

        def tensor_of(prefix: str, fields: dict[str, Any]) -> dict[str, Any]:
            return _tensor(*(fields[f"{prefix}_{c}"] for c in ("rr", "tt", "rt", "rz", "tz")))

        S, Lam = tensor_of("S", U), tensor_of("Lam", U)
        Theta, Psi = tensor_of("S", V), tensor_of("Lam", V)
        phi, p, p_c, th = U["phi"], U["p"], U["p_c"], U["th"]
        Pi, dPi, d2Pi = closure_expressions(case.closure, phi)
        grad_Pi = dPi * ng.grad(phi)
        gdot = ng.sqrt(2 * _contract(S, S) + (self.eps * case.wall_velocity) ** 2)
        Du, div_u = _strain(ng, U["u_r"], U["u_theta"], U["u_z"])
        Dv, div_v = _strain(ng, V["u_r"], V["u_theta"], V["u_z"])
        # E_S and the dilation rate
        terms = (_contract({c: S[c] - Du[c] for c in S}, Theta) + (th - div_u) * V["th"]) * r * dx
        # E_Lam: (gdot/2) Lam:Psi - p_c S:Psi + ell^2 (lap S, Pi Psi)
        grad_S = {c: ng.grad(S[c]) for c in S}
        grad_Pi_Psi = {c: Pi * ng.grad(Psi[c]) + Psi[c] * grad_Pi for c in Psi}
        terms += (
            (
                0.5 * gdot * _contract(Lam, Psi)
                - p_c * _contract(S, Psi)
                - ell**2 * (_contract(grad_S, grad_Pi_Psi) + Pi * _turning(S, Psi) / r**2)
            )
            * r
            * dx
        )
        terms += (U["m_i"] * Psi["rt"] + U["m_iz"] * Psi["rz"]) * r * ds("left")
        terms += (U["m_o"] * Psi["rt"] * r) * ds("right")
        # E_u: momentum with the weight -phi e_z; friction (3.2b) at the inner cylinder
        terms += (mu * _contract(Lam, Dv) - p * div_v + phi * V["u_z"]) * r * dx
        t_theta, t_z = inner_wall_friction(U, case)
        terms += -(t_theta * V["u_theta"] + t_z * V["u_z"]) * r * ds("left")
        # E_p: (2.9c) times gdot, zero flux of th at the walls
        xi = V["p"]
        terms += (gdot * (p - p_c) + mu_b * p_c * th) * xi * r * dx
        terms += ell**2 * mu_b * ng.grad(th) * (Pi * ng.grad(xi) + xi * grad_Pi) * r * dx
        # E_pc: (2.9b), tested in phi's space (its rows at the phi-Dirichlet wall drop out)
        chi = V["phi"]
        terms += (
            (
                (p_c - Pi) * chi
                - ell**2 * ng.grad(phi) * (dPi * ng.grad(chi) + chi * d2Pi * ng.grad(phi))
            )
            * r
            * dx
        )
        # E_mass: div(phi u) = 0 tested in p_c's space, with the lid's uniform source lam_N
        eta = V["p_c"]
        mass_flux = phi * div_u + U["u_r"] * ng.grad(phi)[0] + U["u_z"] * ng.grad(phi)[1]
        terms += (mass_flux + U["lam_N"]) * eta * r * dx
        # the load: the mean normal traction on the lid is N
        terms += (top_normal_stress(U, case) - case.normal_stress) * V["lam_N"] * r * ds("top")
        # E_m: slip (3.2a) as a strain rate; the member S_rt = 0 at the outer cylinder
        slip = U["u_theta"] - case.wall_velocity - 2 * case.slip * S["rt"]
        slip_z = U["u_z"] - 2 * case.slip * S["rz"]
        terms += (slip * V["m_i"] + slip_z * V["m_iz"]) * r * ds("left")
        terms += (S["rt"] * V["m_o"] * r) * ds("right")
        if self.rigid:  # (3.3): d_n u = 0 on the base, S_tz = S_rz = 0
            terms += (
                (
                    U["m_b"] * Psi["tz"]
                    + S["tz"] * V["m_b"]
                    + U["m_bz"] * Psi["rz"]
                    + S["rz"] * V["m_bz"]
                )
                * r
                * ds("bottom")
            )
        if source is not None:
            terms += (-1.0) * source(V)
        form = ng.BilinearForm(space)
        form += terms
        return form

    def admissible(self, space: Any) -> Callable[[Any], bool]:
        """A test of a trial vector: phi inside the closure's domain at every vertex."""
        closure, nv = self.case.closure, self.mesh.nv
        start = space.Range(self.index("phi")).start

        def inside(vector: Any) -> bool:
            values = vector.FV().NumPy()[start : start + nv]
            return bool(np.all((values > closure.phi_min) & (values < closure.phi_max)))

        return inside

    def start(self, state: Any, swirl_state: Any, swirl_names: tuple[str, ...]) -> None:
        """Stage A's start: the swirl of ``swirl_state``, and ``phi(z)``, ``p = p_c = p(z)``
        of the exact column (:func:`pure_swirl_column`; the hydrostatic column
        ``phi = Pi^-1(p)`` took stage A out of the closure's domain for ``N <= 5``)."""
        ng, case = self.ng, self.case
        for k, name in enumerate(swirl_names):  # same mesh, order and component spaces
            state.components[self.index(name)].vec.data = swirl_state.components[k].vec
        _, phi, p = pure_swirl_column(case)
        state.components[self.index("phi")].Set(column_coefficient(ng, case, phi))
        for name in ("p", "p_c"):
            state.components[self.index(name)].Set(column_coefficient(ng, case, p))

    def pure_swirl(
        self,
        swirl_state: Any,
        swirl_names: tuple[str, ...],
        history: list[dict[str, Any]],
        progress: Callable[[str], None] | None,
        eps: float,
    ) -> Any:
        """Stage A: the full system with ``phi`` natural at every wall, from the swirl of
        ``swirl_state`` (components ``swirl_names``).  Its exact solution is a pure swirl
        with ``phi = phi(z)``: ``u_r = u_z = th = 0`` (MODEL.md 10.1).  Returns the state."""
        self.eps.Set(eps)
        natural = self.space(phi_dirichlet=False)
        state = self.ng.GridFunction(natural)
        self.start(state, swirl_state, swirl_names)
        newton(
            self.form(natural),
            state,
            "coupled, phi natural (a pure swirl)",
            history,
            progress,
            self.admissible(natural),
            extra={"eps": eps},
            floor=self.floor,
        )
        return state

    def pull_wall_phi(
        self,
        state_a: Any,
        history: list[dict[str, Any]],
        progress: Callable[[str], None] | None,
        eps: float,
    ) -> tuple[Any, Any]:
        """Stage B: ``phi`` at the inner cylinder from its trace in ``state_a`` (stage A) to
        ``phi_0`` by continuation; the last residual form and its solution."""
        from dilatancy.fem.swirl import _set_on_boundary

        ng, case, mesh = self.ng, self.case, self.mesh
        self.eps.Set(eps)
        space = self.space(phi_dirichlet=True)
        state = ng.GridFunction(space)
        state.vec.data = state_a.vec  # the same dofs: only phi's Dirichlet flags differ
        trace = ng.GridFunction(state_a.components[self.index("phi")].space)
        trace.vec.data = state_a.components[self.index("phi")].vec
        t = ng.Parameter(0.0)
        wall_value = (1 - t) * trace + t * case.wall_phi
        form = self.form(space)
        phi = state.components[self.index("phi")]
        admissible = self.admissible(space)
        label = "coupled, phi to its wall value"
        saved = state.vec.CreateVector()
        done, stride = 0.0, FIRST_STRIDE
        while done < 1.0 - 1e-12:
            target = min(1.0, done + stride)
            saved.data = state.vec
            t.Set(target)
            try:
                predict(form, state, lambda: _set_on_boundary(phi, wall_value, mesh, "left"), label)
                steps = newton(
                    form,
                    state,
                    label,
                    history,
                    progress,
                    admissible,
                    max_iterations=15,
                    extra={"eps": eps, "wall_phi_step": target},
                    floor=self.floor,
                )
            except ConvergenceError as exc:
                state.vec.data = saved
                stride *= 0.5
                if stride < SMALLEST_STRIDE:
                    raise ConvergenceError(
                        f"the continuation of phi at the inner cylinder to wall_phi = "
                        f"{case.wall_phi:g} stalled {done:.3g} of the way from its "
                        f"pure-swirl value ({exc.reason}); a finer resolution may converge",
                        exc.residual,
                    ) from None
                continue
            done = target
            if steps <= EASY_STEPS:  # an easy step: the next may be longer
                stride = min(FIRST_STRIDE, 2 * stride)
        return form, state

    def solve(
        self,
        swirl_state: Any,
        swirl_names: tuple[str, ...],
        history: list[dict[str, Any]],
        progress: Callable[[str], None] | None,
        eps: float,
    ) -> tuple[Any, Any]:
        """Stages A and B from the swirl (solved at :meth:`staged_eps`): the last residual
        form and its solution.  With a rigid base both run at :data:`RIGID_BASE_EPS` and
        the regularisation is then lowered to ``eps`` along
        :data:`~dilatancy.fem.swirl.EPS_PATH` (at ``eps`` itself stage B diverged: the
        meridional flow meets the nearly rigid corner above the base, where
        ``gdot ~ eps``)."""
        from dilatancy.fem.swirl import EPS_PATH

        staged = self.staged_eps(eps)
        state_a = self.pure_swirl(swirl_state, swirl_names, history, progress, staged)
        form, state = self.pull_wall_phi(state_a, history, progress, staged)
        if staged > eps:
            path = [*[e for e in EPS_PATH if eps < e < staged], eps]
            continue_in_eps(
                form,
                state,
                self.eps,
                path,
                "coupled, rigid base",
                history,
                progress,
                self.admissible(form.space),
                floor=self.floor,
            )
        return form, state
