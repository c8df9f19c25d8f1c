"""Benchmark: how fast the ``dilatancy`` command starts, against the libraries it needs.

Times, as the wall time of a fresh process (best of several rounds, the commands timed in
turn within each round so that a slow spell of the machine affects them alike):

* ``python -c pass`` (the interpreter alone),
* ``python -c "import numpy, scipy.linalg"`` (what a solve cannot do without),
* ``dilatancy --version``,
* ``dilatancy plane-shear ...`` of the figure-2 case written as CSV (a 1 ms solve).

Prints each time and the ratios the project holds itself to: ``--version`` under 0.15 s,
the plane-shear command under 1.5 times the numpy + scipy.linalg import.

    python benchmarks/bench_command_line.py [--repeats 7] [--smoke]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wall_time(command: list[str]) -> float:
    """Seconds of wall time of one run of ``command`` (which must succeed)."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Run the benchmark; return the best times (s) by name and the two ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--smoke", action="store_true", help="one round (a test of the script)")
    args = parser.parse_args(argv)
    repeats = 1 if args.smoke else args.repeats
    script = shutil.which("dilatancy", path=str(Path(sys.executable).parent)) or "dilatancy"
    with tempfile.TemporaryDirectory() as scratch:
        profile = str(Path(scratch) / "profile.csv")
        commands = {
            "python -c pass": [sys.executable, "-c", "pass"],
            "import numpy, scipy.linalg": [sys.executable, "-c", "import numpy, scipy.linalg"],
            "dilatancy --version": [script, "--version"],
            "dilatancy plane-shear": [
                script, "plane-shear", "--gap", "40", "--slip", "1.65", "--friction-ratio",
                "0.33", "--wall-phi", "0.56", "--mean-phi", "0.585", "--output", profile,
            ],
        }  # fmt: skip
        best = dict.fromkeys(commands, float("inf"))
        for _ in range(repeats):
            for name, command in commands.items():
                best[name] = min(best[name], wall_time(command))
    for name, seconds in best.items():
        print(f"{name:>28s}: {seconds:.3f} s")
    ratio = best["dilatancy plane-shear"] / best["import numpy, scipy.linalg"]
    print(f"{'--version (goal < 0.15 s)':>28s}: {best['dilatancy --version']:.3f} s")
    print(f"{'plane-shear / numpy+scipy':>28s}: {ratio:.2f} (goal < 1.5)")
    return {**best, "solve_over_imports": ratio}


if __name__ == "__main__":
    main()
