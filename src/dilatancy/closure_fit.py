"""Fits of the critical-state closure and of the friction law to homogeneous-shear data.

The data are steady states of homogeneous simple shear at controlled normal stress ``p``
and inertia number ``I`` (``dilatancy dem calibrate``): ``phi(p, I)`` and
``mu(p, I) = tau / p`` with standard errors.  The model is rate-independent: its closure
``p_c = Pi(phi)`` (3.5) is the quasi-static critical state, the limit ``I -> 0``.  Three
steps:

1. **Quasi-static limit.**  At each pressure, ``phi = phi_qs - b I`` (the linear dilatancy
   law, valid for ``I << 0.1``) fitted by weighted least squares over the measured ``I``
   gives ``phi_qs(p)`` with its standard error (from the data errors).
2. **Closure.**  ``phi_qs(p) = Pi^-1(p)`` fitted for (3.5) (``alpha``, ``phi_min``,
   ``phi_max``), for the power law ``Pi = alpha (phi - phi_c)^beta``
   (:class:`~dilatancy.rheology.closures.PowerLawClosure`) and for the threshold form
   ``phi_qs = phi_c + (slope/k) ln(1 + (p/p_knee)^k)``
   (:class:`~dilatancy.rheology.closures.ThresholdClosure`), each by weighted least squares
   in ``phi`` (the pressure is imposed, so its error is small).  A fit is *acceptable* when
   the probability of a chi-square at least as large is above 1 % and no parameter ended on
   a bound.
3. **Friction.**  ``mu = mu_s + b_mu I`` over all cases (the linear part of mu(I), which is
   all that ``I <= 1e-2`` resolves).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import ParameterError
from dilatancy.least_squares import covariance
from dilatancy.rheology.closures import CLOSURE_FORMS, CriticalStateClosure

__all__ = [
    "ACCEPTABLE_PROBABILITY",
    "ClosureFit",
    "LinearFit",
    "PackingScatter",
    "combine_packings",
    "fit_closure",
    "fit_friction_law",
    "packing_scatter",
    "quasi_static_limit",
    "quasi_static_packings",
]

Array = NDArray[np.float64]

#: A fit is acceptable when P(chi2 >= observed) exceeds this.
ACCEPTABLE_PROBABILITY = 0.01


@dataclass(frozen=True)
class LinearFit:
    """``value = intercept + slope x`` by weighted least squares, errors from the data."""

    intercept: float
    intercept_err: float
    slope: float
    slope_err: float
    chi2: float
    dof: int


def _linear_fit(x: Array, y: Array, err: Array) -> LinearFit:
    """Weighted straight line; standard errors from the data errors (not rescaled)."""
    x, y, err = (np.asarray(a, dtype=float) for a in (x, y, err))
    if x.size < 2 or np.unique(x).size < 2:
        raise ParameterError("a linear extrapolation needs at least two distinct values")
    if np.any(~(err > 0)):
        raise ParameterError("the errors of a weighted fit must be > 0")
    w = 1.0 / err**2
    A = np.column_stack([np.ones_like(x), x]) * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(A, y * np.sqrt(w), rcond=None)
    cov = np.linalg.inv(A.T @ A)
    chi2 = float(np.sum(w * (y - coef[0] - coef[1] * x) ** 2))
    return LinearFit(
        float(coef[0]),
        float(math.sqrt(cov[0, 0])),
        float(coef[1]),
        float(math.sqrt(cov[1, 1])),
        chi2,
        int(x.size - 2),
    )


def _extrapolate(group: Sequence[Mapping[str, Any]], p: float, seed: Any) -> dict[str, float]:
    """One packing's ``phi`` at one pressure extrapolated linearly in ``I`` to ``I = 0``."""
    if len(group) < 2:
        packing = "" if seed is None else f" (seed {seed})"
        raise ParameterError(
            f"pressure {p:g}{packing} has one inertia number: the quasi-static limit needs "
            "two or more"
        )
    fit = _linear_fit(
        np.array([c["inertia_number_measured"] for c in group]),
        np.array([c["phi"] for c in group]),
        np.array([c["phi_err"] for c in group]),
    )
    return {
        "pressure": float(np.mean([c.get("pressure_yy", p) for c in group])),
        "phi": fit.intercept,
        "phi_err": fit.intercept_err,
        "slope": fit.slope,
        "slope_err": fit.slope_err,
        "chi2": fit.chi2,
        "dof": fit.dof,
    }


@dataclass(frozen=True)
class PackingScatter:
    """Scatter of ``phi_qs`` between packings (seeds) beyond their own errors.

    ``variance`` is the between-packing variance ``tau^2`` added to every packing's own
    variance; ``chi2`` is that of the replicates about their pressure's weighted mean with
    ``tau = 0``, for ``dof`` degrees of freedom (packings minus pressures, over the
    pressures measured with more than one packing), and ``probability`` its
    ``P(chi2 >= observed)``: small when the packings differ by more than their errors.
    """

    variance: float
    chi2: float
    dof: int
    probability: float

    @property
    def std(self) -> float:
        return math.sqrt(self.variance)


def _weighted_mean(values: Array, own: Array, variance: float) -> tuple[float, Array]:
    """Mean of ``values`` weighted by ``w = 1/(own + variance)``, and ``w``."""
    w = 1.0 / (own + variance)
    return np.sum(w * values) / np.sum(w), w


def _replicate_chi2(groups: Sequence[tuple[Array, Array]], variance: float) -> float:
    """Sum over pressures of the weighted squared deviations of the packings from their
    weighted mean, each packing with its own variance plus ``variance``."""
    total = 0.0
    for value, own in groups:
        mean, w = _weighted_mean(value, own, variance)
        total += float(np.sum(w * (value - mean) ** 2))
    return total


def packing_scatter(groups: Sequence[tuple[Array, Array]]) -> PackingScatter:
    """Between-packing variance of replicate measurements (the Paule-Mandel estimate).

    Parameters
    ----------
    groups : sequence of (values, variances)
        Per pressure, the packings' ``phi_qs``, shape (n,), and their own variances,
        shape (n,).  Pressures with one packing carry no information and may be included.

    Returns
    -------
    PackingScatter
        ``variance`` is the ``tau^2 >= 0`` at which the replicates' chi-square equals its
        degrees of freedom (0 when it is already below them with ``tau = 0``, or when no
        pressure has two packings).  One ``tau`` for all pressures: the packings of one
        cell size scatter alike, and two or three seeds per pressure could not measure it
        pressure by pressure.

    Notes
    -----
    ``tau^2`` is estimated from ``dof`` degrees of freedom and then used as if known, so a
    chi-square test of a closure fitted with these errors is approximate: with few
    replicates it rejects a correct closure more often than its nominal level (a Monte
    Carlo of 8 pressures, 3 of them with two packings, gave 10 % instead of 1 % when
    ``tau`` equals the packings' own errors).  Without any real scatter the estimate is
    still positive about 40 % of the time (the estimator's known bias).  Report
    ``dof`` with it; several seeds at every pressure make both effects small.
    """
    from scipy.optimize import brentq
    from scipy.stats import chi2 as chi2_distribution

    groups = [(np.asarray(v, float), np.asarray(e, float)) for v, e in groups if len(v) > 1]
    for values, variances in groups:
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(variances) & (variances > 0))):
            raise ParameterError(
                "packing scatter needs finite values and positive finite variances, got "
                f"{values.tolist()} with variances {variances.tolist()}"
            )
    dof = sum(v.size - 1 for v, _ in groups)
    if dof == 0:
        return PackingScatter(0.0, 0.0, 0, math.nan)
    chi2 = _replicate_chi2(groups, 0.0)
    probability = float(chi2_distribution.sf(chi2, dof))
    if chi2 <= dof:
        return PackingScatter(0.0, chi2, dof, probability)
    # The chi-square falls monotonically with tau^2, and below dof once tau^2 exceeds the
    # unweighted sum of squared deviations over dof (weights are then below 1/tau^2).
    spread = sum(float(np.sum((v - v.mean()) ** 2)) for v, _ in groups)
    upper = 2.0 * spread / dof
    variance = brentq(
        lambda t: _replicate_chi2(groups, t) - dof, 0.0, upper, xtol=1e-16, rtol=1e-12
    )
    return PackingScatter(float(variance), chi2, dof, probability)


def quasi_static_packings(cases: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``phi_qs`` of each packing (a ``seed``) at each pressure: ``phi`` extrapolated
    linearly in ``I`` to ``I = 0`` over the packing's cases.

    Parameters
    ----------
    cases : sequence of mappings
        With keys ``pressure``, ``inertia_number_measured``, ``phi``, ``phi_err``, and
        optionally ``seed`` (cases without one are one packing per pressure).

    Returns
    -------
    list of dict
        Per pressure (ascending) and seed: ``pressure`` (the mean measured ``P_yy``),
        ``seed`` (when the cases have one), ``phi``, ``phi_err``, ``slope``
        (``d phi / d I``), ``slope_err``, ``chi2``, ``dof``; ``target`` is the imposed
        pressure.
    """
    packings: dict[tuple[float, Any], list[Mapping[str, Any]]] = {}
    for case in cases:
        packings.setdefault((float(case["pressure"]), case.get("seed")), []).append(case)
    order = sorted(packings, key=lambda k: (k[0], k[1] is not None, k[1] or 0))
    out = []
    for p, seed in order:
        packing = dict(_extrapolate(packings[p, seed], p, seed), target=p)
        if seed is not None:
            packing["seed"] = seed
        out.append(packing)
    return out


def combine_packings(
    packings: Sequence[Mapping[str, Any]],
) -> tuple[list[dict[str, float]], PackingScatter]:
    """``phi_qs(p)`` from the packings of each pressure, as independent samples.

    Each packing's variance is its own (from its block errors) plus the between-packing
    variance of :func:`packing_scatter`; a pressure gets the weighted mean of its packings
    and the standard error of that mean.  A pressure measured with one packing keeps its
    value, with the between-packing variance added to its error: another packing would
    scatter as much there too.

    Returns
    -------
    points : list of dict
        Per pressure (ascending): ``pressure`` (the mean of its packings' measured
        ``P_yy``), ``phi``, ``phi_err``, ``packings`` (how many), and, for one packing,
        its ``slope``, ``slope_err``, ``chi2``, ``dof``.
    scatter : PackingScatter
    """
    by_target: dict[float, list[Mapping[str, Any]]] = {}
    for packing in packings:
        by_target.setdefault(float(packing["target"]), []).append(packing)
    groups = [
        (np.array([q["phi"] for q in g]), np.array([q["phi_err"] ** 2 for q in g]))
        for g in by_target.values()
    ]
    scatter = packing_scatter(groups)
    points = []
    for target in sorted(by_target):
        group = by_target[target]
        point: dict[str, float] = {k: v for k, v in group[0].items() if k not in ("target", "seed")}
        if len(group) == 1:
            if scatter.variance > 0:
                point["phi_err"] = math.sqrt(point["phi_err"] ** 2 + scatter.variance)
        else:
            own = np.array([q["phi_err"] ** 2 for q in group])
            mean, w = _weighted_mean(np.array([q["phi"] for q in group]), own, scatter.variance)
            point = {
                "pressure": float(np.mean([q["pressure"] for q in group])),
                "phi": float(mean),
                "phi_err": float(1.0 / math.sqrt(np.sum(w))),
            }
        point["packings"] = len(group)
        points.append(point)
    return points, scatter


def quasi_static_limit(cases: Sequence[Mapping[str, Any]]) -> list[dict[str, float]]:
    """``phi_qs(p)``: at each pressure, ``phi`` extrapolated linearly in ``I`` to ``I = 0``
    for each packing, the packings combined by :func:`combine_packings`.

    Parameters
    ----------
    cases : sequence of mappings
        With keys ``pressure``, ``inertia_number_measured``, ``phi``, ``phi_err``, and
        optionally ``seed`` (the packing; cases without one are one packing per pressure).

    Returns
    -------
    list of dict
        Per pressure (ascending): ``pressure`` (the mean measured ``P_yy``), ``phi``,
        ``phi_err``, ``packings``; with one packing also ``slope`` (``d phi / d I``),
        ``slope_err``, ``chi2``, ``dof`` of its extrapolation.
    """
    return combine_packings(quasi_static_packings(cases))[0]


@dataclass(frozen=True)
class ClosureFit:
    """A closure fitted to ``phi_qs(p)``."""

    form: str
    values: dict[str, float]
    stderr: dict[str, float]
    correlation: Array
    chi2: float
    dof: int
    probability: float  # P(chi2 >= observed) for dof degrees of freedom
    rms: float  # of the phi residuals
    fixed: dict[str, float] = field(default_factory=dict)
    at_bound: tuple[str, ...] = ()  # parameters that ended on a bound of the fit

    @property
    def acceptable(self) -> bool:
        """Chi-square probability above :data:`ACCEPTABLE_PROBABILITY`, no parameter at a
        bound (a form pushed to the edge of its domain does not describe the data)."""
        return self.dof > 0 and self.probability > ACCEPTABLE_PROBABILITY and not self.at_bound

    def closure(self) -> CriticalStateClosure:
        return CLOSURE_FORMS[self.form](**self.values)


#: The sharpest knee a threshold fit tries: far beyond what pressures a factor 2 apart resolve.
SHARPEST_KNEE = 1e4
#: The densest packing of equal particles, rounded up: spheres (fcc, pi/sqrt(18) = 0.74048)
#: and discs (hexagonal, pi/sqrt(12) = 0.90690).  (3.5)'s ``phi_max`` is fitted below it;
#: the power law's and the threshold form's domains end there (their default ``phi_max``
#: for spheres).
CLOSE_PACKING = {3: 0.7405, 2: 0.9069}


def quasi_static_volume_fraction(closure: CriticalStateClosure, p: Array) -> Array:
    """``phi_qs(p) = Pi^-1(p)`` as a fit compares it with data: the closure's formula
    without its domain checks where it has one (below a sharp knee ``phi`` rounds to
    ``phi_c``, which is the model's value there, though no solver can use it)."""
    inverse = getattr(closure, "unchecked_volume_fraction", closure.volume_fraction)
    return inverse(p)


def _covariance(J: Array) -> Array:
    """``(J^T J)^-1`` of a least-squares fit (:func:`dilatancy.least_squares.covariance`):
    a parameter the data do not determine gets an infinite variance, not the zero a
    pseudo-inverse would give it.  The columns are not normalised: the fits' parameters are
    scaled alike, within a few decades (logarithms of the pressure scales, volume fractions,
    exponents), so a shift of ``phi_c`` by ``slope`` times one of ``ln p_knee`` on a
    logarithmic line, for example, is undetermined whatever the units."""
    return covariance(J, normalise=False)


def fit_closure(
    points: Sequence[Mapping[str, float]],
    form: str = "nott-jackson-1992",
    fixed: Mapping[str, float] | None = None,
    dimension: int = 3,
) -> ClosureFit:
    """Fit a closure to quasi-static points ``{pressure, phi, phi_err}``.

    The residuals are ``(Pi^-1(p) - phi) / phi_err``.  (3.5) is fitted in ``ln alpha``,
    ``phi_min`` and ``phi_max`` (``phi_min`` below every ``phi``, ``phi_max`` above, up to
    the close packing of :data:`CLOSE_PACKING` for ``dimension``: 3 spheres, 2 discs
    with ``phi`` the area fraction); the power law in ``ln alpha``, ``phi_c`` (below every
    ``phi``) and ``beta``, its domain ending at that close packing; the threshold form in
    ``phi_c`` (below the largest ``phi``: ``phi_qs -> phi_c`` as ``p -> 0``, so noise may
    put a point of the flat part below it), ``ln p_knee``, ``slope`` and ``k``.
    ``fixed`` holds parameters not fitted (e.g. ``{"phi_min": 0.5}``).  Standard errors
    from the data errors, not rescaled by the reduced chi-square.

    Raises
    ------
    ParameterError
        For an unknown form, or fewer points than free parameters.
    """
    from scipy.optimize import least_squares
    from scipy.stats import chi2 as chi2_distribution

    if form not in CLOSURE_FORMS:
        known = ", ".join(CLOSURE_FORMS)
        raise ParameterError(f"closure form must be one of {known}, got {form!r}")
    fixed = dict(fixed or {})
    fitted = CLOSURE_FORMS[form].FITTED
    names = [n for n in fitted if n not in fixed]
    for n in fixed:
        if n not in fitted:
            raise ParameterError(f"{form} has no parameter {n!r} to fix")
    p = np.array([q["pressure"] for q in points], dtype=float)
    phi = np.array([q["phi"] for q in points], dtype=float)
    err = np.array([q["phi_err"] for q in points], dtype=float)
    if p.size < len(names):
        raise ParameterError(f"{p.size} points cannot fit {len(names)} closure parameters")
    lo_phi, hi_phi = float(phi.min()), float(phi.max())
    if dimension not in CLOSE_PACKING:
        raise ParameterError(f"dimension must be 2 or 3, got {dimension!r}")
    densest = CLOSE_PACKING[dimension]
    if not hi_phi < densest:
        raise ParameterError(f"phi {hi_phi:g} is above the close packing {densest:.4f}")
    scale = CLOSURE_FORMS[form].STRESS  # the pressure scale, fitted in its logarithm
    logarithmic = {scale}
    mid = int(np.argmin(np.abs(np.log(p) - np.log(p).mean())))
    scale_start = None  # from the point of middle pressure, below, unless set here
    starts: list[dict[str, float]] = [{}]  # several starts where the chi-square has minima
    resolution_bounded: set[str] = set()  # upper bounds that are limits of resolution
    if form == "nott-jackson-1992":
        start = {"phi_min": min(0.5, lo_phi - 0.05), "phi_max": min(hi_phi + 0.01, densest)}
        bounds = {
            "alpha": (-60.0, 20.0),
            "phi_min": (0.2, lo_phi - 1e-4),
            "phi_max": (hi_phi + 1e-5, densest),
        }
    elif form == "power-law":
        start = {"phi_c": lo_phi - 0.01, "beta": 1.5}
        bounds = {"alpha": (-20.0, 60.0), "phi_c": (0.3, lo_phi - 1e-5), "beta": (0.05, 20.0)}
        fixed.setdefault("phi_max", densest)  # the end of its domain, not fitted
    else:  # threshold: phi_qs = phi_c exactly as p -> 0, so phi_c may lie above noisy points
        start = {"phi_c": lo_phi - 1e-4, "slope": 0.02, "k": 2.0}
        bounds = {
            "phi_c": (0.3, hi_phi - 1e-5),
            "p_knee": (-20.0, 20.0),
            "slope": (1e-5, 1.0),
            "k": (math.log(0.1), math.log(SHARPEST_KNEE)),
        }
        fixed.setdefault("phi_max", densest)
        logarithmic.add("k")
        scale_start = float(p[mid])  # the knee starts at the middle pressure
        # The chi-square has a local minimum for each sharpness of the knee the points
        # allow; a knee at the sharpest tried is sharper than the pressures resolve (its
        # error is then infinite), not a form pushed to the edge of its domain.
        if "k" not in fixed:
            starts = [{"k": k} for k in (1.0, 3.0, 10.0, 30.0)]
        resolution_bounded = {"k"}
    start.update({k: v for k, v in fixed.items() if k != scale})
    if scale_start is None:
        scale_start = p[mid] / CLOSURE_FORMS[form](alpha=1.0, **start).pressure(phi[mid])
    start[scale] = float(fixed.get(scale, scale_start))

    def unpack(x: Array) -> dict[str, float]:
        values = dict(fixed)
        for n, v in zip(names, x, strict=True):
            values[n] = float(math.exp(v)) if n in logarithmic else float(v)
        return values

    def residual(x: Array) -> Array:
        try:
            model = quasi_static_volume_fraction(CLOSURE_FORMS[form](**unpack(x)), p)
        except ParameterError:
            return np.full(p.size, 1e6)
        return (model - phi) / err

    lo = np.array([bounds[n][0] for n in names])
    hi = np.array([bounds[n][1] for n in names])
    result = None
    for override in starts:  # keep the best
        trial = {**start, **override}
        x0 = np.array([math.log(trial[n]) if n in logarithmic else trial[n] for n in names])
        x0 = np.clip(x0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
        candidate = least_squares(
            residual, x0, bounds=(lo, hi), x_scale="jac", xtol=1e-14, ftol=1e-14
        )
        if result is None or candidate.cost < result.cost:
            result = candidate
    values = unpack(result.x)
    cov = _covariance(result.jac)
    sd = np.sqrt(np.diag(cov))
    stderr = {}
    for n, s in zip(names, sd, strict=True):
        # d alpha = alpha d ln alpha
        stderr[n] = float(values[n] * s) if n in logarithmic else float(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(sd, sd)
    chi2 = float(np.sum(result.fun**2))
    dof = int(p.size - len(names))
    probability = float(chi2_distribution.sf(chi2, dof)) if dof > 0 else float("nan")
    rms = float(np.sqrt(np.mean((result.fun * err) ** 2)))
    span = hi - lo
    at_bound = tuple(
        n
        for n, x, a, b, w in zip(names, result.x, lo, hi, span, strict=True)
        if x - a <= 1e-6 * w or (b - x <= 1e-6 * w and n not in resolution_bounded)
    )
    return ClosureFit(
        form, values, stderr, correlation, chi2, dof, probability, rms, dict(fixed), at_bound
    )


def fit_friction_law(cases: Sequence[Mapping[str, Any]]) -> LinearFit:
    """``mu = mu_s + b_mu I`` over all cases (weighted by ``mu_err``).

    Returns a :class:`LinearFit` whose ``intercept`` is ``mu_s`` and ``slope`` is ``b_mu``.
    """
    return _linear_fit(
        np.array([c["inertia_number_measured"] for c in cases]),
        np.array([c["mu"] for c in cases]),
        np.array([c["mu_err"] for c in cases]),
    )
