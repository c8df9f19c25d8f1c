"""Newton's method on an NGSolve nonlinear form, with a history and a step guard."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from dilatancy.errors import ConvergenceError

__all__ = ["continue_in_eps", "newton", "predict"]

#: Relative increment ``|du| / |U|`` at which Newton's method has converged.
RELATIVE_TOLERANCE = 1e-10
#: Below this relative increment, an increment that no longer falls (by 0.3 or more per
#: step) is the round-off floor of the ill-conditioned system (``gdot -> 0`` at a wall,
#: MODEL.md 10.2): converged as well.
FLOOR = 1e-7
#: The smallest ratio of two successive ``eps`` of a continuation (a failed stage is
#: retried after one at the geometric mean of its neighbours, down to this ratio).
EPS_FINEST_RATIO = 1.2
#: The largest ``eps`` a continuation backs off to when its first stage fails.
EPS_START = 1.0
#: Newton steps allowed with the line search (48 for the rigid base's start at 12 x 12).
DAMPED_ITERATIONS = 100


def _norm(vector: Any, mask: np.ndarray) -> float:
    return float(np.linalg.norm(vector.FV().NumPy()[mask]))


def _solve_linearised(matrix: Any, rhs: np.ndarray, mask: np.ndarray, label: str) -> np.ndarray:
    """Solve the Jacobian system on the free dofs by SuperLU (scipy); NGSolve's UMFPACK
    binding took 1.3x its time on the default Couette cell's Jacobian (12000 dofs, order 3;
    docs/couette_cell.md, "Speed")."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    values, columns, rows = matrix.CSR()
    n = mask.size
    A = sp.csr_matrix((np.asarray(values), np.asarray(columns), np.asarray(rows)), shape=(n, n))
    free = np.flatnonzero(mask)
    try:
        lu = splu(A[free][:, free].tocsc())
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ConvergenceError(f"{label}: the Jacobian is singular ({exc})", np.inf) from None
    out = np.zeros(n)
    out[free] = lu.solve(rhs[free])
    return out


def newton(
    form: Any,
    state: Any,
    label: str,
    history: list[dict[str, Any]],
    progress: Callable[[str], None] | None = None,
    admissible: Callable[[Any], bool] | None = None,
    max_iterations: int = 30,
    extra: dict[str, Any] | None = None,
    floor: float = FLOOR,
    damped: bool = False,
) -> int:
    """Solve ``form(state) = 0`` by Newton's method from ``state`` (updated in place).

    Parameters
    ----------
    form : ngsolve.BilinearForm
        The nonlinear residual form; its linearisation is assembled by NGSolve.
    state : ngsolve.GridFunction
        The start, overwritten by the solution.
    label : str
        Name of the stage, for the history, the progress lines and error messages.
    history : list of dict
        Appended one record per step: stage, iteration, increment, residual, step, seconds.
    progress : callable, optional
        Called with one line per step.
    admissible : callable, optional
        ``admissible(vector) -> bool`` for a trial state; the step is halved (down to
        1/64) until it holds (phi kept inside the closure's domain).
    max_iterations : int
        Newton steps allowed.
    extra : dict, optional
        Entries added to each history record (the regularisation ``eps``).
    floor : float
        The round-off floor of the relative increment (default :data:`FLOOR`): below it an
        increment that no longer falls by 0.3 per step ends the iteration as converged.
    damped : bool
        Halve each step (down to 1/64) until the residual norm falls (a backtracking line
        search; default False: full steps, as long as they are admissible).  Convergence is
        declared on a full step only.

    Returns
    -------
    int
        Newton steps taken.

    Raises
    ------
    ConvergenceError
        When the increments do not fall to the tolerance in ``max_iterations`` steps or
        a step cannot be made admissible, with the last residual norm.
    """
    space = form.space
    free = space.FreeDofs()
    mask = np.array([free[i] for i in range(len(free))], dtype=bool)
    res = state.vec.CreateVector()
    du = state.vec.CreateVector()
    trial = state.vec.CreateVector()
    previous = np.inf
    residual = np.inf
    for iteration in range(1, max_iterations + 1):
        start = time.perf_counter()
        form.Apply(state.vec, res)
        residual = _norm(res, mask)
        if not np.isfinite(residual):
            raise ConvergenceError(f"{label}: the residual is not finite", residual)
        form.AssembleLinearization(state.vec)
        du.FV().NumPy()[:] = _solve_linearised(form.mat, res.FV().NumPy(), mask, label)
        step = 1.0
        while True:
            trial.data = state.vec - step * du
            if admissible is None or admissible(trial):
                break
            step *= 0.5
            if step < 1.0 / 64:
                raise ConvergenceError(
                    f"{label}: no admissible Newton step (phi leaves the closure's domain)",
                    residual,
                )
        if damped:  # halve the step until the residual falls (down to 1/64)
            while step > 1.0 / 64:
                form.Apply(trial, res)
                if _norm(res, mask) < (1 - 1e-4 * step) * residual:
                    break
                step *= 0.5
                trial.data = state.vec - step * du
        state.vec.data = trial
        increment = step * _norm(du, mask)
        size = max(_norm(state.vec, mask), 1e-300)
        relative = increment / size
        record = {
            "stage": label,
            "iteration": iteration,
            "increment": relative,
            "residual": residual,
            "step": step,
            "seconds": round(time.perf_counter() - start, 3),
            **(extra or {}),
        }
        history.append(record)
        if progress is not None:
            note = "".join(f" {k} {v:.3g}" for k, v in (extra or {}).items())
            progress(
                f"{label}{note}: Newton {iteration}: |du|/|U| {relative:.2e}, "
                f"residual {residual:.2e}, step {step:g}"
            )
        full_step = step == 1.0  # a shortened step is no sign of convergence
        if full_step and (
            relative < RELATIVE_TOLERANCE or (relative < floor and relative > 0.3 * previous)
        ):
            return iteration
        previous = relative
    raise ConvergenceError(
        f"{label}: Newton's method did not converge in {max_iterations} steps "
        f"(last relative increment {previous:.2e})",
        residual,
    )


def predict(form: Any, state: Any, move_data: Callable[[], None], label: str) -> None:
    """The tangent predictor of a continuation in Dirichlet data, in place.

    At a solution ``state`` of ``form`` (residual zero on the free dofs), ``move_data()``
    sets the new Dirichlet values in ``state``; the free dofs then move by
    ``dU_f = -J_ff^-1 J_fd dU_d``, the linearised response to the jump ``dU_d`` of the data,
    so that Newton's method starts close to the new solution.

    Raises
    ------
    ConvergenceError
        When the Jacobian is singular.
    """
    free = form.space.FreeDofs()
    mask = np.array([free[i] for i in range(len(free))], dtype=bool)
    form.AssembleLinearization(state.vec)
    old = state.vec.CreateVector()
    old.data = state.vec
    move_data()
    jump = state.vec.CreateVector()
    jump.data = state.vec - old
    jump.FV().NumPy()[mask] = 0.0
    rhs = state.vec.CreateVector()
    rhs.data = form.mat * jump
    response = _solve_linearised(form.mat, rhs.FV().NumPy(), mask, label)
    state.vec.FV().NumPy()[mask] -= response[mask]


def continue_in_eps(
    form: Any,
    state: Any,
    eps: Any,
    path: list[float],
    label: str,
    history: list[dict[str, Any]],
    progress: Callable[[str], None] | None = None,
    admissible: Callable[[Any], bool] | None = None,
    extra: dict[str, Any] | None = None,
    floor: float = FLOOR,
) -> None:
    """Newton's method at each regularisation of ``path`` in turn (MODEL.md 10.2, as for
    Bingham fluids), ``state`` updated in place.

    A first stage that fails is retried with a line search (``damped``, up to
    :data:`DAMPED_ITERATIONS` steps: the jump from a frictionless to a rigid base on a
    finely graded mesh diverged with full steps at every ``eps`` up to 1), then after one at
    ten times its ``eps`` (up to :data:`EPS_START`); a later stage that fails, after one at
    the geometric mean of the last ``eps`` solved and its own (down to a ratio
    :data:`EPS_FINEST_RATIO`).

    Parameters
    ----------
    form, state, label, history, progress, admissible, extra, floor
        As for :func:`newton`.
    eps : ngsolve.Parameter
        The regularisation in ``form``, set to each value.
    path : list of float
        The values, decreasing; the last is the one solved at the end.

    Raises
    ------
    ConvergenceError
        When a stage fails and no finer step is left.
    """
    path = list(path)
    saved = state.vec.CreateVector()
    reached = None  # the last eps solved
    damped = False
    while path:
        value = path[0]
        eps.Set(value)
        saved.data = state.vec
        try:
            newton(
                form,
                state,
                label,
                history,
                progress,
                admissible,
                max_iterations=DAMPED_ITERATIONS if damped else 30,
                extra={**(extra or {}), "eps": value},
                floor=floor,
                damped=damped,
            )
        except ConvergenceError:
            state.vec.data = saved
            if reached is None and not damped:
                damped = True
            elif reached is None and value < EPS_START:
                path.insert(0, min(10 * value, EPS_START))
            elif reached is not None and reached / value >= EPS_FINEST_RATIO:
                path.insert(0, math.sqrt(reached * value))
            else:
                raise
            continue
        reached = path.pop(0)
        damped = False  # the line search was for the jump; later stages take full steps
