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


def test_command_line_benchmark_smoke(capsys):
    """The start-up benchmark runs each command once and reports the two ratios."""
    path = BENCH.parent / "bench_command_line.py"
    spec = importlib.util.spec_from_file_location("bench_command_line", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    times = module.main(["--smoke"])
    assert set(times) >= {"dilatancy --version", "dilatancy plane-shear", "solve_over_imports"}
    assert all(t > 0 for t in times.values())
    out = capsys.readouterr().out
    assert "goal < 0.15 s" in out and "goal < 1.5" in out


def test_couette_cell_benchmark_smoke(capsys):
    """The Couette-cell benchmark solves a 4-element cell and prints its time lines."""
    import pytest

    pytest.importorskip("ngsolve")
    path = BENCH.parent / "bench_couette_cell.py"
    spec = importlib.util.spec_from_file_location("bench_couette_cell", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    total = module.main(["--smoke"])
    out = capsys.readouterr().out
    assert total > 0 and "Newton steps: " in out and "linear solves" in out
    assert out.strip().splitlines()[-1].startswith("total_seconds: ")
    assert "(goal < 60 s)" in out
    total = module.main(["--smoke", "--secondary-flow"])
    out = capsys.readouterr().out
    assert "secondary flow, frictionless base, 4 x 4 elements" in out
    assert "(reference < 60 s)" in out
