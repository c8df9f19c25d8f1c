"""Chebyshev spectral primitives on an interval ``[a, b]``: points, differentiation,
integration, quadrature and interpolation matrices.

Points are the Chebyshev-Lobatto points ``x_j = cos(pi j / N)``, ``j = 0..N``, mapped to
``y_j = a + (b - a)(1 - x_j)/2`` so that they *ascend* from ``a`` to ``b``.  All operators
act on values at these points (shape (N+1,)) and are cached per ``N`` on the reference
interval, then scaled.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike, NDArray

__all__ = ["Grid", "barycentric_matrix", "chebyshev_coefficients", "grid", "running_integral_row"]

Array = NDArray[np.float64]


def chebyshev_coefficients(values: Array) -> Array:
    """Chebyshev coefficients of the interpolant through values at Lobatto points.

    ``values`` has shape (..., N+1), in the order of :func:`grid` (x descending); the
    result has the same shape, ``c[..., k]`` multiplying ``T_k``.
    """
    values = np.asarray(values, dtype=float)
    N = values.shape[-1] - 1
    ext = np.concatenate([values, values[..., -2:0:-1]], axis=-1)
    c = np.real(np.fft.fft(ext, axis=-1))[..., : N + 1] / N
    c[..., 0] /= 2
    c[..., -1] /= 2
    return c


def barycentric_matrix(x: Array, w: Array, t: Array) -> Array:
    """Matrix of barycentric interpolation from nodes ``x`` (weights ``w``) onto ``t``.

    Shape (len(t), len(x)); rows for ``t`` equal to a node pick that node exactly.
    """
    diff = np.asarray(t, dtype=float)[:, None] - x[None, :]
    exact = diff == 0
    if not exact.any():
        M = w / diff
        M /= M.sum(axis=1, keepdims=True)
        return M
    diff[exact] = 1.0
    M = w / diff
    M /= M.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    M[rows] = exact[rows]
    return M


@dataclass(frozen=True)
class _Reference:
    x: Array  # (N+1,) Lobatto points, descending from 1
    weights: Array  # barycentric weights
    D: Array  # d/dx
    D2: Array  # d^2/dx^2
    cumulative: Array  # integral from x = 1 to x_j (dx), as a matrix on values
    quadrature: Array  # Clenshaw-Curtis weights on [-1, 1]
    to_coefficients: Array  # values -> Chebyshev coefficients


@lru_cache(maxsize=128)
def _reference(N: int) -> _Reference:
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    w = (-1.0) ** j
    w[0] *= 0.5
    w[-1] *= 0.5
    # Differentiation matrix (Trefethen, Spectral Methods in MATLAB, cheb.m), with the
    # diagonal from the negative row sums for accuracy.
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** j
    dx = x[:, None] - x[None, :] + np.eye(N + 1)
    D = (c[:, None] / c[None, :]) / dx
    D -= np.diag(D.sum(axis=1))
    # Integration through coefficient space: values -> coefficients -> antiderivative
    # vanishing at x = 1 -> values.  Exact for the degree-N interpolant.
    to_coefficients = chebyshev_coefficients(np.eye(N + 1)).T  # (N+1, N+1)
    antiderivative = cheb.chebint(to_coefficients, lbnd=1.0, axis=0)  # (N+2, N+1)
    cumulative = cheb.chebvander(x, N + 1) @ antiderivative
    quadrature = -cumulative[-1]  # integral from -1 to 1
    return _Reference(x, w, D, D @ D, cumulative, quadrature, to_coefficients)


@dataclass(frozen=True)
class Grid:
    """Lobatto points and operators on ``[a, b]``.

    Attributes
    ----------
    y : ndarray, shape (N+1,)
        Points, ascending from ``a`` to ``b``.
    D, D2 : ndarray, shape (N+1, N+1)
        First and second derivative in ``y``.
    cumulative : ndarray, shape (N+1, N+1)
        ``(cumulative @ f)[j] = integral_a^{y_j} f dy``.
    quadrature : ndarray, shape (N+1,)
        ``quadrature @ f = integral_a^b f dy`` (Clenshaw-Curtis).
    to_coefficients : ndarray, shape (N+1, N+1)
        ``to_coefficients @ f``: the Chebyshev coefficients of the interpolant (as
        :func:`chebyshev_coefficients`, without the transform's set-up cost on small
        grids).
    """

    domain: tuple[float, float]
    y: Array
    D: Array
    D2: Array
    cumulative: Array
    quadrature: Array
    to_coefficients: Array
    _ref: _Reference

    @property
    def size(self) -> int:
        """Number of points ``N + 1``."""
        return self.y.size

    def interpolation_matrix(self, t: ArrayLike) -> Array:
        """Matrix mapping values at :attr:`y` to the interpolant at ``t``, shape (m, N+1)."""
        a, b = self.domain
        s = 1 - 2 * (np.atleast_1d(np.asarray(t, dtype=float)) - a) / (b - a)
        return barycentric_matrix(self._ref.x, self._ref.weights, s)


@lru_cache(maxsize=256)
def grid(domain: tuple[float, float], points: int) -> Grid:
    """The :class:`Grid` of ``points`` Lobatto points on ``domain`` (cached)."""
    a, b = float(domain[0]), float(domain[1])
    if not b > a:
        raise ValueError(f"domain must have a < b, got {domain!r}")
    N = int(points) - 1
    if N < 2:
        raise ValueError(f"points must be >= 3, got {points!r}")
    ref = _reference(N)
    h = (b - a) / 2
    return Grid(
        domain=(a, b),
        y=a + h * (1 - ref.x),
        D=ref.D / -h,
        D2=ref.D2 / h**2,
        cumulative=-h * ref.cumulative,
        quadrature=h * ref.quadrature,
        to_coefficients=ref.to_coefficients,
        _ref=ref,
    )


@lru_cache(maxsize=256)
def running_integral_row(domain: tuple[float, float], points: int, y: float) -> Array:
    """Row ``r``, shape (N+1,), with ``r @ f = integral_a^y f dy`` for values ``f`` on the
    grid ``grid(domain, points)`` (cached: a quantity evaluated at one point in every
    solve, such as the mid-plane velocity)."""
    g = grid(domain, points)
    row = g.interpolation_matrix(np.array([float(y)]))[0] @ g.cumulative
    row.setflags(write=False)
    return row
