"""Redraw the ``calibration.png`` of a committed calibration with today's plotting code,
from its committed data, with the closure forms its ``closure.toml`` records and the one
a refit chooses, the committed closure marked as the one in use.

Usage (from the repository root)::

    .venv/bin/python docs/validation/calibration_figure.py calibration_2d

The closure is refitted as ``validate.py`` does (``dem fit-closure`` on the runs the
calibration names, or the fit ``dem calibrate`` ends with when it is one run's own
record) into a scratch directory, first with every form (which one a refit chooses),
then with the forms of the committed ``[fits]`` and that one.  Every number the
committed files hold must come back, as ``validate.py`` checks them (its known
differences printed), else nothing is written and the exit status is 1.  When a refit
chooses another form than the committed closure (a closure written before that form
existed), the figure still marks the committed one as the closure in use, and its title
and legend say which form a refit would choose.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import validate


def _refit(name: str, scratch: Path) -> Path:
    """The refit of ``docs/data/<name>`` into ``scratch``, as validate makes it."""
    record = tomllib.loads((validate.DATA / name / "calibration.toml").read_text())
    if "sources" in record["calibration"]:
        return validate.regenerate_calibration(name, scratch)
    return validate.regenerate_record(name, scratch)


def _marking(plot: Any, committed: str, acceptable: bool) -> Any:
    """``plot_calibration`` that marks the ``committed`` form as the closure in use, and
    names the form the refit chose when it is another."""

    def draw(*args: Any, chosen: str | None = None, **kwargs: Any) -> Any:
        figure = plot(*args, chosen=committed, **kwargs)
        if chosen in (None, committed):
            return figure
        axes = figure.axes[0]
        for line in axes.get_lines():
            label = line.get_label()
            if label.startswith(f"{committed} (chosen):"):
                line.set_label(label.replace("(chosen)", "(committed: in use)", 1))
            elif label.startswith(f"{chosen}:"):
                line.set_label(label.replace(":", " (a refit today would choose it):", 1))
        axes.legend(fontsize=7)
        fits = args[2] if len(args) > 2 else kwargs["fits"]
        loose = [k for k, e in fits[chosen].stderr.items() if not math.isfinite(e)]
        figure.suptitle(
            f"closure in use: the committed {committed}"
            f"{'' if acceptable else ' (not acceptable)'}; "
            f"a refit today would choose the {chosen} form"
            + (f" ({', '.join(loose)} not determined by the data)" if loose else ""),
            fontsize=9,
        )
        return figure

    return draw


def redraw(name: str) -> int:
    """Refit ``docs/data/<name>``; when every number comes back, copy the figure."""
    import dilatancy.plotting as plotting
    from dilatancy.dem.calibration import pooling

    committed = validate.DATA / name
    closure = tomllib.loads((committed / "closure.toml").read_text())
    form = closure["closure"]["form"]
    with tempfile.TemporaryDirectory(prefix="dilatancy-calibration-") as tmp:
        every = _refit(name, Path(tmp) / "every")
        every_form = tomllib.loads((every / "closure.toml").read_text())["closure"]["form"]
        drawn = tuple(
            f for f in pooling.CLOSURE_PREFERENCE if f in closure["fits"] or f == every_form
        )
        preference, plot = pooling.CLOSURE_PREFERENCE, plotting.plot_calibration
        pooling.CLOSURE_PREFERENCE = drawn
        acceptable = bool(closure["fits"][form].get("acceptable", True))
        plotting.plot_calibration = _marking(plot, form, acceptable)
        try:
            out = _refit(name, Path(tmp) / "drawn")
        finally:
            pooling.CLOSURE_PREFERENCE, plotting.plot_calibration = preference, plot
        if validate.check_calibration(name, out, update=False):
            print(f"not redrawn docs/data/{name}/calibration.png: the refit differs")
            return 1
        shutil.copy2(out / "calibration.png", committed / "calibration.png")
    print(
        f"redrawn docs/data/{name}/calibration.png: {', '.join(drawn)} refitted, the "
        f"committed closure ({form}) marked as the one in use"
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
