"""From the cases of calibration runs to a closure: the errors pooled over the cases of
each packing (:func:`pooled_errors`), the fit of the closure and the friction law and the
report and files it writes (:func:`fit_and_write_closure`: ``calibration.csv``,
``calibration.toml``, ``closure.toml``, ``calibration.png``), the closure of one run
(:func:`write_calibration`), and the pooling of several finished runs
(:func:`pool_calibrations`, reading and checking each run's ``calibration.toml``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from dilatancy.dem.calibration.config import DemCalibration, case_name, packing_seed
from dilatancy.dem.calibration.reading import CaseResult
from dilatancy.dem.lammps import DemError
from dilatancy.errors import ParameterError
from dilatancy.io import atomic_write, read_json, read_toml

#: Closure forms a calibration fits, in the order of preference: the paper's (3.5), then the
#: power law (three parameters each), then the threshold form (four).
CLOSURE_PREFERENCE = ("nott-jackson-1992", "power-law", "threshold")
#: A case drifts when its phi_drift exceeds this many standard errors of the drift.
DRIFT_LIMIT = 3.0

CASE_COLUMNS = [
    "pressure",
    "inertia_number",
    "phi",
    "phi_err",
    "mu",
    "mu_err",
    "pressure_yy",
    "pressure_yy_err",
    "pressure_mean",
    "pressure_mean_err",
    "coordination",
    "coordination_err",
    "inertia_number_measured",
    "shear_homogeneity",
    "steady",
    "strain_total",
    "strain_averaged",
    "translation",
    "phi_drift",
    "drifting",
    "phi_err_block",
    "mu_err_block",
    "phi_scatter",
    "seed",
    "packing_seed",
]
#: Columns written as integers.
INTEGER_COLUMNS = ("seed", "packing_seed")


#: Inputs that must agree for calibration runs to be pooled: the same contact law, and the
#: same cell (packings of another size scatter, and may sit, differently).
POOLED_INPUTS = (
    "working_pressure",
    "friction",
    "rolling_friction",
    "restitution",
    "overlap",
    "dimension",
    "particles",
)
#: What a run recorded before an input existed used: spheres, no rolling resistance.
_POOLED_DEFAULTS = {"dimension": 3, "rolling_friction": 0.0}


def write_calibration(
    results: list[CaseResult], config: DemCalibration, directory: str | Path
) -> dict[str, Any]:
    """Fit the closure and the friction law to the cases of a run; write
    ``calibration.csv``, ``closure.toml`` and ``calibration.png`` in ``directory``.
    Returns the report (see :func:`fit_and_write_closure`)."""
    out = Path(directory)
    meta = read_json(out / "config.json") if (out / "config.json").exists() else {}
    calibration = {
        "lammps_version": meta.get("lammps_version", "unknown"),
        **config.inputs(),
        "kn": config.contact["kn"],
        "kt": config.contact["kt"],
        "gamma_n": config.contact["gamma_n"],
        **(config.rolling or {}),
    }
    cases = [
        dict(r.as_dict(), seed=config.seed, packing_seed=config.packing_seed(r.pressure))
        for r in results
    ]
    return fit_and_write_closure(cases, calibration, out)


def pool_calibrations(directories: list[Path], output: str | Path) -> dict[str, Any]:
    """Fit one closure to the cases of several calibration runs with the same contact law
    and cell size.

    Each directory holds a finished calibration (its ``calibration.toml``).  Runs of
    different ``seed`` are different packings, pooled as independent samples (see
    :func:`~dilatancy.closure_fit.combine_packings`).  A run with the same ``seed`` as
    an earlier one is a re-run: its pressures replace the earlier run's cases at those
    pressures, all of them (one packing per pressure and seed); list a refined re-run of
    some pressures after the run it refines.  The report's ``replaced`` says which run
    replaced which where.  Nothing is written unless the closure can be fitted.
    """
    if not directories:
        raise DemError("pooling needs at least one calibration directory")
    out = Path(output)
    if any(out.resolve() == Path(d).resolve() for d in directories):
        raise DemError(f"output {out} is one of the runs it pools: choose another directory")
    if (out / "config.json").exists():  # a calibration run's own record would be replaced
        raise DemError(f"output {out} is a calibration run: choose another directory")
    # (pressure, seed) -> the cases of that packing, and the run they came from.
    packings: dict[tuple[float, int], list[dict[str, Any]]] = {}
    sources: dict[tuple[float, int], str] = {}
    settings: list[dict[str, Any]] = []
    replaced: dict[tuple[str, str], list[float]] = {}
    for directory in directories:
        calibration, data = read_calibration_record(Path(directory))
        if settings:
            contact, first = _pooled_inputs(calibration), _pooled_inputs(settings[0])
            differ = [
                f"{k} {contact[k]} against {first[k]}" for k in contact if contact[k] != first[k]
            ]
            if differ:
                raise DemError(
                    f"{directory}: another contact law or cell than {directories[0]} "
                    f"({'; '.join(differ)}): such runs are not pooled"
                )
        settings.append(calibration)
        run: dict[tuple[float, int], list[dict[str, Any]]] = {}
        for recorded in data:
            case = _with_seeds(recorded, calibration, directory)
            run.setdefault((float(case["pressure"]), int(case["seed"])), []).append(case)
        for key, cases in run.items():
            if key in sources and sources[key] != str(directory):
                replaced.setdefault((str(directory), sources[key]), []).append(key[0])
            packings[key] = cases
            sources[key] = str(directory)
    _check_distinct_packings(packings, sources)
    order = sorted(packings)
    cases = [
        dict(c, source=sources[k])
        for k in order
        for c in sorted(packings[k], key=lambda c: -c["inertia_number"])  # as a run: I down
    ]
    # The settings every run shares (the protocol of one run, such as its pre-shear, is not
    # the pool's); then what the pool covers.
    reference = {
        k: v
        for k, v in settings[0].items()
        if k not in ("seed", "seeds", "sources") and all(c.get(k) == v for c in settings[1:])
    }
    reference["sources"] = [str(d) for d in directories]
    reference["pressures"] = sorted({k[0] for k in packings})
    reference["inertia_numbers"] = sorted({c["inertia_number"] for c in cases}, reverse=True)
    reference["seeds"] = sorted({k[1] for k in packings})
    report = fit_and_write_closure(cases, reference, out, record_on_failure=False)
    report["replaced"] = [
        f"{new} replaces {old} at p = {', '.join(f'{p:g}' for p in sorted(set(ps)))}"
        for (new, old), ps in replaced.items()
    ]
    return report


def _pooled_inputs(calibration: dict[str, Any]) -> dict[str, Any]:
    """The :data:`POOLED_INPUTS` of a run (runs written before 2-D calibrations or rolling
    resistance existed are of spheres without it)."""
    return {k: calibration.get(k, _POOLED_DEFAULTS.get(k)) for k in POOLED_INPUTS}


#: Keys every recorded case must have, with numbers for values.
_CASE_NUMBERS = (
    "pressure",
    "inertia_number",
    "inertia_number_measured",
    "phi",
    "phi_err",
    "mu",
    "mu_err",
)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def read_calibration_record(directory: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The ``[calibration]`` table and the ``[[data]]`` cases of a finished calibration's
    ``calibration.toml``, checked to hold what pooling needs.

    Raises
    ------
    DemError
        Naming the file and what is missing or malformed in it.
    """
    if not directory.is_dir():
        raise DemError(f"{directory} is not a directory (a calibration run or pooled output)")
    path = directory / "calibration.toml"
    if not path.exists():
        raise DemError(f"{directory} holds no finished calibration (no calibration.toml)")
    try:
        record = read_toml(path, "calibration record")
    except ParameterError as exc:
        raise DemError(str(exc)) from None
    calibration, data = record.get("calibration"), record.get("data")
    if not isinstance(calibration, dict) or not isinstance(data, list) or not data:
        raise DemError(f"{path} lacks its [calibration] table or its [[data]] cases")
    pressures = calibration.get("pressures")
    if not isinstance(pressures, list) or not all(_is_number(p) for p in pressures):
        raise DemError(f"{path}: [calibration] lacks its list of pressures")
    if "sources" in calibration:  # a pooled output: every case says its seed
        sources = calibration["sources"]
        if not isinstance(sources, list) or not all(isinstance(x, str) for x in sources):
            raise DemError(f"{path}: [calibration] sources must be a list of paths")
    elif not _is_integer(calibration.get("seed")):
        raise DemError(f"{path}: [calibration] lacks an integer seed")
    for i, case in enumerate(data):
        for key in _CASE_NUMBERS:
            value = case.get(key) if isinstance(case, dict) else None
            if not _is_number(value):
                raise DemError(f"{path}: case {i + 1} of [[data]] lacks a number {key}")
            if not math.isfinite(value):
                raise DemError(f"{path}: case {i + 1} of [[data]] has {key} = {value}")
        if not isinstance(case.get("steady"), bool):
            raise DemError(f"{path}: case {i + 1} of [[data]] lacks steady (true or false)")
        seeds = [k for k in ("seed", "packing_seed") if k in case]
        if seeds and (len(seeds) < 2 or not all(_is_integer(case[k]) for k in seeds)):
            raise DemError(f"{path}: case {i + 1} of [[data]] needs integers seed and packing_seed")
        if case["pressure"] not in pressures and "seed" not in case:
            raise DemError(f"{path}: case {i + 1} has a pressure its run did not measure")
    return calibration, data


def _with_seeds(case: dict[str, Any], calibration: dict[str, Any], directory: Path) -> dict:
    """A recorded case with its ``seed`` and ``packing_seed``, filled in from the run's
    inputs for records written before they were kept per case."""
    if "seed" in case:
        return case
    # A pooled output of that time mixes seeds without saying which: refused.
    if "sources" in calibration:
        raise DemError(
            f"{directory} pools runs without recording their seeds: pool the runs "
            f"it came from ({', '.join(calibration['sources'])})"
        )
    seed = int(calibration["seed"])
    initial = packing_seed(seed, calibration["pressures"], float(case["pressure"]))
    return dict(case, seed=seed, packing_seed=initial)


def _check_distinct_packings(
    packings: dict[tuple[float, int], list[dict[str, Any]]], sources: dict[tuple[float, int], str]
) -> None:
    """Refuse two seeds whose packings at one pressure started from the same configuration
    (their seeds differ by a multiple of :data:`PACKING_SEED_STRIDE`): not independent."""
    started: dict[tuple[float, int], tuple[float, int]] = {}
    for key, cases in packings.items():
        initial = (key[0], int(cases[0]["packing_seed"]))
        if initial in started:
            other = started[initial]
            raise DemError(
                f"{sources[other]} (seed {other[1]}) and {sources[key]} (seed {key[1]}) "
                f"start pressure {key[0]:g} from the same configuration: not independent "
                "packings (choose another `seed`)"
            )
        started[initial] = key


def pooled_errors(cases: list[dict[str, Any]], blocks: int) -> list[dict[str, Any]]:
    """Standard errors of ``phi`` and ``mu`` from the scatter of block means pooled over
    the cases of each packing (a pressure and a ``seed``; ``blocks`` blocks per case).

    Three blocks per case give an error that is itself uncertain by about +-50 %
    (a chi-square with 2 degrees of freedom); the block scatter of all the cases at one
    pressure (same packing, same fluctuations) estimates it with ``2 x cases`` degrees of
    freedom.  Each case keeps its own estimate as ``phi_err_block``/``mu_err_block`` and
    gets the pooled one as ``phi_err``/``mu_err``; ``drifting`` is judged on it.  Packings
    of other seeds fluctuate independently and are pooled separately.
    """
    groups: dict[tuple[float, Any], list[dict[str, Any]]] = {}
    for case in cases:
        groups.setdefault((float(case["pressure"]), case.get("seed")), []).append(case)
    out = []
    for group in groups.values():
        pooled = {}
        for name in ("phi", "mu"):
            # Block-mean variance of a case: (err^2 blocks); pooled over the group.
            own = [c.get(f"{name}_err_block", c[f"{name}_err"]) for c in group]
            variance = np.mean([e**2 * blocks for e in own])
            pooled[name] = math.sqrt(variance / blocks)
        # The scatter of one-unit means over a long pre-shear, when the pressure has one,
        # bounds the error from below (blocks miss a wander slower than a block).
        scatter = [c.get("phi_scatter", math.nan) for c in group]
        scatter = [x for x in scatter if math.isfinite(x)]
        if scatter:
            units = min(float(c.get("strain_averaged", blocks)) for c in group)
            pooled["phi"] = max(pooled["phi"], max(scatter) / math.sqrt(max(units, 1.0)))
        for case in group:
            record = dict(case)
            for name in ("phi", "mu"):
                record[f"{name}_err_block"] = case.get(f"{name}_err_block", case[f"{name}_err"])
                record[f"{name}_err"] = pooled[name]
            # Each half has sqrt(2) times the error of the whole: their difference twice it.
            drift = float(case.get("phi_drift", 0.0))
            record["drifting"] = bool(abs(drift) > DRIFT_LIMIT * 2.0 * pooled["phi"])
            out.append(record)
    return out


def _csv_value(case: dict[str, Any], column: str) -> str:
    value = case.get(column)
    if column in INTEGER_COLUMNS and value is not None:
        return str(int(value))
    return repr(float(math.nan if value is None else value))


def _write_record(out: Path, cases: list[dict[str, Any]], calibration: dict[str, Any]) -> None:
    """``calibration.csv`` and ``calibration.toml``: the cases, which later poolings read."""
    from dilatancy.closure_file import toml_text

    out.mkdir(parents=True, exist_ok=True)
    rows = [",".join(CASE_COLUMNS)]
    rows += [",".join(_csv_value(c, k) for k in CASE_COLUMNS) for c in cases]
    atomic_write(out / "calibration.csv", lambda t: t.write_text("\n".join(rows) + "\n"))
    record = {"calibration": calibration, "data": cases}
    atomic_write(
        out / "calibration.toml",
        lambda t: t.write_text(
            toml_text(record, "homogeneous-shear cases of dilatancy dem calibrate")
        ),
    )


def fit_and_write_closure(
    cases: list[dict[str, Any]],
    calibration: dict[str, Any],
    out: Path,
    record_on_failure: bool = True,
) -> dict[str, Any]:
    """Fit the closure and the friction law to homogeneous-shear cases; write
    ``calibration.csv``, ``calibration.toml`` (the cases), ``closure.toml`` and
    ``calibration.png`` in ``out``.

    With ``record_on_failure`` (a calibration run) the cases are written first, and kept
    when no closure can be fitted (a later pooling can use them), and the closure and figure
    of an earlier attempt in ``out`` are removed; without it (a pooling) nothing is written
    unless the fit succeeds.

    The errors of ``phi`` and ``mu`` are pooled over the cases of each packing
    (:func:`pooled_errors`).  Drifting cases are left out, and so is a packing left with
    fewer than two inertia numbers.  Packings of several seeds at one pressure are
    combined as independent samples, with their scatter beyond their own errors measured
    (:func:`~dilatancy.closure_fit.combine_packings`; the report's ``packings`` table).
    The closure written is the first acceptable fit (see
    :mod:`dilatancy.closure_fit`) of :data:`CLOSURE_PREFERENCE` ((3.5), the power law, the
    threshold form), else the best by chi-square per degree of freedom among the fits with
    degrees of freedom left, marked ``acceptable = false``.
    """
    from dilatancy.closure_file import write_closure_file
    from dilatancy.closure_fit import (
        combine_packings,
        fit_closure,
        fit_friction_law,
        quasi_static_packings,
    )

    cases = pooled_errors(cases, int(calibration.get("blocks", 3)))
    if record_on_failure:
        _write_record(out, cases, calibration)
        for name in ("closure.toml", "calibration.png"):  # an earlier attempt's, not these
            (out / name).unlink(missing_ok=True)
    usable_cases = [c for c in cases if not c["drifting"]]
    excluded = [case_name(c["pressure"], c["inertia_number"]) for c in cases if c["drifting"]]
    kept: dict[tuple[float, Any], list[dict[str, Any]]] = {}
    for c in usable_cases:
        kept.setdefault((c["pressure"], c.get("seed")), []).append(c)
    usable_cases = [c for group in kept.values() if len(group) >= 2 for c in group]
    # A packing left with one inertia number cannot be extrapolated to I = 0.
    alone = [
        case_name(p, group[0]["inertia_number"]) + ("" if seed is None else f" (seed {seed})")
        for (p, seed), group in kept.items()
        if len(group) < 2
    ]
    where = (
        f"; the cases are in {out / 'calibration.csv'} (pool them with another run: "
        "dem fit-closure)"
        if record_on_failure
        else "; nothing written"
    )
    if not usable_cases:
        raise DemError(
            f"no packing keeps two non-drifting inertia numbers (drifting: "
            f"{', '.join(excluded) or 'none'}){where}"
        )
    packings = quasi_static_packings(usable_cases)
    points, scatter = combine_packings(packings)
    fits = {}
    for form in CLOSURE_PREFERENCE:
        try:
            fits[form] = fit_closure(points, form, dimension=int(calibration.get("dimension", 3)))
        except ParameterError as exc:
            fits[form] = exc
    usable = {k: f for k, f in fits.items() if not isinstance(f, Exception)}
    if not usable:
        raise DemError(f"no closure could be fitted: {fits['nott-jackson-1992']}{where}")
    chosen = next(
        (k for k in CLOSURE_PREFERENCE if k in usable and usable[k].acceptable),
        None,
    )
    if chosen is None:  # the best test passed by a fit with something left to test
        tested = {k: f for k, f in usable.items() if f.dof > 0} or usable
        chosen = min(tested, key=lambda k: tested[k].chi2 / max(tested[k].dof, 1))
    fit = usable[chosen]
    friction = fit_friction_law(usable_cases)
    report: dict[str, Any] = {
        "closure": {"form": chosen, **fit.values, "stderr": fit.stderr},
        "fits": {
            k: (
                {"error": str(f)}
                if isinstance(f, Exception)
                else {
                    **f.values,
                    "stderr": f.stderr,
                    "correlation": f.correlation.tolist(),
                    "chi2": f.chi2,
                    "dof": f.dof,
                    "probability": f.probability,
                    "rms_phi": f.rms,
                    "at_bound": list(f.at_bound),
                    "acceptable": f.acceptable,
                }
            )
            for k, f in fits.items()
        },
        "friction": {
            "law": "mu = mu_s + b_mu I",
            "mu_s": friction.intercept,
            "mu_s_err": friction.intercept_err,
            "b_mu": friction.slope,
            "b_mu_err": friction.slope_err,
            "chi2": friction.chi2,
            "dof": friction.dof,
        },
        "calibration": {
            "stress_unit": "the working pressure's unit (rho_p g d_p with gravity)",
            "pressure_measured": "P_yy (normal stress on the shear planes)",
            **calibration,
            "steady_cases": sum(bool(c["steady"]) for c in cases),
            "cases": len(cases),
            "excluded_as_drifting": excluded,
            "excluded_as_alone": alone,
            "cases_fitted": len(usable_cases),
        },
        "quasi_static": points,
        "data": cases,
    }
    if scatter.dof > 0:
        report["packings"] = {
            "scatter": scatter.std,
            "chi2_without_scatter": scatter.chi2,
            "dof": scatter.dof,
            "probability_without_scatter": scatter.probability,
            "quasi_static": packings,
        }
    comment = (
        "Critical-state closure p_c = Pi(phi) calibrated by dilatancy dem calibrate:\n"
        "homogeneous simple shear at controlled P_yy, phi extrapolated linearly to I -> 0.\n"
        f"Chosen form: {chosen} (chi2 {fit.chi2:.3g} for {fit.dof} dof, "
        f"P = {fit.probability:.3g}; acceptable: {fit.acceptable})."
    )
    if not record_on_failure:
        _write_record(out, cases, calibration)
    write_closure_file(report, out / "closure.toml", comment)
    try:
        from dilatancy.plotting import plot_calibration, save_figure
    except ImportError:  # matplotlib is optional; an older figure would not be this fit's
        (out / "calibration.png").unlink(missing_ok=True)
    else:
        figure = plot_calibration(
            cases,
            points,
            usable,
            friction,
            chosen=chosen,
            dimension=int(calibration.get("dimension", 3)),
        )
        save_figure(figure, out / "calibration.png")
    return report
