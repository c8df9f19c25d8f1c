"""Closed forms of the model written directly from MODEL.md, used as test oracles.

Only steady annular (cylindrical Couette) shear at constant volume fraction is treated
(MODEL.md section 6, "Closed form for constant phi").  The inner cylinder ``r = R_i`` moves
at ``u_w`` along ``theta``, the outer one ``r = R_o`` is fixed; lengths are in ``d_p``
(``d_p = 1``), velocities in ``u_w``.  With ``s = r d(u/r)/dr = u' - u/r`` and the friction
limit at the inner wall (``T / (mu R_i^2) = (mu_w/mu) P``), the velocity equation of
MODEL.md section 6 at uniform ``phi`` (where ``P = Pi(phi)`` cancels) reads

    s'' + s'/r - 4 s/r^2 = lambda(r) s,   lambda(r) = (1 - (mu_w/mu) R_i^2 / r^2) / ell^2,

a modified Bessel equation of order ``nu``, ``nu^2 = 4 - (mu_w/mu) (R_i/ell)^2``, in
``kappa r`` with ``kappa = 1/ell``: ``s = A I_nu(kappa r) + B K_nu(kappa r)``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ive, kve

__all__ = ["annular_constant_phi", "chute_constant_phi"]

Array = NDArray[np.float64]

#: Gauss-Legendre rule used on every panel of the quadrature of ``s/r``.
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(20)


def _basis(x: Array, x_ref: float, x_i: float, x_o: float, nu: float) -> tuple[Array, Array]:
    """The solution ``g`` vanishing at ``x_ref`` and ``dg/dx``, rescaled to stay finite.

    ``g(x) = [I_nu(x) K_nu(x_ref) - K_nu(x) I_nu(x_ref)] exp(-(x_o - x_i))`` with
    ``x = kappa r``; written with the exponentially scaled :func:`~scipy.special.ive` and
    :func:`~scipy.special.kve` so that neither factor overflows for any ``x`` in
    ``[x_i, x_o]`` (the rescaling is absorbed in the amplitude).  Derivatives from
    ``2 I_nu' = I_(nu-1) + I_(nu+1)`` and ``2 K_nu' = -(K_(nu-1) + K_(nu+1))``.
    """
    grow = np.exp(x - x_ref - (x_o - x_i))  # I_nu(x) K_nu(x_ref) / (ive(x) kve(x_ref))
    decay = np.exp(x_ref - x - (x_o - x_i))  # K_nu(x) I_nu(x_ref) / (kve(x) ive(x_ref))
    i_ref, k_ref = ive(nu, x_ref), kve(nu, x_ref)
    g = ive(nu, x) * k_ref * grow - kve(nu, x) * i_ref * decay
    di = 0.5 * (ive(nu - 1, x) + ive(nu + 1, x))
    dk = -0.5 * (kve(nu - 1, x) + kve(nu + 1, x))
    dg = di * k_ref * grow - dk * i_ref * decay
    return g, dg


def annular_constant_phi(
    inner_radius: float,
    outer_radius: float,
    slip: float,
    outer_slip: float,
    friction_ratio: float,
    ell: float,
    r: ArrayLike,
    member: Literal["inner", "outer"] = "inner",
) -> dict[str, Array | float]:
    """Steady annular shear at constant ``phi``: the modified-Bessel closed form.

    MODEL.md section 6, "Closed form for constant phi".  Solves
    ``s'' + s'/r - 4 s/r^2 = lambda(r) s`` with
    ``lambda(r) = (1 - friction_ratio R_i^2 / r^2) / ell^2``, ``s = r d(u/r)/dr``, by
    ``s = A I_nu(r/ell) + B K_nu(r/ell)``, with the slip conditions
    ``u(R_i) - 1 = K s(R_i)`` (inner, moving wall) and ``u(R_o) = -K_o s(R_o)`` (outer,
    fixed wall) and the member selected by ``member``.

    Parameters
    ----------
    inner_radius, outer_radius : float
        ``R_i`` and ``R_o``, in ``d_p``, with ``0 < R_i < R_o``.
    slip, outer_slip : float
        Slip lengths ``K`` (inner wall) and ``K_o`` (outer wall), in ``d_p``, ``>= 0``.
    friction_ratio : float
        ``mu_w / mu`` at the inner (moving) wall, ``>= 0``.
    ell : float
        Non-local length ``ell``, in ``d_p``, ``> 0``.
    r : array_like, shape (n,) or any shape
        Radii at which to evaluate, in ``d_p``, each in ``[R_i, R_o]``.
    member : {"inner", "outer"}
        ``"inner"``: ``u_A``, all the shear at the inner wall, ``s(R_o) = 0`` (hence
        ``u(R_o) = 0``); ``"outer"``: ``u_B``, the inner region turns rigidly with the
        wall, ``s(R_i) = 0`` (hence ``u(R_i) = 1``).

    Returns
    -------
    dict
        ``"u"``: azimuthal velocity ``u / u_w``; ``"s"``: ``s = u' - u/r`` (negative), in
        ``u_w / d_p``; ``"ds"``: ``ds/dr``, in ``u_w / d_p^2``; each an array shaped as
        ``r``.  ``"nu"``: the Bessel order (float).

    Raises
    ------
    ValueError
        If ``nu^2 = 4 - friction_ratio (R_i/ell)^2 <= 0`` (imaginary order, not available
        in :mod:`scipy.special`), for inconsistent geometry or parameters, or for ``r``
        outside ``[R_i, R_o]``.

    Notes
    -----
    With ``w = u/r``, ``s = r w'``, so ``w = a + c G(r)`` with ``s = c g(r)`` and
    ``G(r) = integral_{R_i}^r g(rho)/rho d rho``; the two slip conditions fix ``a`` and
    ``c``.  ``G`` is evaluated by composite 20-point Gauss-Legendre quadrature on panels
    no wider than ``min(ell, rho)/2`` (``rho`` the panel's left end: the integrand is
    entire apart from the pole of ``1/rho`` at 0), which is exact to rounding
    (~1e-15 relative, checked against :func:`scipy.integrate.quad` in the tests).
    """
    R_i, R_o = float(inner_radius), float(outer_radius)
    K, K_o, f, ell = float(slip), float(outer_slip), float(friction_ratio), float(ell)
    if not (np.isfinite(R_i) and np.isfinite(R_o) and 0 < R_i < R_o):
        raise ValueError(f"need 0 < inner_radius < outer_radius, got {R_i!r}, {R_o!r}")
    if not (np.isfinite(ell) and ell > 0):
        raise ValueError(f"ell must be finite and > 0, got {ell!r}")
    for name, value in (("slip", K), ("outer_slip", K_o), ("friction_ratio", f)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    if member not in ("inner", "outer"):
        raise ValueError(f"member must be 'inner' or 'outer', got {member!r}")
    nu2 = 4.0 - f * (R_i / ell) ** 2
    if nu2 <= 0:
        raise ValueError(
            f"nu^2 = 4 - friction_ratio (R_i/ell)^2 = {nu2:g} <= 0: the Bessel order is "
            "imaginary and this closed form does not apply"
        )
    nu = float(np.sqrt(nu2))
    r = np.asarray(r, dtype=float)
    if r.size and (np.any(~np.isfinite(r)) or r.min() < R_i or r.max() > R_o):
        raise ValueError(f"r must lie in [R_i, R_o] = [{R_i:g}, {R_o:g}]")

    kappa = 1.0 / ell
    x_i, x_o = kappa * R_i, kappa * R_o
    x_ref = x_o if member == "inner" else x_i

    def g_of(rho: Array) -> tuple[Array, Array]:
        g, dg = _basis(kappa * rho, x_ref, x_i, x_o, nu)
        return g, kappa * dg

    # G(rho) = integral_{R_i}^rho g/t dt at the sorted radii and R_o.
    flat = r.ravel()
    knots, inverse = np.unique(np.concatenate([[R_i], flat, [R_o]]), return_inverse=True)
    left, right = knots[:-1], knots[1:]
    counts = np.maximum(1, np.ceil((right - left) / (0.5 * np.minimum(ell, left))))
    counts = counts.astype(int)
    seg = np.repeat(np.arange(left.size), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    j = np.arange(seg.size) - start[seg]
    width = (right - left)[seg] / counts[seg]
    a = left[seg] + j * width
    t = a[:, None] + 0.5 * width[:, None] * (_GAUSS_NODES[None, :] + 1.0)
    g_t, _ = g_of(t)
    panels = 0.5 * width * np.sum(_GAUSS_WEIGHTS[None, :] * g_t / t, axis=1)
    pieces = np.add.reduceat(panels, start) if panels.size else np.zeros(0)
    G_knots = np.concatenate([[0.0], np.cumsum(pieces)])
    G = G_knots[inverse[1:-1]].reshape(r.shape)
    G_o = G_knots[-1]

    g_i, _ = g_of(np.array(R_i))
    g_o, _ = g_of(np.array(R_o))
    # w = a + c G: inner  R_i a - K g_i c = 1;  outer  R_o a + (R_o G_o + K_o g_o) c = 0.
    matrix = np.array([[R_i, -K * g_i], [R_o, R_o * G_o + K_o * g_o]])
    a_coef, c_coef = np.linalg.solve(matrix, np.array([1.0, 0.0]))
    g, dg = g_of(r)
    return {
        "u": r * (a_coef + c_coef * G),
        "s": c_coef * g,
        "ds": c_coef * dg,
        "nu": nu,
    }


def chute_constant_phi(
    gap: float, slip: float, friction_ratio: float, ell: float, x: ArrayLike
) -> dict[str, Array]:
    """Vertical chute flow at constant phi in closed form (Airy functions).

    With phi uniform the shear stress is linear across the channel and
    ``lambda = (1 - (mu_w/mu)(1 - 2x/W)) / ell^2 = alpha + beta x`` on the half
    ``0 <= x <= W/2``, so ``s'' = (alpha + beta x) s`` is Airy's equation in
    ``z = beta^(1/3) (x + alpha/beta)``: ``s = A Ai(z) + B Bi(z)`` with ``s(W/2) = 0``,
    ``u = u(0) + integral_0^x s`` (by quadrature of the closed-form ``s``), slip
    ``u(0) = K s(0)`` and the axis velocity ``u(W/2) = 1``.

    Returns ``{"u", "shear_rate"}`` at ``x`` (points of the half channel), shape (m,).
    """
    from scipy.special import airy

    x = np.asarray(x, dtype=float)
    half = gap / 2
    alpha = (1.0 - friction_ratio) / ell**2
    beta = 2.0 * friction_ratio / (gap * ell**2)
    scale = beta ** (1.0 / 3.0)

    def z(points: Array) -> Array:
        return scale * (points + alpha / beta)

    ai_b, _, bi_b, _ = airy(z(np.array(half)))
    A, B = bi_b, -ai_b  # s(W/2) = 0

    def s(points: Array) -> Array:
        ai, _, bi, _ = airy(z(points))
        return A * ai + B * bi

    def integral(points: Array) -> Array:
        """``integral_0^x s`` by Gauss-Legendre on ``[0, x]`` (``s`` is entire: 60 nodes
        are exact to roundoff here; :func:`scipy.special.itairy` is good to 1e-8 only)."""
        nodes, weights = np.polynomial.legendre.leggauss(60)
        ends = np.atleast_1d(points)[:, None]
        values = s(0.5 * ends * (nodes + 1.0))
        return (0.5 * ends[:, 0]) * (values @ weights)

    s_wall = float(s(np.array(0.0)))
    c = 1.0 / (float(integral(np.array(half))[0]) + slip * s_wall)
    return {"u": c * (slip * s_wall + integral(x)), "shear_rate": c * s(x)}
