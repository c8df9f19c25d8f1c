"""Chebyshev collocation of a :class:`~dilatancy.solvers.problem.Problem` with Newton's method.

The unknowns are the values of each of the ``F`` fields at ``N + 1`` Lobatto points and
the ``k`` constants.  Each field's equation is collocated at the ``N - 1`` interior
points and the ``2 F + k`` linear conditions complete a square system, solved by Newton's
method with the problem's linearisation (or the complex step of its residual) and a
backtracking line search.  The resolution is raised until the Chebyshev coefficients of
every field have decayed below the requested tolerance (the next resolution is estimated
from the observed decay rate), so the truncation error is spectrally small and reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
import scipy.linalg.lapack
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ConvergenceError
from dilatancy.solvers.problem import (
    Condition,
    Integral,
    LocalValues,
    Order,
    Problem,
    complex_step_linearisation,
)
from dilatancy.solvers.spectral import Grid, grid, running_integral_row

__all__ = ["CollocationSolution", "FieldSolution", "solve", "solve_at", "solve_linear"]

Array = NDArray[np.float64]
#: A starting iterate: for each field a function of the points (shape (m,) -> (m,)),
#: or for a one-field problem that function alone (a previous solution works as either).
Guess = Mapping[str, Callable[[Array], ArrayLike]] | Callable[[Array], ArrayLike]

_gesv = scipy.linalg.lapack.dgesv
#: Smallest to largest LU pivot below which a Newton system counts as singular.
_PIVOT_RATIO_MIN = 1e-13
#: A grid is accepted when the trailing coefficients are below ``TAIL_SAFETY * tol``: the
#: tail estimates the truncation error only up to a modest factor (derivatives and
#: integrals of the field amplify it).
TAIL_SAFETY = 0.1


class FieldSolution(NamedTuple):
    """The polynomial interpolant of one field through its values at the grid points."""

    grid: Grid
    values: Array

    def _at(self, values: Array, x: ArrayLike) -> Array:
        x = np.asarray(x, dtype=float)
        own = self.grid.y
        # Fast paths: the collocation points themselves, or their interior.
        if x.shape == own.shape and np.array_equal(x, own):
            return values.copy()
        if x.shape == (own.size - 2,) and np.array_equal(x, own[1:-1]):
            return values[1:-1].copy()
        if x.size == 1 and (x == own[0] or x == own[-1]):  # an end point (a wall)
            return values[[0 if x == own[0] else -1]].reshape(x.shape)
        return (self.grid.interpolation_matrix(x.ravel()) @ values).reshape(x.shape)

    def __call__(self, x: ArrayLike) -> Array:
        """The field at ``x`` (points of the domain), shape (m,)."""
        return self._at(self.values, x)

    def derivative(self, x: ArrayLike, order: int = 1) -> Array:
        """``d^order w / dx^order`` at ``x``, shape (m,)."""
        values = self.values
        for _ in range(order):
            values = self.grid.D @ values
        return self._at(values, x)

    def running_integral(self, x: ArrayLike) -> Array:
        """``integral_a^x w dx`` at ``x``, shape (m,).

        At a single point (the mid-plane, say) through a cached row of the operator.
        """
        x = np.asarray(x, dtype=float)
        if x.size == 1:
            g = self.grid
            row = running_integral_row(g.domain, g.size, float(x.ravel()[0]))
            return np.full(x.shape, row @ self.values)
        return self._at(self.grid.cumulative @ self.values, x)

    def weighted_integral(self, weight: Callable[[Array], Array] | None = None) -> float:
        """``integral_a^b weight(x) w dx`` (Clenshaw-Curtis)."""
        g = self.grid
        w = self.values if weight is None else weight(g.y) * self.values
        return float(g.quadrature @ w)

    @property
    def integral(self) -> float:
        """``integral_a^b w dx``."""
        return float(self.grid.quadrature @ self.values)


@dataclass(frozen=True)
class CollocationSolution:
    """A converged collocation solution: the interpolants of the fields and the constants.

    A one-field solution also behaves as that field (``sol(x)``, ``sol.derivative``,
    ``sol.running_integral``, ``sol.integral``, ``sol.w``), and any solution is a
    :data:`Guess` for a nearby problem.

    Attributes
    ----------
    problem : Problem
        The problem solved.
    grid : Grid
        The collocation points and operators.
    values : dict of str to ndarray, each shape (N+1,)
        The fields at ``grid.y``.
    constants : ndarray, shape (k,)
        The unknown constants.
    residual : float
        Max-norm of the discrete residual at the returned iterate.
    newton_iterations : int
        Newton iterations at the final resolution.
    coefficient_tail : float
        Size of the trailing Chebyshev coefficients relative to the field's ``max |w|``
        (the largest over the fields): an estimate of the relative truncation error.
    history : tuple of (int, int, float)
        ``(points, newton_iterations, coefficient_tail)`` for every resolution tried.
    """

    problem: Problem
    grid: Grid
    values: Mapping[str, Array]
    constants: Array
    residual: float
    newton_iterations: int
    coefficient_tail: float
    history: tuple[tuple[int, int, float], ...] = ()

    @property
    def points(self) -> int:
        """Number of collocation points ``N + 1``."""
        return self.grid.size

    def field(self, name: str) -> FieldSolution:
        """The interpolant of the field ``name``."""
        return FieldSolution(self.grid, self.values[name])

    def _only(self) -> FieldSolution:
        return FieldSolution(self.grid, self.w)

    def __getitem__(self, name: str) -> FieldSolution:
        return self.field(name)

    @property
    def w(self) -> Array:
        """The values of the one field at the grid points (one-field problems)."""
        (name,) = self.problem.fields
        return self.values[name]

    def __call__(self, x: ArrayLike) -> Array:
        """The one field at ``x`` (one-field problems)."""
        return self._only()(x)

    def derivative(self, x: ArrayLike, order: int = 1) -> Array:
        """``d^order w/dx^order`` of the one field at ``x``."""
        return self._only().derivative(x, order)

    def running_integral(self, x: ArrayLike) -> Array:
        """``integral_a^x w dx`` of the one field."""
        return self._only().running_integral(x)

    @property
    def integral(self) -> float:
        """``integral_a^b w dx`` of the one field."""
        return float(self.grid.quadrature @ self.w)


def _tail(g: Grid, w: Array) -> Array:
    """Largest of the last few Chebyshev coefficients of ``w`` relative to ``max |w|``.

    ``w`` has shape (N+1,) or (N+1, m) (``m`` fields on the grid); the result has shape
    () or (m,).
    """
    k = max(3, g.size // 16)
    if w.ndim == 1:
        return np.float64(np.abs(g.to_coefficients[-k:] @ w).max() / (np.abs(w).max() or 1.0))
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
    matrices of the sizes used here stay far above it), and, where that fails, from the
    pivots of the column-equilibrated matrix, ``|U_ii| / max_j |J_ji|``: an unknown in a
    unit far from the others' (a pressure constant in another unit of stress, a field of
    another size) spreads the pivots without making ``J`` singular.  Partial pivoting
    picks the same rows whatever the scale of each column, so the second test does not
    depend on those units, and the solution is the unscaled solve's.  ``J`` is left
    intact (LAPACK factorises a copy, cheaply when ``J`` is Fortran-ordered).
    """
    lu, _, x, info = _gesv(J, rhs)
    if info == 0:
        pivots = np.abs(lu.diagonal())
        if pivots.min() > _PIVOT_RATIO_MIN * pivots.max():
            return x
    column_max = np.abs(J).max(axis=0)
    if not np.all(np.isfinite(column_max)):
        raise ConvergenceError(
            f"the Newton system with {J.shape[0]} unknowns has non-finite entries (the "
            "equations overflow: a parameter beyond the range of floating point?)",
            rnorm,
        )
    ratio = 0.0
    if info == 0:  # (a zero column makes info > 0)
        pivots = np.abs(lu.diagonal()) / column_max
        ratio = float(pivots.min() / pivots.max())
    if not ratio > _PIVOT_RATIO_MIN:
        raise ConvergenceError(
            f"singular Newton system with {J.shape[0]} unknowns (pivot ratio {ratio:.1e}, "
            "columns equilibrated)",
            rnorm,
        )
    return x


def _condition_matrix(
    problem: Problem, g: Grid, conditions: tuple[Condition, ...]
) -> tuple[Array, Array]:
    """``(C, v)``: the conditions are ``C @ z = v`` for the unknowns ``z`` (fields, then
    constants); ``C`` shape (2F + k, F (N+1) + k)."""
    n, k = g.size, problem.constants
    offsets = {name: i * n for i, name in enumerate(problem.fields)}
    C = np.zeros((len(conditions), len(problem.fields) * n + k))
    for i, condition in enumerate(conditions):
        for coefficient, functional in condition.terms:
            row = C[i, offsets[functional.field] : offsets[functional.field] + n]
            if isinstance(functional, Integral):
                weights = g.quadrature
                if functional.weight is not None:
                    weights = weights * functional.weight(g.y)
                row += coefficient * weights
            elif functional.order == 0:
                row[0 if functional.end == "a" else -1] += coefficient
            elif functional.order == 1:
                row += coefficient * g.D[0 if functional.end == "a" else -1]
            else:
                raise ValueError(f"end values of order 0 or 1 only, got {functional.order!r}")
        for coefficient, j in condition.constants:
            C[i, len(problem.fields) * n + j] += coefficient
    return C, np.array([c.value for c in conditions], dtype=float)


class _Discretisation:
    """The collocation equations of a problem on one grid: residual and Jacobian."""

    def __init__(self, problem: Problem, g: Grid) -> None:
        self.problem, self.grid = problem, g
        n, k, F = g.size, problem.constants, len(problem.fields)
        self.n, self.fields = n, problem.fields
        self.size = F * n + k
        self.x = g.y[1:-1]
        self.operators: dict[Order, Array] = {
            1: g.D[1:-1],
            2: g.D2[1:-1],
            "integral": g.cumulative[1:-1],
        }
        self.index = {name: i for i, name in enumerate(problem.fields)}
        self.slices = {name: slice(i * n, (i + 1) * n) for i, name in enumerate(problem.fields)}
        self.constants_slice = slice(F * n, F * n + k)
        self.C, self.condition_values = _condition_matrix(problem, g, problem.conditions)
        # The float operator coefficients of the last linearisation (None: some were
        # arrays) and the diagonals of the operator part they gave.
        self._constant_terms: list | None = None
        self._operator_diagonals: dict[tuple[int, int], Array] = {}
        # Fortran order: LAPACK factorises it without a transposing copy.
        self.J = np.zeros((self.size, self.size), order="F")
        self.J[F * (n - 2) :] = self.C
        flat = self.J.reshape(-1, order="F")
        self.blocks, self.diagonals = {}, {}
        for e in range(F):
            for f in range(F):
                rows = slice(e * (n - 2), (e + 1) * (n - 2))
                self.blocks[e, f] = self.J[rows, f * n : (f + 1) * n]
                # J[e (n-2) + i, f n + i + 1]: the collocation point of row i, as a view.
                start = e * (n - 2) + (f * n + 1) * self.size
                self.diagonals[e, f] = flat[
                    start : start + (n - 2) * (self.size + 1) : self.size + 1
                ]

    def split(self, z: Array) -> dict[str, Array]:
        return {name: z[part] for name, part in self.slices.items()}

    def local_values(self, z: Array) -> LocalValues:
        operators, slices = self.operators, self.slices

        def compute(name: str, order: Order) -> Array:
            w = z[slices[name]]
            return w[1:-1] if order == 0 else operators[order] @ w

        return LocalValues(compute)

    def constants_of(self, z: Array) -> Array:
        return z[self.constants_slice]

    def residual(self, z: Array) -> Array:
        problem = self.problem
        R = problem.residual(self.x, self.local_values(z), self.constants_of(z))
        return np.concatenate(
            [*(R[name] for name in problem.fields), self.C @ z - self.condition_values]
        )

    def linearise(self, z: Array) -> tuple[Array, Array]:
        """The residual, shape (F(N+1)+k,), and the Jacobian, shape (F(N+1)+k,)*2, at ``z``.

        The Jacobian is a buffer reused between calls: use it before the next call.
        """
        problem, J, n = self.problem, self.J, self.n
        F = len(problem.fields)
        values, c = self.local_values(z), z[self.constants_slice]
        if problem.linearisation is not None:
            R, partials, dR_dc = problem.linearisation(self.x, values, c)
        else:
            R, partials, dR_dc = complex_step_linearisation(problem, self.x, values, c)
        index, blocks, operators = self.index, self.blocks, self.operators
        diagonals = self.diagonals
        operator_terms, diagonal_terms = [], []
        constant = True  # whether every operator coefficient is a float
        for (equation, name, order), coefficient in partials.items():
            key = (index[equation], index[name])
            if order == 0:
                diagonal_terms.append((key, coefficient))
            else:
                operator_terms.append((key, order, coefficient))
                constant = constant and not isinstance(coefficient, np.ndarray)
        if constant and operator_terms == self._constant_terms:
            # The same float coefficients as the last call (compared by value): the
            # operator part of the blocks is unchanged; restore its diagonals.
            for key, base in self._operator_diagonals.items():
                diagonals[key][:] = base
        else:
            written = set()
            for key, order, coefficient in operator_terms:
                if isinstance(coefficient, np.ndarray):
                    coefficient = coefficient[:, None]
                if key in written:
                    blocks[key] += operators[order] * coefficient
                else:
                    np.multiply(operators[order], coefficient, out=blocks[key])
                    written.add(key)
            for key, block in blocks.items():
                if key not in written:
                    block[:] = 0.0
            self._operator_diagonals = {key: d.copy() for key, d in diagonals.items()}
            self._constant_terms = operator_terms if constant else None
        for key, coefficient in diagonal_terms:
            diagonals[key] += coefficient
        if problem.constants:
            for equation, e in index.items():
                J[e * (n - 2) : (e + 1) * (n - 2), F * n :] = dR_dc[equation]
        r = np.concatenate(
            [*(R[name] for name in problem.fields), self.C @ z - self.condition_values]
        )
        return r, J


def _relative_step(disc: _Discretisation, z: Array, step: Array) -> float:
    """Largest update relative to the size of its field, or of its constant."""
    size = np.abs(step)
    relative = 0.0
    for part in disc.slices.values():
        scale = float(np.abs(z[part]).max()) or 1.0
        relative = max(relative, float(size[part].max()) / scale)
    if disc.problem.constants:
        part = disc.constants_slice
        scale = np.maximum(np.abs(z[part]), 1e-300)
        relative = max(relative, float((size[part] / scale).max()))
    return relative


def _admissible(disc: _Discretisation, z: Array) -> bool:
    check = disc.problem.admissible
    return check is None or check(disc.split(z))


def _newton(
    disc: _Discretisation, z0: Array, tol: float, max_iterations: int
) -> tuple[Array, float, int]:
    """Newton iteration on a fixed grid."""
    problem, n = disc.problem, disc.n
    z = z0.astype(float).copy()
    r, J = disc.linearise(z)
    rnorm = float(np.abs(r).max())
    previous_step = np.inf  # relative size of the last update
    undamped = False  # whether the last update was a full Newton step
    for iteration in range(1, max_iterations + 1):
        step = _solve_linear(J, -r, rnorm)
        relative_step = _relative_step(disc, z, step)
        # Stop after this step when it is below tol (relative to each field and each
        # constant); when quadratic convergence predicts the next one well below tol
        # (s_next ~ s^3 / s_prev^2); or when the steps have stopped shrinking at a small
        # size (the roundoff floor).
        converged = relative_step <= tol
        quadratic = (
            undamped and previous_step < 1e-2 and relative_step**3 <= 0.1 * tol * previous_step**2
        )
        floor = relative_step <= 1e-7 and relative_step >= 0.5 * previous_step
        previous_step = relative_step
        if problem.linear or converged or quadratic or floor:
            z = z + step
            if not _admissible(disc, z):
                raise ConvergenceError(
                    f"Newton iterate left the admissible set ({n} points)", rnorm
                )
            return z, float(np.abs(disc.residual(z)).max()), iteration
        lam = 1.0
        while True:
            trial = z + lam * step
            if _admissible(disc, trial):
                r_trial, J = disc.linearise(trial)
                rn_trial = float(np.abs(r_trial).max())
                if np.isfinite(rn_trial) and (rn_trial < rnorm or lam < 1e-3):
                    break
            lam *= 0.5
            if lam < 1e-6:
                raise ConvergenceError(
                    f"Newton line search failed with {n} points, iteration {iteration}", rnorm
                )
        undamped = lam == 1.0  # after a damped step the quadratic estimate does not apply
        z, r, rnorm = trial, r_trial, rn_trial
    raise ConvergenceError(
        f"Newton's method did not converge in {max_iterations} iterations with {n} points "
        f"(last relative update {previous_step:.1e}, target {tol:.0e})",
        rnorm,
    )


def _starting_values(problem: Problem, g: Grid, guess: Guess, constants: ArrayLike) -> Array:
    if isinstance(guess, CollocationSolution):
        functions = {name: guess.field(name) for name in problem.fields}
    elif callable(guess):
        if len(problem.fields) != 1:
            raise ValueError("a problem with several fields needs a guess for each field")
        functions = {problem.fields[0]: guess}
    else:
        functions = guess
    parts = [
        np.asarray(functions[name](g.y), dtype=float).reshape(g.size) for name in problem.fields
    ]
    parts.append(np.asarray(constants, dtype=float).reshape(problem.constants))
    return np.concatenate(parts)


def _tails(disc: _Discretisation, Z: Array) -> Array:
    """Coefficient tail (largest over the fields) of each column of ``Z`` (shape
    (F (N+1) + k, m)), shape (m,)."""
    F, n = len(disc.index), disc.n
    if F == 1:
        return _tail(disc.grid, Z[:n] if Z.shape[1] > 1 else Z[:n, 0]).reshape(-1)
    stacked = Z[: F * n].reshape(F, n, -1).transpose(1, 0, 2).reshape(n, -1)
    return _tail(disc.grid, stacked).reshape(F, -1).max(axis=0)


def _solution(
    disc: _Discretisation,
    z: Array,
    residual: float,
    iterations: int,
    tail: float,
    history: tuple[tuple[int, int, float], ...] = (),
) -> CollocationSolution:
    # Solutions are immutable: a read-only copy of the unknowns, and views of it.
    z = np.array(z)
    z.setflags(write=False)
    return CollocationSolution(
        disc.problem,
        disc.grid,
        MappingProxyType(disc.split(z)),
        disc.constants_of(z),
        residual,
        iterations,
        tail,
        (*history, (disc.n, iterations, tail)),
    )


def solve_at(
    problem: Problem,
    guess: Guess,
    points: int,
    constants: ArrayLike = (),
    tol: float = 1e-10,
    max_iterations: int = 50,
    history: tuple[tuple[int, int, float], ...] = (),
) -> CollocationSolution:
    """Solve on one fixed grid of ``points`` Lobatto points (no refinement).

    ``guess`` gives the starting fields (see :data:`Guess`, e.g. a previous
    :class:`CollocationSolution`); ``constants`` the starting constants.  The returned
    ``coefficient_tail`` tells how well the solution is resolved; its ``history`` is
    ``history`` (earlier resolutions) plus this one.
    """
    g = grid(problem.domain, points)
    disc = _Discretisation(problem, g)
    z, rnorm, iterations = _newton(
        disc, _starting_values(problem, g, guess, constants), tol, max_iterations
    )
    return _solution(disc, z, rnorm, iterations, float(_tails(disc, z[:, None])[0]), history)


def _unresolved(solution: CollocationSolution, tol: float) -> ConvergenceError:
    """The error for a solution whose coefficients did not decay to ``tol``."""
    return ConvergenceError(
        f"Chebyshev coefficients decayed only to {solution.coefficient_tail:.2e} "
        f"(needed {TAIL_SAFETY * tol:.0e}, a tenth of tol = {tol:.0e}) with "
        f"{solution.points} points",
        solution.residual,
    )


def _worst_field(solution: CollocationSolution) -> Array:
    """The values of the least resolved field (what the next resolution is judged on)."""
    g = solution.grid
    tails = {name: float(_tail(g, v)) for name, v in solution.values.items()}
    return solution.values[max(tails, key=tails.__getitem__)]


def solve(
    problem: Problem,
    guess: Guess,
    constants: ArrayLike = (),
    tol: float = 1e-10,
    initial_points: int = 65,
    max_points: int = 1025,
    max_iterations: int = 50,
) -> CollocationSolution:
    """Solve a :class:`~dilatancy.solvers.problem.Problem` to spectral accuracy.

    Parameters
    ----------
    problem : Problem
        The problem.
    guess : Guess
        Starting fields, such as a previous :class:`CollocationSolution`.
    constants : array_like, shape (k,)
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
    history: tuple[tuple[int, int, float], ...] = ()
    current, c = guess, constants
    while True:
        solution = solve_at(problem, current, points, c, tol, max_iterations, history)
        history = solution.history
        if solution.coefficient_tail <= TAIL_SAFETY * tol:
            return solution
        if points >= max_points:
            raise _unresolved(solution, tol)
        points = _next_points(solution.grid, _worst_field(solution), tol, max_points)
        current, c = solution, solution.constants


def solve_linear(
    problem: Problem,
    condition_values: ArrayLike,
    tol: float = 1e-10,
    initial_points: int = 33,
    max_points: int = 1025,
) -> list[CollocationSolution]:
    """Solve a linear problem for several right-hand sides of its conditions at once.

    For a problem with ``problem.linear`` whose residual is homogeneous in the fields and
    constants, solve with the condition values ``condition_values[j]`` (shape
    (m, 2F + k)) in place of the problem's own, for each row ``j``, with one LU
    factorisation per grid; the grid is refined until every solution is resolved to
    ``tol``.
    """
    if not problem.linear:
        raise ValueError("solve_linear needs a linear problem")
    values = np.atleast_2d(np.asarray(condition_values, dtype=float))
    points = max(5, int(initial_points))
    history: tuple[tuple[int, int, float], ...] = ()
    while True:
        g = grid(problem.domain, points)
        disc = _Discretisation(problem, g)
        m = disc.size - len(problem.conditions)  # collocation rows
        r0, J = disc.linearise(np.zeros(disc.size))
        rhs = np.zeros((disc.size, values.shape[0]))
        rhs[:m] = -r0[:m, None]
        rhs[m:] = values.T
        x = _solve_linear(J, rhs, 0.0)
        residuals = np.abs(J @ x - rhs).max(axis=0)  # J does not depend on the unknowns
        tails = _tails(disc, x)
        worst_tail = float(tails.max())
        if worst_tail <= TAIL_SAFETY * tol:
            history = (*history, (g.size, 1, worst_tail))
            return [
                _solution(disc, x[:, j], float(residuals[j]), 1, float(tails[j]), history[:-1])
                for j in range(x.shape[1])
            ]
        worst = _solution(disc, x[:, int(np.argmax(tails))], float(residuals.max()), 1, worst_tail)
        history = (*history, (g.size, 1, worst_tail))
        if points >= max_points:
            raise _unresolved(worst, tol)
        points = _next_points(worst.grid, _worst_field(worst), tol, max_points)
