"""Benchmark: one steady solve, dilatancy's spectral solver against scipy's solve_bvp.

Both solve the figure-2 and figure-3 cases of Dsouza & Nott (2020) and three annular cells
(the member with all the shear at the inner wall, which the solve_bvp formulation states)
cold (the same starting profile, no warm start) at the same tolerance.  Each result's
accuracy is measured against a reference solve at tol = 1e-13 (max |u - u_ref| and
|phi - phi_ref| over the layer), the two are checked to agree, and the time of each is its
best over several rounds in which the solvers are timed in turn.  The last line is
``speedup_vs_solve_bvp: X``, the smallest ratio over the cases (cold solves).  For sweeps
and fits the ``warm`` column times a solve warm-started from a neighbouring case (slip 1 %
larger), for information.

    python benchmarks/bench_steady_shear.py [--tol 1e-8] [--repeats 7] [--smoke]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from dilatancy import AnnularShear, solve_steady
from dilatancy.presets import annular_cases, figure2_cases, figure3_cases
from dilatancy.reference.annular_bvp import solve_annular_with_solve_bvp
from dilatancy.reference.plane_bvp import solve_with_solve_bvp


def reference_solve(case, tol: float):
    """The solve_bvp formulation of ``case``'s flow."""
    if isinstance(case, AnnularShear):
        return solve_annular_with_solve_bvp(case, tol=tol)
    return solve_with_solve_bvp(case, tol=tol)


def best_times(functions, inners, repeats: int) -> list[float]:
    """Best over ``repeats`` rounds of the mean time of ``inner`` calls of each function, in
    seconds.  The functions are timed in turn within each round, so that a slow spell of
    the machine affects them alike (the ratio is what the benchmark reports)."""
    for function in functions:
        function()
    best = [np.inf] * len(functions)
    for _ in range(repeats):
        for i, (function, inner) in enumerate(zip(functions, inners, strict=True)):
            start = time.perf_counter()
            for _ in range(inner):
                function()
            best[i] = min(best[i], (time.perf_counter() - start) / inner)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tol", type=float, default=1e-8)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--smoke", action="store_true", help="one case, one repeat")
    args = parser.parse_args(argv)

    cases = {f"fig2 {k}": c for k, c in figure2_cases().items() if not c.constant_phi}
    cases.update({f"fig3 {k}": c for k, c in figure3_cases().items()})
    annulus = annular_cases()["annulus"]
    cases["annular R_i=20"] = annulus
    cases["annular walls differ"] = annulus.replace(outer_phi=0.575, outer_slip=0.5)
    cases["annular R_i=100"] = annulus.replace(inner_radius=100.0, outer_radius=140.0)
    if args.smoke:
        cases = dict(list(cases.items())[:1])
        args.repeats = 1
    header = (
        f"{'case':22s} {'dilatancy [ms]':>14s} {'err u':>8s} {'solve_bvp [ms]':>15s} "
        f"{'err u':>8s} {'nodes':>6s} {'ratio':>7s} {'warm [ms]':>10s}"
    )
    print(f"steady solve at tol = {args.tol:g} (errors: max |u - u_ref|, u in u_w)")
    print(header)
    print("-" * len(header))
    ratios = []
    ok = True
    for name, case in cases.items():
        y = np.linspace(*case.domain, 401)
        reference = solve_steady(case, tol=1e-13)
        ours = solve_steady(case, tol=args.tol)
        theirs = reference_solve(case, args.tol)
        u_index = theirs.names.index("u")
        err_ours = np.max(np.abs(ours.velocity(y) - reference.velocity(y)))
        err_theirs = np.max(np.abs(theirs.sol(y)[u_index] - reference.velocity(y)))
        phi_gap = np.max(np.abs(ours.phi(y) - theirs.sol(y)[0]))
        # Both must meet the tolerance they were given and agree with each other.
        ok &= err_ours <= args.tol and err_theirs <= args.tol and phi_gap <= 10 * args.tol
        neighbour = solve_steady(case.replace(slip=1.01 * case.slip), tol=args.tol)
        t_ours, t_theirs, t_warm = best_times(
            [
                lambda c=case: solve_steady(c, tol=args.tol),
                lambda c=case: reference_solve(c, args.tol),
                lambda c=case, w=neighbour: solve_steady(c, tol=args.tol, warm_start=w),
            ],
            [20, 2, 20],
            args.repeats,
        )
        ratio = t_theirs / t_ours
        ratios.append(ratio)
        print(
            f"{name:22s} {1e3 * t_ours:14.3f} {err_ours:8.1e} {1e3 * t_theirs:15.3f} "
            f"{err_theirs:8.1e} {theirs.x.size:6d} {ratio:7.1f} {1e3 * t_warm:10.3f}"
        )
    if not ok:
        print("accuracy check FAILED: a solver missed the tolerance or they disagree")
    print(f"speedup_vs_solve_bvp: {min(ratios):.1f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
