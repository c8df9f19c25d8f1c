"""Running a calibration: :func:`run_calibration` runs (or resumes) every case of a
:class:`~dilatancy.dem.calibration.config.DemCalibration` in segments, writes the run's
``config.json`` and its ``manifest.json`` (the finished stages), decides when a case is
finished, discards what a killed segment left, and collects each case's ``result.json``.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from dilatancy.dem.calibration.config import DemCalibration, case_name
from dilatancy.dem.calibration.deck import (
    initial_configuration,
    particle_volume,
    preparation_deck,
    segment_deck,
)
from dilatancy.dem.calibration.reading import (
    CaseResult,
    _after_preshear,
    _steady_start,
    collect_case,
    load_calibration,
    read_case,
)
from dilatancy.dem.lammps import DemError, check_resumable, lammps_version, run_lammps
from dilatancy.io import atomic_write, read_json, write_json

#: ``progress(done, total, started_at)`` in strain units (as
#: :class:`dilatancy.dem.pipeline.DemProgress`).
Progress = Callable[[float, float, float], None]
THERMO_LINE = re.compile(r"^\s*(\d+)\s+[-0-9.eE+]+")


def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _case_finished(directory: Path, config: DemCalibration, p: float, i: float, done: int) -> bool:
    strain = done * config.strain_segment
    if strain >= config.strain_budget(i) - 1e-9:
        return True
    if strain < config.skipped_strain(i) + config.strain_average - 1e-9:
        return False
    s = _after_preshear(read_case(directory, config, p, i, done), config, i)
    phi = particle_volume(config) / s["volume"]
    return _steady_start(phi, -s["stress"][:, 3] / s["stress"][:, 1], config) is not None


def run_calibration(
    config: DemCalibration,
    output: str | Path,
    ranks: int = 1,
    resume: bool = False,
    progress: Progress | None = None,
) -> list[CaseResult]:
    """Run (or resume) every case of ``config`` in ``output``; return their steady results.

    Layout: ``config.json``, ``manifest.json`` (finished stages, written atomically after
    each), and per case ``cases/p<P>_I<I>/`` with its decks, restart files, sample files
    and ``result.json``.  A killed run resumes from the last finished segment.
    """
    out = Path(output)
    manifest_path = out / "manifest.json"
    if resume:
        if not manifest_path.exists():
            raise DemError(f"resume: {out} holds no calibration to resume (no manifest.json)")
        check_resumable(load_calibration(out), config, out)
        manifest = read_json(manifest_path)
    else:
        if manifest_path.exists():
            raise DemError(f"{out} already holds a calibration: use `resume`, or another `output`")
        out.mkdir(parents=True, exist_ok=True)
        write_json(
            {
                "inputs": config.inputs(),
                "lammps_version": lammps_version(),
                **config.contact,
                **(config.rolling or {}),
            },
            out / "config.json",
        )
        manifest = {"cases": {}}
        write_json(manifest, manifest_path)
    cases = config.cases()
    total = sum(config.strain_budget(i) for _, i in cases)
    done_total = sum(
        len(manifest["cases"].get(case_name(p, i), {}).get("segments", [])) * config.strain_segment
        for p, i in cases
    )
    started_at = done_total
    results = []
    previous: dict[float, Path] = {}
    for p, i in cases:
        name = case_name(p, i)
        directory = out / "cases" / name
        directory.mkdir(parents=True, exist_ok=True)
        state = manifest["cases"].setdefault(name, {"prepared": False, "segments": []})
        _discard_unfinished(directory, len(state["segments"]))
        if not state["prepared"]:
            if p in previous:  # start from the last state of the faster case
                state["start"] = f"{previous[p].parent.name}/{previous[p].name}"
                (directory / "start.restart").write_bytes(previous[p].read_bytes())
            else:
                seed = config.packing_seed(p)
                _write_text(directory / "data.initial", initial_configuration(config, seed))
                _write_text(directory / "prepare.in", preparation_deck(config, p, "start.restart"))
                run_lammps(directory / "prepare.in", directory, ranks, log="log.prepare")
            state["prepared"] = True
            write_json(manifest, manifest_path)
        steps = config.segment_steps(p, i)
        while not _case_finished(directory, config, p, i, len(state["segments"])):
            k = len(state["segments"]) + 1
            restart_in = "start.restart" if k == 1 else f"segment.{k - 1}.restart"
            deck = f"segment.{k}.in"
            _write_text(
                directory / deck,
                segment_deck(config, p, i, restart_in, f"segment.{k}.restart", k),
            )
            base = done_total

            def on_line(line: str, base: float = base, steps: int = steps) -> None:
                match = THERMO_LINE.match(line)
                if match and progress is not None:
                    done = base + int(match.group(1)) / steps * config.strain_segment
                    progress(done, total, started_at)

            run_lammps(directory / deck, directory, ranks, log=f"log.segment.{k}", on_line=on_line)
            state["segments"].append(k)
            write_json(manifest, manifest_path)
            done_total += config.strain_segment
        segments = len(state["segments"])
        result = collect_case(directory, config, p, i, segments)
        write_json(result.as_dict(), directory / "result.json")
        results.append(result)
        previous[p] = directory / f"segment.{segments}.restart"
    return results


def _discard_unfinished(directory: Path, done: int) -> None:
    """Remove what a killed segment wrote after the last finished one."""
    for path in directory.glob("*.txt"):
        match = re.fullmatch(r"\w+\.(\d+)\.txt", path.name)
        if match and int(match.group(1)) > done:
            path.unlink()
