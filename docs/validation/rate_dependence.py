"""Is the sheared DEM layer quasi-static? The same plane-shear cell at several inertia
numbers, side by side: docs/validation.md, section 2(d).

Usage (from the repository root, after ``make test`` or ``make demo`` made .venv)::

    .venv/bin/python docs/validation/rate_dependence.py RUN_DIR [RUN_DIR ...] \
        --figure docs/data/rate_dependence.png

Each run directory holds a finished single ``dilatancy dem plane-shear`` run
(``profile.csv``, ``summary.json``; the committed copies under ``docs/data/`` will do, not
the pooled ones of ``dem collect``), all with the same bin width.  The model is
rate-independent, so where the DEM is in its quasi-static regime its profiles must not
change with the inertia number: the script prints, per run, the nominal and measured local
I, the flowing band (bins whose shear rate exceeds a tenth of the largest, with their width
and mean phi), the dense rest's phi, the slip at each wall and the walls' friction, and
the largest difference in ``u`` and ``phi`` between each run and the first, in units of
their combined standard errors (bins matched by their distance from the moving wall; under
stress control the gaps differ by a fraction of a bin).  With ``--figure`` it draws
``u(y)``, ``phi(y)`` and the local ``I(y)`` of every run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

#: Bins whose shear rate exceeds this fraction of the largest form the flowing band.
BAND_FRACTION = 0.1


def load(run: Path) -> dict:
    """The profile (columns of ``profile.csv``) and the summary of a DEM run."""
    data = np.genfromtxt(run / "profile.csv", delimiter=",", names=True)
    summary = json.loads((run / "summary.json").read_text())
    if "top_wall" not in summary:
        raise SystemExit(f"{run}: not a single run (a pooled one?); give the runs themselves")
    return {"name": run.name, "profile": data, "summary": summary}


def band(profile: np.ndarray) -> dict[str, float]:
    """The flowing band: bins where ``|du/dy|`` (``numpy.gradient`` over the bin centres:
    centred inside, one-sided in the end bins) exceeds :data:`BAND_FRACTION` of its
    largest value; its width is the number of such bins times the bin width, and
    ``band_from``, ``band_to`` the span they cover (one band in the runs here)."""
    y, u, phi = profile["y"], profile["u"], profile["phi"]
    rate = np.abs(np.gradient(u, y))
    flowing = rate > BAND_FRACTION * rate.max()
    width = float(np.diff(y).mean())
    return {
        "band_width": width * int(flowing.sum()),
        "band_from": float(y[flowing].min() - width / 2),
        "band_to": float(y[flowing].max() + width / 2),
        "band_phi": float(phi[flowing].mean()),
        "rest_phi": float(phi[~flowing].mean()) if (~flowing).any() else float("nan"),
        "rest_velocity_range": (float(np.ptp(u[~flowing])) if (~flowing).any() else float("nan")),
    }


def row(run: dict) -> dict[str, float]:
    s, p = run["summary"], run["profile"]
    top, bottom = s["top_wall"], s["bottom_wall"]
    out = {
        "I nominal": s["inertia_number_nominal"],
        "I local max": s["inertia_number_local_max"],
        "I local median": s["inertia_number_local_median"],
        "steady": s["steady"],
        "strain averaged": s["strain_averaged"],
        "gap": s["gap"],
        "mean phi": s["mean_phi_measured"],
        "slip moving wall": top["slip_velocity"],
        "slip fixed wall": bottom["slip_velocity"],
        "tau/N moving wall": top["friction_ratio"],
        "tau/N fixed wall": bottom["friction_ratio"],
    }
    out.update(band(p))
    return out


def difference(a: dict, b: dict, field: str) -> float:
    """Largest ``|a - b|`` of ``field`` over the bins both profiles have (the same centres
    ``y``), over the combined standard error."""
    pa, pb = a["profile"], b["profile"]
    n = min(pa.size, pb.size)
    if not np.allclose(pa["y"][:n], pb["y"][:n]):
        raise SystemExit(f"{a['name']} and {b['name']} have different bins")
    err = np.hypot(pa[f"{field}_err"][:n], pb[f"{field}_err"][:n])
    return float(np.max(np.abs(pa[field][:n] - pb[field][:n]) / err))


def plot(runs: list[dict], path: Path) -> None:
    from dilatancy.plotting import plot_dem_profiles, save_figure

    labels = {
        f"{run['name']} (I = {run['summary']['inertia_number_nominal']:g})": run["profile"]
        for run in runs
    }
    save_figure(plot_dem_profiles(labels), path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--figure", type=Path)
    args = parser.parse_args(argv)
    runs = [load(run) for run in args.runs]
    rows = {run["name"]: row(run) for run in runs}
    keys = list(next(iter(rows.values())))
    print("| quantity | " + " | ".join(rows) + " |")
    print("| --- |" + " --- |" * len(rows))
    for key in keys:
        cells = [
            f"{v:.4g}" if isinstance(v, float) else str(v) for v in (r[key] for r in rows.values())
        ]
        print(f"| {key} | " + " | ".join(cells) + " |")
    for run in runs[1:]:
        print(
            f"\n{run['name']} against {runs[0]['name']}: largest difference "
            f"{difference(run, runs[0], 'u'):.1f} standard errors in u, "
            f"{difference(run, runs[0], 'phi'):.1f} in phi"
        )
    if args.figure:
        plot(runs, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
