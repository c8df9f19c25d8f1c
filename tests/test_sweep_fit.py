"""Sweeps and fits: known answers, synthetic data with known parameters, error paths."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from dilatancy import ParameterError, PlaneShear, solve_plane_shear
from dilatancy.cli import main
from dilatancy.fitting import fit_profile, read_profile
from dilatancy.options import case_from_options
from dilatancy.sweep import check_swept_values, parse_values, run_sweep

BASE = {"gap": 40.0, "wall_phi": 0.56, "mean_phi": 0.585}


def test_parse_values():
    np.testing.assert_allclose(parse_values("slip", "0.5:2:4"), [0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(parse_values("slip", "1,3"), [1.0, 3.0])
    with pytest.raises(ParameterError, match="`slip` must be a number, a list") as error:
        parse_values("slip", "1:2")
    # The library names the parameter; the command line shows it as its option.
    from dilatancy.cli.messages import cli_message

    assert cli_message(str(error.value)).startswith("--slip must be a number, a list")


def test_sweep_matches_single_solves_and_closed_form():
    axes = {"slip": np.array([0.5, 1.5]), "friction_ratio": np.array([0.2, 0.6, 1.0])}
    ds = run_sweep({**BASE, "constant_phi": True}, axes, workers=2)
    assert ds["slip_moving_wall"].dims == ("slip", "friction_ratio")
    assert int(ds.attrs["failed"]) == 0
    for K in axes["slip"]:
        for r in axes["friction_ratio"]:
            zeta = np.sqrt(1 - r) / 10
            W = 40.0
            if zeta == 0:
                slip = K / (W + 2 * K)
            else:
                beta = K * zeta * np.cosh(W * zeta / 2) + np.sinh(W * zeta / 2)
                slip = 0.5 - np.sinh(zeta * W / 2) / (2 * beta)
            got = ds["slip_moving_wall"].sel(slip=K, friction_ratio=r)
            assert float(got) == pytest.approx(slip, abs=1e-10)
    single = solve_plane_shear(
        PlaneShear(gap=40, slip=1.5, friction_ratio=0.6, wall_phi=0.56, mean_phi=0.585)
    ).summary()
    ds2 = run_sweep(
        BASE, {"slip": np.array([0.5, 1.5]), "friction_ratio": np.array([0.6])}, workers=1
    )
    for key, value in single.items():
        assert float(ds2[key].sel(slip=1.5, friction_ratio=0.6)) == pytest.approx(value, rel=1e-9)


def test_sweep_records_failures_without_stopping():
    ds = run_sweep(
        {**BASE, "friction_ratio": 0.33},
        {"mid_velocity": np.array([0.5, 0.99]), "slip": np.array([1.0])},
        workers=1,
    )
    assert ds["status"].values.tolist() == [[0], [2]]
    assert np.isnan(ds["phi_wall"].values[1, 0]) and ds.attrs["failed"] == 1


def test_sweep_refuses_bad_axes():
    with pytest.raises(ParameterError, match="cannot sweep 'gravity'"):
        run_sweep(BASE, {"gravity": np.array([1.0])})
    with pytest.raises(ParameterError, match="both fixed and swept"):
        run_sweep(BASE, {"gap": np.array([30.0, 40.0])})


def test_sweep_cli_writes_netcdf_and_csv(tmp_path, capsys):
    nc, csv = tmp_path / "s.nc", tmp_path / "s.csv"
    args = [
        "sweep",
        "--gap",
        "40",
        "--wall-phi",
        "0.56",
        "--mean-phi",
        "0.585",
        "--slip",
        "0.5:2:3",
        "--friction-ratio",
        "0.1,0.5",
    ]
    assert main([*args, "--workers", "2", "--output", str(nc)]) == 0
    with xr.open_dataset(nc) as ds:
        assert ds["shear_decay_length"].shape == (3, 2)
        assert ds.attrs["gap"] == 40.0
    assert main([*args, "--output", str(csv)]) == 0
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("slip,friction_ratio,slip_moving_wall") and len(lines) == 7
    assert all(line.rsplit(",", 1)[1] == "0" for line in lines[1:])  # status: integer codes
    code = main(["sweep", *args[1:], "--slip", "1:x:3", "--output", str(csv)])
    assert code != 0 and "--slip must be a number" in capsys.readouterr().err


def write_profile(path, data, columns=("y", "u", "phi", "u_err", "phi_err")):
    """A profile CSV in the DEM format, full precision."""
    rows = np.column_stack([data[c] for c in columns])
    lines = [",".join(columns), *(",".join(repr(float(v)) for v in row) for row in rows)]
    path.write_text("\n".join(lines) + "\n")
    return path


TRUE = {"slip": 1.65, "friction_ratio": 0.33, "wall_phi": 0.56}


def synthetic(seed, noise_u=0.004, noise_phi=0.001, mid=0.5, gravity=False):
    """A DEM-like profile: bins of 2 d_p, values at bin centres, with Gaussian noise."""
    if gravity:
        case = PlaneShear(
            gap=23,
            slip=1.65,
            friction_ratio=0.33,
            wall_phi=0.59,
            gravity=True,
            normal_stress=23.0,
            base_at=10.0,
        )
    else:
        case = PlaneShear(
            gap=40, mean_phi=0.585, mid_velocity=mid, slip=1.65, friction_ratio=0.33, wall_phi=0.56
        )
    y = np.arange(1.0, case.gap, 2.0)
    f = solve_plane_shear(case).fields(y)
    rng = np.random.default_rng(seed)
    return {
        "y": y,
        "u": f["u"] + noise_u * rng.normal(size=y.size),
        "phi": f["phi"] + noise_phi * rng.normal(size=y.size),
        "u_err": np.full(y.size, noise_u),
        "phi_err": np.full(y.size, noise_phi),
    }


def test_fit_recovers_known_parameters_within_reported_errors():
    """Over 12 noisy realisations the pulls (fit - true)/stderr behave like N(0, 1): at
    least 85 % within 2 standard errors, none beyond 4, spread between 0.6 and 1.5 (a
    fit that misreports its errors, or is biased, fails).  With correct errors about 5 %
    of pulls exceed 2, so requiring every one inside would fail by chance."""
    pulls = []
    for seed in range(12):
        fit = fit_profile(
            synthetic(seed),
            {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57},
            ["slip", "friction_ratio", "wall_phi"],
        )
        pulls.append([(fit.values[k] - v) / fit.stderr[k] for k, v in TRUE.items()])
        assert fit.dof == 2 * 20 - 3 and fit.weighted
    pulls = np.array(pulls)
    assert np.mean(np.abs(pulls) < 2) >= 0.85, pulls
    assert np.all(np.abs(pulls) < 4), pulls
    assert 0.6 < pulls.std() < 1.5, pulls.std()
    assert abs(pulls.mean()) < 0.5, pulls.mean()


def test_fit_without_noise_is_exact():
    data = synthetic(0, noise_u=1e-9, noise_phi=1e-9)
    fit = fit_profile(
        data,
        {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57},
        ["slip", "friction_ratio", "wall_phi"],
    )
    for name, value in TRUE.items():
        assert fit.values[name] == pytest.approx(value, rel=1e-6)


def test_fit_member_of_the_family():
    """A state with the band nearer one wall is a member, found through mid-velocity."""
    data = synthetic(1, mid=0.3)
    fit = fit_profile(
        data,
        {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.56},
        ["slip", "friction_ratio", "mid_velocity"],
    )
    assert abs(fit.values["mid_velocity"] - 0.3) < 2 * fit.stderr["mid_velocity"]
    assert abs(fit.values["slip"] - 1.65) < 2 * fit.stderr["slip"]


def test_fit_gravity_case():
    data = synthetic(2, gravity=True)
    options = {
        "gap": 23.0,
        "gravity": True,
        "normal_stress": 23.0,
        "base_at": 10.0,
        "wall_phi": 0.59,
    }
    fit = fit_profile(data, options, ["slip", "friction_ratio"])
    assert abs(fit.values["slip"] - 1.65) < 2 * fit.stderr["slip"]
    assert abs(fit.values["friction_ratio"] - 0.33) < 2 * fit.stderr["friction_ratio"]


def test_fit_unweighted_scales_errors_by_the_residual():
    data = synthetic(3)
    del data["u_err"], data["phi_err"]
    fit = fit_profile(
        data, {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57}, ["slip", "friction_ratio"]
    )
    assert not fit.weighted and fit.stderr["slip"] > 0


def test_fit_refuses_what_the_data_cannot_constrain():
    data = synthetic(0)
    del data["phi"], data["phi_err"]
    # Without phi data and with constant phi nothing depends on the wall volume fraction:
    # the fit says so (an infinite error), and still determines the slip.
    fit = fit_profile(
        data,
        {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57, "constant_phi": True,
         "friction_ratio": 0.33},
        ["slip", "wall_phi"],
    )  # fmt: skip
    assert fit.undetermined == ["wall_phi"] and fit.stderr["wall_phi"] == np.inf
    assert 0 < fit.stderr["slip"] < 0.1 * fit.values["slip"]
    with pytest.raises(ParameterError, match="cannot fit 'speed'"):
        fit_profile(data, {"gap": 40.0, "mean_phi": 0.585}, ["speed"])


def test_fit_cli_writes_json_and_plot(tmp_path, capsys):
    data = synthetic(0)
    path = write_profile(tmp_path / "dem.csv", data)
    out = tmp_path / "fit.json"
    code = main(
        [
            "fit",
            str(path),
            "--gap",
            "40",
            "--mean-phi",
            "0.585",
            "--wall-phi",
            "0.57",
            "--free",
            "slip,friction-ratio,wall-phi",
            "--output",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    report = json.loads(out.read_text())
    assert set(report["slip"]) == {"value", "stderr"}
    assert np.array(report["correlation"]).shape == (3, 3)
    assert {"chi2", "residual_rms", "fixed"} <= set(report)
    assert report["fixed"]["gap"] == 40.0
    assert (tmp_path / "fit.png").read_bytes()[:4] == b"\x89PNG"
    assert read_profile(path)["u"].size == 20


def test_fit_cli_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("y,v\n1,2\n3,4\n")
    code = main(
        [
            "fit",
            str(bad),
            "--gap",
            "40",
            "--mean-phi",
            "0.585",
            "--wall-phi",
            "0.57",
            "--free",
            "slip",
            "--output",
            str(tmp_path / "f.json"),
        ]
    )
    err = capsys.readouterr().err
    assert code != 0 and "has no column 'u'" in err and err.count("\n") == 1


def test_fit_start_outside_bounds_is_refused():
    data = synthetic(0)
    with pytest.raises(ParameterError, match=r"friction_ratio \(start of the fit\) must be in"):
        fit_profile(
            data,
            {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57, "friction_ratio": 1.5},
            ["slip", "friction_ratio"],
        )


def test_fit_to_bin_averaged_data():
    """Data averaged over 2 d_p bins (as DEM profiles are): fitting bin averages recovers
    the parameters exactly; comparing point values at bin centres is biased."""
    from dilatancy.fitting import bin_average_points

    case = PlaneShear(gap=40, mean_phi=0.585, slip=1.65, friction_ratio=0.33, wall_phi=0.56)
    y = np.arange(1.0, 40.0, 2.0)
    points, weights = bin_average_points(y, 2.0, 40.0)
    assert np.allclose(weights.sum(axis=1), 1.0)
    f = solve_plane_shear(case).fields(points.ravel())
    data = {k: (f[k].reshape(points.shape) * weights).sum(axis=1) for k in ("u", "phi")}
    data.update(y=y, u_err=np.full(y.size, 1e-6), phi_err=np.full(y.size, 1e-6))
    options = {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.57}
    binned = fit_profile(data, options, ["slip", "friction_ratio", "wall_phi"], bin_width=2.0)
    for name, value in TRUE.items():
        assert binned.values[name] == pytest.approx(value, rel=1e-5)
    pointwise = fit_profile(data, options, ["slip", "friction_ratio", "wall_phi"])
    assert abs(pointwise.values["wall_phi"] - 0.56) > 100 * pointwise.stderr["wall_phi"]
    for width in (0.0, 40.5):
        with pytest.raises(ParameterError, match=r"bin_width must be in \(0, 40\]"):
            fit_profile(data, options, ["slip"], bin_width=width)


def test_fit_cli_bin_width(tmp_path, capsys):
    data = synthetic(1)
    path = write_profile(tmp_path / "dem.csv", data)
    out = tmp_path / "fit.json"
    assert (
        main(
            [
                "fit",
                str(path),
                "--gap",
                "40",
                "--mean-phi",
                "0.585",
                "--wall-phi",
                "0.57",
                "--free",
                "slip,friction-ratio",
                "--bin-width",
                "2",
                "--output",
                str(out),
            ]
        )
        == 0
    )
    assert json.loads(out.read_text())["bin_width"] == 2.0


def test_fit_reports_parameters_at_a_bound():
    """Data from a fully rough wall (mu_w/mu = 1) fitted with the ratio free: it ends at
    its upper bound, and the result says so."""
    case = PlaneShear(gap=40, mean_phi=0.585, slip=1.65, friction_ratio=1.0, wall_phi=0.56)
    y = np.arange(1.0, 40.0, 2.0)
    f = solve_plane_shear(case).fields(y)
    rng = np.random.default_rng(5)
    data = {"y": y, "u": f["u"] + 0.002 * rng.normal(size=y.size), "u_err": np.full(y.size, 0.002)}
    fit = fit_profile(
        data,
        {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.56, "friction_ratio": 0.9},
        ["slip", "friction_ratio"],
    )
    assert "friction_ratio" in fit.at_bound and fit.values["friction_ratio"] == pytest.approx(1.0)
    assert "slip" not in fit.at_bound
    assert fit.to_json()["at_bound"] == ["friction_ratio"]


def test_fit_survives_trial_points_without_a_solution(monkeypatch):
    """A trial point where the model fails (here: the first one past slip = 1.3, which the
    fit must cross to reach the true 1.65) is a large residual, not the end of the fit:
    the trust region shortens its step and still finds the truth."""
    import dilatancy.fitting as fitting
    from dilatancy.errors import ConvergenceError

    data = synthetic(seed=2, noise_u=1e-9, noise_phi=1e-9)
    solve = fitting.solve_steady
    failures = []

    def flaky(case, **kwargs):
        if case.slip > 1.3 and not failures:
            failures.append(case.slip)
            raise ConvergenceError("volume-fraction problem did not converge", 1.0)
        return solve(case, **kwargs)

    monkeypatch.setattr(fitting, "solve_steady", flaky)
    fit = fit_profile(
        data,
        {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.56},
        ["slip", "friction_ratio"],
    )
    assert len(failures) == 1
    assert fit.values["slip"] == pytest.approx(1.65, rel=1e-6)
    assert fit.values["friction_ratio"] == pytest.approx(0.33, rel=1e-6)


def test_at_bound_is_the_optimum_on_a_bound_not_a_value_near_it():
    """A straight line through the origin fitted with an intercept bounded below by 0:
    data with a negative intercept put the optimum on the bound (flagged, even a few 1e-6
    inside it as the solver stops), data with a positive one inside (not flagged)."""
    from dilatancy.least_squares import Parameter, minimise

    x = np.linspace(0, 1, 11)
    parameters = [Parameter("slip", 0.0, np.inf), Parameter("friction_ratio", 1e-6, 1.0)]
    for intercept, expected in ((-0.05, ["slip"]), (0.05, [])):
        data = intercept + 0.5 * x

        def residuals(theta, data=data):
            return (theta[0] + theta[1] * x - data) / 0.01

        optimum = minimise(residuals, parameters, [np.array([0.3, 0.3])])
        assert optimum.at_bound == expected
        if not expected:
            assert optimum.x[0] == pytest.approx(0.05, rel=1e-6)
    # The ratio's optimum beyond its upper bound: flagged at 1.
    data = 1.5 * x

    def steep(theta):
        return (theta[0] + theta[1] * x - data) / 0.01

    optimum = minimise(steep, parameters, [np.array([0.3, 0.3])])
    assert optimum.at_bound == ["friction_ratio"] and optimum.x[1] == 1.0
    # A squared length in [1e-3, 1e4] fitted at 0.025 is a decade from its bound: not
    # at it, and its error comes from steps of its own size, not of its range.
    wide = [Parameter("nonlocality", 1e-3, 1e4)]

    def quadratic(theta):
        return np.array([(theta[0] - 0.025) / 1e-3, 0.0])

    optimum = minimise(quadratic, wide, [np.array([1.0])])
    assert optimum.at_bound == [] and optimum.x[0] == pytest.approx(0.025, rel=1e-6)
    assert np.sqrt(optimum.covariance[0, 0]) == pytest.approx(1e-3, rel=1e-6)


def test_covariance_names_undetermined_directions_and_propagates_what_is_determined():
    """Two parameters entering only as their product: each undetermined (infinite
    variance), their product determined, with the error of a direct fit of it."""
    from dilatancy.least_squares import covariance, propagate

    x = np.linspace(0, 1, 20)
    a, b = 2.0, 3.0
    J = np.column_stack([b * x, a * x])  # d(a b x)/da, d(a b x)/db
    cov = covariance(J)
    assert np.all(np.isinf(np.diag(cov)))
    value, error = propagate(lambda t: t[0] * t[1], np.array([a, b]), J)
    assert value == pytest.approx(6.0)
    assert error == pytest.approx(1 / np.linalg.norm(x), rel=1e-6)  # sigma of c in c x
    _, ratio_error = propagate(lambda t: t[0] / t[1], np.array([a, b]), J)
    assert ratio_error == np.inf


def test_fit_names_parameters_the_profile_barely_constrains(tmp_path, capsys):
    """A linear profile without slip: the optimum is the corner of the fit's box, no slip
    and the fully rough wall (``mu_w/mu = 1``: no decay), and the report says both are on
    their bounds."""
    profile = tmp_path / "linear.csv"
    profile.write_text(
        "y,u,phi\n" + "".join(f"{y},{1 - y / 40:.6f},0.585\n" for y in range(1, 40, 2))
    )
    out = tmp_path / "f.json"
    args = ["fit", str(profile), "--gap", "40", "--mean-phi", "0.585", "--wall-phi", "0.56"]
    assert main([*args, "--free", "slip,friction-ratio", "--output", str(out)]) == 0
    report = json.loads(out.read_text())
    # The optimum is on the bounds (errors then describe no interval).
    assert report["slip"]["value"] == 0 and report["friction_ratio"]["value"] == 1
    assert report["at_bound"] == ["slip", "friction_ratio"]
    assert report["error_exceeds_value"] == []
    assert "slip = " in capsys.readouterr().out


@pytest.mark.parametrize("outer", ["40,70", "70,40"])
def test_a_value_valid_with_some_swept_values_is_a_case_in_either_order(tmp_path, outer):
    """R_i = 50 is valid with R_o = 70 only: the sweep runs, and its case with R_o = 40
    is status 2, whatever the order of the values; a value valid with none is refused."""
    out = tmp_path / "a.csv"
    args = ["sweep", "--flow", "annular-shear", "--slip", "1", "--friction-ratio", "0.3"]
    args += ["--wall-phi", "0.56", "--mean-phi", "0.585", "--workers", "1"]
    assert (
        main([*args, "--inner-radius", "20,50", "--outer-radius", outer, "--output", str(out)]) == 0
    )
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    status = {(float(r[0]), float(r[1])): int(r[-1]) for r in rows}
    assert status == {(20, 40): 0, (20, 70): 0, (50, 40): 2, (50, 70): 0}
    with pytest.raises(ParameterError, match="must be >= inner_radius \\+ 1 = 81"):
        check_swept_values(
            {"slip": 1.0, "friction_ratio": 0.3, "wall_phi": 0.56, "mean_phi": 0.585},
            {"inner_radius": np.array([20.0, 80.0]), "outer_radius": np.array([40.0, 70.0])},
            lambda case: case_from_options(case, "annular-shear"),
        )


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("1,0.9\n3,0.5\n3,0.4\n5,0.1\n", "row 3 repeats y = 3"),
        ("1,0.9\n5,0.1\n3,0.5\n", "row 3 goes back to y = 3"),
    ],
)
def test_a_profile_with_repeated_or_unsorted_rows_is_refused(tmp_path, capsys, rows, message):
    """Two rows at one y would fit a slip of 5e5 +- 1e10 with exit status 0: refused."""
    profile = tmp_path / "p.csv"
    profile.write_text("y,u\n" + rows)
    args = ["fit", str(profile), "--gap", "6", "--mean-phi", "0.585", "--constant-phi"]
    assert main([*args, "--free", "slip", "--output", str(tmp_path / "f.json")]) == 1
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    data = {"y": np.array([1.0, 3.0, 3.0]), "u": np.array([0.9, 0.5, 0.4])}
    with pytest.raises(ParameterError, match="must increase strictly"):
        fit_profile(data, {"gap": 6.0, "mean_phi": 0.585, "constant_phi": True}, ["slip"])


def test_a_profile_with_a_byte_order_mark_reads_like_one_without(tmp_path):
    """An Excel export (UTF-8 with a byte-order mark) has its first column named 'y'."""
    from dilatancy.fitting import read_profile

    profile = tmp_path / "excel.csv"
    profile.write_bytes("y,u\n1,0.9\n3,0.5\n".encode("utf-8-sig"))
    np.testing.assert_array_equal(read_profile(profile)["y"], [1.0, 3.0])


def test_mid_velocity_error_is_the_width_of_the_profile_likelihood():
    """The mid-velocity's error (propagated through every parameter of the member, not its
    family coordinate alone) against an independent estimate: refit the other parameters
    with the member fixed at m +- sigma and read sigma from the curvature of chi2(m)
    (chi2 rises by 1 over one standard error for weighted data)."""
    data = synthetic(1, mid=0.3)
    options = {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.56}
    fit = fit_profile(data, options, ["slip", "friction_ratio", "mid_velocity"])
    m, sigma = fit.values["mid_velocity"], fit.stderr["mid_velocity"]
    rise = 0.0
    for shifted in (m - sigma, m + sigma):
        start = {k: fit.values[k] for k in ("slip", "friction_ratio")}
        refit = fit_profile(
            data, {**options, **start, "mid_velocity": shifted}, ["slip", "friction_ratio"]
        )
        rise += refit.chi2 - fit.chi2
    profile_sigma = math.sqrt(2 * sigma**2 / rise)
    assert sigma == pytest.approx(profile_sigma, rel=0.01)


def test_fit_result_is_frozen_and_reports_one_line():
    """A fit's result cannot be changed after the fit; report() states each value with its
    error and chi2/dof, as the command line prints it."""
    import dataclasses

    data = synthetic(3)
    options = {"gap": 40.0, "mean_phi": 0.585, "wall_phi": 0.56, "friction_ratio": 0.33}
    fit = fit_profile(data, options, ["slip"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.chi2 = 0.0
    text = fit.report()
    assert text.startswith(f"slip = {fit.values['slip']:.6g} +- {fit.stderr['slip']:.2g}")
    assert text.endswith(f"; chi2/dof = {fit.chi2:.4g}/{fit.dof}")
