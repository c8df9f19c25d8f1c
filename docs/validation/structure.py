"""Crystal-like spheres across the layer of plane-shear DEM runs: docs/validation.md.

Usage (from the repository root)::

    .venv/bin/python docs/validation/structure.py RUN_DIR [RUN_DIR ...] --data docs/data

For each run directory (with its ``raw/`` dumps), the last ``strain_average`` strain units
(past the first ``strain_steady``, for a run still going) are sampled (``--samples`` dumps,
evenly spaced), each flowing sphere is classified as crystal-like or not
(:func:`dilatancy.dem.structure.crystal_like`, neighbours closer than ``--cutoff`` d_p),
and the fraction of crystal-like centres and the mean ``q_6`` per bin of 2 ``d_p`` from the
moving wall plane are written to ``--data/<run>/structure.csv``; a
markdown table goes to standard output.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from dilatancy.dem.collect import load_config
from dilatancy.dem.structure import crystal_like

BIN_WIDTH = 2.0


def run_structure(run: Path, samples: int, cutoff: float) -> dict[str, np.ndarray]:
    config = load_config(run)
    dumps = {}
    for path in (run / "raw").glob("dump.*.txt"):
        match = re.fullmatch(r"dump\.(\d+)\.txt", path.name)
        if match:
            dumps[int(match.group(1))] = path
    steps = sorted(dumps)
    per_strain = config.steps_per_strain
    last = steps[-1]
    # the last strain_average units, none of the first strain_steady (a run still going)
    start = max(last - config.strain_average * per_strain, config.strain_steady * per_strain)
    window = [s for s in steps if s >= start]
    chosen = [window[int(k)] for k in np.linspace(0, len(window) - 1, samples)]
    box = np.array([config.length, 0.0, config.depth])
    edges = None
    counts = crystal = q6_sum = None
    for step in chosen:
        data = np.loadtxt(dumps[step], skiprows=9, ndmin=2)
        kind, position = data[:, 1], data[:, 3:6]
        flow = kind <= 3
        top_plane = position[kind == 5, 1].mean() - config.wall_diameter / 2
        bottom_plane = position[kind == 4, 1].mean() + config.wall_diameter / 2
        like, q6 = crystal_like(position[flow], box, (True, False, True), cutoff)
        y = top_plane - position[flow, 1]
        if edges is None:
            n = int(np.floor((top_plane - bottom_plane) / BIN_WIDTH + 1e-9))
            edges = np.arange(n + 1) * BIN_WIDTH
            counts, crystal, q6_sum = np.zeros(n), np.zeros(n), np.zeros(n)
        index = np.digitize(y, edges) - 1
        inside = (index >= 0) & (index < counts.size)
        np.add.at(counts, index[inside], 1)
        np.add.at(crystal, index[inside], like[inside])
        np.add.at(q6_sum, index[inside], q6[inside])
    assert edges is not None and counts is not None
    with np.errstate(invalid="ignore"):
        return {
            "y": 0.5 * (edges[1:] + edges[:-1]),
            "crystal_fraction": crystal / counts,
            "q6": q6_sum / counts,
            "spheres_per_sample": counts / len(chosen),
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--cutoff", type=float, default=1.35)
    args = parser.parse_args(argv)
    for run in args.runs:
        table = run_structure(run, args.samples, args.cutoff)
        out = args.data / run.name
        out.mkdir(parents=True, exist_ok=True)
        columns = list(table)
        np.savetxt(
            out / "structure.csv",
            np.column_stack([table[c] for c in columns]),
            delimiter=",",
            header=",".join(columns),
            comments="",
        )
        total = np.nansum(table["crystal_fraction"] * table["spheres_per_sample"])
        overall = total / np.nansum(table["spheres_per_sample"])
        cells = " ".join(f"{v:.2f}" for v in table["crystal_fraction"])
        sys.stdout.write(
            f"| {run.name} | {overall:.3f} | {np.nanmax(table['crystal_fraction']):.2f} "
            f"| {cells} |\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
