"""``dilatancy compare``: several models fitted to one profile, side by side.

Every model is fitted to the same data with the same weights (u and, where the profile has
it, phi, each over its standard errors; bin averages with ``bin_width``) and sees the same
walls: the slip law (3.2a) at each wall is fitted for the rate-dependent models too (this
package's extension of them, docs/models.md).  ``k`` counts every number a model takes
from the data: the uniform phi of a model without dilatancy is a fitted parameter
(``uniform_phi``, the same rule for constant phi and the rate-dependent models).  The
mass (mean phi), gap and normal stress are the experiment's inputs for every model.

Scores: ``chi2`` (u and phi), ``chi2_u`` and ``chi2_phi`` separately, ``AIC = chi2 + 2 k``
and ``BIC = chi2 + k ln n`` (``k`` free parameters, ``n`` residuals), ``aic_u`` and
``aic_phi`` of each part, and whether the fit is **acceptable**: its chi-square probability
for ``n - k`` degrees of freedom at least 1 %.  A profile without errors gives the sum of
squares ``S`` instead of chi2 (``AIC = n ln(S/n) + 2 k``) and no verdict of acceptability.
Rows are ranked by AIC among the acceptable fits; when no fit is acceptable the verdict
says that no model describes the data within their errors and the rows are ranked by the
rms velocity residual, never by the AIC of failed fits.  A model whose fit fails is a row
with its reason (and "failed" in the figure's legend).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.conventions import provenance
from dilatancy.errors import DilatancyError, MissingParameterError, ParameterError
from dilatancy.fitting import (
    FitResult,
    bin_average_points,
    fit_profile,
    fit_rate_profile,
    weighted_mean_phi,
)
from dilatancy.io import atomic_write, write_json
from dilatancy.models import MODELS, RATE_MODEL_OPTIONS, model_spec, rate_models_of
from dilatancy.options import closure_from_options, flow_options

__all__ = [
    "COMPARISON_FILES",
    "ModelFit",
    "compare_models",
    "comparison_files",
    "comparison_markdown",
    "comparison_table",
    "default_free",
    "write_comparison",
]

Array = NDArray[np.float64]


def default_free(model: str, flow: str, gravity: bool, with_phi: bool = True) -> list[str]:
    """The parameters a model fits by default (from the flow's
    :class:`~dilatancy.flows.registry.Fitting`).

    Dsouza-Nott: the wall parameters (and the member of the family where the solution is
    one; ``ell`` stays 10).  Constant phi: the same without the wall phi's, plus its
    uniform phi when the profile has phi (``mean_phi``, or under gravity in plane shear
    ``wall_phi``, the uniform value).  Rate-dependent models: the slip at the walls, the
    material parameters that shape the profile (none where the stress is uniform, as in
    plane shear without gravity: they all shear the layer homogeneously) and the uniform
    phi.
    """
    fitting = flow_options(flow).fit_defaults(gravity)
    if model in ("dsouza-nott", "constant-phi"):
        names = ["slip", "friction_ratio"]
        if model == "dsouza-nott":
            names += list(fitting.wall_phi)
        elif with_phi:
            names += [fitting.uniform_phi]
        if fitting.family:
            names += ["mid_velocity"]
        return names
    names = ["slip"]
    if not fitting.uniform_stress:
        names += {
            "ngf": ["static_friction", "cooperativity"],
            # On one profile mu_s of the gradient expansion is all but degenerate (fits
            # wander towards mu_s -> mu_2, a flat law, at the same chi2): its length is
            # fitted.
            "bouzid": ["nonlocality"],
            "local": ["static_friction"],
        }[model_spec(model).name]
    return [*names, "uniform_phi"] if with_phi else names


@dataclass
class ModelFit:
    """One model's fit in a comparison (``fit`` None and ``error`` set if it failed)."""

    model: str
    free: list[str]
    fit: FitResult | None = None
    error: str | None = None
    uniform_phi: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.fit is not None

    def scores(self, residuals: int) -> dict[str, Any]:
        """chi2 (or the sum of squares of an unweighted profile), reduced chi2, AIC, BIC,
        the chi-square probability, whether the fit is acceptable, the number of free
        parameters and of residuals (module docstring)."""
        if self.fit is None:
            return {}
        k, chi2 = len(self.free), self.fit.chi2
        aic, bic = information_criteria(chi2, k, residuals, self.fit.weighted)
        return {
            "chi2": chi2,
            "reduced_chi2": chi2 / self.fit.dof if self.fit.dof > 0 else None,
            "aic": aic,
            "bic": bic,
            "probability": self.fit.probability,
            "acceptable": self.fit.acceptable,
            "weighted": self.fit.weighted,
            "free_parameters": k,
            "residuals": residuals,
        }


def information_criteria(chi2: float, k: int, n: int, weighted: bool) -> tuple[float, float]:
    """``(AIC, BIC)`` of a fit with ``k`` free parameters to ``n`` residuals: from chi2
    with known errors, or from the sum of squares ``S`` with errors of unknown size."""
    if weighted:
        return chi2 + 2 * k, chi2 + k * math.log(n)
    base = n * math.log(max(chi2, 1e-300) / n)
    return base + 2 * k, base + k * math.log(n)


def _profile_mean_phi(data: Mapping[str, Array], flow: str) -> float | None:
    """The mean of the profile's phi over its points (weighted by ``r`` in annular shear)."""
    if "phi" not in data:
        return None
    phi = np.asarray(data["phi"], dtype=float)
    spec = flow_options(flow)
    if spec.curved:
        r = np.asarray(data[spec.coordinate], dtype=float)
        return float(np.sum(phi * r) / np.sum(r))
    return float(np.mean(phi))


def _options_for(
    model: str,
    options: Mapping[str, Any],
    flow: str,
    mean_phi: float | None,
    uniform_phi: float | None,
) -> dict[str, Any]:
    """The options a model takes out of the comparison's options."""
    spec = model_spec(model)
    gravity = bool(options.get("gravity", False))
    if spec.rate_dependent:
        rate = rate_models_of(flow)
        allowed = {*rate.geometry, *rate.walls, *RATE_MODEL_OPTIONS}
        out = {k: v for k, v in options.items() if k in allowed}
        out["model"] = model
        if "phi" not in out and uniform_phi is not None:
            out["phi"] = uniform_phi  # the start of a fitted uniform phi
        return out
    spec = flow_options(flow)
    fitting = spec.fit_defaults(gravity)
    out = {k: v for k, v in options.items() if k in spec.options}
    alternatives = fitting.mean_phi_alternatives
    closes = alternatives is not None and not any(name in out for name in alternatives)
    if closes and "mean_phi" not in out and mean_phi is not None:
        out["mean_phi"] = mean_phi
    if model == "constant-phi":
        out["constant_phi"] = True
        for name in fitting.wall_phi:
            out.pop(name, None)
        if uniform_phi is not None:
            # The uniform phi (fitted by default) starts at the data's weighted mean,
            # inside the closure's domain.
            closure = closure_from_options(out)
            margin = 1e-3 * (closure.phi_max - closure.phi_min)
            value = min(max(uniform_phi, closure.phi_min + margin), closure.phi_max - margin)
            if fitting.uniform_phi == "mean_phi":
                # The uniform phi closes the problem in place of a load or a friction.
                for name in alternatives or ():
                    out.pop(name, None)
            out[fitting.uniform_phi] = value
    return out


def compare_models(
    data: Mapping[str, Array],
    options: Mapping[str, Any],
    models: Sequence[str],
    flow: str = "plane-shear",
    free: Mapping[str, Sequence[str]] | None = None,
    bin_width: float | None = None,
) -> list[ModelFit]:
    """Fit each of ``models`` to ``data``; ``free`` overrides a model's default free set.

    ``options``: the flow's geometry, the measured wall phi (Dsouza-Nott) and the wall
    speed (rate-dependent models), and any starting values; the profile's mean phi is
    used where the mean is needed and not given.
    """
    free = dict(free or {})
    for option, names in (("models", models), ("free", list(free))):
        for name in names:
            if name not in MODELS:
                raise ParameterError(
                    f"{option} names an unknown model {name!r}; the models: {', '.join(MODELS)}"
                )
    unknown = set(free) - set(models)
    if unknown:
        raise ParameterError(f"free names a model not compared: {', '.join(sorted(unknown))}")
    for model, names in free.items():
        repeated = sorted({n for n in names if list(names).count(n) > 1})
        if repeated:
            raise ParameterError(f"free {model}: names {', '.join(map(repr, repeated))} twice")
    rate = [name for name in dict.fromkeys(models) if model_spec(name).rate_dependent]
    if rate and "wall_speed" not in options:
        # A missing input, not a failed fit: refused before any model is fitted.
        raise MissingParameterError(
            f"missing required option wall_speed: the rate-dependent models "
            f"{', '.join(rate)} need the wall speed u_w (or leave them out of `models`)"
        )
    gravity = bool(options.get("gravity", False))
    mean_phi = _profile_mean_phi(data, flow)
    uniform = weighted_mean_phi(data)
    with_phi = "phi" in data
    fits = []
    for model in dict.fromkeys(models):
        names = list(free.get(model, default_free(model, flow, gravity, with_phi)))
        entry = ModelFit(model, names)
        try:
            model_options = _options_for(model, options, flow, mean_phi, uniform)
            if model_spec(model).rate_dependent:
                entry.fit = fit_rate_profile(data, model_options, names, bin_width, flow)
                entry.uniform_phi = entry.fit.values.get("uniform_phi", model_options.get("phi"))
            else:
                entry.fit = fit_profile(data, model_options, names, bin_width, flow)
                if model == "constant-phi":
                    key = flow_options(flow).fit_defaults(gravity).uniform_phi
                    entry.uniform_phi = entry.fit.values.get(key, model_options.get(key))
        except DilatancyError as exc:
            entry.error = str(exc)
        fits.append(entry)
    return fits


def _span(solution: Any) -> tuple[float, float]:
    """The layer a fitted solution covers: walls to walls."""
    if hasattr(solution, "loading"):  # a rate-dependent model
        return solution.loading.domain
    return solution.case.span


def _predictions(entry: ModelFit, x: Array, flow: str, bin_width: float | None) -> dict:
    """The fitted model's u and phi at the data points (bin-averaged like the fit)."""
    assert entry.fit is not None
    solution = entry.fit.solution
    a, b = _span(solution)

    def at(points: Array) -> dict[str, Array]:
        fields = solution.fields(points)
        phi = fields.get("phi")
        if phi is None:
            phi = np.full(points.shape, entry.uniform_phi if entry.uniform_phi else np.nan)
        return {"u": fields["u"], "phi": phi}

    if bin_width is None:
        return at(x)
    points, weights = bin_average_points(
        x, bin_width, b - a, start=a, curved=flow_options(flow).curved
    )
    raw = at(points.ravel())
    return {k: (v.reshape(points.shape) * weights).sum(axis=1) for k, v in raw.items()}


def comparison_table(
    fits: Sequence[ModelFit], data: Mapping[str, Array], flow: str, bin_width: float | None
) -> list[dict[str, Any]]:
    """One record per model: parameters, scores (module docstring), rms residuals, ranked
    by AIC among the acceptable fits (all fits, for a profile without errors), then by rms
    u (failed fits last)."""
    coordinate = flow_options(flow).coordinate
    x = np.asarray(data[coordinate], dtype=float)
    residuals = x.size * (2 if "phi" in data else 1)
    rows = []
    for entry in fits:
        row: dict[str, Any] = {"model": entry.model, "citation": MODELS[entry.model].citation}
        if entry.fit is None:
            rows.append({**row, "status": "failed", "reason": entry.error, "free": entry.free})
            continue
        fit = entry.fit
        predicted = _predictions(entry, x, flow, bin_width)
        k = len(entry.free)
        rms_u = float(np.sqrt(np.mean((predicted["u"] - data["u"]) ** 2)))
        u_err = np.asarray(data.get("u_err", np.ones_like(data["u"])), dtype=float)
        u_residual = (predicted["u"] - data["u"]) / u_err
        chi2_u = float(u_residual @ u_residual)
        aic_u, _ = information_criteria(chi2_u, k, x.size, fit.weighted)
        rms_phi = chi2_phi = aic_phi = None
        if "phi" in data:
            phi_err = np.asarray(data.get("phi_err", np.ones_like(data["phi"])), dtype=float)
            phi_residual = (predicted["phi"] - data["phi"]) / phi_err
            rms_phi = float(np.sqrt(np.mean((predicted["phi"] - data["phi"]) ** 2)))
            chi2_phi = float(phi_residual @ phi_residual)
            aic_phi, _ = information_criteria(chi2_phi, k, x.size, fit.weighted)
        row.update(
            {
                "status": "ok",
                "free": entry.free,
                "parameters": {
                    k: {"value": fit.values[k], "stderr": fit.stderr[k]} for k in fit.values
                },
                "derived": fit.derived,
                **entry.scores(residuals),
                "chi2_u": chi2_u,
                "chi2_phi": chi2_phi,
                "aic_u": aic_u,
                "aic_phi": aic_phi,
                "rms_u": rms_u,
                "rms_phi": rms_phi,
                "phi": "profile" if entry.uniform_phi is None else "uniform",
                "at_bound": list(fit.at_bound),
                "any_at_bound": bool(fit.at_bound),
                "undetermined": list(fit.undetermined),
                "unreliable_errors": fit.unreliable_errors,
                "fixed": fit.fixed,
            }
        )
        rows.append(row)

    def rank(row: Mapping[str, Any]) -> tuple:
        # Ten significant digits: models that coincide (homogeneous shear) keep the order
        # they were given in, not one set by roundoff (the sort is stable).
        if row["status"] != "ok":
            return (2, 0.0)
        if row["acceptable"] is not False:  # acceptable, or no errors to judge by
            return (0, float(f"{row['aic']:.10g}"))
        return (1, float(f"{row['rms_u']:.10g}"))

    return sorted(rows, key=rank)


def verdict(rows: Sequence[Mapping[str, Any]]) -> str:
    """The one-sentence verdict of a comparison (module docstring)."""
    ok = [row for row in rows if row["status"] == "ok"]
    failed = [row["model"] for row in rows if row["status"] != "ok"]
    tail = f" Failed to fit: {', '.join(failed)}." if failed else ""
    if not ok:
        return "No model could be fitted." + tail
    if ok[0]["acceptable"] is None:
        return (
            "The profile has no errors, so no fit can be judged acceptable; ranked by AIC of "
            f"the sum of squares: {', '.join(row['model'] for row in ok)}." + tail
        )
    acceptable = [row["model"] for row in ok if row["acceptable"]]
    if not acceptable:
        return (
            "No model describes these data within their errors (every chi-square "
            "probability below 1 %); ranked by rms u instead, with that caveat: "
            + ", ".join(f"{row['model']} ({row['rms_u']:.3g})" for row in ok)
            + "."
            + tail
        )
    return (
        f"Acceptable (chi-square probability >= 1 %): {', '.join(acceptable)}; best AIC "
        f"among them: {acceptable[0]}." + tail
    )


def _parameter_text(row: Mapping[str, Any]) -> str:
    items = [f"{k} = {v['value']:.4g} +- {v['stderr']:.2g}" for k, v in row["parameters"].items()]
    items += [f"{k} = {v['value']:.4g} +- {v['stderr']:.2g}" for k, v in row["derived"].items()]
    return ", ".join(items)


def comparison_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The comparison table in Markdown, its verdict line first."""
    lines = [
        f"Verdict: {verdict(rows)}",
        "",
        "| model | k | chi2/dof | P | acceptable | chi2_u | chi2_phi | AIC | AIC of u "
        "| AIC of phi | rms u | rms phi | parameters | at bound | undetermined |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
        "| --- |",
    ]

    def number(value: float | None, digits: str = ".4g") -> str:
        return "" if value is None else format(value, digits)

    for row in rows:
        if row["status"] != "ok":
            cells = ["fit failed: " + str(row["reason"])] + [""] * 13
            lines.append(f"| {row['model']} | " + " | ".join(cells) + " |")
            continue
        rms_phi = number(row["rms_phi"], ".3g")
        if row["phi"] == "uniform" and rms_phi:
            rms_phi += " (uniform)"
        note = " (errors not computed: see unreliable_errors)"
        note = note if row["unreliable_errors"] else ""
        acceptable = {True: "yes", False: "no", None: "-"}[row["acceptable"]]
        lines.append(
            f"| {row['model']} | {row['free_parameters']} | {number(row['reduced_chi2'], '.3g')} "
            f"| {number(row['probability'], '.2g')} | {acceptable} | {number(row['chi2_u'])} "
            f"| {number(row['chi2_phi'])} | {number(row['aic'])} | {number(row['aic_u'])} "
            f"| {number(row['aic_phi'])} | {row['rms_u']:.3g} | {rms_phi} "
            f"| {_parameter_text(row)} | {', '.join(row['at_bound']) or '-'}{note} "
            f"| {', '.join(row['undetermined']) or '-'} |"
        )
    return "\n".join(lines) + "\n"


CSV_COLUMNS = (
    "model",
    "status",
    "free_parameters",
    "chi2",
    "reduced_chi2",
    "probability",
    "acceptable",
    "aic",
    "bic",
    "chi2_u",
    "chi2_phi",
    "aic_u",
    "aic_phi",
    "rms_u",
    "rms_phi",
    "any_at_bound",
    "undetermined",
    "parameters",
    "derived",
    "reason",
)


def _csv(rows: Sequence[Mapping[str, Any]]) -> str:
    def cell(row: Mapping[str, Any], key: str) -> str:
        value = row.get(key)
        if key in ("parameters", "derived") and value:
            value = ";".join(f"{k}={v['value']!r}+-{v['stderr']!r}" for k, v in value.items())
        if key == "undetermined":
            value = ";".join(value or [])
        if value is None:
            return ""
        text = repr(value) if isinstance(value, float) else str(value)
        return '"' + text.replace('"', "'") + '"' if ("," in text or '"' in text) else text

    lines = [",".join(CSV_COLUMNS)]
    lines += [",".join(cell(row, k) for k in CSV_COLUMNS) for row in rows]
    return "\n".join(lines) + "\n"


#: The files :func:`write_comparison` writes (with its figure in the default format).
COMPARISON_FILES = ("comparison.json", "comparison.csv", "comparison.md", "comparison.png")


def comparison_files(figure_format: str = "png") -> tuple[str, ...]:
    """The files :func:`write_comparison` writes with its figure in ``figure_format``
    (``png``, ``pdf`` or ``svg``).

    Raises
    ------
    ParameterError
        For another format.
    """
    from dilatancy.plotting import figure_suffix

    return (*COMPARISON_FILES[:-1], f"comparison{figure_suffix(figure_format)}")


def write_comparison(
    fits: Sequence[ModelFit],
    data: Mapping[str, Array],
    flow: str,
    directory: str | Path,
    bin_width: float | None = None,
    plot: bool = True,
    dimension: int | None = None,
    figure_format: str = "png",
) -> list[dict[str, Any]]:
    """Write ``comparison.csv``, ``.json``, ``.md`` and (with matplotlib) ``.png``, or
    ``.pdf`` or ``.svg`` as ``figure_format`` says (``dimension`` 2: the data are of
    discs, their ``phi`` an area fraction)."""
    figure_name = comparison_files(figure_format)[-1]  # an unknown format: nothing written
    if not any(entry.ok for entry in fits):
        reasons = "; ".join(f"{entry.model}: {entry.error}" for entry in fits)
        raise ParameterError(f"no model could be fitted ({reasons})")
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    rows = comparison_table(fits, data, flow, bin_width)
    inputs = {
        "flow": flow,
        "bin_width": bin_width,
        "models": [entry.model for entry in fits],
        "free": {entry.model: list(entry.free) for entry in fits},
    }
    report = {"provenance": provenance("compare_models", inputs)}
    report |= {"flow": flow, "bin_width": bin_width, "verdict": verdict(rows), "models": rows}
    write_json(report, out / "comparison.json")
    for name, text in (
        ("comparison.csv", _csv(rows)),
        ("comparison.md", comparison_markdown(rows)),
    ):
        atomic_write(out / name, lambda tmp, text=text: tmp.write_text(text, encoding="utf-8"))
    if plot:
        from dilatancy.plotting import plot_comparison, save_figure

        coordinate = flow_options(flow).coordinate
        curves: dict[str, Any] = {}
        for entry in fits:
            if entry.fit is None:
                curves[entry.model] = None
                continue
            solution = entry.fit.solution
            x = np.linspace(*_span(solution), 201)
            fields = dict(solution.fields(x))
            if "phi" not in fields:
                fields["phi"] = np.full(x.shape, entry.uniform_phi or np.nan)
            fields[coordinate] = x
            curves[entry.model] = fields
        figure = plot_comparison(
            data,
            curves,
            "model comparison",
            coordinate=coordinate,
            data_label="data",
            dimension=dimension,
        )
        save_figure(figure, out / figure_name)
    return rows
