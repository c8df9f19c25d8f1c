"""The steady flows of the package, by name: a flow is one module plus one line here.

A flow module states its case class (the validated inputs and the conditions the staged
solve of :mod:`dilatancy.flows.steady_shear` needs), its solution class and a
:class:`Flow` named ``FLOW`` with its public options.  The command line, case files,
sweeps, fits and comparisons find every flow through :func:`flow`; none of them names a
flow.  This module imports no flow (nor numpy) until one is asked for, so that the
command line lists the flows at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import import_module
from typing import Any

from dilatancy.errors import ParameterError

__all__ = ["FLOWS", "Flow", "flow", "flow_names", "flow_of_case"]


@dataclass(frozen=True)
class Flow:
    """What a steady flow declares: its public options and where its classes are.

    Attributes
    ----------
    name : str
        The command name (``"plane-shear"``), also ``--flow NAME`` of sweep, fit, compare.
    case : type
        The case class (its fields are the options in Python spelling).
    solution : type
        The solution class :func:`dilatancy.solve_steady` returns for the case; its
        ``COLUMNS`` (coordinate first) and ``SUMMARY`` are the profile's columns and the
        sweep's scalars.
    options : dict
        Public option name (``"friction-ratio"``) -> ``(type, help)``; ``bool`` is a flag.
        The closure options (``phi-min``, ``alpha``, ``closure``...) set the rheology.
    required : tuple of str
        Options without which no case exists.
    flags : tuple of str
        The boolean options (False when not given).
    fit_bounds : dict
        Bounds ``(lo, hi)`` of the flow's own options that a fit may free, beyond those
        every flow shares (:data:`dilatancy.fitting.BOUNDS`).
    """

    name: str
    case: type
    solution: type
    options: dict[str, tuple[type, str]]
    required: tuple[str, ...]
    flags: tuple[str, ...] = ()
    fit_bounds: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def coordinate(self) -> str:
        """The profile's coordinate (``"y"``, ``"r"``, ``"x"``): its first column."""
        return self.solution.COLUMNS[0]


#: The flows: name -> (module defining ``FLOW``, one line of help).
FLOWS: dict[str, tuple[str, str]] = {
    "plane-shear": (
        "dilatancy.flows.plane_shear",
        "steady plane Couette flow, with or without gravity",
    ),
    "annular-shear": (
        "dilatancy.flows.annular_shear",
        "steady annular (cylindrical Couette) shear, the inner wall moving",
    ),
    "vertical-chute": (
        "dilatancy.flows.vertical_chute",
        "fully developed flow under gravity down a vertical chute between fixed walls",
    ),
}


def flow_names() -> tuple[str, ...]:
    """The names of the flows, in the order of :data:`FLOWS`."""
    return tuple(FLOWS)


def flow(name: str) -> Flow:
    """The :class:`Flow` called ``name`` (its module is imported on first use).

    Raises
    ------
    ParameterError
        For a name that is not a flow (the message lists them).
    """
    try:
        module, _ = FLOWS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"flow must be one of {', '.join(FLOWS)}, got {name!r}") from None
    declared = import_module(module).FLOW
    if not isinstance(declared, Flow) or declared.name != name:
        raise RuntimeError(f"{module}.FLOW is not the Flow {name!r}")  # a packaging error
    return declared


def flow_of_case(case: Any) -> Flow:
    """The :class:`Flow` whose case class ``case`` is an instance of."""
    for name in FLOWS:
        candidate = flow(name)
        if isinstance(case, candidate.case):
            return candidate
    raise ParameterError(f"case must be the case of a flow, got {type(case).__name__}")
