"""Options of the flows by name (``"friction_ratio"``), shared by the command
line, case files, sweeps and fits, and their translation to a flow's case (the flows and
their options are declared in :mod:`dilatancy.flows.registry`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dilatancy.closure_file import read_closure_file
from dilatancy.errors import MissingParameterError, ParameterError, named
from dilatancy.flows.registry import Flow, flow
from dilatancy.io import read_toml
from dilatancy.parameters import CLOSURE_PARAMETERS, OUTPUT_OPTIONS, parameter_name
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992

__all__ = [
    "CLOSURE_PARAMETERS",
    "OUTPUT_OPTIONS",
    "case_from_options",
    "closure_from_options",
    "flow_options",
    "parameter_name",
    "read_case_file",
]


def flow_options(name: str) -> Flow:
    """The declaration of the flow ``name`` (:func:`dilatancy.flows.registry.flow`)."""
    return flow(name)


def read_case_file(path: Path, flow: str = "plane-shear") -> dict[str, Any]:
    """The options of a case file (TOML, keys as the options of ``flow``)."""
    from dilatancy.models import MODEL_OPTIONS

    data = read_toml(path, "case")
    known = {**flow_options(flow).options, **MODEL_OPTIONS, **OUTPUT_OPTIONS}
    out: dict[str, Any] = {}
    for spelled, value in data.items():
        key = parameter_name(spelled)
        if key in out:
            raise ParameterError(f"case: {key} is given twice in {path}")
        if key not in known:
            raise ParameterError(f"case: unknown option {key!r} of {flow} in {path}")
        kind = known[key][0]
        if kind is str:
            if not isinstance(value, str):
                raise ParameterError(f"case: {key} must be a string (a path) in {path}")
            if key == "closure":  # a relative path is relative to the case file
                value = str(Path(path).parent / value) if not Path(value).is_absolute() else value
            out[key] = value
            continue
        if kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f"case: {key} must be true or false in {path}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"case: {key} must be a number in {path}, got {value!r}")
        elif kind is int and not float(value).is_integer():
            raise ParameterError(f"case: {key} must be an integer in {path}, got {value!r}")
        out[key] = kind(value)
    return out


def closure_from_options(options: Mapping[str, Any]) -> CriticalStateClosure:
    """The closure of ``options``: read from ``closure`` (a ``closure.toml``), or (3.5)
    with ``alpha``, ``phi_min``, ``phi_max`` (defaults for those not given).

    Raises
    ------
    ParameterError
        If both ``closure`` and one of the (3.5) parameters are given, or the file is bad.
    """
    direct = [k for k in CLOSURE_PARAMETERS if k in options]
    if "closure" in options:
        if direct:
            raise ParameterError(
                f"closure and {named(direct[0])} exclude each other: the file sets the closure"
            )
        return read_closure_file(options["closure"])
    return NottJackson1992(**{k: options[k] for k in direct})


def case_from_options(options: dict[str, Any], flow: str = "plane-shear") -> Any:
    """Build the case of ``flow`` (:class:`~dilatancy.PlaneShear`, ...) from options by
    their Python names (``"friction_ratio"`` etc.); an option of another flow is refused."""
    spec = flow_options(flow)
    for name in options:
        if name not in spec.options and name not in OUTPUT_OPTIONS:
            hint = f" (the Python name is {name.replace('-', '_')})" if "-" in name else ""
            raise ParameterError(f"{named(name)} is not an option of {flow}{hint}")
    for name in spec.required:
        if name not in options:
            raise MissingParameterError(f"missing required option {named(name)}")
    closure = closure_from_options(options)
    fields = {
        k: v
        for k, v in options.items()
        if k in spec.options and k not in (*CLOSURE_PARAMETERS, "closure")
    }
    for flag in spec.flags:
        fields[flag] = bool(options.get(flag, False))
    return spec.case(closure=closure, **fields)
