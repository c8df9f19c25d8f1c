"""Derived quantities by value: the decay length, the inertia number and the wall
conditions (3.2), each against an independent computation."""

import math

import numpy as np
import pytest

from dilatancy import ParameterError, PlaneShear, solve_plane_shear
from dilatancy.rheology.inertia import inertia_number, shear_rate_at_inertia_number
from dilatancy.rheology.walls import (
    check_friction_ratio,
    check_slip,
    decay_length,
    wall_shear_stress_over_mu,
)


def symmetric_member_decay(gap: float, ell: float, friction_ratio: float) -> float:
    """Where the shear rate of the antisymmetric constant-phi member falls to 1/e of its
    wall value: ``s = cosh(zeta (y - W/2)) / cosh(zeta W/2)``, ``zeta = sqrt(1 - mu_w/mu)
    / ell``, solved for ``s = 1/e`` in closed form."""
    zeta = math.sqrt(1.0 - friction_ratio) / ell
    return gap / 2 - math.acosh(math.cosh(zeta * gap / 2) / math.e) / zeta


@pytest.mark.parametrize(("gap", "ell", "friction_ratio"), [(40.0, 2.0, 0.5), (40.0, 3.0, 0.8)])
def test_shear_decay_length_of_a_solution_is_the_closed_form_one_over_e_point(
    gap, ell, friction_ratio
):
    case = PlaneShear(
        gap=gap,
        slip=1.0,
        friction_ratio=friction_ratio,
        mean_phi=0.585,
        constant_phi=True,
        ell=ell,
    )
    measured = solve_plane_shear(case).summary()["shear_decay_length"]
    assert measured == pytest.approx(symmetric_member_decay(gap, ell, friction_ratio), rel=1e-9)


def test_decay_length_is_one_over_zeta_and_the_wide_gap_limit_of_the_solution():
    assert decay_length(2.0, 0.5) == pytest.approx(1.0 / (math.sqrt(0.5) / 2.0), rel=1e-15)
    assert decay_length(10.0, 1.0) == math.inf  # fully rough: no decay
    # In a gap of many decay lengths the shear rate is exp(-y/decay_length) at the wall.
    case = PlaneShear(
        gap=400.0, slip=1.0, friction_ratio=0.5, mean_phi=0.585, constant_phi=True, ell=2.0
    )
    measured = solve_plane_shear(case).summary()["shear_decay_length"]
    assert measured == pytest.approx(decay_length(2.0, 0.5), rel=1e-9)


def test_inertia_number_by_hand_and_its_inverse():
    # gdot = 0.02 / (d_p sqrt(p/rho_p)) at p = 4, rho_p = 1: I = 0.02 / 2.
    assert inertia_number(0.02, 4.0) == pytest.approx(0.01, rel=1e-15)
    # rho_p = 9 at p = 4: I = gdot sqrt(9/4) = 1.5 gdot.
    assert inertia_number(0.02, 4.0, 9.0) == pytest.approx(0.03, rel=1e-15)
    rates = np.array([1e-4, 3e-3, 0.2])
    pressures = np.array([0.01, 1.0, 23.0])
    back = shear_rate_at_inertia_number(inertia_number(rates, pressures), pressures)
    np.testing.assert_allclose(back, rates, rtol=1e-15)


def test_wall_friction_opposes_the_motion_and_the_checks_name_the_parameter():
    assert wall_shear_stress_over_mu(0.33, 23.0) == pytest.approx(-0.33 * 23.0, rel=1e-15)
    assert check_slip(0) == 0.0 and check_friction_ratio(1) == 1.0
    with pytest.raises(ParameterError, match=r"outer_slip must be >= 0 \(K\), got -0.1"):
        check_slip(-0.1, "outer_slip")
    for bad in (0.0, 1.5, -0.2):
        with pytest.raises(ParameterError, match=r"friction_ratio must be in \(0, 1\]"):
            check_friction_ratio(bad)
    with pytest.raises(ParameterError, match="slip must be a finite number"):
        check_slip(float("nan"))
