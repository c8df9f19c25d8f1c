"""The closures Pi(phi): values, derivatives, inverse and their domains."""

import re
import warnings

import numpy as np
import pytest

from dilatancy import CriticalStateClosure, NottJackson1992, ParameterError
from dilatancy.rheology.closures import PowerLawClosure, ThresholdClosure

SOFT = PowerLawClosure(alpha=1200.0, phi_c=0.587, beta=1.4)
KNEE = ThresholdClosure(phi_c=0.5903, p_knee=1.8, slope=0.0177, k=3.0)
CLOSURES = [NottJackson1992(), SOFT, KNEE]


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


@pytest.mark.parametrize(
    "constants, decades",
    [
        ((4e-7, 0.50, 0.63), (-30, 30)),
        ((1e-9, 0.3, 0.31), (-30, 30)),
        ((1.0, 0.0, 0.99), (-20, 60)),
    ],
)
def test_inverse_is_the_root_to_rounding_over_every_pressure(constants, decades):
    """``Pi^-1(p)`` computes ``phi = phi_max - b``, so it can be right to a few ulp of
    ``phi_max``: ``p`` must lie between ``Pi`` of the points that far either side, from
    pressures that put ``phi`` within rounding of ``phi_min`` to ones within 1e-8 of
    ``phi_max``; for an array and for each value alone (Newton's method stops when every
    point has converged, so the two take different numbers of steps)."""
    Pi = NottJackson1992(*constants)
    p = np.logspace(*decades, 1201)
    h = 4 * np.spacing(Pi.phi_max)
    for phi in (Pi.volume_fraction(p), np.array([Pi.volume_fraction(q) for q in p])):
        below = np.maximum(phi - h, np.nextafter(Pi.phi_min, 1))
        above = np.minimum(phi + h, np.nextafter(Pi.phi_max, 0))
        assert np.all(Pi.pressure(below) <= p)
        assert np.all(p <= Pi.pressure(above))


@pytest.mark.parametrize("closure", CLOSURES, ids=lambda c: type(c).__name__)
def test_the_ends_of_the_domain_are_excluded(closure):
    for end in (closure.phi_min, closure.phi_max):
        with pytest.raises(ParameterError, match="must be in"):
            closure.check_volume_fraction(end)
    if not isinstance(closure, NottJackson1992):  # (3.5) diverges at phi_max
        # the formula at phi_max inverts to phi_max exactly: not a volume fraction inside
        p_max = closure.pressure_and_derivatives(closure.phi_max)[0]
        with pytest.raises(ParameterError, match="gives phi outside"):
            closure.volume_fraction(p_max)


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
        ({"phi_max": 1.0}, "phi_min and phi_max"),
        ({"phi_max": 1.5}, "phi_min and phi_max"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        NottJackson1992(**kwargs)


@pytest.mark.parametrize("form", [PowerLawClosure, ThresholdClosure])
@pytest.mark.parametrize(
    "changes, match",
    [
        ({"phi_c": 0.0}, "phi_c and phi_max must satisfy 0 < phi_c < phi_max < 1"),
        ({"phi_c": 0.7, "phi_max": 0.7}, "phi_c and phi_max must satisfy"),
        ({"phi_max": 1.0}, "phi_c and phi_max must satisfy"),
        ({"phi_max": 1.5}, "phi_c and phi_max must satisfy"),
        ({"phi_c": np.nan}, "phi_c must be a finite number"),
    ],
)
def test_the_domain_of_the_stiff_grain_closures_lies_in_the_unit_interval(form, changes, match):
    """``0 < phi_c < phi_max < 1``, each end excluded, for the power law and the threshold."""
    base = SOFT if form is PowerLawClosure else KNEE
    with pytest.raises(ParameterError, match=match):
        form(**{**{f: getattr(base, f) for f in base.FITTED}, "phi_max": 0.74, **changes})


@pytest.mark.parametrize("closure", CLOSURES, ids=lambda c: type(c).__name__)
@pytest.mark.parametrize("p_c", [0.0, -1.0, np.inf, np.nan])
def test_the_inverse_refuses_pressures_that_are_not_finite_and_positive(closure, p_c):
    with pytest.raises(ParameterError, match="p_c must be finite and > 0"):
        closure.volume_fraction(p_c)
    with pytest.raises(ParameterError, match="p_c must be finite and > 0"):
        closure.volume_fraction([1.0, p_c])


@pytest.mark.parametrize("closure", CLOSURES, ids=lambda c: type(c).__name__)
def test_domain_errors_name_the_offending_value(closure):
    """The first value outside the domain is the one quoted, for scalars and arrays."""
    for phi in (0.3, [0.6, 0.3, 0.8]):
        with pytest.raises(ParameterError, match=r"got 0\.3$"):
            closure.check_volume_fraction(phi)
    too_large = 1e100 if isinstance(closure, NottJackson1992) else 1e30
    for p_c in (too_large, [1.0, too_large], [1.0, too_large, 2 * too_large]):
        with pytest.raises(ParameterError, match=re.escape(f"p_c = {too_large:g} ")):
            closure.volume_fraction(p_c)


@pytest.mark.parametrize("closure", [SOFT, KNEE], ids=lambda c: type(c).__name__)
def test_below_phi_c_the_unchecked_formula_is_nan_without_a_warning(closure):
    """Newton's method may try a volume fraction below ``phi_c``: Pi is NaN there (which
    the solver rejects), and nothing is warned."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        values = closure.pressure_and_derivatives(np.array([closure.phi_c - 0.01, 0.6]))
    for value in values:
        assert np.isnan(value[0]) and np.isfinite(value[1])


@pytest.mark.parametrize("closure", CLOSURES, ids=lambda c: type(c).__name__)
def test_single_precision_input_is_evaluated_in_double_precision(closure):
    """A float32 volume fraction or pressure gives the double-precision result of the same
    (exactly converted) value."""
    phi32 = np.array([0.595, 0.605, 0.615], dtype=np.float32)
    phi = phi32.astype(float)
    for method in (
        closure.pressure,
        closure.pressure_derivative,
        closure.pressure_second_derivative,
    ):
        np.testing.assert_allclose(method(phi32), method(phi), rtol=1e-15)
    for value32, value in zip(
        closure.pressure_and_derivatives(phi32), closure.pressure_and_derivatives(phi), strict=True
    ):
        np.testing.assert_allclose(value32, value, rtol=1e-15)
    p32 = np.array([0.5, 3.0, 15.0], dtype=np.float32)
    np.testing.assert_allclose(
        closure.volume_fraction(p32), closure.volume_fraction(p32.astype(float)), rtol=1e-15
    )
    if hasattr(closure, "unchecked_volume_fraction"):
        np.testing.assert_allclose(
            closure.unchecked_volume_fraction(p32),
            closure.unchecked_volume_fraction(p32.astype(float)),
            rtol=1e-15,
        )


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
