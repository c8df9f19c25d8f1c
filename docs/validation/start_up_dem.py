"""The gap W(strain) of a stress-controlled DEM start-up against dilatancy start-up:
docs/unsteady.md section 8.

Usage (from the repository root)::

    .venv/bin/python docs/validation/start_up_dem.py --data docs/data/startup_dw1 \\
        [--run RUN_DIR] [--exponents 1.1,1.5,3,10,100]

With ``--run`` (a ``dilatancy dem plane-shear --stress-controlled`` directory), the gap
between the wall planes (top wall height minus the wall-sphere diameter, from the
``walls*.txt`` time averages) is written to ``DATA/gap.csv``; without it that file is read.
The model starts from the DEM's first sample (its gap and mean phi), with the closure this
project calibrated (docs/data/calibration/closure.toml), ``N = 1``, the DEM's ``I``, the
calibrated ``mu_s``, ``ell = 10``, and each yield exponent ``n``; ``DATA/model_gap.csv``
holds the model's gap at the DEM's strains for each ``n``, the markdown table on standard
output the rms difference.  With ``--run`` also ``DATA/transient.csv``: the DEM's phi and
u profiles averaged over one strain unit around strains 1, 5 and 24.5 (the samples of the
transient, binned as ``dem collect`` bins them) and the model's (the first ``n``) at the
same strains and heights.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from dilatancy.closure_file import read_closure_file
from dilatancy.dem.collect import load_config, read_samples
from dilatancy.errors import ConvergenceError
from dilatancy.flows.start_up import StartUp, solve_start_up

CLOSURE = Path("docs/data/calibration/closure.toml")
#: Windows (strain) over which the DEM's transient profiles are averaged.
WINDOWS = ((0.5, 1.5), (4.5, 5.5), (24.0, 25.0))
#: Calibrated quasi-static friction of the DEM spheres (docs/validation.md).
MU_S = 0.361
#: phi held at the walls: the DEM's outer bins at the end of the run are 0.633 (the plug at
#: the moving wall) and 0.589 (the band at the stationary wall, at the closure's phi_c);
#: the model needs values inside the closure's domain and away from phi_c, where Pi' of the
#: calibrated power law diverges: 0.61 and 0.60 (a choice, stated in the docs).
WALL_PHI, BASE_PHI = 0.61, 0.60


def read_dem_gap(run: Path) -> tuple[np.ndarray, np.ndarray]:
    config = json.loads((run / "config.json").read_text())
    steps_per_strain = config["derived"]["steps_per_strain"]
    wall = config["inputs"]["wall_diameter"]
    rows: dict[int, float] = {}
    for path in sorted(run.glob("walls*.txt")):
        for line in path.read_text().splitlines():
            if line.startswith("#") or not line.strip():
                continue
            values = line.split()
            rows[int(values[0])] = float(values[7]) - wall
    steps = np.array(sorted(rows))
    return steps / steps_per_strain, np.array([rows[s] for s in steps])


def write_transient(run: Path, path: Path, case: StartUp) -> None:
    """DEM profiles over :data:`WINDOWS` and the model's at the windows' mean strains."""
    samples = read_samples(run, load_config(run))
    centres = 0.5 * (samples.edges[1:] + samples.edges[:-1])
    picks = [(samples.strain >= a) & (samples.strain <= b) for a, b in WINDOWS]
    means = [float(samples.strain[pick].mean()) for pick in picks]
    start = float(samples.strain[0])
    model = solve_start_up(case, outputs=[m - start for m in means]).dataset
    rows = []
    for k, pick in enumerate(picks):
        at = model.isel(t=k + 1)
        phi, u = samples.phi[pick].mean(axis=0), samples.u[pick].mean(axis=0)
        model_phi = np.interp(centres, at.position, at.phi)
        model_u = np.interp(centres, at.position, at.u)
        rows += [
            (means[k], *values) for values in zip(centres, phi, u, model_phi, model_u, strict=True)
        ]
    np.savetxt(
        path,
        np.array(rows),
        delimiter=",",
        fmt="%.6f",
        comments="",
        header="strain,y,dem_phi,dem_u,model_phi,model_u",
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--run", type=Path)
    parser.add_argument("--exponents", default="1.1,1.5,3,10,100")
    args = parser.parse_args()
    gap_file = args.data / "gap.csv"
    if args.run is not None:
        strain, gap = read_dem_gap(args.run)
        np.savetxt(
            gap_file,
            np.c_[strain, gap],
            delimiter=",",
            header="strain,gap",
            comments="",
            fmt="%.6f",
        )
    data = np.loadtxt(gap_file, delimiter=",", skiprows=1)
    strain, gap = data[:, 0], data[:, 1]
    summary = json.loads((args.data / "summary.json").read_text())
    inputs = summary["inputs"]
    W0 = float(gap[0])
    phi0 = inputs["mean_phi"] * inputs["gap"] / W0  # the packing's mean at the first sample
    closure = read_closure_file(CLOSURE)
    columns, names = [strain, gap], ["strain", "dem_gap"]
    cases: list[StartUp] = []
    print("| n | model gap at strain 1 | at 5 | at 25 | rms vs DEM (d_p) |")
    print("|---|---|---|---|---|")
    for n in (float(x) for x in args.exponents.split(",")):
        case = StartUp(
            gap=W0,
            slip=1.65,
            friction_ratio=summary["bottom_wall"]["friction_ratio"] / MU_S,
            initial_phi=phi0,
            wall_phi=WALL_PHI,
            base_phi=BASE_PHI,
            normal_stress=inputs["normal_stress"],
            ell=10.0,
            friction=MU_S,
            yield_exponent=n,
            inertia_number=inputs["inertia_number"],
            strain=float(strain[-1] - strain[0]),
            closure=closure,
        )
        cases.append(case)
        try:
            solution = solve_start_up(case, outputs=strain[1:] - strain[0])
        except ConvergenceError as exc:
            print(f"| {n:g} | failed: {exc} | | | |")
            continue
        model = np.asarray(solution.dataset.W)
        rms = float(np.sqrt(np.mean((model - gap) ** 2)))
        at = [float(np.interp(s, strain, model)) for s in (1.0, 5.0, 25.0)]
        print(f"| {n:g} | {at[0]:.3f} | {at[1]:.3f} | {at[2]:.3f} | {rms:.3f} |")
        columns.append(model)
        names.append(f"model_gap_n{n:g}")
    if args.run is not None:
        write_transient(args.run, args.data / "transient.csv", cases[0])
    np.savetxt(
        args.data / "model_gap.csv",
        np.column_stack(columns),
        delimiter=",",
        header=",".join(names),
        comments="",
        fmt="%.6f",
    )


if __name__ == "__main__":
    main()
