"""Fitting a flow's parameters to measured profiles (DEM or experiment).

The paper fits the slip coefficient ``K`` and ``mu_w/mu`` to the DEM velocity profile and
takes ``phi_0`` from the DEM.  Here any numeric option of the flow (plane or annular
shear) may be free; the model is compared with the data at the data's coordinate (``y``,
or ``r`` in annular shear), residuals weighted by the standard errors
``u_err`` / ``phi_err`` when the file has them, and minimised by bounded least squares
(:func:`scipy.optimize.least_squares`).  The no-gravity mid-plane velocity is fitted
through the family coordinate ``t`` in ``[0, 1]``, which keeps every trial member
admissible; its value and error are reported as ``mid_velocity``.

Standard errors come from the Gauss-Newton covariance ``(J^T J)^-1`` at the optimum,
scaled by the reduced chi-square when the data carry no errors of their own.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import ConvergenceError, ParameterError, named
from dilatancy.io import read_profile_csv
from dilatancy.least_squares import Parameter, minimise, propagate
from dilatancy.options import case_from_options, closure_from_options, flow_options
from dilatancy.rheology.dsouza_nott import MIN_ELL
from dilatancy.rheology.walls import decay_length
from dilatancy.simulation import solve_steady
from dilatancy.solution import ShearSolution

__all__ = [
    "FitResult",
    "bin_average_points",
    "check_positions",
    "fit_profile",
    "fit_rate_profile",
    "read_profile",
    "weighted_mean_phi",
]

Array = NDArray[np.float64]

#: Options that can be free, with their bounds (None: from the closure or the family).
BOUNDS: dict[str, tuple[float | None, float | None]] = {
    "slip": (0.0, np.inf),
    "friction_ratio": (1e-6, 1.0),
    "ell": (MIN_ELL, np.inf),
    "wall_phi": (None, None),
    "base_phi": (None, None),
    "mean_phi": (None, None),
    "normal_stress": (1e-9, np.inf),
    "base_at": (1e-3, None),
    "gap": (1e-3, np.inf),
    "mid_velocity": (None, None),
    "outer_slip": (0.0, np.inf),
    "outer_phi": (None, None),
    "inner_radius": (1e-3, np.inf),
    "outer_radius": (1e-3, np.inf),
}


#: Smallest chi-square probability of a fit that describes its data.
ACCEPTABLE_PROBABILITY = 0.01

#: Starts of the family coordinate ``t`` besides the middle: near each end of the family,
#: where a second minimum can sit.
FAMILY_STARTS = (0.1, 0.9)
#: Trial solutions kept for reading the optimum back.
SOLVED_KEPT = 64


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
    check_positions(data[coordinate], coordinate, f"profile {path}")
    return data


def weighted_mean_phi(data: Mapping[str, Array]) -> float | None:
    """The mean of a profile's phi weighted by ``phi_err^-2`` (plain without errors): the
    best uniform phi for it.  None without a phi column."""
    if "phi" not in data:
        return None
    phi = np.asarray(data["phi"], dtype=float)
    weight = np.asarray(data.get("phi_err", np.ones_like(phi)), dtype=float) ** -2
    return float(np.sum(phi * weight) / np.sum(weight))


def check_positions(x: Array, coordinate: str = "y", where: str = "profile") -> None:
    """Refuse a profile whose positions are not strictly increasing: a repeated ``y`` (or
    ``r``) row makes two residuals of one point (a fit would weigh it twice, or find
    nothing to tell them apart), and unsorted rows are most likely two profiles in one
    file.  The message names the first offending rows (counted from 1)."""
    x = np.asarray(x, dtype=float)
    steps = np.diff(x)
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        i = int(bad[0])
        kind = "repeats" if steps[i] == 0 else "goes back to"
        raise ParameterError(
            f"{where}: {coordinate} must increase strictly down the rows; row {i + 2} "
            f"{kind} {coordinate} = {x[i + 1]:g} (row {i + 1}: {x[i]:g}); average repeated "
            "rows or sort the file"
        )


@dataclass(frozen=True)
class FitResult:
    """A fit of a flow's parameters to a profile.

    Attributes
    ----------
    values, stderr : dict of str to float
        Best-fit value and standard error of each free option (by name).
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
        Every input the fit held fixed, defaults included (a Dsouza-Nott fit: the case's
        :meth:`inputs` but the free ones).
    solution : ShearSolution
        The model at the optimum.
    at_bound : list of str
        Free options that ended on a bound: their standard errors (from the unconstrained
        curvature) do not describe a confidence interval.
    unreliable_errors : str or None
        Why the standard errors are NaN, when they could not be computed (the model has
        no solution at a point of the finite-difference stencil around the optimum).
    undetermined : list of str
        Free options in a direction the data do not constrain (infinite standard
        errors): only a combination of them is determined (see :attr:`derived`).
    derived : dict of str to dict
        Combinations the profile determines, ``{"value", "stderr"}`` each: the decay
        length ``ell / sqrt(1 - mu_w/mu)`` (d_p) and ``zeta = sqrt(1 - mu_w/mu) / ell``
        (1/d_p) when ``ell`` or ``friction_ratio`` is free.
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
    undetermined: list[str] = field(default_factory=list)
    derived: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def probability(self) -> float | None:
        """The chi-square probability ``P(chi2' >= chi2)`` for ``dof`` degrees of freedom
        (None for data without errors, whose chi2 is a sum of squares)."""
        if not self.weighted or self.dof <= 0:
            return None
        from scipy.stats import chi2 as chi2_distribution

        return float(chi2_distribution.sf(self.chi2, self.dof))

    @property
    def acceptable(self) -> bool | None:
        """Whether the model describes the data within their errors: chi2 consistent with
        ``dof`` at the 1 % level (:data:`ACCEPTABLE_PROBABILITY`); None without errors."""
        probability = self.probability
        return None if probability is None else probability >= ACCEPTABLE_PROBABILITY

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

    def report(self) -> str:
        """One line: each fitted value with its standard error (or "at its bound", and
        where the error exceeds the value), then ``chi2/dof``."""

        def stated(name: str, value: float) -> str:
            if name in self.at_bound:
                return f"{name} = {value:.6g} (at its bound)"
            text = f"{name} = {value:.6g} +- {self.stderr[name]:.2g}"
            return text + (" (error exceeds the value)" if name in self.error_exceeds_value else "")

        values = ", ".join(stated(k, v) for k, v in self.values.items())
        return f"{values}; chi2/dof = {self.chi2:.4g}/{self.dof}"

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
            "undetermined": self.undetermined,
            "derived": self.derived,
            "probability": self.probability,
            "acceptable": self.acceptable,
            "fixed": self.fixed,
        }


def _bounds(
    name: str,
    options: Mapping[str, Any],
    data_range: tuple[float, float],
    flow_bounds: Mapping[str, tuple[float, float]] | None = None,
) -> tuple[float, float]:
    """Bounds of a free option; volume fractions stay strictly inside the closure's domain,
    and the walls outside the data (``data_range``: the smallest and largest coordinate of
    the profile), so that no trial point leaves a data point outside the layer."""
    lo, hi = {**BOUNDS, **(flow_bounds or {})}[name]
    first, last = data_range
    if name.endswith("phi"):
        closure = closure_from_options(options)
        eps = 1e-6 * (closure.phi_max - closure.phi_min)
        return closure.phi_min + eps, closure.phi_max - eps
    if name == "base_at":
        return lo, float(options["gap"])
    if name == "gap":
        return max(lo, last), hi
    if name == "inner_radius":
        top = first
        if "outer_radius" in options:
            top = min(top, float(options["outer_radius"]) * (1 - 1e-9))
        return lo, top
    if name == "outer_radius":
        return max(lo, last, float(options.get("inner_radius", 0.0)) * (1 + 1e-9)), hi
    if name == "mid_velocity":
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
            raise ParameterError(f"free names {name!r} twice")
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
    names).  Without a starting value, ``slip`` starts at 1, ``friction_ratio`` at 0.5,
    ``ell`` at 10, ``base_phi`` at ``wall_phi`` and ``mid_velocity`` at the middle of
    the family (``t = 1/2``); the others need one.
    """
    free = _distinct(free)
    if not free:
        raise ParameterError("free names no parameter")
    spec = flow_options(flow)
    bounds_of = {**BOUNDS, **spec.fit_bounds}
    fittable = [name for name in bounds_of if name in spec.options]
    for name in free:
        if name not in fittable:
            known = ", ".join(fittable)
            raise ParameterError(f"free: cannot fit {name!r} in {flow} (free parameters: {known})")
    options = dict(options)
    gravity = bool(options.get("gravity", False))
    for name, (needed, reason) in spec.fit_defaults(gravity).requires.items():
        if name in free and needed not in free and needed not in options:
            raise ParameterError(f"free {name!r}: {reason}; give or free {named(needed)}")
    for name in ("mid_velocity", "mean_phi", "base_phi"):
        if name in free and gravity:
            raise ParameterError(
                f"free {name!r} applies only without gravity (with gravity the load "
                "normal_stress and wall_phi set the volume fraction, and the velocity "
                "is unique)"
            )
    coordinate = spec.coordinate
    y = np.asarray(data[coordinate], dtype=float)
    check_positions(y, coordinate)
    u = np.asarray(data["u"], dtype=float)
    start_at, gap = spec.extent(options)
    where = "the layer"
    if gap is not None and (np.any(y < start_at) or np.any(y > start_at + gap)):
        raise ParameterError(
            f"profile {coordinate} must lie in [{start_at:g}, {start_at + gap:g}] ({where})"
        )
    if bin_width is not None:
        if gap is None:
            raise ParameterError(f"bin_width needs the extent of {where}")
        if not 0 < bin_width <= gap:
            raise ParameterError(f"bin_width must be in (0, {gap:g}] ({where}), got {bin_width!r}")
        quad_points, quad_weights = bin_average_points(
            y, bin_width, float(gap), start=float(start_at), curved=spec.curved
        )
    use_phi = "phi" in data
    weighted = "u_err" in data or "phi_err" in data
    u_err = np.asarray(data.get("u_err", np.ones_like(u)), dtype=float)
    phi = np.asarray(data["phi"], dtype=float) if use_phi else None
    phi_err = np.asarray(data.get("phi_err", np.ones_like(u)), dtype=float) if use_phi else None
    if weighted and use_phi and ("u_err" in data) != ("phi_err" in data):
        raise ParameterError("profile: give both u_err and phi_err, or neither")

    defaults = {"slip": 1.0, "friction_ratio": 0.5, "ell": 10.0}
    if "wall_phi" in options:
        defaults["base_phi"] = defaults["outer_phi"] = options["wall_phi"]
    if "slip" in options:
        defaults["outer_slip"] = options["slip"]
    fitted_family = "mid_velocity" in free
    start = []
    for name in free:
        if name == "mid_velocity":
            start.append(0.5)  # family coordinate t
        elif name in options:
            start.append(float(options[name]))
        elif name in defaults:
            start.append(defaults[name])
        else:
            raise ParameterError(f"free {name!r}: give a starting value with {named(name)}")
    base = {k: v for k, v in options.items() if k != "mid_velocity" or not fitted_family}
    data_range = (float(y.min()), float(y.max()))
    trial = {**base, **dict(zip(free, start, strict=True))}
    bounds = np.array([_bounds(n, trial, data_range, spec.fit_bounds) for n in free])
    for name, value, (lo, hi) in zip(free, start, bounds, strict=True):
        if not lo <= value <= hi:
            raise ParameterError(f"{named(name)} (start of the fit) must be in [{lo:g}, {hi:g}]")
    start = np.asarray(start, dtype=float)
    # The solutions of the last trial points, by their parameter values: the optimum is
    # read back from here rather than solved again from another warm start (which can
    # fail where the solve inside the fit did not).
    state: dict[str, Any] = {"warm": None, "solved": {}}

    def model(theta: Array) -> ShearSolution:
        key = np.asarray(theta, dtype=float).tobytes()
        if key in state["solved"]:
            return state["solved"][key]
        solution = solve_trial(theta)
        state["solved"][key] = solution
        while len(state["solved"]) > SOLVED_KEPT:
            state["solved"].pop(next(iter(state["solved"])))
        return solution

    def solve_trial(theta: Array) -> ShearSolution:
        changes = {n: float(v) for n, v in zip(free, theta, strict=True) if n != "mid_velocity"}
        case_options = {**base, **changes}
        if fitted_family:
            # A placeholder selection: the member is chosen by t below.
            case_options["mid_velocity"] = 0.5
        case = case_from_options(case_options, flow)
        warm = state["warm"]
        if warm is not None and warm.case.domain != case.domain:
            warm = None
        try:
            solution = solve_steady(case, warm_start=warm, select=not fitted_family)
        except ConvergenceError:
            if warm is None:
                raise
            # A warm start from a distant trial can lead the solver astray: once more cold.
            solution = solve_steady(case, select=not fitted_family)
        state["warm"] = solution
        if fitted_family:
            solution = solution.member(float(theta[free.index("mid_velocity")]))
        return solution

    def predictions(solution: ShearSolution) -> dict[str, Array]:
        if bin_width is None:
            return solution.fields(y)
        fields = solution.fields(quad_points.ravel())
        return {
            k: (fields[k].reshape(quad_points.shape) * quad_weights).sum(axis=1)
            for k in ("u", "phi")
        }

    def residuals(theta: Array) -> Array:
        try:
            fields = predictions(model(theta))
        except (ConvergenceError, ParameterError):
            # A trial point where the model has no solution (e.g. the volume-fraction
            # problem has none): the next solve starts cold; minimise() rejects the step.
            state["warm"] = None
            raise
        parts = [(fields["u"] - u) / u_err]
        if use_phi:
            parts.append((fields["phi"] - phi) / phi_err)
        return np.concatenate(parts)

    model(start)  # the fixed options and the start are checked here, with their names
    parameters = [Parameter(n, lo, hi) for n, (lo, hi) in zip(free, bounds, strict=True)]
    starts = [start]
    if fitted_family:
        # The chi-square can have a minimum near each end of the family (the band at one
        # wall or at the other): start there too and keep the best.
        i = free.index("mid_velocity")
        for t in FAMILY_STARTS:
            other = start.copy()
            other[i] = t
            starts.append(other)
    optimum = minimise(residuals, parameters, starts)
    theta = optimum.x
    n_data = optimum.fun.size
    dof = n_data - len(free)
    if dof <= 0:
        raise ParameterError(f"{n_data} data values cannot constrain {len(free)} parameters")
    chi2 = optimum.chi2
    covariance = optimum.covariance.copy()
    weight = 1.0 if weighted else math.sqrt(chi2 / dof)
    covariance *= weight**2
    unreliable = optimum.unreliable
    solution = model(theta)
    values = dict(zip(free, (float(v) for v in theta), strict=True))
    if fitted_family:
        i = free.index("mid_velocity")
        mid = np.array([solution.case.mid_point])

        def mid_velocity(x: Array) -> float:
            return float(model(x).velocity(mid)[0])

        values["mid_velocity"] = mid_velocity(theta)
        if optimum.unreliable is None:
            # m = t m_A(theta) + (1 - t) m_B(theta): every parameter moves it, not t alone.
            try:
                error = propagate(mid_velocity, theta, optimum.jacobian, weight, bounds)[1]
            except (ConvergenceError, ParameterError) as exc:
                error = math.nan
                unreliable = f"the mid-velocity's error was not computed: {exc}"
            covariance = _replace_row(covariance, i, error)
        solution = model(theta)
    fields = predictions(solution)
    derived = {}
    if optimum.unreliable is None and ("ell" in free or "friction_ratio" in free):
        derived = _decay_length(free, theta, options, optimum.jacobian, weight)
    return FitResult(
        values=values,
        stderr=_stderr(covariance, free),
        correlation=_correlation(covariance),
        chi2=chi2,
        dof=dof,
        residual_rms=float(np.sqrt(np.mean((fields["u"] - u) ** 2))),
        weighted=weighted,
        # Every input the fit held, defaults included (ell, the closure's parameters); not
        # those the case does not use (None).
        fixed={k: v for k, v in solution.case.inputs().items() if k not in free and v is not None},
        solution=solution,
        at_bound=optimum.at_bound,
        data=dict(data),
        unreliable_errors=unreliable,
        undetermined=optimum.undetermined,
        derived=derived,
    )


def _stderr(covariance: Array, free: Sequence[str]) -> dict[str, float]:
    """Standard errors from a covariance (infinite for undetermined parameters)."""
    return {k: float(math.sqrt(covariance[i, i])) for i, k in enumerate(free)}


def _correlation(covariance: Array) -> Array:
    scale = np.sqrt(np.diag(covariance))
    with np.errstate(invalid="ignore", divide="ignore"):
        return covariance / np.outer(scale, scale)


def _decay_length(
    free: Sequence[str], theta: Array, options: Mapping[str, Any], J: Array, weight: float
) -> dict[str, dict[str, float]]:
    """The combinations of ``ell`` and ``mu_w/mu`` the velocity of constant phi depends on
    (section 4 of the model notes): the decay length ``ell / sqrt(1 - mu_w/mu)`` and
    ``zeta = sqrt(1 - mu_w/mu) / ell``, with errors propagated on the directions the data
    determine (finite even when ``ell`` and ``mu_w/mu`` are not determined one by one)."""

    def pick(name: str, x: Array) -> float:
        if name in free:
            return float(x[list(free).index(name)])
        default = {"ell": 10.0, "friction_ratio": 0.5}[name]
        return float(options.get(name, default))

    if pick("friction_ratio", theta) >= 1.0:
        return {}  # fully rough: no decay

    def decay(x: Array) -> float:
        return decay_length(pick("ell", x), min(pick("friction_ratio", x), 1 - 1e-15))

    def zeta(x: Array) -> float:
        return 1.0 / decay(x)

    out = {}
    for name, function in (("decay_length", decay), ("zeta", zeta)):
        value, error = propagate(function, theta, J, weight)
        out[name] = {"value": value, "stderr": error}
    return out


def _replace_row(covariance: Array, i: int, error: float) -> Array:
    """The covariance with parameter ``i`` replaced by a derived one of standard error
    ``error`` whose covariances with the others are not computed (NaN)."""
    out = covariance.copy()
    out[i, :] = np.nan
    out[:, i] = np.nan
    out[i, i] = error**2
    return out


#: Rate-dependent model parameters that can be free, with their bounds: physical ranges
#: of the material parameters (docs/models.md), the slip coefficients of (3.2a), and the
#: uniform phi (fitted to the profile's phi).
RATE_BOUNDS: dict[str, tuple[float, float]] = {
    "static_friction": (0.05, 1.0),
    "limit_friction": (0.05, 2.0),
    "inertia_scale": (1e-3, 10.0),
    "friction_slope": (1e-2, 10.0),
    "cooperativity": (1e-3, 5.0),
    "nonlocality": (1e-3, 1e4),
    "slip": (0.0, np.inf),
    "outer_slip": (0.0, np.inf),
    "uniform_phi": (1e-3, 1.0 - 1e-3),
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

    These models have no dilatancy: their phi is uniform.  ``uniform_phi`` free fits it to
    the profile's phi (it is then counted as a parameter; with gravity it also sets the
    hydrostatic pressure); fixed, it is ``options["phi"]``.  ``slip`` (and ``outer_slip``
    in annular shear; in plane shear without gravity ``slip`` is the same at both walls,
    as for Dsouza-Nott) gives the walls the slip law (3.2a), this package's extension of
    these models.  Starting values: the model's defaults, or ``options``.  With ``free``
    empty the model is only evaluated.
    """
    from dilatancy.models import model_spec, rate_models_of, solve_rate_model

    spec = model_spec(options.get("model", ""))
    if not spec.rate_dependent:
        raise ParameterError(f"{spec.name} is not a rate-dependent model")
    free = _distinct(free)
    fittable = [*spec.parameters, *rate_models_of(flow).walls, "uniform_phi"]
    for name in free:
        if name not in fittable:
            raise ParameterError(
                f"free: cannot fit {name!r} with `model` {spec.name} (free parameters: "
                f"{', '.join(fittable)})"
            )
    coordinate = flow_options(flow).coordinate
    x = np.asarray(data[coordinate], dtype=float)
    check_positions(x, coordinate)
    u = np.asarray(data["u"], dtype=float)
    base = {k: v for k, v in options.items() if k != "mean_phi"}
    if "mean_phi" in options and "phi" not in options:
        # mean_phi: the uniform phi, held fixed.
        base["phi"] = options["mean_phi"]
    options = base
    use_phi = "phi" in data
    if "uniform_phi" in free and not use_phi:
        raise ParameterError("free 'uniform_phi' needs a profile with a phi column")
    if use_phi and "uniform_phi" not in free and "phi" not in options:
        raise ParameterError(
            f"`model` {spec.name} predicts a uniform phi: fit it (free 'uniform_phi') or "
            "give `phi` to compare it with the profile's phi"
        )
    weighted = "u_err" in data or "phi_err" in data
    if weighted and use_phi and ("u_err" in data) != ("phi_err" in data):
        raise ParameterError("profile: give both u_err and phi_err, or neither")
    u_err = np.asarray(data.get("u_err", np.ones_like(u)), dtype=float)
    phi = np.asarray(data["phi"], dtype=float) if use_phi else None
    phi_err = np.asarray(data.get("phi_err", np.ones_like(u)), dtype=float)
    defaults = {**spec.parameters, "slip": 0.0, "outer_slip": 0.0}
    held_defaults = {*spec.parameters, *rate_models_of(flow).walls}
    if use_phi:
        defaults["uniform_phi"] = weighted_mean_phi(data)
    start = np.array(
        [float(options.get("phi" if n == "uniform_phi" else n, defaults[n])) for n in free]
    )
    bounds = np.array([RATE_BOUNDS[n] for n in free])
    if "static_friction" in free and "limit_friction" in spec.parameters:
        # mu(I) needs mu_s < mu_2: with mu_2 fixed, it bounds mu_s (a trial beyond would
        # fail and distort the Jacobian).
        if "limit_friction" not in free:
            limit = float(options.get("limit_friction", spec.parameters["limit_friction"]))
            i = free.index("static_friction")
            bounds[i, 1] = min(bounds[i, 1], limit * (1 - 1e-6))
    for name, value, (lo, hi) in zip(free, start, bounds, strict=True):
        if not lo <= value <= hi:
            raise ParameterError(f"{named(name)} (start of the fit) must be in [{lo:g}, {hi:g}]")

    def trial(theta: Array) -> dict[str, Any]:
        values = dict(zip(free, map(float, theta), strict=True))
        out = {**base, **values}
        if "uniform_phi" in values:
            out.pop("uniform_phi")
            out["phi"] = values["uniform_phi"]
        if not out.get("gravity"):
            out.pop("phi", None)  # phi enters only the hydrostatic pressure
        return out

    def model(theta: Array) -> Any:
        return solve_rate_model(trial(theta), flow)

    first = model(start)  # the fixed options are checked here, with their names
    a, b = first.loading.domain
    if np.any(x < a) or np.any(x > b):
        raise ParameterError(f"profile {coordinate} must lie in [{a:g}, {b:g}]")
    if bin_width is not None:
        if not 0 < bin_width <= b - a:
            raise ParameterError(f"bin_width must be in (0, {b - a:g}], got {bin_width!r}")
        points, weights = bin_average_points(
            x, bin_width, b - a, start=a, curved=flow_options(flow).curved
        )

    def velocity(solution: Any) -> Array:
        if bin_width is None:
            return solution.velocity(x)
        return (solution.velocity(points.ravel()).reshape(points.shape) * weights).sum(axis=1)

    def uniform_phi(theta: Array) -> float:
        if "uniform_phi" in free:
            return float(theta[free.index("uniform_phi")])
        return float(options["phi"])

    def residuals(theta: Array) -> Array:
        u_part = (velocity(model(theta)) - u) / u_err
        if phi is None:
            return u_part
        return np.concatenate([u_part, (uniform_phi(theta) - phi) / phi_err])

    if free:
        optimum = minimise(
            residuals, [Parameter(n, *b) for n, b in zip(free, bounds, strict=True)], [start]
        )
        theta, fun = optimum.x, optimum.fun
        covariance = optimum.covariance.copy()
        at_bound, undetermined, unreliable = (
            optimum.at_bound,
            optimum.undetermined,
            optimum.unreliable,
        )
    else:
        theta, fun = start, residuals(start)
        covariance = np.zeros((0, 0))
        at_bound, undetermined, unreliable = [], [], None
    dof = fun.size - len(free)
    if dof <= 0:
        raise ParameterError(f"{fun.size} data values cannot constrain {len(free)}")
    chi2 = float(fun @ fun)
    if not weighted:
        covariance *= chi2 / dof
    solution = model(theta)
    values = dict(zip(free, (float(v) for v in theta), strict=True))
    return FitResult(
        values=values,
        stderr=_stderr(covariance, free),
        correlation=_correlation(covariance),
        chi2=chi2,
        dof=dof,
        residual_rms=float(np.sqrt(np.mean((velocity(solution) - u) ** 2))),
        weighted=weighted,
        # Every input the fit held, the model's defaults and the walls' included.
        fixed={
            **{k: v for k, v in defaults.items() if k in held_defaults and k not in free},
            **{k: v for k, v in options.items() if k not in free},
        },
        solution=solution,
        at_bound=at_bound,
        data=dict(data),
        unreliable_errors=unreliable,
        undetermined=undetermined,
    )
