"""The swirl (primary) flow of the Couette cell by the mixed formulation of MODEL.md 10.3.

Unknowns on the meridional half-plane (quadrilaterals, ``H1`` of order ``k`` unless said):

* ``w = u_theta``; ``S_rt``, ``S_tz`` (the projection of ``D'(u)``, E_S); ``Lam_rt``,
  ``Lam_tz`` (``sigma'/mu``, E_Lam); boundary multipliers of order ``k - 1`` for the
  unknown higher-order fluxes: ``m_i`` (inner cylinder, tied to the slip (3.2a)), ``m_o``
  (outer cylinder, the member ``S_rt = 0``) and, for a rigid base, ``m_b`` (``S_tz = 0``,
  (3.3));
* without gravity and with variable phi: ``phi`` (Dirichlet ``phi_0``, ``phi_1`` at the
  cylinders, natural ``d_n phi = 0`` at base and lid) and the uniform ``p_c = P`` (one
  number, fixed by the volume mean), from (2.9b) (E_pc).

Why the swirl alone: a pure swirl ``u = u_theta(r, z) e_theta`` has ``div u = 0`` and
``D'`` in the ``{rt, tz}`` pair, so ``p = p_c`` by (2.9c), the tensor Laplacian keeps the
pair (MODEL.md 10.1) and the meridional deviatoric stress vanishes; the r and z momentum
balances reduce to ``p,r = 0``, ``p,z = -phi`` (gravity) or ``0``.  They hold exactly
without gravity for any ``phi(r)`` (then ``p = p_c = P``) and with gravity for uniform phi
(``p = N + phi (H - z)``): in these cases ``u_r = u_z = 0`` is the exact meridional flow
and the solver returns it.  Gravity with ``phi`` varying in ``r`` forces a secondary flow:
:func:`solve_couette_cell` then solves the coupled system of :mod:`dilatancy.fem.meridional`,
started from this module's swirl.

The phi block does not involve the velocity (``p_c = P`` is uniform), so it is solved
first and the swirl block after it, with ``phi`` fixed: the exact block-triangular form
of the coupled system, not a splitting error.  The rate nonlinearity is removed by
multiplying (2.9a) through by ``gdot_eps = sqrt(2 S:S + eps^2)``; ``eps`` is relative to
``u_w / d_p``.  A rigid base is reached in stages: the frictionless base first, then the
rigid one with continuation in ``eps`` (MODEL.md 10.7).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from dilatancy.errors import ConvergenceError, InadmissibleError, ParameterError
from dilatancy.fem._ngsolve import ngsolve
from dilatancy.fem.cell import CouetteCell
from dilatancy.fem.closure_forms import closure_expressions
from dilatancy.fem.newton import FLOOR, continue_in_eps, newton
from dilatancy.fem.solution import CouetteCellSolution

__all__ = ["EPS_PATH", "MAX_RESOLUTION", "solve_couette_cell"]

#: Regularisation of ``gdot`` relative to ``u_w / d_p`` (MODEL.md 10.2: 1e-12 .. 1e-6 move
#: the 1-D error by < 2e-10).
EPS = 1e-8
#: Continuation in ``eps`` from the frictionless-base start to a rigid base (10.7).
EPS_PATH = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-8)
#: Most elements across the gap.
MAX_RESOLUTION = 256
#: Element orders accepted (2 converges as h^2 only; 3-4 advised, MODEL.md 10.3).
ORDERS = range(2, 7)
#: Threads NGSolve may use (the machines this runs on are shared).
THREADS = 2
#: The radial grading of the secondary flow's mesh, ``r = R_i + G s^3``.
SECONDARY_FLOW_GRADING = 3.0
#: Elements in z per element across the gap, times ``H / G``: swirl, secondary flow.
_Z_FACTOR = {False: 1.0, True: 2.0}


def _check_discretisation(resolution: object, order: object) -> tuple[int, int]:
    if isinstance(resolution, bool) or not isinstance(resolution, int):
        raise ParameterError(f"resolution must be an integer, got {resolution!r}")
    if not 2 <= resolution <= MAX_RESOLUTION:
        raise ParameterError(
            f"resolution must be in [2, {MAX_RESOLUTION}] (elements across the gap), "
            f"got {resolution!r}"
        )
    if isinstance(order, bool) or not isinstance(order, int) or order not in ORDERS:
        raise ParameterError(
            f"order must be an integer in [{ORDERS[0]}, {ORDERS[-1]}] (element order), "
            f"got {order!r}"
        )
    return resolution, order


def _mesh(ng: Any, case: CouetteCell, resolution: int) -> tuple[Any, int]:
    """Quadrilaterals: ``resolution`` across the gap, Chebyshev-graded at both cylinders for
    variable phi (its wall layers at phi-Dirichlet walls, MODEL.md 10.5), graded towards the
    inner cylinder (``r = R_i + G s^1.5``, the shear layer) for constant phi; proportionally
    many (at least 1) uniform in z.  The secondary flow: ``r = R_i + G s^3`` (the
    sub-particle wall layer of phi where it is pulled to ``phi_0``, which drives the
    vortex) and twice as many in z (with half as many the vortex strength did not converge
    monotonically, docs/couette_cell.md).  (With a rigid
    base the staged swirl Newton diverged on a uniform radial mesh, and also with
    ``z = H t^1.5`` towards the base, at 8 and 12 elements: the corner where the sliding
    wall meets the fixed base is the hard part.)"""
    from ngsolve.meshes import MakeStructured2DMesh

    R_i, G, H = case.inner_radius, case.gap, case.height
    nz = max(1, math.ceil(_Z_FACTOR[case.secondary_flow] * resolution * H / G - 1e-9))
    if case.secondary_flow:

        def radial(s: float) -> float:
            return R_i + G * s**SECONDARY_FLOW_GRADING

    elif case.constant_phi:

        def radial(s: float) -> float:
            return R_i + G * s**1.5

    else:

        def radial(s: float) -> float:
            return R_i + G * 0.5 * (1.0 - math.cos(math.pi * s))

    mesh = MakeStructured2DMesh(
        quads=True, nx=resolution, ny=nz, mapping=lambda s, t: (radial(s), H * t)
    )
    return mesh, nz


def _set_on_boundary(field: Any, value: float, mesh: Any, boundary: str) -> None:
    """Set the dofs of ``field`` on ``boundary`` to interpolate ``value``, the others kept
    (``GridFunction.Set(..., definedon=...)`` zeroes them)."""
    import ngsolve as ng

    region = mesh.Boundaries(boundary)
    tmp = ng.GridFunction(field.space)
    tmp.Set(value, definedon=region)
    dofs = field.space.GetDofs(region)
    chosen = np.array([dofs[i] for i in range(len(dofs))], dtype=bool)
    field.vec.FV().NumPy()[chosen] = tmp.vec.FV().NumPy()[chosen]


def _phi_block(
    ng: Any,
    case: CouetteCell,
    mesh: Any,
    order: int,
    history: list[dict[str, Any]],
    progress: Callable[[str], None] | None,
) -> tuple[Any, float, int]:
    """(2.9b) with ``p_c = P`` uniform and the volume mean: ``(phi, P)`` (E_pc).

    ``int (Pi(phi) - P) chi r + ell^2 int grad phi . grad(Pi'(phi) chi) r = 0`` for all
    ``chi`` vanishing at the cylinders, ``int (phi - phi_bar) r = 0``.
    """
    closure, ell = case.closure, case.ell
    Vphi = ng.H1(mesh, order=order, dirichlet="left|right")
    Y = Vphi * ng.NumberSpace(mesh)
    (f, P), (chi, q) = Y.TnT()
    r = ng.x
    Pi, dPi, d2Pi = closure_expressions(closure, f)
    form = ng.BilinearForm(Y)
    form += (
        ((Pi - P) * chi + ell**2 * ng.grad(f) * (dPi * ng.grad(chi) + chi * d2Pi * ng.grad(f)))
        * r
        * ng.dx
    )
    form += (f - case.mean_phi) * q * r * ng.dx
    state = ng.GridFunction(Y)
    lo, hi = closure.phi_min, closure.phi_max
    n_vertices = mesh.nv

    def admissible(vector: Any) -> bool:
        values = vector.FV().NumPy()[:n_vertices]  # the vertex values of phi
        return bool(np.all((values > lo) & (values < hi)))

    # Continuation in the wall values from walls at the mean (phi = phi_bar, P = Pi(phi_bar)
    # exactly), as the 1-D solver does; a failed stage is retried at half the stride.
    mean = case.mean_phi
    state.components[0].Set(mean)
    state.components[1].vec[:] = float(closure.pressure(mean))
    saved = state.vec.CreateVector()
    done, stride, its = 0.0, 0.25, 0
    while done < 1.0:
        target = min(1.0, done + stride)
        saved.data = state.vec
        for wall, value in (("left", case.wall_phi), ("right", case.outer_phi)):
            _set_on_boundary(state.components[0], mean + target * (value - mean), mesh, wall)
        try:
            its += newton(
                form, state, "phi block", history, progress, admissible, extra={"walls": target}
            )
        except ConvergenceError:
            if stride < 1.0 / 64:
                raise
            state.vec.data = saved
            stride *= 0.5
            continue
        done = target
    P = float(state.components[1].vec[0])
    if not P > 0:
        raise ParameterError(
            f"no solution with a positive critical-state pressure (p_c = {P:.3g}) for "
            f"wall_phi={case.wall_phi:g}, outer_phi={case.outer_phi:g}, "
            f"mean_phi={case.mean_phi:g}, ell={ell:g}"
        )
    phi = ng.GridFunction(Vphi)
    phi.vec.data = state.components[0].vec
    return phi, P, its


def solve_couette_cell(
    case: CouetteCell,
    resolution: int = 16,
    order: int = 3,
    progress: Callable[[str], None] | None = None,
    eps: float = EPS,
) -> CouetteCellSolution:
    """Solve the steady swirl flow of a Couette cell (MODEL.md 10.3, swirl block).

    Parameters
    ----------
    case : CouetteCell
        The validated cell.
    resolution : int
        Elements across the gap, in [2, 256]; the height gets proportionally many.
    order : int
        Polynomial order ``k`` of the fields, in [2, 6] (multipliers ``k - 1``).
    progress : callable, optional
        Called with one line per Newton step (and continuation stage).
    eps : float
        Final regularisation of ``gdot``, relative to ``u_w / d_p``, in [1e-12, 1e-4].

    Returns
    -------
    CouetteCellSolution

    Raises
    ------
    ParameterError
        For a bad case, resolution, order or eps, or NGSolve missing.
    ConvergenceError
        When a Newton stage does not converge (with its residual).
    InadmissibleError
        When the solution slides ahead of the inner wall (against the friction's direction).
    """
    if not isinstance(case, CouetteCell):
        raise ParameterError(f"case must be a CouetteCell, got {type(case).__name__}")
    resolution, order = _check_discretisation(resolution, order)
    if not (isinstance(eps, (int, float)) and 1e-12 <= eps <= 1e-4):
        raise ParameterError(f"eps must be in [1e-12, 1e-4] (relative to u_w/d_p), got {eps!r}")
    ng = ngsolve()
    ng.SetNumThreads(THREADS)
    start = time.perf_counter()
    history: list[dict[str, Any]] = []
    if case.secondary_flow:
        return _solve_secondary_flow(ng, case, resolution, order, progress, eps, start)
    with ng.TaskManager():
        mesh, nz = _mesh(ng, case, resolution)
        phi_field, P, _ = (
            _phi_block(ng, case, mesh, order, history, progress)
            if not case.constant_phi
            else (None, None, 0)
        )
        swirl = _Swirl(ng, case, mesh, order, phi_field, P)
        form, state = swirl.solve(history, progress, eps)
        ndof = state.space.ndof
        traction = swirl.wall_traction(form, state)
        _check_slip_direction(case, mesh, state.components[0])
    seconds = time.perf_counter() - start
    return CouetteCellSolution(
        case=case,
        mesh=mesh,
        state=state,
        traction=traction,
        phi_field=phi_field,
        critical_pressure=P if P is not None else swirl.uniform_pressure,
        history=tuple(history),
        mesh_info={
            "resolution": resolution,
            "elements_r": resolution,
            "elements_z": nz,
            "order": order,
            "multiplier_order": order - 1,
            "ndof": ndof,
            "radial_grading": "uniform" if case.constant_phi else "chebyshev",
        },
        eps=eps,
        seconds=seconds,
    )


def _check_slip_direction(case: CouetteCell, mesh: Any, u_theta: Any) -> None:
    """Friction (3.2b) opposes the slip: it is written for a wall faster than the medium,
    ``u_theta(R_i, z) <= u_w``.  A solution that slides ahead of the wall anywhere is not one
    of the model: an :class:`InadmissibleError` with where and by how much."""
    z = np.linspace(0.0, case.height, 201)
    u = np.asarray(u_theta(mesh(np.full(z.shape, case.inner_radius), z))).ravel()
    excess = u - case.wall_velocity
    worst = int(np.argmax(excess))
    if excess[worst] > 1e-8 * case.wall_velocity:
        raise InadmissibleError(
            f"no admissible swirl: u_theta(R_i) = {u[worst]:.6g} u_w at z = {z[worst]:.3g} "
            "exceeds the wall's speed, against the direction friction (3.2b) assumes "
            f"(height={case.height:g}, ell={case.ell:g}, base={case.base})"
        )


def _D_rt(ng: Any, f: Any) -> Any:
    """``D_rt = (r/2) d(u_theta/r)/dr`` of an azimuthal velocity ``f`` (MODEL.md 10.1)."""
    return 0.5 * (ng.grad(f)[0] - f / ng.x)


def _D_tz(ng: Any, f: Any) -> Any:
    """``D_tz = (1/2) d u_theta/dz``."""
    return 0.5 * ng.grad(f)[1]


def _reaction_traction(
    ng: Any, case: CouetteCell, mesh: Any, form: Any, state: Any, component: int, mu: float = 1.0
) -> Any:
    """The shear traction ``sigma_rtheta`` (outer cylinder) and ``sigma_thetaz`` (rigid
    base) that the Dirichlet walls exert, ``/mu``, as the reaction of the residual
    ``form`` (the one solved) in its ``u_theta`` rows on those walls, the rows Newton's
    method does not solve: ``t`` in the trace space of order ``k`` with
    ``int_Gamma_D t phi_j r dA = R_j`` for every wall basis function ``phi_j``.
    A weak (residual) traction converges with the velocity, unlike the pointwise
    ``Lam`` (an ``L2`` projection of a third derivative of ``u``); by construction the
    reactions balance the friction torque of the inner wall, since ``v = r`` (a rigid
    rotation) does no work on ``Lam``.  ``component``: ``u_theta``'s in the form's space;
    ``mu``: the factor of ``Lam`` in the form's momentum rows (1 when the form is written
    for ``sigma'/mu`` throughout)."""
    r = ng.x
    residual = state.vec.CreateVector()
    form.Apply(state.vec, residual)
    space = state.space.components[component]
    offset = state.space.Range(component).start
    walls = "right|bottom" if case.base == "rigid" else "right"
    t, q = space.TnT()
    mass = ng.BilinearForm(space)
    mass += t * q * r * ng.ds(walls)
    mass.Assemble()
    # Solved on the dofs of the walls only: a volume field with these wall values and
    # zero interior dofs, to be evaluated at points of the walls.
    on_walls = space.GetDofs(mesh.Boundaries(walls))
    rows = ng.BaseVector(space.ndof)
    rows.FV().NumPy()[:] = residual.FV().NumPy()[offset : offset + space.ndof] / mu
    traction = ng.GridFunction(space)
    traction.vec.data = mass.mat.Inverse(on_walls) * rows
    return traction


class _Swirl:
    """The swirl block: spaces, the residual form of each base, and its staged solve."""

    def __init__(self, ng: Any, case: CouetteCell, mesh: Any, order: int, phi: Any, P: Any) -> None:
        """``phi`` and ``P``: the fields of a variable phi, ``phi`` and the uniform
        ``p_c = P`` (a number) without gravity, or with gravity the pure swirl's column
        ``phi(z)`` and ``p_c(z)`` (GridFunctions); None with constant phi."""
        self.ng, self.case, self.mesh, self.order = ng, case, mesh, order
        z = ng.y
        self.uniform_pressure = None
        if case.gravity and case.constant_phi:  # hydrostatic: p = p_c = N + phi (H - z)
            phi_c = case.uniform_phi
            self.p_c = case.normal_stress + phi_c * (case.height - z)
        elif case.gravity:  # the column of stage A (meridional.pure_swirl_column)
            self.p_c = P
        elif case.constant_phi:
            self.uniform_pressure = float(case.closure.pressure(case.mean_phi))
            self.p_c = ng.CoefficientFunction(self.uniform_pressure)
        else:
            self.uniform_pressure = P
            self.p_c = ng.CoefficientFunction(P)
        # The Pi multiplying ell^2 in (2.9a), and its gradient.
        if case.constant_phi:  # Pi -> p_c (DsouzaNott.ell_term_pressure)
            self.Pi = self.p_c
            self.grad_Pi = ng.CoefficientFunction((0.0, -phi_c if case.gravity else 0.0))
        else:
            Pi, dPi, _ = closure_expressions(case.closure, phi)
            self.Pi, self.grad_Pi = Pi, dPi * ng.grad(phi)
        self.eps = ng.Parameter(EPS)
        #: The round-off floor of Newton's relative increments (:func:`newton`).
        self.floor = FLOOR

    def space(self, rigid: bool) -> Any:
        ng, mesh, k = self.ng, self.mesh, self.order
        dirichlet = "right|bottom" if rigid else "right"
        spaces = [ng.H1(mesh, order=k, dirichlet=dirichlet)]
        spaces += [ng.H1(mesh, order=k) for _ in range(4)]
        walls = ("left", "right", "bottom") if rigid else ("left", "right")
        spaces += [ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries(b)) for b in walls]
        return ng.FESpace(spaces)

    def form(self, space: Any, rigid: bool, source: Callable[[Any], Any] | None = None) -> Any:
        """The residual of E_S, E_Lam, E_u and the wall constraints E_m (MODEL.md 10.3).

        ``source``, if given, is called with the test functions ``(v, al, be, psa, psb,
        n_i, n_o[, n_b])`` and returns integrals (``dx``, ``ds``) linear in them that are
        subtracted from the residual: the forcing of a manufactured solution.
        """
        ng, case = self.ng, self.case
        r = ng.x
        trial, test = space.TrialFunction(), space.TestFunction()
        w, a, c, lam, kap, m_i, m_o = trial[:7]
        v, al, be, psa, psb, n_i, n_o = test[:7]
        U = case.wall_velocity
        Pi, grad_Pi, p_c = self.Pi, self.grad_Pi, self.p_c

        # S = S_rt (e_r e_t + e_t e_r) + S_tz (e_t e_z + e_z e_t): S:Psi = 2 (a psa + c psb),
        # M(S):M(Psi) = 8 a psa + 2 c psb (the turning-basis terms of the tensor Laplacian).
        gdot = ng.sqrt(4 * (a * a + c * c) + (self.eps * U) ** 2)
        dx = ng.dx
        ds = ng.ds
        terms = 2 * ((a - _D_rt(ng, w)) * al + (c - _D_tz(ng, w)) * be) * r * dx  # E_S
        terms += (
            (  # E_Lam: (gdot/2) Lam:Psi - p_c S:Psi + ell^2 (lap S, Pi Psi)
                gdot * (lam * psa + kap * psb)
                - 2 * p_c * (a * psa + c * psb)
                - case.ell**2
                * (
                    2 * (ng.grad(a) * (Pi * ng.grad(psa) + psa * grad_Pi))
                    + 2 * (ng.grad(c) * (Pi * ng.grad(psb) + psb * grad_Pi))
                    + Pi * (8 * a * psa + 2 * c * psb) / r**2
                )
            )
            * r
            * dx
        )
        terms += (m_i * psa * r) * ds("left") + (m_o * psa * r) * ds("right")
        # E_u: theta momentum; the inner wall's traction is friction (3.2b), mu_w N_n with
        # N_n = p (sigma'_rr = 0 in a swirl); lid (and frictionless base): no traction.
        terms += 2 * (lam * _D_rt(ng, v) + kap * _D_tz(ng, v)) * r * dx
        terms += -(case.friction_ratio * p_c * v * r) * ds("left")
        # E_m: slip (3.2a) as a strain rate, u_theta - u_w = 2 K d_p D_rt, and the member
        # S_rt = 0 at the outer wall (so u_theta(R_o) = -2 K_o S_rt = 0: Dirichlet).
        terms += ((w - U - 2 * case.slip * a) * n_i * r) * ds("left")
        terms += (a * n_o * r) * ds("right")
        if rigid:  # (3.3): u = 0 (Dirichlet) and d_n u = 0, S_tz = 0 by m_b
            m_b, n_b = trial[7], test[7]
            terms += (m_b * psb * r + c * n_b * r) * ds("bottom")
        if source is not None:
            terms += (-1.0) * source(tuple(test))
        form = ng.BilinearForm(space)
        form += terms
        return form

    def wall_traction(self, form: Any, state: Any) -> Any:
        """The shear traction ``/mu`` of the Dirichlet walls: :func:`_reaction_traction` of
        the swirl's ``u_theta`` rows."""
        return _reaction_traction(self.ng, self.case, self.mesh, form, state, 0)

    def guess(self, state: Any) -> None:
        """A linear profile with the sign of shear of the solution, ``S = D'(u)`` of it and
        ``Lam_rt`` the stress that friction sets, ``-(mu_w/mu) p_c R_i^2 / r^2``."""
        ng, case = self.ng, self.case
        r = ng.x
        R_i, R_o, U = case.inner_radius, case.outer_radius, case.wall_velocity
        G = R_o - R_i
        state.components[0].Set(U * (R_o - r) / G)
        state.components[1].Set(0.5 * U * (-1 / G - (R_o - r) / (G * r)))
        state.components[3].Set(-case.friction_ratio * self.p_c * R_i**2 / r**2)

    def solve(
        self, history: list[dict[str, Any]], progress: Callable[[str], None] | None, eps: float
    ) -> tuple[Any, Any]:
        """The staged solve (frictionless base, then the rigid one with continuation in
        ``eps``): the last residual form and its solution."""
        ng, case = self.ng, self.case
        free_space = self.space(rigid=False)
        free_state = ng.GridFunction(free_space)
        self.guess(free_state)
        self.eps.Set(eps)
        label = "swirl, frictionless base" if case.base == "rigid" else "swirl"
        free_form = self.form(free_space, False)
        newton(
            free_form, free_state, label, history, progress, extra={"eps": eps}, floor=self.floor
        )
        if case.base == "frictionless":
            return free_form, free_state
        rigid_space = self.space(rigid=True)
        state = ng.GridFunction(rigid_space)
        for k in range(7):  # the same component spaces: copy the frictionless solution
            state.components[k].vec.data = free_state.components[k].vec
        _set_on_boundary(state.components[0], 0.0, self.mesh, "bottom")
        form = self.form(rigid_space, True)
        path = [*[e for e in EPS_PATH if e > eps], eps]
        continue_in_eps(
            form, state, self.eps, path, "swirl, rigid base", history, progress, floor=self.floor
        )
        return form, state


def _solve_secondary_flow(
    ng: Any,
    case: CouetteCell,
    resolution: int,
    order: int,
    progress: Callable[[str], None] | None,
    eps: float,
    start: float,
) -> CouetteCellSolution:
    """Gravity with variable phi: the swirl on the same mesh with the pure swirl's column
    ``phi(z)``, ``p_c(z)`` (:func:`~dilatancy.fem.meridional.pure_swirl_column` of
    :func:`~dilatancy.fem.meridional.start_case`: stage A's exact solution, for loads of at
    least :data:`~dilatancy.fem.meridional.START_LOAD`), then the coupled system
    (:class:`~dilatancy.fem.meridional.Meridional`)."""
    from dilatancy.fem.meridional import (
        SWIRL_FIELDS,
        Meridional,
        column_coefficient,
        pure_swirl_column,
        start_case,
    )
    from dilatancy.fem.solution import SecondaryFlowSolution

    history: list[dict[str, Any]] = []
    with ng.TaskManager():
        mesh, nz = _mesh(ng, case, resolution)
        # the swirl of stage A's exact solution: phi(z) and p_c(z) of the column
        column = [ng.GridFunction(ng.H1(mesh, order=order - 1)) for _ in range(2)]
        _, phi_z, p_z = pure_swirl_column(start_case(case))
        for field, values in zip(column, (phi_z, p_z), strict=True):
            field.Set(column_coefficient(ng, case, values))
        swirl = _Swirl(ng, case, mesh, order, *column)
        coupled = Meridional(ng, case, mesh, order)
        swirl.floor = coupled.floor
        _, swirl_state = swirl.solve(history, progress, coupled.staged_eps(eps))
        names = SWIRL_FIELDS[: len(swirl_state.components)]
        form, state = coupled.solve(swirl_state, names, history, progress, eps)
        traction = _reaction_traction(
            ng, case, mesh, form, state, coupled.index("u_theta"), case.friction
        )
        _check_slip_direction(case, mesh, state.components[coupled.index("u_theta")])
        nodes = np.unique([vertex.point[0] for vertex in mesh.vertices])  # the radial edges
    return SecondaryFlowSolution(
        case=case,
        mesh=mesh,
        state=state,
        traction=traction,
        phi_field=None,
        critical_pressure=None,
        history=tuple(history),
        mesh_info={
            "resolution": resolution,
            "elements_r": resolution,
            "elements_z": nz,
            "order": order,
            "multiplier_order": order - 1,
            "scalar_order": order - 1,
            "ndof": state.space.ndof,
            "radial_grading": f"r = R_i + G s^{SECONDARY_FLOW_GRADING:g}",
        },
        eps=eps,
        seconds=time.perf_counter() - start,
        field_names=coupled.names,
        radial_nodes=tuple(float(x) for x in nodes),
    )
