"""Redraw the ``calibration.png`` of a committed calibration with today's plotting code,
from its committed data and with the closure forms its ``closure.toml`` records.

Usage (from the repository root)::

    .venv/bin/python docs/validation/calibration_figure.py calibration_2d

``dem fit-closure`` is run again on the runs the calibration names (its ``sources``, or
the committed directory itself when it is one run's record) into a scratch directory,
fitting only the forms of the committed ``[fits]`` (a closure written before a form
existed was chosen among the others).  Every number the committed ``closure.toml`` holds
must come back (as ``validate.py`` compares them; keys added to the file since are left
out), else nothing is written and the exit status is 1.  The line printed last says which
form today's ``fit-closure``, with every form, would choose.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import validate


def _shared(new: Any, old: Any) -> tuple[Any, Any]:
    """``new`` and ``old`` cut to the keys both have, at every depth."""
    if isinstance(new, dict) and isinstance(old, dict):
        keys = [k for k in old if k in new]
        pairs = {k: _shared(new[k], old[k]) for k in keys}
        return {k: a for k, (a, _) in pairs.items()}, {k: b for k, (_, b) in pairs.items()}
    if isinstance(new, list) and isinstance(old, list) and len(new) == len(old):
        pairs = [_shared(a, b) for a, b in zip(new, old, strict=True)]
        return [a for a, _ in pairs], [b for _, b in pairs]
    return new, old


def redraw(name: str) -> int:
    """Refit ``docs/data/<name>`` with its recorded forms; on agreement, copy the figure."""
    from dilatancy.dem.calibration import pooling

    committed = validate.DATA / name
    closure = tomllib.loads((committed / "closure.toml").read_text())
    record = tomllib.loads((committed / "calibration.toml").read_text())["calibration"]
    sources = [validate.ROOT / s for s in record.get("sources", [])] or [committed]
    recorded = tuple(form for form in pooling.CLOSURE_PREFERENCE if form in closure["fits"])
    with tempfile.TemporaryDirectory(prefix="dilatancy-calibration-") as tmp:
        every_form = pooling.pool_calibrations(sources, Path(tmp) / "every")["closure"]["form"]
        preference = pooling.CLOSURE_PREFERENCE
        pooling.CLOSURE_PREFERENCE = recorded
        try:
            out = Path(tmp) / "recorded"
            pooling.pool_calibrations(sources, out)
        finally:
            pooling.CLOSURE_PREFERENCE = preference
        new, old = _shared(tomllib.loads((out / "closure.toml").read_text()), closure)
        problems = validate.differences(new, old, out)
        if problems:
            print(f"DIFFERS docs/data/{name}/closure.toml: {'; '.join(problems[:3])}")
            return 1
        shutil.copy2(out / "calibration.png", committed / "calibration.png")
    print(
        f"redrawn docs/data/{name}/calibration.png: the refit with {', '.join(recorded)} "
        f"gives the committed closure ({closure['closure']['form']})"
    )
    print(f"        fit-closure with every form would choose {every_form}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="+", help="calibration directories under docs/data")
    args = parser.parse_args(argv)
    return max(redraw(name) for name in args.names)


if __name__ == "__main__":
    sys.exit(main())
