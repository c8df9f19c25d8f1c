"""Benchmark: the default Couette cell (dilatancy couette-cell), against the goal of a minute.

The documented cell of docs/couette_cell.md (prototype (c) of MODEL.md 10.7): ``R_i = 20``,
``R_o = 60``, ``H = 40``, ``K = 1.65``, ``mu_w/mu = 0.33``, ``ell = 10``, uniform
``phi = 0.6`` under gravity below a lid loaded with ``N = 23``, a rigid base, at the
command's defaults (16 elements across the gap, order 3).  Prints the wall time of the
solve, the Newton steps and the time per step, and where the time went (the linear solves,
a SuperLU factorisation each; the assembly of the linearisation and the residuals; the rest),
against the goal of 60 s on 2 cores.  ``--resolution`` and ``--order`` change the mesh; ``--smoke``
solves a 4-element cell once (the test suite runs that).  ``--secondary-flow`` times the
small cell of the secondary flow instead (docs/couette_cell.md: ``H = 20``, variable phi
with ``phi_0 = 0.58``, a frictionless base, 8 elements across the gap by default): the
coupled system of 17 fields, for which the minute is not a goal but a reference.

    python benchmarks/bench_couette_cell.py [--resolution 16] [--order 3] [--smoke]
        [--secondary-flow]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

GOAL_SECONDS = 60.0
#: The label of the linear solves inside Newton's steps.
NEWTON_SOLVES = "linear solves (SuperLU factorisations)"


def default_cell() -> Any:
    from dilatancy.fem import CouetteCell

    return CouetteCell(
        20.0, 60.0, 40.0, slip=1.65, friction_ratio=0.33, wall_phi=0.6, constant_phi=True,
        normal_stress=23.0, base="rigid",
    )  # fmt: skip


def secondary_flow_cell() -> Any:
    from dilatancy.fem import CouetteCell

    return CouetteCell(
        20.0, 60.0, 20.0, slip=1.65, friction_ratio=0.33, wall_phi=0.58, normal_stress=23.0,
        base="frictionless", outer_slip=0.0,
    )  # fmt: skip


class _Timed:
    """Wall time spent in a few NGSolve and SuperLU calls, by wrapping them for one solve."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, owner: Any, name: str, label: str, labels: dict[str, str] | None = None) -> None:
        """Time ``owner.name`` under ``label``, or under ``labels[caller]`` when called
        from a function of that name (the tangent predictor solves outside Newton's
        steps)."""
        original = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            caller = sys._getframe(1).f_code.co_name
            key = (labels or {}).get(caller, label)
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds[key] = self.seconds.get(key, 0.0) + time.perf_counter() - start
                self.calls[key] = self.calls.get(key, 0) + 1

        setattr(owner, name, timed)
        self._undo.append((owner, name, original))

    def __enter__(self) -> _Timed:
        import dilatancy.fem.newton as newton

        self._undo: list[tuple[Any, str, Any]] = []
        self.wrap(
            newton,
            "_solve_linearised",
            NEWTON_SOLVES,
            {"predict": "linear solves of the tangent predictor (outside Newton's steps)"},
        )
        return self

    def __exit__(self, *exc: object) -> None:
        for owner, name, original in reversed(self._undo):
            setattr(owner, name, original)


def main(argv: Sequence[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=None)
    parser.add_argument("--order", type=int, default=3)
    parser.add_argument("--smoke", action="store_true", help="a 4-element cell, once")
    parser.add_argument(
        "--secondary-flow", action="store_true", help="the small cell of the secondary flow"
    )
    args = parser.parse_args(argv)
    default = 8 if args.secondary_flow else 16
    resolution = 4 if args.smoke else (args.resolution or default)
    return run(resolution, args.order, args.secondary_flow)


def run(resolution: int, order: int, secondary_flow: bool = False) -> float:
    """One solve of the default cell (or the secondary flow's), its time lines printed; its
    wall time."""
    from dilatancy.fem import solve_couette_cell

    case = secondary_flow_cell() if secondary_flow else default_cell()
    with _Timed() as timed:
        start = time.perf_counter()
        solution = solve_couette_cell(case, resolution=resolution, order=order)
        total = time.perf_counter() - start
    steps = solution.newton_steps()
    in_steps = sum(h["seconds"] for h in solution.history)
    per_step = in_steps / steps
    info = solution.mesh_info
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    kind = "secondary flow, frictionless base" if secondary_flow else "rigid base"
    print(
        f"couette cell, {kind}, {info['elements_r']} x {info['elements_z']} elements of "
        f"order {info['order']}, {info['ndof']} dofs (load average {load:.1f} on "
        f"{os.cpu_count()} cores)"
    )
    print(f"  Newton steps: {steps}, {per_step:.2f} s per step")
    for label, seconds in timed.seconds.items():
        print(f"  {label}: {timed.calls[label]}, {seconds:.1f} s")
    linear = timed.seconds.get(NEWTON_SOLVES, 0.0)
    print(f"  assembly of the linearisation and residuals: {in_steps - linear:.1f} s")
    print(f"  outside Newton's steps (mesh, spaces, traction): {total - in_steps:.1f} s")
    goal = "reference" if secondary_flow else "goal"
    print(f"total_seconds: {total:.1f} ({goal} < {GOAL_SECONDS:g} s)")
    return total


if __name__ == "__main__":
    main()
