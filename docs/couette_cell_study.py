"""Mesh study of the Couette cell's secondary flow (docs/couette_cell.md, "The secondary
flow"): the small cell solved on a sequence of graded meshes by the library, one JSON line
per mesh (the output rewritten atomically after each mesh, so a study that is cut off
keeps its finished meshes and resumes after them).

Run: .venv/bin/python docs/couette_cell_study.py {frictionless|rigid} OUT.jsonl N [N ...]
     [--order K] [--height H] [--ell L] [--slip K] [--friction-ratio R]
     [--normal-stress N] [--top lid|free-surface]

(the options change the cell's fill height, non-local length, slip, wall friction ratio,
load and top; a row records them all; a free surface's row adds its elevation at the walls,
its largest and the smallest p on the top.)
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from dilatancy.fem import CouetteCell, solve_couette_cell

#: The small cell of the documentation (R_i, R_o, H in d_p; N in rho_p g d_p).
CELL = {
    "inner_radius": 20.0,
    "outer_radius": 60.0,
    "height": 20.0,
    "slip": 1.65,
    "friction_ratio": 0.33,
    "outer_slip": 0.0,
    "wall_phi": 0.58,
    "normal_stress": 23.0,
}

#: The inputs a study may change, and their values in :data:`CELL` (``ell``: the model's).
VARIED = ("height", "ell", "slip", "friction_ratio", "normal_stress", "top")
DEFAULTS = {"height": CELL["height"], "ell": 10.0, "slip": CELL["slip"],
            "friction_ratio": CELL["friction_ratio"], "normal_stress": CELL["normal_stress"],
            "top": "lid"}  # fmt: skip


def measure(base: str, resolution: int, order: int, changes: dict[str, float]) -> dict:
    """Solve the cell (with ``changes`` to :data:`CELL`) on one mesh: its measures as plain
    numbers."""
    start = time.perf_counter()
    case = CouetteCell(base=base, **{**CELL, **changes})
    solution = solve_couette_cell(case, resolution=resolution, order=order)
    lid = solution.lid_means()
    return {
        "base": base,
        "resolution": resolution,
        "order": order,
        **{name: getattr(case, name) for name in VARIED},
        **{k: solution.mesh_info[k] for k in ("elements_r", "elements_z", "ndof")},
        **solution.vortex(),
        "torque_over_mu": solution.inner_torque_total_over_mu(),
        "fixed_walls_torque_over_mu": solution.fixed_walls_torque_over_mu(),
        "mean_phi": solution.mean_phi(),
        "lid_mean_p": lid["p"],
        "lid_mean_normal_stress": lid["normal_stress"],
        "mass_defect": solution.mass_defect(),
        "newton_steps": solution.newton_steps(),
        "seconds": round(time.perf_counter() - start, 1),
        **(_surface(solution) if case.top == "free-surface" else {}),
    }


def _surface(solution) -> dict:
    """A free surface's elevation at the walls and at most, and the least p on it."""
    import numpy as np

    case = solution.case
    r = np.linspace(case.inner_radius, case.outer_radius, 401)
    h = solution.surface_elevation(r)
    return {
        "elevation_inner": float(h[0]),
        "elevation_outer": float(h[-1]),
        "elevation_max_abs": solution.surface_elevation_max_abs(),
        "top_p_min": float(np.min(solution.fields(r, np.full(r.size, case.height))["p"])),
    }


def _option(argv: list[str], name: str) -> tuple[list[str], str | None]:
    if name not in argv:
        return argv, None
    i = argv.index(name)
    return argv[:i] + argv[i + 2 :], argv[i + 1]


def main(argv: list[str]) -> None:
    argv, order_text = _option(argv, "--order")
    order = int(order_text or 3)
    changes = {}
    for name in VARIED:
        argv, value = _option(argv, "--" + name.replace("_", "-"))
        if value is not None:
            changes[name] = value if name == "top" else float(value)
    base, out, sizes = argv[0], Path(argv[1]), [int(n) for n in argv[2:]]
    wanted = tuple(changes.get(name, DEFAULTS[name]) for name in VARIED)
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            key = (row["base"], row["resolution"], row["order"])
            done.add((*key, *(row.get(name, DEFAULTS[name]) for name in VARIED)))
    for n in sizes:
        if (base, n, order, *wanted) in done:
            continue
        row = measure(base, n, order, changes)
        before = out.read_text() if out.exists() else ""
        partial = out.with_suffix(".partial")
        partial.write_text(before + json.dumps(row) + "\n")
        os.replace(partial, out)  # atomic: a study cut off keeps every finished mesh
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
