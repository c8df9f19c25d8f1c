"""dilatancy: the non-local critical-state model with dilatancy of Dsouza & Nott (2020)."""

from dilatancy.errors import ConvergenceError, DegenerateProblemError, ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.simulation import solve_plane_shear
from dilatancy.solution import PlaneShearSolution

__all__ = [
    "ConvergenceError",
    "CriticalStateClosure",
    "DegenerateProblemError",
    "NottJackson1992",
    "ParameterError",
    "PlaneShear",
    "PlaneShearSolution",
    "solve_plane_shear",
]
__version__ = "0.1.0"
