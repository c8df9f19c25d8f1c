"""The inertia number ``I = gdot d_p sqrt(rho_p / p)``: how far a shear flow is from the
quasi-static limit, the one dimensionless rate of dense granular flow.

Units: ``d_p = 1``; ``density`` is ``rho_p`` in the unit that makes ``p / density`` a
squared velocity in ``d_p gdot`` (1 in the DEM's units ``d_p = rho_p = 1`` and in those of
the rate-dependent models).  Used by the flows and by every DEM reader.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["inertia_number", "shear_rate_at_inertia_number"]


def inertia_number(shear_rate: Any, pressure: Any, density: Any = 1.0) -> Any:
    """``I = gdot d_p sqrt(rho_p / p)`` (arrays broadcast; ``gdot`` as given, its sign
    kept)."""
    return shear_rate / np.sqrt(pressure / density)


def shear_rate_at_inertia_number(inertia: Any, pressure: Any, density: Any = 1.0) -> Any:
    """The inverse of :func:`inertia_number`: ``gdot = I sqrt(p / rho_p) / d_p``."""
    return inertia * np.sqrt(pressure / density)
