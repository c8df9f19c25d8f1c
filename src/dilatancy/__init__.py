"""dilatancy: the non-local critical-state model with dilatancy of Dsouza & Nott (2020).

The names below are imported on first use (PEP 562), so that ``import dilatancy`` and the
command line's start stay cheap; ``from dilatancy import PlaneShear`` works as usual.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from dilatancy.errors import (
    ConvergenceError,
    DegenerateProblemError,
    InadmissibleError,
    ParameterError,
)

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_LAZY = {
    "AnnularShear": "dilatancy.flows.annular_shear",
    "CouetteCell": "dilatancy.fem.cell",
    "CouetteCellSolution": "dilatancy.fem.solution",
    "solve_couette_cell": "dilatancy.fem.swirl",
    "PlaneShear": "dilatancy.flows.plane_shear",
    "CriticalStateClosure": "dilatancy.rheology.closures",
    "NottJackson1992": "dilatancy.rheology.closures",
    "DsouzaNott": "dilatancy.rheology.dsouza_nott",
    "solve_annular_shear": "dilatancy.simulation",
    "solve_plane_shear": "dilatancy.simulation",
    "solve_steady": "dilatancy.simulation",
    "AnnularShearSolution": "dilatancy.solution",
    "PlaneShearSolution": "dilatancy.solution",
    "ShearSolution": "dilatancy.solution",
}

__all__ = [
    "ConvergenceError",
    "DegenerateProblemError",
    "InadmissibleError",
    "ParameterError",
    *sorted(_LAZY),
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'dilatancy' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
