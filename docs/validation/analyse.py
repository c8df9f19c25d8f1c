"""Fit the model to DEM plane- and annular-shear profiles with the calibrated closure:
docs/validation.md.

Usage (from the repository root, after ``make demo`` or ``make test`` made .venv)::

    .venv/bin/python docs/validation/analyse.py CALIBRATION_DIR RUN_DIR [RUN_DIR ...] \
        --data docs/data

(the calibration of the runs' particles: ``docs/data/calibration`` for the spheres of
plane shear, ``docs/data/calibration_2d`` for the discs of the 2-D annulus).

Copies the small outputs of the runs (``calibration.csv``, ``closure.toml``,
``calibration.png``; per run ``profile.csv``, ``summary.json``) into ``--data``, fits each
profile with several models and writes ``--data/<run>/fits.json`` and the markdown tables
of docs/validation.md to standard output.  Re-running it on the committed ``docs/data``
(``--data docs/data`` with the directories inside it) refits the committed numbers.

Models fitted to each profile (``--bin-width 2``: the model averaged over each DEM bin):

* ``paper``: the closure (3.5) with the paper's alpha and the inferred 0.50 / 0.63,
  ``ell = 10``;
* ``calibrated``: the calibrated closure, ``ell = 10``;
* ``calibrated, ell free``;
* ``constant-phi``: phi uniform (the incompressible model, fitted to u only),
  ``ell = 10`` and ``ell`` free.

Annular runs (``dem annular-shear``): the calibrated closure with ``ell = 10`` and free, and
constant phi with ``ell = 10`` and free (the paper's (3.5) parameters are for spheres, not
discs); free ``slip``, ``friction-ratio``, ``wall-phi`` and ``outer-phi``, the member with
all the shear at the inner wall (the DEM's outer wall barely slips), the measured area mean
of phi and outer radius; rings are compared as area averages (weighted by ``r``).

Free without gravity: ``slip``, ``friction-ratio``, ``wall-phi``, ``base-phi`` and
``mid-velocity`` (the member of the family); with gravity ``slip``, ``friction-ratio``,
``wall-phi``.  ``mean-phi`` (no gravity) and ``normal-stress`` (gravity) are the measured
ones.  Stresses are never fitted, so the model's pressure and its ``mu_w/mu`` are
predictions to compare with the DEM's wall stresses and the calibrated ``mu_s``.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from dilatancy.closure_file import read_closure_file, write_closure_file
from dilatancy.compare import compare_models, comparison_markdown, write_comparison
from dilatancy.dem.annular import DemAnnularShear
from dilatancy.dem.config import DemPlaneShear
from dilatancy.dem.model_fit import fit_options, pooled_summary, read_run
from dilatancy.errors import DilatancyError
from dilatancy.fitting import bin_average_points, fit_profile, read_profile
from dilatancy.io import write_json
from dilatancy.options import flow_options
from dilatancy.plotting import plot_comparison, save_figure
from dilatancy.rheology.closures import CLOSURE_FORMS

BIN_WIDTH = 2.0


def _scaled_closure(calibration: Path, factor: float, out: Path) -> Path:
    """The calibrated closure with its stresses multiplied by ``factor`` (a run whose
    working pressure is ``factor`` times the calibration's, at the same overlap)."""
    data = tomllib.loads((calibration / "closure.toml").read_text())
    table = dict(data["closure"])
    stress = CLOSURE_FORMS[table["form"]].STRESS
    table[stress] = table[stress] * factor
    table.pop("stderr", None)
    return write_closure_file(
        {"closure": table, "scaled_by": factor},
        out,
        f"closure of {calibration}/closure.toml with stresses x {factor:g}",
    )


def _fit(data, options, free, label, fitted=None, flow="plane-shear", bin_width=BIN_WIDTH):
    """Fit ``free`` to ``fitted`` (default: all of ``data``); score against all of ``data``
    (u and phi, bin-averaged).  Returns the record and the solution (None if it failed)."""
    try:
        fit = fit_profile(fitted or data, options, free, bin_width=bin_width, flow=flow)
    except DilatancyError as exc:
        return {"model": label, "error": str(exc)}, None
    spec = flow_options(flow)
    coordinate, (start, gap) = spec.coordinate, spec.extent(options)
    points, weights = bin_average_points(
        np.asarray(data[coordinate]), bin_width, gap, start=start, curved=spec.curved
    )
    fields = fit.solution.fields(points.ravel())
    binned = {k: (fields[k].reshape(points.shape) * weights).sum(axis=1) for k in ("u", "phi")}
    u_res = (binned["u"] - data["u"]) / data["u_err"]
    phi_res = (binned["phi"] - data["phi"]) / data["phi_err"]
    at_wall = fit.solution.fields(np.array([start, start + gap]))
    return {
        "model": label,
        "free": list(free),
        "fitted_to": "u" if fitted is not None else "u and phi",
        "values": fit.values,
        "stderr": fit.stderr,
        "at_bound": fit.at_bound,
        "undetermined": fit.undetermined,
        "derived": fit.derived,
        "unreliable_errors": fit.unreliable_errors,
        "chi2": fit.chi2,
        "dof": fit.dof,
        "chi2_u": float(u_res @ u_res),
        "chi2_phi": float(phi_res @ phi_res),
        "rms_u": float(np.sqrt(np.mean((binned["u"] - data["u"]) ** 2))),
        "rms_phi": float(np.sqrt(np.mean((binned["phi"] - data["phi"]) ** 2))),
        "points": int(np.asarray(data[coordinate]).size),
        "p_c_moving_wall": float(at_wall["p_c"][0]),
        "p_c_far_wall": float(at_wall["p_c"][1]),
    }, fit.solution


def _dem_friction_fit(data, options, free, ratio, u_only, flow, bin_width):
    """Constant phi with ``ell`` free and ``mu_w/mu`` fixed to the DEM's (its wall
    ``tau/N`` over the calibrated ``mu_s``): with constant phi only the decay length
    ``ell / sqrt(1 - mu_w/mu)`` is determined, so ``ell`` alone needs ``mu_w/mu`` fixed.
    None where the DEM's ratio is not below 1 (no decay length to split)."""
    if not ratio < 1:
        return []
    names = [n for n in free if n != "friction_ratio"] + ["ell"]
    label = f"constant-phi, ell free, DEM mu_w/mu = {ratio:.3f}"
    fixed = {**options, "friction_ratio": ratio}
    return [_fit(data, fixed, names, label, u_only, flow, bin_width)]


def _copy_run(run: Path, data_dir: Path) -> Path:
    """``data_dir/<run>`` with the run's ``profile.csv`` and ``summary.json`` copied in."""
    out = data_dir / run.name
    if out.resolve() != run.resolve():
        out.mkdir(parents=True, exist_ok=True)
        for name in ("profile.csv", "summary.json"):
            shutil.copy2(run / name, out / name)
    return out


def analyse_run(run: Path, calibration: Path, data_dir: Path) -> dict[str, Any]:
    summary = pooled_summary(json.loads((run / "summary.json").read_text()))
    inputs = summary["inputs"]
    out = _copy_run(run, data_dir)
    data = read_profile(out / "profile.csv")
    gravity = bool(inputs["gravity"])
    top, bottom = summary["top_wall"], summary["bottom_wall"]
    gap = float(summary["gap"])
    # (A pooled run has no one seed.)
    working = DemPlaneShear(**{**inputs, "seed": inputs.get("seed") or 1}).pressure
    # The bins cover the whole gap: a layer that is not a whole number of 2 d_p has
    # slightly narrower ones (profiles collected before that have 2 d_p bins).
    width = float(summary.get("bin_width") or BIN_WIDTH)
    closure = _scaled_closure(calibration, working, out / "closure.toml")
    # The fit of the verdict (dilatancy.dem.model_fit): the DEM's wall phi (first and last
    # bin) as starting values, moved inside the calibrated closure's domain.
    options, free = fit_options(read_run(out))
    base = {k: v for k, v in options.items() if k != "closure"}
    paper_start = {**base, "wall_phi": min(max(float(data["phi"][0]), 0.501), 0.629)}
    if not gravity:
        paper_start["base_phi"] = min(max(float(data["phi"][-1]), 0.501), 0.629)
    results = [
        _fit(data, paper_start, free, "paper closure, ell = 10", bin_width=width),
        _fit(
            data,
            {**base, "closure": str(closure)},
            free,
            "calibrated, ell = 10",
            bin_width=width,
        ),
        _fit(
            data,
            {**base, "closure": str(closure)},
            [*free, "ell"],
            "calibrated, ell free",
            bin_width=width,
        ),
    ]
    u_only = {k: v for k, v in data.items() if k in ("y", "u", "u_err")}
    # Constant phi: the closure drops out of the velocity; the calibrated one only sets the
    # domain the measured mean must lie in (the paper's ends at 0.63, below these packings).
    constant = {k: v for k, v in base.items() if k not in ("wall_phi", "base_phi")}
    constant["closure"] = str(closure)
    if gravity:
        constant["wall_phi"] = float(np.mean(data["phi"]))
    const_free = [n for n in free if not n.endswith("phi")]
    for label, extra in (("constant-phi, ell = 10", []), ("constant-phi, ell free", ["ell"])):
        options = {**constant, "constant_phi": True}
        results.append(
            _fit(data, options, [*const_free, *extra], label, fitted=u_only, bin_width=width)
        )
    mu_s = tomllib.loads((calibration / "closure.toml").read_text())["friction"]["mu_s"]
    results += _dem_friction_fit(
        data,
        {**constant, "constant_phi": True},
        const_free,
        top["friction_ratio"] / mu_s,
        u_only,
        "plane-shear",
        width,
    )
    fits = [fit for fit, _ in results]
    report = {
        "run": run.name,
        "gravity": gravity,
        "wall_diameter": inputs["wall_diameter"],
        "steady": summary["steady"],
        "strain_averaged": summary["strain_averaged"],
        "gap": gap,
        "mean_phi_measured": summary["mean_phi_measured"],
        "inertia_number_local_median": summary["inertia_number_local_median"],
        "inertia_number_local_max": summary["inertia_number_local_max"],
        "working_pressure": working,
        "dem_normal_stress": [top["normal_stress"], bottom["normal_stress"]],
        "dem_normal_stress_err": [top["normal_stress_err"], bottom["normal_stress_err"]],
        "dem_wall_friction": [top["friction_ratio"], bottom["friction_ratio"]],
        "dem_friction_ratio_over_mu_s": [
            top["friction_ratio"] / mu_s,
            bottom["friction_ratio"] / mu_s,
        ],
        "mu_s": mu_s,
        "fits": fits,
    }
    y = np.linspace(0.0, gap, 201)
    # A model that could not be fitted is named in the legend (None), not left out.
    models = {fit["model"]: None if sol is None else sol.fields(y) for fit, sol in results}
    title = f"{run.name}: W = {gap:.2f}, measured mean phi {summary['mean_phi_measured']:.4f}"
    save_figure(plot_comparison(data, models, title), out / "comparison.png")
    write_json(report, out / "fits.json")
    return report


def analyse_annular_run(run: Path, calibration: Path, data_dir: Path) -> dict[str, Any]:
    """Fit the annular models to a ``dem annular-shear`` profile (see the module docstring)."""
    summary = json.loads((run / "summary.json").read_text())
    inputs = summary["inputs"]
    out = _copy_run(run, data_dir)
    data = read_profile(out / "profile.csv", coordinate="r")
    inner, outer = summary["inner_wall"], summary["outer_wall"]
    config = DemAnnularShear(**{**inputs, "seed": inputs.get("seed") or 1})
    working = config.pressure
    closure = _scaled_closure(calibration, working, out / "closure.toml")
    calibrated = read_closure_file(closure)
    lo = calibrated.phi_min + 5e-3
    bin_width = float(summary.get("bin_width") or config.bin_width)
    base = {
        "inner_radius": float(inputs["inner_radius"]),
        "outer_radius": float(summary["outer_radius"]),
        "mean_phi": summary["mean_phi_measured"],
        "wall_phi": max(float(data["phi"][0]), lo),
        "outer_phi": max(float(data["phi"][-1]), lo),
        "closure": str(closure),
    }
    free = ["slip", "friction_ratio", "wall_phi", "outer_phi"]

    def fit(options, names, label, fitted=None):
        return _fit(data, options, names, label, fitted, "annular-shear", bin_width)

    results = [
        fit(base, free, "calibrated, ell = 10"),
        fit(base, [*free, "ell"], "calibrated, ell free"),
    ]
    u_only = {k: v for k, v in data.items() if k in ("r", "u", "u_err")}
    constant = {k: v for k, v in base.items() if k not in ("wall_phi", "outer_phi")}
    for label, extra in (("constant-phi, ell = 10", []), ("constant-phi, ell free", ["ell"])):
        options = {**constant, "constant_phi": True}
        results.append(fit(options, ["slip", "friction_ratio", *extra], label, u_only))
    mu_s = tomllib.loads((calibration / "closure.toml").read_text())["friction"]["mu_s"]
    results += _dem_friction_fit(
        data,
        {**constant, "constant_phi": True},
        ["slip", "friction_ratio"],
        inner["friction_ratio"] / mu_s,
        u_only,
        "annular-shear",
        bin_width,
    )
    report = {
        "run": run.name,
        "flow": "annular-shear",
        "dimension": config.dimension,
        "stress_controlled": config.stress_controlled,
        "smooth_outer_wall": config.smooth_outer_wall,
        "steady": summary["steady"],
        "strain_averaged": summary["strain_averaged"],
        "inner_radius": base["inner_radius"],
        "outer_radius": base["outer_radius"],
        "gap": base["outer_radius"] - base["inner_radius"],
        "mean_phi_measured": summary["mean_phi_measured"],
        "inertia_number_local_median": summary["inertia_number_local_median"],
        "inertia_number_local_max": summary["inertia_number_local_max"],
        "working_pressure": working,
        "dem_normal_stress": [inner["normal_stress"], outer["normal_stress"]],
        "dem_normal_stress_err": [inner["normal_stress_err"], outer["normal_stress_err"]],
        "dem_wall_friction": [inner["friction_ratio"], outer["friction_ratio"]],
        "dem_friction_ratio_over_mu_s": [
            inner["friction_ratio"] / mu_s,
            outer["friction_ratio"] / mu_s,
        ],
        "dem_torque": [inner["torque"], outer["torque"]],
        "dem_torque_balance": [summary["torque_balance"], summary["torque_balance_err"]],
        "dem_slip_velocity": [inner["slip_velocity"], outer["slip_velocity"]],
        "mu_s": mu_s,
        "fits": [record for record, _ in results],
    }
    r = np.linspace(base["inner_radius"], base["outer_radius"], 201)
    models = {record["model"]: None if sol is None else sol.fields(r) for record, sol in results}
    title = (
        f"{run.name}: R_i = {base['inner_radius']:g}, R_o = {base['outer_radius']:.2f}, "
        f"measured mean phi {summary['mean_phi_measured']:.4f}"
    )
    dimension = int(summary.get("dimension", 3))
    figure = plot_comparison(data, models, title, coordinate="r", dimension=dimension)
    save_figure(figure, out / "comparison.png")
    write_json(report, out / "fits.json")
    return report


def _number(value: float, err: float | None = None) -> str:
    if err is None or not math.isfinite(err):
        return f"{value:.4g}"
    return f"{value:.4g} +- {err:.2g}"


def _annular_header(report: dict[str, Any]) -> str:
    control = "stress_controlled" if report["stress_controlled"] else "fixed area"
    wall = "smooth" if report["smooth_outer_wall"] else "rough"
    balance, balance_err = report["dem_torque_balance"]
    return (
        f"{report['dimension']}-D, {control}, {wall} outer wall; R_i = "
        f"{report['inner_radius']:g}, R_o = {report['outer_radius']:.3f}, measured mean phi "
        f"{report['mean_phi_measured']:.4f}, steady: {report['steady']}, strain averaged "
        f"{report['strain_averaged']:.3g}, local I median "
        f"{report['inertia_number_local_median']:.2g} (max "
        f"{report['inertia_number_local_max']:.2g}); DEM wall normal stress "
        f"{report['dem_normal_stress'][0]:.4g} / {report['dem_normal_stress'][1]:.4g} "
        f"(inner / outer), torques {report['dem_torque'][0]:.4g} / "
        f"{report['dem_torque'][1]:.4g} (balance {balance:.3f} +- {balance_err:.2g}), "
        f"slip {report['dem_slip_velocity'][0]:.3f} / {report['dem_slip_velocity'][1]:.4f} "
        f"u_w, inner-wall tau/N = {report['dem_wall_friction'][0]:.3f}, so mu_w/mu = "
        f"{report['dem_friction_ratio_over_mu_s'][0]:.3f} with the calibrated "
        f"mu_s = {report['mu_s']:.3f}."
    )


def markdown(report: dict[str, Any]) -> str:
    if report.get("flow") == "annular-shear":
        header = _annular_header(report)
    else:
        header = (
            f"gap {report['gap']:.3f}, measured mean phi {report['mean_phi_measured']:.4f}, "
            f"steady: {report['steady']}, strain averaged {report['strain_averaged']:.3g}, "
            f"local I median {report['inertia_number_local_median']:.2g} "
            f"(max {report['inertia_number_local_max']:.2g}); DEM wall normal stress "
            f"{report['dem_normal_stress'][0]:.4g} / {report['dem_normal_stress'][1]:.4g} "
            f"(moving / fixed wall), wall friction tau/N = {report['dem_wall_friction'][0]:.3f}, "
            f"so mu_w/mu = {report['dem_friction_ratio_over_mu_s'][0]:.3f} with the calibrated "
            f"mu_s = {report['mu_s']:.3f}."
        )
    lines = [
        f"#### {report['run']}",
        "",
        header,
        "",
        "| model | K | mu_w/mu | phi_0 | ell | decay length | chi2_u / n | chi2_phi / n | rms u "
        "| rms phi | model p_c at wall | at bound | undetermined |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for fit in report["fits"]:
        if "error" in fit:
            lines.append(f"| {fit.get('model', '?')} | fit failed: {fit['error']} |")
            continue
        v, e = fit["values"], fit["stderr"]

        def cell(name: str, default: str = "", v=v, e=e) -> str:
            return _number(v[name], e.get(name)) if name in v else default

        n = fit["points"]
        decay = fit["derived"].get("decay_length")
        decay = _number(decay["value"], decay["stderr"]) if decay else ""
        fixed_ratio = fit["model"].rpartition("= ")[2] if "DEM mu_w/mu" in fit["model"] else ""
        errors = ""
        if fit["unreliable_errors"]:
            mid_only = fit["unreliable_errors"].startswith("the mid-velocity's")
            errors = " (mid-velocity error not computed)" if mid_only else " (errors not computed)"
        lines.append(
            f"| {fit['model']} | {cell('slip')} | {cell('friction_ratio', fixed_ratio)} "
            f"| {cell('wall_phi', 'uniform')} | {cell('ell', '10')} | {decay} "
            f"| {fit['chi2_u'] / n:.3g} | {fit['chi2_phi'] / n:.3g} | {fit['rms_u']:.3g} "
            f"| {fit['rms_phi']:.3g} | {fit['p_c_moving_wall']:.4g} "
            f"| {', '.join(fit['at_bound']) or '-'}{errors} "
            f"| {', '.join(fit['undetermined']) or '-'} |"
        )
    return "\n".join(lines) + "\n"


def compare_run(run_dir: Path, calibration: Path) -> str:
    """``dilatancy compare`` on a run's committed profile: every model with the same
    weights (Dsouza-Nott with the run's calibrated closure, ``ell = 10``), in the run's
    stress unit, with the DEM's wall speed in it, the rate-dependent models starting from
    the calibrated ``mu_s``.  Writes ``comparison.*`` in ``run_dir/models`` and returns the
    markdown table."""
    summary = pooled_summary(json.loads((run_dir / "summary.json").read_text()))
    inputs = summary["inputs"]
    annular = summary.get("flow") == "annular-shear"
    flow = "annular-shear" if annular else "plane-shear"
    data = read_profile(run_dir / "profile.csv", coordinate="r" if annular else "y")
    closure = read_closure_file(run_dir / "closure.toml")
    lo = closure.phi_min + 5e-3
    options: dict[str, Any] = {
        "closure": str(run_dir / "closure.toml"),
        "wall_phi": max(float(data["phi"][0]), lo),
    }
    if annular:
        config = DemAnnularShear(**{**inputs, "seed": inputs.get("seed") or 1})
        walls = (summary["inner_wall"], summary["outer_wall"])
        options.update(
            {
                "inner_radius": float(inputs["inner_radius"]),
                "outer_radius": float(summary["outer_radius"]),
                "outer_phi": max(float(data["phi"][-1]), lo),
                "mean_phi": summary["mean_phi_measured"],
            }
        )
        bin_width = float(summary.get("bin_width") or inputs["bin_width"])
    else:
        config = DemPlaneShear(**{**inputs, "seed": inputs.get("seed") or 1})
        walls = (summary["top_wall"], summary["bottom_wall"])
        options["gap"] = float(summary["gap"])
        if inputs["gravity"]:
            options.update({"gravity": True, "normal_stress": walls[0]["normal_stress"]})
        else:
            options.update(
                {
                    "base_phi": max(float(data["phi"][-1]), lo),
                    "mean_phi": summary["mean_phi_measured"],
                }
            )
        # The bins cover the whole gap: a layer that is not a whole number of 2 d_p has
        # slightly narrower ones (profiles collected before that have 2 d_p bins).
        bin_width = float(summary.get("bin_width") or BIN_WIDTH)
    options["wall_speed"] = config.wall_speed
    options["static_friction"] = tomllib.loads((calibration / "closure.toml").read_text())[
        "friction"
    ]["mu_s"]
    if not (not annular and inputs["gravity"]):
        options["pressure"] = 0.5 * (walls[0]["normal_stress"] + walls[1]["normal_stress"])
    models = ["dsouza-nott", "constant-phi", "ngf", "bouzid", "local"]
    fits = compare_models(data, options, models, flow, bin_width=bin_width)
    dimension = int(summary.get("dimension", inputs.get("dimension", 3)))
    rows = write_comparison(fits, data, flow, run_dir / "models", bin_width, dimension=dimension)
    return f"#### {run_dir.name}: all models, same weights\n\n" + comparison_markdown(rows)


def compare_summary(comparisons: dict[str, dict[str, Any]]) -> str:
    """The table of section 3b: per run, each model's rms u (``k`` free parameters,
    "ok" where the fit is acceptable) and the comparison's verdict."""
    models = ["dsouza-nott", "constant-phi", "ngf", "bouzid", "local"]
    lines = [
        "| run | " + " | ".join(models) + " | acceptable |",
        "| --- | " + " | ".join("---" for _ in models) + " | --- |",
    ]
    for run, comparison in comparisons.items():
        rows = {row["model"]: row for row in comparison["models"]}
        cells = []
        for model in models:
            row = rows.get(model)
            if row is None:
                cells.append("")
            elif row["status"] != "ok":
                cells.append("failed")
            else:
                mark = " ok" if row["acceptable"] else ""
                cells.append(f"{row['rms_u']:.3g} (k = {row['free_parameters']}){mark}")
        accepted = [m for m in models if rows.get(m, {}).get("acceptable")]
        lines.append(f"| {run} | " + " | ".join(cells) + f" | {', '.join(accepted) or 'none'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("calibration", type=Path)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument(
        "--compare-only",
        action="store_true",
        help="only the model comparisons of runs already in --data (not the fits)",
    )
    args = parser.parse_args(argv)
    target = args.data / args.calibration.name
    if target.resolve() != args.calibration.resolve():
        target.mkdir(parents=True, exist_ok=True)
        for name in ("calibration.csv", "closure.toml", "calibration.png"):
            shutil.copy2(args.calibration / name, target / name)
    for run in args.runs:
        if not args.compare_only:
            flow = json.loads((run / "summary.json").read_text()).get("flow")
            analyse = analyse_annular_run if flow == "annular-shear" else analyse_run
            sys.stdout.write(markdown(analyse(run, target, args.data)) + "\n")
        sys.stdout.write(compare_run(args.data / run.name, target) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
