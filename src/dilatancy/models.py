"""The models a flow can be solved with, by name, and their options.

``dsouza-nott`` (the default) and ``constant-phi`` are the rate-independent model of this
package (:mod:`dilatancy.simulation`); ``ngf``, ``bouzid`` and ``local`` are the
rate-dependent competitors of :mod:`dilatancy.flows.rate_dependent`.  The rate-dependent
models have no dilatancy (phi uniform), no-slip walls unless given the slip law (3.2a)
(``slip``, ``outer_slip``: this package's extension) and a wall speed that matters:
they take ``wall_speed`` (in ``d_p sqrt(p_0/rho_p)``), the pressure (``pressure``
without gravity, ``normal_stress`` and the uniform ``phi`` with gravity) and their own
parameters; the Dsouza-Nott options (slip, wall friction, wall volume fractions, the
closure, ``ell``) do not apply to them, and theirs not to Dsouza-Nott.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from dilatancy.errors import MissingParameterError, ParameterError, named

if TYPE_CHECKING:  # imported where a rate-dependent model is solved: a steady solve skips it
    from dilatancy.flows.rate_dependent import RateDependentSolution, ShearLoading
    from dilatancy.flows.registry import RateModels

__all__ = [
    "MODELS",
    "MODEL_OPTIONS",
    "RATE_MODEL_OPTIONS",
    "ModelSpec",
    "loading_from_options",
    "rate_models_of",
    "solve_model",
    "solve_rate_model",
]

_MU_S = math.tan(math.radians(20.9))
_MU_2 = math.tan(math.radians(32.76))

#: Options of the rate-dependent models: CLI name -> (type, help).
RATE_MODEL_OPTIONS: dict[str, tuple[type, str]] = {
    "wall_speed": (float, "u_w in d_p sqrt(p_0/rho_p) (rate-dependent models; required there)"),
    "pressure": (float, "p, uniform without gravity (rate-dependent models; default 1)"),
    "phi": (float, "uniform phi of the hydrostatic pressure with gravity (rate models; 0.6)"),
    "static_friction": (float, "mu_s (ngf: 0.3819; bouzid, local: tan 20.9 deg)"),
    "limit_friction": (float, "mu_2 of mu(I) (bouzid, local: tan 32.76 deg)"),
    "inertia_scale": (float, "I_0 of mu(I) (bouzid, local: 0.279)"),
    "friction_slope": (float, "b of NGF's local law mu = mu_s + b I (0.9377)"),
    "cooperativity": (float, "A of NGF's length xi = A d / sqrt|mu - mu_s| (0.48)"),
    "nonlocality": (float, "nu of Bouzid et al., the squared length in d_p^2 (default 1)"),
}

MODEL_OPTIONS: dict[str, tuple[type, str]] = {
    "model": (
        str,
        "dsouza-nott (default), constant-phi, ngf (Henann & Kamrin 2013), bouzid (Bouzid et "
        "al. 2013), local (mu(I), Jop et al. 2006)",
    ),
    **RATE_MODEL_OPTIONS,
}


@dataclass(frozen=True)
class ModelSpec:
    """A model by name: its citation, whether it is rate-dependent, its own parameters
    (CLI name -> default) and how to build it."""

    name: str
    citation: str
    rate_dependent: bool
    parameters: Mapping[str, float]
    build: Callable[[Mapping[str, float]], Any] | None = None
    solve: Callable[[ShearLoading, Any], RateDependentSolution] | None = None


def _fluidity(name: str, *fields: str) -> Callable[[Mapping[str, float]], Any]:
    """A builder of the model class ``name`` of :mod:`dilatancy.rheology.fluidity` from the
    parameters ``fields`` (imported when a model is built)."""

    def build(p: Mapping[str, float]) -> Any:
        from dilatancy.rheology import fluidity

        return getattr(fluidity, name)(*(p[k] for k in fields))

    return build


def _mu_of_i(p: Mapping[str, float]) -> Any:
    return _fluidity("MuOfI", "static_friction", "limit_friction", "inertia_scale")(p)


def _bouzid(p: Mapping[str, float]) -> Any:
    from dilatancy.rheology.fluidity import BouzidGradientExpansion

    return BouzidGradientExpansion(_mu_of_i(p), p["nonlocality"])


def _solver(name: str) -> Callable[..., Any]:
    """The solver ``name`` of :mod:`dilatancy.flows.rate_dependent` (imported when used)."""

    def solve(loading: ShearLoading, model: Any) -> RateDependentSolution:
        from dilatancy.flows import rate_dependent

        return getattr(rate_dependent, name)(loading, model)

    return solve


MODELS: dict[str, ModelSpec] = {
    "dsouza-nott": ModelSpec(
        "dsouza-nott", "Dsouza & Nott, J. Fluid Mech. 888, R3 (2020)", False, {}
    ),
    "constant-phi": ModelSpec(
        "constant-phi", "Dsouza & Nott (2020) with phi held uniform", False, {}
    ),
    "ngf": ModelSpec(
        "ngf",
        "Henann & Kamrin, PNAS 110, 6730 (2013); glass beads",
        True,
        {"static_friction": 0.3819, "friction_slope": 0.9377, "cooperativity": 0.48},
        _fluidity("NonlocalGranularFluidity", "static_friction", "friction_slope", "cooperativity"),
        _solver("solve_nonlocal_fluidity"),
    ),
    "bouzid": ModelSpec(
        "bouzid",
        "Bouzid, Trulsson, Claudin, Clement & Andreotti, PRL 111, 238301 (2013)",
        True,
        {
            "static_friction": _MU_S,
            "limit_friction": _MU_2,
            "inertia_scale": 0.279,
            "nonlocality": 1.0,
        },
        _bouzid,
        _solver("solve_bouzid"),
    ),
    "local": ModelSpec(
        "local",
        "GDR MiDi, EPJE 14, 341 (2004); Jop, Forterre & Pouliquen, Nature 441, 727 (2006)",
        True,
        {"static_friction": _MU_S, "limit_friction": _MU_2, "inertia_scale": 0.279},
        _mu_of_i,
        _solver("solve_local_mu_of_i"),
    ),
}


def model_spec(name: str) -> ModelSpec:
    """The :class:`ModelSpec` of ``name``, or a one-line error listing the models."""
    try:
        return MODELS[name]
    except KeyError:
        raise ParameterError(f"model must be one of {', '.join(MODELS)}, got {name!r}") from None


def rate_models_of(flow: str) -> RateModels:
    """How the rate-dependent models pose ``flow`` (its registry entry), or a
    :class:`ParameterError` for a flow they are not written for."""
    from dilatancy.flows.registry import flow as flow_named
    from dilatancy.flows.registry import flow_names

    rate = flow_named(flow).rate_models
    if rate is None:
        written = [name for name in flow_names() if flow_named(name).rate_models is not None]
        raise ParameterError(
            f"the rate-dependent models are written for {', '.join(written)}, not {flow}"
        )
    return rate


def loading_from_options(options: Mapping[str, Any], flow: str) -> ShearLoading:
    """The :class:`ShearLoading` of a rate-dependent model from CLI-named options."""
    rate = rate_models_of(flow)
    if "wall_speed" not in options:
        raise MissingParameterError(
            "missing required option wall_speed (rate-dependent models need u_w)"
        )
    return rate.loading(options)


def solve_rate_model(options: Mapping[str, Any], flow: str) -> RateDependentSolution:
    """Solve ``flow`` with the rate-dependent model ``options["model"]``; options of
    other models (or of Dsouza-Nott) are refused, naming the model."""
    spec = model_spec(options["model"])
    return spec.solve(*rate_model_inputs(options, flow))


def rate_model_inputs(options: Mapping[str, Any], flow: str) -> tuple[ShearLoading, Any]:
    """The validated loading and model of :func:`solve_rate_model` (nothing solved)."""
    spec = model_spec(options["model"])
    if not spec.rate_dependent or spec.build is None or spec.solve is None:
        raise ParameterError(f"{spec.name} is not a rate-dependent model")
    rate = rate_models_of(flow)
    allowed = {*rate.geometry, *rate.walls}
    allowed |= {"wall_speed", "pressure", "phi", "points", "model"}
    allowed |= set(spec.parameters)
    for name in options:
        if name not in allowed:
            raise ParameterError(
                f"{named(name)} does not apply to `model` {spec.name} (no dilatancy; walls: "
                f"{', '.join(map(named, rate.walls))}); its parameters: "
                f"{', '.join(map(named, spec.parameters))}"
            )
    parameters = {k: float(options.get(k, v)) for k, v in spec.parameters.items()}
    return loading_from_options(options, flow), spec.build(parameters)


def solve_model(options: Mapping[str, Any], flow: str = "plane-shear") -> Any:
    """Any model on any flow from options by name: the one entry point
    behind ``model`` (``options["model"]``, default ``dsouza-nott``).

    Returns a :class:`~dilatancy.solution.ShearSolution` (Dsouza-Nott, constant phi) or a
    :class:`~dilatancy.flows.rate_dependent.RateDependentSolution`; both give
    ``fields(x)``, ``velocity(x)``, ``summary()``, ``to_dataset()`` and ``write()``.
    """
    from dilatancy.options import case_from_options
    from dilatancy.simulation import solve_steady

    spec = model_spec(options.get("model", "dsouza-nott"))
    if spec.rate_dependent:
        return solve_rate_model({**options, "model": spec.name}, flow)
    rest = {k: v for k, v in options.items() if k != "model"}
    for name in RATE_MODEL_OPTIONS:
        if name in rest:
            raise ParameterError(
                f"{named(name)} applies to the rate-dependent models (`model` ngf, bouzid or "
                f"local), not to {spec.name}"
            )
    if spec.name == "constant-phi":
        rest["constant_phi"] = True
    return solve_steady(case_from_options(rest, flow))
