"""The wall conditions of the model (3.2), the same for every flow, and what they imply.

Units: lengths in ``d_p``, velocities in ``u_w``, stresses in any consistent unit.

    (3.2a) slip:      u - u_wall = K d_p du/dn      (``K >= 0``; 0 is no slip)
    (3.2b) friction:  sigma_nt = -(mu_w/mu) mu p     (``0 < mu_w/mu <= 1``; 1 is fully rough)

Each flow writes (3.2a) in its own reduced unknowns (the amplitude of its shear-rate
shape, a boundary row of its collocation); the checks of ``K`` and ``mu_w/mu``, the
friction (3.2b) and the decay length it sets at constant phi are here, once.
"""

from __future__ import annotations

import math

from dilatancy.errors import ParameterError
from dilatancy.validation import finite

__all__ = ["check_friction_ratio", "check_slip", "decay_length", "wall_shear_stress_over_mu"]


def check_slip(value: object, name: str = "slip") -> float:
    """The slip coefficient ``K`` of (3.2a) as a float ``>= 0``, or a
    :class:`ParameterError` naming ``name``."""
    number = finite(name, value)
    if number < 0:
        raise ParameterError(f"{name} must be >= 0 (K), got {number!r}")
    return number


def check_friction_ratio(value: object, name: str = "friction_ratio") -> float:
    """The wall friction ratio ``mu_w/mu`` of (3.2b) as a float in ``(0, 1]``, or a
    :class:`ParameterError` naming ``name``."""
    number = finite(name, value)
    if not 0 < number <= 1:
        raise ParameterError(f"{name} must be in (0, 1] (mu_w/mu), got {number!r}")
    return number


def wall_shear_stress_over_mu(friction_ratio: float, normal_stress: float) -> float:
    """(3.2b) over ``mu``: the shear stress ``sigma_nt/mu = -(mu_w/mu) p`` a wall carries at
    its normal stress ``p`` (the sign opposes the wall's motion relative to the medium)."""
    return -friction_ratio * normal_stress


def decay_length(ell: float, friction_ratio: float) -> float:
    """``ell / sqrt(1 - mu_w/mu)`` in ``d_p``: the length over which the shear rate of
    constant-phi plane shear decays away from a wall at its friction limit.

    With phi uniform the velocity equation of plane shear is ``s'' = zeta^2 s`` with
    ``zeta^2 = (p_c + tau/mu) / (ell^2 Pi) = (1 - mu_w/mu) / ell^2`` (``tau/mu`` from
    (3.2b), ``p_c = Pi``), so ``s ~ exp(-y / decay_length)``: a profile of constant phi
    determines this combination, not ``ell`` and ``mu_w/mu`` one by one.  Infinite for a
    fully rough wall (``mu_w/mu = 1``: no decay).
    """
    if friction_ratio >= 1.0:
        return math.inf
    return ell / math.sqrt(1.0 - friction_ratio)
