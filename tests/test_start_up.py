"""Unsteady plane shear with dilation (dilatancy.flows.start_up): checks that can fail.

Mass to roundoff, the long-time limit against the steady solver (both volume-fraction
conditions), the homogeneous limit against the local ODE integrated independently,
observed orders in the time step and the grid, convergence as the regularisation is
removed, and the command line."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

from dilatancy import ConvergenceError, ParameterError, PlaneShear, solve_plane_shear
from dilatancy.cli import main
from dilatancy.flows.start_up import (
    StartUp,
    _System,
    homogeneous_dilation_rate,
    solve_start_up,
)
from dilatancy.rheology import NottJackson1992
from dilatancy.solvers.time_stepping import complex_step_jacobian, integrate

FIGURE2 = dict(gap=40.0, slip=1.65, friction_ratio=0.33, initial_phi=0.585, wall_phi=0.56)


@pytest.fixture(scope="module")
def fixed_gap():
    """The figure-2 walls started from rest at phi = 0.585, to 6 strain units."""
    return solve_start_up(StartUp(**FIGURE2, strain=6.0, nodes=48), outputs=[0.5, 3.0, 6.0])


@pytest.fixture(scope="module")
def stress_controlled():
    """A dense layer (0.59 in the bulk) under N = Pi(0.585): it dilates, the gap opens."""
    N = float(NottJackson1992().pressure(0.585))
    case = StartUp(**{**FIGURE2, "initial_phi": 0.59}, normal_stress=N, strain=6.0, nodes=48)
    return solve_start_up(case, outputs=[0.5, 3.0, 6.0])


def test_residual_is_analytic_so_the_complex_step_jacobian_is_exact():
    system = _System(StartUp(**FIGURE2, strain=1.0, nodes=16, normal_stress=0.02))
    z = system.initial_state()
    z[system.u] = np.linspace(1, 0, system.n) ** 2  # a sheared state
    z[system.v] = 1e-3 * np.sin(np.pi * system.xi)
    J = complex_step_jacobian(system, 0.3, z)
    rng = np.random.default_rng(1)
    for _ in range(3):
        dz = rng.standard_normal(z.size) * 1e-6 * (1 + np.abs(z))
        central = (system(0.3, z + dz) - system(0.3, z - dz)) / 2
        assert np.linalg.norm(central - J @ dz) < 1e-6 * np.linalg.norm(J @ dz)


def test_mass_is_conserved_to_roundoff(fixed_gap, stress_controlled):
    for solution in (fixed_gap, stress_controlled):
        assert solution.summary()["mass_drift"] < 1e-10
    # With stress control the gap changes: phi W is what is conserved, not W.
    W = np.asarray(stress_controlled.dataset.W)
    assert W[-1] > W[0] * 1.002


def test_fixed_gap_ends_on_the_steady_antisymmetric_member(fixed_gap):
    """Equal walls: the start-up ends on the steady no-gravity solution with the same mean
    phi, and on its antisymmetric member (u(W/2) = 1/2), the regularisation's error apart."""
    s = fixed_gap.summary()
    last = fixed_gap.dataset.isel(t=-1)
    y = fixed_gap.dataset.y.values
    steady = solve_plane_shear(PlaneShear(**_steady_walls(), mean_phi=s["final_mean_phi"]))
    assert np.max(np.abs(last.phi.values - steady.phi(y))) < 1e-6
    assert abs(s["final_mid_velocity"] - 0.5) < 1e-4
    # u to the regularisation's error (gdot_0 = 0.1 u_w/W: see the regularisation test).
    assert np.max(np.abs(last.u.values - steady.velocity(y))) < 2e-3
    # and the normal stress is the steady P.
    assert (
        abs(s["final_normal_stress"] - float(steady.fields(y[:1])["p_c"][0]))
        < 1e-5 * (s["final_normal_stress"])
    )


def test_stress_control_ends_on_the_steady_normal_stress_solution(stress_controlled):
    """Stress control: the steady state with p_c = N (3.4b) in place of the mean."""
    case = stress_controlled.case
    last = stress_controlled.dataset.isel(t=-1)
    W = float(last.W)
    xi = stress_controlled.dataset.y.values / case.gap
    steady = solve_plane_shear(
        PlaneShear(**{**_steady_walls(), "gap": W}, normal_stress=case.normal_stress)
    )
    assert np.max(np.abs(last.phi.values - steady.phi(xi * W))) < 1e-6
    # the gap holds the mass: W = mass / mean(steady phi)
    mass = float(stress_controlled.mass()[0])
    assert abs(mass / W - steady.phi.integral / W) < 1e-8
    assert np.max(np.abs(last.u.values - steady.with_mid_velocity(0.5).velocity(xi * W))) < 2e-3


def _steady_walls() -> dict:
    return dict(gap=40.0, slip=1.65, friction_ratio=0.33, wall_phi=0.56, ell=10.0)


def test_homogeneous_shear_dilates_as_the_local_ode():
    """A homogeneous state (uniform phi, linear u, v linear in y with the local dilation
    rate): the solver's interior equations hold with sigma_yy = -N, and its mass rows give
    d phi/dt = -phi (1 - N/Pi)/(mu_b + 4 mu/3) gdot, integrated here by scipy from the
    independent formula and compared with the solver's rows along the ODE's path."""
    closure = NottJackson1992()
    N = float(closure.pressure(0.585))
    W0, phi0 = 40.0, 0.59
    case = StartUp(
        gap=W0,
        slip=0.0,
        friction_ratio=1.0,
        initial_phi=phi0,
        normal_stress=N,
        strain=1.0,
        nodes=20,
        regularisation=1e-12,
    )
    system = _System(case)
    mu, n = case.friction, case.yield_exponent

    def rows(phi: float) -> tuple[float, np.ndarray]:
        W = W0 * phi0 / phi  # mass
        rate = float(homogeneous_dilation_rate(phi, N, closure, mu, n))  # d phi / d gamma
        dilation = -rate / phi / W  # v_y = gdot (v_y/gdot), gdot = u_w/W
        y = W * system.xi
        z = np.zeros(system.size)
        z[system.u] = 1 - y / W
        z[system.psi] = W * phi
        z[system.v] = dilation * y
        z[system.iW], z[system.iq] = W, dilation * W
        f = system(0.0, z)
        fields = system.fields(0.0, z)
        interior = slice(2, -2)
        # d sigma_yy/dxi = 0 to the roundoff of the third-derivative matrix (~1e-8 N).
        assert np.max(np.abs(f[system.v][interior])) < 1e-7 * N
        assert np.allclose(fields["normal_stress"], -N, rtol=1e-9)
        assert abs(f[system.iq]) < 1e-9 * N
        # d psi/dt at the interior points, psi = W phi uniform: W dphi/dt + phi dW/dt.
        dphi_dt = (f[system.psi] - phi * dilation * W) / W
        return rate / W, dphi_dt[interior]

    def ode(t, phi):
        return [rows(phi[0])[0]]

    path = solve_ivp(ode, (0, W0), [phi0], t_eval=np.linspace(0, W0, 5), rtol=1e-10)
    for phi in path.y[0]:
        expected, solver = rows(float(phi))
        assert np.allclose(solver, expected, rtol=1e-10, atol=0)
    assert path.y[0, -1] < phi0 - 2e-3  # it dilates towards Pi^-1(N)
    assert path.y[0, -1] > 0.585


def test_homogeneous_rate_in_terms_of_the_pressure():
    """The two forms of the local dilatancy: (1 - N/Pi)/(mu_b + 4 mu/3) = (1 - p/Pi)/mu_b,
    with p of (2.9c) and N = p - sigma'_yy, sigma'_yy = (4 mu/3) Pi v_y / gdot."""
    closure = NottJackson1992()
    phi, N, mu, n = 0.59, 0.012, 0.36, 1.1
    Pi = float(closure.pressure(phi))
    rate = -float(homogeneous_dilation_rate(phi, N, closure, mu, n)) / phi  # v_y / gdot
    mu_b = (n - 1) / (n * mu)
    p = Pi * (1 - mu_b * rate)  # (2.9c), homogeneous
    assert abs(p - (N + 4 * mu / 3 * Pi * rate)) < 1e-14
    assert abs(rate - (1 - p / Pi) / mu_b) < 1e-14


def _transient_state(case: StartUp, start: np.ndarray | None = None, rtol: float = 1e-9, **options):
    """The state after ``case.strain`` (from rest, or from ``start`` with the wall already
    moving), integrated to a tight tolerance unless ``options`` say otherwise."""
    system = _System(case)
    atol = np.full(system.size, rtol)
    z0 = system.initial_state() if start is None else start
    states, _ = integrate(
        system,
        system.mass,
        z0,
        case.strain * case.gap,
        rtol=rtol,
        atol=atol,
        first_step=1e-3,
        output_times=np.array([case.strain * case.gap]),
        check=system.check,
        **options,
    )
    return states[0], system


def test_second_order_in_the_time_step():
    """Fixed steps h, h/2, h/4, h/8 through the dilation transient (started from the
    state at strain 0.05 with the wall moving): BDF2's order 2."""
    N = float(NottJackson1992().pressure(0.585))
    case = StartUp(**{**FIGURE2, "initial_phi": 0.59}, normal_stress=N, strain=0.05, nodes=24)
    start, system = _transient_state(case)
    moving = case.replace(strain=0.2, ramp=1e-12)
    T = moving.strain * moving.gap
    states = [
        _transient_state(moving, start, 1e-7, fixed_step=T / m)[0] for m in (160, 320, 640, 1280)
    ]
    phi = [s[system.psi] / s[system.iW] for s in states]
    differences = [np.max(np.abs(phi[i] - phi[i + 1])) for i in range(3)]
    orders = np.log2(np.array(differences[:-1]) / np.array(differences[1:]))
    assert np.all(orders > 1.8), (differences, orders)
    assert np.all(orders < 2.3), (differences, orders)


def test_spectral_convergence_in_the_grid():
    """The transient at strain 0.1 on 24, 32, 40 nodes against 48: each refinement by 8
    nodes cuts the error by a growing factor (geometric convergence, faster than any
    power of the node spacing)."""
    N = float(NottJackson1992().pressure(0.585))
    xi = np.linspace(0, 1, 41)
    result = {}
    for nodes in (24, 32, 40, 48):
        case = StartUp(**{**FIGURE2, "initial_phi": 0.59}, normal_stress=N, strain=0.1, nodes=nodes)
        z, system = _transient_state(case, rtol=1e-8)
        result[nodes] = system.interpolation_matrix(xi) @ (z[system.psi] / z[system.iW])
    errors = [np.max(np.abs(result[n] - result[48])) for n in (24, 32, 40)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert ratios[0] > 4 and ratios[1] > 1.5 * ratios[0], (errors, ratios)
    assert errors[2] < 1e-4


def test_converges_as_the_regularisation_is_removed():
    """Steady u of the start-up against the steady solver's antisymmetric member at
    gdot_0 = 0.2, 0.1, 0.05 u_w/W: the error falls like gdot_0^2."""
    errors = []
    for reg in (0.2, 0.1, 0.05):
        case = StartUp(**{**FIGURE2, "initial_phi": 0.56}, strain=3.0, nodes=48, regularisation=reg)
        sol = solve_start_up(case, outputs=[3.0])
        y = sol.dataset.y.values
        steady = solve_plane_shear(PlaneShear(**_steady_walls(), mean_phi=0.56))
        # The member of the same u(W/2): the regularisation also sets how fast the flow
        # drifts to the antisymmetric one (docs/unsteady.md section 5).
        member = steady.with_mid_velocity(float(sol.nodal.mid_velocity[-1]))
        errors.append(np.max(np.abs(sol.dataset.u.isel(t=-1).values - member.velocity(y))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.5), (errors, orders)


def test_oscillatory_shear_reverses_and_keeps_mass():
    case = StartUp(**FIGURE2, strain=2.0, nodes=24, oscillation=(1.0, 1.0))
    sol = solve_start_up(case, outputs=np.linspace(0.05, 2.0, 40))
    ds = sol.dataset
    assert np.allclose(ds.wall_velocity, np.sin(2 * np.pi * ds.t))
    u_mid = sol.nodal.mid_velocity.values
    assert u_mid.max() > 0.05 and u_mid.min() < -0.05
    assert sol.summary()["mass_drift"] < 1e-10


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"strain": 0.0}, "strain must be > 0"),
        ({"initial_phi": 0.7}, r"initial_phi must be in \(0.5, 0.63\)"),
        ({"wall_phi": 0.45}, r"wall_phi must be in"),
        ({"yield_exponent": 1.0}, "yield_exponent must be > 1"),
        ({"friction": 0.0}, "friction must be > 0"),
        ({"normal_stress": -1.0}, "normal_stress must be > 0"),
        ({"inertia_number": 0.0}, "inertia_number must be > 0"),
        ({"oscillation": (1.0, 0.0)}, "oscillation must be AMPLITUDE,PERIOD"),
        ({"nodes": 8}, r"nodes must be an integer in \[12, 400\]"),
        ({"friction_ratio": 1.5}, r"friction_ratio must be in \(0, 1\]"),
        ({"ramp": 1.0}, r"ramp must be below strain \(1.0\)"),
    ],
)
def test_bad_input_is_refused(changes, match):
    with pytest.raises(ParameterError, match=match):
        StartUp(**{**FIGURE2, "strain": 1.0, **changes})


#: The command and the walls of the command-line tests.
CLI_WALLS = ("start-up", "--gap", "20", "--slip", "1", "--friction-ratio", "0.5")


def test_cli_writes_netcdf_with_t_and_y(tmp_path, capsys):
    out = tmp_path / "start.nc"
    profile = tmp_path / "phi.csv"
    y = np.linspace(0, 20, 11)
    profile.write_text("y,phi\n" + "".join(f"{a},{0.58 + 0.0005 * a}\n" for a in y))
    code = main(
        [
            *CLI_WALLS,
            "--initial-phi",
            str(profile),
            "--wall-phi",
            "0.57",
            "--strain",
            "1",
            "--nodes",
            "20",
            "--outputs",
            "5",
            "--points",
            "21",
            "--output",
            str(out),
        ]
    )
    assert code == 0
    assert "mass drift" in capsys.readouterr().out
    ds = xr.open_dataset(out)
    assert ds.phi.dims == ("t", "y") and ds.sizes == {"t": 6, "y": 21}
    for name in ("u", "v", "p", "p_c", "shear_rate", "W", "N", "moving_wall_slip"):
        assert name in ds
    assert ds.attrs["control"] == "fixed gap"
    assert float(ds.phi.isel(t=0, y=0)) == pytest.approx(0.57)
    ds.close()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--strain", "-1"], "strain must be > 0"),
        (["--initial-phi", "nope.csv"], "nope.csv"),
        (["--oscillate", "1"], "--oscillate must be AMPLITUDE,PERIOD"),
        (["--yield-exponent", "0.5"], "--yield-exponent must be > 1"),
    ],
)
def test_cli_errors_are_one_line(tmp_path, capsys, args, message):
    base = [
        *CLI_WALLS,
        "--initial-phi",
        "0.58",
        "--strain",
        "1",
        "--output",
        str(tmp_path / "s.nc"),
    ]
    for i in range(0, len(args), 2):
        if args[i] in base:
            base[base.index(args[i]) + 1] = args[i + 1]
        else:
            base += args[i : i + 2]
    assert main(base) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_a_state_outside_the_closure_is_rejected_with_where_and_when():
    """A step whose phi leaves (phi_min, phi_max) is refused (the integrator retries it
    smaller); if every step size is refused the error names the last reason."""
    from dilatancy.solvers.time_stepping import StepFailure

    case = StartUp(**FIGURE2, strain=1.0, nodes=16)
    system = _System(case)
    z = system.initial_state()
    z[system.psi][5] = 0.64 * case.gap
    with pytest.raises(StepFailure, match=r"phi = 0.64 at y = .* left the closure's domain"):
        system.check(2.0, z)

    def refuse(t, z):
        raise StepFailure("phi = 0.7 at y = 3 d_p left the closure's domain (0.5, 0.63)")

    with pytest.raises(ConvergenceError, match=r"last rejection: phi = 0\.7 at y = 3"):
        integrate(
            refuse,
            np.ones(2),
            np.zeros(2),
            1.0,
            rtol=1e-6,
            atol=1e-9,
            first_step=0.1,
            output_times=np.array([1.0]),
        )


@pytest.mark.parametrize(("control", "nodes"), [("fixed gap", 64), ("normal stress", 48)])
def test_x_momentum_of_the_layer_changes_by_the_net_wall_force(control, nodes):
    """rho_p d/dt integral phi u dy = sigma_yx(W) - sigma_yx(0) (the walls' impulse): holds
    only with the right inertia coefficient and the advective and moving-frame terms, and
    tests the inertial transient the steady checks cannot see.  The discrete balance
    converges with the nodes (fixed gap: 1e-2, 1e-3, 1.5e-5 at 48, 56, 64; under stress
    control 4e-6 at 48), since the momentum rows stop two nodes from each wall."""
    N = float(NottJackson1992().pressure(0.585)) if control == "normal stress" else None
    case = StartUp(
        **{**FIGURE2, "initial_phi": 0.59},
        normal_stress=N,
        strain=0.2,
        nodes=nodes,
        inertia_number=1e-2,
        rtol=1e-7,
    )
    strains = np.linspace(0.02, 0.2, 181)
    solution = solve_start_up(case, outputs=strains)
    system = _System(case)
    ds = solution.dataset.isel(t=slice(1, None))
    # integral phi u dy from the output profiles (uniform in xi, W(t) dxi), Simpson's rule.
    from scipy.integrate import simpson

    xi = ds.y.values / case.gap
    momentum = system.inertia * simpson(ds.phi.values * ds.u.values, x=xi, axis=1) * ds.W.values
    force = ds.stationary_wall_shear_stress.values - ds.moving_wall_shear_stress.values
    impulse = simpson(force, x=strains * case.gap)
    assert abs(momentum[-1] - momentum[0] - impulse) < 1e-4 * abs(impulse)
    assert abs(impulse) > 0.1 * abs(momentum[-1])  # the balance is not trivially zero


def test_error_falls_with_the_tolerance():
    """The adaptive integration against a tight reference: each decade of rtol buys at
    least a factor 3 in phi and u (error control on the evolution rows works)."""
    N = float(NottJackson1992().pressure(0.585))
    base = StartUp(**{**FIGURE2, "initial_phi": 0.59}, normal_stress=N, strain=0.3, nodes=24)
    runs = {
        rtol: solve_start_up(base.replace(rtol=rtol), outputs=[0.3]).dataset.isel(t=-1)
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7)
    }
    errors = [
        max(
            float(np.abs(runs[r].phi - runs[1e-7].phi).max()),
            float(np.abs(runs[r].u - runs[1e-7].u).max()),
        )
        for r in (1e-4, 1e-5, 1e-6)
    ]
    assert errors[0] > 3 * errors[1] > 9 * errors[2], errors


def test_gravity_start_up_ends_on_figure_3():
    """Figure 3 (W = 23, N = 23, gravity): started at rest in the hydrostatic critical state
    (the only start the model allows under this load, docs/unsteady.md), the wall set
    moving; the flow ends on the steady figure-3 solution (phi to 1e-6, u to the
    regularisation's error), with the mass and the gap kept."""
    from dilatancy.start_up_options import start_up_from_options

    options = {
        "gap": 23.0,
        "slip": 1.65,
        "friction_ratio": 0.33,
        "wall_phi": 0.59,
        "gravity": True,
        "normal_stress": 23.0,
        "initial_phi": "hydrostatic",
        "strain": 3.0,
    }
    case = start_up_from_options(options)
    solution = solve_start_up(case, outputs=[0.5, 3.0])
    last = solution.dataset.isel(t=-1)
    steady = solve_plane_shear(
        PlaneShear(
            gap=23.0,
            slip=1.65,
            friction_ratio=0.33,
            wall_phi=0.59,
            gravity=True,
            normal_stress=23.0,
        )
    )
    y = last.y.values  # xi W_0: the gap stays 23 to 1e-6
    assert solution.summary()["mass_drift"] < 1e-10
    assert abs(float(last.W) - 23.0) < 1e-5
    assert np.max(np.abs(last.phi.values - steady.phi(y))) < 1e-6
    assert np.max(np.abs(last.u.values - steady.velocity(y))) < 5e-3
    assert abs(float(last.N) - 23.0) < 1e-9
    with pytest.raises(ParameterError, match="gravity needs normal_stress"):
        StartUp(**{**FIGURE2, "strain": 1.0}, gravity=True, base_phi=None)


def test_case_file_reads_the_hydrostatic_start_and_profile_paths(tmp_path):
    from dilatancy.start_up_options import read_start_up_case

    case = tmp_path / "case.toml"
    case.write_text('gravity = true\ninitial-phi = "hydrostatic"\nclosure = "c.toml"\n')
    options = read_start_up_case(case)
    assert options["initial_phi"] == "hydrostatic"  # a keyword, not a path
    assert options["closure"] == str(tmp_path / "c.toml")  # relative to the case file
    assert options["gravity"] is True


@pytest.mark.parametrize(
    ("csv", "message"),
    [
        ("y,phi\n", "needs a header row and at least two rows"),
        ("y,phi\n0,0.58\n10.3,0.9\n20,0.58\n", "the phi column of --initial-phi"),
    ],
)
def test_a_bad_initial_profile_file_is_one_line(tmp_path, capsys, csv, message):
    profile = tmp_path / "phi.csv"
    profile.write_text(csv)
    args = [*CLI_WALLS, "--initial-phi", str(profile), "--strain", "1"]
    assert main([*args, "--output", str(tmp_path / "s.nc")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_a_case_file_flag_must_be_a_boolean(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text('gravity = "false"\n')
    args = [*CLI_WALLS, "--case", str(case), "--initial-phi", "0.58", "--strain", "1"]
    assert main([*args, "--output", str(tmp_path / "s.nc")]) == 1
    assert "gravity must be true or false" in capsys.readouterr().err


def _mid_velocity(regularisation, friction_slope):
    case = StartUp(
        gap=40.0, slip=1.65, friction_ratio=0.33, wall_phi=0.56, base_phi=0.58,
        initial_phi=0.585, strain=2.0, regularisation=regularisation,
        friction_slope=friction_slope,
    )  # fmt: skip
    dataset = solve_start_up(case, outputs=[1.0, 2.0]).dataset
    u = dataset.u.isel(t=-1).values
    return float(np.interp(20.0, dataset.y.values, u))


def test_a_weak_rate_dependence_selects_the_member_with_equal_wall_inertia_numbers():
    """Unequal walls (phi 0.56 and 0.58): the rate-independent family has one steady
    member per u(W/2), and the start-up's member depends on the regularisation gdot_0.
    With mu = mu_s + b_mu I (b_mu = 0.43, the DEM's) and the wall friction (mu_w/mu) mu(I),
    the friction conditions of the two walls agree only where the walls' inertia numbers
    do, I(0) = I(W): the member the steady solver gives for that condition, approached as
    gdot_0 -> 0 at fixed b_mu (converging, not drifting)."""
    import scipy.optimize

    from dilatancy.options import case_from_options
    from dilatancy.simulation import solve_steady

    steady_case = case_from_options(
        {"gap": 40.0, "slip": 1.65, "friction_ratio": 0.33, "wall_phi": 0.56,
         "base_phi": 0.58, "mean_phi": 0.585, "mid_velocity": 0.5},
        "plane-shear",
    )  # fmt: skip
    family = solve_steady(steady_case, select=False)
    Pi = steady_case.closure.pressure(np.array([0.56, 0.58]))

    def unequal_inertia(t):
        rate = np.abs(family.member(t).fields(np.array([0.0, 40.0]))["shear_rate"])
        return rate[0] / np.sqrt(Pi[0]) - rate[1] / np.sqrt(Pi[1])

    t = scipy.optimize.brentq(unequal_inertia, 1e-6, 1 - 1e-6)
    selected = float(family.member(t).velocity(np.array([20.0]))[0])
    assert selected == pytest.approx(0.7695, abs=1e-3)
    mids = [_mid_velocity(g, 0.43) for g in (0.05, 0.025, 0.0125)]
    steps = np.diff(mids)
    assert steps[0] > 2 * steps[1] > 0  # converging as gdot_0 halves (order ~1.6)
    limit = mids[2] + steps[1] / (steps[0] / steps[1] - 1)  # Richardson
    # The limit is that member to within the bulk's own rate dependence, O(b_mu I / mu_s)
    # ~ 0.5 % (the start-ups run at I = 1e-3).
    assert abs(limit - selected) < 0.01
    # Without the rate dependence the state at the same strain is set by gdot_0 (still
    # drifting, towards members that also depend on gdot_0: docs/unsteady.md section 5),
    # far from that member.
    plain = [_mid_velocity(g, 0.0) for g in (0.05, 0.025)]
    assert all(abs(selected - m) > 0.2 for m in plain) and plain[0] - plain[1] > 0.03


def test_sizes_are_checked_before_the_work_in_the_api_and_the_command_line(tmp_path, capsys):
    """outputs x points beyond the stated cap is refused before any integration, in the
    API and on the command line alike (both read dilatancy.parameters)."""
    from dilatancy.parameters import MAX_PROFILE_VALUES

    case = StartUp(**FIGURE2, strain=1.0, nodes=16)
    with pytest.raises(ParameterError, match=r"outputs x points must be at most 4e\+06"):
        solve_start_up(case, outputs=20_000, points=2_000)
    assert 20_000 * 2_000 > MAX_PROFILE_VALUES
    args = ["start-up", "--gap", "40", "--slip", "1.65", "--friction-ratio", "0.33"]
    args += ["--initial-phi", "0.585", "--wall-phi", "0.56", "--strain", "1"]
    args += ["--outputs", "1000000", "--output", str(tmp_path / "s.nc")]
    assert main(args) == 1
    assert "got 1000000 x 201" in capsys.readouterr().err
    assert not (tmp_path / "s.nc").exists()


def test_an_integration_limit_is_reported_in_the_users_strain(monkeypatch):
    """When the step limit stops the integration, the message gives the strain reached and
    the strain asked for (not the integrator's time)."""
    import functools

    import dilatancy.flows.start_up as start_up

    monkeypatch.setattr(start_up, "integrate", functools.partial(integrate, max_steps=30))
    with pytest.raises(ConvergenceError, match=r"more than 30 steps \(at strain [0-9.e-]+ of 2\)"):
        solve_start_up(StartUp(**FIGURE2, strain=2.0, nodes=16), outputs=[1.0, 2.0])
