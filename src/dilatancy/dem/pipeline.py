"""Segmented, resumable DEM runs, and the export of a run for a cluster.

A run directory holds ``config.json`` (every input, the LAMMPS version), the data file,
the decks, ``restart/`` (a restart file after the preparation and after every shear
segment), ``raw/`` (particle dumps), ``walls.<k>.txt`` (wall forces of segment k) and
``manifest.json`` (the finished stages, written atomically after each).  A killed run is
resumed from the last finished segment: what was sampled before it is kept, what the
unfinished segment wrote is discarded.  Shear goes on in segments until the steady-state
detector has found a steady start and ``strain_average`` more strain units are done (or
``strain_steady + strain_average`` in all); then :func:`~dilatancy.dem.collect.collect`
writes the profiles.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple, TextIO

from dilatancy.dem import annular, deck
from dilatancy.dem.annular import DemAnnularShear
from dilatancy.dem.annular_collect import (
    load_annular_config,
    read_annular_samples,
    steady_annular_sample,
)
from dilatancy.dem.collect import collect, load_config, read_samples, steady_sample
from dilatancy.dem.config import DemPlaneShear
from dilatancy.dem.lammps import DemError, check_resumable, lammps_version, run_lammps
from dilatancy.io import atomic_write, read_json, write_json
from dilatancy.progress import ProgressBar

__all__ = ["DemProgress", "export_run", "run_annular_shear", "run_plane_shear", "run_shear"]

Progress = Callable[[float, float, float], None]
DemShear = DemPlaneShear | DemAnnularShear


class _Flow(NamedTuple):
    """What differs between the flows a run directory can hold."""

    name: str  # "plane-shear" or "annular-shear", recorded in config.json
    deck_name: str  # the one-deck input of an exported run
    initial_configuration: Callable[[Any], str]
    setup_deck: Callable[[Any, str, str], str]
    segment_deck: Callable[[Any, str, str, str, str], str]
    single_run_deck: Callable[[Any, int], str]
    load_config: Callable[[Path], Any]
    is_steady: Callable[[Path, Any], bool]


def _plane_steady(out: Path, config: DemPlaneShear) -> bool:
    return steady_sample(read_samples(out, config), config) is not None


def _annular_steady(out: Path, config: DemAnnularShear) -> bool:
    return steady_annular_sample(read_annular_samples(out, config), config) is not None


PLANE = _Flow(
    "plane-shear",
    "in.plane_shear",
    deck.initial_configuration,
    deck.setup_deck,
    deck.segment_deck,
    deck.single_run_deck,
    load_config,
    _plane_steady,
)
ANNULAR = _Flow(
    "annular-shear",
    "in.annular_shear",
    annular.initial_configuration,
    annular.setup_deck,
    annular.segment_deck,
    annular.single_run_deck,
    load_annular_config,
    _annular_steady,
)


def _flow(config: DemShear) -> _Flow:
    return ANNULAR if isinstance(config, DemAnnularShear) else PLANE


class DemProgress(ProgressBar):
    """A DEM run's progress, ``progress(done, total, started_at)`` in strain units: the
    strain done of the planned total, and the ETA from the rate since ``started_at``
    (where a resumed run started)."""

    def __init__(self, stream: TextIO | None = None) -> None:
        super().__init__("DEM", stream)

    def __call__(self, done: float, total: float, started_at: float) -> None:
        elapsed = self.elapsed()
        rate = (done - started_at) / elapsed if elapsed > 0 else 0.0
        # No rate yet (the first segment of a run, or of a resumed one): no estimate.
        eta = f"{(total - done) / rate / 60:6.1f}" if rate > 0 else "    --"
        fraction = done / total if total > 0 else 1.0
        self.update(fraction, f"strain {done:6.2f}/{total:.2f}  ETA {eta} min")


def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _config_record(config: DemShear) -> dict[str, Any]:
    derived = {
        "particles": config.particles,
        "wall_atoms" if isinstance(config, DemAnnularShear) else "wall_atoms_each": (
            config.wall_atoms
        ),
        "wall_speed": config.wall_speed,
        "shear_rate_nominal": config.shear_rate,
        "working_pressure": config.pressure,
        "steps_per_strain": config.steps_per_strain,
        "sample_interval": config.sample_interval,
        "segment_steps": config.segment_steps,
        **config.contact,
        **(config.rolling or {}),
    }
    record = {"inputs": config.inputs(), "derived": derived, "lammps_version": lammps_version()}
    if isinstance(config, DemAnnularShear):
        derived["rotation_period"] = config.rotation_period
        record = {"flow": ANNULAR.name, **record}
    return record


def _prepare_directory(config: DemShear, out: Path, resume: bool) -> dict[str, Any]:
    manifest_path = out / "manifest.json"
    flow = _flow(config)
    if resume:
        if not manifest_path.exists():
            raise DemError(f"resume: {out} holds no run to resume (no manifest.json)")
        saved = read_json(out / "config.json").get("flow", PLANE.name)
        if saved != flow.name:
            raise DemError(f"resume: {out} holds a run of {saved}, not of {flow.name}")
        check_resumable(flow.load_config(out), config, out)
        return read_json(manifest_path)
    if manifest_path.exists():
        raise DemError(f"{out} already holds a run: use `resume`, or another `output`")
    for sub in ("raw", "restart"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    write_json(_config_record(config), out / "config.json")
    _write_text(out / "data.initial", flow.initial_configuration(config))
    manifest = {"prepared": False, "segments": []}
    write_json(manifest, manifest_path)
    return manifest


def _discard_unfinished(out: Path, manifest: dict[str, Any], config: DemShear) -> None:
    """Remove what a killed segment wrote after the last finished one."""
    done = len(manifest["segments"])
    last_step = done * config.segment_steps
    for path in (out / "raw").glob("dump.*.txt"):
        match = re.fullmatch(r"dump\.(\d+)\.txt", path.name)
        if match and int(match.group(1)) > last_step:
            path.unlink()
    for path in out.glob("walls.*.txt"):
        match = re.fullmatch(r"walls\.(\d+)\.txt", path.name)
        if match and int(match.group(1)) > done:
            path.unlink()


def _finished(out: Path, config: DemShear, strain: float) -> bool:
    """Steady for ``strain_average`` strain units, or the strain budget is spent.

    A segment is a whole number of sample intervals, so its strain falls short of
    ``strain_segment`` by up to one interval: the budget is spent when less than half a
    segment of it is left (not when the rounded sum reaches it, which could run one
    segment too many).
    """
    per_segment = config.segment_steps / config.steps_per_strain
    if strain >= config.strain_steady + config.strain_average - 0.5 * per_segment:
        return True
    try:
        return _flow(config).is_steady(out, config)  # steady over strain_average units
    except DemError:
        return False


def run_shear(
    config: DemShear,
    output: str | Path,
    ranks: int = 1,
    resume: bool = False,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Run (or resume) a DEM plane- or annular-shear simulation in ``output`` and collect
    its profiles.

    Returns the summary written to ``summary.json``.
    """
    out = Path(output)
    flow = _flow(config)
    manifest = _prepare_directory(config, out, resume)
    manifest_path = out / "manifest.json"
    _discard_unfinished(out, manifest, config)
    per_segment = config.segment_steps / config.steps_per_strain
    planned = config.strain_steady + config.strain_average
    done_strain = len(manifest["segments"]) * per_segment
    started_at = done_strain

    def report(step: int) -> None:
        if progress is not None:
            progress(min(step / config.steps_per_strain, planned), planned, started_at)

    if not manifest["prepared"]:
        _write_text(
            out / "setup.in",
            flow.setup_deck(config, "data.initial", "restart/prepared.restart"),
        )
        run_lammps(out / "setup.in", out, ranks, log="log.setup")
        manifest["prepared"] = True
        write_json(manifest, manifest_path)
    report(int(done_strain * config.steps_per_strain))
    thermo = re.compile(r"^\s*(\d+)\s+[-0-9.eE+]+")
    while not _finished(out, config, done_strain):
        k = len(manifest["segments"]) + 1
        restart_in = "restart/prepared.restart" if k == 1 else f"restart/segment.{k - 1}.restart"
        name = f"segment.{k}.in"
        _write_text(
            out / name,
            flow.segment_deck(
                config, restart_in, f"restart/segment.{k}.restart", f"walls.{k}.txt", "raw"
            ),
        )

        def on_line(line: str) -> None:
            match = thermo.match(line)
            if match:
                report(int(match.group(1)))

        run_lammps(out / name, out, ranks, log=f"log.segment.{k}", on_line=on_line)
        manifest["segments"].append({"segment": k, "last_step": k * config.segment_steps})
        write_json(manifest, manifest_path)
        done_strain = k * per_segment
        report(k * config.segment_steps)
    return collect(out)


#: The runner under the name of each flow (it takes either configuration).
run_plane_shear = run_shear
run_annular_shear = run_shear


JOB_SCRIPT = """#!/bin/bash
#SBATCH --job-name=dilatancy-dem
#SBATCH --ntasks={ranks}
#SBATCH --time={hours}:00:00
# DEM {flow} exported by dilatancy ({particles} particles, {segments} segments of
# {segment_steps} steps). Needs LAMMPS with the GRANULAR package, e.g.
#   pip install -e '.[dem]' in the dilatancy clone   (then lmp is the wheel's executable)
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p raw restart
srun lmp -in {deck} -log log.lammps
# Afterwards, here or on a laptop with the directory copied back:
#   dilatancy dem collect .
"""


def export_run(config: DemShear, directory: str | Path, ranks: int = 64) -> Path:
    """Write a one-deck version of the run, its data file, inputs and a SLURM job script.

    The deck prepares the packing and shears for ``strain_steady + strain_average``
    strain units in segments (a restart after each); ``dilatancy dem collect DIR`` then
    detects the steady state and writes the profiles.
    """
    out = Path(directory)
    flow = _flow(config)
    if (out / "config.json").exists():
        # Its raw output would be collected with the new inputs: refused, as a run is.
        raise DemError(f"{out} already holds a run or an export: use another `export`")
    (out / "raw").mkdir(parents=True, exist_ok=True)
    (out / "restart").mkdir(exist_ok=True)
    per_segment = config.segment_steps / config.steps_per_strain
    # As many segments as a run here takes at most (its budget is spent with less than
    # half a segment left, :func:`_finished`).
    budget = config.strain_steady + config.strain_average
    segments = max(1, math.ceil(budget / per_segment - 0.5))
    write_json(_config_record(config), out / "config.json")
    _write_text(out / "data.initial", flow.initial_configuration(config))
    _write_text(out / flow.deck_name, flow.single_run_deck(config, segments))
    walls = config.wall_atoms if flow is ANNULAR else 2 * config.wall_atoms
    atom_steps = (config.particles + walls) * segments * config.segment_steps
    hours = max(1, math.ceil(atom_steps / (ranks * 1.0e6) / 3600 * 1.5))
    job = JOB_SCRIPT.format(
        flow=flow.name.replace("-", " "),
        deck=flow.deck_name,
        ranks=ranks,
        hours=hours,
        particles=config.particles,
        segments=segments,
        segment_steps=config.segment_steps,
    )
    _write_text(out / "job.slurm", job)
    (out / "job.slurm").chmod(0o755)
    return out
