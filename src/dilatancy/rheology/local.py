"""Local critical-state plasticity, equations (2.1)-(2.4) of Dsouza & Nott (2020).

Extended von Mises yield condition (2.2): ``tau = sqrt(sigma':sigma')``,
``Y = sqrt(2) mu p_c Yhat(p/p_c)``, ``Yhat(x) = n x - (n - 1) x^(n/(n-1))``; associated
flow rule (2.3) and its stress-explicit inverse (2.4).  All functions are vectorised over
leading axes: tensors have shape (..., 3, 3), scalars shape (...).  Stresses are in any
consistent unit, rates in any consistent unit (the model is rate independent).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.rheology.tensors import check_tensor, deviator, double_dot, trace

__all__ = [
    "flow_rule",
    "pressure_of",
    "shear_rate_of",
    "shear_stress_invariant",
    "stress_from_rates",
    "yield_function",
    "yield_shape",
    "yield_shape_derivative",
]

Array = NDArray[np.float64]


def _check_material(mu: float, n: float) -> None:
    if not mu > 0:
        raise ParameterError(f"mu must be > 0 (material friction coefficient), got {mu!r}")
    if not n > 1:
        raise ParameterError(f"n must be > 1 (yield-surface exponent), got {n!r}")


def yield_shape(x: ArrayLike, n: float) -> Array:
    """``Yhat(x) = n x - (n - 1) x^(n/(n-1))`` (2.2), with ``x = p/p_c >= 0``; ``Yhat(1) = 1``."""
    x = np.asarray(x, dtype=float)
    return n * x - (n - 1) * x ** (n / (n - 1))


def yield_shape_derivative(x: ArrayLike, n: float) -> Array:
    """``dYhat/dx = n (1 - x^(1/(n-1)))``; zero at the critical state ``x = 1``."""
    x = np.asarray(x, dtype=float)
    return n * (1 - x ** (1 / (n - 1)))


def pressure_of(sigma: ArrayLike) -> Array:
    """``p = -tr(sigma)/3``; ``sigma`` shape (..., 3, 3), result shape (...)."""
    return -trace(check_tensor("sigma", sigma)) / 3


def shear_stress_invariant(sigma: ArrayLike) -> Array:
    """``tau = (sigma':sigma')^(1/2)`` (2.2a), shape (...)."""
    s = deviator(check_tensor("sigma", sigma))
    return np.sqrt(double_dot(s, s))


def shear_rate_of(D: ArrayLike) -> Array:
    """``gdot = (2 D':D')^(1/2)`` for the deformation rate ``D`` shape (..., 3, 3)."""
    d = deviator(check_tensor("D", D))
    return np.sqrt(2 * double_dot(d, d))


def yield_function(sigma: ArrayLike, p_c: ArrayLike, mu: float, n: float) -> Array:
    """``F = tau - Y`` (2.1a) with ``Y = sqrt(2) mu p_c Yhat(p/p_c)`` (2.2b), shape (...).

    ``F = 0`` on the yield surface, ``F < 0`` inside it.
    """
    _check_material(mu, n)
    p_c = np.asarray(p_c, dtype=float)
    p = pressure_of(sigma)
    return shear_stress_invariant(sigma) - np.sqrt(2) * mu * p_c * yield_shape(p / p_c, n)


def flow_rule(
    sigma: ArrayLike, p_c: ArrayLike, shear_rate: ArrayLike, mu: float, n: float
) -> Array:
    """Deformation rate ``D`` from a stress on the yield surface, (2.3).

    ``D' = gdot sigma' / (2 mu p_c Yhat)`` and ``div u = gdot mu p_c dYhat/dp
    = gdot mu Yhat'(p/p_c)``; the result is ``D = D' + (div u / 3) I``.

    Parameters
    ----------
    sigma : array_like, shape (..., 3, 3)
        Stress on the yield surface (compression negative).
    p_c : array_like, shape (...)
        Critical-state pressure ``Pi(phi)``.
    shear_rate : array_like, shape (...)
        ``gdot`` (> 0): the flow rule fixes only the direction of ``D`` and the ratio
        ``div u / gdot``; the magnitude is the plastic multiplier.
    mu, n : float
        Friction coefficient (> 0) and yield-surface exponent (> 1).

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    _check_material(mu, n)
    sigma = check_tensor("sigma", sigma)
    p_c = np.asarray(p_c, dtype=float)
    gdot = np.asarray(shear_rate, dtype=float)
    x = pressure_of(sigma) / p_c
    yhat = yield_shape(x, n)
    if np.any(yhat <= 0):
        raise ParameterError("p/p_c must be in (0, (n/(n-1))^(n-1)) where Yhat > 0")
    d_dev = (gdot / (2 * mu * p_c * yhat))[..., None, None] * deviator(sigma)
    div_u = gdot * mu * yield_shape_derivative(x, n)
    return d_dev + (div_u / 3)[..., None, None] * np.eye(3)


def stress_from_rates(D: ArrayLike, p_c: ArrayLike, mu: float, n: float) -> Array:
    """Stress-explicit inverse of the flow rule, (2.4).

    ``sigma = -p I + (2 mu p_c Yhat(p/p_c) / gdot) D'`` with
    ``p = p_c (1 - div u / (n mu gdot))^(n-1)``.

    Parameters
    ----------
    D : array_like, shape (..., 3, 3)
        Deformation rate, with ``gdot = (2 D':D')^(1/2) > 0``.
    p_c : array_like, shape (...)
        Critical-state pressure.
    mu, n : float
        Friction coefficient (> 0) and yield-surface exponent (> 1).

    Returns
    -------
    ndarray, shape (..., 3, 3)

    Raises
    ------
    ParameterError
        If ``gdot = 0`` (the local model is then indeterminate) or
        ``div u / gdot >= n mu`` (dilation faster than the yield surface allows).
    """
    _check_material(mu, n)
    D = check_tensor("D", D)
    p_c = np.asarray(p_c, dtype=float)
    gdot = shear_rate_of(D)
    if np.any(gdot <= 0):
        raise ParameterError("the shear rate gdot = (2 D':D')^(1/2) must be > 0")
    ratio = 1 - trace(D) / (n * mu * gdot)
    if np.any(ratio <= 0):
        raise ParameterError("div u / gdot must be < n mu (2.4b)")
    p = p_c * ratio ** (n - 1)
    coefficient = 2 * mu * p_c * yield_shape(p / p_c, n) / gdot
    return -p[..., None, None] * np.eye(3) + coefficient[..., None, None] * deviator(D)
