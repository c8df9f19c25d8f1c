"""Run the mutation test of the model's equations and print its score (``make mutants``).

The files mutated and the tests run are configured in ``[tool.mutmut]`` of
``pyproject.toml``; :data:`SELECTION` narrows the two flow modules to the functions that
state the flows' reduced equations (the volume-fraction conditions, the balances and the
slip conditions), leaving out their validation and the starting guesses of Newton's
method.  ``docs/mutants.md`` describes the set-up and lists the surviving mutants that are
equivalent.

The script starts ``mutmut run`` on :data:`SELECTION` (from a clean ``mutants/`` unless
``--keep`` is given), reads the verdicts back with ``mutmut results --all true`` and prints
them by module, the mutants not killed by name (``mutmut show NAME`` prints one's diff) and
the score: killed / total and the percentage.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import shutil
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The flows' functions that state their reduced equations, in both flow modules.
FLOW_FUNCTIONS = (
    "volume_fraction_conditions",
    "critical_pressure",
    "critical_pressure_field",
    "constant_phi_fields",
    "shear_stress_profile",
    "velocity_from_shape",
)
#: The mutants tested, as ``fnmatch`` patterns of mutmut's mutant names
#: (``module.xǁClassǁmethod__mutmut_N``, ``module.x_function__mutmut_N``).
SELECTION = (
    "dilatancy.rheology.*",
    *(
        f"dilatancy.flows.{module}.xǁ{cls}ǁ{function}__mutmut_*"
        for module, cls in (("plane_shear", "PlaneShear"), ("annular_shear", "AnnularShear"))
        for function in FLOW_FUNCTIONS
    ),
)
#: What mutmut prints before it lists every mutant it was given by name.
_LISTING = "Mutant results\n--------------"
#: The statuses counted as killed: a test failed, or the mutant ran past its time limit.
DETECTED = ("killed", "timeout")


def mutmut(*args: str) -> subprocess.CompletedProcess[str]:
    """Run ``python -m mutmut ARGS`` in the repository root with this interpreter.

    Parameters
    ----------
    *args : str
        The mutmut command and its options, e.g. ``"results", "--all", "true"``.

    Returns
    -------
    subprocess.CompletedProcess
        The finished process, its standard output captured as text; raises
        :class:`subprocess.CalledProcessError` if mutmut exits with an error.
    """
    return subprocess.run(
        [sys.executable, "-m", "mutmut", *args],
        cwd=ROOT,
        check=True,
        text=True,
        stdout=subprocess.PIPE,
    )


def run_selection(patterns: tuple[str, ...], max_children: int) -> int:
    """``mutmut run`` on the mutants matching ``patterns``, its output passed through up to
    (not including) the listing of every such mutant that it prints at the end.

    Parameters
    ----------
    patterns : tuple of str
        ``fnmatch`` patterns of mutant names, as in :data:`SELECTION`.
    max_children : int
        Mutants tested at once.

    Returns
    -------
    int
        mutmut's exit status.
    """
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(max_children)]
    process = subprocess.Popen([*command, *patterns], cwd=ROOT, stdout=subprocess.PIPE)
    assert process.stdout is not None
    tail, listing = b"", _LISTING.encode()
    while chunk := process.stdout.read1(4096):
        text = tail + chunk
        if listing in text:
            sys.stdout.buffer.write(text[len(tail) : text.index(listing)])
            sys.stdout.buffer.flush()
            process.stdout.read()  # the listing: summarised below instead
            break
        # hold back what could be the start of the listing
        keep = min(len(text), len(listing) - 1)
        sys.stdout.buffer.write(text[len(tail) : len(text) - keep])
        sys.stdout.buffer.flush()
        tail = text[len(text) - keep :]
    else:
        sys.stdout.buffer.write(tail)
    return process.wait()


def parse_results(text: str) -> dict[str, str]:
    """The verdict of each mutant from the output of ``mutmut results --all true``.

    Parameters
    ----------
    text : str
        Lines ``    NAME: STATUS``, ``NAME`` such as
        ``dilatancy.rheology.local.x_yield_shape__mutmut_3``.

    Returns
    -------
    dict of str to str
        ``STATUS`` (``killed``, ``survived``, ``no tests``, ``timeout``, ...) by ``NAME``.
    """
    verdicts = {}
    for line in text.splitlines():
        name, sep, status = line.strip().rpartition(": ")
        if sep and "__mutmut_" in name:
            verdicts[name] = status
    return verdicts


def module_of(name: str) -> str:
    """The module a mutant lives in: ``NAME`` up to the mangled function name."""
    return name.rpartition(".")[0]


def summary(verdicts: dict[str, str]) -> str:
    """Counts by module and status, the survivors, and the score, as printable text.

    Parameters
    ----------
    verdicts : dict of str to str
        As returned by :func:`parse_results`.

    Returns
    -------
    str
        The report; its last line is ``score: K killed / N mutants = P%`` where ``K``
        counts the statuses in :data:`DETECTED`.
    """
    by_module: dict[str, Counter[str]] = defaultdict(Counter)
    for name, status in verdicts.items():
        by_module[module_of(name)][status] += 1
    statuses = sorted({s for c in by_module.values() for s in c}, key=lambda s: (s != "killed", s))
    width = max(len(m) for m in by_module) if by_module else 6
    lines = [f"{'module':<{width}}  " + "  ".join(f"{s:>9}" for s in statuses)]
    for module in sorted(by_module):
        counts = by_module[module]
        lines.append(f"{module:<{width}}  " + "  ".join(f"{counts[s]:>9}" for s in statuses))
    undetected = sorted(n for n, s in verdicts.items() if s not in DETECTED)
    if undetected:
        lines.append("")
        lines.append(f"not killed ({len(undetected)}; `mutmut show NAME` prints the change):")
        lines.extend(f"  {name}: {verdicts[name]}" for name in undetected)
    total = len(verdicts)
    killed = sum(s in DETECTED for s in verdicts.values())
    percent = 100.0 * killed / total if total else 0.0
    lines.append("")
    lines.append(f"score: {killed} killed / {total} mutants = {percent:.1f}%")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the mutation test (unless ``--summary-only``) and print the summary.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0, or mutmut's exit status if the run itself failed (a failing clean run of the
        tests, say).  The score does not set it: surviving mutants are for reading.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--max-children",
        type=int,
        default=os.cpu_count() or 1,
        help="mutants tested at once (default: the number of cores)",
    )
    parser.add_argument(
        "--keep",
        action="store_true",
        help="keep mutants/ from an earlier run: retest only what changed",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="PATTERN",
        help="test only the mutants matching these patterns (of SELECTION), e.g. after a "
        "new test: 'dilatancy.rheology.local.*' (implies --keep)",
    )
    parser.add_argument(
        "--summary-only", action="store_true", help="summarise the last run without running"
    )
    args = parser.parse_args(argv)
    start = time.monotonic()
    if not args.summary_only:
        if not (args.keep or args.only):
            shutil.rmtree(ROOT / "mutants", ignore_errors=True)
        status = run_selection(tuple(args.only or SELECTION), args.max_children)
        if status != 0:
            return status
    verdicts = {
        name: status
        for name, status in parse_results(mutmut("results", "--all", "true").stdout).items()
        if any(fnmatch.fnmatchcase(name, pattern) for pattern in SELECTION)
    }
    print()
    print(summary(verdicts))
    if not args.summary_only:
        print(f"run time: {(time.monotonic() - start) / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
