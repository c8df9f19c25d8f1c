"""Benchmark: the start-up of the figure-2 case to 20 strain units (dilatancy start-up).

The figure-2 walls of Dsouza & Nott (2020) (``W = 40``, ``K = 1.65``, ``mu_w/mu = 0.33``,
``phi_0 = phi_1 = 0.56``, ``ell = 10``) at a fixed gap, started from rest at
``phi = 0.585``, run to strain 20 with the defaults (48 nodes, ``I = 1e-3``,
``rtol = 1e-5``).  Reports the best wall time of a few runs, the steps, and the goal
(under 2 s); side by side, the same run with OpenBLAS's default threads, the baseline
that one BLAS thread replaced (``dilatancy.solvers.time_stepping.integrate``).

    python benchmarks/bench_start_up.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

from threadpoolctl import threadpool_limits

import dilatancy.solvers.time_stepping as time_stepping
from dilatancy.flows.start_up import StartUp, solve_start_up

GOAL_SECONDS = 2.0


def figure2_start_up() -> StartUp:
    return StartUp(
        gap=40.0, slip=1.65, friction_ratio=0.33, initial_phi=0.585, wall_phi=0.56, strain=20.0
    )


def best_time(repeats: int) -> tuple[float, object]:
    best, solution = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        solution = solve_start_up(figure2_start_up())
        best = min(best, time.perf_counter() - start)
    return best, solution


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    one_thread, solution = best_time(args.repeats)
    # Baseline: the integrator without the one-thread limit.
    limited = time_stepping.integrate
    time_stepping_integrate = time_stepping._integrate
    try:
        time_stepping.integrate = time_stepping_integrate
        import dilatancy.flows.start_up as start_up

        start_up.integrate = time_stepping_integrate
        with threadpool_limits(limits=None):
            default_threads, _ = best_time(args.repeats)
    finally:
        time_stepping.integrate = limited
        start_up.integrate = limited
    s = solution.summary()
    print(
        f"start-up figure 2 to strain 20: {s['steps']:.0f} steps ({s['rejected']:.0f} "
        f"rejected), {s['jacobians']:.0f} Jacobians, u(W/2) {s['final_mid_velocity']:.4f}, "
        f"mass drift {s['mass_drift']:.1e}"
    )
    print(f"time_default_blas_threads_s: {default_threads:.3f}")
    print(f"time_one_blas_thread_s: {one_thread:.3f}")
    print(f"speedup_one_thread: {default_threads / one_thread:.2f}")
    print(
        f"start_up_seconds: {one_thread:.3f} (goal < {GOAL_SECONDS:g} s: "
        f"{'met' if one_thread < GOAL_SECONDS else 'not met'})"
    )


if __name__ == "__main__":
    main()
