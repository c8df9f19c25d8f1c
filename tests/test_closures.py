"""The closure Pi(phi) of (3.5): values, derivatives, inverse and its domain."""

import numpy as np
import pytest

from dilatancy import CriticalStateClosure, NottJackson1992, ParameterError


def test_paper_calibration_point():
    """alpha = 4e-7 with the inferred 0.50 / 0.63 gives phi ~ 0.617 at p = 15 (section 3)."""
    Pi = NottJackson1992()
    assert Pi.pressure(0.617) == pytest.approx(4e-7 * 0.117**2 / 0.013**5, rel=1e-14)
    assert Pi.pressure(0.617) == pytest.approx(14.75, abs=0.01)
    assert Pi.volume_fraction(15.0) == pytest.approx(0.617, abs=5e-4)
    # The alternative pair of MODEL.md does not reproduce it.
    assert NottJackson1992(phi_max=0.64).volume_fraction(15.0) == pytest.approx(0.627, abs=1e-3)


def test_derivatives_against_finite_differences():
    Pi = NottJackson1992()
    phi = np.linspace(0.51, 0.625, 12)
    h = 1e-5 * np.minimum(phi - Pi.phi_min, Pi.phi_max - phi)  # scaled to the end points
    fd1 = (Pi.pressure(phi + h) - Pi.pressure(phi - h)) / (2 * h)
    fd2 = (Pi.pressure_derivative(phi + h) - Pi.pressure_derivative(phi - h)) / (2 * h)
    np.testing.assert_allclose(Pi.pressure_derivative(phi), fd1, rtol=1e-7)
    np.testing.assert_allclose(Pi.pressure_second_derivative(phi), fd2, rtol=1e-7)


def test_inverse_round_trip_over_decades():
    Pi = NottJackson1992()
    phi = np.linspace(0.5001, 0.6299, 200)
    np.testing.assert_allclose(Pi.volume_fraction(Pi.pressure(phi)), phi, rtol=0, atol=1e-14)
    p = np.logspace(-8, 6, 50)
    np.testing.assert_allclose(Pi.pressure(Pi.volume_fraction(p)), p, rtol=1e-12)
    # Other constants: the starting values must stay on the safe side of the root.
    for other in (NottJackson1992(1.0, 0.0, 0.99), NottJackson1992(1e-9, 0.3, 0.31)):
        span = other.phi_max - other.phi_min
        phi = np.linspace(other.phi_min + 1e-4 * span, other.phi_max - 1e-4 * span, 300)
        np.testing.assert_allclose(other.volume_fraction(other.pressure(phi)), phi, atol=1e-14)


def test_domain_is_checked_not_clipped():
    Pi = NottJackson1992()
    for bad in (0.5, 0.63, 0.7, 0.3, np.nan):
        with pytest.raises(ParameterError, match=r"phi must be in \(0.5, 0.63\)"):
            Pi.check_volume_fraction(bad)
    Pi.check_volume_fraction([0.51, 0.62])
    with pytest.raises(ParameterError, match="p_c"):
        Pi.volume_fraction(-1.0)
    # So large (small) that phi rounds onto phi_max (phi_min): an error, never the end value.
    for extreme in (1e100, 1e-40, [1.0, 1e100]):
        with pytest.raises(ParameterError, match="double precision"):
            Pi.volume_fraction(extreme)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"phi_min": 0.6, "phi_max": 0.55}, "phi_min and phi_max"),
        ({"phi_min": 0.6, "phi_max": 0.6}, "phi_min and phi_max"),
        ({"alpha": 0.0}, "alpha must be > 0"),
        ({"alpha": np.inf}, "alpha must be a finite"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        NottJackson1992(**kwargs)


def test_satisfies_the_protocol():
    assert isinstance(NottJackson1992(), CriticalStateClosure)


def test_pointwise_closure_refuses_volume_fractions_outside_its_domain():
    """Below phi_min the formula of (3.5) is not the closure (it would return a positive
    number) and above phi_max it turns negative: both are refused."""
    Pi = NottJackson1992()
    for phi in (0.45, 0.5, 0.63, 0.7, float("nan")):
        for method in (Pi.pressure, Pi.pressure_derivative, Pi.pressure_second_derivative):
            with pytest.raises(ParameterError, match=r"phi must be in \(0.5, 0.63\)"):
                method(phi)
