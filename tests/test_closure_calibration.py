"""Calibrated closures: the power-law closure, fits of closures to synthetic critical-state
data with known answers, closure.toml, and ``--closure`` on the solver commands."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from dilatancy import NottJackson1992, ParameterError, PlaneShear, solve_plane_shear
from dilatancy.cli import main
from dilatancy.closure_file import read_closure_file, write_closure_file
from dilatancy.closure_fit import (
    combine_packings,
    fit_closure,
    fit_friction_law,
    packing_scatter,
    quasi_static_limit,
    quasi_static_packings,
)
from dilatancy.rheology.closures import CriticalStateClosure, PowerLawClosure, ThresholdClosure

SOFT = PowerLawClosure(alpha=1200.0, phi_c=0.587, beta=1.4)
KNEE = ThresholdClosure(phi_c=0.5903, p_knee=1.8, slope=0.0177, k=3.0)


def test_power_law_derivatives_inverse_and_domain():
    assert isinstance(SOFT, CriticalStateClosure)
    phi = np.linspace(0.5875, 0.70, 40)
    h = 1e-6 * (phi - SOFT.phi_c)
    for derivative, function in (
        (SOFT.pressure_derivative, SOFT.pressure),
        (SOFT.pressure_second_derivative, SOFT.pressure_derivative),
    ):
        fd = (function(phi + h) - function(phi - h)) / (2 * h)
        np.testing.assert_allclose(derivative(phi), fd, rtol=1e-7)
    P0, P1, P2 = SOFT.pressure_and_derivatives(phi)
    np.testing.assert_array_equal(P0, SOFT.pressure(phi))
    np.testing.assert_array_equal(P1, SOFT.pressure_derivative(phi))
    np.testing.assert_array_equal(P2, SOFT.pressure_second_derivative(phi))
    np.testing.assert_allclose(SOFT.volume_fraction(P0), phi, rtol=0, atol=1e-15)
    with pytest.raises(ParameterError, match="wall_phi must be in"):
        SOFT.check_volume_fraction(0.58, "wall_phi")
    with pytest.raises(ParameterError, match="p_c must be finite"):
        SOFT.volume_fraction(-1.0)
    with pytest.raises(ParameterError, match="outside"):
        SOFT.volume_fraction(1e6)
    with pytest.raises(ParameterError, match="beta must be > 0"):
        PowerLawClosure(1.0, 0.58, 0.0)


def test_threshold_closure_derivatives_inverse_and_domain():
    """Pi and its derivatives against finite differences across the knee, the inverse
    round trip, the flat part below the knee and the slope above it."""
    assert isinstance(KNEE, CriticalStateClosure)
    phi = KNEE.volume_fraction(np.geomspace(0.2, 50.0, 40))
    h = 1e-4 * (phi - KNEE.phi_c)
    for derivative, function in (
        (KNEE.pressure_derivative, KNEE.pressure),
        (KNEE.pressure_second_derivative, KNEE.pressure_derivative),
    ):
        fd = (function(phi + h) - function(phi - h)) / (2 * h)
        np.testing.assert_allclose(derivative(phi), fd, rtol=1e-6)
    np.testing.assert_allclose(KNEE.pressure(phi), np.geomspace(0.2, 50.0, 40), rtol=1e-12)
    # Well below the knee phi stays at phi_c (within (p/p_knee)^k slope/k); well above it
    # rises by slope per e-fold of pressure.
    assert KNEE.volume_fraction(0.1) - KNEE.phi_c < 1e-5
    rise = KNEE.volume_fraction(np.e * 200.0) - KNEE.volume_fraction(200.0)
    assert rise == pytest.approx(KNEE.slope, rel=1e-6)
    with pytest.raises(ParameterError, match="threshold closure"):
        KNEE.check_volume_fraction(0.59)
    with pytest.raises(ParameterError, match="outside"):
        KNEE.volume_fraction(1e9)
    with pytest.raises(ParameterError, match="k must be > 0"):
        ThresholdClosure(0.59, 1.0, 0.02, 0.0)
    # Far below a sharp knee phi is phi_c to double precision: refused, not returned.
    sharp = ThresholdClosure(0.5903, 1.8, 0.0177, 60.0)
    assert sharp.unchecked_volume_fraction(0.1) == sharp.phi_c
    with pytest.raises(ParameterError, match="phi_c excluded"):
        sharp.volume_fraction(0.1)
    with pytest.raises(ParameterError, match="phi_c excluded"):
        SOFT.volume_fraction(1e-30)
    # Nothing overflows for a sharp knee far above it: k ln(p/p_knee) = 800 here.
    steep = ThresholdClosure(0.59, p_knee=0.01, slope=0.005, k=50.0)
    phi = steep.volume_fraction(1e5)
    assert phi == pytest.approx(0.59 + 0.005 * math.log(1e7), rel=1e-12)
    Pi, dPi, d2Pi = steep.pressure_and_derivatives(phi)
    assert Pi == pytest.approx(1e5, rel=1e-10)
    assert dPi == pytest.approx(Pi / 0.005, rel=1e-10) and d2Pi == pytest.approx(dPi / 0.005)


def _points(closure, pressures, err, seed=3):
    rng = np.random.default_rng(seed)
    phi = closure.volume_fraction(pressures) + rng.normal(0.0, err, pressures.size)
    return [{"pressure": p, "phi": f, "phi_err": err} for p, f in zip(pressures, phi, strict=True)]


def test_closure_fit_recovers_known_parameters_within_errors():
    """Synthetic phi(p) drawn from (3.5) and from the power law, with noise of known size:
    each form recovers its parameters within 4 standard errors and passes its chi-square
    test; the wrong form fails it."""
    pressures = np.geomspace(0.5, 60.0, 8)
    truth_nj = NottJackson1992(4e-7, 0.5, 0.63)
    points = _points(truth_nj, pressures, 2e-4)
    nj = fit_closure(points, "nott-jackson-1992", fixed={"phi_min": 0.5})
    assert nj.acceptable
    for name in ("alpha", "phi_max"):
        assert abs(nj.values[name] - getattr(truth_nj, name)) < 4 * nj.stderr[name]
    assert not fit_closure(points, "power-law").acceptable

    points = _points(SOFT, np.geomspace(0.1, 10.0, 8), 2e-4)
    soft = fit_closure(points, "power-law")
    assert soft.acceptable and soft.dof == 5
    for name in ("alpha", "phi_c", "beta"):
        assert abs(soft.values[name] - getattr(SOFT, name)) < 4 * soft.stderr[name]
    assert not fit_closure(points, "nott-jackson-1992").acceptable


def test_threshold_fit_recovers_its_knee_and_the_others_fail():
    """Synthetic phi(p) from a threshold closure: its fit recovers the parameters within 4
    standard errors; (3.5) and the power law fail the chi-square test on the same points.
    A knee sharper than the pressures resolve leaves ``k`` undetermined: its error is
    infinite, not zero."""
    pressures = np.geomspace(0.1, 10.0, 9)
    points = _points(KNEE, pressures, 3e-4)
    fit = fit_closure(points, "threshold")
    assert fit.acceptable and fit.dof == 5
    for name in ("phi_c", "p_knee", "slope", "k"):
        assert abs(fit.values[name] - getattr(KNEE, name)) < 4 * fit.stderr[name]
    assert not fit_closure(points, "power-law").acceptable
    assert not fit_closure(points, "nott-jackson-1992").acceptable

    sharp = dataclasses.replace(KNEE, k=60.0)
    exact = [
        {"pressure": p, "phi": float(sharp.unchecked_volume_fraction(p)), "phi_err": 3e-4}
        for p in (0.1, 0.3, 1.0, 3.0, 10.0)
    ]
    fit = fit_closure(exact, "threshold")
    assert fit.chi2 < 1e-6 and fit.values["k"] > 20
    assert fit.stderr["k"] == math.inf
    assert all(math.isfinite(fit.stderr[n]) for n in ("phi_c", "p_knee", "slope"))


def test_covariance_is_the_inverse_normal_matrix_and_flags_what_is_undetermined():
    from dilatancy.closure_fit import _covariance

    J = np.random.default_rng(1).normal(size=(7, 3)) * np.array([1.0, 0.1, 10.0])
    np.testing.assert_allclose(_covariance(J), np.linalg.inv(J.T @ J), rtol=1e-10)
    # Two columns proportional in mixed units (phi_c against ln p_knee on a pure
    # logarithmic line): neither parameter is determined, whatever their units.
    c = np.linspace(1.0, 2.0, 6)
    cov = _covariance(np.column_stack([c, -5e-4 * c, np.cos(c)]))
    assert cov[0, 0] == math.inf and cov[1, 1] == math.inf and math.isfinite(cov[2, 2])


def test_closure_fit_without_noise_is_exact():
    points = _points(SOFT, np.geomspace(0.1, 10.0, 5), 1e-4, seed=None)
    for q, p in zip(points, np.geomspace(0.1, 10.0, 5), strict=True):
        q["phi"] = float(SOFT.volume_fraction(p))
    fit = fit_closure(points, "power-law")
    assert fit.chi2 < 1e-12
    assert fit.values["beta"] == pytest.approx(1.4, rel=1e-6)
    with pytest.raises(ParameterError, match="cannot fit 3"):
        fit_closure(points[:2], "power-law")
    with pytest.raises(ParameterError, match="closure form must be one of"):
        fit_closure(points, "exponential")


def test_quasi_static_limit_and_friction_law_on_linear_data():
    """phi = phi_qs(p) - 0.3 I and mu = 0.36 + 0.8 I exactly: the extrapolation returns
    phi_qs and the slope, the friction law its two constants, both with chi2 = 0."""
    cases = []
    for p, phi_qs in ((0.1, 0.590), (1.0, 0.598), (10.0, 0.612)):
        for inertia in (1e-2, 3e-3, 1e-3):
            cases.append(
                {
                    "pressure": p,
                    "pressure_yy": p,
                    "inertia_number_measured": inertia,
                    "phi": phi_qs - 0.3 * inertia,
                    "phi_err": 1e-4,
                    "mu": 0.36 + 0.8 * inertia,
                    "mu_err": 1e-3,
                }
            )
    limit = quasi_static_limit(cases)
    np.testing.assert_allclose([q["phi"] for q in limit], [0.590, 0.598, 0.612], atol=1e-13)
    np.testing.assert_allclose([q["slope"] for q in limit], -0.3, atol=1e-9)
    assert all(q["phi_err"] > 0 and q["chi2"] < 1e-12 for q in limit)
    friction = fit_friction_law(cases)
    assert friction.intercept == pytest.approx(0.36, abs=1e-12)
    assert friction.slope == pytest.approx(0.8, abs=1e-9)
    with pytest.raises(ParameterError, match="one inertia number"):
        quasi_static_limit(cases[:1])


CASE = ["--gap", "40", "--slip", "1.65", "--friction-ratio", "0.33", "--wall-phi", "0.59"]


def _write(path, closure, form):
    table = {"form": form}
    table.update(dataclasses.asdict(closure))
    return write_closure_file({"closure": table, "data": [{"p": 1.0}]}, path, "test")


def test_closure_file_round_trip_and_command_line(tmp_path, capsys):
    """A closure.toml of (3.5) gives bit-for-bit the profile of the same --alpha/--phi-*;
    a power-law file solves through the same commands; bad files are one-line errors."""
    nj = _write(tmp_path / "nj.toml", NottJackson1992(3e-7, 0.52, 0.635), "nott-jackson-1992")
    assert read_closure_file(nj) == NottJackson1992(3e-7, 0.52, 0.635)
    direct, via_file = tmp_path / "a.csv", tmp_path / "b.csv"
    args = [*CASE, "--mean-phi", "0.60"]
    closure_args = ["--alpha", "3e-7", "--phi-min", "0.52", "--phi-max", "0.635"]
    assert main(["plane-shear", *args, *closure_args, "--output", str(direct)]) == 0
    assert main(["plane-shear", *args, "--closure", str(nj), "--output", str(via_file)]) == 0
    assert direct.read_bytes() == via_file.read_bytes()

    soft = _write(tmp_path / "soft.toml", SOFT, "power-law")
    out = tmp_path / "soft.csv"
    assert main(["plane-shear", *args, "--closure", str(soft), "--output", str(out)]) == 0
    case = PlaneShear(
        gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.59, mean_phi=0.60, closure=SOFT
    )
    solution = solve_plane_shear(case)
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 2], solution.fields(data[:, 0])["phi"], atol=1e-12)
    # (2.9b) on the solution: p_c = Pi(phi) - ell^2 Pi'(phi) phi'' is the uniform P.
    y = np.linspace(0, 40, 201)
    f = solution.fields(y)
    assert math.isfinite(f["p_c"][0]) and np.ptp(f["p_c"]) < 1e-9 * f["p_c"][0]

    (tmp_path / "bad.toml").write_text('[closure]\nform = "power-law"\nalpha = 1.0\n')
    (tmp_path / "part.toml").write_text('[closure]\nform = "nott-jackson-1992"\nalpha = 1e-6\n')
    (tmp_path / "noform.toml").write_text("[closure]\nalpha = 1e-6\n")
    (tmp_path / "case.toml").write_text('closure = "nj.toml"\ngap = 40\n')
    for extra, message in (
        (["--closure", str(nj), "--alpha", "1e-6"], "exclude each other"),
        (["--closure", str(tmp_path / "none.toml")], "cannot read"),
        (["--closure", str(tmp_path / "bad.toml")], "lacks 'phi_c', 'beta'"),
        (["--closure", str(tmp_path / "part.toml")], "lacks 'phi_min', 'phi_max'"),
        (["--closure", str(tmp_path / "noform.toml")], "lacks form"),
    ):
        capsys.readouterr()
        assert main(["plane-shear", *args, *extra, "--output", str(tmp_path / "x.csv")]) == 1
        err = capsys.readouterr().err
        assert err.startswith("dilatancy: error: --closure") or "--closure" in err
        assert message in err and err.count("\n") == 1
    # A case file's closure path is relative to the case file.
    assert (
        main(
            [
                "plane-shear",
                *args[2:],
                "--case",
                str(tmp_path / "case.toml"),
                "--output",
                str(tmp_path / "c.csv"),
            ]
        )
        == 0
    )
    assert (tmp_path / "c.csv").read_bytes() == via_file.read_bytes()
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize(
    "closure",
    [
        NottJackson1992(),
        PowerLawClosure(alpha=191.2, phi_c=0.5893, beta=0.852, phi_max=0.7405),
        KNEE,
    ],
)
def test_closures_pass_complex_values_for_the_complex_step(closure):
    """The solvers differentiate residuals by the complex step: Pi(phi + i h) must carry
    Pi'(phi) h in its imaginary part (a closure that casts to float silently breaks every
    Jacobian built on it)."""
    phi = np.array([0.595, 0.61, 0.62])
    h = 1e-30
    Pi, dPi, _ = closure.pressure_and_derivatives(phi + 1j * h)
    assert np.allclose(Pi.imag / h, closure.pressure_derivative(phi), rtol=1e-12)
    assert np.allclose(dPi.imag / h, closure.pressure_second_derivative(phi), rtol=1e-12)


def test_threshold_closure_file_solves_plane_shear(tmp_path):
    """A threshold closure.toml reads back equal and drives the solver: (2.9b), evaluated
    on the solved phi with the closure itself, gives the uniform P, and the command line
    writes the same profile as the API."""
    path = _write(tmp_path / "knee.toml", KNEE, "threshold")
    assert read_closure_file(path) == KNEE
    out = tmp_path / "knee.csv"
    args = ["--gap", "40", "--slip", "1.65", "--friction-ratio", "0.33", "--wall-phi", "0.595"]
    command = ["plane-shear", *args, "--mean-phi", "0.60", "--closure", str(path)]
    assert main([*command, "--output", str(out)]) == 0
    case = PlaneShear(
        gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.595, mean_phi=0.60, closure=KNEE
    )
    solution = solve_plane_shear(case)
    y = np.linspace(0, 40, 201)
    phi = solution.phi(y)
    Pi, dPi, _ = KNEE.pressure_and_derivatives(phi)
    p_c = Pi - 10.0**2 * dPi * solution.phi_second_derivative(y)
    P = solution.fields(y)["p_c"]
    # To the roundoff of a spectral second derivative (~N^4 eps) times ell^2 Pi'.
    np.testing.assert_allclose(p_c, P, rtol=3e-8)
    assert np.ptp(P) == 0 and P[0] > KNEE.p_knee  # the core above the knee
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 2], solution.phi(data[:, 0]), atol=1e-12)


def test_packing_scatter_of_two_equal_packings_has_its_closed_form():
    """Two packings with the same own variance v at each pressure: their chi-square about
    the mean is (a - b)^2 / (2 (v + tau^2)), so with one pressure tau^2 = (a - b)^2 / 2 - v;
    no scatter when the packings agree within their errors, none without replicates."""
    v = 5e-4**2
    scatter = packing_scatter([([0.590, 0.594], [v, v])])
    assert scatter.variance == pytest.approx(0.004**2 / 2 - v, rel=1e-10)
    assert scatter.dof == 1 and scatter.chi2 == pytest.approx(0.004**2 / (2 * v), rel=1e-12)
    assert scatter.probability < 1e-6
    # Several pressures, a singleton among them (no information): sum of the closed forms.
    groups = [([0.590, 0.594], [v, v]), ([0.600, 0.603], [v, v]), ([0.61], [v])]
    scatter = packing_scatter(groups)
    t = scatter.variance
    assert scatter.dof == 2
    assert 0.004**2 / (2 * (v + t)) + 0.003**2 / (2 * (v + t)) == pytest.approx(2, rel=1e-10)
    assert packing_scatter([([0.590, 0.5903], [v, v])]).variance == 0.0
    alone = packing_scatter([([0.590], [v]), ([0.6], [v])])
    assert (alone.variance, alone.dof) == (0.0, 0) and math.isnan(alone.probability)


def test_packings_combine_as_independent_samples():
    """Seeds at one pressure are separate packings: each is extrapolated to I = 0 on its
    own, the pressure gets their weighted mean with the between-packing variance added to
    each, and a pressure with one packing keeps its value with that variance added to its
    error.  Without seeds the result is that of one packing per pressure."""
    cases = []
    truth = {(1.0, 1): 0.590, (1.0, 2): 0.594, (3.0, 1): 0.600}
    for (p, seed), phi_qs in truth.items():
        for inertia in (1e-2, 3e-3):
            cases.append(
                {
                    "pressure": p,
                    "pressure_yy": p,
                    "seed": seed,
                    "inertia_number_measured": inertia,
                    "phi": phi_qs - 0.3 * inertia,
                    "phi_err": 5e-4,
                }
            )
    packings = quasi_static_packings(cases)
    assert [(q["target"], q["seed"]) for q in packings] == list(truth)
    np.testing.assert_allclose([q["phi"] for q in packings], list(truth.values()), atol=1e-13)
    points, scatter = combine_packings(packings)
    own = packings[0]["phi_err"] ** 2  # the same for every packing (same I, same errors)
    assert scatter.variance == pytest.approx(0.004**2 / 2 - own, rel=1e-9)
    assert [q["packings"] for q in points] == [2, 1]
    assert points[0]["phi"] == pytest.approx(0.592, abs=1e-13)
    assert points[0]["phi_err"] == pytest.approx(math.sqrt((own + scatter.variance) / 2))
    assert points[1]["phi"] == pytest.approx(0.600, abs=1e-13)
    assert points[1]["phi_err"] == pytest.approx(math.sqrt(own + scatter.variance))
    assert quasi_static_limit(cases) == points
    # No seeds: one packing per pressure, errors untouched.
    unseeded = [{k: v for k, v in c.items() if k != "seed"} for c in cases if c["seed"] == 1]
    assert all(
        q["phi_err"] == r["phi_err"]
        for q, r in zip(quasi_static_limit(unseeded), packings[::2], strict=True)
    )
    with pytest.raises(ParameterError, match=r"pressure 1 \(seed 2\) has one inertia number"):
        quasi_static_packings(cases[:3])


def test_packing_scatter_with_unequal_errors_and_three_packings():
    """Two packings with variances v1, v2: chi2 = (a - b)^2 / (v1 + v2 + 2 tau^2), so
    tau^2 = ((a - b)^2 - v1 - v2) / 2, and the pressure's mean weighs each by
    1/(v + tau^2).  Three packings: the chi-square about the weighted mean (written out
    here) equals its two degrees of freedom at the estimate.  Bad values are refused."""
    a, b, v1, v2 = 0.590, 0.596, 1e-6, 4e-6
    scatter = packing_scatter([([a, b], [v1, v2])])
    assert scatter.chi2 == pytest.approx((a - b) ** 2 / (v1 + v2), rel=1e-12)
    t = ((a - b) ** 2 - v1 - v2) / 2
    assert scatter.variance == pytest.approx(t, rel=1e-9)
    packings = [
        {"target": 1.0, "seed": s, "pressure": 1.0, "phi": x, "phi_err": math.sqrt(v)}
        for s, x, v in ((1, a, v1), (2, b, v2))
    ]
    (point,), _ = combine_packings(packings)
    w1, w2 = 1 / (v1 + t), 1 / (v2 + t)
    assert point["phi"] == pytest.approx((w1 * a + w2 * b) / (w1 + w2), abs=1e-14)
    assert point["phi_err"] == pytest.approx(1 / math.sqrt(w1 + w2), rel=1e-9)
    # Agreeing packings: no scatter, the inverse-variance mean.
    (point,), none = combine_packings([dict(packings[0]), dict(packings[1], phi=a + 1e-3)])
    assert none.variance == 0.0
    assert point["phi"] == pytest.approx((a / v1 + (a + 1e-3) / v2) / (1 / v1 + 1 / v2), abs=1e-14)
    values, variances = np.array([0.590, 0.597, 0.593]), np.array([1e-6, 2e-6, 5e-7])
    t = packing_scatter([(values, variances)]).variance
    w = 1 / (variances + t)
    mean = np.sum(w * values) / np.sum(w)
    assert np.sum(w * (values - mean) ** 2) == pytest.approx(2.0, rel=1e-9)
    for bad in ([np.nan, 0.59], [0.59, 0.6]):
        with pytest.raises(ParameterError, match="packing scatter needs"):
            packing_scatter([(bad, [1e-6, 0.0 if bad[0] == 0.59 else 1e-6])])


def assert_same_numbers(refit, committed, where: str) -> None:
    """Equal structure and strings, numbers equal to 1e-6 relative or 1e-12 absolute.

    Bit-equality would test one build of LAPACK and scipy: the committed tables were
    written on another, and roundoff alone moves the two-point fits' chi2 (zero in exact
    arithmetic, ~1e-25 here) and the flat threshold parameters by ~1e-7 relative, and so
    the standard errors computed at the stopping point by ~1e-6 (they are compared to
    1e-4: an error is itself uncertain by tens of per cent).
    """
    if isinstance(committed, dict):
        assert refit.keys() == committed.keys(), where
        for key in committed:
            assert_same_numbers(refit[key], committed[key], f"{where}.{key}")
    elif isinstance(committed, list):
        assert len(refit) == len(committed), where
        for i, (a, b) in enumerate(zip(refit, committed, strict=True)):
            assert_same_numbers(a, b, f"{where}[{i}]")
    elif isinstance(committed, float):
        rel = 1e-4 if ".stderr." in where else 1e-6
        assert refit == pytest.approx(committed, rel=rel, abs=1e-12), where
    else:
        assert refit == committed, where


RUNS = Path(__file__).resolve().parents[1] / "docs" / "data" / "calibration_runs"


def test_committed_calibrations_refit_to_their_committed_closures(tmp_path, capsys):
    """The documented poolings of the committed runs give the committed closures (the three
    seeds of docs/data/calibration_seeds, pooled as packings); the five pressures of one seed
    choose a threshold whose sharpness the data do not determine, and the summary says so."""
    import tomllib

    seeds = [
        "calib_quick",
        "calib_dense",
        "calib_knee",
        "calib_low_preshear",
        "calib_knee_seed7",
        "calib_seed7_rest",
        "calib_seed11",
    ]
    out = tmp_path / "seeds"
    assert main(["dem", "fit-closure", *(str(RUNS / r) for r in seeds), "--output", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "calib_dense replaces" in printed and "calib_low_preshear replaces" in printed
    refit = tomllib.loads((out / "closure.toml").read_text())
    committed_path = RUNS.parent / "calibration_seeds" / "closure.toml"
    committed = tomllib.loads(committed_path.read_text())
    for table in ("closure", "quasi_static", "packings", "friction"):
        assert_same_numbers(refit[table], committed[table], table)
    for name, error in committed["closure"]["stderr"].items():
        # the threshold's p_knee and k lie along a flat valley (k = 1.5 +- 0.3): another
        # scipy/LAPACK build stops ~1e-7 away; anything that changes the fit moves it by more
        assert abs(refit["closure"][name] - committed["closure"][name]) < 1e-5 * error, name
    assert refit["packings"]["dof"] == 16
    one_seed = [str(RUNS / "calib_quick"), str(RUNS / "calib_dense")]
    assert main(["dem", "fit-closure", *one_seed, "--output", str(tmp_path / "one")]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("closure threshold:")
    assert "k not determined by the data" in printed
