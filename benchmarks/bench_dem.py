"""Benchmark: DEM cost in atom-steps per second, serial and on 2 MPI ranks, through
dilatancy's runner and through plain LAMMPS (``lmp -in``) on the same input deck.

The cell is the ``quick`` preset's (L = D = 10, W = 40, ~4.6k atoms), prepared once; each
measurement runs the same shear segment of ``--steps`` steps from the same restart.

    python benchmarks/bench_dem.py [--steps 5000] [--preset quick]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dilatancy.dem import deck, preset
from dilatancy.dem.lammps import _environment, _mpiexec, lammps_binary, run_lammps


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args(argv)
    config = preset(args.preset)
    atoms = config.particles + 2 * config.wall_atoms
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        (out / "raw").mkdir()
        (out / "data.initial").write_text(deck.initial_configuration(config))
        (out / "setup.in").write_text(deck.setup_deck(config, "data.initial", "prepared.restart"))
        start = time.perf_counter()
        run_lammps(out / "setup.in", out, ranks=2, log="log.setup")
        print(f"preparation of {atoms} atoms: {time.perf_counter() - start:.1f} s (2 ranks)")
        segment = deck.segment_deck(config, "prepared.restart", "after.restart", "walls.txt", "raw")
        segment = segment.replace(f"run {config.segment_steps}", f"run {args.steps}")
        (out / "segment.in").write_text(segment)
        print(f"{'driver':12s} {'ranks':>5s} {'wall [s]':>9s} {'Matom-step/s':>13s}")
        for ranks in (1, 2):
            for driver in ("dilatancy", "plain lmp"):
                start = time.perf_counter()
                if driver == "dilatancy":
                    run_lammps(out / "segment.in", out, ranks=ranks, log="log.bench")
                else:
                    command = [
                        str(lammps_binary()),
                        "-in",
                        "segment.in",
                        "-log",
                        "log.plain",
                        "-nocite",
                        "-screen",
                        "none",
                    ]
                    if ranks > 1:
                        command = [_mpiexec(), "-n", str(ranks), *command]
                    subprocess.run(command, cwd=out, env=_environment(), check=True)
                seconds = time.perf_counter() - start
                rate = atoms * args.steps / seconds / 1e6
                print(f"{driver:12s} {ranks:5d} {seconds:9.2f} {rate:13.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
