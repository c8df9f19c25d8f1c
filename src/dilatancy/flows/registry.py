"""The steady flows of the package, by name: a flow is one module plus one line here.

A flow module states its case class (the validated inputs and the conditions the staged
solve of :mod:`dilatancy.flows.steady_shear` needs), its solution class and a
:class:`Flow` named ``FLOW`` with its public options.  The command line, case files,
sweeps, fits and comparisons find every flow through :func:`flow`; none of them names a
flow.  This module imports no flow (nor numpy) until one is asked for, so that the
command line lists the flows at once.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import import_module
from typing import Any

from dilatancy.errors import ParameterError

__all__ = [
    "FLOWS",
    "Fitting",
    "Flow",
    "RateModels",
    "flow",
    "flow_names",
    "flow_of_case",
    "gap_extent",
]


def gap_extent(options: Mapping[str, Any]) -> tuple[float | None, float | None]:
    """``(0, gap)``: a layer between walls at ``0`` and ``gap`` (``None`` if not given)."""
    gap = options.get("gap")
    return 0.0, None if gap is None else float(gap)


@dataclass(frozen=True)
class Fitting:
    """What a fit or a comparison of models needs to know of a flow (one per loading: a
    flow with a ``gravity`` flag may declare another for gravity).

    Attributes
    ----------
    wall_phi : tuple of str
        The wall volume fractions (3.4) of Dsouza-Nott that a comparison fits by default.
    uniform_phi : str
        The option that holds the uniform phi of the constant-phi model.
    mean_phi_alternatives : tuple of str or None
        None when ``mean_phi`` is not what closes the problem; else the options that close
        it instead (a load, a friction): a comparison then takes the profile's mean phi
        as ``mean_phi`` unless one of them is given.
    family : bool
        Rate independence leaves a one-parameter family of solutions (the degenerate
        problem, MODEL.md): the member (``mid_velocity``) is fitted by default.
    uniform_stress : bool
        The shear stress is uniform across the layer, so the rate-dependent models'
        material parameters shear it homogeneously and are not fitted by default.
    requires : dict
        Free parameter -> ``(option, reason)``: freeing it has no effect unless the
        option is given or free too.
    """

    wall_phi: tuple[str, ...]
    uniform_phi: str = "mean_phi"
    mean_phi_alternatives: tuple[str, ...] | None = ()
    family: bool = False
    uniform_stress: bool = False
    requires: dict[str, tuple[str, str]] = field(default_factory=dict)


@dataclass(frozen=True)
class RateModels:
    """How the rate-dependent models (:mod:`dilatancy.models`) pose a flow.

    Attributes
    ----------
    geometry : tuple of str
        The flow's options the models take (geometry and load).
    walls : tuple of str
        Their wall options: the slip law (3.2a), this package's extension of them.
    loading : callable
        ``loading(options) -> ShearLoading`` from the public options.
    """

    geometry: tuple[str, ...]
    walls: tuple[str, ...]
    loading: Callable[[Mapping[str, Any]], Any]


@dataclass(frozen=True)
class Flow:
    """What a steady flow declares: its public options and where its classes are.

    Attributes
    ----------
    name : str
        The command name (``"plane-shear"``), also the ``flow`` of sweep, fit, compare.
    case : type
        The case class (its fields are the options in Python spelling).
    solution : type
        The solution class :func:`dilatancy.solve_steady` returns for the case; its
        ``COLUMNS`` (coordinate first) and ``SUMMARY`` are the profile's columns and the
        sweep's scalars.
    options : dict
        Parameter name (``"friction_ratio"``, a field of the case) -> ``(type, help)``;
        ``bool`` is a flag; the command line spells it ``--friction-ratio``.
        The closure options (``phi_min``, ``alpha``, ``closure``...) set the rheology.
    required : tuple of str
        Options without which no case exists.
    flags : tuple of str
        The boolean options (False when not given).
    fit_bounds : dict
        Bounds ``(lo, hi)`` of the flow's own options that a fit may free, beyond those
        every flow shares (:data:`dilatancy.fitting.BOUNDS`).
    extent : callable
        ``extent(options) -> (start, width)``: where the layer lies, from the public
        options (None for what they do not give).
    curved : bool
        The coordinate is a radius: bins are rings (weighted by ``r``) and means are
        area means.
    fitting : Fitting
        What fits and comparisons need (without gravity, for a flow with the flag).
    fitting_with_gravity : Fitting or None
        The same under gravity, where it differs.
    rate_models : RateModels or None
        How the rate-dependent models pose the flow; None where they are not written.
    """

    name: str
    case: type
    solution: type
    options: dict[str, tuple[type, str]]
    required: tuple[str, ...]
    flags: tuple[str, ...] = ()
    fit_bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    extent: Callable[[Mapping[str, Any]], tuple[float | None, float | None]] = gap_extent
    curved: bool = False
    fitting: Fitting = Fitting(wall_phi=("wall_phi",))
    fitting_with_gravity: Fitting | None = None
    rate_models: RateModels | None = None

    def fit_defaults(self, gravity: bool) -> Fitting:
        """The :class:`Fitting` of the flow with or without gravity."""
        if gravity and self.fitting_with_gravity is not None:
            return self.fitting_with_gravity
        return self.fitting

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
