"""``dilatancy compare``: synthetic profiles made by one model, with noise, are ranked to
that model by AIC with its parameters recovered; failures are reported, not fatal."""

import json

import numpy as np
import pytest

from dilatancy.cli import main
from dilatancy.compare import compare_models, comparison_table, write_comparison
from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.rate_dependent import (
    ShearLoading,
    solve_local_mu_of_i,
    solve_nonlocal_fluidity,
)
from dilatancy.rheology.closures import NottJackson1992
from dilatancy.rheology.fluidity import MuOfI, NonlocalGranularFluidity
from dilatancy.simulation import solve_steady

pytest.importorskip("matplotlib")

R = np.arange(15.5, 40.0, 1.0)
ANNULUS = {"inner_radius": 15.0, "outer_radius": 40.0}
CLOSURE = {"alpha": 0.01, "phi_min": 0.7, "phi_max": 0.9069}


def _noisy(u, phi, seed, u_err=0.005, phi_err=0.003):
    rng = np.random.default_rng(seed)
    return {
        "r": R,
        "u": u + rng.normal(0, u_err, R.size),
        "phi": phi + rng.normal(0, phi_err, R.size),
        "u_err": np.full(R.size, u_err),
        "phi_err": np.full(R.size, phi_err),
    }


def test_a_fluidity_profile_is_ranked_to_ngf_with_its_parameters(tmp_path):
    loading = ShearLoading.annular(15.0, 40.0, wall_speed=0.05, pressure=1.0)
    truth = {"static_friction": 0.30, "cooperativity": 0.8}
    solution = solve_nonlocal_fluidity(loading, NonlocalGranularFluidity(0.30, 0.9377, 0.8))
    data = _noisy(solution.velocity(R), np.full(R.size, 0.82), seed=1)
    options = {**ANNULUS, **CLOSURE, "wall_speed": 0.05, "wall_phi": 0.82}
    fits = compare_models(data, options, ["dsouza-nott", "ngf", "local"], "annular-shear")
    rows = write_comparison(fits, data, "annular-shear", tmp_path)
    assert rows[0]["model"] == "ngf"
    for name, value in truth.items():
        fitted = rows[0]["parameters"][name]
        assert abs(fitted["value"] - value) < 3 * fitted["stderr"]
    assert rows[0]["phi"] == "uniform" and rows[0]["rms_phi"] == pytest.approx(0.003, rel=0.5)
    for name in ("comparison.csv", "comparison.json", "comparison.md", "comparison.png"):
        assert (tmp_path / name).stat().st_size > 0
    saved = json.loads((tmp_path / "comparison.json").read_text())
    assert [m["model"] for m in saved["models"]] == [r["model"] for r in rows]
    # k counts the slip, the two material parameters and the uniform phi.
    assert rows[0]["free"] == ["slip", "static_friction", "cooperativity", "uniform_phi"]
    assert saved["models"][0]["aic"] == pytest.approx(rows[0]["chi2"] + 2 * 4)
    assert rows[0]["acceptable"] and saved["verdict"].startswith("Acceptable")
    # The uniform phi is the weighted mean of the data's phi; the data do not slip.
    assert rows[0]["parameters"]["uniform_phi"]["value"] == pytest.approx(np.mean(data["phi"]))
    assert rows[0]["parameters"]["slip"]["value"] < 3 * rows[0]["parameters"]["slip"]["stderr"]


def test_a_dilatant_profile_is_ranked_to_dsouza_nott(tmp_path):
    closure = NottJackson1992(alpha=0.01, phi_min=0.7, phi_max=0.9069)
    case = AnnularShear(
        15.0, 40.0, slip=0.5, friction_ratio=0.6, wall_phi=0.78, mean_phi=0.83, closure=closure
    )
    fields = solve_steady(case).fields(R)
    data = _noisy(fields["u"], fields["phi"], seed=2)
    options = {**ANNULUS, **CLOSURE, "wall_phi": 0.78, "mean_phi": 0.83, "wall_speed": 0.05}
    fits = compare_models(
        data, options, ["dsouza-nott", "constant-phi", "ngf", "local"], "annular-shear"
    )
    rows = write_comparison(fits, data, "annular-shear", tmp_path, plot=False)
    assert rows[0]["model"] == "dsouza-nott"
    best = rows[0]["parameters"]
    for name, value in (("slip", 0.5), ("friction_ratio", 0.6), ("wall_phi", 0.78)):
        assert abs(best[name]["value"] - value) < 3 * best[name]["stderr"]
    assert rows[0]["phi"] == "profile"
    assert rows[0]["reduced_chi2"] < 2 < rows[1]["reduced_chi2"]


def test_a_local_profile_prefers_the_local_law_and_failures_are_reported(tmp_path, capsys):
    loading = ShearLoading.annular(15.0, 40.0, wall_speed=0.05, pressure=1.0)
    law = MuOfI(0.35, 0.6435, 0.279)
    data = _noisy(solve_local_mu_of_i(loading, law).velocity(R), np.full(R.size, 0.8), seed=3)
    profile = tmp_path / "profile.csv"
    columns = ["r", "u", "phi", "u_err", "phi_err"]
    np.savetxt(profile, np.column_stack([data[c] for c in columns]), delimiter=",",
               header=",".join(columns), comments="")  # fmt: skip
    out = tmp_path / "cmp"
    args = [
        "compare", str(profile), "--flow", "annular-shear", "--inner-radius", "15",
        "--outer-radius", "40", "--wall-speed", "0.05", "--models", "local,ngf,dsouza-nott",
        "--free", "dsouza-nott:slip,friction-ratio", "--output", str(out),
    ]  # fmt: skip
    # A model that fails: the table is written, the exit status is 1.
    assert main(args) == 1
    captured = capsys.readouterr()
    printed = captured.out
    assert "dsouza-nott could not be fitted" in captured.err
    rows = json.loads((out / "comparison.json").read_text())["models"]
    assert rows[0]["model"] == "local"
    fitted = rows[0]["parameters"]["static_friction"]
    assert abs(fitted["value"] - 0.35) < 3 * fitted["stderr"]
    # Dsouza-Nott with the default closure (phi_max = 0.63 for spheres) cannot hold these
    # area fractions: reported as failed with its reason; the others still come out.
    failed = [r for r in rows if r["status"] == "failed"]
    assert [r["model"] for r in failed] == ["dsouza-nott"] and "mean_phi" in failed[0]["reason"]
    assert "fit failed" in printed
    assert main([*args[:-2], "--free", "nope:a", "--output", str(tmp_path / "x")]) == 1
    assert "--free names an unknown model 'nope'" in capsys.readouterr().err
    bad_models = [*args[:11], "local,nope", *args[12:-2], "--output", str(tmp_path / "y")]
    assert main(bad_models) == 1
    assert "--models names an unknown model 'nope'" in capsys.readouterr().err
    twice = [*args[:-4], "--free", "local:static-friction,static-friction"]
    assert main([*twice, "--output", str(tmp_path / "w")]) == 1
    assert "--free local: names 'static_friction' twice" in capsys.readouterr().err
    # Without --wall-speed the rate-dependent models cannot be fitted: an input error
    # before any fit (not "fit failed" rows and exit status 0).
    no_speed = [*args[:7], *args[9:-2], "--output", str(tmp_path / "z")]
    assert main(no_speed) == 2  # a missing option: a malformed command line
    err = capsys.readouterr().err
    assert "missing required option --wall-speed" in err and "local, ngf" in err
    assert not (tmp_path / "z" / "comparison.json").exists()


def test_fit_takes_a_rate_dependent_model(tmp_path, capsys):
    loading = ShearLoading.annular(15.0, 40.0, wall_speed=0.05, pressure=1.0)
    solution = solve_nonlocal_fluidity(loading, NonlocalGranularFluidity(0.30, 0.9377, 0.8))
    data = _noisy(solution.velocity(R), np.full(R.size, 0.82), seed=4)
    profile = tmp_path / "profile.csv"
    columns = ["r", "u", "phi", "u_err", "phi_err"]
    np.savetxt(profile, np.column_stack([data[c] for c in columns]), delimiter=",",
               header=",".join(columns), comments="")  # fmt: skip
    out = tmp_path / "fit.json"
    args = [
        "fit", str(profile), "--flow", "annular-shear", "--model", "ngf", "--inner-radius",
        "15", "--outer-radius", "40", "--wall-speed", "0.05", "--mean-phi", "0.82",
        "--free", "static-friction,cooperativity", "--output", str(out),
    ]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    report = json.loads(out.read_text())
    assert report["model"] == "ngf" and report["dof"] == 2 * R.size - 2
    for name, value in (("static_friction", 0.30), ("cooperativity", 0.8)):
        assert abs(report[name]["value"] - value) < 3 * report[name]["stderr"]
    assert main([*args[:-4], "--free", "friction-ratio", "--output", str(out)]) == 1
    assert "cannot fit 'friction_ratio' with --model ngf" in capsys.readouterr().err


def test_a_gradient_expansion_profile_is_ranked_to_bouzid_with_its_length():
    from dilatancy.flows.rate_dependent import solve_bouzid
    from dilatancy.rheology.fluidity import BouzidGradientExpansion

    loading = ShearLoading.annular(15.0, 40.0, wall_speed=0.05, pressure=1.0)
    model = BouzidGradientExpansion(MuOfI(), nonlocality=2.0)
    data = _noisy(solve_bouzid(loading, model).velocity(R), np.full(R.size, 0.82), seed=5)
    options = {**ANNULUS, "wall_speed": 0.05}
    fits = compare_models(data, options, ["bouzid", "ngf", "local"], "annular-shear")
    rows = comparison_table(fits, data, "annular-shear", None)
    assert rows[0]["model"] == "bouzid"
    assert rows[0]["free"] == ["slip", "nonlocality", "uniform_phi"]
    fitted = rows[0]["parameters"]["nonlocality"]
    assert abs(fitted["value"] - 2.0) < 3 * fitted["stderr"] and fitted["stderr"] < 0.5


def test_a_constant_phi_profile_is_ranked_to_constant_phi():
    closure = NottJackson1992(alpha=0.01, phi_min=0.7, phi_max=0.9069)
    case = AnnularShear(
        15.0, 40.0, slip=0.5, friction_ratio=0.6, mean_phi=0.83, closure=closure,
        constant_phi=True,
    )  # fmt: skip
    fields = solve_steady(case).fields(R)
    data = _noisy(fields["u"], fields["phi"], seed=6)
    options = {**ANNULUS, **CLOSURE, "wall_phi": 0.83, "mean_phi": 0.83, "wall_speed": 0.05}
    fits = compare_models(data, options, ["constant-phi", "dsouza-nott", "local"], "annular-shear")
    rows = comparison_table(fits, data, "annular-shear", None)
    assert [r["model"] for r in rows[:2]] == ["constant-phi", "dsouza-nott"]
    for name, value in (("slip", 0.5), ("friction_ratio", 0.6)):
        fitted = rows[0]["parameters"][name]
        assert abs(fitted["value"] - value) < 3 * fitted["stderr"]


def test_a_profile_without_phi_or_errors_is_scored_by_its_sum_of_squares(tmp_path, capsys):
    """No errors: AIC from the sum of squares (n ln(S/n) + 2k), so a better fit with more
    parameters can win; no phi: a velocity panel only."""
    from dilatancy.compare import information_criteria

    loading = ShearLoading.annular(15.0, 40.0, wall_speed=0.05, pressure=1.0)
    solution = solve_nonlocal_fluidity(loading, NonlocalGranularFluidity(0.30, 0.9377, 0.8))
    u = solution.velocity(R) + np.random.default_rng(8).normal(0, 0.002, R.size)
    profile = tmp_path / "profile.csv"
    np.savetxt(profile, np.column_stack([R, u]), delimiter=",", header="r,u", comments="")
    out = tmp_path / "cmp"
    args = [
        "compare", str(profile), "--flow", "annular-shear", "--inner-radius", "15",
        "--outer-radius", "40", "--wall-speed", "0.05", "--models", "ngf,local",
        "--output", str(out),
    ]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    rows = json.loads((out / "comparison.json").read_text())["models"]
    assert rows[0]["model"] == "ngf" and not rows[0]["weighted"]
    n = R.size
    for row in rows:
        aic, bic = information_criteria(row["chi2"], row["free_parameters"], n, False)
        assert row["aic"] == pytest.approx(aic) and row["bic"] == pytest.approx(bic)
        assert row["rms_phi"] is None
    assert (out / "comparison.png").stat().st_size > 0
    # Every fit failing is an error, not an empty comparison.
    # (Dsouza-Nott with the default closure, phi_max = 0.63 for spheres, cannot hold an
    # area fraction of discs.)
    none = [*args[:-4], "--models", "dsouza-nott", "--wall-phi", "0.82", "--mean-phi", "0.83"]
    assert main([*none, "--output", str(tmp_path / "none")]) == 1
    assert "no model could be fitted" in capsys.readouterr().err
