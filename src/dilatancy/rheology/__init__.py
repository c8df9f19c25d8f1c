"""The constitutive model, usable without any solver: the Dsouza-Nott rheology (each of
(2.9a-c) once, pointwise), closures, the local model and the tensor non-local stress."""

from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992, PowerLawClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.rheology.local import (
    flow_rule,
    shear_rate_of,
    shear_stress_invariant,
    stress_from_rates,
    yield_function,
    yield_shape,
)
from dilatancy.rheology.nonlocal_stress import NonlocalStress, bulk_plastic_modulus, nonlocal_stress

__all__ = [
    "CriticalStateClosure",
    "DsouzaNott",
    "NonlocalStress",
    "NottJackson1992",
    "PowerLawClosure",
    "bulk_plastic_modulus",
    "flow_rule",
    "nonlocal_stress",
    "shear_rate_of",
    "shear_stress_invariant",
    "stress_from_rates",
    "yield_function",
    "yield_shape",
]
