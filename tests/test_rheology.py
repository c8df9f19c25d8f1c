"""Local model (2.2)-(2.4) and non-local stress (2.9), on hand-computed cases."""

import numpy as np
import pytest

from dilatancy import NottJackson1992, ParameterError
from dilatancy.rheology import (
    bulk_plastic_modulus,
    flow_rule,
    nonlocal_stress,
    shear_rate_of,
    shear_stress_invariant,
    stress_from_rates,
    yield_function,
    yield_shape,
)

MU, N = 0.4, 1.05


def simple_shear(gdot, div_u=0.0):
    """D for u = (gdot y, 0, 0) plus an isotropic expansion rate div_u."""
    D = np.zeros((3, 3))
    D[0, 1] = D[1, 0] = gdot / 2
    return D + div_u / 3 * np.eye(3)


def random_rates(rng, count):
    A = rng.normal(size=(count, 3, 3))
    D = 0.5 * (A + np.swapaxes(A, -1, -2))
    D -= np.trace(D, axis1=-2, axis2=-1)[:, None, None] * np.eye(3) / 3
    gdot = shear_rate_of(D)
    div_u = rng.uniform(-0.5, 0.5, count) * N * MU * gdot  # inside the admissible cone
    return D + div_u[:, None, None] * np.eye(3) / 3


def test_yield_shape():
    assert yield_shape(1.0, N) == pytest.approx(1.0)
    assert yield_shape(0.0, N) == 0.0
    x = np.linspace(0.2, 1.5, 9)
    np.testing.assert_allclose(yield_shape(x, 2.0), 2 * x - x**2)


def test_simple_shear_at_critical_state_by_hand():
    """div u = 0: p = p_c, sigma_xy = mu p_c, tau = sqrt(2) mu p_c (on the yield surface)."""
    p_c = 3.0
    sigma = stress_from_rates(simple_shear(2.0), p_c, MU, N)
    expected = -p_c * np.eye(3)
    expected[0, 1] = expected[1, 0] = MU * p_c
    np.testing.assert_allclose(sigma, expected, atol=1e-15)
    assert shear_stress_invariant(sigma) == pytest.approx(np.sqrt(2) * MU * p_c)
    assert yield_function(sigma, p_c, MU, N) == pytest.approx(0.0, abs=1e-15)


def test_dilation_lowers_the_pressure_by_hand():
    """(2.4b) with n = 2: p = p_c (1 - div u/(2 mu gdot))."""
    sigma = stress_from_rates(simple_shear(1.0, div_u=0.2), 5.0, MU, 2.0)
    assert -np.trace(sigma) / 3 == pytest.approx(5.0 * (1 - 0.2 / (2 * MU)))


def test_round_trip_rates_stress_rates():
    rng = np.random.default_rng(1)
    D = random_rates(rng, 50)
    p_c = rng.uniform(0.1, 10, 50)
    sigma = stress_from_rates(D, p_c, MU, N)
    np.testing.assert_allclose(yield_function(sigma, p_c, MU, N), 0, atol=1e-12)
    back = flow_rule(sigma, p_c, shear_rate_of(D), MU, N)
    np.testing.assert_allclose(back, D, rtol=1e-10, atol=1e-12)


def test_round_trip_stress_rates_stress():
    rng = np.random.default_rng(2)
    sigma0 = stress_from_rates(random_rates(rng, 20), 2.0, MU, N)
    D = flow_rule(sigma0, 2.0, 0.7, MU, N)
    assert shear_rate_of(D) == pytest.approx(0.7)
    np.testing.assert_allclose(stress_from_rates(D, 2.0, MU, N), sigma0, rtol=1e-10)


def test_local_model_errors():
    with pytest.raises(ParameterError, match="gdot"):
        stress_from_rates(np.eye(3), 1.0, MU, N)
    with pytest.raises(ParameterError, match="n must be > 1"):
        stress_from_rates(simple_shear(1.0), 1.0, MU, 1.0)
    with pytest.raises(ParameterError, match="mu must be > 0"):
        yield_function(np.eye(3), 1.0, 0.0, N)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3, 3\)"):
        stress_from_rates(np.zeros((3, 2)), 1.0, MU, N)


def test_nonlocal_stress_by_hand():
    """(2.9) for one point, every term computed by hand."""

    phi, lap_phi, ell = 0.6, -2e-4, 10.0
    gdot, div_u, lap_div_u = 0.5, 0.01, 3e-4
    D_dev = simple_shear(gdot)
    lap_D = np.zeros((3, 3))
    lap_D[0, 1] = lap_D[1, 0] = 0.002
    lap_D[0, 0], lap_D[1, 1] = 0.001, -0.001
    out = nonlocal_stress(phi, D_dev, div_u, lap_phi, lap_D, lap_div_u, mu=MU, n=N, ell=ell)
    P0 = 4e-7 * 0.1**2 / 0.03**5
    P1 = 4e-7 * 0.1 * (2 * 0.03 + 5 * 0.1) / 0.03**6
    p_c = P0 - 100 * P1 * lap_phi
    mu_b = (N - 1) / (N * MU)
    p = p_c * (1 - mu_b * div_u / gdot) + 100 * P0 * mu_b * lap_div_u / gdot
    assert out.p_c == pytest.approx(p_c, rel=1e-13)
    assert out.p == pytest.approx(p, rel=1e-13)
    assert out.sigma[0, 1] == pytest.approx(2 * MU / gdot * (p_c * gdot / 2 - 100 * P0 * 0.002))
    assert out.sigma[0, 0] == pytest.approx(-p - 2 * MU / gdot * 100 * P0 * 0.001)
    assert out.sigma[2, 2] == pytest.approx(-p)
    assert bulk_plastic_modulus(MU, N) == pytest.approx(mu_b)


def test_nonlocal_reduces_to_local_when_ell_is_zero():
    rng = np.random.default_rng(3)
    D = random_rates(rng, 10)
    D_dev = D - np.trace(D, axis1=1, axis2=2)[:, None, None] * np.eye(3) / 3
    div_u = np.zeros(10)
    phi = rng.uniform(0.55, 0.62, 10)
    out = nonlocal_stress(phi, D_dev, div_u, 0 * phi, 0 * D_dev, 0 * div_u, mu=MU, n=N, ell=0)
    local = stress_from_rates(D_dev, NottJackson1992().pressure(phi), MU, N)
    np.testing.assert_allclose(out.sigma, local, rtol=1e-12)


def test_plane_shear_reduction():
    """Section 4 of MODEL.md: sigma_yx = (mu/gdot)(p_c u' - ell^2 Pi u'''), sigma_yy = -p_c."""
    y = np.linspace(0, 1, 7)
    du, d3u = -(1 + y), 0.01 * y
    phi, lap_phi = 0.58 + 0.01 * y, -1e-4 * np.ones_like(y)
    D = np.zeros((7, 3, 3))
    D[:, 0, 1] = D[:, 1, 0] = du / 2
    lap_D = np.zeros((7, 3, 3))
    lap_D[:, 0, 1] = lap_D[:, 1, 0] = d3u / 2
    out = nonlocal_stress(phi, D, 0 * y, lap_phi, lap_D, 0 * y, mu=MU, n=N, ell=10)
    Pi = NottJackson1992()
    p_c = Pi.pressure(phi) - 100 * Pi.pressure_derivative(phi) * lap_phi
    gdot = np.abs(du)
    np.testing.assert_allclose(
        out.sigma[:, 1, 0], MU / gdot * (p_c * du - 100 * Pi.pressure(phi) * d3u)
    )
    np.testing.assert_allclose(out.sigma[:, 1, 1], -p_c)


def test_nonlocal_errors():
    D = simple_shear(1.0)
    with pytest.raises(ParameterError, match="phi must be in"):
        nonlocal_stress(0.64, D, 0.0, 0.0, D, 0.0, mu=MU, n=N)
    with pytest.raises(ParameterError, match="gdot"):
        nonlocal_stress(0.6, 0 * D, 0.0, 0.0, D, 0.0, mu=MU, n=N)
