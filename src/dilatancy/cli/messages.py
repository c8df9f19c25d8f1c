"""The library's messages in the command line's words: a parameter named in Python
spelling (``mean_phi``) becomes its option (``--mean-phi``).

Only the command line imports this module (when it prints an error): the table of names
is built then, from every flow's options, the models', start-up's and the DEM commands'.
"""

from __future__ import annotations

import re
from dataclasses import fields
from functools import cache

from dilatancy.flows.registry import flow, flow_names
from dilatancy.parameters import OUTPUT_OPTIONS, field_name

__all__ = ["cli_message"]

#: The parameters of start-up (:mod:`dilatancy.start_up_options`) not named as plane shear's.
_START_UP_NAMES = (
    "initial_phi",
    "strain",
    "friction",
    "yield_exponent",
    "inertia_number",
    "regularisation",
    "ramp",
    "initial_layer",
    "nodes",
    "rtol",
    "outputs",
)


@cache
def _option_names() -> dict[str, str]:
    """Python name -> ``--option`` of every command."""
    from dilatancy.dem.annular import DemAnnularShear
    from dilatancy.dem.calibration import DemCalibration
    from dilatancy.dem.config import DemPlaneShear
    from dilatancy.fem.cell import COUETTE_CELL_OPTIONS
    from dilatancy.models import RATE_MODEL_OPTIONS

    names: dict[str, str] = {}
    for name in flow_names():
        names |= {field_name(k): f"--{k}" for k in flow(name).options}
    names |= {field_name(k): f"--{k}" for k in OUTPUT_OPTIONS}
    dem = (DemPlaneShear, DemCalibration, DemAnnularShear)
    names |= {f.name: "--" + f.name.replace("_", "-") for kind in dem for f in fields(kind)}
    names |= {field_name(k): f"--{k}" for k in RATE_MODEL_OPTIONS}
    names["amplitude"] = "--cooperativity"  # NGF's A: the option's name says what it does
    names |= {name: "--" + name.replace("_", "-") for name in _START_UP_NAMES}
    names["oscillation"] = "--oscillate"
    names |= {field_name(k): f"--{k}" for k in COUETTE_CELL_OPTIONS}
    names |= {"resolution": "--resolution", "order": "--order"}
    return names


@cache
def _patterns() -> tuple[re.Pattern[str], re.Pattern[str]]:
    # Compound names (mean_phi) are renamed anywhere; one-word names (gap) only where they
    # open the message, so that prose such as "without gravity" stays prose.
    # A name in quotes is a key of a file, not an option: it stays as written.
    names = _option_names()
    compound = re.compile(
        r"(?<![-\w'])("
        + "|".join(sorted((n for n in names if "_" in n), key=len, reverse=True))
        + r")\b"
    )
    leading = re.compile(r"^(" + "|".join(n for n in names if "_" not in n) + r")\b")
    return compound, leading


def cli_message(message: str) -> str:
    """Name parameters as their command-line options (``mean_phi`` -> ``--mean-phi``)."""
    names = _option_names()
    compound, leading = _patterns()
    message = compound.sub(lambda m: names[m.group(1)], message)
    message = leading.sub(lambda m: names[m.group(1)], message)
    return message.replace("\n", " ")
