"""Plane shear written directly for :func:`scipy.integrate.solve_bvp`: a reference.

An independent formulation of the same boundary-value problems as
:mod:`dilatancy.flows.plane_shear` (the coupled first-order system of MODEL.md section 4,
stated here on its own, with solve_bvp's own mesh refinement), as a user of scipy would
write it.  Used to cross-check the spectral solver in the tests and as the baseline of the
speed benchmark.  Limited to what solve_bvp can state directly: the antisymmetric member
(``mid_velocity = 0.5``, selected by ``integral u dy = W/2``) with equal wall volume
fractions, and the gravity case.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_bvp

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.flows.plane_shear import PlaneShear

__all__ = ["solve_with_solve_bvp"]

Array = NDArray[np.float64]


def solve_with_solve_bvp(case: PlaneShear, tol: float = 1e-8, nodes: int = 101):
    """Solve ``case`` with :func:`scipy.integrate.solve_bvp`; return its solution object.

    States, no gravity: ``(phi, phi', Q, P, u, u', u'', U)`` with ``Q' = phi``,
    ``P' = 0``, ``U' = u``; gravity: ``(phi, phi', p_c, u, u', u'')``.  The returned
    ``sol.sol(y)`` evaluates them; ``sol.names`` lists them.
    """
    if case.constant_phi:
        raise ParameterError("the solve_bvp reference does not treat constant_phi")
    Pi, ell2, K, r = case.closure, case.ell**2, case.slip, case.friction_ratio
    if not case.gravity and not (case.wall_phi == case.base_phi and case.mid_velocity == 0.5):
        raise ParameterError("the solve_bvp reference treats only the antisymmetric member")
    L = case.extent
    y = np.linspace(0.0, L, nodes)
    phi_guess, constants = case.volume_fraction_guess()
    phi = phi_guess(y)
    running = np.concatenate([[0.0], np.cumsum(0.5 * (phi[1:] + phi[:-1]) * np.diff(y))])

    if case.gravity:
        N = case.normal_stress
        names = ("phi", "dphi", "p_c", "u", "du", "d2u")

        def fun(y: Array, z: Array) -> Array:
            phi, dphi, p_c, _u, du, d2u = z
            P0 = Pi.pressure(phi)
            return np.vstack(
                [
                    dphi,
                    (P0 - p_c) / (ell2 * Pi.pressure_derivative(phi)),
                    phi,
                    du,
                    d2u,
                    (p_c - r * N) / (ell2 * P0) * du,
                ]
            )

        def bc(za: Array, zb: Array) -> Array:
            return np.array(
                [
                    za[0] - case.wall_phi,
                    za[2] - N,
                    zb[1],
                    za[3] - 1 - K * za[4],
                    zb[3],
                    zb[4],
                ]
            )

        u0 = np.clip(1 - y / min(L, case.ell), 0, None)
        z0 = np.vstack(
            [phi, np.gradient(phi, y), N + running, u0, np.gradient(u0, y), np.zeros_like(y)]
        )
    else:
        W = case.gap
        names = ("phi", "dphi", "Q", "P", "u", "du", "d2u", "U")
        zeta2 = (1 - r) / ell2

        def fun(y: Array, z: Array) -> Array:
            phi, dphi, _Q, P, u, du, d2u, _U = z
            P0 = Pi.pressure(phi)
            return np.vstack(
                [
                    dphi,
                    (P0 - P) / (ell2 * Pi.pressure_derivative(phi)),
                    phi,
                    np.zeros_like(phi),
                    du,
                    d2u,
                    zeta2 * P / P0 * du,
                    u,
                ]
            )

        def bc(za: Array, zb: Array) -> Array:
            return np.array(
                [
                    za[0] - case.wall_phi,
                    zb[0] - case.base_phi,
                    za[2],
                    zb[2] - W * case.mean_phi,
                    za[4] - 1 - K * za[5],
                    zb[4] + K * zb[5],
                    za[7],
                    zb[7] - W / 2,
                ]
            )

        u0 = 1 - y / W
        P = np.full_like(y, constants[0])
        z0 = np.vstack(
            [
                phi,
                np.gradient(phi, y),
                running,
                P,
                u0,
                -np.ones_like(y) / W,
                np.zeros_like(y),
                y - y**2 / (2 * W),
            ]
        )

    sol = solve_bvp(fun, bc, y, z0, tol=tol, bc_tol=tol, max_nodes=200_000)
    if not sol.success:
        raise ConvergenceError(f"solve_bvp: {sol.message}", float(np.max(sol.rms_residuals)))
    sol.names = names
    return sol
