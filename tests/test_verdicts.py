"""The verdict machinery: the walls every model sees, the uniform-load limit of constant
phi under gravity, the comparison's verdict, and the checker behind ``make validate``."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from dilatancy.compare import verdict
from dilatancy.models import solve_rate_model
from dilatancy.options import case_from_options
from dilatancy.simulation import solve_steady

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("model", ["local", "ngf", "bouzid"])
def test_rate_models_with_slip_shear_homogeneously_between_slipping_walls(model):
    """Uniform stress: homogeneous shear, so with the slip law (3.2a) at both walls
    ``u/u_w = 1 - (K + y) / (W + 2 K)`` exactly."""
    W, K = 20.0, 2.5
    solution = solve_rate_model(
        {"model": model, "gap": W, "wall_speed": 0.05, "slip": K}, "plane-shear"
    )
    y = np.linspace(0, W, 9)
    np.testing.assert_allclose(solution.velocity(y), 1 - (K + y) / (W + 2 * K), atol=1e-9)


@pytest.mark.parametrize("model", ["local", "ngf", "bouzid"])
def test_rate_models_obey_the_slip_law_at_both_annular_walls(model):
    """``u(R_i) - u_w = K s(R_i)`` and ``u(R_o) = -K_o s(R_o)`` with ``s = -gdot``."""
    K, K_o, speed = 1.0, 0.5, 0.05
    solution = solve_rate_model(
        {"model": model, "inner_radius": 10.0, "outer_radius": 12.0, "wall_speed": speed,
         "slip": K, "outer_slip": K_o, "static_friction": 0.1},
        "annular-shear",
    )  # fmt: skip
    f = solution.fields(np.array([10.0, 12.0]))
    rate = f["shear_rate"]
    assert rate[0] > 0 and rate[1] > 0  # sheared at both walls (mu_s below the stress)
    assert (f["u"][0] - 1) * speed == pytest.approx(-K * rate[0], rel=1e-8)
    assert f["u"][1] * speed == pytest.approx(K_o * rate[1], rel=1e-6)


def test_constant_phi_under_a_uniform_load_is_the_closed_form_of_a_rigid_base():
    """With gravity, constant phi takes ``Pi = p_c(y)`` in the non-local term.  Under a
    load much larger than the weight (``p_c ~ N``) the velocity equation is
    ``u''' = zeta^2 u'`` as without gravity; with the base (3.3) at ``y = W`` and slip at
    the moving wall, ``u = (cosh(zeta (W - y)) - 1) / (cosh(zeta W) - 1 + K zeta
    sinh(zeta W))``."""
    W, K, ratio, ell = 20.0, 1.65, 0.33, 10.0
    case = case_from_options(
        {"gap": W, "gravity": True, "normal_stress": 1e8, "wall_phi": 0.6, "slip": K,
         "friction_ratio": ratio, "constant_phi": True, "ell": ell},
        "plane-shear",
    )  # fmt: skip
    y = np.linspace(0, W, 11)
    zeta = np.sqrt(1 - ratio) / ell
    exact = (np.cosh(zeta * (W - y)) - 1) / (np.cosh(zeta * W) - 1 + K * zeta * np.sinh(zeta * W))
    np.testing.assert_allclose(solve_steady(case).velocity(y), exact, atol=1e-6)
    # The weight matters at N ~ phi W: the same closed form is then off (the test can fail).
    light = case_from_options(
        {"gap": W, "gravity": True, "normal_stress": 1.0, "wall_phi": 0.6, "slip": K,
         "friction_ratio": ratio, "constant_phi": True, "ell": ell},
        "plane-shear",
    )  # fmt: skip
    assert np.max(np.abs(solve_steady(light).velocity(y) - exact)) > 1e-2


def _row(model, acceptable, rms_u, aic=1.0):
    return {"model": model, "status": "ok", "acceptable": acceptable, "rms_u": rms_u, "aic": aic}


def test_rows_are_ranked_by_aic_among_acceptable_fits_then_by_rms_u():
    from dilatancy.compare import comparison_table

    class Fit:
        def __init__(self, chi2, acceptable, rms):
            self.chi2, self.dof, self.weighted = chi2, 10, True
            self.acceptable, self.probability = acceptable, 0.5 if acceptable else 0.0
            self.values, self.stderr, self.derived = {}, {}, {}
            self.at_bound, self.undetermined, self.unreliable_errors = [], [], None
            self.fixed = {}
            self.rms = rms

    from dilatancy import compare

    entries = []
    for name, chi2, ok, rms in (
        ("local", 5e3, False, 0.01), ("ngf", 12.0, True, 0.05), ("bouzid", 9.0, True, 0.06),
        ("dsouza-nott", 4e3, False, 0.02),
    ):  # fmt: skip
        entry = compare.ModelFit(name, [], Fit(chi2, ok, rms))
        entries.append(entry)
    entries.append(compare.ModelFit("constant-phi", [], error="no solution"))
    x = np.linspace(1.0, 9.0, 6)

    def predictions(entry, x, flow, bin_width):
        return {"u": np.full(x.shape, entry.fit.rms), "phi": np.zeros(x.shape)}

    original = compare._predictions
    compare._predictions = predictions
    try:
        data = {"y": x, "u": np.zeros(x.shape), "phi": np.zeros(x.shape)}
        rows = comparison_table(entries, data, "plane-shear", None)
    finally:
        compare._predictions = original
    assert [r["model"] for r in rows] == ["bouzid", "ngf", "local", "dsouza-nott", "constant-phi"]


def test_the_verdict_never_ranks_failed_fits_by_aic():
    rows = [_row("dsouza-nott", False, 0.17), _row("constant-phi", False, 0.05)]
    rows.append({"model": "ngf", "status": "failed", "reason": "x"})
    text = verdict(rows)
    assert text.startswith("No model describes these data within their errors")
    assert "Failed to fit: ngf." in text
    text = verdict([_row("ngf", True, 0.02), _row("local", False, 0.01)])
    assert text.startswith("Acceptable (chi-square probability >= 1 %): ngf;")


@pytest.fixture
def checker():
    sys.path.insert(0, str(ROOT / "docs" / "validation"))
    try:
        import validate
    finally:
        sys.path.pop(0)
    return validate


def test_validate_finds_one_changed_number_in_a_committed_comparison(checker, tmp_path):
    committed = ROOT / "docs" / "data" / "ps_dw1" / "models" / "comparison.json"
    data = json.loads(committed.read_text())
    assert checker.differences(data, json.loads(committed.read_text()), tmp_path) == []
    changed = json.loads(committed.read_text())
    changed["models"][0]["chi2"] *= 1 + 1e-5
    found = checker.differences(changed, data, tmp_path)
    assert len(found) == 1 and found[0].startswith(".models[0].chi2")
    # A fitted value may move within a thousandth of its error, not more, and never by
    # more than 1e-4 of itself (an undetermined value is not free to move).
    old = {"parameters": {"slip": {"value": 50.0, "stderr": 20.0}}}
    for shift, same in ((0.5e-3 * 20 * 0.4, True), (2e-3 * 20, False)):
        new = {"parameters": {"slip": {"value": 50.0 + shift, "stderr": 20.0}}}
        assert (checker.differences(new, old, tmp_path) == []) == same
    old = {"parameters": {"friction_ratio": {"value": 0.9954, "stderr": 6.2e4}}}
    new = {"parameters": {"friction_ratio": {"value": 0.5, "stderr": 6.2e4}}}
    assert checker.differences(new, old, tmp_path) != []


def test_validate_compares_printed_numbers_to_their_last_digit(checker, tmp_path):
    old = "| a | 0.0785 | 9.3 | 1.2e-05 |\n"
    assert checker.text_differences("| a | 0.0786 | 9.3 | 1.2e-05 |\n", old, tmp_path) == []
    assert checker.text_differences("| a | 0.0787 | 9.3 | 1.2e-05 |\n", old, tmp_path) != []
    assert checker.text_differences("| b | 0.0785 | 9.3 | 1.2e-05 |\n", old, tmp_path) != []


def test_validate_allows_only_the_known_differences_of_a_calibration(checker, tmp_path):
    import copy
    import tomllib

    path = ROOT / "docs" / "data" / "calibration" / "closure.toml"
    old = tomllib.loads(path.read_text())
    # A refit as today's fit-closure writes it: the threshold chosen, the committed power
    # law among its fits, the seed recorded as a list, the settings the runs do not share
    # left out, and a key the committed file does not have.
    new = copy.deepcopy(old)
    new["fits"]["threshold"] = {"phi_c": 0.59, "stderr": {"phi_c": 6e-4}, "acceptable": True}
    new["closure"] = {"form": "threshold", "phi_c": 0.59, "stderr": {"phi_c": 6e-4}}
    for key in ("seed", "preshear", "phi_tolerance"):
        del new["calibration"][key]
    new["calibration"]["seeds"] = [20200217]
    problems, known, added = checker.record_differences("calibration", new, old, tmp_path)
    assert problems == [] and len(known) == 4
    assert known[0] == (
        "closure choice: committed power-law, a refit chooses threshold "
        "(see validation.md section 1)"
    )
    assert "fits.threshold" in added and "calibration.seeds" in added
    # Anything else fails: another calibration, a number of the committed form's fit (the
    # closure in use), another choice, a committed number the refit lacks.
    assert checker.record_differences("calibration_2d", new, old, tmp_path)[0] != []
    changed = copy.deepcopy(new)
    changed["fits"]["power-law"]["alpha"] *= 1 + 1e-5
    problems = checker.record_differences("calibration", changed, old, tmp_path)[0]
    assert any(p.startswith("closure (as fits.power-law).alpha") for p in problems)
    assert any(p.startswith("fits.power-law.alpha") for p in problems)
    changed = copy.deepcopy(new)
    changed["closure"]["form"] = "nott-jackson-1992"
    assert checker.record_differences("calibration", changed, old, tmp_path)[0] != []
    changed = copy.deepcopy(new)
    del changed["friction"]["mu_s"]
    problems = checker.record_differences("calibration", changed, old, tmp_path)[0]
    assert problems == ["friction.mu_s: committed, not in the refit"]
