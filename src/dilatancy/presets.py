"""Named parameter sets: the plane-shear cases of Dsouza & Nott (2020), figures 2 and 3,
and an annular cell with the same walls.

P. V. Dsouza & P. R. Nott, "A non-local constitutive model for slow granular flow that
incorporates dilatancy", J. Fluid Mech. (Rapids), 2020.

The wall volume fraction ``phi_0`` of every case was taken from the DEM and is *not*
printed in the paper.  The defaults below are this library's choice (dilated wall layers
of the size seen in such simulations, and wall values that give a profile shaped like
the paper's); every function takes them as arguments so they can be replaced by
measured values.
"""

from __future__ import annotations

from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.plane_shear import PlaneShear

__all__ = [
    "FIGURE2_HALF_WALL_PHI",
    "FIGURE2_WALL_PHI",
    "FIGURE3_WALL_PHI",
    "annular_cases",
    "figure2_cases",
    "figure3_cases",
]

#: phi_0 = phi_1 used for the d_w = d_p wall of figure 2 (not printed in the paper).
FIGURE2_WALL_PHI = 0.56
#: phi_0 = phi_1 used for the d_w = d_p/2 wall of figure 2 (not printed in the paper).
FIGURE2_HALF_WALL_PHI = 0.57
#: phi_0 used for figure 3 (not printed in the paper).
FIGURE3_WALL_PHI = 0.59


def figure2_cases(
    wall_phi: float = FIGURE2_WALL_PHI, half_wall_phi: float = FIGURE2_HALF_WALL_PHI
) -> dict[str, PlaneShear]:
    """The no-gravity cases of figure 2: ``W = 40``, ``phi_bar = 0.585``, ``ell = 10``.

    Parameters
    ----------
    wall_phi : float
        ``phi_0 = phi_1`` for the ``d_w = d_p`` wall (``K = 1.65``, ``mu_w/mu = 0.33``).
    half_wall_phi : float
        ``phi_0 = phi_1`` for the ``d_w = d_p/2`` wall (``K = 0.95``, ``mu_w/mu = 0.1``).

    Returns
    -------
    dict of str to PlaneShear
        Keys ``"dw_dp"``, ``"dw_half_dp"``, ``"dw_half_dp_constant_phi"`` (the red
        dash-dot curve of figure 2b) and ``"fully_rough"`` (``mu_w/mu = 1``, the dotted
        curve; the paper does not say which ``K`` it used, this takes the ``d_w = d_p``
        values ``K = 1.65`` and ``phi_0``).  All are the antisymmetric member.
    """
    common = {"gap": 40.0, "mean_phi": 0.585, "ell": 10.0}
    return {
        "dw_dp": PlaneShear(slip=1.65, friction_ratio=0.33, wall_phi=wall_phi, **common),
        "dw_half_dp": PlaneShear(slip=0.95, friction_ratio=0.1, wall_phi=half_wall_phi, **common),
        "dw_half_dp_constant_phi": PlaneShear(
            slip=0.95, friction_ratio=0.1, constant_phi=True, **common
        ),
        "fully_rough": PlaneShear(slip=1.65, friction_ratio=1.0, wall_phi=wall_phi, **common),
    }


def figure3_cases(wall_phi: float = FIGURE3_WALL_PHI) -> dict[str, PlaneShear]:
    """The gravity cases of figure 3: ``W = 23``, ``N = 23`` (= ``rho_p g W``), ``K = 1.65``,
    ``mu_w/mu = 0.33``, ``ell = 10``.

    Returns
    -------
    dict of str to PlaneShear
        ``"base_at_W"`` (deformation everywhere, solid lines) and ``"base_at_ell"`` (base
        conditions at ``y = ell``, the red dash-dot lines).
    """
    common = {
        "gap": 23.0,
        "slip": 1.65,
        "friction_ratio": 0.33,
        "wall_phi": wall_phi,
        "gravity": True,
        "normal_stress": 23.0,
        "ell": 10.0,
    }
    return {
        "base_at_W": PlaneShear(**common),
        "base_at_ell": PlaneShear(base_at=10.0, **common),
    }


#: Radii of the annular cell, in d_p: an inner cylinder of 20 d_p and the gap of figure 2.
ANNULUS_INNER_RADIUS = 20.0
ANNULUS_OUTER_RADIUS = 60.0


def annular_cases(wall_phi: float = FIGURE2_WALL_PHI) -> dict[str, AnnularShear]:
    """An annular cell with the walls of figure 2: ``R_i = 20``, ``R_o = 60`` (the gap
    ``W = 40`` of figure 2), ``K = 1.65`` and ``mu_w/mu = 0.33`` at both walls (friction
    only at the inner one), ``phi_bar = 0.585`` (area mean), ``ell = 10``, and the member
    with all the shear at the moving inner wall (the family's default).

    In the spirit of the experiment of Vatsa et al. (J. Fluid Mech. 2025), a 2-D cell of
    discs sheared by its inner cylinder, but not its dimensions or its discs: the closure
    is the default (3.5) for spheres, so that the curves compare with figure 2.

    Returns
    -------
    dict of str to AnnularShear
        ``"annulus"`` (variable phi) and ``"annulus_constant_phi"``.
    """
    common = {
        "inner_radius": ANNULUS_INNER_RADIUS,
        "outer_radius": ANNULUS_OUTER_RADIUS,
        "slip": 1.65,
        "friction_ratio": 0.33,
        "mean_phi": 0.585,
        "ell": 10.0,
    }
    return {
        "annulus": AnnularShear(wall_phi=wall_phi, **common),
        "annulus_constant_phi": AnnularShear(constant_phi=True, **common),
    }
