"""CF-1.10 metadata of every NetCDF file the package writes (profiles, sweeps, start-ups,
Couette cells, DEM profiles), applied in one place by :func:`dilatancy.io.write_netcdf`.

Global attributes: ``Conventions``, ``title``, ``source`` (``dilatancy X.Y.Z``),
``history`` (the command line, or the Python call, with its UTC time) and ``references``
(the paper).  Every variable and coordinate gets ``units`` and ``long_name``: the
package's scales (``d_p``, ``u_w``, ``rho_p g d_p``, ...) are not UDUNITS units, so a
scaled quantity is written with ``units = "1"`` and the scale in its ``long_name``
("distance from the moving wall over the particle diameter d_p").  Status flags carry
``flag_values`` as an integer array and ``flag_meanings``.
"""

from __future__ import annotations

import datetime
import shlex
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "CONVENTIONS",
    "REFERENCES",
    "cf_dataset",
    "command_line",
    "history",
    "provenance",
    "set_command_line",
]

CONVENTIONS = "CF-1.10"

REFERENCES = (
    "P. V. Dsouza & P. R. Nott, A non-local constitutive model for slow granular flow that "
    "incorporates dilatancy, J. Fluid Mech. (Rapids), 2020"
)

#: The package's scales, as named in a ``long_name`` ("... over <scale>").
SCALES = {
    "d_p": "the particle diameter d_p",
    "u_w": "the wall speed u_w",
    "u_w/d_p": "u_w/d_p",
    "u_w / d_p": "u_w/d_p",
    "rho_p g d_p": "rho_p g d_p",
    "rho_p g d_p^3": "rho_p g d_p^3",
    "u_w d_p^2": "u_w d_p^2",
    "stress unit of Pi": "the stress unit of the closure Pi",
}

#: Long names of variables written without one, by variable name.
LONG_NAMES = {
    "y": "distance from the moving wall",
    "r": "distance from the axis",
    "z": "height above the base",
    "t": "strain u_w t / W_0",
    "u": "velocity along the wall",
    "v": "velocity u_y relative to the moving wall, +y into the medium",
    "phi": "solid (volume, or for discs area) fraction",
    "p": "pressure",
    "p_c": "critical-state pressure",
    "shear_rate": "shear rate",
    "dilation_rate": "dilation rate du_y/dy",
    "shear_stress": "shear stress sigma_yx",
    "normal_stress": "normal stress sigma_yy",
    "position": "distance from the moving wall of the point xi W_0 at time t",
    "W": "gap",
    "N": "normal stress on the moving wall",
    "moving_wall_shear_stress": "shear stress on the moving wall",
    "stationary_wall_shear_stress": "shear stress on the stationary wall",
    "wall_velocity": "velocity of the moving wall",
    "moving_wall_slip": "slip velocity at the moving wall",
    "stationary_wall_slip": "slip velocity at the stationary wall",
    "status": "status of the case",
    # sweep summaries (PlaneShearSolution, AnnularShearSolution, RateDependentSolution)
    "slip_moving_wall": "slip velocity at the moving wall",
    "slip_stationary_wall": "slip velocity at the stationary wall",
    "slip_inner_wall": "slip velocity at the inner wall",
    "slip_outer_wall": "slip velocity at the outer wall",
    "shear_decay_length": "decay length of the shear rate from the moving wall",
    "phi_wall": "solid fraction at the moving wall",
    "phi_centre": "solid fraction at mid-gap",
    "shear_stress_over_mu": "shear stress sigma_yx over the material friction mu",
    "stress_ratio_at_base_over_mu": "stress ratio |sigma_yx/sigma_yy| at the base over mu",
    "torque_over_mu": "torque T per unit length over 2 pi and the material friction mu",
    "stress_ratio_at_outer_wall_over_mu": "stress ratio at the outer wall over mu",
    "wall_friction": "friction coefficient mu_w at the moving wall",
    "yield_point": "distance from the moving wall where mu = mu_s",
    "mid_velocity": "velocity at mid-layer",
    "wall_inertia_number": "inertia number at the moving wall",
}

#: Scales of the sweep summaries (the others are dimensionless).
SUMMARY_UNITS = {
    "slip_moving_wall": "u_w",
    "slip_stationary_wall": "u_w",
    "slip_inner_wall": "u_w",
    "slip_outer_wall": "u_w",
    "shear_decay_length": "d_p",
    "shear_stress_over_mu": "rho_p g d_p",
    "torque_over_mu": "rho_p g d_p^3",
    "yield_point": "d_p",
    "mid_velocity": "u_w",
}

#: The command line of the running ``dilatancy`` command (None in the Python API).
_COMMAND: list[str] | None = None


def set_command_line(argv: Sequence[str] | None) -> None:
    """Record the command line (``dilatancy`` and its arguments) for the ``history`` of
    the files it writes; None: the Python API."""
    global _COMMAND
    _COMMAND = None if argv is None else ["dilatancy", *argv]


def command_line() -> str | None:
    """The recorded command line, quoted for a shell (None in the Python API)."""
    return None if _COMMAND is None else shlex.join(_COMMAND)


def history(call: str) -> str:
    """``<UTC time>: <the command line>``, or ``<UTC time>: <call> (Python API)``."""
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    command = command_line()
    return f"{now}: {command}" if command else f"{now}: {call} (Python API)"


def provenance(call: str, inputs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The record a JSON output opens with, as the global attributes of a NetCDF file:
    ``source`` (``dilatancy X.Y.Z``), ``history`` (:func:`history`), ``references`` and
    ``inputs``, every input of the computation by its Python name, defaults included
    (None: the output records its inputs elsewhere)."""
    from dilatancy import __version__

    record: dict[str, Any] = {
        "source": f"dilatancy {__version__}",
        "history": history(call),
        "references": REFERENCES,
    }
    if inputs is not None:
        record["inputs"] = dict(inputs)
    return record


def _variable(name: str, attrs: Mapping[str, Any]) -> dict[str, Any]:
    """CF ``units`` and ``long_name`` for one variable (its other attributes kept)."""
    out = dict(attrs)
    unit = str(out.pop("units", SUMMARY_UNITS.get(name, "1"))).strip()
    long_name = str(out.get("long_name") or LONG_NAMES.get(name, name.replace("_", " ")))
    if unit not in ("1", ""):
        scale = SCALES.get(unit, unit)
        if " over " + scale not in long_name:
            long_name = f"{long_name} over {scale}"
    out["units"] = "1"
    out["long_name"] = long_name
    if "flag_values" in out:
        out["flag_values"] = np.asarray(out["flag_values"], dtype=np.int8)
        out.pop("units")  # a flag has no units (CF 3.5)
    return out


def cf_dataset(ds: xr.Dataset, title: str, call: str = "write_netcdf") -> xr.Dataset:
    """A copy of ``ds`` with the CF global attributes and every variable's ``units`` and
    ``long_name`` (see the module's description).

    Parameters
    ----------
    ds : xarray.Dataset
        A dataset the package built (units in its scales).
    title : str
        What the file holds, e.g. "steady plane shear: Dsouza-Nott model profile".
    call : str
        The Python call that writes it, for ``history`` outside the command line.
    """
    from dilatancy import __version__

    out = ds.copy()
    for name in out.variables:
        out[name].attrs = _variable(str(name), out[name].attrs)
        if out[name].dtype.kind in "iu" and "flag_values" in out[name].attrs:
            out[name].attrs["flag_values"] = out[name].attrs["flag_values"].astype(out[name].dtype)
    package = {k: v for k, v in out.attrs.items() if k not in _GLOBAL}
    out.attrs = {
        "Conventions": CONVENTIONS,
        "title": title,
        "source": f"dilatancy {__version__}",
        "history": history(call),
        "references": REFERENCES,
        **package,
    }
    return out


_GLOBAL = ("Conventions", "title", "source", "history", "references")
