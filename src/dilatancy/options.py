"""Options of the flows by their public names (``"friction-ratio"``), shared by the command
line, case files, sweeps and fits, and the translation to :class:`PlaneShear` and
:class:`AnnularShear`."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dilatancy.closure_file import read_closure_file
from dilatancy.errors import ParameterError
from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.io import read_toml
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992

__all__ = [
    "ANNULAR_SHEAR_OPTIONS",
    "CLOSURE_PARAMETERS",
    "FLOWS",
    "OUTPUT_OPTIONS",
    "PLANE_SHEAR_OPTIONS",
    "REQUIRED",
    "case_from_options",
    "cli_message",
    "closure_from_options",
    "field_name",
    "option_name",
    "read_case_file",
]

#: Plane-shear options: CLI name -> (type, help).  ``bool`` marks a flag.  The names are
#: the public interface (scripts and case files use them).
PLANE_SHEAR_OPTIONS: dict[str, tuple[type, str]] = {
    "gap": (float, "Couette gap W in d_p (> 0)"),
    "ell": (float, "non-local length ell in d_p (> 0; default 10)"),
    "slip": (float, "slip coefficient K (>= 0)"),
    "friction-ratio": (float, "wall friction ratio mu_w/mu, in (0, 1]"),
    "wall-phi": (float, "phi at the moving wall (without gravity also the default at the other)"),
    "base-phi": (float, "phi at the stationary wall (no-gravity case)"),
    "mean-phi": (float, "mean phi over the gap (no-gravity case)"),
    "mid-velocity": (float, "u(W/2)/u_w: the member of the no-gravity family (default 0.5)"),
    "gravity": (bool, "gravity along +y, with --normal-stress on the moving wall"),
    "normal-stress": (
        float,
        "normal stress N on the moving wall, rho_p g d_p (> 0); without gravity p_c = N "
        "instead of --mean-phi (a stress-controlled cell)",
    ),
    "base-at": (float, "y_b in d_p where the non-shearing base sits, in (0, W] (default W)"),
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
#: The rheology's options, the same for every flow.
RHEOLOGY_OPTIONS = {
    k: PLANE_SHEAR_OPTIONS[k]
    for k in ("ell", "constant-phi", "phi-min", "phi-max", "alpha", "closure")
}
#: Annular-shear options (MODEL.md section 6): CLI name -> (type, help).
ANNULAR_SHEAR_OPTIONS: dict[str, tuple[type, str]] = {
    "inner-radius": (float, "R_i in d_p from the axis (> 0); the inner wall moves at u_w"),
    "outer-radius": (float, "R_o in d_p from the axis (> R_i); the outer wall is fixed"),
    "slip": (float, "slip coefficient K at the inner wall (>= 0)"),
    "outer-slip": (float, "slip coefficient K_o at the outer wall (>= 0; default --slip)"),
    "friction-ratio": (float, "wall friction ratio mu_w/mu at the inner wall, in (0, 1]"),
    "wall-phi": (float, "phi at the inner wall (also the default at the outer wall)"),
    "outer-phi": (float, "phi at the outer wall (default --wall-phi)"),
    "mean-phi": (float, "area mean of phi over the annulus"),
    "mid-velocity": (
        float,
        "u((R_i+R_o)/2)/u_w: the member of the family (default: all the shear at the inner "
        "wall, s(R_o) = 0)",
    ),
    **RHEOLOGY_OPTIONS,
}
#: The options that set the closure's parameters directly.
CLOSURE_PARAMETERS = ("alpha", "phi-min", "phi-max")
OUTPUT_OPTIONS: dict[str, tuple[type, str]] = {
    "points": (
        int,
        "output points, uniform over the gap, walls included (2 to 100000; default 201)",
    ),
}
REQUIRED = ("gap", "slip", "friction-ratio")


@dataclass(frozen=True)
class FlowOptions:
    """The options of one flow: names, required ones, the coordinate and the case class."""

    name: str
    options: dict[str, tuple[type, str]]
    required: tuple[str, ...]
    coordinate: str
    case: type
    flags: tuple[str, ...]


#: The flows by command name.
FLOWS: dict[str, FlowOptions] = {
    "plane-shear": FlowOptions(
        "plane-shear", PLANE_SHEAR_OPTIONS, REQUIRED, "y", PlaneShear, ("gravity", "constant-phi")
    ),
    "annular-shear": FlowOptions(
        "annular-shear",
        ANNULAR_SHEAR_OPTIONS,
        ("inner-radius", "outer-radius", "slip", "friction-ratio", "mean-phi"),
        "r",
        AnnularShear,
        ("constant-phi",),
    ),
}


def flow_options(flow: str) -> FlowOptions:
    """The :class:`FlowOptions` of ``flow`` (``"plane-shear"`` or ``"annular-shear"``)."""
    try:
        return FLOWS[flow]
    except KeyError:
        raise ParameterError(f"--flow must be one of {', '.join(FLOWS)}, got {flow!r}") from None


def option_name(name: str) -> str:
    """The public name of an option spelled either way (``friction_ratio`` ->
    ``friction-ratio``): case files and ``--free`` accept the Python spelling too."""
    return name.strip().replace("_", "-")


def field_name(option: str) -> str:
    """The :class:`PlaneShear` field of an option (``friction-ratio`` -> ``friction_ratio``)."""
    return option.replace("-", "_")


def read_case_file(path: Path, flow: str = "plane-shear") -> dict[str, Any]:
    """The options of a case file (TOML, keys as the options of ``flow``)."""
    from dilatancy.models import MODEL_OPTIONS

    data = read_toml(path, "--case")
    known = {**flow_options(flow).options, **MODEL_OPTIONS, **OUTPUT_OPTIONS}
    out: dict[str, Any] = {}
    for spelled, value in data.items():
        key = option_name(spelled)
        if key in out:
            raise ParameterError(f"--case: {key} is given twice in {path}")
        if key not in known:
            raise ParameterError(f"--case: unknown option {key!r} of {flow} in {path}")
        kind = known[key][0]
        if kind is str:
            if not isinstance(value, str):
                raise ParameterError(f"--case: {key} must be a string (a path) in {path}")
            if key == "closure":  # a relative path is relative to the case file
                value = str(Path(path).parent / value) if not Path(value).is_absolute() else value
            out[key] = value
            continue
        if kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f"--case: {key} must be true or false in {path}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"--case: {key} must be a number in {path}, got {value!r}")
        elif kind is int and not float(value).is_integer():
            raise ParameterError(f"--case: {key} must be an integer in {path}, got {value!r}")
        out[key] = kind(value)
    return out


def closure_from_options(options: Mapping[str, Any]) -> CriticalStateClosure:
    """The closure of ``options``: read from ``closure`` (a ``closure.toml``), or (3.5)
    with ``alpha``, ``phi-min``, ``phi-max`` (defaults for those not given).

    Raises
    ------
    ParameterError
        If both ``closure`` and one of the (3.5) parameters are given, or the file is bad.
    """
    direct = [k for k in CLOSURE_PARAMETERS if k in options]
    if "closure" in options:
        if direct:
            raise ParameterError(
                f"--closure and --{direct[0]} exclude each other: the file sets the closure"
            )
        return read_closure_file(options["closure"])
    return NottJackson1992(**{field_name(k): options[k] for k in direct})


def case_from_options(
    options: dict[str, Any], flow: str = "plane-shear"
) -> PlaneShear | AnnularShear:
    """Build the case of ``flow`` (:class:`PlaneShear` or :class:`AnnularShear`) from
    CLI-named options (``"friction-ratio"`` etc.); an option of another flow is refused."""
    spec = flow_options(flow)
    for name in options:
        if name not in spec.options and name not in OUTPUT_OPTIONS:
            raise ParameterError(f"--{name} is not an option of {flow}")
    for name in spec.required:
        if name not in options:
            raise ParameterError(f"missing required option --{name}")
    closure = closure_from_options(options)
    fields = {
        field_name(k): v
        for k, v in options.items()
        if k in spec.options and k not in (*CLOSURE_PARAMETERS, "closure")
    }
    for flag in spec.flags:
        fields[field_name(flag)] = bool(options.get(flag, False))
    return spec.case(closure=closure, **fields)


def _dem_option_names() -> set[str]:
    from dataclasses import fields

    from dilatancy.dem.annular import DemAnnularShear
    from dilatancy.dem.calibration import DemCalibration
    from dilatancy.dem.config import DemPlaneShear

    kinds = (DemPlaneShear, DemCalibration, DemAnnularShear)
    return {f.name for kind in kinds for f in fields(kind)}


def _model_option_names() -> dict[str, str]:
    from dilatancy.models import RATE_MODEL_OPTIONS

    names = {field_name(k): f"--{k}" for k in RATE_MODEL_OPTIONS}
    names["amplitude"] = "--cooperativity"  # NGF's A: the option's name says what it does
    return names


_OPTION_NAMES = (
    {
        field_name(k): f"--{k}"
        for k in {**PLANE_SHEAR_OPTIONS, **ANNULAR_SHEAR_OPTIONS, **OUTPUT_OPTIONS}
    }
    | {name: "--" + name.replace("_", "-") for name in _dem_option_names()}
    | _model_option_names()
    | {  # dilatancy start-up (dilatancy.start_up_options)
        name: "--" + name.replace("_", "-")
        for name in (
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
    }
    | {"oscillation": "--oscillate"}
)
# Compound names (mean_phi) are renamed anywhere; one-word names (gap) only where they
# open the message, so that prose such as "without gravity" stays prose.
# A name in quotes is a key of a file, not an option: it stays as written.
_COMPOUND_RE = re.compile(
    r"(?<![-\w'])("
    + "|".join(sorted((n for n in _OPTION_NAMES if "_" in n), key=len, reverse=True))
    + r")\b"
)
_LEADING_RE = re.compile(r"^(" + "|".join(n for n in _OPTION_NAMES if "_" not in n) + r")\b")


def cli_message(message: str) -> str:
    """Name parameters as their command-line options (``mean_phi`` -> ``--mean-phi``)."""
    message = _COMPOUND_RE.sub(lambda m: _OPTION_NAMES[m.group(1)], message)
    message = _LEADING_RE.sub(lambda m: _OPTION_NAMES[m.group(1)], message)
    return message.replace("\n", " ")
