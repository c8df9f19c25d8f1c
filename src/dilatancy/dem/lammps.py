"""Locating and running the LAMMPS build from PyPI (the ``dem`` extra: ``pip install -e
'.[dem]'`` in the dilatancy clone).

The wheel's ``lmp`` binary needs ``libmpi.so.12`` from the ``mpich`` wheel, which sits in
the environment's ``lib/`` and not on the loader path: it is added to
``LD_LIBRARY_PATH`` of the child process here.  Runs on ``N > 1`` ranks use the
``mpiexec`` of the same environment.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterable
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import DilatancyError, named

__all__ = [
    "DemError",
    "check_resumable",
    "lammps_binary",
    "lammps_version",
    "read_time_averages",
    "run_lammps",
]


class DemError(DilatancyError):
    """A DEM run that cannot start or that LAMMPS aborted."""


def lammps_binary() -> Path:
    """The ``lmp`` executable shipped in the ``lammps`` wheel."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        raise DemError("LAMMPS is not installed: pip install -e '.[dem]' in the dilatancy clone")
    binary = Path(spec.origin).parent / "lmp"
    if not binary.exists():
        raise DemError(f"the lammps package has no lmp executable at {binary}")
    return binary


def _mpi_library_dir() -> Path | None:
    try:
        for file in importlib.metadata.files("mpich") or []:
            if "libmpi.so" in str(file):
                return Path(file.locate()).parent
    except importlib.metadata.PackageNotFoundError:
        pass
    candidate = Path(sys.prefix) / "lib"
    return candidate if (candidate / "libmpi.so.12").exists() else None


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    lib = _mpi_library_dir()
    if lib is not None:
        env["LD_LIBRARY_PATH"] = ":".join(p for p in (env.get("LD_LIBRARY_PATH"), str(lib)) if p)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def _mpiexec() -> str:
    local = Path(sys.prefix) / "bin" / "mpiexec"
    found = str(local) if local.exists() else shutil.which("mpiexec")
    if found is None:
        raise DemError("no mpiexec for np > 1: pip install -e '.[dem]' in the dilatancy clone")
    return found


def lammps_version() -> str:
    """The LAMMPS version, e.g. ``LAMMPS 22 Jul 2025 - Update 4``."""
    proc = subprocess.run(
        [str(lammps_binary()), "-h"],
        capture_output=True,
        text=True,
        env=_environment(),
        check=False,
    )
    match = re.search(r"Parallel Simulator - (.+)", proc.stdout)
    return f"LAMMPS {match.group(1).strip()}" if match else "unknown"


def run_lammps(
    deck: Path,
    cwd: Path,
    ranks: int = 1,
    log: str = "log.lammps",
    on_line: Callable[[str], None] | None = None,
) -> None:
    """Run ``deck`` in ``cwd`` on ``ranks`` MPI ranks; raise :class:`DemError` on failure.

    Every line LAMMPS prints goes to ``on_line`` (for progress) and to ``<log>.screen``.
    """
    if ranks < 1:
        raise DemError(f"np must be >= 1, got {ranks}")
    command = [str(lammps_binary()), "-in", deck.name, "-log", log, "-nocite"]
    if ranks > 1:
        command = [_mpiexec(), "-n", str(ranks), *command]
    tail: list[str] = []
    with (
        open(cwd / f"{log}.screen", "w", encoding="utf-8") as screen,
        subprocess.Popen(
            command,
            cwd=cwd,
            env=_environment(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
        ) as proc,
    ):
        assert proc.stdout is not None
        try:
            for line in proc.stdout:
                screen.write(line)
                tail = [*tail[-20:], line.rstrip()]
                if on_line is not None:
                    on_line(line)
            code = proc.wait()
        except BaseException:  # interrupted: stop LAMMPS too, never leave it running
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
    if code != 0:
        errors = [t for t in tail if "ERROR" in t]
        message = errors[-1] if errors else (tail[-1] if tail else "no output")
        raise DemError(f"LAMMPS failed (exit {code}) on {deck.name}: {message}")


def read_time_averages(paths: Iterable[Path]) -> dict[int, NDArray[np.float64]]:
    """Rows of ``fix ave/time`` output files, keyed by time step (later files win).

    Each data row is ``step value ...``; comment lines (``#``) and blank lines are skipped.
    """
    rows: dict[int, NDArray[np.float64]] = {}
    for path in paths:
        for number, line in enumerate(Path(path).read_text().splitlines(), start=1):
            if line.startswith("#") or not line.strip():
                continue
            try:
                values = np.array(line.split(), dtype=float)
            except ValueError:
                raise DemError(f"{path}: line {number} is not numeric: {line[:60]!r}") from None
            rows[int(values[0])] = values[1:]
    return rows


def check_resumable(saved: Any, requested: Any, directory: Path) -> None:
    """Refuse to resume a run with other inputs, naming each option that differs."""
    if saved == requested:
        return
    differ = []
    for f in fields(saved):
        old, new = getattr(saved, f.name), getattr(requested, f.name)
        if old != new:
            differ.append(f"{named(f.name)} {old!r} (asked {new!r})")
    raise DemError(f"resume: the run in {directory} has other options: {'; '.join(differ)}")
