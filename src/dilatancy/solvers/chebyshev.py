"""Spectral collocation of first-order boundary-value problems, with Newton's method.

Discretisation (rectangular collocation, Driscoll & Hale 2016, IMA J. Numer. Anal. 36):
the unknowns are the values of each state on ``N + 1`` Chebyshev-Lobatto points of
``[a, b]``; the residual ``z' - f(y, z)`` is formed there and resampled onto the ``N``
Chebyshev points of the first kind, which leaves exactly ``n`` rows for the ``n``
boundary conditions.  The square system is solved by Newton's method with the analytic
Jacobian and a backtracking line search.  The resolution ``N`` is doubled until the
Chebyshev coefficients of every state have decayed below the requested tolerance, so
the error is spectrally small and reported.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ConvergenceError
from dilatancy.solvers.problem import BoundaryValueProblem

__all__ = ["ChebyshevSolution", "chebyshev_coefficients", "lobatto_points", "solve", "solve_at"]

Array = NDArray[np.float64]


@lru_cache(maxsize=64)
def _reference(N: int) -> tuple[Array, Array, Array, Array]:
    """Lobatto points ``x`` (descending from 1), barycentric weights, the differentiation
    matrix on ``[-1, 1]``, and the resampling matrix onto first-kind points."""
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
    # Barycentric interpolation from Lobatto onto first-kind points.
    t = np.cos(np.pi * (2 * np.arange(N) + 1) / (2 * N))
    P = _barycentric_matrix(x, w, t)
    return x, w, D, P


def _barycentric_matrix(x: Array, w: Array, t: Array) -> Array:
    """Matrix of barycentric interpolation from nodes ``x`` (weights ``w``) onto ``t``."""
    diff = t[:, None] - x[None, :]
    exact = diff == 0
    diff[exact] = 1.0
    M = w[None, :] / diff
    M /= M.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    M[rows] = exact[rows].astype(float)
    return M


def lobatto_points(domain: tuple[float, float], N: int) -> Array:
    """The ``N + 1`` Chebyshev-Lobatto points of ``domain``, ascending, shape (N+1,)."""
    a, b = domain
    x = _reference(N)[0]
    return a + (b - a) * (1 - x) / 2


@dataclass
class ChebyshevSolution:
    """A converged collocation solution: a polynomial interpolant of each state.

    Attributes
    ----------
    problem : BoundaryValueProblem
        The problem solved.
    y : ndarray, shape (N+1,)
        Lobatto points, ascending from ``a`` to ``b``.
    z : ndarray, shape (n, N+1)
        State values at ``y``.
    residual : float
        Max-norm of the discrete residual at the last Newton iterate.
    newton_iterations : int
        Newton iterations at the final resolution.
    coefficient_tail : float
        Largest relative size of the trailing Chebyshev coefficients over the states: an
        estimate of the truncation error relative to each state's scale.
    history : list of (int, int, float)
        ``(N, newton_iterations, coefficient_tail)`` for every resolution tried.
    """

    problem: BoundaryValueProblem
    y: Array
    z: Array
    residual: float
    newton_iterations: int
    coefficient_tail: float
    history: list[tuple[int, int, float]] = field(default_factory=list)

    @property
    def points(self) -> int:
        """Number of collocation points ``N + 1``."""
        return self.y.size

    def __call__(self, y: ArrayLike) -> Array:
        """Interpolated states at ``y`` (inside the domain), shape (n, len(y))."""
        a, b = self.problem.domain
        t = 1 - 2 * (np.atleast_1d(np.asarray(y, dtype=float)) - a) / (b - a)
        N = self.y.size - 1
        x, w, _, _ = _reference(N)
        return self.z @ _barycentric_matrix(x, w, t).T

    def derivative(self, y: ArrayLike) -> Array:
        """Interpolated ``dz/dy`` at ``y``, shape (n, len(y))."""
        a, b = self.problem.domain
        N = self.y.size - 1
        x, w, D, _ = _reference(N)
        dz = (self.z @ D.T) * (-2 / (b - a))
        t = 1 - 2 * (np.atleast_1d(np.asarray(y, dtype=float)) - a) / (b - a)
        return dz @ _barycentric_matrix(x, w, t).T


def chebyshev_coefficients(values: Array) -> Array:
    """Chebyshev coefficients of the interpolant through Lobatto values (x descending,
    i.e. in the ascending-y order of :func:`lobatto_points`).

    ``values`` has shape (..., N+1); the result has the same shape.
    """
    N = values.shape[-1] - 1
    ext = np.concatenate([values, values[..., -2:0:-1]], axis=-1)
    c = np.real(np.fft.fft(ext, axis=-1))[..., : N + 1] / N
    c[..., 0] /= 2
    c[..., -1] /= 2
    return c


def _tail(z: Array) -> float:
    """Relative size of the last few Chebyshev coefficients, max over states."""
    c = np.abs(chebyshev_coefficients(z))
    scale = np.max(np.abs(z), axis=-1)
    scale = np.where(scale > 0, scale, 1.0)
    k = max(3, c.shape[-1] // 16)
    return float(np.max(np.max(c[:, -k:], axis=-1) / scale))


def _newton(
    problem: BoundaryValueProblem,
    N: int,
    z0: Array,
    tol: float,
    max_iterations: int,
) -> tuple[Array, float, int]:
    """Newton iteration at fixed resolution; ``z0`` shape (n, N+1), ascending y."""
    a, b = problem.domain
    n = problem.size
    x, _, D0, P = _reference(N)
    # Lobatto points x_j descend from 1, so y_j = a + (b - a)(1 - x_j)/2 ascends from a.
    D = D0 * (-2 / (b - a))
    PD = P @ D
    y = a + (b - a) * (1 - x) / 2

    def residual(z: Array) -> Array:
        ode = z @ PD.T - problem.rhs(y, z) @ P.T
        g = problem.conditions(z[:, 0], z[:, -1])
        return np.concatenate([ode.ravel(), g])

    z = z0.copy()
    r = residual(z)
    rnorm = float(np.max(np.abs(r)))
    blocks = np.empty((n * N, n * (N + 1)))
    previous_step = np.inf
    for iteration in range(1, max_iterations + 1):
        dfdz = problem.rhs_jacobian(y, z)  # (n, n, N+1)
        for i in range(n):
            for k in range(n):
                block = -P * dfdz[i, k][None, :]
                if i == k:
                    block = block + PD
                blocks[i * N : (i + 1) * N, k * (N + 1) : (k + 1) * (N + 1)] = block
        ga, gb = problem.conditions_jacobian(z[:, 0], z[:, -1])
        bc = np.zeros((n, n * (N + 1)))
        bc[:, 0 :: N + 1] = ga
        bc[:, N :: N + 1] = gb
        J = np.vstack([blocks, bc])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                step = scipy.linalg.solve(J, -r, check_finite=False).reshape(n, N + 1)
        except (scipy.linalg.LinAlgError, scipy.linalg.LinAlgWarning, ValueError) as exc:
            raise ConvergenceError(f"singular Newton system at N={N}: {exc}", rnorm) from None
        # Converged when every state's update is below tol relative to that state (a
        # state much smaller than the others, such as phi' of a nearly uniform profile,
        # is measured against 1e-6 of the largest), or when the update has stopped
        # shrinking at a small size: Newton has reached the roundoff floor of the system.
        size = np.max(np.abs(z), axis=1)
        scale = np.maximum(size, 1e-6 * np.max(size) + np.finfo(float).tiny)
        relative_step = float(np.max(np.max(np.abs(step), axis=1) / scale))
        relative = relative_step <= tol
        roundoff = relative_step <= 1e-7 and relative_step >= 0.5 * previous_step
        previous_step = relative_step
        if problem.linear or relative or roundoff:
            z = z + step
            if problem.admissible is not None and not problem.admissible(z):
                raise ConvergenceError(f"Newton iterate left the admissible set at N={N}", rnorm)
            return z, float(np.max(np.abs(residual(z)))), iteration
        lam = 1.0
        while True:
            trial = z + lam * step
            if problem.admissible is None or problem.admissible(trial):
                r_trial = residual(trial)
                rn_trial = float(np.max(np.abs(r_trial)))
                if np.isfinite(rn_trial) and (rn_trial < rnorm or lam < 1e-3):
                    break
            lam *= 0.5
            if lam < 1e-6:
                raise ConvergenceError(
                    f"Newton line search failed at N={N}, iteration {iteration}", rnorm
                )
        z, r, rnorm = trial, r_trial, rn_trial
    raise ConvergenceError(
        f"Newton's method did not converge in {max_iterations} iterations at N={N}", rnorm
    )


def solve_at(
    problem: BoundaryValueProblem,
    guess: Callable[[Array], ArrayLike],
    points: int,
    tol: float = 1e-11,
    max_iterations: int = 50,
) -> ChebyshevSolution:
    """Solve at one fixed resolution of ``points`` Lobatto points (no refinement).

    Useful for refinement studies and when the resolution is known to suffice; the
    returned ``coefficient_tail`` still tells how well the solution is resolved.
    """
    N = int(points) - 1
    if N < 4:
        raise ValueError(f"points must be >= 5, got {points!r}")
    y = lobatto_points(problem.domain, N)
    z0 = np.asarray(guess(y), dtype=float).reshape(problem.size, N + 1)
    z, rnorm, iterations = _newton(problem, N, z0, tol, max_iterations)
    tail = _tail(z)
    return ChebyshevSolution(problem, y, z, rnorm, iterations, tail, [(N + 1, iterations, tail)])


def solve(
    problem: BoundaryValueProblem,
    guess: Callable[[Array], ArrayLike],
    tol: float = 1e-11,
    initial_points: int = 33,
    max_points: int = 1025,
    max_iterations: int = 50,
) -> ChebyshevSolution:
    """Solve a :class:`BoundaryValueProblem` to spectral accuracy.

    Parameters
    ----------
    problem : BoundaryValueProblem
        The problem.
    guess : callable
        Initial guess ``guess(y) -> z`` (shape (n, m) for ``y`` shape (m,)), such as a
        previous :class:`ChebyshevSolution` (interpolated onto the new points).
    tol : float
        Target relative accuracy: Newton stops when the update is below ``tol`` and the
        resolution is doubled until the trailing Chebyshev coefficients are below it.
    initial_points, max_points : int
        First and largest number of collocation points ``N + 1``.
    max_iterations : int
        Newton iterations allowed at each resolution.

    Returns
    -------
    ChebyshevSolution

    Raises
    ------
    ConvergenceError
        If Newton's method fails, or the coefficients have not decayed to ``tol`` at
        ``max_points``; the message carries the residual.
    """
    points = max(5, int(initial_points))
    history: list[tuple[int, int, float]] = []
    current = guess
    while True:
        solution = solve_at(problem, current, points, tol, max_iterations)
        history.extend(solution.history)
        solution.history = history
        if solution.coefficient_tail <= tol:
            return solution
        if 2 * points - 1 > max_points:
            raise ConvergenceError(
                f"Chebyshev coefficients decayed only to {solution.coefficient_tail:.2e} "
                f"(target {tol:.0e}) with {points} points",
                solution.residual,
            )
        points = 2 * points - 1
        current = solution
