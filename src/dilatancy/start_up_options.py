"""Options of ``dilatancy start-up`` by name, and their translation to a
:class:`~dilatancy.flows.start_up.StartUp`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dilatancy.errors import MissingParameterError, ParameterError, named
from dilatancy.flows.plane_shear import PLANE_SHEAR_OPTIONS
from dilatancy.flows.start_up import DEFAULT_FRICTION, DEFAULT_YIELD_EXPONENT, StartUp
from dilatancy.io import read_toml
from dilatancy.options import closure_from_options, parameter_name

__all__ = ["START_UP_OPTIONS", "read_initial_profile", "start_up_from_options"]

#: CLI name -> (type, help); ``str`` options are parsed here (numbers or files).
START_UP_OPTIONS: dict[str, tuple[type, str]] = {
    **{
        k: PLANE_SHEAR_OPTIONS[k]
        for k in ("gap", "ell", "slip", "friction_ratio", "phi_min", "phi_max", "alpha", "closure")
    },
    "wall_phi": (float, "phi held at the moving wall (default: the initial phi there)"),
    "base_phi": (float, "phi held at the stationary wall (default wall_phi)"),
    "initial_phi": (
        str,
        "phi at rest: a number (uniform), FILE.csv with columns y,phi, or 'hydrostatic' "
        "(with `gravity`: the critical state under the packing's weight)",
    ),
    "strain": (float, "strain to run, u_w t / W_0 (> 0)"),
    "normal_stress": (
        float,
        "N on the moving wall, in the unit of Pi (> 0): the gap W(t) follows "
        "(default: a fixed gap)",
    ),
    "gravity": (
        bool,
        "gravity along +y (stresses in rho_p g d_p), the stationary wall the non-shearing "
        "base; needs normal_stress",
    ),
    "friction": (float, f"material friction mu (> 0; default {DEFAULT_FRICTION})"),
    "friction_slope": (
        float,
        "b_mu of mu(I) = mu + b_mu I (>= 0; default 0, rate-independent; the DEM's 0.43): "
        "selects the steady member with unequal walls",
    ),
    "yield_exponent": (float, f"n of the yield condition (> 1; default {DEFAULT_YIELD_EXPONENT})"),
    "inertia_number": (
        float,
        "I = (u_w/W_0) d_p sqrt(rho_p/p_ref), p_ref = N or Pi(mean phi) (> 0; default 1e-3)",
    ),
    "regularisation": (
        float,
        "gdot_0 over u_w/W_0 in gdot = sqrt(u_y^2 + gdot_0^2) (> 0; default 0.1)",
    ),
    "oscillate": (
        str,
        "AMPLITUDE,PERIOD: wall velocity AMPLITUDE sin(2 pi t/PERIOD), PERIOD in strain",
    ),
    "ramp": (float, "strain over which the wall velocity rises from 0 (> 0; default 0.01)"),
    "initial_layer": (
        float,
        "d_p over which the initial phi meets the wall values (> 0; default 2)",
    ),
    "nodes": (int, "Chebyshev collocation points (12 to 400; default 48)"),
    "rtol": (float, "relative tolerance of the time integration, in [1e-7, 0.1) (default 1e-5)"),
    "outputs": (
        int,
        "output strains, geometric from strain/1000 to strain (with `oscillation`: equally "
        "spaced) (>= 2; default 40)",
    ),
    "points": (int, "output points across the gap, walls included (2 to 100000; default 201)"),
}
REQUIRED = ("gap", "slip", "friction_ratio", "initial_phi", "strain")


def read_initial_profile(path: Path, gap: float, closure=None):
    """``phi(y)`` from a CSV with a header row and columns ``y`` and ``phi`` covering
    ``[0, gap]`` (linear interpolation between its rows); every phi of the file must lie in
    the closure's domain."""
    import warnings

    try:
        with open(path, encoding="utf-8") as fh:
            header = [h.strip() for h in fh.readline().split(",")]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # an empty file: refused below
                data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except ValueError as exc:
        raise ParameterError(f"initial_phi {path}: not a numeric CSV ({exc})") from None
    if data.shape[0] < 2 or data.shape[1] != len(header):
        raise ParameterError(
            f"initial_phi {path}: needs a header row and at least two rows of {len(header)} numbers"
        )
    if "y" not in header or "phi" not in header:
        raise ParameterError(f"initial_phi {path}: needs columns y and phi, has {header}")
    y, phi = data[:, header.index("y")], data[:, header.index("phi")]
    if y.size < 2 or np.any(np.diff(y) <= 0) or not np.all(np.isfinite(phi)):
        raise ParameterError(f"initial_phi {path}: y must increase and phi be finite")
    if y[0] > 1e-9 * gap or y[-1] < gap * (1 - 1e-9):
        raise ParameterError(
            f"initial_phi {path}: y covers [{y[0]:g}, {y[-1]:g}], must cover [0, {gap:g}]"
        )
    if closure is not None:
        closure.check_volume_fraction(phi, f"the phi column of initial_phi {path}")
    return lambda at: np.interp(at, y, phi)


def read_start_up_case(path: Path) -> dict[str, Any]:
    """The options of a start-up case file (TOML, keys as the options)."""
    out: dict[str, Any] = {}
    for spelled, value in read_toml(path, "case").items():
        key = parameter_name(spelled)
        if key not in START_UP_OPTIONS:
            raise ParameterError(f"case: unknown option {key!r} of start-up in {path}")
        if START_UP_OPTIONS[key][0] is bool and not isinstance(value, bool):
            raise ParameterError(f"case: {key} must be true or false in {path}")
        if key in ("initial_phi", "oscillate", "closure"):
            value = str(value)
            relative_path = not (_is_number(value) or value == "hydrostatic")
            if key != "oscillate" and relative_path and not Path(value).is_absolute():
                value = str(Path(path).parent / value)
        out[key] = value
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def hydrostatic_profile(options: dict[str, Any], closure):
    """``phi(y)`` of the packing at rest in its critical state under gravity: the steady
    figure-3 volume-fraction profile (``p_c = N + integral phi``, (2.9b), ``phi(0) =
    wall_phi``, ``phi_y = 0`` at the base) of the same gap, ``N``, ``ell`` and closure."""
    from dilatancy.flows.plane_shear import PlaneShear
    from dilatancy.simulation import solve_plane_shear

    if not options.get("gravity") or "normal_stress" not in options:
        raise ParameterError("initial_phi hydrostatic needs `gravity` and normal_stress")
    if "wall_phi" not in options:
        raise ParameterError("initial_phi hydrostatic needs wall_phi")
    flow = PlaneShear(
        gap=float(options["gap"]),
        slip=float(options["slip"]),
        friction_ratio=float(options["friction_ratio"]),
        wall_phi=float(options["wall_phi"]),
        gravity=True,
        normal_stress=float(options["normal_stress"]),
        ell=float(options.get("ell", 10.0)),
        closure=closure,
    )
    return solve_plane_shear(flow).phi


def start_up_from_options(options: dict[str, Any]) -> StartUp:
    """Build the :class:`StartUp` of CLI-named options (``outputs`` and ``points`` are
    not part of it)."""
    for name in REQUIRED:
        if name not in options:
            raise MissingParameterError(f"missing required option {named(name)}")
    kwargs: dict[str, Any] = {}
    closure_names = ("alpha", "phi_min", "phi_max", "closure")
    closure_options = {k: options[k] for k in closure_names if k in options}
    kwargs["closure"] = closure_from_options(closure_options)
    for name, value in options.items():
        if name in ("alpha", "phi_min", "phi_max", "closure", "outputs", "points"):
            continue
        if name == "initial_phi":
            text = str(value)
            if text == "hydrostatic":
                value = hydrostatic_profile(options, kwargs["closure"])
            elif _is_number(text):
                value = float(text)
            elif Path(text).suffix.lower() == ".csv" or Path(text).exists():
                gap = float(options["gap"])
                value = read_initial_profile(Path(text), gap, kwargs["closure"])
            else:
                raise ParameterError(
                    f"initial_phi must be a number (uniform phi), FILE.csv with columns "
                    f"y,phi, or 'hydrostatic', got {text!r}"
                )
        elif name == "oscillate":
            parts = str(value).split(",")
            if len(parts) != 2 or not all(_is_number(p) for p in parts):
                raise ParameterError(f"oscillation must be AMPLITUDE,PERIOD, got {value!r}")
            value = (float(parts[0]), float(parts[1]))
            name = "oscillation"
        kwargs[name] = value
    return StartUp(**kwargs)
