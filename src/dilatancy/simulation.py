"""Facade: wire a flow's declared problems to the solver and assemble the solution."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.solution import PlaneShearSolution, VelocityMember
from dilatancy.solvers.collocation import CollocationSolution, solve, solve_linear

__all__ = ["solve_plane_shear"]

Array = NDArray[np.float64]

#: Most continuation steps tried before a volume-fraction problem is declared unsolvable.
MAX_CONTINUATION_STEPS = 24
#: Tolerance of the volume-fraction stage relative to the requested one (see below).
PHI_TOLERANCE_FACTOR = 0.1


def _info(sol: CollocationSolution) -> dict[str, Any]:
    return {
        "points": sol.points,
        "newton_iterations": sol.newton_iterations,
        "residual": sol.residual,
        "coefficient_tail": sol.coefficient_tail,
    }


def _solve_volume_fraction(
    case: PlaneShear, tol: float, warm_start: CollocationSolution | None
) -> CollocationSolution:
    """Solve the volume-fraction problem; fall back on continuation in the wall values.

    Continuation starts from the wall value(s) of the nearly uniform state (the mean
    without gravity, ``Pi^-1(N)`` with gravity) and walks to the requested ones, halving
    the step when Newton's method fails.
    """
    problem = case.volume_fraction_problem()
    if warm_start is not None and warm_start.grid.domain == problem.domain:
        try:
            return solve(
                problem, warm_start, warm_start.p, tol=tol, initial_points=warm_start.points
            )
        except ConvergenceError:
            pass
    guess, constants = case.volume_fraction_guess()
    try:
        return solve(problem, guess, constants, tol=tol)
    except ConvergenceError as first_error:
        failure = first_error
    if case.gravity:
        start = {"wall_phi": float(case.closure.volume_fraction(case.normal_stress))}
    else:
        start = {"wall_phi": case.mean_phi, "base_phi": case.mean_phi}
    target = {name: getattr(case, name) for name in start}
    current = case.replace(**start)
    sol = solve(current.volume_fraction_problem(), *current.volume_fraction_guess(), tol=tol)
    s, ds = 0.0, 0.25
    for _ in range(MAX_CONTINUATION_STEPS):
        trial_s = min(1.0, s + ds)
        values = {k: start[k] + trial_s * (target[k] - start[k]) for k in start}
        trial = case.replace(**values)
        try:
            sol = solve(
                trial.volume_fraction_problem(), sol, sol.p, tol=tol, initial_points=sol.points
            )
            s = trial_s
            if s >= 1.0:
                return sol
            ds = min(2 * ds, 0.5)
        except ConvergenceError as exc:
            ds /= 2
            failure = exc
            if ds < 1e-3:
                break
    raise ConvergenceError(
        f"volume-fraction problem did not converge (continuation stalled at {s:.3f} of the "
        f"way to the wall values)",
        failure.residual,
    )


def _volume_fraction_inputs(case: PlaneShear) -> str:
    """The inputs that decide whether (2.9b) has a solution, for error messages."""
    if case.gravity:
        names = ("gap", "ell", "wall_phi", "normal_stress", "base_at")
    else:
        names = ("gap", "ell", "wall_phi", "base_phi", "mean_phi")
    text = ", ".join(f"{n}={getattr(case, n):g}" for n in names)
    if not case.gravity and case.gap < case.ell:
        text += (
            " (a gap much below ell leaves phi nearly linear between the wall values, "
            "so a mean far from them cannot be met)"
        )
    return text


def solve_plane_shear(
    case: PlaneShear,
    tol: float = 1e-10,
    warm_start: PlaneShearSolution | None = None,
    select: bool = True,
) -> PlaneShearSolution:
    """Solve steady plane shear (section 3 of Dsouza & Nott 2020).

    Parameters
    ----------
    case : PlaneShear
        The validated parameters.
    tol : float
        Relative accuracy target of the spectral solver (Newton update and Chebyshev
        coefficient tail of each field).
    warm_start : PlaneShearSolution, optional
        A solution of a nearby case (same layer extent): its volume fraction starts
        Newton's method, which saves most iterations in sweeps and fits.
    select : bool
        Without gravity, select the member of the family given by ``case.mid_velocity``
        (checking it is admissible).  False returns the member with all the shear at the
        moving wall, for callers that pick members with
        :meth:`PlaneShearSolution.member` themselves.

    Returns
    -------
    PlaneShearSolution

    Raises
    ------
    ConvergenceError
        When a stage does not converge (the message carries its residual).
    ParameterError
        When ``mid_velocity`` lies outside the admissible range of the no-gravity family
        (the message gives the range).
    """
    if not (isinstance(tol, (int, float)) and 1e-15 <= tol < 1):
        raise ParameterError(f"tol must be in [1e-15, 1) (relative accuracy), got {tol!r}")
    convergence: dict[str, dict[str, Any]] = {}
    vf: CollocationSolution | None = None
    if case.constant_phi:
        phi_c = case.mean_phi if not case.gravity else case.wall_phi
        if case.gravity:
            N = case.normal_stress

            def p_c(y: Array) -> Array:
                return N + phi_c * np.asarray(y, dtype=float)
        else:
            P = float(case.closure.pressure(phi_c))

            def p_c(y: Array) -> Array:
                return np.full(np.shape(y), P)

        def phi(y: Array) -> Array:
            return np.full(np.shape(y), phi_c)

        def d2phi(y: Array) -> Array:
            return np.zeros(np.shape(y))

        points = 33
    else:
        previous = warm_start.phi_solution if warm_start is not None else None
        # Pi is steep (Pi'/Pi ~ 10^2 at phi ~ 0.6), so the velocity amplifies errors in
        # phi through lambda ~ 1/Pi(phi): resolve phi finer than the velocity.
        try:
            vf = _solve_volume_fraction(case, PHI_TOLERANCE_FACTOR * tol, previous)
        except ConvergenceError as exc:
            raise ConvergenceError(
                f"{str(exc).rsplit(' (residual', 1)[0]}: no volume-fraction profile found for "
                f"{_volume_fraction_inputs(case)}",
                exc.residual,
            ) from None
        convergence["phi"] = _info(vf)
        phi = vf
        p_c = case.critical_pressure(vf, vf.running_integral, vf.p)
        if not case.gravity and not vf.p[0] > 0:
            # (2.9b) can balance with p_c <= 0, e.g. walls much denser than the mean for a
            # long ell; the model needs a compressive p_c (and lambda > 0).
            raise ParameterError(
                f"no solution with a positive critical-state pressure (p_c = {vf.p[0]:.3g}) "
                f"for wall_phi={case.wall_phi:g}, base_phi={case.base_phi:g}, "
                f"mean_phi={case.mean_phi:g}, ell={case.ell:g}, gap={case.gap:g}"
            )

        def d2phi(y: Array) -> Array:
            return vf.derivative(y, 2)

        points = vf.points

    coefficient = case.velocity_coefficient(phi, p_c)
    shear_stress = -case.friction_ratio * float(p_c(np.array([0.0]))[0])

    shape_problem = case.shear_shape_problem(coefficient)
    ends = [case.BAND_AT_MOVING_WALL]
    if not case.gravity:
        ends.append(case.BAND_AT_STATIONARY_WALL)
    # Same grid as phi (refined if the shear-rate shape needs it): no interpolation.
    shapes = solve_linear(shape_problem, ends, tol=tol, initial_points=points)
    for shape in shapes:  # lambda > 0 keeps every shape one-signed; check, never assume
        if shape.w.min() < -1e-9 * np.abs(shape.w).max():
            raise ConvergenceError(
                "the shear rate of an extreme member changes sign inside the layer "
                "(lambda(y) is not positive): no admissible velocity",
                shape.residual,
            )
    members = tuple(
        VelocityMember(shape, *case.velocity_from_shape(float(shape.w[0]), shape.integral))
        for shape in shapes
    )
    convergence["u"] = _info(max(shapes, key=lambda sol: sol.points))
    solution = PlaneShearSolution(
        case=case,
        phi=phi,
        p_c=p_c,
        phi_second_derivative=d2phi,
        members=members,
        fraction=1.0,
        shear_stress_over_mu=shear_stress,
        phi_solution=vf,
        convergence=convergence,
    )
    if case.gravity or not select:
        return solution
    # No gravity: the family u = t u_A + (1 - t) u_B of the two extreme members.
    solution.fraction = solution.fraction_of(case.mid_velocity)
    return solution
