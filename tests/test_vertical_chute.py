"""Vertical chute flow (dilatancy.flows.vertical_chute), the flow added through the
registry: checks against a closed form, an independent solve_bvp formulation, the
balances, and the command line, sweep and fit reaching it by name alone."""

import json

import numpy as np
import pytest

from dilatancy import ParameterError, solve_steady
from dilatancy.cli import main
from dilatancy.fitting import fit_profile
from dilatancy.flows.vertical_chute import VerticalChute
from dilatancy.reference.chute_bvp import solve_chute_with_solve_bvp
from dilatancy.reference.closed_forms import chute_constant_phi

WALLS = dict(gap=40.0, slip=1.0, friction_ratio=0.5, wall_phi=0.58)


@pytest.mark.parametrize(
    ("gap", "ell", "friction_ratio", "slip"), [(40.0, 10.0, 0.5, 1.0), (40.0, 2.0, 0.8, 0.3)]
)
def test_constant_phi_is_the_airy_closed_form(gap, ell, friction_ratio, slip):
    case = VerticalChute(
        gap=gap,
        slip=slip,
        friction_ratio=friction_ratio,
        mean_phi=0.585,
        ell=ell,
        constant_phi=True,
    )
    x = np.linspace(0.0, gap / 2, 41)
    fields = solve_steady(case).fields(x)
    exact = chute_constant_phi(gap, slip, friction_ratio, ell, x)
    np.testing.assert_allclose(fields["u"], exact["u"], rtol=0, atol=1e-11)
    np.testing.assert_allclose(fields["shear_rate"], exact["shear_rate"], rtol=0, atol=1e-11)


@pytest.mark.parametrize(
    "condition", [{"friction": 0.36}, {"normal_stress": 60.0}, {"mean_phi": 0.6}]
)
def test_variable_phi_agrees_with_an_independent_solve_bvp_formulation(condition):
    case = VerticalChute(**WALLS, **condition)
    solution = solve_steady(case)
    reference = solve_chute_with_solve_bvp(case, tol=1e-9)
    x = np.linspace(0.0, case.gap / 2, 41)
    states = reference.sol(x)
    fields = solution.fields(x)
    np.testing.assert_allclose(fields["phi"], states[0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(fields["u"], states[4], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fields["p_c"], states[3], rtol=1e-9)
    assert solution.weight_per_wall == pytest.approx(reference.p[0], rel=1e-10)


def test_the_walls_carry_the_weight_and_the_flow_is_symmetric():
    solution = solve_steady(VerticalChute(**WALLS, friction=0.36))
    summary = solution.summary()
    # (3.2b) at the wall with the z-balance: |sigma_xz(0)| = weight per wall = mu_w P.
    assert summary["wall_stress_ratio"] == pytest.approx(0.5 * 0.36, rel=1e-12)
    assert summary["implied_friction"] == pytest.approx(0.36, rel=1e-12)
    x = np.linspace(0.0, 40.0, 81)
    f = solution.fields(x)
    np.testing.assert_allclose(f["u"], f["u"][::-1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(f["sigma_xz_over_mu"], -f["sigma_xz_over_mu"][::-1], atol=1e-12)
    assert f["u"][40] == pytest.approx(1.0, abs=1e-13)  # the unit: the axis velocity
    assert f["sigma_xz_over_mu"][40] == pytest.approx(0.0, abs=1e-12)
    # d(sigma_xz)/dx = -phi (the z-balance, sigma in units of mu: times the implied mu)
    stress = f["sigma_xz_over_mu"] * summary["implied_friction"]
    np.testing.assert_allclose(np.gradient(stress, x)[5:-5], -f["phi"][5:-5], rtol=0, atol=2e-3)
    # Slip (3.2a) at the wall: u(0) = K u'(0).
    assert f["u"][0] == pytest.approx(1.0 * f["shear_rate"][0], rel=1e-12)
    # The mean velocity by the trapezoidal rule on a fine grid.
    fine = np.linspace(0.0, 40.0, 4001)
    mean = np.trapezoid(solution.fields(fine)["u"], fine) / 40.0
    assert summary["mean_velocity"] == pytest.approx(mean, rel=1e-6)


def test_constant_phi_shear_stress_is_linear_and_zero_on_the_axis():
    solution = solve_steady(VerticalChute(**WALLS, friction=0.36, constant_phi=True))
    x = np.linspace(0.0, 40.0, 9)
    stress = solution.fields(x)["sigma_xz_over_mu"]
    P = solution.summary()["pressure"]
    np.testing.assert_allclose(stress, 0.5 * P * (1 - 2 * x / 40.0), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({}, "give one of friction"),
        ({"friction": 0.36, "mean_phi": 0.6}, "got friction, mean_phi"),
        ({"friction": -1.0}, "friction must be > 0"),
        ({"normal_stress": 0.0}, "normal_stress must be > 0"),
        ({"friction": 0.36, "wall_phi": None}, "wall_phi is required"),
    ],
)
def test_bad_input_is_refused_with_the_parameter_named(changes, message):
    with pytest.raises(ParameterError, match=message):
        VerticalChute(**{**WALLS, **changes})


def test_the_command_line_sweep_and_fit_reach_the_chute_by_name(tmp_path, capsys):
    common = ["--gap", "40", "--friction-ratio", "0.4", "--wall-phi", "0.58", "--friction", "0.36"]
    csv = tmp_path / "chute.csv"
    assert main(["vertical-chute", *common, "--slip", "0.7", "--output", str(csv)]) == 0
    assert csv.read_text().splitlines()[0] == "x,u,phi,p_c,shear_rate,sigma_xz_over_mu"
    sweep = tmp_path / "sweep.csv"
    args = ["sweep", "--flow", "vertical-chute", *common, "--slip", "0:2:3", "--workers", "1"]
    assert main([*args, "--output", str(sweep)]) == 0
    header = sweep.read_text().splitlines()[0].split(",")
    assert header[0] == "slip" and "implied_friction" in header
    # A fit of the profile just written recovers its slip and wall friction.
    data = np.genfromtxt(csv, delimiter=",", names=True)
    profile = {"x": data["x"][1:-1:4], "u": data["u"][1:-1:4], "phi": data["phi"][1:-1:4]}
    options = {"gap": 40.0, "wall_phi": 0.58, "friction": 0.36}
    fit = fit_profile(profile, options, ["slip", "friction_ratio"], flow="vertical-chute")
    assert fit.values["slip"] == pytest.approx(0.7, rel=1e-5)
    assert fit.values["friction_ratio"] == pytest.approx(0.4, rel=1e-5)
    out = tmp_path / "fit.json"
    code = main(
        [
            "fit",
            str(csv),
            "--flow",
            "vertical-chute",
            *common,
            "--free",
            "slip",
            "--output",
            str(out),
        ]
    )
    assert code == 0 and json.loads(out.read_text())["flow"] == "vertical-chute"
    capsys.readouterr()
    assert (
        main(
            [
                "vertical-chute",
                *common,
                "--slip",
                "1",
                "--model",
                "ngf",
                "--wall-speed",
                "1",
                "--output",
                str(tmp_path / "x.csv"),
            ]
        )
        == 1
    )
    assert "rate-dependent models are written for" in capsys.readouterr().err


def test_a_fit_frees_the_material_friction_the_flow_declares():
    """The chute declares the bounds of its own fittable option (friction) in its FLOW:
    the fit engine takes them from the registry, and recovers mu from a profile."""
    case = VerticalChute(**WALLS, friction=0.36)
    x = np.arange(1.0, 40.0, 2.0)
    f = solve_steady(case).fields(x)
    profile = {"x": x, "u": f["u"], "phi": f["phi"]}
    options = {"gap": 40.0, "slip": 1.0, "friction_ratio": 0.5, "wall_phi": 0.58}
    fit = fit_profile(profile, {**options, "friction": 0.3}, ["friction"], flow="vertical-chute")
    assert fit.values["friction"] == pytest.approx(0.36, rel=1e-6)
    with pytest.raises(ParameterError, match=r"must be in \[0.01, 5\]"):
        fit_profile(profile, {**options, "friction": 9.0}, ["friction"], flow="vertical-chute")


def test_compare_fits_both_rate_independent_models_to_a_chute_profile():
    """The comparison takes the chute's defaults from its registry entry (one wall phi,
    the pressure closed by the friction it is given, no family): Dsouza-Nott recovers the
    walls of a profile it made, constant phi fits its uniform phi in place of the
    friction, and the rate-dependent models, not written for the chute, say so."""
    from dilatancy.compare import compare_models, default_free

    case = VerticalChute(**WALLS, friction=0.36)
    x = np.arange(1.0, 40.0, 2.0)
    f = solve_steady(case).fields(x)
    profile = {"x": x, "u": f["u"], "phi": f["phi"]}
    options = {"gap": 40.0, "friction": 0.36, "slip": 0.7, "friction_ratio": 0.4}
    options["wall_phi"] = 0.57
    assert default_free("dsouza-nott", "vertical-chute", False) == [
        "slip",
        "friction_ratio",
        "wall_phi",
    ]
    dn, constant = compare_models(
        profile, options, ["dsouza-nott", "constant-phi"], flow="vertical-chute"
    )
    assert dn.ok and constant.ok, (dn.error, constant.error)
    assert dn.fit.values["slip"] == pytest.approx(1.0, rel=1e-5)
    assert dn.fit.values["friction_ratio"] == pytest.approx(0.5, rel=1e-5)
    assert dn.fit.values["wall_phi"] == pytest.approx(0.58, rel=1e-6)
    assert constant.free == ["slip", "friction_ratio", "mean_phi"]
    assert "friction" not in constant.fit.fixed  # the uniform phi closes P instead
    assert constant.fit.chi2 > 1e3 * dn.fit.chi2
    (ngf,) = compare_models(profile, {**options, "wall_speed": 1.0}, ["ngf"], flow="vertical-chute")
    assert not ngf.ok
    assert "written for plane-shear, annular-shear, not vertical-chute" in ngf.error
