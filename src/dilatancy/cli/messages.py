"""The library's messages in the command line's words: a parameter the library names in
Python spelling (``mean_phi``) is shown as its option (``--mean-phi``).

The library names parameters in its messages by one convention
(:mod:`dilatancy.errors`): a name with an underscore as it is, a one-word name between
two backquote characters or as the message's first word.  This module renames exactly
those, and only names that are parameters of a command; a name in single quotes is a key
of a file or a value typed by the user and stays as written.  Only the command line
imports this module (when it prints an error); the table of names is built then from
every flow's parameters, the models', start-up's, the Couette cell's and the DEM
commands'.
"""

from __future__ import annotations

import re
from dataclasses import fields
from functools import cache

from dilatancy.cli.arguments import option
from dilatancy.flows.registry import flow, flow_names
from dilatancy.parameters import OUTPUT_OPTIONS

__all__ = ["cli_message"]

#: Parameters of the library's commands that the command line takes under the same name
#: (the profile fit's and comparison's, the case file, the outputs of a run, the Couette
#: cell's mesh).
_COMMAND_PARAMETERS = (
    "free",
    "models",
    "model",
    "bin_width",
    "case",
    "output",
    "resume",
    "export",
    "figure",
    "flow",
    "resolution",
    "order",
)
#: Parameters whose option is not their name: NGF's amplitude A is ``--cooperativity``,
#: the start-up's oscillation is ``--oscillate``.
_RENAMED = {"amplitude": "--cooperativity", "oscillation": "--oscillate"}


@cache
def _option_names() -> dict[str, str]:
    """Python name -> ``--option`` of every command."""
    from dilatancy.dem.annular import DemAnnularShear
    from dilatancy.dem.calibration import DemCalibration
    from dilatancy.dem.config import DemPlaneShear
    from dilatancy.fem.cell import COUETTE_CELL_OPTIONS
    from dilatancy.models import RATE_MODEL_OPTIONS
    from dilatancy.start_up_options import START_UP_OPTIONS

    names: set[str] = set(_COMMAND_PARAMETERS)
    for name in flow_names():
        names |= set(flow(name).options)
    names |= set(OUTPUT_OPTIONS) | set(RATE_MODEL_OPTIONS) | set(COUETTE_CELL_OPTIONS)
    dem = (DemPlaneShear, DemCalibration, DemAnnularShear)
    names |= {f.name for kind in dem for f in fields(kind)}
    names |= set(START_UP_OPTIONS)
    return {name: option(name) for name in names} | _RENAMED


@cache
def _patterns() -> tuple[re.Pattern[str], re.Pattern[str], re.Pattern[str]]:
    names = _option_names()
    compound = re.compile(
        r"(?<![-\w'`])("
        + "|".join(sorted((n for n in names if "_" in n), key=len, reverse=True))
        + r")\b(?!')"
    )
    quoted = re.compile(r"`(\w+)`")
    leading = re.compile(r"^(" + "|".join(n for n in names if "_" not in n) + r")\b")
    return compound, quoted, leading


def cli_message(message: str) -> str:
    """Name parameters as their command-line options (``mean_phi`` -> ``--mean-phi``)."""
    names = _option_names()
    compound, quoted, leading = _patterns()
    message = compound.sub(lambda m: names[m.group(1)], message)
    message = quoted.sub(lambda m: names.get(m.group(1), m.group(1)), message)
    message = leading.sub(lambda m: names[m.group(1)], message)
    return message.replace("\n", " ")
