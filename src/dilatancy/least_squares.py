"""Bounded least squares for the profile fits: scaled parameters, several starts, errors
from a Jacobian that knows where the model has no solution, and a covariance that names
what the data do not determine.

Every free parameter is mapped to an O(1) variable before the trust-region solver sees it:
``z = (theta - lower) / (upper - lower)`` on a finite range, ``z = theta / scale`` (``scale``
the start's size, at least the parameter's ``unit``) on a half-infinite one, so that the
solver's steps are alike for a volume fraction (range ~0.1), a slip coefficient (~1) and a
friction ratio in ``[0, 1]``.  The steps of the error Jacobian and the distances to a bound
are measured against each value's own size (at least a hundredth of its unit for the
steps, its unit for the bounds), so that a parameter whose range spans decades (a squared
length in ``[1e-3, 1e4]``) is neither stepped by its range nor called "at a bound" a decade
away from it.

A trial point where the model has no solution gets a residual well above that of every
solved point, so the trust region rejects the step.  The standard errors come from a
central-difference Jacobian at the optimum (one-sided next to a bound); if a point of that
stencil has no solution the errors are not computed (:attr:`Optimum.unreliable`), rather
than being taken from a Jacobian polluted by the stand-in residual.

The covariance ``(J^T J)^-1`` is computed from the SVD of the column-normalised Jacobian;
a direction whose singular value is below ``1e-8`` of the largest is undetermined: every
parameter with a component in it gets an infinite variance (not the zero a pseudo-inverse
would give), and :attr:`Optimum.undetermined` names them.  Combinations orthogonal to such
a direction (a decay length ``ell / sqrt(1 - mu_w/mu)`` when ``ell`` and ``mu_w/mu`` are
free together with constant phi) keep finite errors: :func:`propagate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from dilatancy.errors import ConvergenceError, ParameterError

__all__ = ["Optimum", "Parameter", "covariance", "minimise", "propagate"]

Array = NDArray[np.float64]

#: Residual norm of a trial point where the model has no solution, in units of the largest
#: norm of a solved one.
FAILED_TRIAL_FACTOR = 1e3
#: Relative singular value below which a direction of the Jacobian is undetermined.
SINGULAR_CUTOFF = 1e-8
#: Step of the central differences of the error Jacobian, relative to each value's size.
ERROR_STEP = 1e-5
#: Distance to a bound, relative to the value's size, within which a value is at it.
AT_BOUND = 1e-6
#: Distance, relative to the value's size, within which a bound is tried as the optimum.
NEAR_BOUND = 1e-3


@dataclass(frozen=True)
class Parameter:
    """A free parameter: its name, bounds and typical size.

    ``unit`` sets the scale of a parameter with a half-infinite range whose start is near
    zero (a slip coefficient starting at 0 is scaled by ``unit``, not by 0).
    """

    name: str
    lower: float
    upper: float
    unit: float = 1.0

    def __post_init__(self) -> None:
        if not self.lower < self.upper:
            raise ParameterError(f"bounds of {self.name}: need lower < upper")

    def scaling(self, start: float) -> tuple[float, float]:
        """``(offset, scale)`` with ``z = (theta - offset) / scale``."""
        if math.isfinite(self.lower) and math.isfinite(self.upper):
            return self.lower, self.upper - self.lower
        return 0.0, max(abs(start), self.unit)


@dataclass
class Optimum:
    """The result of :func:`minimise`, in the parameters' own units.

    Attributes
    ----------
    x : ndarray, shape (k,)
        Best-fit values.
    fun : ndarray, shape (n,)
        Residuals there.
    chi2 : float
        ``fun @ fun``.
    covariance : ndarray, shape (k, k)
        ``(J^T J)^-1`` (not scaled by the reduced chi-square); infinite variances for the
        undetermined parameters, NaN if the errors could not be computed.
    jacobian : ndarray, shape (n, k)
        ``d fun / d x`` at ``x`` (central differences).
    at_bound : list of str
        Parameters on a bound: pressed against it in the solver, within ``1e-6`` of it
        (relative to the value's size), or within ``1e-3`` of it with the bound itself
        fitting as well (chi-square no larger; the value is then the bound's).
    undetermined : list of str
        Parameters in a direction the data do not constrain.
    unreliable : str or None
        Why the errors were not computed.
    starts : int
        Starts tried.
    """

    x: Array
    fun: Array
    chi2: float
    covariance: Array
    jacobian: Array
    at_bound: list[str] = field(default_factory=list)
    undetermined: list[str] = field(default_factory=list)
    unreliable: str | None = None
    starts: int = 1


def covariance(J: Array, normalise: bool = True) -> Array:
    """``(J^T J)^-1`` from the SVD of ``J`` (shape (n, k)); a parameter in a direction
    whose singular value is below ``1e-8`` of the largest (after normalising the columns,
    unless ``normalise`` is False) gets an infinite variance and NaN covariances.

    A column of zeros (a parameter the residuals do not depend on) is undetermined too.
    """
    J = np.asarray(J, dtype=float)
    k = J.shape[1]
    if J.shape[0] < k:  # fewer residuals than parameters: the missing directions are null
        J = np.vstack([J, np.zeros((k - J.shape[0], k))])
    norms = np.linalg.norm(J, axis=0) if normalise else np.ones(k)
    zero = ~(norms > 0)
    norms = np.where(zero, 1.0, norms)
    _, sv, Vt = np.linalg.svd(J / norms, full_matrices=False)
    resolved = sv > SINGULAR_CUTOFF * sv[0] if sv.size and sv[0] > 0 else np.zeros(k, bool)
    V = Vt[resolved].T
    cov = (V / sv[resolved] ** 2) @ V.T
    undetermined = zero.copy()
    for direction in Vt[~resolved]:
        undetermined |= np.abs(direction) > 1e-6
    cov[undetermined, :] = np.nan
    cov[:, undetermined] = np.nan
    cov[undetermined, undetermined] = np.inf
    return cov / np.outer(norms, norms)


def propagate(
    function: Callable[[Array], float],
    x: Array,
    J: Array,
    weight: float = 1.0,
    bounds: Array | None = None,
) -> tuple[float, float]:
    """Value and standard error of ``function(x)`` at a fit's optimum.

    The error is ``sqrt(g^T (J^T J)^+ g) * weight`` with ``g`` the gradient of
    ``function`` (central differences, steps 1e-6 relative) and the pseudo-inverse taken on
    the directions the data determine: finite for a combination orthogonal to every
    undetermined direction (the decay length of constant phi), infinite otherwise.
    ``weight``: ``sqrt(chi2/dof)`` for data without errors of their own.  ``bounds``
    (shape (k, 2)): the gradient's steps stay inside them (one-sided at a bound).
    """
    x = np.asarray(x, dtype=float)
    value = float(function(x))
    if bounds is None:
        bounds = np.column_stack([np.full(x.size, -np.inf), np.full(x.size, np.inf)])
    g = np.empty(x.size)
    for i in range(x.size):
        h = 1e-5 * max(abs(x[i]), 1e-2)
        up, down = x.copy(), x.copy()
        up[i] = min(x[i] + h, bounds[i][1])
        down[i] = max(x[i] - h, bounds[i][0])
        f_up = function(up) if up[i] > x[i] else value
        f_down = function(down) if down[i] < x[i] else value
        g[i] = (f_up - f_down) / (up[i] - down[i])
    J = np.asarray(J, dtype=float)
    if J.shape[0] < x.size:
        J = np.vstack([J, np.zeros((x.size - J.shape[0], x.size))])
    norms = np.linalg.norm(J, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    _, sv, Vt = np.linalg.svd(J / norms, full_matrices=False)
    resolved = sv > SINGULAR_CUTOFF * sv[0]
    gs = g / norms
    for direction in Vt[~resolved]:
        if abs(direction @ gs) > 1e-6 * max(np.linalg.norm(gs), 1e-300):
            return value, math.inf
    projected = Vt[resolved] @ gs
    return value, float(math.sqrt(np.sum((projected / sv[resolved]) ** 2)) * weight)


def minimise(
    residuals: Callable[[Array], Array],
    parameters: Sequence[Parameter],
    starts: Sequence[Array],
    failures: tuple[type[BaseException], ...] = (ConvergenceError, ParameterError),
) -> Optimum:
    """Minimise ``|residuals(x)|^2`` over the box of ``parameters`` from each of ``starts``
    (the best optimum is kept); see the module docstring.

    ``residuals`` may raise one of ``failures`` at a point where the model has no solution.

    Raises
    ------
    ConvergenceError
        If no start converged (the message has the reason and the best cost).
    """
    lower = np.array([p.lower for p in parameters])
    upper = np.array([p.upper for p in parameters])
    first = np.asarray(starts[0], dtype=float)
    offset, scale = np.array([p.scaling(v) for p, v in zip(parameters, first, strict=True)]).T
    state = {"largest": 0.0, "size": None}

    def unscaled(z: Array) -> Array:
        return offset + scale * np.asarray(z, dtype=float)

    def evaluate(x: Array) -> Array | None:
        try:
            value = np.asarray(residuals(np.clip(x, lower, upper)), dtype=float)
        except failures:
            return None
        state["size"] = value.size
        state["largest"] = max(state["largest"], float(np.linalg.norm(value)))
        return value

    def scaled_residuals(z: Array) -> Array:
        value = evaluate(unscaled(z))
        if value is None:
            if state["size"] is None:
                raise ParameterError("the model has no solution at the start of the fit")
            norm = FAILED_TRIAL_FACTOR * max(state["largest"], 1.0)
            return np.full(state["size"], norm / math.sqrt(state["size"]))
        return value

    z_lower, z_upper = (lower - offset) / scale, (upper - offset) / scale
    best = None
    messages = []
    for start in starts:
        z0 = (np.asarray(start, dtype=float) - offset) / scale
        result = least_squares(
            scaled_residuals,
            z0,
            bounds=(z_lower, z_upper),
            x_scale="jac",
            diff_step=1e-7,
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=200,
        )
        if result.status <= 0:
            messages.append(f"{result.message} (cost {result.cost:.3e})")
            continue
        if best is None or result.cost < best.cost:
            best = result
    if best is None:
        raise ConvergenceError(f"fit did not converge: {'; '.join(messages)}", math.nan)
    z = best.x.copy()
    fun = evaluate(unscaled(z))
    if fun is None:
        raise ConvergenceError("the model has no solution at the fit's optimum", best.cost)
    chi2 = float(fun @ fun)
    names = [p.name for p in parameters]
    at_bound = []
    exact: dict[int, float] = {}  # values snapped to a bound, exactly (not via z)

    def point(z: Array) -> Array:
        x = unscaled(z)
        for j, b in exact.items():
            x[j] = b
        return x

    for i, name in enumerate(names):
        theta = float(unscaled(z)[i])
        floor = min(parameters[i].unit, scale[i])
        # The nearer bound first (an upper bound pressed against is tried before the lower).
        bounds = sorted(
            (b for b in (lower[i], upper[i]) if math.isfinite(b)), key=lambda b: abs(theta - b)
        )
        for bound in bounds:
            distance = abs(theta - bound)
            size = max(abs(theta), abs(bound), floor)  # distances relative to the value
            pressed = best.active_mask[i] != 0 and distance <= NEAR_BOUND * max(size, scale[i])
            if distance <= NEAR_BOUND * size or pressed:
                # The solver stops a little inside a bound it is pressed against: if the
                # bound itself fits as well, it is the optimum.
                pinned = z.copy()
                pinned[i] = (bound - offset[i]) / scale[i]
                trial = point(pinned)
                trial[i] = bound
                value = evaluate(trial)
                if value is not None and value @ value <= chi2 * (1 + 1e-9) + 1e-12:
                    at_bound.append(name)
                    z, fun, chi2 = pinned, value, float(value @ value)
                    exact[i] = float(bound)
                    break
                if pressed or distance <= AT_BOUND * size:
                    at_bound.append(name)  # pressed against the bound, kept just inside
                    break
    x = np.clip(point(z), lower, upper)  # the point evaluated (residuals see it clipped)
    steps = np.array(
        [
            ERROR_STEP * max(abs(v), _size_floor(p, c)) / c
            for p, v, c in zip(parameters, x, scale, strict=True)
        ]
    )
    J, unreliable = _error_jacobian(evaluate, z, fun, z_lower, z_upper, unscaled, steps)
    if unreliable is None:
        cov_z = covariance(J)
        cov = cov_z * np.outer(scale, scale)
        undetermined = [n for n, v in zip(names, np.diag(cov_z), strict=True) if v == math.inf]
        J = J / scale
    else:
        cov = np.full((len(names), len(names)), np.nan)
        undetermined = []
        J = np.full_like(J, np.nan)
    return Optimum(x, fun, chi2, cov, J, at_bound, undetermined, unreliable, len(starts))


def _size_floor(parameter: Parameter, scale: float) -> float:
    """The smallest size a value of ``parameter`` is measured against (steps, bounds): a
    hundredth of its unit (or of its range, if smaller)."""
    return 1e-2 * min(scale, parameter.unit)


def _error_jacobian(
    evaluate: Callable[[Array], Array | None],
    z: Array,
    at: Array,
    z_lower: Array,
    z_upper: Array,
    unscaled: Callable[[Array], Array],
    steps: Array,
) -> tuple[Array, str | None]:
    """``d residuals / dz`` by central differences with ``steps`` (scaled units: 1e-5 of
    each value's size, so a parameter with a range of decades is stepped by its own
    size, not by its range), one-sided within a step of a bound, or the reason it could
    not be computed."""
    J = np.empty((at.size, z.size))
    for i in range(z.size):
        column = None
        for h in (steps[i], steps[i] / 10):
            up, down = z.copy(), z.copy()
            up[i] = min(z[i] + h, z_upper[i])
            down[i] = max(z[i] - h, z_lower[i])
            f_up = evaluate(unscaled(up)) if up[i] > z[i] else at
            f_down = evaluate(unscaled(down)) if down[i] < z[i] else at
            # A side where the model has no solution: the other side alone.
            if f_up is None and f_down is not None and down[i] < z[i]:
                up[i], f_up = z[i], at
            if f_down is None and f_up is not None and up[i] > z[i]:
                down[i], f_down = z[i], at
            if f_up is not None and f_down is not None:
                column = (f_up - f_down) / (up[i] - down[i])
                break
        if column is None:
            return J, (
                "the model has no solution next to the optimum (the steps of the error "
                "Jacobian failed on both sides): standard errors not computed"
            )
        J[:, i] = column
    return J, None
