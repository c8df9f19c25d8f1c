"""The speed benchmark runs (as a smoke: one case, one repeat; no timing assertion)."""

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_steady_shear.py"


def test_benchmark_smoke(capsys):
    spec = importlib.util.spec_from_file_location("bench_steady_shear", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--smoke"]) == 0  # both solvers meet the tolerance and agree
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("speedup_vs_solve_bvp: ")
    float(lines[-1].split(": ")[1])
