"""Facade: wire a flow's declared problems to the solver and assemble the solution."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.solution import PlaneShearSolution
from dilatancy.solvers.chebyshev import ChebyshevSolution, solve

__all__ = ["solve_plane_shear"]

Array = NDArray[np.float64]

#: Relative tolerance by which a requested mid-plane velocity may exceed the admissible
#: range (roundoff of the two extreme members), never more.
_RANGE_SLACK = 1e-12


def _info(sol: ChebyshevSolution) -> dict[str, Any]:
    return {
        "points": sol.points,
        "newton_iterations": sol.newton_iterations,
        "residual": sol.residual,
        "coefficient_tail": sol.coefficient_tail,
    }


def _solve_volume_fraction(case: PlaneShear, tol: float) -> ChebyshevSolution:
    """Solve the volume-fraction problem; fall back on continuation in the wall values.

    Continuation starts from the wall value(s) of the nearly uniform state (the mean
    without gravity, ``Pi^-1(N)`` with gravity) and walks to the requested ones, halving
    the step when Newton's method fails.
    """
    try:
        return solve(case.volume_fraction_problem(), case.volume_fraction_guess(), tol=tol)
    except ConvergenceError as first_error:
        failure = first_error
    if case.gravity:
        start = {"wall_phi": float(case.closure.volume_fraction(case.normal_stress))}
    else:
        start = {"wall_phi": case.mean_phi, "base_phi": case.mean_phi}
    target = {name: getattr(case, name) for name in start}
    current = case.replace(**start)
    sol = solve(current.volume_fraction_problem(), current.volume_fraction_guess(), tol=tol)
    s, ds = 0.0, 0.25
    while s < 1.0:
        trial_s = min(1.0, s + ds)
        values = {k: start[k] + trial_s * (target[k] - start[k]) for k in start}
        trial = case.replace(**values)
        try:
            sol = solve(trial.volume_fraction_problem(), sol, tol=tol)
            s = trial_s
            ds = min(2 * ds, 0.5)
        except ConvergenceError as exc:
            ds /= 2
            failure = exc
            if ds < 1e-4:
                raise ConvergenceError(
                    f"volume-fraction problem did not converge (continuation stalled at "
                    f"{s:.4f} of the way to the wall values)",
                    failure.residual,
                ) from None
    return sol


def solve_plane_shear(case: PlaneShear, tol: float = 1e-11) -> PlaneShearSolution:
    """Solve steady plane shear (section 3 of Dsouza & Nott 2020).

    Parameters
    ----------
    case : PlaneShear
        The validated parameters.
    tol : float
        Relative accuracy target of the spectral solver (Newton update and Chebyshev
        coefficient tail).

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
    convergence: dict[str, dict[str, Any]] = {}
    vf: ChebyshevSolution | None = None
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
    else:
        vf = _solve_volume_fraction(case, tol)
        convergence["phi"] = _info(vf)
        pc_index = vf.problem.names.index("p_c")

        def phi(y: Array) -> Array:
            return vf(y)[0]

        def p_c(y: Array) -> Array:
            return vf(y)[pc_index]

        def d2phi(y: Array) -> Array:
            return vf.derivative(y)[1]

    coefficient = case.velocity_coefficient(phi, p_c)
    shear_stress = -case.friction_ratio * float(p_c(np.array([0.0]))[0])
    zero = lambda y: np.zeros(np.shape(y))  # noqa: E731 - the constant guess
    guess = lambda y: np.stack([zero(y), zero(y), zero(y)])  # noqa: E731

    if case.gravity:
        sol = solve(case.velocity_problem(coefficient, "base"), guess, tol=tol)
        convergence["u"] = _info(sol)
        return PlaneShearSolution(
            case=case,
            velocity=lambda y: sol(y)[0],
            shear=lambda y: sol(y)[1],
            phi=phi,
            p_c=p_c,
            shear_stress_over_mu=shear_stress,
            mid_velocity_range=None,
            velocity_third_derivative=lambda y: sol.derivative(y)[2],
            phi_second_derivative=d2phi,
            phi_solution=vf,
            convergence=convergence,
        )

    # No gravity: the family u = t u_A + (1 - t) u_B of the two extreme members.
    band_a = solve(case.velocity_problem(coefficient, "moving_wall_band"), guess, tol=tol)
    band_b = solve(case.velocity_problem(coefficient, "stationary_wall_band"), guess, tol=tol)
    convergence["u"] = _info(band_a if band_a.points >= band_b.points else band_b)
    mid = np.array([case.gap / 2])
    m_a, m_b = float(band_a(mid)[0, 0]), float(band_b(mid)[0, 0])
    t = (case.mid_velocity - m_b) / (m_a - m_b)
    slack = _RANGE_SLACK * max(1.0, abs(m_a - m_b))
    lo, hi = min(m_a, m_b), max(m_a, m_b)
    if not lo - slack <= case.mid_velocity <= hi + slack:
        raise ParameterError(
            f"mid_velocity must be in [{lo:.6g}, {hi:.6g}] for these parameters (outside, "
            f"the shear rate would change sign in the layer), got {case.mid_velocity!r}"
        )
    t = min(max(t, 0.0), 1.0)  # only roundoff beyond the range reaches here

    def velocity(y: Array) -> Array:
        return t * band_a(y)[0] + (1 - t) * band_b(y)[0]

    def shear(y: Array) -> Array:
        return t * band_a(y)[1] + (1 - t) * band_b(y)[1]

    return PlaneShearSolution(
        case=case,
        velocity=velocity,
        shear=shear,
        phi=phi,
        p_c=p_c,
        shear_stress_over_mu=shear_stress,
        mid_velocity_range=(lo, hi),
        velocity_third_derivative=lambda y: (
            t * band_a.derivative(y)[2] + (1 - t) * band_b.derivative(y)[2]
        ),
        phi_second_derivative=d2phi,
        phi_solution=vf,
        convergence=convergence,
    )
