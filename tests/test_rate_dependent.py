"""Rate-dependent competitors (local mu(I), nonlocal granular fluidity) in plane and
annular shear: closed forms, an independent formulation, limits and bad input."""

import warnings

import numpy as np
import pytest

from dilatancy.errors import ParameterError
from dilatancy.flows.rate_dependent import (
    ShearLoading,
    fluidity_problem,
    solve_bouzid,
    solve_local_mu_of_i,
    solve_nonlocal_fluidity,
)
from dilatancy.reference.fluidity_bvp import (
    solve_bouzid_with_solve_bvp,
    solve_fluidity_with_solve_bvp,
)
from dilatancy.rheology.fluidity import (
    GLASS_BEADS,
    BouzidGradientExpansion,
    MuOfI,
    NonlocalGranularFluidity,
)
from dilatancy.solvers.collocation import solve

ANNULUS = ShearLoading.annular(20.0, 60.0, wall_speed=0.05, pressure=1.0)
GRAVITY = ShearLoading.plane(23.0, wall_speed=1.0, pressure=23.0, gravity_phi=0.6)


def test_local_law_in_plane_shear_without_gravity_is_homogeneous():
    """Uniform stress: uniform shear, ``mu_w = mu(u_w / (W sqrt p))`` of the full law."""
    law = MuOfI()
    loading = ShearLoading.plane(20.0, wall_speed=0.5, pressure=2.0)
    solution = solve_local_mu_of_i(loading, law)
    inertia = 0.5 / 20.0 / np.sqrt(2.0)
    assert solution.wall_friction == pytest.approx(float(law.friction(inertia)), rel=1e-13)
    y = np.linspace(0.0, 20.0, 11)
    np.testing.assert_allclose(solution.fields(y)["u"], 1 - y / 20, atol=1e-13)
    np.testing.assert_allclose(solution.fields(y)["inertia_number"], inertia, rtol=1e-12)


def test_mu_of_i_inverts_and_names_its_limits():
    law = MuOfI()
    mu = np.array([0.39, 0.45, 0.6])
    np.testing.assert_allclose(law.friction(law.inertia_number(mu)), mu, rtol=1e-14)
    assert law.inertia_number(0.3) == 0.0  # below yield: rigid
    assert law.slope == pytest.approx(0.9377, abs=2e-4)  # Henann & Kamrin's b
    with pytest.raises(ParameterError, match="mu_2"):
        law.inertia_number(0.7)
    with pytest.raises(ParameterError, match="limit_friction"):
        MuOfI(static_friction=0.5, limit_friction=0.4)
    # Any speed has a steady state: mu -> mu_2 as I -> infinity.
    fast = solve_local_mu_of_i(ShearLoading.plane(10.0, wall_speed=50.0, pressure=1.0), law)
    assert law.static_friction < fast.wall_friction < law.limit_friction


def test_the_linear_law_is_the_tangent_of_the_full_law_at_yield():
    """``mu = mu_s + b I`` with ``b = (mu_2 - mu_s)/I_0``, the slope of the full law at
    ``I = 0`` (a one-sided difference); both laws invert."""
    full = MuOfI()
    linear = MuOfI(linear=True)
    i = np.array([0.0, 0.01, 0.1, 0.5])
    b = (full.limit_friction - full.static_friction) / full.inertia_scale
    np.testing.assert_allclose(linear.friction(i), full.static_friction + b * i, rtol=1e-15)
    h = 1e-7
    assert (full.friction(h) - full.static_friction) / h == pytest.approx(b, rel=1e-5)
    for law in (full, linear):
        np.testing.assert_allclose(law.inertia_number(law.friction(i)), i, atol=1e-15)
    # mu_2 itself is out of reach of the full law (I -> infinity), not of the linear one
    with pytest.raises(ParameterError, match="reaches mu_2"):
        full.inertia_number(full.limit_friction)
    assert linear.inertia_number(linear.limit_friction) == pytest.approx(full.inertia_scale)


@pytest.mark.parametrize(
    "law, changes, match",
    [
        (MuOfI, {"static_friction": 0.0}, "static_friction must be > 0, got 0.0"),
        (MuOfI, {"inertia_scale": 0.0}, "inertia_scale must be > 0, got 0.0"),
        (MuOfI, {"inertia_scale": np.nan}, "inertia_scale"),
        (MuOfI, {"limit_friction": MuOfI().static_friction}, "must exceed static_friction"),
        (BouzidGradientExpansion, {"nonlocality": 0.0}, r"nonlocality \(nu\) must be > 0"),
        (BouzidGradientExpansion, {"nonlocality": np.inf}, "nonlocality"),
        (NonlocalGranularFluidity, {"amplitude": 0.0}, "amplitude must be > 0"),
    ],
)
def test_rate_dependent_parameters_are_refused_at_their_limits(law, changes, match):
    with pytest.raises(ParameterError, match=match):
        law(**changes)


def test_the_cooperativity_length_diverges_at_yield_without_a_warning():
    """``xi = A / sqrt(|mu - mu_s|)``: infinite at ``mu = mu_s``, symmetric about it."""
    mu_s, A = GLASS_BEADS.static_friction, GLASS_BEADS.amplitude
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xi = GLASS_BEADS.cooperativity_length(np.array([mu_s, mu_s + 0.04, mu_s - 0.04]))
    assert xi[0] == np.inf
    np.testing.assert_allclose(xi[1:], A / 0.2, rtol=1e-12)


def test_ngf_in_plane_shear_without_gravity_is_the_local_law():
    """Uniform stress and zero flux: ``g = g_loc`` everywhere, so ``mu = mu_s + b I``."""
    loading = ShearLoading.plane(20.0, wall_speed=0.2, pressure=1.0)
    solution = solve_nonlocal_fluidity(loading, GLASS_BEADS)
    inertia = 0.2 / 20.0
    expected = GLASS_BEADS.static_friction + GLASS_BEADS.friction_slope * inertia
    assert solution.wall_friction == pytest.approx(expected, rel=1e-13)
    y = np.linspace(0.0, 20.0, 9)
    fields = solution.fields(y)
    np.testing.assert_allclose(fields["u"], 1 - y / 20, atol=1e-12)
    np.testing.assert_allclose(
        fields["fluidity"], GLASS_BEADS.local_fluidity(expected, 1.0), rtol=1e-12
    )


@pytest.mark.parametrize("loading", [ANNULUS, GRAVITY], ids=["annular", "gravity"])
def test_ngf_agrees_with_an_independent_solve_bvp_formulation(loading):
    solution = solve_nonlocal_fluidity(loading, GLASS_BEADS)
    mu_w, x, u = solve_fluidity_with_solve_bvp(loading, GLASS_BEADS, tol=1e-8, nodes=2000)
    assert solution.wall_friction == pytest.approx(mu_w, abs=1e-10)
    np.testing.assert_allclose(solution.velocity(x), u, atol=1e-9)
    # The layer yields inside: the solve split it there, and the split is the yield point.
    split = solution.convergence["yield_point"]
    assert split is not None
    assert solution.fields(np.array([split]))["friction"][0] == pytest.approx(
        GLASS_BEADS.static_friction, rel=1e-9
    )
    # No slip at either wall.
    a, b = loading.domain
    np.testing.assert_allclose(solution.velocity(np.array([a, b])), [1.0, 0.0], atol=1e-12)


def test_the_split_at_the_yield_point_restores_spectral_accuracy():
    """One Chebyshev expansion across the kink at ``mu = mu_s`` converges algebraically:
    at tol 1e-8 it is hundreds of points and still ~1e-7 off in mu_w; split there, 65
    points are right to roundoff (against the independent solve_bvp formulation)."""
    mu_w, _, _ = solve_fluidity_with_solve_bvp(ANNULUS, GLASS_BEADS, tol=1e-8, nodes=2000)
    local = solve_local_mu_of_i(ANNULUS, GLASS_BEADS.local_law)
    whole = solve(
        fluidity_problem(ANNULUS, GLASS_BEADS),
        {"h": lambda xi: np.maximum(local.shear_rate(20.0 + 40.0 * xi) * (1 + 2 * xi) ** 2, 1e-5)},
        [local.wall_friction],
        tol=1e-8,
    )
    assert whole.points > 300 and abs(whole.constants[0] - mu_w) > 1e-8
    split = solve_nonlocal_fluidity(ANNULUS, GLASS_BEADS)
    assert split.convergence["points"] <= 129
    assert abs(split.wall_friction - mu_w) < 1e-11


def test_ngf_tends_to_the_local_law_as_the_cooperativity_vanishes():
    local = solve_local_mu_of_i(ANNULUS, GLASS_BEADS.local_law)
    r = np.linspace(20.0, 24.0, 41)
    differences = []
    for amplitude in (0.2, 0.1, 0.05):
        model = NonlocalGranularFluidity(0.3819, 0.9377, amplitude)
        solution = solve_nonlocal_fluidity(ANNULUS, model, tol=1e-8)
        differences.append(np.max(np.abs(solution.velocity(r) - local.velocity(r))))
    assert differences[0] > differences[1] > differences[2]
    # About first order in A (the boundary-layer width xi ~ A).
    assert 1.5 < differences[0] / differences[1] < 3 and 1.5 < differences[1] / differences[2] < 3


def test_creeping_fluidity_decays_over_the_cooperativity_length():
    """Below yield, ``g'' = g / xi^2`` with slowly varying ``xi``: the WKB solution
    ``g ~ sqrt(xi) exp(-integral dy / xi)`` gives ``-xi d ln g/dy = 1 - xi'/2`` to
    O(xi'^2), away from the yield point and the far wall (where zero flux stops the
    decay)."""
    loading = ShearLoading.plane(60.0, wall_speed=0.05, pressure=100.0, gravity_phi=0.6)
    solution = solve_nonlocal_fluidity(loading, GLASS_BEADS)
    split = solution.convergence["yield_point"]
    assert split is not None and split < 10
    y = np.linspace(split + 18.0, split + 44.0, 261)
    fields = solution.fields(y)
    decay = -np.gradient(np.log(fields["fluidity"]), y)[1:-1]
    xi = GLASS_BEADS.cooperativity_length(fields["friction"])
    wkb = (1.0 - 0.5 * np.gradient(xi, y))[1:-1]
    assert np.max(np.abs(decay * xi[1:-1] - 1.0)) > 0.005  # the correction matters here
    np.testing.assert_allclose(decay * xi[1:-1], wkb, atol=3e-3)


def test_bad_loadings_are_refused_with_the_parameter_named():
    for call, name in (
        (lambda: ShearLoading.plane(10.0, 0.0, 1.0), "wall_speed"),
        (lambda: ShearLoading.plane(10.0, 1.0, -1.0), "pressure"),
        (lambda: ShearLoading.plane(10.0, 1.0, 1.0, gravity_phi=1.5), "phi"),
        (lambda: ShearLoading.annular(20.0, 10.0, 1.0, 1.0), "outer_radius"),
        (lambda: NonlocalGranularFluidity(amplitude=0.0), "amplitude"),
        (lambda: NonlocalGranularFluidity(static_friction=float("nan")), "static_friction"),
    ):
        with pytest.raises(ParameterError, match=name):
            call()
    with pytest.raises(ParameterError, match="in \\[20, 60\\]"):
        solve_local_mu_of_i(ANNULUS, MuOfI()).fields([70.0])


def test_gradient_expansion_in_plane_shear_without_gravity_is_the_local_law():
    model = BouzidGradientExpansion(MuOfI(), nonlocality=2.0)
    loading = ShearLoading.plane(20.0, wall_speed=0.2, pressure=1.0)
    solution = solve_bouzid(loading, model)
    assert solution.wall_friction == pytest.approx(float(MuOfI().friction(0.01)), rel=1e-13)
    u = solution.velocity(np.linspace(0, 20, 5))
    np.testing.assert_allclose(u, [1, 0.75, 0.5, 0.25, 0], atol=1e-14)


@pytest.mark.parametrize("loading", [ANNULUS, GRAVITY], ids=["annular", "gravity"])
def test_gradient_expansion_agrees_with_solve_bvp_and_is_nonlocal(loading):
    model = BouzidGradientExpansion(MuOfI(), nonlocality=1.0)
    solution = solve_bouzid(loading, model)
    mu_w, x, u = solve_bouzid_with_solve_bvp(loading, model, tol=1e-9, nodes=2000)
    assert solution.wall_friction == pytest.approx(mu_w, abs=1e-10)
    np.testing.assert_allclose(solution.velocity(x), u, atol=1e-9)
    # Unlike the local law it creeps beyond the yield point.
    local = solve_local_mu_of_i(loading, MuOfI())
    a, b = loading.domain
    beyond = a + 0.3 * (b - a)
    assert local.velocity(np.array([beyond]))[0] < 1e-12 < solution.velocity(np.array([beyond]))[0]
    with pytest.raises(ParameterError, match="nonlocality"):
        BouzidGradientExpansion(MuOfI(), nonlocality=-1.0)


def test_command_line_solves_each_model_and_refuses_foreign_options(tmp_path, capsys):
    from dilatancy.cli import main

    out = tmp_path / "ngf.csv"
    annulus = ["--inner-radius", "20", "--outer-radius", "60", "--wall-speed", "0.05"]
    assert main(["annular-shear", "--model", "ngf", *annulus, "--output", str(out)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["r", "u", "shear_rate", "friction", "pressure", "inertia_number", "fluidity"]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    expected = solve_nonlocal_fluidity(ANNULUS, GLASS_BEADS)
    np.testing.assert_allclose(data[:, 1], expected.velocity(data[:, 0]), atol=1e-14)
    gravity = ["--gap", "23", "--gravity", "--normal-stress", "23", "--wall-speed", "1"]
    for model in ("local", "bouzid"):
        path = tmp_path / f"{model}.nc"
        assert main(["plane-shear", "--model", model, *gravity, "--output", str(path)]) == 0
    capsys.readouterr()
    for args, message in (
        (
            ["--model", "ngf", "--gap", "20", "--friction-ratio", "0.5", "--wall-speed", "1"],
            "--friction-ratio does not",
        ),
        (["--model", "bouzid", "--gap", "20"], "--wall-speed"),
        (["--model", "nope", "--gap", "20"], "--model must be one of"),
        (
            ["--gap", "20", "--slip", "1", "--friction-ratio", "0.5", "--mean-phi", "0.59",
             "--wall-phi", "0.55", "--wall-speed", "1"],
            "applies to the rate-dependent models",
        ),
        (["--model", "local", "--gap", "20", "--wall-speed", "1", "--phi", "0.6"], "--phi"),
    ):  # fmt: skip
        # A missing option is a malformed command line (2); a refused one, 1.
        status = 2 if message == "--wall-speed" else 1
        assert main(["plane-shear", *args, "--output", str(tmp_path / "x.csv")]) == status
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1


def test_sweep_takes_a_rate_dependent_model(tmp_path):
    from dilatancy.cli import main
    from dilatancy.sweep import run_sweep

    base = {"model": "ngf", "inner_radius": 20.0, "outer_radius": 60.0}
    ds = run_sweep(base, {"wall_speed": np.array([0.02, 0.05])}, workers=1, flow="annular-shear")
    assert list(ds.data_vars) == ["wall_friction", "yield_point", "mid_velocity",
                                  "wall_inertia_number", "status"]  # fmt: skip
    expected = solve_nonlocal_fluidity(ANNULUS, GLASS_BEADS).wall_friction
    assert float(ds["wall_friction"].sel(wall_speed=0.05)) == pytest.approx(expected, rel=1e-12)
    assert np.all(ds["status"] == 0) and float(ds["wall_friction"][0]) < expected
    out = tmp_path / "sweep.csv"
    args = ["sweep", "--model", "local", "--gap", "20", "--wall-speed", "0.1,0.2"]
    assert main([*args, "--workers", "1", "--output", str(out)]) == 0
    assert out.read_text().splitlines()[0].startswith("wall_speed,wall_friction")


@pytest.mark.parametrize("model", ["dsouza-nott", "constant-phi", "ngf", "bouzid", "local"])
def test_one_entry_point_solves_every_model_on_every_flow(model):
    from dilatancy.models import solve_model

    dn = {"slip": 1.0, "friction_ratio": 0.5, "mean_phi": 0.585, "wall_phi": 0.56}
    if model == "constant-phi":
        dn.pop("wall_phi")
    rate = {"wall_speed": 0.05}
    own = rate if model in ("ngf", "bouzid", "local") else dn
    for flow, geometry in (
        ("plane-shear", {"gap": 20.0}),
        ("annular-shear", {"inner_radius": 20.0, "outer_radius": 40.0}),
    ):
        solution = solve_model({"model": model, **geometry, **own}, flow)
        a, b = (0.0, 20.0) if flow == "plane-shear" else (20.0, 40.0)
        u = solution.velocity(np.array([a, 0.5 * (a + b), b]))
        assert 0 < u[0] <= 1 and np.all(np.diff(u) <= 1e-12) and u[2] >= -1e-12
        assert set(solution.summary()) and solution.to_dataset(5).sizes
