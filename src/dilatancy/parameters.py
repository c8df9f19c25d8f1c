"""The public names of the options every flow shares: the rheology's, the output's, and
the two spellings of a name.

Option names are the public interface of the command line, case files, sweeps and fits
(``"friction-ratio"``); a flow's own options are declared with its
:class:`~dilatancy.flows.registry.Flow`.  This module imports nothing heavy: the command
line reads it before it knows which flow it runs.
"""

from __future__ import annotations

__all__ = [
    "CLOSURE_PARAMETERS",
    "MAX_POINTS",
    "MAX_PROFILE_VALUES",
    "OUTPUT_OPTIONS",
    "RHEOLOGY_OPTIONS",
    "field_name",
    "option_name",
]

#: The rheology's options, the same for every flow: name -> (type, help); ``bool`` is a flag.
RHEOLOGY_OPTIONS: dict[str, tuple[type, str]] = {
    "ell": (float, "non-local length ell in d_p (> 0; default 10)"),
    "constant-phi": (
        bool,
        "hold phi uniform (incompressible comparison): at --mean-phi (or Pi^-1(N)) "
        "without gravity, where the wall values are not used; at --wall-phi with gravity",
    ),
    "phi-min": (float, "phi_min of the closure (3.5) (default 0.50, inferred)"),
    "phi-max": (float, "phi_max of the closure (3.5) (default 0.63, inferred)"),
    "alpha": (float, "alpha of the closure (3.5) in rho_p g d_p (default 4e-7)"),
    "closure": (
        str,
        "closure.toml of 'dilatancy dem calibrate' (instead of --alpha, --phi-min, --phi-max)",
    ),
}
#: The options that set the closure's parameters directly.
CLOSURE_PARAMETERS = ("alpha", "phi-min", "phi-max")
#: Most points of a profile (a profile of 10^5 points is 10 MB of CSV), in the library and
#: on the command line alike.
MAX_POINTS = 100_000
#: Most values per field of an unsteady output (outputs x points): about 30 MB per field,
#: 0.4 GB for a start-up's dataset.
MAX_PROFILE_VALUES = 4_000_000

#: Options of the profile written, not of the case.
OUTPUT_OPTIONS: dict[str, tuple[type, str]] = {
    "points": (
        int,
        f"output points, uniform over the gap, walls included (2 to {MAX_POINTS}; default 201)",
    ),
}


def option_name(name: str) -> str:
    """The public name of an option spelled either way (``friction_ratio`` ->
    ``friction-ratio``): case files and ``--free`` accept the Python spelling too."""
    return name.strip().replace("_", "-")


def field_name(option: str) -> str:
    """The case field of an option (``friction-ratio`` -> ``friction_ratio``)."""
    return option.replace("-", "_")
