"""Annular shear written directly for :func:`scipy.integrate.solve_bvp`: a reference.

An independent formulation of steady annular (cylindrical Couette) shear without gravity,
MODEL.md section 6, stated as a first-order system for scipy's collocation solver with its
own mesh refinement, as a user of scipy would write it.  It does not use the package's
solvers; it serves as a test oracle and benchmark baseline.  Limited to the member ``u_A``
(``s(R_o) = 0``: all the shear at the inner, moving wall), the default of MODEL.md
section 6.

Units: lengths in ``d_p`` (``d_p = 1``), velocities in ``u_w`` (the inner wall's speed),
stresses in the unit of the closure ``Pi`` (without gravity its scale ``alpha`` cancels).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import cumulative_trapezoid, solve_bvp, trapezoid
from scipy.optimize import OptimizeResult

from dilatancy.errors import ConvergenceError, ParameterError

__all__ = ["solve_annular_with_solve_bvp"]

Array = NDArray[np.float64]


def _phi_guess(case: Any, r: Array) -> tuple[Array, float]:
    """Volume fraction guess with a layer of thickness ``0.4 ell`` at each wall.

    ``phi = phi_b (1 - e_i - e_o) + phi_0 e_i + phi_1 e_o`` with
    ``e_i = exp(-(r - R_i)/delta)``, ``e_o = exp(-(R_o - r)/delta)``, ``delta = 0.4 ell``,
    and the bulk value ``phi_b`` chosen (linearly) so that the area mean is ``phi_bar``.
    Returns the guess at ``r`` and ``phi_b``.
    """
    R_i, R_o = case.inner_radius, case.outer_radius
    delta = 0.4 * case.ell
    e_i = np.exp(-(r - R_i) / delta)
    e_o = np.exp(-(R_o - r) / delta)
    fine = np.linspace(R_i, R_o, 4001)
    weight = fine * 2.0 / (R_o**2 - R_i**2)

    def area_mean(values: Array) -> float:
        return float(trapezoid(values * weight, fine))

    f_i = np.exp(-(fine - R_i) / delta)
    f_o = np.exp(-(R_o - fine) / delta)
    bulk_weight = area_mean(1.0 - f_i - f_o)
    walls = area_mean(case.wall_phi * f_i + case.outer_phi * f_o)
    phi_b = (case.mean_phi - walls) / bulk_weight
    Pi = case.closure
    span = Pi.phi_max - Pi.phi_min
    phi_b = float(np.clip(phi_b, Pi.phi_min + 1e-3 * span, Pi.phi_max - 1e-3 * span))
    phi = phi_b * (1.0 - e_i - e_o) + case.wall_phi * e_i + case.outer_phi * e_o
    return phi, phi_b


def _velocity_guess(case: Any, r: Array) -> tuple[Array, Array, Array]:
    """``(u, s, s')`` decaying from the inner wall over ``ell``, meeting every condition.

    ``u/r = c F(x)``, ``x = r - R_i``, ``L = R_o - R_i``, with
    ``F = [exp(-x/ell) - exp(-L/ell) (1 + (L - x)/ell)] / [1 - exp(-L/ell) (1 + L/ell)]``
    so that ``F(0) = 1`` and ``F(L) = F'(L) = 0`` (``u(R_o) = s(R_o) = 0``); ``c`` meets
    the inner slip condition ``u(R_i) - 1 = K s(R_i)``.
    """
    R_i, R_o, ell, K = case.inner_radius, case.outer_radius, case.ell, case.slip
    x, L = r - R_i, R_o - R_i
    eL = np.exp(-L / ell)
    den = 1.0 - eL * (1.0 + L / ell)
    F = (np.exp(-x / ell) - eL * (1.0 + (L - x) / ell)) / den
    dF = (-np.exp(-x / ell) + eL) / (ell * den)
    d2F = np.exp(-x / ell) / (ell**2 * den)
    dF0 = (eL - 1.0) / (ell * den)
    c = 1.0 / (R_i * (1.0 - K * dF0))
    return c * r * F, c * r * dF, c * (dF + r * d2F)


def solve_annular_with_solve_bvp(case: Any, tol: float = 1e-8, nodes: int = 101) -> OptimizeResult:
    """Solve steady annular shear (member ``u_A``) with :func:`scipy.integrate.solve_bvp`.

    MODEL.md section 6.  Variable ``phi``: states ``(phi, phi', A, P, u, s, s')`` on
    ``R_i <= r <= R_o`` with

    - ``phi'' = (Pi(phi) - P) / (ell^2 Pi'(phi)) - phi'/r`` (the phi equation
      ``Pi(phi) - ell^2 Pi'(phi) (phi'' + phi'/r) = P``),
    - ``A' = phi r``, ``P' = 0`` (``P`` the uniform critical-state pressure),
    - ``u' = s + u/r`` (definition of ``s = r d(u/r)/dr``),
    - ``s'' = (P - T/(mu r^2)) s / (ell^2 Pi(phi)) - s'/r + 4 s/r^2`` with
      ``T/mu = (mu_w/mu) P R_i^2`` (friction limit at the inner wall);

    and the conditions ``phi(R_i) = phi_0``, ``phi(R_o) = phi_1``, ``A(R_i) = 0``,
    ``A(R_o) = phi_bar (R_o^2 - R_i^2)/2`` (area mean), ``u(R_i) - 1 = K s(R_i)``,
    ``u(R_o) = -K_o s(R_o)``, ``s(R_o) = 0`` (member ``u_A``).  Constant ``phi``
    (``case.constant_phi``): ``phi = phi_bar``, ``P = Pi(phi_bar)`` cancels, states
    ``(u, s, s')`` with ``s'' = (1 - (mu_w/mu) R_i^2/r^2) s / ell^2 - s'/r + 4 s/r^2``.

    Parameters
    ----------
    case : object
        Any object with attributes ``inner_radius``, ``outer_radius`` (``R_i < R_o``, in
        ``d_p``), ``slip``, ``outer_slip`` (``K``, ``K_o``, in ``d_p``),
        ``friction_ratio`` (``mu_w/mu`` at the inner wall), ``wall_phi``, ``outer_phi``,
        ``mean_phi`` (``phi_0 = phi(R_i)``, ``phi_1 = phi(R_o)``, area mean
        ``phi_bar``), ``ell`` (in ``d_p``), ``constant_phi`` (bool) and ``closure``
        (with ``pressure``, ``pressure_derivative``, ``volume_fraction``, ``phi_min``,
        ``phi_max``).
    tol : float
        Relative collocation tolerance of :func:`solve_bvp` (also its ``bc_tol``).
    nodes : int
        Number of nodes of the initial uniform mesh.

    Returns
    -------
    scipy.optimize.OptimizeResult
        The :func:`solve_bvp` result: ``sol.sol(r)`` evaluates the states, shape
        ``(n_states, len(r))``, in the order of the extra attribute ``sol.names``
        (``("phi", "dphi", "A", "P", "u", "s", "ds")``, or ``("u", "s", "ds")`` at
        constant phi).  ``u`` is in ``u_w``, ``s`` in ``u_w/d_p``, ``ds`` in
        ``u_w/d_p^2``, ``P`` in the closure's stress unit, ``A`` in ``d_p^2``.

    Raises
    ------
    ParameterError
        For inconsistent geometry, or volume fractions outside the closure's domain.
    ConvergenceError
        If :func:`solve_bvp` does not converge (or its Newton iterates leave the
        closure's domain); ``residual`` is the largest RMS collocation residual
        (``inf`` when an iterate left the domain).
    """
    R_i, R_o = float(case.inner_radius), float(case.outer_radius)
    if not 0 < R_i < R_o:
        raise ParameterError(f"need 0 < inner_radius < outer_radius, got {R_i!r}, {R_o!r}")
    ell2, f = float(case.ell) ** 2, float(case.friction_ratio)
    K, K_o = float(case.slip), float(case.outer_slip)
    torque = f * R_i**2  # T / (mu P)
    r = np.linspace(R_i, R_o, nodes)
    u0, s0, ds0 = _velocity_guess(case, r)

    if case.constant_phi:
        names: tuple[str, ...] = ("u", "s", "ds")

        def fun(r: Array, z: Array) -> Array:
            u, s, ds = z
            return np.vstack(
                [s + u / r, ds, (1.0 - torque / r**2) * s / ell2 - ds / r + 4.0 * s / r**2]
            )

        def bc(za: Array, zb: Array) -> Array:
            return np.array([za[0] - 1.0 - K * za[1], zb[0] + K_o * zb[1], zb[1]])

        z0 = np.vstack([u0, s0, ds0])
    else:
        Pi = case.closure
        for name in ("wall_phi", "outer_phi", "mean_phi"):
            value = float(getattr(case, name))
            if not Pi.phi_min < value < Pi.phi_max:
                raise ParameterError(
                    f"{name} must be in ({Pi.phi_min:g}, {Pi.phi_max:g}) (phi_min, phi_max), "
                    f"got {value!r}"
                )
        names = ("phi", "dphi", "A", "P", "u", "s", "ds")
        target = case.mean_phi * (R_o**2 - R_i**2) / 2.0

        def fun(r: Array, z: Array) -> Array:
            phi, dphi, _A, P, u, s, ds = z
            P0 = Pi.pressure(phi)
            return np.vstack(
                [
                    dphi,
                    (P0 - P) / (ell2 * Pi.pressure_derivative(phi)) - dphi / r,
                    phi * r,
                    np.zeros_like(phi),
                    s + u / r,
                    ds,
                    (P - torque * P / r**2) * s / (ell2 * P0) - ds / r + 4.0 * s / r**2,
                ]
            )

        def bc(za: Array, zb: Array) -> Array:
            return np.array(
                [
                    za[0] - case.wall_phi,
                    zb[0] - case.outer_phi,
                    za[2],
                    zb[2] - target,
                    za[4] - 1.0 - K * za[5],
                    zb[4] + K_o * zb[5],
                    zb[5],
                ]
            )

        phi, phi_b = _phi_guess(case, r)
        dphi = np.gradient(phi, r)
        running = cumulative_trapezoid(phi * r, r, initial=0.0)
        P = np.full_like(r, float(Pi.pressure(phi_b)))
        z0 = np.vstack([phi, dphi, running, P, u0, s0, ds0])

    try:
        sol = solve_bvp(fun, bc, r, z0, tol=tol, bc_tol=tol, max_nodes=200_000)
    except ParameterError as exc:  # a Newton iterate left (phi_min, phi_max)
        raise ConvergenceError(f"solve_bvp left the closure's domain: {exc}", np.inf) from exc
    if not sol.success:
        raise ConvergenceError(f"solve_bvp: {sol.message}", float(np.max(sol.rms_residuals)))
    sol.names = names
    return sol
