"""The Couette cell (NGSolve, MODEL.md section 10): its 1-D limits against the Bessel closed
form and the Chebyshev solver, with observed convergence; the depth-independent swirl under
gravity below a lid over a frictionless base (exact, 10.7), torque balance per slice, rate
independence, the rigid base, the secondary-flow case's inputs, the output and every error path."""

import math
import sys

import numpy as np
import pytest

from dilatancy import AnnularShear, ConvergenceError, ParameterError, solve_annular_shear
from dilatancy.reference.closed_forms import annular_constant_phi
from dilatancy.rheology.closures import NottJackson1992, PowerLawClosure, ThresholdClosure

ngsolve = pytest.importorskip("ngsolve")

from dilatancy.fem import CouetteCell, solve_couette_cell  # noqa: E402
from dilatancy.fem.closure_forms import closure_expressions  # noqa: E402

R_I, R_O = 20.0, 60.0
RADII = np.linspace(R_I, R_O, 401)
#: Case (a) of MODEL.md 10.5: K = 1.65, K_o = 0, mu_w/mu = 0.33, ell = 10.
BESSEL = {"slip": 1.65, "outer_slip": 0.0, "friction_ratio": 0.33}


def bessel_cell(**changes):
    kw = dict(
        inner_radius=R_I,
        outer_radius=R_O,
        height=4.0,
        mean_phi=0.6,
        gravity=False,
        constant_phi=True,
        base="frictionless",
        **BESSEL,
    )
    kw.update(changes)
    return CouetteCell(**kw)


def gravity_cell(**changes):
    """Prototype (c) of MODEL.md 10.7: uniform phi 0.6 below a lid loaded with N = 23."""
    kw = dict(
        inner_radius=R_I,
        outer_radius=R_O,
        height=40.0,
        wall_phi=0.6,
        normal_stress=23.0,
        constant_phi=True,
        base="frictionless",
        **BESSEL,
    )
    kw.update(changes)
    return CouetteCell(**kw)


def exact_bessel(r):
    return annular_constant_phi(R_I, R_O, 1.65, 0.0, 0.33, 10.0, r, "inner")["u"]


def u_error(solution, z):
    u = solution.fields(RADII, np.full(RADII.shape, z))["u_theta"]
    return float(np.max(np.abs(u - exact_bessel(RADII))))


@pytest.fixture(scope="module")
def gravity_solution():
    return solve_couette_cell(gravity_cell(), resolution=8, order=3)


# ---------------------------------------------------------------- the closure as forms
@pytest.mark.parametrize(
    "closure",
    [
        NottJackson1992(),
        NottJackson1992(alpha=2e-6, phi_min=0.52, phi_max=0.64),
        PowerLawClosure(alpha=50.0, phi_c=0.58, beta=1.5),
        ThresholdClosure(phi_c=0.58, p_knee=5.0, slope=0.01, k=3.0),
    ],
    ids=["paper", "other", "power-law", "threshold"],
)
def test_the_closure_forms_agree_with_the_closures(closure):
    mesh = ngsolve.Mesh(ngsolve.unit_square.GenerateMesh(maxh=0.5))
    phi = np.array([0.585, 0.6, 0.615])
    for value in phi:
        forms = closure_expressions(closure, ngsolve.CoefficientFunction(float(value)))
        got = [f(mesh(0.3, 0.3)) for f in forms]
        want = [float(w[0]) for w in closure.pressure_and_derivatives(np.array([value]))]
        np.testing.assert_allclose(got, want, rtol=1e-12)


def test_another_closure_is_refused():
    class Linear:
        phi_min, phi_max = 0.5, 0.63

    with pytest.raises(ParameterError, match="NottJackson1992"):
        closure_expressions(Linear(), 0.6)


# ---------------------------------------------------------------- (a) the Bessel limit
def test_constant_phi_matches_the_bessel_closed_form_and_converges_at_order_k_plus_1():
    """Order 4, 8 and 16 elements across the gap: 1.9e-6 and 6.7e-8 (MODEL.md 10.5 had
    1.0e-5 and 3.5e-7 on a uniform mesh); the observed order ~4.8 (k + 1 = 5)."""
    errors = [
        u_error(solve_couette_cell(bessel_cell(), resolution=n, order=4), z=1.3) for n in (8, 16)
    ]
    assert errors[1] < 1e-7
    assert math.log2(errors[0] / errors[1]) > 4.3


@pytest.mark.slow
def test_the_bessel_limit_at_order_3_and_32_elements():
    """Order 3: 1.9e-5, 1.0e-6, 6.3e-8 at 8, 16, 32 elements (order ~4.1)."""
    errors = [
        u_error(solve_couette_cell(bessel_cell(), resolution=n, order=3), z=1.3)
        for n in (8, 16, 32)
    ]
    assert errors[2] < 1e-7
    assert math.log2(errors[1] / errors[2]) > 3.5


# ---------------------------------------------------------------- (b) variable phi
def variable_phi_cases(wall_phi):
    common = dict(wall_phi=wall_phi, mean_phi=0.6, outer_slip=0.5)
    one_d = solve_annular_shear(AnnularShear(R_I, R_O, 0.5, 0.8, **common))
    cell = CouetteCell(R_I, R_O, 4.0, 0.5, 0.8, gravity=False, base="frictionless", **common)
    return one_d, cell


def variable_phi_errors(one_d, solution):
    ref = one_d.fields(RADII)
    got = solution.fields(RADII, np.full(RADII.shape, 2.7))
    return (
        float(np.max(np.abs(got["u_theta"] - ref["u"]))),
        float(np.max(np.abs(got["phi"] - ref["phi"]))),
        abs(solution.critical_pressure - float(ref["p_c"][0])),
    )


def test_variable_phi_matches_the_one_dimensional_solver():
    """phi_0 = phi_1 = 0.58, area mean 0.6, K = K_o = 0.5, mu_w/mu = 0.8: order 4 and 16
    elements, Chebyshev-graded: u 6.2e-6, phi 3.0e-7, P 3.0e-7 (of 0.761)."""
    one_d, cell = variable_phi_cases(0.58)
    solution = solve_couette_cell(cell, resolution=16, order=4)
    err_u, err_phi, err_P = variable_phi_errors(one_d, solution)
    assert err_u < 1e-5
    assert err_phi < 1e-6
    assert err_P < 1e-6
    # p = p_c = P uniform: the mean of phi is the one asked for
    ds = solution.to_dataset(points=(201, 3))
    assert np.all(ds["p"].values == solution.critical_pressure)


@pytest.mark.slow
def test_variable_phi_with_a_thin_wall_layer_converges():
    """phi_0 = 0.55 (MODEL.md 10.5 b1): order 4 at 16 and 32 elements, u 2.5e-4 -> 7.7e-6."""
    one_d, cell = variable_phi_cases(0.55)
    errors = [
        variable_phi_errors(one_d, solve_couette_cell(cell, resolution=n, order=4))
        for n in (16, 32)
    ]
    assert errors[1][0] < 1e-5 and errors[1][2] < 2e-6
    assert math.log2(errors[0][0] / errors[1][0]) > 4


# ---------------------------------------------------------------- (c) gravity, lid, free base
def test_under_gravity_over_a_frictionless_base_the_swirl_is_the_annulus_at_every_depth(
    gravity_solution,
):
    """With Pi = p_c = p(z), (2.9a) is p(z) times a rate function and friction is
    mu_w p(z): the 1-D (Bessel) profile solves every depth, exactly (MODEL.md 10.7)."""
    for z in (0.0, 3.1, 20.0, 39.0, 40.0):
        assert u_error(gravity_solution, z) < 5e-5  # the 8-element error of the profile
    top = gravity_solution.fields(RADII, np.full(RADII.shape, 40.0))["u_theta"]
    for z in (0.0, 11.0, 27.0):
        here = gravity_solution.fields(RADII, np.full(RADII.shape, z))["u_theta"]
        np.testing.assert_allclose(here, top, rtol=0, atol=1e-9)


def test_each_slice_carries_the_inner_torque_to_the_outer_wall(gravity_solution):
    """No shear stress on horizontal planes over a frictionless base: the outer wall's
    (weak) traction carries at every depth the torque friction puts in at the inner
    wall, (mu_w/mu) p(z) R_i^2, p = 23 + 0.6 (40 - z)."""
    z = np.linspace(0.5, 39.5, 9)
    inner = gravity_solution.torque_over_mu(z)
    np.testing.assert_allclose(inner, 0.33 * (23 + 0.6 * (40 - z)) * R_I**2, rtol=1e-14)
    np.testing.assert_allclose(gravity_solution.outer_torque_over_mu(z), inner, rtol=1e-5)
    assert gravity_solution.base_torque_over_mu() == 0.0


def test_the_fixed_walls_balance_the_inner_torque_over_the_height(gravity_solution):
    """Steady angular momentum of the whole cell: the outer wall's weak traction, integrated
    over the height, carries the friction torque 0.33 R_i^2 (23 H + 0.6 H^2 / 2)."""
    inner = gravity_solution.inner_torque_total_over_mu()
    assert inner == pytest.approx(0.33 * R_I**2 * (23 * 40 + 0.6 * 40**2 / 2), rel=1e-14)
    assert gravity_solution.fixed_walls_torque_over_mu() == pytest.approx(inner, rel=1e-8)
    ds = gravity_solution.to_dataset(points=(5, 5))
    assert ds.attrs["fixed_walls_torque_total_over_mu"] == pytest.approx(inner, rel=1e-8)


def test_the_pressure_is_hydrostatic_below_the_lid(gravity_solution):
    ds = gravity_solution.to_dataset(points=(5, 41))
    np.testing.assert_allclose(ds["p"].sel(z=40.0).values, 23.0)
    np.testing.assert_allclose(ds["p"].sel(z=0.0).values, 23.0 + 0.6 * 40)
    assert np.all(ds["p_c"].values == ds["p"].values)


# ---------------------------------------------------------------- (d) rate independence
def test_doubling_the_wall_velocity_doubles_velocities_and_leaves_stresses(gravity_solution):
    double = solve_couette_cell(gravity_cell(wall_velocity=2.0), resolution=8, order=3)
    r, z = np.meshgrid(np.linspace(R_I, R_O, 21), np.linspace(0, 40, 11))
    one, two = gravity_solution.fields(r, z), double.fields(r, z)
    np.testing.assert_allclose(two["u_theta"], 2 * one["u_theta"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(two["shear_rate"], 2 * one["shear_rate"], rtol=1e-9, atol=1e-12)
    zs = np.linspace(0.5, 39.5, 5)
    np.testing.assert_allclose(
        double.outer_torque_over_mu(zs), gravity_solution.outer_torque_over_mu(zs), rtol=1e-9
    )
    np.testing.assert_allclose(two["p"], one["p"], rtol=1e-15)


# ---------------------------------------------------------------- (e) rigid base
@pytest.fixture(scope="module")
def rigid_solution():
    return solve_couette_cell(gravity_cell(base="rigid"), resolution=8, order=3)


def test_a_rigid_base_quenches_the_shear_near_it(rigid_solution):
    """Gravity cell of MODEL.md 10.7 (H = 40), order 3, 8 x 8 elements: the base holds the
    material still within a few ell; the upper cell keeps the annulus's profile (10.7
    reported u_theta(R_i + 5) 0.418, 0.393, 0.113, 0.002 at depths 0, 20, 35, 39 at 12 x 12;
    here 0.419, 0.404, 0.128, 0.007)."""
    solution = rigid_solution
    stages = {h["stage"] for h in solution.history}
    assert stages == {"swirl, frictionless base", "swirl, rigid base"}
    assert solution.history[-1]["eps"] == solution.eps == 1e-8
    r = np.full(5, R_I + 5.0)
    u = solution.fields(r, 40.0 - np.array([0.0, 20.0, 35.0, 39.0, 40.0]))["u_theta"]
    assert abs(u[0] - 0.418) < 0.01  # the lid's depth: as the annulus (0.4181)
    assert u[2] < 0.5 * u[0] and u[3] < 0.03 * u[0]
    assert abs(u[4]) < 1e-12  # u = 0 on the base
    # one d_p above the base the wall still slides (0.226) but the band is thin: u falls
    # below 1% of it within 10 d_p of the wall (at the lid: 29% there, 0.227/0.775)
    near = solution.fields(np.array([R_I, R_I + 10.0]), np.full(2, 1.0))["u_theta"]
    top = solution.fields(np.array([R_I, R_I + 10.0]), np.full(2, 40.0))["u_theta"]
    assert near[1] < 0.01 * near[0] and top[1] > 0.25 * top[0]


def test_with_a_rigid_base_the_outer_wall_and_the_base_together_balance_the_inner_torque(
    rigid_solution,
):
    """Steady angular momentum: the torque friction puts in over the height (184800 here)
    leaves through the outer wall and the base together (their weak tractions, to 1e-8).
    Each one apart is not determined by the discrete stress (docs/couette_cell.md): NaN."""
    inner = rigid_solution.inner_torque_total_over_mu()
    assert inner == pytest.approx(0.33 * R_I**2 * (23 * 40 + 0.6 * 40**2 / 2), rel=1e-14)
    assert rigid_solution.fixed_walls_torque_over_mu() == pytest.approx(inner, rel=1e-8)
    assert np.all(np.isnan(rigid_solution.outer_torque_over_mu(np.array([5.0, 20.0]))))
    assert math.isnan(rigid_solution.base_torque_over_mu())


# ---------------------------------------------------------------- what is refused
def test_gravity_with_variable_phi_is_the_secondary_flow_case():
    """Gravity with variable phi is accepted and marked for the coupled solver
    (tests/test_couette_cell_secondary.py); the other cases are swirl-only."""
    assert gravity_cell(constant_phi=False).secondary_flow
    assert not gravity_cell().secondary_flow
    with pytest.raises(ParameterError, match="friction must be > 0"):
        gravity_cell(constant_phi=False, friction=0.0)
    with pytest.raises(ParameterError, match="yield_exponent must be > 1"):
        gravity_cell(constant_phi=False, yield_exponent=1.0)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"height": 0.0}, "height must be > 0"),
        ({"outer_radius": 10.0}, "outer_radius must be >= inner_radius"),
        ({"slip": -1.0}, "slip must be >= 0"),
        ({"friction_ratio": 1.5}, r"friction_ratio must be in \(0, 1\]"),
        ({"base": "sticky"}, "base must be one of rigid, frictionless"),
        ({"top": "flat"}, "top must be one of lid, free-surface"),
        ({"top": "free-surface", "normal_stress": 0.0}, "must be > 0 with constant_phi"),
        (
            {"top": "free-surface", "constant_phi": False, "normal_stress": -1.0},
            "normal_stress must be >= 0 with a free surface",
        ),
        ({"normal_stress": None}, "normal_stress is required with gravity"),
        ({"normal_stress": -2.0}, "normal_stress must be > 0 on a lid"),
        ({"normal_stress": 0.0, "constant_phi": False}, "normal_stress must be > 0 on a lid"),
        ({"mean_phi": 0.6}, "mean_phi applies only without gravity"),
        ({"wall_phi": 0.7}, r"wall_phi must be in \(0.5, 0.63\)"),
        ({"wall_velocity": 0.0}, "wall_velocity must be > 0"),
        ({"outer_phi": 0.59}, "outer_phi applies only without gravity"),
    ],
)
def test_bad_input_names_the_parameter_and_its_range(changes, match):
    with pytest.raises(ParameterError, match=match):
        gravity_cell(**changes)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"mean_phi": None}, "mean_phi is required without gravity"),
        ({"normal_stress": 5.0}, "normal_stress applies only with gravity"),
        ({"constant_phi": False}, "wall_phi is required"),
        ({"mean_phi": 0.65}, r"mean_phi must be in \(0.5, 0.63\)"),
        ({"top": "free-surface"}, "needs gravity"),
    ],
)
def test_bad_input_without_gravity(changes, match):
    with pytest.raises(ParameterError, match=match):
        bessel_cell(**changes)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"resolution": 1}, r"resolution must be in \[2, 256\]"),
        ({"resolution": 8.0}, "resolution must be an integer"),
        ({"order": 1}, r"order must be an integer in \[2, 6\]"),
        ({"eps": 1e-2}, r"eps must be in \[1e-12, 1e-4\]"),
    ],
)
def test_bad_discretisation_is_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        solve_couette_cell(bessel_cell(), **kw)


def test_a_case_of_another_kind_is_refused():
    with pytest.raises(ParameterError, match="must be a CouetteCell"):
        solve_couette_cell(AnnularShear(R_I, R_O, 0.5, 0.8, mean_phi=0.6, constant_phi=True))


def test_newton_that_does_not_converge_is_an_error_with_its_residual():
    from dilatancy.fem.newton import newton

    mesh = ngsolve.Mesh(ngsolve.unit_square.GenerateMesh(maxh=0.5))
    space = ngsolve.H1(mesh, order=1)
    u, v = space.TnT()
    form = ngsolve.BilinearForm(space)
    form += (ngsolve.grad(u) * ngsolve.grad(v) + (u**3 - 1) * v) * ngsolve.dx
    state = ngsolve.GridFunction(space)
    state.Set(5.0)
    history = []
    with pytest.raises(ConvergenceError, match="did not converge in 2 steps") as info:
        newton(form, state, "test", history, max_iterations=2)
    assert info.value.residual > 0 and len(history) == 2


def test_a_missing_ngsolve_is_a_one_line_install_hint(monkeypatch):
    from dilatancy.fem._ngsolve import ngsolve as load

    monkeypatch.setitem(sys.modules, "ngsolve", None)
    with pytest.raises(ParameterError, match=r"pip install -e '\.\[fem\]' in the dilatancy clone"):
        load()


# ---------------------------------------------------------------- output
def test_the_dataset_has_the_fields_their_units_and_the_inputs(gravity_solution, tmp_path):
    import xarray as xr

    ds = gravity_solution.to_dataset(points=(11, 9))
    for name in ("u_r", "u_theta", "u_z", "phi", "p", "p_c", "shear_rate", "streamfunction"):
        assert ds[name].dims == ("z", "r") and ds[name].shape == (9, 11)
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds["torque_over_mu"].dims == ("z",)
    assert ds["r"].attrs["units"] == "d_p" and ds["z"].attrs["units"] == "d_p"
    # a pure swirl: the meridional flow is exactly zero in these cases
    assert not np.any(ds["u_r"].values) and not np.any(ds["streamfunction"].values)
    for key in ("inner_radius", "height", "normal_stress", "base", "ell", "alpha", "eps"):
        assert key in ds.attrs
    assert ds.attrs["mesh_order"] == 3 and ds.attrs["mesh_ndof"] > 0
    assert ds.attrs["newton_steps"] == len(ds.attrs["newton_history"])
    path = gravity_solution.write(tmp_path / "cell.nc", points=(11, 9))
    back = xr.load_dataset(path)
    np.testing.assert_array_equal(back["u_theta"].values, ds["u_theta"].values)
    assert back.attrs["base"] == "frictionless"


def test_points_outside_the_cell_and_bad_grids_are_refused(gravity_solution, tmp_path):
    with pytest.raises(ParameterError, match="points must lie in the cell"):
        gravity_solution.fields(np.array([10.0]), np.array([1.0]))
    with pytest.raises(ParameterError, match="points must be two integers"):
        gravity_solution.to_dataset(points=(1, 5))
    with pytest.raises(ParameterError, match="unknown format"):
        gravity_solution.write(tmp_path / "cell.csv")


# ---------------------------------------------------------------- the command
CELL = ["couette-cell", "--inner-radius", "20", "--outer-radius", "60", "--height", "20"]
CELL += ["--slip", "1.65", "--friction-ratio", "0.33", "--outer-slip", "0"]


def test_the_command_writes_the_grid_and_the_figure(tmp_path, capsys):
    import xarray as xr

    from dilatancy.cli import main

    out, fig = tmp_path / "cell.nc", tmp_path / "cell.png"
    args = [*CELL, "--wall-phi", "0.6", "--normal-stress", "23", "--constant-phi"]
    args += ["--base", "frictionless", "--resolution", "6", "--points", "9,5"]
    assert main([*args, "--output", str(out), "--figure", str(fig)]) == 0
    captured = capsys.readouterr()
    assert "couette-cell: swirl eps 1e-08: Newton 1:" in captured.err
    assert f"wrote {out}" in captured.out and f"wrote {fig}" in captured.out
    ds = xr.load_dataset(out)
    assert ds["u_theta"].shape == (5, 9) and ds.attrs["mesh_resolution"] == 6
    np.testing.assert_allclose(ds["p"].sel(z=0.0).values, 23 + 0.6 * 20)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("extra", "reason"),
    [
        (["--wall-phi", "0.6", "--normal-stress", "23", "--friction", "0"], "--friction must be"),
        (["--wall-phi", "0.6", "--constant-phi"], "--normal-stress is required with gravity"),
        (["--no-gravity", "--wall-phi", "0.6"], "--mean-phi is required without gravity"),
        (["--no-gravity", "--mean-phi", "0.6", "--constant-phi", "--order", "9"], "--order"),
        (["--no-gravity", "--mean-phi", "0.6", "--constant-phi", "--points", "9"], "--points"),
        (["--no-gravity", "--mean-phi", "0.7", "--constant-phi"], "--mean-phi must be in"),
        (["--no-gravity", "--mean-phi", "0.6", "--constant-phi", "--alpha", "-1"], "alpha"),
    ],
)
def test_command_errors_are_one_line(tmp_path, capsys, extra, reason):
    from dilatancy.cli import main

    out = tmp_path / "cell.nc"
    assert main([*CELL, *extra, "--output", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("dilatancy: error: ") and reason in err[0]
    assert not out.exists()


def test_the_slip_direction_is_checked(gravity_solution):
    """The check applied to a solved swirl (u_theta(R_i) = 0.7757) against a wall taken to
    move at 0.7 or 0.8: refused at 0.7, accepted at 0.8."""
    from dilatancy import InadmissibleError
    from dilatancy.fem.swirl import _check_slip_direction

    mesh, state = gravity_solution.mesh, gravity_solution.state
    _check_slip_direction(gravity_cell(wall_velocity=0.8), mesh, state.components[0])
    with pytest.raises(InadmissibleError, match=r"u_theta\(R_i\) = 0.77"):
        _check_slip_direction(gravity_cell(wall_velocity=0.7), mesh, state.components[0])


@pytest.mark.slow
def test_a_swirl_that_slides_ahead_of_the_wall_is_refused():
    """No gravity, a rigid base below a shallow cell (H = 10 < ell): the staged solve
    converges to u_theta(R_i) = 1.147 u_w under the lid, ahead of the wall, against the
    direction friction (3.2b) assumes: refused, not returned."""
    from dilatancy import InadmissibleError

    cell = CouetteCell(R_I, R_O, 10.0, 0.5, 0.8, mean_phi=0.6, wall_phi=0.58, gravity=False)
    with pytest.raises(InadmissibleError, match="exceeds the wall's speed"):
        solve_couette_cell(cell, resolution=8, order=3)
