"""Fitting a flow's parameters to measured profiles (DEM or experiment).

The paper fits the slip coefficient ``K`` and ``mu_w/mu`` to the DEM velocity profile and
takes ``phi_0`` from the DEM.  Here any numeric option of the flow (plane or annular
shear) may be free; the model is compared with the data at the data's coordinate (``y``,
or ``r`` in annular shear), residuals weighted by the standard errors
``u_err`` / ``phi_err`` when the file has them, and minimised by bounded least squares
(:func:`scipy.optimize.least_squares`).  The no-gravity mid-plane velocity is fitted
through the family coordinate ``t`` in ``[0, 1]``, which keeps every trial member
admissible; its value and error are reported as ``mid-velocity``.

Standard errors come from the Gauss-Newton covariance ``(J^T J)^-1`` at the optimum,
scaled by the reduced chi-square when the data carry no errors of their own.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.io import read_profile_csv
from dilatancy.options import case_from_options, closure_from_options, flow_options
from dilatancy.simulation import solve_steady
from dilatancy.solution import ShearSolution

__all__ = ["FitResult", "bin_average_points", "fit_profile", "fit_rate_profile", "read_profile"]

Array = NDArray[np.float64]

#: Options that can be free, with their bounds (None: from the closure or the family).
BOUNDS: dict[str, tuple[float | None, float | None]] = {
    "slip": (0.0, np.inf),
    "friction-ratio": (1e-6, 1.0),
    "ell": (1e-3, np.inf),
    "wall-phi": (None, None),
    "base-phi": (None, None),
    "mean-phi": (None, None),
    "normal-stress": (1e-9, np.inf),
    "base-at": (1e-3, None),
    "gap": (1e-3, np.inf),
    "mid-velocity": (None, None),
    "outer-slip": (0.0, np.inf),
    "outer-phi": (None, None),
    "inner-radius": (1e-3, np.inf),
    "outer-radius": (1e-3, np.inf),
}


#: Residual norm of a trial point where the model has no solution, in units of the largest
#: norm of a solved one.
FAILED_TRIAL_FACTOR = 1e3


def read_profile(path: str | os.PathLike[str], coordinate: str = "y") -> dict[str, Array]:
    """Read a profile CSV with columns ``y,u`` (``coordinate`` ``"r"``: ``r,u``) and
    optionally ``phi, u_err, phi_err``."""
    try:
        data = read_profile_csv(path)
    except OSError as exc:
        raise ParameterError(f"cannot read profile {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"profile {path} is not a text CSV file") from None
    except ValueError as exc:
        raise ParameterError(f"profile {path} is not a usable CSV: {exc}") from None
    for column in (coordinate, "u"):
        if column not in data:
            raise ParameterError(f"profile {path} has no column {column!r} (needs {coordinate},u)")
    for name, values in data.items():
        if not np.all(np.isfinite(values)):
            raise ParameterError(f"profile {path}: column {name!r} has non-finite values")
    for name in ("u_err", "phi_err"):
        if name in data and np.any(data[name] <= 0):
            raise ParameterError(f"profile {path}: column {name!r} must be > 0")
    if data[coordinate].size < 2:
        raise ParameterError(f"profile {path} has fewer than 2 rows")
    return data


@dataclass
class FitResult:
    """A fit of a flow's parameters to a profile.

    Attributes
    ----------
    values, stderr : dict of str to float
        Best-fit value and standard error of each free option (public names).
    correlation : ndarray, shape (k, k)
        Correlation matrix of the free options, in the order of ``values``.
    chi2 : float
        Sum of squared (weighted) residuals.
    dof : int
        Data points minus free parameters.
    residual_rms : float
        Root-mean-square of the unweighted velocity residual (u_w).
    weighted : bool
        Whether the residuals were weighted by the data's standard errors.
    fixed : dict
        The fixed options.
    solution : ShearSolution
        The model at the optimum.
    at_bound : list of str
        Free options that ended on a bound: their standard errors (from the unconstrained
        curvature) do not describe a confidence interval.
    unreliable_errors : str or None
        Why the standard errors are NaN, when they could not be computed (the model has
        no solution at a point of the finite-difference stencil around the optimum).
    """

    values: dict[str, float]
    stderr: dict[str, float]
    correlation: Array
    chi2: float
    dof: int
    residual_rms: float
    weighted: bool
    fixed: dict[str, Any]
    solution: ShearSolution
    at_bound: list[str] = field(default_factory=list)
    data: dict[str, Array] = field(repr=False, default_factory=dict)
    unreliable_errors: str | None = None

    @property
    def error_exceeds_value(self) -> list[str]:
        """Free options, not at a bound, whose standard error is not below the size of
        their value (or is not finite): the data barely constrain them (a value near zero
        within its error, or a parameter the profile does not determine).  Those at a
        bound are in :attr:`at_bound` (their errors describe no interval)."""
        return [
            k
            for k, v in self.values.items()
            if k not in self.at_bound
            and not (math.isfinite(self.stderr[k]) and self.stderr[k] < abs(v))
        ]

    def to_json(self) -> dict[str, Any]:
        """The JSON form written by ``dilatancy fit``."""
        return {
            **{k: {"value": self.values[k], "stderr": self.stderr[k]} for k in self.values},
            "parameters": list(self.values),
            "correlation": self.correlation.tolist(),
            "chi2": self.chi2,
            "reduced_chi2": self.chi2 / self.dof if self.dof > 0 else None,
            "dof": self.dof,
            "residual_rms": self.residual_rms,
            "weighted": self.weighted,
            "at_bound": self.at_bound,
            "error_exceeds_value": self.error_exceeds_value,
            "unreliable_errors": self.unreliable_errors,
            "fixed": self.fixed,
        }


def _bounds(
    name: str, options: Mapping[str, Any], data_range: tuple[float, float]
) -> tuple[float, float]:
    """Bounds of a free option; volume fractions stay strictly inside the closure's domain,
    and the walls outside the data (``data_range``: the smallest and largest coordinate of
    the profile), so that no trial point leaves a data point outside the layer."""
    lo, hi = BOUNDS[name]
    first, last = data_range
    if name.endswith("phi"):
        closure = closure_from_options(options)
        eps = 1e-6 * (closure.phi_max - closure.phi_min)
        return closure.phi_min + eps, closure.phi_max - eps
    if name == "base-at":
        return lo, float(options["gap"])
    if name == "gap":
        return max(lo, last), hi
    if name == "inner-radius":
        top = first
        if "outer-radius" in options:
            top = min(top, float(options["outer-radius"]) * (1 - 1e-9))
        return lo, top
    if name == "outer-radius":
        return max(lo, last, float(options.get("inner-radius", 0.0)) * (1 + 1e-9)), hi
    if name == "mid-velocity":
        return 0.0, 1.0  # the family coordinate t
    return lo, hi


def bin_average_points(
    y: Array,
    width: float,
    gap: float,
    order: int = 8,
    start: float = 0.0,
    curved: bool = False,
) -> tuple[Array, Array]:
    """Gauss-Legendre points and weights averaging over each bin ``[y - w/2, y + w/2]``
    (clipped to ``[start, start + gap]``), for comparing a model with bin-averaged data.
    ``curved``: ring averages, weighted by the radius (the area of each ring element), as
    the annular DEM measures them.

    Returns ``points`` and ``weights``, shape (len(y), order); ``weights`` rows sum to 1.
    """
    nodes, weights = np.polynomial.legendre.leggauss(order)
    lo = np.clip(y - width / 2, start, start + gap)
    hi = np.clip(y + width / 2, start, start + gap)
    points = 0.5 * (lo + hi)[:, None] + 0.5 * (hi - lo)[:, None] * nodes[None, :]
    if not curved:
        return points, np.broadcast_to(weights / 2, points.shape)
    w = weights[None, :] * points
    return points, w / w.sum(axis=1, keepdims=True)


def _distinct(free: Sequence[str]) -> list[str]:
    """The free parameters, refusing one named twice (a typo for another, most likely)."""
    seen = set()
    for name in free:
        if name in seen:
            raise ParameterError(f"--free names {name!r} twice")
        seen.add(name)
    return list(free)


def fit_profile(
    data: Mapping[str, Array],
    options: Mapping[str, Any],
    free: Sequence[str],
    bin_width: float | None = None,
    flow: str = "plane-shear",
) -> FitResult:
    """Fit the ``free`` options of ``flow`` to ``data`` (columns ``y, u`` [, ``phi, u_err,
    phi_err``]; ``r`` for ``y`` in annular shear).

    ``bin_width`` (d_p): compare the data with the model averaged over bins of that width
    centred on the data's ``y`` (DEM profiles are bin averages assigned to bin centres);
    None compares point values at ``y``.

    ``options`` holds the other options and starting values of the free ones (public
    names).  Without a starting value, ``slip`` starts at 1, ``friction-ratio`` at 0.5,
    ``ell`` at 10, ``base-phi`` at ``wall-phi`` and ``mid-velocity`` at the middle of
    the family (``t = 1/2``); the others need one.
    """
    free = _distinct(free)
    if not free:
        raise ParameterError("--free names no parameter")
    spec = flow_options(flow)
    fittable = [name for name in BOUNDS if name in spec.options]
    for name in free:
        if name not in fittable:
            known = ", ".join(fittable)
            raise ParameterError(
                f"--free: cannot fit {name!r} in {flow} (free parameters: {known})"
            )
    options = dict(options)
    gravity = bool(options.get("gravity", False))
    if (
        flow == "annular-shear"
        and "outer-slip" in free
        and "mid-velocity" not in free
        and "mid-velocity" not in options
    ):
        raise ParameterError(
            "--free outer-slip: the default member (all the shear at the inner wall) has "
            "s(R_o) = 0, so the outer slip has no effect; give or free --mid-velocity"
        )
    if "mid-velocity" in free and gravity:
        raise ParameterError("--free mid-velocity applies only without gravity")
    coordinate = spec.coordinate
    y = np.asarray(data[coordinate], dtype=float)
    u = np.asarray(data["u"], dtype=float)
    if flow == "annular-shear":
        ends = [options.get("inner-radius"), options.get("outer-radius")]
        start_at = ends[0]
        gap = None if None in ends else float(ends[1]) - float(ends[0])
        where = "the annulus"
    else:
        start_at, gap, where = 0.0, options.get("gap"), "the gap"
    if gap is not None and (np.any(y < start_at) or np.any(y > start_at + gap)):
        raise ParameterError(
            f"profile {coordinate} must lie in [{start_at:g}, {start_at + gap:g}] ({where})"
        )
    if bin_width is not None:
        if gap is None:
            raise ParameterError(f"--bin-width needs the extent of {where}")
        if not 0 < bin_width <= gap:
            raise ParameterError(
                f"--bin-width must be in (0, {gap:g}] ({where}), got {bin_width!r}"
            )
        quad_points, quad_weights = bin_average_points(
            y, bin_width, float(gap), start=float(start_at), curved=flow == "annular-shear"
        )
    use_phi = "phi" in data
    weighted = "u_err" in data or "phi_err" in data
    u_err = np.asarray(data.get("u_err", np.ones_like(u)), dtype=float)
    phi = np.asarray(data["phi"], dtype=float) if use_phi else None
    phi_err = np.asarray(data.get("phi_err", np.ones_like(u)), dtype=float) if use_phi else None
    if weighted and use_phi and ("u_err" in data) != ("phi_err" in data):
        raise ParameterError("profile: give both u_err and phi_err, or neither")

    defaults = {"slip": 1.0, "friction-ratio": 0.5, "ell": 10.0}
    if "wall-phi" in options:
        defaults["base-phi"] = defaults["outer-phi"] = options["wall-phi"]
    if "slip" in options:
        defaults["outer-slip"] = options["slip"]
    fitted_family = "mid-velocity" in free
    start = []
    for name in free:
        if name == "mid-velocity":
            start.append(0.5)  # family coordinate t
        elif name in options:
            start.append(float(options[name]))
        elif name in defaults:
            start.append(defaults[name])
        else:
            raise ParameterError(f"--free {name}: give a starting value with --{name}")
    base = {k: v for k, v in options.items() if k != "mid-velocity" or not fitted_family}
    data_range = (float(y.min()), float(y.max()))
    trial = {**base, **dict(zip(free, start, strict=True))}
    bounds = np.array([_bounds(n, trial, data_range) for n in free])
    for name, value, (lo, hi) in zip(free, start, bounds, strict=True):
        if not lo <= value <= hi:
            raise ParameterError(f"--{name} (start of the fit) must be in [{lo:g}, {hi:g}]")
    start = np.asarray(start, dtype=float)
    state: dict[str, Any] = {"warm": None}

    def model(theta: Array) -> ShearSolution:
        changes = {n: float(v) for n, v in zip(free, theta, strict=True) if n != "mid-velocity"}
        case_options = {**base, **changes}
        if fitted_family:
            # A placeholder selection: the member is chosen by t below.
            case_options["mid-velocity"] = 0.5
        case = case_from_options(case_options, flow)
        warm = state["warm"]
        if warm is not None and warm.case.domain != case.domain:
            warm = None
        solution = solve_steady(case, warm_start=warm, select=not fitted_family)
        state["warm"] = solution
        if fitted_family:
            solution = solution.member(float(theta[free.index("mid-velocity")]))
        return solution

    def predictions(solution: ShearSolution) -> dict[str, Array]:
        if bin_width is None:
            return solution.fields(y)
        fields = solution.fields(quad_points.ravel())
        return {
            k: (fields[k].reshape(quad_points.shape) * quad_weights).sum(axis=1)
            for k in ("u", "phi")
        }

    n_residuals = u.size * (2 if use_phi else 1)
    state["largest"] = 0.0  # largest residual norm of a solved trial point

    def residuals(theta: Array) -> Array:
        try:
            fields = predictions(model(theta))
        except (ConvergenceError, ParameterError):
            # A trial point where the model has no solution (e.g. the volume-fraction
            # problem has none): a residual well above that of every solved point, so the
            # trust region rejects the step and shortens it.
            state["warm"] = None
            norm = FAILED_TRIAL_FACTOR * max(state["largest"], 1.0)
            return np.full(n_residuals, norm / math.sqrt(n_residuals))
        parts = [(fields["u"] - u) / u_err]
        if use_phi:
            parts.append((fields["phi"] - phi) / phi_err)
        value = np.concatenate(parts)
        state["largest"] = max(state["largest"], float(np.linalg.norm(value)))
        return value

    model(start)  # the fixed options and the start are checked here, with their names
    result = _least_squares(residuals, start, bounds)
    theta, J = result.x, result.jac
    n_data = result.fun.size
    dof = n_data - len(free)
    if dof <= 0:
        raise ParameterError(f"{n_data} data values cannot constrain {len(free)} parameters")
    chi2 = float(result.fun @ result.fun)
    covariance = _covariance(J, free)
    if not weighted:
        covariance *= chi2 / dof
    solution = model(theta)
    values = dict(zip(free, (float(v) for v in theta), strict=True))
    if fitted_family:
        covariance, values = _to_mid_velocity(covariance, values, free, solution)
    stderr = {k: float(math.sqrt(covariance[i, i])) for i, k in enumerate(free)}
    scale = np.sqrt(np.diag(covariance))
    correlation = covariance / np.outer(scale, scale)
    fields = predictions(solution)
    return FitResult(
        values=values,
        stderr=stderr,
        correlation=correlation,
        chi2=chi2,
        dof=dof,
        residual_rms=float(np.sqrt(np.mean((fields["u"] - u) ** 2))),
        weighted=weighted,
        fixed={k: v for k, v in options.items() if k not in free},
        solution=solution,
        at_bound=_at_bound(free, result.x, result.active_mask, bounds),
        data=dict(data),
    )


def _least_squares(residuals: Callable[[Array], Array], start: Array, bounds: Array) -> Any:
    """The trust-region least-squares fit every fit here runs (bounds ``(k, 2)``), or a
    :class:`ConvergenceError` with the final cost."""
    result = least_squares(
        residuals,
        start,
        bounds=(bounds[:, 0], bounds[:, 1]),
        x_scale="jac",
        diff_step=1e-6,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=200,
    )
    if result.status <= 0:
        raise ConvergenceError(f"fit did not converge: {result.message}", float(result.cost))
    return result


def _at_bound(free: Sequence[str], theta: Array, active: Array, bounds: Array) -> list[str]:
    """Free options on a bound: active in the solver, or within a relative 1e-6 of a
    finite bound (relative to the width of the bounds, or to the bound itself, at least 1,
    when the other bound is infinite)."""
    out = []
    for name, value, flag, (lo, hi) in zip(free, theta, active, bounds, strict=True):
        near = False
        for b in (lo, hi):
            if not math.isfinite(b):
                continue
            scale = hi - lo if math.isfinite(hi - lo) else max(abs(b), 1.0)
            near = near or abs(value - b) <= 1e-6 * scale
        if flag != 0 or near:
            out.append(name)
    return out


def _covariance(J: Array, free: Sequence[str]) -> Array:
    """``(J^T J)^-1``, or a clear error naming what the data cannot constrain."""
    norms = np.linalg.norm(J, axis=0)
    for name, norm in zip(free, norms, strict=True):
        if not norm > 0:
            raise ParameterError(
                f"the data cannot constrain {name}: the residuals do not depend on it"
            )
    Js = J / norms
    s = np.linalg.svd(Js, compute_uv=False)
    if s[-1] < 1e-8 * s[0]:
        raise ParameterError(
            "the data cannot constrain "
            + ", ".join(free)
            + f" together: singular Jacobian (condition {s[0] / max(s[-1], 1e-300):.1e})"
        )
    inverse = np.linalg.inv(Js.T @ Js)
    return inverse / np.outer(norms, norms)


def _to_mid_velocity(covariance, values, free, solution):
    """Map the family coordinate t to the mid-plane velocity (value and covariance).

    ``m = t m_A + (1 - t) m_B`` with ``m_A, m_B`` the extremes; other parameters move
    ``m_A, m_B`` too, but the reported mid-plane velocity is that of the fitted member,
    and its error is propagated through ``dm/dt = m_A - m_B`` (holding the others).
    """
    i = free.index("mid-velocity")
    m = float(solution.velocity(np.array([solution.case.mid_point]))[0])
    m_a, m_b = solution.extreme_mid_velocities
    A = np.eye(len(free))
    A[i, i] = m_a - m_b
    values = dict(values)
    values["mid-velocity"] = m
    return A @ covariance @ A.T, values


#: Rate-dependent model parameters that can be free, with their bounds.
RATE_BOUNDS: dict[str, tuple[float, float]] = {
    "static-friction": (1e-3, 5.0),
    "limit-friction": (1e-3, 10.0),
    "inertia-scale": (1e-6, 10.0),
    "friction-slope": (1e-6, 1e3),
    "cooperativity": (1e-4, 1e2),
    "nonlocality": (1e-6, 1e4),
}


def fit_rate_profile(
    data: Mapping[str, Array],
    options: Mapping[str, Any],
    free: Sequence[str],
    bin_width: float | None = None,
    flow: str = "plane-shear",
) -> FitResult:
    """Fit the ``free`` parameters of a rate-dependent model (``options["model"]``:
    ``ngf``, ``bouzid`` or ``local``) to a profile, as :func:`fit_profile` does for
    Dsouza-Nott: the same residuals (u, and phi where the data has it), weights, bin
    averages, failed trial points and bound reports.

    These models have no dilatancy: their phi is uniform, the ``mean-phi`` of ``options``
    (the measured mean, as the Dsouza-Nott fits use it), so phi enters their chi2 as the
    scatter of the data about it.  Starting values: the model's defaults, or ``options``.
    With ``free`` empty the model is only evaluated (its chi2 with no parameter fitted):
    in plane shear without gravity, where the stress is uniform, these models shear the
    layer homogeneously whatever their parameters.
    """
    from dilatancy.models import model_spec, solve_rate_model

    spec = model_spec(options.get("model", ""))
    if not spec.rate_dependent:
        raise ParameterError(f"{spec.name} is not a rate-dependent model")
    free = _distinct(free)
    for name in free:
        if name not in spec.parameters:
            known = ", ".join(spec.parameters)
            raise ParameterError(
                f"--free: cannot fit {name!r} with --model {spec.name} (free parameters: {known})"
            )
    coordinate = flow_options(flow).coordinate
    x = np.asarray(data[coordinate], dtype=float)
    u = np.asarray(data["u"], dtype=float)
    base = {k: v for k, v in options.items() if k != "mean-phi"}
    mean_phi = options.get("mean-phi")
    use_phi = "phi" in data
    if use_phi and mean_phi is None:
        raise ParameterError(
            f"--model {spec.name} predicts a uniform phi: give --mean-phi to compare it with "
            "the profile's phi"
        )
    weighted = "u_err" in data or "phi_err" in data
    if weighted and use_phi and ("u_err" in data) != ("phi_err" in data):
        raise ParameterError("profile: give both u_err and phi_err, or neither")
    u_err = np.asarray(data.get("u_err", np.ones_like(u)), dtype=float)
    phi_err = np.asarray(data.get("phi_err", np.ones_like(u)), dtype=float)
    phi_part = (float(mean_phi) - np.asarray(data["phi"])) / phi_err if use_phi else None
    start = np.array([float(options.get(n, spec.parameters[n])) for n in free])
    bounds = np.array([RATE_BOUNDS[n] for n in free])
    if "static-friction" in free and "limit-friction" in spec.parameters:
        # mu(I) needs mu_s < mu_2: with mu_2 fixed, it bounds mu_s (a trial beyond would
        # fail and distort the Jacobian).
        if "limit-friction" not in free:
            limit = float(options.get("limit-friction", spec.parameters["limit-friction"]))
            i = free.index("static-friction")
            bounds[i, 1] = min(bounds[i, 1], limit * (1 - 1e-6))
    for name, value, (lo, hi) in zip(free, start, bounds, strict=True):
        if not lo <= value <= hi:
            raise ParameterError(f"--{name} (start of the fit) must be in [{lo:g}, {hi:g}]")

    def model(theta: Array) -> Any:
        return solve_rate_model({**base, **dict(zip(free, map(float, theta), strict=True))}, flow)

    first = model(start)  # the fixed options are checked here, with their names
    a, b = first.loading.domain
    if np.any(x < a) or np.any(x > b):
        raise ParameterError(f"profile {coordinate} must lie in [{a:g}, {b:g}]")
    if bin_width is not None:
        if not 0 < bin_width <= b - a:
            raise ParameterError(f"--bin-width must be in (0, {b - a:g}], got {bin_width!r}")
        points, weights = bin_average_points(
            x, bin_width, b - a, start=a, curved=flow == "annular-shear"
        )

    def velocity(solution: Any) -> Array:
        if bin_width is None:
            return solution.velocity(x)
        return (solution.velocity(points.ravel()).reshape(points.shape) * weights).sum(axis=1)

    n_residuals = u.size * (2 if use_phi else 1)
    state = {"largest": 0.0, "failures": 0}

    def residuals(theta: Array) -> Array:
        try:
            u_part = (velocity(model(theta)) - u) / u_err
        except (ConvergenceError, ParameterError):
            state["failures"] += 1
            norm = FAILED_TRIAL_FACTOR * max(state["largest"], 1.0)
            return np.full(n_residuals, norm / math.sqrt(n_residuals))
        value = u_part if phi_part is None else np.concatenate([u_part, phi_part])
        state["largest"] = max(state["largest"], float(np.linalg.norm(value)))
        return value

    if not free:
        fun = residuals(start)
        theta, J, active = start, np.zeros((fun.size, 0)), np.zeros(0)
    else:
        result = _least_squares(residuals, start, bounds)
        fun, theta, J, active = result.fun, result.x, result.jac, result.active_mask
    # The errors come from the curvature at the optimum: a stencil point there where the
    # model has no solution (a large residual stands in for it) would make them nonsense.
    unreliable = None
    if free:
        before = state["failures"]
        J = _forward_jacobian(residuals, theta, fun, bounds)
        if state["failures"] > before:
            unreliable = (
                "the model has no solution next to the optimum (a finite-difference step "
                "failed): standard errors not computed"
            )
    dof = fun.size - len(free)
    if dof <= 0:
        raise ParameterError(f"{fun.size} data values cannot constrain {len(free)}")
    chi2 = float(fun @ fun)
    if unreliable is not None:
        covariance = np.full((len(free), len(free)), np.nan)
    else:
        covariance = _covariance(J, free) if free else np.zeros((0, 0))
    if not weighted:
        covariance *= chi2 / dof
    solution = model(theta)
    stderr = {k: float(math.sqrt(covariance[i, i])) for i, k in enumerate(free)}
    scale = np.sqrt(np.diag(covariance))
    return FitResult(
        values=dict(zip(free, (float(v) for v in theta), strict=True)),
        stderr=stderr,
        correlation=covariance / np.outer(scale, scale),
        chi2=chi2,
        dof=dof,
        residual_rms=float(np.sqrt(np.mean((velocity(solution) - u) ** 2))),
        weighted=weighted,
        fixed={k: v for k, v in options.items() if k not in free},
        solution=solution,
        at_bound=_at_bound(free, theta, active, bounds) if free else [],
        data=dict(data),
        unreliable_errors=unreliable,
    )


def _forward_jacobian(
    residuals: Callable[[Array], Array], theta: Array, at: Array, bounds: Array
) -> Array:
    """Forward differences of ``residuals`` at ``theta`` (steps of 1e-6 relative, taken
    towards the inside of the bounds)."""
    J = np.empty((at.size, theta.size))
    for i in range(theta.size):
        h = 1e-6 * max(abs(theta[i]), 1e-3)
        if theta[i] + h > bounds[i, 1]:
            h = -h
        shifted = theta.copy()
        shifted[i] += h
        J[:, i] = (residuals(shifted) - at) / h
    return J
