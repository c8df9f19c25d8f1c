"""An implicit integrator for semi-discrete systems ``M dz/dt = f(t, z)`` with a diagonal
``M`` of ones (evolution rows) and zeros (algebraic rows: boundary conditions,
quasi-static balances): variable-step BDF of order 2 (order 1 on the first step), with
error control on the evolution rows.

The Jacobian ``df/dz`` is computed from ``f`` itself by the complex step, on all columns
at once: ``f`` must accept a complex batch ``Z`` of shape (k, n) and return (k, n), and be
analytic in ``Z`` (no ``abs``, ``max``, comparisons on the state).  It is exact to roundoff,
so a hand-written Jacobian cannot drift from the residual.

Variable-step BDF2 (the derivative at ``t_{n+1}`` of the quadratic through the last three
solutions), with ``h = t_{n+1} - t_n``, ``w = h / (t_n - t_{n-1})``::

    dz/dt ~ [ (1 + 2w)/(1 + w) z_{n+1} - (1 + w) z_n + w^2/(1 + w) z_{n-1} ] / h

Its local error is ``h^2 (h + h_prev) (1 + w)/(1 + 2w) z'''/6``, estimated with the third
divided difference of the last four solutions.  A linear invariant ``c . z`` of the
semi-discrete system (``c . f = 0`` and ``c . M = c``, such as a discrete mass) is kept
by the formula to the accuracy of the Newton solve.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from dilatancy.errors import ConvergenceError

__all__ = ["IntegrationReport", "StepFailure", "complex_step_jacobian", "integrate"]

from dilatancy.solvers.complex_step import COMPLEX_STEP

Array = NDArray[np.float64]
System = Callable[[float, NDArray], NDArray]

NEWTON_ITERATIONS = 8
SAFETY = 0.9
#: Largest step ratio: variable-step BDF2 is zero-stable for ratios below 1 + sqrt(2).
MAX_GROWTH = 2.0
MIN_SHRINK = 0.2
#: Newton contraction above which the Jacobian is refreshed.
SLOW_NEWTON = 0.3
MAX_JACOBIAN_AGE = 20


class StepFailure(Exception):
    """Raised by ``f`` (or ``check``) for a state it cannot evaluate (a volume fraction
    outside the closure's domain, say): the integrator retries with a smaller step."""


@dataclass(frozen=True)
class IntegrationReport:
    """How the integration went.

    Attributes
    ----------
    steps, rejected : int
        Accepted steps and steps rejected (error estimate, Newton failure or a state
        ``f`` refused).
    newton_iterations, jacobians : int
        Total Newton iterations and Jacobian evaluations.
    smallest_step, largest_step : float
        Extreme accepted steps, in the time unit of ``f``.
    """

    steps: int
    rejected: int
    newton_iterations: int
    jacobians: int
    smallest_step: float
    largest_step: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def complex_step_jacobian(f: System, t: float, z: Array) -> Array:
    """``df/dz`` at ``(t, z)``, shape (n, n), by the complex step on every column at once."""
    n = z.size
    Z = z[None, :] + 1j * COMPLEX_STEP * np.eye(n)
    return np.asarray(f(t, Z)).imag.T / COMPLEX_STEP


def _divided_differences(times: list[float], states: list[Array]) -> Array:
    """The last divided difference of the given points (the highest order they allow)."""
    table = [s.copy() for s in states]
    for order in range(1, len(times)):
        table = [
            (table[i + 1] - table[i]) / (times[i + order] - times[i]) for i in range(len(table) - 1)
        ]
    return table[0]


def integrate(*args, **kwargs) -> tuple[Array, IntegrationReport]:
    """Integrate ``M dz/dt = f(t, z)`` from ``t = 0`` to ``t_end``: see :func:`_integrate`
    for the parameters.

    Runs with one BLAS thread: the dense solves are small (n ~ 150), and OpenBLAS's
    threads made them four times slower on two cores (measured by
    ``benchmarks/bench_start_up.py``).
    """
    with threadpool_limits(limits=1, user_api="blas"):
        return _integrate(*args, **kwargs)


def _integrate(
    f: System,
    mass: Array,
    z0: Array,
    t_end: float,
    *,
    rtol: float,
    atol: Array | float,
    first_step: float,
    output_times: Array,
    max_step: float = np.inf,
    max_steps: int = 200_000,
    newton_tolerance: float = 0.1,
    fixed_step: float | None = None,
    check: Callable[[float, Array], None] | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[Array, IntegrationReport]:
    """Integrate ``M dz/dt = f(t, z)`` from ``t = 0`` to ``t_end``.

    Parameters
    ----------
    f : callable
        ``f(t, Z)`` for ``Z`` of shape (n,) or a complex batch (k, n); the same shape out.
    mass : ndarray, shape (n,)
        Diagonal of ``M``: 1 on evolution rows, 0 on algebraic rows.
    z0 : ndarray, shape (n,)
        State at ``t = 0``; its algebraic part need not be consistent (the first step
        enforces the algebraic rows, as after an impulsive start).
    t_end : float
        Final time, > 0.
    rtol, atol : float and float or ndarray (n,)
        Error tolerances of the evolution rows: the weighted RMS of the local error
        estimate, weights ``atol + rtol |z|``, is kept below 1.
    first_step : float
        Size of the first (order 1) step; later steps are chosen by the error control.
    output_times : ndarray, shape (m,)
        Increasing times in ``(0, t_end]`` at which the state is returned; each is hit
        exactly by a step (dense output is not used).
    max_step : float
        Largest step allowed.
    newton_tolerance : float
        Newton stops when the weighted RMS of its correction is below this (all rows).
    fixed_step : float, optional
        Take steps of this size (the one that reaches an output time up to 10 % longer or
        shorter) without error control: for convergence studies in the step size.
    check : callable, optional
        ``check(t, z)`` on each Newton-converged step; raise :class:`StepFailure` to
        reject it.
    progress : callable, optional
        Called with the time after each accepted step.

    Returns
    -------
    states : ndarray, shape (m, n)
        The state at ``output_times``.
    report : IntegrationReport

    Raises
    ------
    ConvergenceError
        When the step size falls below ``1e-14 t_end`` (Newton fails or ``f`` refuses the
        state at every step size) or the number of steps exceeds ``max_steps``.
    """
    z0 = np.asarray(z0, dtype=float)
    mass = np.asarray(mass, dtype=float)
    evolution = mass > 0
    atol = np.broadcast_to(np.asarray(atol, dtype=float), z0.shape)
    output_times = np.asarray(output_times, dtype=float)
    states = np.empty((output_times.size, z0.size))
    next_output = 0

    times: list[float] = [0.0]
    history: list[Array] = [z0]
    t = 0.0
    h = min(first_step, max_step) if fixed_step is None else fixed_step
    steps = rejected = iterations = jacobians = 0
    smallest, largest = np.inf, 0.0
    # Max-norm of the last Newton residual evaluated: what a ConvergenceError reports.
    last_residual = np.nan
    last_reason = "none"
    h_min = 1e-14 * t_end
    # The Jacobian is kept from step to step (refactored when h changes) and refreshed
    # when Newton slows down, fails, or after MAX_JACOBIAN_AGE steps.
    J: Array | None = None
    lu = None
    lu_key = (np.nan, np.nan)
    J_age = 0
    retried = False

    while next_output < output_times.size:
        if steps + rejected >= max_steps:
            error = ConvergenceError(
                f"time integration took more than {max_steps} steps", last_residual
            )
            error.reached = t  # where it stopped, for the caller to state in its own unit
            raise error
        target = output_times[next_output]
        # Hit the output time exactly, stretching the step by up to 10 % rather than
        # leaving a sliver step after it.
        hit = t + 1.1 * h >= target * (1 - 1e-12)
        if hit:
            h = target - t
        t_new = t + h
        z_prev = history[-1]
        if len(history) == 1:
            a_new, combo = 1.0, z_prev  # backward Euler
        else:
            w = h / (times[-1] - times[-2])
            a_new = (1 + 2 * w) / (1 + w)
            combo = (1 + w) * z_prev - w * w / (1 + w) * history[-2]
        weights = atol + rtol * np.abs(z_prev)

        accepted, z_new, error = False, z_prev.copy(), np.inf
        try:
            previous = np.inf
            for _ in range(NEWTON_ITERATIONS):
                if J is None:
                    J = complex_step_jacobian(f, t_new, z_new)
                    jacobians += 1
                    J_age, lu = 0, None
                if lu is None or lu_key != (h, a_new):
                    A = np.diag(mass * a_new / h) - J
                    # Rows equilibrated: they mix 1/h, stiff stresses and boundary
                    # conditions of very different scales.
                    row_scale = 1.0 / np.max(np.abs(A), axis=1)
                    lu = scipy.linalg.lu_factor(row_scale[:, None] * A)
                    lu_key = (h, a_new)
                G = mass * (a_new * z_new - combo) / h - f(t_new, z_new)
                last_residual = float(np.max(np.abs(G)))
                if not np.isfinite(last_residual):
                    raise StepFailure("non-finite residual")
                dz = scipy.linalg.lu_solve(lu, -row_scale * G)
                z_new = z_new + dz
                iterations += 1
                size = float(np.sqrt(np.mean((dz / weights) ** 2)))
                if size < newton_tolerance:
                    accepted = True
                    break
                last_reason = "Newton did not converge"
                if size > SLOW_NEWTON * previous:
                    # Slow or diverging: a fresh Jacobian at the current iterate.
                    J = None
                    if size > previous:
                        z_new = z_prev.copy()
                        previous = np.inf
                        continue
                previous = size
            if accepted and check is not None:
                check(t_new, z_new)
        except StepFailure as exc:
            accepted, last_reason = False, str(exc)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
            accepted, last_reason = False, f"linear algebra failed ({exc})"
        if not accepted:
            J = None  # the next attempt starts from a fresh Jacobian

        if accepted:
            if len(history) >= 3:
                h_prev = times[-1] - times[-2]
                w = h / h_prev
                dd3 = _divided_differences([*times[-3:], t_new], [*history[-3:], z_new])
                local = h * h * (h + h_prev) * (1 + w) / (1 + 2 * w) * dd3
                error = float(np.sqrt(np.mean((local[evolution] / weights[evolution]) ** 2)))
            else:
                error = 0.0  # the first two (small) steps are taken as they come
            if error > 1.0 and fixed_step is None:
                accepted, last_reason = False, "local error above tolerance"

        if not accepted and fixed_step is not None:
            if not retried:
                retried = True  # once more, from a fresh Jacobian
                continue
            raise ConvergenceError(
                f"Newton did not converge at t = {t_new:.6g} with the fixed step {h:.3g}",
                last_residual,
            )
        if not accepted:
            rejected += 1
            if np.isfinite(error) and error > 1.0:
                h *= max(MIN_SHRINK, SAFETY * error ** (-1 / 3))
            else:
                h *= 0.25
            if h < h_min:
                raise ConvergenceError(
                    f"time integration stalled at t = {t:.6g}: the step fell below "
                    f"{h_min:.3g}; last rejection: {last_reason}",
                    last_residual,
                )
            continue

        retried = False
        steps += 1
        J_age += 1
        if J_age >= MAX_JACOBIAN_AGE:
            J = None
        smallest, largest = min(smallest, h), max(largest, h)
        t = t_new
        times.append(t)
        history.append(z_new)
        if len(history) > 4:
            del times[0], history[0]
        if progress is not None:
            progress(t)
        if hit:
            states[next_output] = z_new
            next_output += 1
        if error > 0:
            factor = min(MAX_GROWTH, SAFETY * error ** (-1 / 3))
        else:
            factor = 2.0
        h = min(h * factor, max_step) if fixed_step is None else fixed_step

    report = IntegrationReport(steps, rejected, iterations, jacobians, smallest, largest)
    return states, report
