"""Regenerate every committed fit, comparison and closure from the committed data, and
check them against the committed files: ``make validate``.

Usage (from the repository root, after ``make test`` or ``make demo`` made .venv)::

    .venv/bin/python docs/validation/validate.py            # check, one line per file
    .venv/bin/python docs/validation/validate.py --update   # rewrite the committed files
    .venv/bin/python docs/validation/validate.py --runs ps_dw1 --calibrations none

What is regenerated, into a scratch directory:

* the closures of ``docs/data/calibration*``: ``dem fit-closure`` on the runs their
  ``calibration.toml`` names (the committed ``docs/data/calibration_runs/*``), or, for one
  run's own record that committed runs are fitted with (``calibration_2d``), the fit
  ``dem calibrate`` ends with on its recorded cases; giving ``closure.toml``,
  ``calibration.csv`` and ``calibration.toml``, compared on every key the committed file
  holds (a key only the refit writes is listed as new, not committed).  The differences
  of :data:`KNOWN_DIFFERENCES` (the closure ``docs/data/calibration`` keeps although a
  refit chooses another form, and settings its pooling recorded that today's leaves out)
  are printed as ``known`` lines; any other difference fails;
* per DEM run ``docs/data/<run>`` with a ``fits.json``: ``analyse.py``'s fits
  (``fits.json``, ``closure.toml``) and ``dilatancy compare`` (``models/comparison.json``,
  ``.csv``, ``.md``) from the committed ``profile.csv`` and ``summary.json``, with the
  calibration its ``closure.toml`` names;
* the fits of the DEM runs drawn beside the model in ``docs/figures/dem``
  (``dilatancy figures --dem-figure2/--dem-figure3``: ``<figure>_dem_<run>.json``);
* the tables of ``docs/validation.md`` between ``<!-- validate: NAME -->`` and
  ``<!-- /validate -->`` (``NAME``: ``fits RUN``, ``compare summary`` or ``friction
  sweep``, the critical state against contact friction of ``friction_sweep.py``).

Numbers are compared to ``1e-6`` relative (and ``1e-12`` absolute), or, for a fitted
parameter, within ``1e-3`` of its standard error but never more than ``1e-4`` of its value
(a parameter in a flat valley moves along it when a solve changes by roundoff); errors and
correlations to ``1e-4``; text must match once paths are made relative.  A Markdown
table's printed numbers must be equal or differ by one unit of the last printed digit.  One
line per file; the exit status is 1 if anything differs or is missing.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import tempfile
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import analyse

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "docs" / "data"
DOC = ROOT / "docs" / "validation.md"
DEM_FIGURES = ROOT / "docs" / "figures" / "dem"
RELATIVE = 1e-6
#: Errors and correlations come from the curvature of the chi-square, which in a flat
#: valley (a knee sharper than the pressures resolve) refits 1e-6..1e-5 apart.
RELATIVE_ERRORS = 1e-4
ABSOLUTE = 1e-12
OF_ERROR = 1e-3
#: Known, documented differences between a committed calibration and its refit, by
#: calibration and key: (the committed value, the refit's (None: the refit does not write
#: the key), the line validate prints, why).  Any other difference fails.
KNOWN_DIFFERENCES: dict[tuple[str, str], tuple[Any, Any, str, str]] = {
    ("calibration", "closure.form"): (
        "power-law",
        "threshold",
        "closure choice: committed power-law, a refit chooses threshold "
        "(see validation.md section 1)",
        "the better of two rejected fits (chi2 22.4 for 2), chosen before the threshold form "
        "existed; the runs of section 3 were compared with it, so it stays; its numbers are "
        "checked against the refit's power-law fit",
    ),
    ("calibration", "calibration.seed"): (
        20200217,
        None,
        "calibration.seed: committed 20200217, a refit records seeds = [20200217] instead",
        "fit-closure records the seeds of the runs it pools as a list",
    ),
    ("calibration", "calibration.preshear"): (
        0.0,
        None,
        "calibration.preshear: committed 0.0 (calib_quick's), a refit leaves it out "
        "(calib_dense had 10)",
        "fit-closure once copied the first run's protocol; it now keeps only what the pooled "
        "runs share",
    ),
    ("calibration", "calibration.phi_tolerance"): (
        0.002,
        None,
        "calibration.phi_tolerance: committed 0.002 (calib_quick's), a refit leaves it out "
        "(calib_dense had 0.001)",
        "as preshear",
    ),
}
#: The known differences a run of validate met (the summary counts them).
KNOWN_SEEN: list[str] = []
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
BLOCK = re.compile(r"<!-- validate: (?P<name>[^>]+?) -->\n(?P<body>.*?)<!-- /validate -->", re.S)


# ------------------------------------------------------------------ comparing
def _close(a: float, b: float, error: float | None = None, where: str = "") -> bool:
    if math.isnan(a) and math.isnan(b):
        return True
    if math.isinf(a) or math.isinf(b):
        return a == b
    relative = RELATIVE
    if any(word in where for word in ("stderr", "correlation", "_err")):
        relative = RELATIVE_ERRORS
    tolerance = max(relative * max(abs(a), abs(b)), ABSOLUTE)
    if error is not None and math.isfinite(error):
        # A move along a flat valley, capped: never more than 1e-4 of the value itself.
        capped = min(OF_ERROR * error, RELATIVE_ERRORS * max(abs(a), abs(b)))
        tolerance = max(tolerance, capped)
    return abs(a - b) <= tolerance


def _text(value: str, scratch: Path) -> str:
    return value.replace(str(scratch), "docs/data").replace(str(DATA), "docs/data")


#: What a JSON output's ``provenance`` records of the run itself (when and by which version
#: it was written), not of its inputs: not compared.
PROVENANCE_OF_THE_RUN = ("history", "source")


def differences(new: Any, old: Any, scratch: Path, where: str = "", error: Any = None) -> list:
    """Where two JSON-like values differ (numbers as in the module docstring)."""
    if isinstance(new, bool) or isinstance(old, bool) or new is None or old is None:
        return [] if new == old else [f"{where}: {new!r} != {old!r}"]
    if isinstance(new, int | float) and isinstance(old, int | float):
        err = error if isinstance(error, int | float) else None
        same = _close(float(new), float(old), err, where)
        return [] if same else [f"{where}: {new!r} != {old!r}"]
    if isinstance(new, str) and isinstance(old, str):
        same = _text(new, scratch) == _text(old, scratch)
        return [] if same else [f"{where}: {new!r} != {old!r}"]
    if isinstance(new, dict) and isinstance(old, dict):
        if set(new) != set(old):
            return [f"{where}: keys {sorted(set(new) ^ set(old))} differ"]
        out = []
        for key in new:
            if where.endswith("provenance") and key in PROVENANCE_OF_THE_RUN:
                continue
            err = None
            if key == "value" and isinstance(old.get("stderr"), int | float):
                err = old["stderr"]
            elif key == "values" and isinstance(old.get("stderr"), dict):
                err = old["stderr"]
            elif isinstance(error, dict):
                err = error.get(key)
            out += differences(new[key], old[key], scratch, f"{where}.{key}", err)
        return out
    if isinstance(new, list) and isinstance(old, list):
        if len(new) != len(old):
            return [f"{where}: {len(new)} items != {len(old)}"]
        out = []
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            out += differences(a, b, scratch, f"{where}[{i}]")
        return out
    return [f"{where}: {type(new).__name__} != {type(old).__name__}"]


def _printed_close(a: str, b: str) -> bool:
    """Two printed numbers: equal, or one unit of the last printed digit apart."""
    if a == b:
        return True
    x, y = float(a), float(b)

    def unit(text: str) -> float:
        mantissa, _, exponent = text.lower().partition("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        return 10.0 ** (int(exponent or 0) - decimals)

    return abs(x - y) <= 1.0001 * max(unit(a), unit(b))


def text_differences(new: str, old: str, scratch: Path) -> list[str]:
    """Where two texts with printed numbers differ (module docstring)."""
    new, old = _text(new, scratch), _text(old, scratch)
    if NUMBER.sub("#", new) != NUMBER.sub("#", old):
        for i, (a, b) in enumerate(zip(new.splitlines(), old.splitlines(), strict=False)):
            if NUMBER.sub("#", a) != NUMBER.sub("#", b):
                return [f"line {i + 1}: {a!r} != {b!r}"]
        return ["the number of lines differs"]
    out = []
    for a, b in zip(NUMBER.findall(new), NUMBER.findall(old), strict=True):
        if not _printed_close(a, b):
            out.append(f"{a} != {b}")
    return out


def _read(path: Path) -> Any:
    if path.suffix == ".json":
        return json.loads(path.read_text())
    if path.suffix == ".toml":
        return tomllib.loads(path.read_text())
    if path.suffix == ".csv":
        return [line.split(",") for line in path.read_text().splitlines()]
    return path.read_text()


def compare_file(new: Path, old: Path, scratch: Path) -> list[str]:
    if not old.exists():
        return ["not committed"]
    if not new.exists():
        return ["not regenerated"]
    if new.suffix == ".md":
        return text_differences(new.read_text(), old.read_text(), scratch)
    a, b = _read(new), _read(old)
    if new.suffix == ".csv":
        a = [[_cell(c) for c in row] for row in a]
        b = [[_cell(c) for c in row] for row in b]
    return differences(a, b, scratch)


def _cell(text: str) -> Any:
    """A CSV cell: a number, a list ``name=value+-stderr;...`` (the parameters of a
    comparison, compared as values with errors), or text."""
    try:
        return float(text)
    except ValueError:
        pass
    items = text.strip('"').split(";")
    if all("=" in item and "+-" in item for item in items) and items != [""]:
        out = {}
        for item in items:
            name, _, rest = item.partition("=")
            value, _, error = rest.partition("+-")
            out[name] = {"value": float(value), "stderr": float(error)}
        return out
    return text


# ------------------------------------------------------------------ regenerating
def calibration_of(run: Path) -> str:
    """The calibration directory a run's committed closure was scaled from."""
    header = (run / "closure.toml").read_text().splitlines()[0]
    match = re.search(r"closure of (\S+)/closure\.toml", header)
    if match is None:
        raise SystemExit(f"{run}/closure.toml does not name its calibration")
    return Path(match.group(1)).name


def regenerate_calibration(name: str, scratch: Path) -> Path:
    """``dem fit-closure`` of the runs a committed calibration names, into scratch."""
    from dilatancy.cli import main

    table = tomllib.loads((DATA / name / "calibration.toml").read_text())["calibration"]
    sources = [str(ROOT / s) for s in table["sources"]]
    out = scratch / name
    status = main(["dem", "fit-closure", *sources, "--output", str(out)])
    if status:
        raise SystemExit(f"fit-closure of {name} failed")
    return out


def regenerate_record(name: str, scratch: Path) -> Path:
    """The closure of a committed calibration that is one run's own record (no
    ``sources``): the fit ``dem calibrate`` ends with, on the cases it recorded."""
    from dilatancy.dem.calibration.pooling import (
        _with_seeds,
        fit_and_write_closure,
        read_calibration_record,
    )

    committed = DATA / name
    calibration, data = read_calibration_record(committed)
    cases = [_with_seeds(case, calibration, committed) for case in data]
    out = scratch / name
    fit_and_write_closure(cases, calibration, out)
    return out


def _known(name: str, path: str, new: Any, old: Any) -> str | None:
    """The line of a known difference of ``path`` (committed ``old``, refit ``new``)."""
    entry = KNOWN_DIFFERENCES.get((name, path))
    if entry is None or entry[0] != old or entry[1] != new:
        return None
    return entry[2]


def record_differences(name: str, new: Any, old: Any, scratch: Path, where: str = "") -> tuple:
    """Where a refit calibration file differs from the committed one, on every key the
    committed file holds; returns (problems, known lines, keys only the refit has)."""
    problems: list[str] = []
    known: list[str] = []
    added: list[str] = []
    if not (isinstance(new, dict | list) and isinstance(old, dict | list)):
        return differences(new, old, scratch, where), known, added
    if isinstance(new, list) or isinstance(old, list):
        if not (isinstance(new, list) and isinstance(old, list)) or len(new) != len(old):
            return differences(new, old, scratch, where), known, added
        items = list(enumerate(zip(new, old, strict=True)))
        pairs = [(f"{where}[{i}]", a, b) for i, (a, b) in items]
    else:
        new, old = dict(new), dict(old)
        if isinstance(new.get("closure"), dict) and isinstance(old.get("closure"), dict):
            p, k = _closure_choice(name, new, old, scratch)
            problems += p
            known += k
            new.pop("closure")
            old.pop("closure")
        added += [f"{where}.{key}".lstrip(".") for key in new if key not in old]
        pairs = []
        for key in old:
            path = f"{where}.{key}".lstrip(".")
            if key in new:
                pairs.append((path, new[key], old[key]))
            elif (line := _known(name, path, None, old[key])) is not None:
                known.append(line)
            else:
                problems.append(f"{path}: committed, not in the refit")
    for path, a, b in pairs:
        if isinstance(a, dict | list) and isinstance(b, dict | list):
            p, k, n = record_differences(name, a, b, scratch, path)
            problems, known, added = problems + p, known + k, added + n
        elif a != b and (line := _known(name, path, a, b)) is not None:
            known.append(line)
        else:
            problems += differences(a, b, scratch, path)
    return problems, known, added


def _closure_choice(name: str, new: dict, old: dict, scratch: Path) -> tuple[list, list]:
    """The ``[closure]`` tables: compared as they are when the refit chooses the committed
    form; when a known difference says it chooses another, the committed closure is
    compared with the refit's fit of the committed form instead."""
    old_form, new_form = old["closure"].get("form"), new["closure"].get("form")
    if old_form == new_form:
        problems, known, _ = record_differences(name, new["closure"], old["closure"], scratch)
        return [f"closure.{p}" for p in problems], known
    line = _known(name, "closure.form", new_form, old_form)
    if line is None:
        return [f"closure.form: {new_form!r} != {old_form!r}"], []
    fit = new.get("fits", {}).get(old_form)
    if not isinstance(fit, dict):
        return [f"closure.form: the refit has no {old_form} fit"], [line]
    committed = {k: v for k, v in old["closure"].items() if k != "form"}
    problems, known, _ = record_differences(name, fit, committed, scratch)
    return [f"closure (as fits.{old_form}).{p}" for p in problems], [line, *known]


def _csv_rows(path: Path) -> list[dict[str, Any]]:
    header, *rows = _read(path)
    return [{k: _cell(v) for k, v in zip(header, row, strict=True)} for row in rows]


def check_calibration(name: str, out: Path, update: bool) -> int:
    """Compare (or, with ``update``, copy) a refit calibration in ``out`` with the
    committed one, one line per file; returns the number of files that differ.  A
    calibration with known differences is never rewritten: its files are compared."""
    failures = 0
    keep = update and any(key[0] == name for key in KNOWN_DIFFERENCES)
    for item in ("closure.toml", "calibration.csv", "calibration.toml"):
        label = f"docs/data/{name}/{item}"
        committed, new = DATA / name / item, out / item
        if not committed.exists() or not new.exists():
            failures += 1
            print(f"DIFFERS {label}: {'not committed' if new.exists() else 'not regenerated'}")
            continue
        read, where = (_csv_rows, "row") if item.endswith(".csv") else (_read, "")
        found = record_differences(name, read(new), read(committed), out, where)
        problems, known, added = found
        if update and not keep:
            shutil.copy2(new, committed)
            print(f"updated {label}", flush=True)
            continue
        for line in known:
            print(f"known   {label}: {line}", flush=True)
        KNOWN_SEEN.extend(f"{label}: {line}" for line in known)
        shown = list(dict.fromkeys(re.sub(r"\[\d+\]", "[]", key) for key in added))
        extra = f" (new, not committed: {', '.join(shown)})" if shown else ""
        if problems:
            failures += 1
            more = " ..." if len(problems) > 3 else ""
            print(f"DIFFERS {label}: {'; '.join(problems[:3])}{more}", flush=True)
        else:
            print(f"ok      {label}{extra}", flush=True)
    if keep:
        print(f"kept    docs/data/{name}: it has known differences from the refit", flush=True)
    return failures


def stage_calibration(name: str, scratch: Path) -> Path:
    """The committed calibration a run is fitted with, copied once into ``scratch`` (in the
    main process, before the runs are regenerated in parallel: two workers creating it at
    once raced)."""
    calibration = scratch / calibration_of(DATA / name)
    if not calibration.exists():
        calibration.mkdir(parents=True)
        for item in ("closure.toml", "calibration.csv"):
            shutil.copy2(DATA / calibration.name / item, calibration / item)
    return calibration


def regenerate_run(name: str, scratch: Path) -> tuple[Path, dict[str, str]]:
    """The fits and comparison of a committed run, into ``scratch/<run>``; returns it and
    the Markdown tables (``fits RUN``, ``compare RUN``)."""
    committed = DATA / name
    calibration = stage_calibration(name, scratch)
    run = scratch / name
    run.mkdir(parents=True)
    for item in ("profile.csv", "summary.json"):
        shutil.copy2(committed / item, run / item)
    flow = json.loads((run / "summary.json").read_text()).get("flow")
    annular = flow == "annular-shear"
    report = (analyse.analyse_annular_run if annular else analyse.analyse_run)(
        run, calibration, scratch
    )
    tables = {f"fits {name}": analyse.markdown(report)}
    tables[f"compare {name}"] = analyse.compare_run(run, calibration)
    return run, tables


RUN_FILES = (
    "fits.json",
    "closure.toml",
    "models/comparison.json",
    "models/comparison.csv",
    "models/comparison.md",
)
FIGURES = ("comparison.png", "models/comparison.png")


def _replace_block(doc: str, name: str, old: str, new: str) -> str:
    """``doc`` with the body of its block ``name`` (``old``) replaced by ``new``."""
    marker = f"<!-- validate: {name} -->\n"
    return doc.replace(f"{marker}{old}<!-- /validate -->", f"{marker}{new}<!-- /validate -->")


def committed_runs() -> list[str]:
    return sorted(p.parent.name for p in DATA.glob("*/fits.json"))


def committed_calibrations() -> list[str]:
    """The committed calibrations: pooled outputs (``sources``) and the one-run records
    committed runs are fitted with."""
    used = {calibration_of(DATA / run) for run in committed_runs()}
    return sorted(
        p.parent.name
        for p in DATA.glob("calibration*/calibration.toml")
        if "sources" in tomllib.loads(p.read_text()).get("calibration", {}) or p.parent.name in used
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help="rewrite the committed files")
    parser.add_argument("--runs", default="all", help="comma-separated run names, or all")
    parser.add_argument("--calibrations", default="all", help="names, all or none")
    parser.add_argument("--jobs", type=int, default=2, help="runs refitted at once")
    args = parser.parse_args(argv)
    runs = committed_runs() if args.runs == "all" else [r for r in args.runs.split(",") if r]
    calibrations = {"all": committed_calibrations(), "none": []}.get(
        args.calibrations, args.calibrations.split(",")
    )
    failures = 0
    doc = DOC.read_text()
    blocks = {m["name"]: m["body"] for m in BLOCK.finditer(doc)}
    new_doc = doc
    with tempfile.TemporaryDirectory(prefix="dilatancy-validate-") as tmp:
        scratch = Path(tmp)

        def report(label: str, problems: list[str]) -> None:
            nonlocal failures
            if problems:
                failures += 1
                shown = "; ".join(problems[:3]) + (" ..." if len(problems) > 3 else "")
                print(f"DIFFERS {label}: {shown}", flush=True)
            else:
                print(f"ok      {label}", flush=True)

        for name in calibrations:
            if "sources" in tomllib.loads((DATA / name / "calibration.toml").read_text()).get(
                "calibration", {}
            ):
                out = regenerate_calibration(name, scratch / "fit-closure")
            else:
                out = regenerate_record(name, scratch / "fit-closure")
            failures += check_calibration(name, out, args.update)
        for name in runs:
            stage_calibration(name, scratch)
        with ProcessPoolExecutor(max(1, args.jobs)) as pool:
            results = list(pool.map(regenerate_run, runs, [scratch] * len(runs)))
        summary_rows = {}
        for name, (run, tables) in zip(runs, results, strict=True):
            summary_rows[name] = json.loads((run / "models" / "comparison.json").read_text())
            for item in RUN_FILES:
                label = f"docs/data/{name}/{item}"
                if args.update:
                    (DATA / name / item).parent.mkdir(parents=True, exist_ok=True)
                    text = _text((run / item).read_text(), scratch)
                    (DATA / name / item).write_text(text)
                    print(f"updated {label}", flush=True)
                else:
                    report(label, compare_file(run / item, DATA / name / item, scratch))
            if args.update:
                for item in FIGURES:
                    shutil.copy2(run / item, DATA / name / item)
            for key, table in tables.items():
                label = f"docs/validation.md [{key}]"
                if args.update:
                    if key in blocks:
                        new_doc = _replace_block(new_doc, key, blocks[key], _text(table, scratch))
                        print(f"updated {label}", flush=True)
                elif key in blocks:  # (the tables validation.md shows)
                    report(label, text_differences(table, blocks[key], scratch))
        # The DEM runs drawn beside the model (docs/figures/dem, `dilatancy figures
        # --dem-figure2/3`): the fits in their JSON.
        from dilatancy.dem.figures import write_dem_figures

        for path in sorted(DEM_FIGURES.glob("*_dem_*.json")):
            figure, run = path.stem.split("_dem_")
            if args.runs != "all" and run not in runs:
                continue
            out = scratch / "dem_figures"
            write_dem_figures(out, {figure: [DATA / run]})
            label = str(path.relative_to(ROOT))
            if args.update:
                path.write_text(_text((out / path.name).read_text(), scratch))
                shutil.copy2(out / (path.stem + ".png"), path.with_suffix(".png"))
                print(f"updated {label}", flush=True)
            else:
                report(label, compare_file(out / path.name, path, scratch))
        key = "friction sweep"
        if key in blocks:
            import friction_sweep

            runs_of = sorted(DATA.glob("calibration_friction/f*/calibration.toml"))
            rows = [friction_sweep.measure(p.parent) for p in runs_of]
            rows.append(friction_sweep.measure(DATA / "calibration_seeds"))
            table = friction_sweep.table(rows)
            if args.update:
                new_doc = _replace_block(new_doc, key, blocks[key], table)
            else:
                report(f"docs/validation.md [{key}]", text_differences(table, blocks[key], scratch))
        if args.runs == "all":
            key = "compare summary"
            table = analyse.compare_summary(summary_rows)
            if args.update and key in blocks:
                new_doc = _replace_block(new_doc, key, blocks[key], table)
            elif key in blocks:
                report(f"docs/validation.md [{key}]", text_differences(table, blocks[key], scratch))
            else:
                report(f"docs/validation.md [{key}]", ["no such block in docs/validation.md"])
    if args.update and new_doc != doc:
        DOC.write_text(new_doc)
    if failures:
        print(f"validate: {failures} file(s) differ from what the committed data give")
        return 1
    known = f" ({len(KNOWN_SEEN)} known differences, listed above)" if KNOWN_SEEN else ""
    print(f"validate: every checked number comes back from the committed data{known}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
