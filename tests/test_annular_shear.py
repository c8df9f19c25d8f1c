"""Steady annular shear: the Bessel closed form, refinement, the plane limit, the tensor
law on the solved fields, an independent formulation, the family and the error paths;
and the hand-written linearisations of every flow against the complex step."""

import numpy as np
import pytest

from dilatancy import (
    AnnularShear,
    ParameterError,
    PlaneShear,
    solve_annular_shear,
    solve_plane_shear,
)
from dilatancy.flows.steady_shear import shear_rate_problem, volume_fraction_problem
from dilatancy.reference.annular_bvp import solve_annular_with_solve_bvp
from dilatancy.reference.closed_forms import annular_constant_phi
from dilatancy.rheology import nonlocal_stress
from dilatancy.solvers.collocation import solve_at
from dilatancy.solvers.problem import linearisation_mismatch

VARIABLE = {"slip": 0.5, "friction_ratio": 0.8, "wall_phi": 0.55, "mean_phi": 0.6}


@pytest.mark.parametrize(
    "R_i, R_o, K, K_o, ratio, ell",
    [
        (10, 50, 0.5, 0.5, 0.8, 10),
        (10, 50, 0.5, 0.5, 1.0, 10),
        (5, 25, 0.0, 1.2, 0.3, 5),
        (15, 115, 2.0, 0.1, 0.6, 12),
    ],
)
def test_constant_phi_matches_the_bessel_closed_form(R_i, R_o, K, K_o, ratio, ell):
    """Both extreme members against MODEL.md's closed form s = A I_nu + B K_nu."""
    case = AnnularShear(
        inner_radius=R_i,
        outer_radius=R_o,
        slip=K,
        outer_slip=K_o,
        friction_ratio=ratio,
        mean_phi=0.6,
        ell=ell,
        constant_phi=True,
    )
    sol = solve_annular_shear(case)
    r = np.linspace(R_i, R_o, 301)
    for fraction, member in ((1.0, "inner"), (0.0, "outer")):
        exact = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, r, member=member)
        m = sol.member(fraction)
        assert np.max(np.abs(m.velocity(r) - exact["u"])) < 1e-10
        assert np.max(np.abs(m.shear(r) - exact["s"])) < 1e-10
    # The default member is the band at the inner wall.
    np.testing.assert_allclose(sol.velocity(r), sol.member(1.0).velocity(r), atol=0)


def test_variable_phi_converges_spectrally():
    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    reference = solve_annular_shear(case, tol=1e-12)
    problem = case.volume_fraction_problem()
    r = np.linspace(20, 60, 201)
    points = np.array([41, 57, 73, 89, 105])
    errors = []
    for n in points:
        guess, constants = case.volume_fraction_guess()
        errors.append(np.max(np.abs(solve_at(problem, guess, n, constants)(r) - reference.phi(r))))
    errors = np.array(errors)
    assert np.all(errors[1:] < errors[:-1] / 5), errors  # each 16 more points: > 5x smaller
    assert np.polyfit(points, np.log10(errors), 1)[0] < -0.05, errors  # exponential
    assert errors[-1] < 1e-8
    # The adaptive solve meets its tolerance against the tighter reference.
    loose = solve_annular_shear(case, tol=1e-8)
    assert np.max(np.abs(loose.velocity(r) - reference.velocity(r))) < 1e-8


def test_mean_and_wall_values_are_met():
    case = AnnularShear(inner_radius=20, outer_radius=60, outer_phi=0.57, **VARIABLE)
    sol = solve_annular_shear(case)
    phi = sol.phi_solution.field("phi")
    area = 0.5 * (60**2 - 20**2)
    assert phi.weighted_integral(lambda r: r) / area == pytest.approx(0.6, abs=1e-12)
    assert sol.phi(np.array([20.0]))[0] == pytest.approx(0.55, abs=1e-13)
    assert sol.phi(np.array([60.0]))[0] == pytest.approx(0.57, abs=1e-13)


@pytest.mark.parametrize("constant_phi", [True, False])
def test_a_wide_inner_cylinder_approaches_plane_shear(constant_phi):
    """R_i -> infinity at a fixed gap: the annulus tends to the plane-shear member with all
    the shear at the moving wall, with a difference of order W / R_i."""
    W = 40.0
    params = {"slip": 1.0, "friction_ratio": 0.5, "mean_phi": 0.59, "ell": 10.0}
    if constant_phi:
        params["constant_phi"] = True
    else:
        params["wall_phi"] = 0.57
    plane = solve_plane_shear(PlaneShear(gap=W, **params)).member(1.0)
    y = np.linspace(0, W, 81)
    gaps = []
    for R_i in (1e3, 1e4):
        annulus = solve_annular_shear(
            AnnularShear(inner_radius=R_i, outer_radius=R_i + W, **params)
        )
        gaps.append(np.max(np.abs(annulus.velocity(R_i + y) - plane.velocity(y))))
        if not constant_phi:
            assert np.max(np.abs(annulus.phi(R_i + y) - plane.phi(y))) < 30 * W / R_i * 1e-2
    assert gaps[1] < 2e-3
    assert gaps[0] / gaps[1] == pytest.approx(10, rel=0.15)  # first order in W / R_i


def test_the_tensor_law_on_the_solved_fields_balances_the_torque():
    """(2.9) evaluated with the cylindrical Laplacians of the solved phi and u gives
    sigma_rtheta = -T/r^2 with T/mu = (mu_w/mu) P R_i^2, and p = p_c = P everywhere."""
    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    sol = solve_annular_shear(case, tol=1e-12)
    # At the collocation points of the velocity, away from R_o where s (so gdot) -> 0.
    r = sol.members[0].shape.grid.y[1:-1]
    r = r[np.abs(sol.shear(r)) > 1e-3 * np.abs(sol.shear(r)).max()]
    phi_field = sol.phi_solution.field("phi")
    phi = phi_field(r)
    lap_phi = phi_field.derivative(r, 2) + phi_field.derivative(r) / r
    s, ds, d2s = sol.shear(r), sol.shear_derivative(r, 1), sol.shear_derivative(r, 2)
    lap_s = d2s + ds / r - 4 * s / r**2
    D = np.zeros((r.size, 3, 3))  # in the local basis (e_r, e_theta, e_z)
    D[:, 0, 1] = D[:, 1, 0] = s / 2
    lap_D = np.zeros_like(D)
    lap_D[:, 0, 1] = lap_D[:, 1, 0] = lap_s / 2
    mu = 0.4
    stress = nonlocal_stress(
        phi, D, 0 * r, lap_phi, lap_D, 0 * r, mu=mu, n=1.05, ell=10.0, closure=case.closure
    )
    P = sol.phi_solution.constants[0]
    torque = case.friction_ratio * P * 20.0**2
    np.testing.assert_allclose(stress.sigma[:, 0, 1] / mu, -torque / r**2, rtol=1e-8)
    np.testing.assert_allclose(stress.p_c, P, rtol=1e-9)
    np.testing.assert_allclose(stress.p, P, rtol=1e-9)
    assert sol.torque_over_mu == pytest.approx(torque, rel=1e-14)


@pytest.mark.parametrize(
    "R_i, R_o, extra",
    [(20, 60, {}), (100, 140, {}), (20, 60, {"outer_phi": 0.57, "outer_slip": 1.5})],
)
def test_agrees_with_an_independent_solve_bvp_formulation(R_i, R_o, extra):
    """Variable phi (R_i = 100 has nu^2 < 0: no closed form), the band at the inner wall."""
    case = AnnularShear(inner_radius=R_i, outer_radius=R_o, **{**VARIABLE, **extra})
    sol = solve_annular_shear(case)
    ref = solve_annular_with_solve_bvp(case, tol=1e-9)
    r = np.linspace(R_i, R_o, 201)
    values = ref.sol(r)
    # solve_bvp at tol 1e-9 is itself accurate to ~5e-11 here.
    assert np.max(np.abs(sol.velocity(r) - values[ref.names.index("u")])) < 5e-10
    assert np.max(np.abs(sol.phi(r) - values[ref.names.index("phi")])) < 5e-10
    assert sol.phi_solution.constants[0] == pytest.approx(values[ref.names.index("P")][0], rel=1e-9)


def test_family_members_and_their_range():
    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    sol = solve_annular_shear(case)
    lo, hi = sol.mid_velocity_range
    mid = np.array([40.0])
    assert sol.velocity(mid)[0] == pytest.approx(lo, abs=1e-12)  # default: band at R_i
    assert abs(sol.shear(np.array([60.0]))[0]) < 1e-10
    chosen = solve_annular_shear(case.replace(mid_velocity=0.5 * (lo + hi)))
    assert chosen.velocity(mid)[0] == pytest.approx(0.5 * (lo + hi), abs=1e-12)
    np.testing.assert_allclose(
        sol.with_mid_velocity(0.5 * (lo + hi)).velocity(np.linspace(20, 60, 9)),
        chosen.velocity(np.linspace(20, 60, 9)),
        atol=1e-12,
    )
    with pytest.raises(ParameterError, match=r"mid_velocity must be in \[.*\]"):
        solve_annular_shear(case.replace(mid_velocity=hi + 0.1))
    summary = sol.summary()
    assert summary["slip_outer_wall"] == pytest.approx(0.0, abs=1e-12)
    assert summary["stress_ratio_at_outer_wall_over_mu"] == pytest.approx(0.8 * (20 / 60) ** 2)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"outer_radius": 20}, r"outer_radius must be >= inner_radius \+ 1 = 21"),
        ({"outer_radius": 20.5}, r"R_o - R_i at least one particle"),
        ({"outer_radius": 10}, r"outer_radius must be >= inner_radius"),
        ({"inner_radius": 0}, r"inner_radius must be > 0"),
        ({"inner_radius": 2e6, "outer_radius": 3e6}, r"inner_radius must be <= 1e\+06"),
        ({"slip": -1}, r"slip must be >= 0"),
        ({"outer_slip": -1}, r"outer_slip must be >= 0"),
        ({"friction_ratio": 1.5}, r"friction_ratio must be in \(0, 1\]"),
        ({"wall_phi": 0.7}, r"wall_phi must be in"),
        ({"outer_phi": 0.4}, r"outer_phi must be in"),
        ({"mean_phi": None}, r"mean_phi is required"),
        ({"wall_phi": None}, r"wall_phi is required"),
        ({"ell": 0}, r"ell must be > 0"),
        ({"mid_velocity": float("nan")}, r"mid_velocity must be a finite number"),
    ],
)
def test_bad_input_is_refused_with_its_name(changes, message):
    params = {"inner_radius": 20, "outer_radius": 60, **VARIABLE, **changes}
    with pytest.raises(ParameterError, match=message):
        AnnularShear(**params)


def _quantities(field):
    """A field's quantities by order, as the linearisation check wants them."""

    def at(x, order):
        if order == "integral":
            return field.running_integral(x)
        return field(x) if order == 0 else field.derivative(x, order)

    return at


@pytest.mark.parametrize(
    "case",
    [
        PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.56, mean_phi=0.585),
        PlaneShear(
            gap=23, slip=1.65, friction_ratio=0.33, wall_phi=0.59, gravity=True, normal_stress=23
        ),
        AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE),
    ],
    ids=["plane", "plane-gravity", "annular"],
)
def test_hand_written_linearisations_match_the_complex_step(case):
    """For every flow, both stages: a partial written wrong (say 5x too small) would show
    as a mismatch of order one."""
    sol = solve_plane_shear(case) if isinstance(case, PlaneShear) else solve_annular_shear(case)
    a, b = case.domain
    x = np.linspace(a, b, 23)[1:-1]
    phi = sol.phi_solution.field("phi")
    assert (
        linearisation_mismatch(volume_fraction_problem(case), x, {"phi": _quantities(phi)}) < 1e-10
    )
    shape = sol.members[0].shape.field("s")

    def coefficient(x):
        return case.rheology.shear_rate_coefficient(sol.phi(x), sol.p_c(x), sol.shear_stress(x))

    mismatch = linearisation_mismatch(
        shear_rate_problem(case, coefficient), x, {"s": _quantities(shape)}
    )
    assert mismatch < 1e-12


ANNULAR_OPTIONS = [
    "--inner-radius",
    "20",
    "--outer-radius",
    "60",
    "--slip",
    "0.5",
    "--friction-ratio",
    "0.8",
    "--wall-phi",
    "0.55",
    "--mean-phi",
    "0.6",
]


def run_cli(args, capsys):
    from dilatancy.cli import main

    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_annular_shear_command_writes_csv_and_netcdf(tmp_path, capsys):
    import xarray as xr

    csv = tmp_path / "annulus.csv"
    code, _, err = run_cli(
        ["annular-shear", *ANNULAR_OPTIONS, "--points", "41", "--output", str(csv)], capsys
    )
    assert code == 0, err
    lines = csv.read_text().splitlines()
    assert lines[0] == "r,u,phi,p_c,shear_rate,sigma_rtheta_over_mu" and len(lines) == 42
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    np.testing.assert_allclose(
        table[:, 1], solve_annular_shear(case).velocity(table[:, 0]), atol=1e-14
    )
    nc = tmp_path / "annulus.nc"
    code, _, err = run_cli(["annular-shear", *ANNULAR_OPTIONS, "--output", str(nc)], capsys)
    assert code == 0, err
    with xr.open_dataset(nc) as ds:
        assert ds.attrs["flow"] == "annular-shear" and ds.attrs["inner_radius"] == 20.0
        assert ds.attrs["outer_slip"] == 0.5 and ds.attrs["outer_phi"] == 0.55
        assert ds["r"].values[0] == 20.0 and ds["r"].values[-1] == 60.0
        assert ds.attrs["mid_velocity_min"] < ds.attrs["mid_velocity_max"]
        assert ds.attrs["phi_coefficient_tail"] < 1e-11


@pytest.mark.parametrize(
    "changes, message",
    [
        (["--outer-radius", "10"], "--outer-radius must be >= --inner-radius + 1 = 21"),
        (["--mid-velocity", "5"], "--mid-velocity must be in [0.0241477, 1.94297]"),
        (["--gap", "4"], "unrecognized arguments: --gap 4"),
    ],
)
def test_annular_shear_command_errors_are_one_line(tmp_path, capsys, changes, message):
    args = ["annular-shear", *ANNULAR_OPTIONS, *changes, "--output", str(tmp_path / "a.csv")]
    code, _, err = run_cli(args, capsys)
    assert code in (1, 2) and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "a.csv").exists()


def test_sweep_and_fit_take_the_annular_flow(tmp_path, capsys):
    """A sweep in K (the wall slip grows with K, the torque does not) and a fit that
    recovers K and mu_w/mu from a noise-free annular profile averaged over rings of 2 d_p."""
    from dilatancy.fitting import bin_average_points, fit_profile

    out = tmp_path / "sweep.nc"
    args = ["sweep", "--flow", "annular-shear", *ANNULAR_OPTIONS[:4], "--slip", "0:2:3"]
    args += [*ANNULAR_OPTIONS[6:], "--output", str(out), "--workers", "1"]
    code, _, err = run_cli(args, capsys)
    assert code == 0, err
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.attrs["flow"] == "annular-shear" and int(ds["status"].sum()) == 0
        assert np.all(np.diff(ds["slip_inner_wall"].values) > 0)
        np.testing.assert_allclose(ds["torque_over_mu"], ds["torque_over_mu"][0], rtol=1e-10)

    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    sol = solve_annular_shear(case)
    r = np.arange(21.0, 60.0, 2.0)
    points, weights = bin_average_points(r, 2.0, 40.0, start=20.0, curved=True)
    fields = sol.fields(points.ravel())
    data = {"r": r}
    for name in ("u", "phi"):
        data[name] = (fields[name].reshape(points.shape) * weights).sum(axis=1)
    options = {"inner_radius": 20.0, "outer_radius": 60.0, "wall_phi": 0.55, "mean_phi": 0.6}
    fit = fit_profile(
        data, options, ["slip", "friction_ratio"], bin_width=2.0, flow="annular-shear"
    )
    assert fit.values["slip"] == pytest.approx(0.5, rel=1e-6)
    assert fit.values["friction_ratio"] == pytest.approx(0.8, rel=1e-6)
    # Each ring's weights (proportional to r) sum to one.
    assert np.max(np.abs(weights.sum(axis=1) - 1)) < 1e-15


@pytest.mark.parametrize("flow", ["plane", "annular"])
def test_starting_profiles_take_the_wall_values_and_stay_in_the_domain(flow):
    """Walls at the closure's lower bound and a long ell (a fit's trial point): the starting
    profile must not dip below the walls (it once did, by the tail of the other layer, and
    evaluating the closure there ended the fit)."""
    from dilatancy.rheology.closures import PowerLawClosure

    closure = PowerLawClosure(alpha=191.0, phi_c=0.5893, beta=0.85, phi_max=0.7405)
    wall = closure.phi_c + 1e-6 * (closure.phi_max - closure.phi_c)
    if flow == "plane":
        case = PlaneShear(
            gap=40,
            slip=1,
            friction_ratio=0.5,
            wall_phi=wall,
            mean_phi=0.62,
            ell=300,
            closure=closure,
        )
        x = np.linspace(0, 40, 401)
    else:
        case = AnnularShear(
            inner_radius=20,
            outer_radius=60,
            slip=1,
            friction_ratio=0.5,
            wall_phi=wall,
            mean_phi=0.62,
            ell=300,
            closure=closure,
        )
        x = np.linspace(20, 60, 401)
    guess, constants = case.volume_fraction_guess()
    phi = guess(x)
    assert phi[0] == pytest.approx(wall, abs=1e-15) and phi[-1] == pytest.approx(wall, abs=1e-15)
    assert phi.min() >= wall - 1e-15 and np.all(np.isfinite(constants))


def test_every_inadmissible_state_is_the_same_error_type():
    """A mid-gap velocity outside the family, a non-compressive p_c and a shear rate that
    would change sign are all InadmissibleError (a ParameterError: status 2 in sweeps)."""
    from dilatancy import InadmissibleError
    from dilatancy.flows.steady_shear import solve_stages

    annulus = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    with pytest.raises(InadmissibleError, match="mid_velocity must be in"):
        solve_annular_shear(annulus.replace(mid_velocity=10.0))
    dense_walls = PlaneShear(
        gap=10, slip=1, friction_ratio=0.5, wall_phi=0.62, mean_phi=0.56, ell=30
    )
    with pytest.raises(InadmissibleError, match="positive critical-state pressure"):
        solve_plane_shear(dense_walls)

    class Overloaded(AnnularShear):
        """A shear stress beyond what the rheology can carry: lambda < 0 inside."""

        def shear_stress_profile(self, p_c, phi=None):
            return lambda r: -5.0 * p_c(r)

    overloaded = Overloaded(inner_radius=20, outer_radius=60, **VARIABLE)
    with pytest.raises(InadmissibleError, match="no admissible velocity"):
        solve_stages(overloaded, 1e-10)


def test_review_fixes_defaults_follow_immutability_and_fit_bounds(tmp_path):
    """Outer defaults follow the inner values through replace; solutions are read-only;
    a fitted wall radius stays outside the data; a free outer slip without a member that
    uses it is refused."""
    from dilatancy.fitting import fit_profile

    case = AnnularShear(inner_radius=20, outer_radius=60, **VARIABLE)
    moved = case.replace(slip=1.5, wall_phi=0.56)
    assert moved.outer_slip == 1.5 and moved.outer_phi == 0.56
    kept = case.replace(outer_slip=0.2).replace(slip=1.5)
    assert kept.outer_slip == 0.2
    sol = solve_annular_shear(case)
    with pytest.raises(ValueError, match="read-only"):
        sol.phi_solution.values["phi"][:] = 0.6
    with pytest.raises(TypeError):
        sol.phi_solution.values["phi"] = np.zeros(3)
    ds = sol.to_dataset(11)
    assert ds.attrs["mid_velocity"] == pytest.approx(sol.mid_velocity_range[0], abs=1e-12)

    r = np.linspace(21.0, 59.0, 20)
    data = {"r": r, **{k: sol.fields(r)[k] for k in ("u", "phi")}}
    options = {"inner_radius": 20.0, "outer_radius": 62.0, "wall_phi": 0.55, "mean_phi": 0.6}
    fit = fit_profile(
        data, {**options, "friction_ratio": 0.8}, ["outer_radius", "slip"], flow="annular-shear"
    )
    assert fit.values["outer_radius"] == pytest.approx(60.0, rel=1e-6)
    assert fit.values["slip"] == pytest.approx(0.5, rel=1e-6)
    with pytest.raises(ParameterError, match=r"free .outer_slip.: the default member"):
        fit_profile(data, options, ["outer_slip", "slip"], flow="annular-shear")


@pytest.mark.parametrize("alpha", [1e-30, 1e6])
def test_the_scale_of_pi_factors_out(alpha):
    """No gravity: alpha scales p_c and the torque, not phi or u (any unit of stress)."""
    from dilatancy.rheology import NottJackson1992

    base = AnnularShear(inner_radius=20, outer_radius=60, outer_phi=0.57, **VARIABLE)
    r = np.linspace(20, 60, 41)
    ref = solve_annular_shear(base)
    sol = solve_annular_shear(base.replace(closure=NottJackson1992(alpha=alpha)))
    np.testing.assert_allclose(sol.phi(r), ref.phi(r), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.velocity(r), ref.velocity(r), rtol=0, atol=1e-10)
    np.testing.assert_allclose(sol.p_c(r), ref.p_c(r) * alpha / 4e-7, rtol=1e-10)
