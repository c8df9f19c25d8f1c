"""The parameters every flow shares (the rheology's, the output's) and the spelling of a
parameter's name.

A parameter is named by its Python name (``friction_ratio``, the field of the case class)
everywhere in the library: in option dictionaries, case files, sweeps, fits and the
messages of errors.  Only the command line spells it as an option (``--friction-ratio``,
:func:`dilatancy.cli.arguments.option`).  A flow's own parameters are declared with its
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
    "parameter_name",
]

#: The rheology's options, the same for every flow: name -> (type, help); ``bool`` is a flag.
RHEOLOGY_OPTIONS: dict[str, tuple[type, str]] = {
    "ell": (float, "non-local length ell in d_p (> 0; default 10)"),
    "constant_phi": (
        bool,
        "hold phi uniform (incompressible comparison): at mean_phi (or Pi^-1(N)) "
        "without gravity, where the wall values are not used; at wall_phi with gravity",
    ),
    "phi_min": (float, "phi_min of the closure (3.5) (default 0.50, inferred)"),
    "phi_max": (float, "phi_max of the closure (3.5) (default 0.63, inferred)"),
    "alpha": (float, "alpha of the closure (3.5) in rho_p g d_p (default 4e-7)"),
    "closure": (
        str,
        "closure.toml of 'dilatancy dem calibrate' (instead of `alpha`, phi_min, phi_max)",
    ),
}
#: The options that set the closure's parameters directly.
CLOSURE_PARAMETERS = ("alpha", "phi_min", "phi_max")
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


def parameter_name(spelled: str) -> str:
    """The Python name of a parameter spelled either way (``friction-ratio`` ->
    ``friction_ratio``): case files and lists of free parameters accept both."""
    return spelled.strip().replace("-", "_")
