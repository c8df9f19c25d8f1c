"""dilatancy: the non-local critical-state model with dilatancy of Dsouza & Nott (2020)."""

from dilatancy.errors import (
    ConvergenceError,
    DegenerateProblemError,
    InadmissibleError,
    ParameterError,
)
from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.simulation import solve_annular_shear, solve_plane_shear, solve_steady
from dilatancy.solution import AnnularShearSolution, PlaneShearSolution, ShearSolution

__all__ = [
    "AnnularShear",
    "AnnularShearSolution",
    "ConvergenceError",
    "CriticalStateClosure",
    "DegenerateProblemError",
    "DsouzaNott",
    "InadmissibleError",
    "NottJackson1992",
    "ParameterError",
    "PlaneShear",
    "PlaneShearSolution",
    "ShearSolution",
    "solve_annular_shear",
    "solve_plane_shear",
    "solve_steady",
]
__version__ = "0.1.0"
