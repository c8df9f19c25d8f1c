"""Vertical chute flow written directly for :func:`scipy.integrate.solve_bvp`: a reference.

An independent formulation of the boundary-value problem of
:mod:`dilatancy.flows.vertical_chute`, stated from the balances as one coupled system on
the half channel ``0 <= x <= b = W/2`` with solve_bvp's own mesh, for the tests:

    phi'' = (Pi(phi) - P) / (ell^2 Pi'(phi))                      (2.9b), p_c = P uniform
    F'    = phi                                                   the weight from the wall
    u'''  = (P - (mu_w/mu) P (1 - F/F_b)) / (ell^2 Pi(phi)) u'     (2.9a) with the z-balance

with ``F_b = F(b)`` an unknown parameter, ``P`` an unknown constant (``P' = 0``), and the
conditions ``phi(0) = phi_w``, ``phi'(b) = 0``, ``F(0) = 0``, ``F(b) = F_b``, slip
``u(0) = K u'(0)``, ``u'(b) = 0``, ``u(b) = 1``, and the one that fixes ``P``:
``F_b = (mu_w/mu) mu P``, ``F_b = b phi_bar`` or ``P = N``.  Variable phi only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_bvp

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.flows.vertical_chute import VerticalChute

__all__ = ["solve_chute_with_solve_bvp"]

Array = NDArray[np.float64]


def solve_chute_with_solve_bvp(case: VerticalChute, tol: float = 1e-8, nodes: int = 201):
    """Solve ``case`` with :func:`scipy.integrate.solve_bvp` on the half channel.

    States ``(phi, dphi, F, P, u, du, d2u)``; the parameter ``F_b``.  Returns solve_bvp's
    solution (``sol.sol(x)`` evaluates the states, ``sol.names`` lists them).
    """
    if case.constant_phi:
        raise ParameterError("the solve_bvp reference does not treat constant_phi")
    Pi, ell2, K, r = case.closure, case.ell**2, case.slip, case.friction_ratio
    b = case.gap / 2
    x = np.linspace(0.0, b, nodes)
    phi_c, P0 = case.uniform_state()
    layer = np.exp(-x / (0.4 * case.ell))
    phi = phi_c + (case.wall_phi - phi_c) * layer
    F = np.concatenate([[0.0], np.cumsum(0.5 * (phi[1:] + phi[:-1]) * np.diff(x))])
    u = 1.0 - (1.0 - K / (K + 1.0)) * (1.0 - x / b) ** 2  # u(b) = 1, u'(b) = 0

    def fun(x: Array, z: Array, p: Array) -> Array:
        phi, dphi, F, P, _u, du, d2u = z
        Pi0 = Pi.pressure(phi)
        stress = r * P * (1.0 - F / p[0])
        return np.vstack(
            [
                dphi,
                (Pi0 - P) / (ell2 * Pi.pressure_derivative(phi)),
                phi,
                np.zeros_like(phi),
                du,
                d2u,
                (P - stress) / (ell2 * Pi0) * du,
            ]
        )

    def bc(za: Array, zb: Array, p: Array) -> Array:
        if case.friction is not None:
            pressure = p[0] - r * case.friction * za[3]
        elif case.mean_phi is not None:
            pressure = zb[2] - b * case.mean_phi
        else:
            pressure = za[3] - case.normal_stress
        return np.array(
            [
                za[0] - case.wall_phi,
                zb[1],
                za[2],
                zb[2] - p[0],
                pressure,
                za[4] - K * za[5],
                zb[5],
                zb[4] - 1.0,
            ]
        )

    z0 = np.vstack(
        [
            phi,
            np.gradient(phi, x),
            F,
            np.full_like(x, P0),
            u,
            np.gradient(u, x),
            np.gradient(np.gradient(u, x), x),
        ]
    )
    sol = solve_bvp(fun, bc, x, z0, p=[F[-1]], tol=tol, bc_tol=tol, max_nodes=200_000)
    if not sol.success:
        raise ConvergenceError(f"solve_bvp: {sol.message}", float(np.max(sol.rms_residuals)))
    sol.names = ("phi", "dphi", "F", "P", "u", "du", "d2u")
    return sol
