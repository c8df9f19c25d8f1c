"""Chebyshev collocation of :class:`SecondOrderProblem` with Newton's method.

The unknowns are the values of ``w`` at ``N + 1`` Lobatto points and the constants ``p``.
The equation is collocated at the ``N - 1`` interior points and the ``2 + k`` conditions
complete a square system, solved by Newton's method with the analytic Jacobian and a
backtracking line search.  The resolution is raised until the Chebyshev coefficients of
``w`` have decayed below the requested tolerance (the next resolution is estimated from
the observed decay rate), so the truncation error is spectrally small and reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ConvergenceError
from dilatancy.solvers.problem import END_VALUES, FieldValues, SecondOrderProblem
from dilatancy.solvers.spectral import Grid, grid, running_integral_row

__all__ = ["CollocationSolution", "solve", "solve_at", "solve_linear"]

Array = NDArray[np.float64]
Guess = Callable[[Array], ArrayLike]

_gesv = scipy.linalg.lapack.dgesv
#: Smallest to largest LU pivot below which a Newton system counts as singular.
_PIVOT_RATIO_MIN = 1e-13
#: A grid is accepted when the trailing coefficients are below ``TAIL_SAFETY * tol``: the
#: tail estimates the truncation error only up to a modest factor (derivatives and
#: integrals of the field amplify it).
TAIL_SAFETY = 0.1


@dataclass
class CollocationSolution:
    """A converged collocation solution: the polynomial interpolant of ``w`` and ``p``.

    Attributes
    ----------
    problem : SecondOrderProblem
        The problem solved.
    grid : Grid
        The collocation points and operators.
    w : ndarray, shape (N+1,)
        Values at ``grid.y``.
    p : ndarray, shape (k,)
        The unknown constants.
    residual : float
        Max-norm of the discrete residual at the returned iterate.
    newton_iterations : int
        Newton iterations at the final resolution.
    coefficient_tail : float
        Size of the trailing Chebyshev coefficients relative to ``max |w|``: an estimate
        of the relative truncation error.
    history : list of (int, int, float)
        ``(points, newton_iterations, coefficient_tail)`` for every resolution tried.
    """

    problem: SecondOrderProblem
    grid: Grid
    w: Array
    p: Array
    residual: float
    newton_iterations: int
    coefficient_tail: float
    history: list[tuple[int, int, float]] = field(default_factory=list)

    @property
    def points(self) -> int:
        """Number of collocation points ``N + 1``."""
        return self.grid.size

    def _at(self, values: Array, y: ArrayLike) -> Array:
        y = np.asarray(y, dtype=float)
        own = self.grid.y
        # Fast paths: the collocation points themselves, or their interior.
        if y.shape == own.shape and np.array_equal(y, own):
            return values.copy()
        if y.shape == (own.size - 2,) and np.array_equal(y, own[1:-1]):
            return values[1:-1].copy()
        if y.size == 1 and (y == own[0] or y == own[-1]):  # an end point (a wall)
            return values[[0 if y == own[0] else -1]].reshape(y.shape)
        return (self.grid.interpolation_matrix(y.ravel()) @ values).reshape(y.shape)

    def __call__(self, y: ArrayLike) -> Array:
        """``w`` at ``y`` (points of the domain), shape (m,)."""
        return self._at(self.w, y)

    def derivative(self, y: ArrayLike, order: int = 1) -> Array:
        """``d^order w / dy^order`` at ``y``, shape (m,)."""
        values = self.w
        for _ in range(order):
            values = self.grid.D @ values
        return self._at(values, y)

    def running_integral(self, y: ArrayLike) -> Array:
        """``integral_a^y w dy`` at ``y``, shape (m,).

        At a single point (the mid-plane, say) through a cached row of the operator.
        """
        y = np.asarray(y, dtype=float)
        if y.size == 1:
            g = self.grid
            row = running_integral_row(g.domain, g.size, float(y.ravel()[0]))
            return np.full(y.shape, row @ self.w)
        return self._at(self.grid.cumulative @ self.w, y)

    @property
    def integral(self) -> float:
        """``integral_a^b w dy``."""
        return float(self.grid.quadrature @ self.w)


def _tail(g: Grid, w: Array) -> Array:
    """Largest of the last few Chebyshev coefficients of ``w`` relative to ``max |w|``.

    ``w`` has shape (N+1,) or (N+1, m) (``m`` fields on the grid); the result has shape
    () or (m,).
    """
    k = max(3, g.size // 16)
    scale = np.abs(w).max(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    return np.abs(g.to_coefficients[-k:] @ w).max(axis=0) / scale


def _next_points(g: Grid, w: Array, tol: float, max_points: int) -> int:
    """Resolution expected to reach ``tol``, from the decay rate of the coefficients."""
    points = g.size
    c = np.abs(g.to_coefficients @ w) / (float(np.abs(w).max()) or 1.0)
    envelope = np.maximum.accumulate(c[::-1])[::-1]  # monotone from above
    k = np.arange(c.size)
    half = slice(c.size // 2, None)
    logs = np.log10(np.maximum(envelope[half], 1e-300))
    slope = 0.0
    if c.size > 8:  # least-squares slope of log10(envelope) against k
        dk = k[half] - k[half].mean()
        slope = float(dk @ (logs - logs.mean()) / (dk @ dk))
    if slope < -1e-3:
        needed = c.size + (math.log10(TAIL_SAFETY * tol) - 0.5 - logs[-1]) / slope
        estimate = int(math.ceil(1.2 * needed / 8.0) * 8) + 1
    else:
        estimate = 2 * points - 1
    # At least 25 % more points each time, so that a slowly converging estimate cannot
    # crawl; at most four times as many.
    return int(min(max_points, max(int(1.25 * points) + 1, min(estimate, 4 * points))))


def _solve_linear(J: Array, rhs: Array, rnorm: float) -> Array:
    """Solve ``J x = rhs`` by LU (LAPACK gesv), refusing a singular ``J``.

    Singularity is judged from the pivots: ``min |U_ii| / max |U_ii|`` below
    :data:`_PIVOT_RATIO_MIN` (a cheap lower bound on ill-conditioning; collocation
    matrices of the sizes used here stay far above it).  ``J`` is left intact (LAPACK
    factorises a copy, cheaply when ``J`` is Fortran-ordered).
    """
    lu, _, x, info = _gesv(J, rhs)
    pivots = np.abs(lu.diagonal())
    ratio = float(pivots.min() / pivots.max()) if info == 0 else 0.0
    if not ratio > _PIVOT_RATIO_MIN:
        raise ConvergenceError(
            f"singular Newton system with {J.shape[0]} unknowns (pivot ratio {ratio:.1e})", rnorm
        )
    return x


class _EndValues(dict):
    """End values of ``w`` by name (:data:`END_VALUES`), the costlier ones on first use."""

    def __init__(self, g: Grid, w: Array) -> None:
        super().__init__(w_a=float(w[0]), w_b=float(w[-1]))
        self._grid, self._w = g, w

    def __missing__(self, key: str) -> float:
        g, w = self._grid, self._w
        if key == "dw_a":
            value = float(g.D[0] @ w)
        elif key == "dw_b":
            value = float(g.D[-1] @ w)
        elif key == "integral":
            value = float(g.quadrature @ w)
        else:
            raise KeyError(f"{key!r} is not an end value (one of {', '.join(END_VALUES)})")
        self[key] = value
        return value


def _set_condition_rows(J: Array, g: Grid, partials: Mapping[str, Array]) -> None:
    """Write ``sum_name partials[name] (d end value / d w)`` into the condition rows of ``J``
    (the last ``2 + k`` rows, first ``N + 1`` columns)."""
    n = g.size
    rows = J[n - 2 :, :n]
    rows[:] = 0.0
    for name, c in partials.items():
        if name == "w_a":  # d w(a) / d w: the first unit vector
            rows[:, 0] += c
        elif name == "w_b":
            rows[:, -1] += c
        elif name in ("dw_a", "dw_b", "integral"):
            row = {"dw_a": g.D[0], "dw_b": g.D[-1], "integral": g.quadrature}[name]
            rows += c[:, None] * row
        else:
            raise KeyError(f"{name!r} is not an end value (one of {', '.join(END_VALUES)})")


class _Discretisation:
    """The collocation equations of a problem on one grid: residual and Jacobian."""

    def __init__(self, problem: SecondOrderProblem, g: Grid) -> None:
        self.problem, self.grid = problem, g
        n, k = g.size, problem.parameters
        self.y = g.y[1:-1]
        self.operators = {
            "dw": g.D[1:-1],
            "d2w": g.D2[1:-1],
            "running_integral": g.cumulative[1:-1],
        }
        # Fortran order: LAPACK factorises it without a transposing copy.
        self.J = np.zeros((n + k, n + k), order="F")
        self.block = self.J[: n - 2, :n]
        # J[i, i + 1], i < n - 2 (the collocation point of row i), as a strided view.
        self.diagonal = self.J.reshape(-1, order="F")[n + k : (n - 1) * (n + k) : n + k + 1]
        self._condition_partials: object = None
        self._uniform_partials: list | None = None
        self._base_diagonal = np.zeros(n - 2)

    def fields(self, w: Array) -> FieldValues:
        operators = self.operators
        return FieldValues(w[1:-1], lambda name: operators[name] @ w)

    def residual(self, w: Array, p: Array) -> Array:
        problem = self.problem
        return np.concatenate(
            [
                problem.equation(self.y, self.fields(w), p),
                problem.conditions(_EndValues(self.grid, w), p),
            ]
        )

    def linearise(self, w: Array, p: Array) -> tuple[Array, Array]:
        """The residual, shape (N+1+k,), and the Jacobian, shape (N+1+k, N+1+k), at ``(w, p)``.

        The Jacobian is a buffer reused between calls: use it before the next call.
        When the partials in ``w'``, ``w''`` and the running integral are the same
        floats as in the previous call, only the diagonal (the partial in ``w``) is
        rewritten.
        """
        problem, J, block, n = self.problem, self.J, self.block, self.grid.size
        ends = _EndValues(self.grid, w)
        R, partials, dR_dp = problem.equation_jacobian(self.y, self.fields(w), p)
        operator_partials = [(name, partials.get(name)) for name in self.operators]
        uniform = all(not isinstance(c, np.ndarray) for _, c in operator_partials)
        if not (uniform and operator_partials == self._uniform_partials):
            first = True
            for name, coefficient in operator_partials:
                op = self.operators[name]
                if coefficient is None:
                    continue
                if isinstance(coefficient, np.ndarray):
                    coefficient = coefficient[:, None]
                if first:
                    np.multiply(op, coefficient, out=block)
                    first = False
                else:
                    block += op * coefficient
            if first:
                block[:] = 0.0
            self._base_diagonal = self.diagonal.copy()
            self._uniform_partials = operator_partials if uniform else None
        if "w" in partials:
            np.add(self._base_diagonal, partials["w"], out=self.diagonal)
        else:
            self.diagonal[:] = self._base_diagonal
        if problem.parameters:
            J[: n - 2, n:] = dR_dp
        c_partials, dg_dp = problem.conditions_jacobian(ends, p)
        if c_partials is not self._condition_partials:  # constant partials: assemble once
            _set_condition_rows(J, self.grid, c_partials)
            self._condition_partials = c_partials
        if problem.parameters:
            J[n - 2 :, n:] = dg_dp
        return np.concatenate([R, problem.conditions(ends, p)]), J


def _newton(
    problem: SecondOrderProblem,
    g: Grid,
    w0: Array,
    p0: Array,
    tol: float,
    max_iterations: int,
) -> tuple[Array, Array, float, int]:
    """Newton iteration on a fixed grid."""
    n, k = g.size, problem.parameters
    disc = _Discretisation(problem, g)
    w, p = w0.astype(float).copy(), np.asarray(p0, dtype=float).copy()
    r, J = disc.linearise(w, p)
    rnorm = float(np.abs(r).max())
    previous_step = np.inf  # relative size of the last update
    undamped = False  # whether the last update was a full Newton step
    for iteration in range(1, max_iterations + 1):
        step = _solve_linear(J, -r, rnorm)
        dw, dp = step[:n], step[n:]
        size = np.abs(step)
        relative_step = float(size[:n].max()) / (float(np.abs(w).max()) or 1.0)
        if k:
            scale_p = np.maximum(np.abs(p), 1e-300)
            relative_step = max(relative_step, float((size[n:] / scale_p).max()))
        # Stop after this step when it is below tol (relative to w and to each constant);
        # when quadratic convergence predicts the next one well below tol
        # (s_next ~ s^3 / s_prev^2); or when the steps have stopped shrinking at a small
        # size (the roundoff floor).
        converged = relative_step <= tol
        quadratic = (
            undamped and previous_step < 1e-2 and relative_step**3 <= 0.1 * tol * previous_step**2
        )
        floor = relative_step <= 1e-7 and relative_step >= 0.5 * previous_step
        previous_step = relative_step
        if problem.linear or converged or quadratic or floor:
            w, p = w + dw, p + dp
            if problem.admissible is not None and not problem.admissible(w):
                raise ConvergenceError(
                    f"Newton iterate left the admissible set ({n} points)", rnorm
                )
            return w, p, float(np.abs(disc.residual(w, p)).max()), iteration
        lam = 1.0
        while True:
            trial_w, trial_p = w + lam * dw, p + lam * dp
            if problem.admissible is None or problem.admissible(trial_w):
                r_trial, J = disc.linearise(trial_w, trial_p)
                rn_trial = float(np.abs(r_trial).max())
                if np.isfinite(rn_trial) and (rn_trial < rnorm or lam < 1e-3):
                    break
            lam *= 0.5
            if lam < 1e-6:
                raise ConvergenceError(
                    f"Newton line search failed with {n} points, iteration {iteration}", rnorm
                )
        undamped = lam == 1.0  # after a damped step the quadratic estimate does not apply
        w, p, r, rnorm = trial_w, trial_p, r_trial, rn_trial
    raise ConvergenceError(
        f"Newton's method did not converge in {max_iterations} iterations with {n} points "
        f"(last relative update {previous_step:.1e}, target {tol:.0e})",
        rnorm,
    )


def solve_at(
    problem: SecondOrderProblem,
    guess: Guess,
    points: int,
    parameters: ArrayLike = (),
    tol: float = 1e-10,
    max_iterations: int = 50,
) -> CollocationSolution:
    """Solve on one fixed grid of ``points`` Lobatto points (no refinement).

    ``guess(y)`` gives the starting ``w`` (shape (m,) for ``y`` shape (m,)), e.g. a
    previous :class:`CollocationSolution`; ``parameters`` the starting ``p``.  The
    returned ``coefficient_tail`` tells how well the solution is resolved.
    """
    g = grid(problem.domain, points)
    w0 = np.asarray(guess(g.y), dtype=float).reshape(g.size)
    p0 = np.asarray(parameters, dtype=float).reshape(problem.parameters)
    w, p, rnorm, iterations = _newton(problem, g, w0, p0, tol, max_iterations)
    tail = float(_tail(g, w))
    return CollocationSolution(
        problem, g, w, p, rnorm, iterations, tail, [(g.size, iterations, tail)]
    )


def _unresolved(solution: CollocationSolution, tol: float) -> ConvergenceError:
    """The error for a solution whose coefficients did not decay to ``tol``."""
    return ConvergenceError(
        f"Chebyshev coefficients decayed only to {solution.coefficient_tail:.2e} "
        f"(target {tol:.0e}) with {solution.points} points",
        solution.residual,
    )


def solve(
    problem: SecondOrderProblem,
    guess: Guess,
    parameters: ArrayLike = (),
    tol: float = 1e-10,
    initial_points: int = 65,
    max_points: int = 1025,
    max_iterations: int = 50,
) -> CollocationSolution:
    """Solve a :class:`SecondOrderProblem` to spectral accuracy.

    Parameters
    ----------
    problem : SecondOrderProblem
        The problem.
    guess : callable
        Starting ``w``: ``guess(y)`` of shape (m,) for ``y`` shape (m,), such as a
        previous :class:`CollocationSolution`.
    parameters : array_like, shape (k,)
        Starting values of the unknown constants.
    tol : float
        Target relative accuracy: Newton stops when the update is below ``tol``, and the
        resolution is raised until the trailing Chebyshev coefficients are below it.
    initial_points, max_points : int
        First and largest number of collocation points.
    max_iterations : int
        Newton iterations allowed on each grid.

    Returns
    -------
    CollocationSolution

    Raises
    ------
    ConvergenceError
        If Newton's method fails, or the coefficients have not decayed to ``tol`` with
        ``max_points``; the message carries the residual.
    """
    points = max(5, int(initial_points))
    history: list[tuple[int, int, float]] = []
    current, p = guess, parameters
    while True:
        solution = solve_at(problem, current, points, p, tol, max_iterations)
        history.extend(solution.history)
        solution.history = history
        if solution.coefficient_tail <= TAIL_SAFETY * tol:
            return solution
        if points >= max_points:
            raise _unresolved(solution, tol)
        points = _next_points(solution.grid, solution.w, tol, max_points)
        current, p = solution, solution.p


def solve_linear(
    problem: SecondOrderProblem,
    condition_values: ArrayLike,
    tol: float = 1e-10,
    initial_points: int = 33,
    max_points: int = 1025,
) -> list[CollocationSolution]:
    """Solve a linear problem for several right-hand sides of its conditions at once.

    For a problem with ``problem.linear`` whose equation is homogeneous in ``(w, p)``
    and whose conditions are linear (``g(0, 0) = 0``), solve ``g = values[j]`` for each
    row ``j`` of ``condition_values`` (shape (m, 2 + k)) with one LU factorisation per
    grid; the grid is refined until every solution is resolved to ``tol``.
    """
    if not problem.linear:
        raise ValueError("solve_linear needs a linear problem")
    values = np.atleast_2d(np.asarray(condition_values, dtype=float))
    points = max(5, int(initial_points))
    history: list[tuple[int, int, float]] = []
    while True:
        g = grid(problem.domain, points)
        n, k = g.size, problem.parameters
        disc = _Discretisation(problem, g)
        zero_w, zero_p = np.zeros(n), np.zeros(k)
        r0, J = disc.linearise(zero_w, zero_p)
        rhs = np.zeros((n + k, values.shape[0]))
        rhs[: n - 2] = -r0[: n - 2, None]
        rhs[n - 2 :] = values.T - r0[n - 2 :, None]
        x = _solve_linear(J, rhs, 0.0)
        residuals = np.abs(J @ x - rhs).max(axis=0)  # J does not depend on (w, p)
        tails = _tail(g, x[:n])
        solutions = [
            CollocationSolution(
                problem, g, x[:n, j], x[n:, j], float(residuals[j]), 1, float(t), [(n, 1, float(t))]
            )
            for j, t in enumerate(tails)
        ]
        worst = max(solutions, key=lambda sol: sol.coefficient_tail)
        history.append((n, 1, worst.coefficient_tail))
        if worst.coefficient_tail <= TAIL_SAFETY * tol:
            for sol in solutions:
                sol.history = list(history)
            return solutions
        if points >= max_points:
            raise _unresolved(worst, tol)
        points = _next_points(worst.grid, worst.w, tol, max_points)
