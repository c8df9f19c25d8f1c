"""Steady plane shear: closed forms, refinement, an independent formulation, balances,
symmetry, the no-gravity family and every error path."""

import inspect

import numpy as np
import pytest

from dilatancy import (
    ConvergenceError,
    DegenerateProblemError,
    ParameterError,
    PlaneShear,
    solve_plane_shear,
)
from dilatancy.reference.plane_bvp import solve_with_solve_bvp
from dilatancy.rheology import NottJackson1992, nonlocal_stress
from dilatancy.solvers.collocation import solve, solve_at


def closed_form(y, W, K, ratio, ell):
    """u/u_w = 1/2 + sinh(zeta (W/2 - y)) / (2 beta) (section 3 of the paper)."""
    zeta = np.sqrt(1 - ratio) / ell
    if zeta == 0:
        return 0.5 + (W / 2 - y) / (W + 2 * K)
    beta = K * zeta * np.cosh(W * zeta / 2) + np.sinh(W * zeta / 2)
    return 0.5 + np.sinh(zeta * (W / 2 - y)) / (2 * beta)


@pytest.mark.parametrize(
    "W, K, ratio, ell",
    [
        (40, 0.95, 0.1, 10),
        (40, 1.65, 0.33, 10),
        (23, 0.0, 0.5, 5),
        (200, 2.0, 0.05, 10),
        (40, 1.65, 1.0, 10),
        (10, 0.3, 0.9, 20),
    ],
)
def test_constant_phi_matches_closed_form(W, K, ratio, ell):
    case = PlaneShear(
        gap=W, slip=K, friction_ratio=ratio, ell=ell, mean_phi=0.585, constant_phi=True
    )
    y = np.linspace(0, W, 401)
    u = solve_plane_shear(case).fields(y)["u"]
    assert np.max(np.abs(u - closed_form(y, W, K, ratio, ell))) < 1e-10


def test_large_gap_limit_is_exponential():
    """W >> ell: u -> (1/2)[1 + exp(-zeta y)/(1 + K zeta)] near the moving wall."""
    K, ratio, ell = 1.65, 0.33, 10.0
    case = PlaneShear(
        gap=1000, slip=K, friction_ratio=ratio, ell=ell, mean_phi=0.585, constant_phi=True
    )
    zeta = np.sqrt(1 - ratio) / ell
    y = np.linspace(0, 100, 51)
    u = solve_plane_shear(case).fields(y)["u"]
    np.testing.assert_allclose(u, 0.5 * (1 + np.exp(-zeta * y) / (1 + K * zeta)), atol=1e-10)


def test_variable_phi_converges_spectrally(figure2):
    """Refinement study on the figure-2 case: errors fall exponentially with N."""
    case = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    problem = case.volume_fraction_problem()
    reference = figure2["dw_dp"]
    y = np.linspace(0, 40, 201)
    points = np.array([17, 25, 33, 41, 49])
    errors = []
    for p in points:
        guess, constants = case.volume_fraction_guess()
        sol = solve_at(problem, guess, p, constants)
        errors.append(np.max(np.abs(sol(y) - reference.phi(y))))
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0), errors
    slope = np.polyfit(points, np.log10(errors), 1)[0]
    assert slope < -0.15, (slope, errors)  # exponential: a decade per < 7 points
    assert errors[-1] < 1e-9


def test_reported_accuracy_is_met_by_a_finer_solve(figure2):
    """The adaptive solve agrees with a much finer fixed-resolution solve, and so does the
    velocity at a tighter tolerance."""
    case = figure2["dw_dp"].case
    vf = figure2["dw_dp"].phi_solution
    fine = solve_at(case.volume_fraction_problem(), vf, 401, vf.constants)
    y = np.linspace(0, 40, 301)
    assert np.max(np.abs(fine(y) - figure2["dw_dp"].phi(y))) < 1e-11
    tight = solve_plane_shear(case, tol=1e-13)
    assert np.max(np.abs(tight.velocity(y) - figure2["dw_dp"].velocity(y))) < 1e-10
    for tol in (1e-6, 1e-8):
        loose = solve_plane_shear(case, tol=tol)
        assert np.max(np.abs(loose.velocity(y) - tight.velocity(y))) < tol


@pytest.mark.parametrize("key", ["dw_dp", "dw_half_dp", "fully_rough"])
def test_agrees_with_independent_solve_bvp_formulation(figure2, key):
    from dilatancy.presets import figure2_cases

    ref = solve_with_solve_bvp(figure2_cases()[key], tol=1e-9)
    y = np.linspace(0, 40, 201)
    got = figure2[key].fields(y)
    np.testing.assert_allclose(got["phi"], ref.sol(y)[0], atol=1e-8)
    np.testing.assert_allclose(got["u"], ref.sol(y)[4], atol=1e-7)
    np.testing.assert_allclose(got["p_c"], ref.sol(y)[3], rtol=1e-7)


@pytest.mark.parametrize("key", ["base_at_W", "base_at_ell"])
def test_gravity_agrees_with_independent_solve_bvp_formulation(figure3, key):
    from dilatancy.presets import figure3_cases

    case = figure3_cases()[key]
    ref = solve_with_solve_bvp(case, tol=1e-9)
    y = np.linspace(0, case.extent, 201)
    got = figure3[key].fields(y)
    np.testing.assert_allclose(got["phi"], ref.sol(y)[0], atol=1e-8)
    np.testing.assert_allclose(got["p_c"], ref.sol(y)[2], rtol=1e-8)
    np.testing.assert_allclose(got["u"], ref.sol(y)[3], atol=1e-7)


def test_no_gravity_balances_and_conditions(figure2):
    W = 40.0
    for key, sol in figure2.items():
        case = sol.case
        y = np.linspace(0, W, 2001)
        f = sol.fields(y)
        # Mean volume fraction (3.4a), wall values (3.4c,d), uniform p_c.
        assert np.trapezoid(f["phi"], y) / W == pytest.approx(0.585, abs=1e-6), key
        if not case.constant_phi:
            assert f["phi"][0] == pytest.approx(case.wall_phi, abs=1e-12)
            assert f["phi"][-1] == pytest.approx(case.base_phi, abs=1e-12)
        assert np.ptp(f["p_c"]) < 1e-12 * f["p_c"][0]
        # Slip (3.2a) at both walls, with the wall normals n_y = +1 and -1.
        du = sol.shear(np.array([0.0, W]))
        assert f["u"][0] - 1 == pytest.approx(case.slip * du[0], abs=1e-12)
        assert f["u"][-1] == pytest.approx(-case.slip * du[1], abs=1e-12)
        assert np.all(sol.shear(y) < 0)


def test_stress_from_the_constitutive_law_is_uniform(figure2, figure3):
    """sigma_yx from (2.9a) on the solution fields equals -mu_w p_c(0) everywhere (3.1a)."""
    mu = 0.4
    for sol in [*figure2.values(), *figure3.values()]:
        case = sol.case
        # Near the base u' -> 0 and (2.9a) becomes 0/0: check where u' is not small.
        y = np.linspace(0, case.extent * (0.9 if case.gravity else 1), 301)
        du, d3u = sol.shear(y), sol.velocity_third_derivative(y)
        D = np.zeros((y.size, 3, 3))
        D[:, 0, 1] = D[:, 1, 0] = du / 2
        lap_D = np.zeros_like(D)
        lap_D[:, 0, 1] = lap_D[:, 1, 0] = d3u / 2
        phi, d2phi = sol.phi(y), sol.phi_second_derivative(y)
        if case.constant_phi:
            continue  # the closure is dropped there; the closed-form tests cover it
        out = nonlocal_stress(
            phi, D, 0 * y, d2phi, lap_D, 0 * y, mu=mu, n=1.05, ell=case.ell, closure=case.closure
        )
        tau = -case.friction_ratio * mu * sol.p_c(np.array([0.0]))[0]
        # u''' comes from differentiating the interpolant twice: ~1e-7 relative.
        np.testing.assert_allclose(out.sigma[:, 1, 0], tau, rtol=1e-6)
        # (2.9b) multiplies phi'' by ell^2 Pi' ~ 10^5 near phi = 0.62: ~1e-7 relative.
        np.testing.assert_allclose(-out.sigma[:, 1, 1], sol.p_c(y), rtol=1e-6)
        assert sol.shear_stress_over_mu * mu == pytest.approx(tau)


def test_symmetric_walls_give_symmetric_phi_and_antisymmetric_u(figure2):
    y = np.linspace(0, 40, 101)
    for sol in figure2.values():
        f, g = sol.fields(y), sol.fields(40 - y)
        np.testing.assert_allclose(f["phi"], g["phi"], atol=1e-12)
        np.testing.assert_allclose(f["u"] + g["u"], 1.0, atol=1e-12)


def test_gravity_balances_and_base(figure3):
    for sol in figure3.values():
        case = sol.case
        yb = case.extent
        y = np.linspace(0, yb, 801)
        f = sol.fields(y)
        assert f["p_c"][0] == pytest.approx(23.0, abs=1e-10)
        assert f["phi"][0] == pytest.approx(case.wall_phi, abs=1e-12)
        # dp_c/dy = phi (3.1b), integrated.
        integral = np.concatenate(
            [[0], np.cumsum(0.5 * (f["phi"][1:] + f["phi"][:-1]) * np.diff(y))]
        )
        np.testing.assert_allclose(f["p_c"] - 23.0, integral, atol=1e-5)
        assert f["u"][-1] == pytest.approx(0.0, abs=1e-12)
        assert sol.shear(np.array([yb]))[0] == pytest.approx(0.0, abs=1e-12)
        below = sol.fields(np.linspace(yb, 23.0, 5))
        np.testing.assert_allclose(below["u"], 0.0, atol=1e-12)
        np.testing.assert_allclose(below["phi"], f["phi"][-1], atol=1e-13)
        if yb < 23.0:
            assert np.all(np.diff(below["p_c"]) > 0)
            np.testing.assert_allclose(np.diff(below["p_c"]), np.diff(below["y"]) * f["phi"][-1])


def test_mid_velocity_selects_a_member_with_the_same_stress():
    base = dict(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    anti = solve_plane_shear(PlaneShear(**base))
    lo, hi = anti.mid_velocity_range
    assert lo < 0.5 < hi
    mid = np.array([20.0])
    for m in (lo, 0.3, 0.5, 0.8, hi):
        sol = solve_plane_shear(PlaneShear(mid_velocity=m, **base))
        assert sol.velocity(mid)[0] == pytest.approx(m, abs=1e-12)
        assert sol.shear_stress_over_mu == anti.shear_stress_over_mu
        assert np.all(sol.shear(np.linspace(0, 40, 401)) <= 1e-12)
    # The extremes carry all the shear at one wall: u' = 0 at the other.
    at_lo = solve_plane_shear(PlaneShear(mid_velocity=lo, **base))
    at_hi = solve_plane_shear(PlaneShear(mid_velocity=hi, **base))
    assert at_lo.shear(np.array([40.0]))[0] == pytest.approx(0, abs=1e-10)
    assert at_hi.shear(np.array([0.0]))[0] == pytest.approx(0, abs=1e-10)


def test_mid_velocity_outside_range_is_refused_with_the_range():
    base = dict(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    lo, hi = solve_plane_shear(PlaneShear(**base)).mid_velocity_range
    for m in (lo - 1e-3, hi + 1e-3, 1.5, -0.2):
        with pytest.raises(
            ParameterError, match=rf"mid_velocity must be in \[{lo:.6g}, {hi:.6g}\]"
        ):
            solve_plane_shear(PlaneShear(mid_velocity=m, **base))


def test_unequal_walls_need_a_selection():
    base = dict(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    with pytest.raises(DegenerateProblemError, match="one-parameter family"):
        PlaneShear(base_phi=0.57, **base)
    sol = solve_plane_shear(PlaneShear(base_phi=0.57, mid_velocity=0.45, **base))
    assert sol.velocity(np.array([20.0]))[0] == pytest.approx(0.45, abs=1e-12)
    assert sol.phi(np.array([40.0]))[0] == pytest.approx(0.57, abs=1e-12)


def test_wall_phi_near_the_interior_uses_few_points():
    """A nearly uniform state is resolved on the first grid."""
    sol = solve_plane_shear(
        PlaneShear(gap=40, slip=1.0, friction_ratio=0.3, mean_phi=0.585, wall_phi=0.584)
    )
    first_grid = inspect.signature(solve).parameters["initial_points"].default
    assert sol.convergence["phi"]["points"] == first_grid
    assert sol.convergence["phi"]["newton_iterations"] <= 3


def test_non_convergence_is_an_error_with_residual():
    case = PlaneShear(gap=40, slip=1.0, friction_ratio=0.3, mean_phi=0.6299, wall_phi=0.5001)
    with pytest.raises(ConvergenceError, match="residual"):
        solve_plane_shear(case)


def test_solver_resolution_limit_is_reported():
    case = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    with pytest.raises(ConvergenceError, match="decayed only"):
        guess, constants = case.volume_fraction_guess()
        solve(case.volume_fraction_problem(), guess, constants, initial_points=17, max_points=25)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"gap": 0}, r"gap must be > 0"),
        ({"gap": float("nan")}, r"gap must be a finite"),
        ({"gap": "wide"}, r"gap must be a number"),
        ({"ell": -1}, r"ell must be > 0"),
        ({"slip": -0.1}, r"slip must be >= 0"),
        ({"friction_ratio": 0}, r"friction_ratio must be in \(0, 1\]"),
        ({"friction_ratio": 1.01}, r"friction_ratio must be in \(0, 1\]"),
        ({"wall_phi": 0.63}, r"wall_phi must be in \(0.5, 0.63\)"),
        ({"mean_phi": 0.45}, r"mean_phi must be in"),
        ({"base_phi": 0.7, "mid_velocity": 0.5}, r"base_phi must be in"),
        ({"mean_phi": None}, r"give one of mean_phi .* and normal_stress"),
        ({"wall_phi": None}, r"wall_phi is required"),
        ({"normal_stress": 5.0}, r"give one of mean_phi .* and normal_stress"),
        ({"normal_stress": -1.0, "mean_phi": None}, r"normal_stress must be > 0"),
        ({"base_at": 5.0}, r"base_at applies only with gravity"),
    ],
)
def test_bad_no_gravity_input(changes, match):
    base = dict(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    base.update(changes)
    with pytest.raises(ParameterError, match=match):
        PlaneShear(**base)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"normal_stress": 0.0}, r"normal_stress must be > 0"),
        ({"normal_stress": None}, r"normal_stress is required"),
        ({"base_at": 0.0}, r"base_at must be in \(0, 23\]"),
        ({"base_at": 23.5}, r"base_at must be in \(0, 23\]"),
        ({"mean_phi": 0.58}, r"mean_phi applies only without gravity"),
        ({"wall_phi": 0.4}, r"wall_phi must be in"),
    ],
)
def test_bad_gravity_input(changes, match):
    base = dict(
        gap=23, slip=1.65, friction_ratio=0.33, wall_phi=0.59, gravity=True, normal_stress=23.0
    )
    base.update(changes)
    with pytest.raises(ParameterError, match=match):
        PlaneShear(**base)


def test_closure_bounds_follow_the_closure():
    from dilatancy import NottJackson1992

    case = PlaneShear(
        gap=40,
        slip=1,
        friction_ratio=0.3,
        mean_phi=0.6,
        wall_phi=0.58,
        closure=NottJackson1992(phi_min=0.55, phi_max=0.64),
    )
    assert solve_plane_shear(case).phi(np.array([20.0]))[0] > 0.6
    with pytest.raises(ParameterError, match=r"\(0.55, 0.64\)"):
        case.replace(wall_phi=0.54)


def test_selecting_members_without_solving_matches_a_fresh_solve():
    base = dict(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    anti = solve_plane_shear(PlaneShear(**base))
    fresh = solve_plane_shear(PlaneShear(mid_velocity=0.37, **base))
    y = np.linspace(0, 40, 81)
    np.testing.assert_allclose(
        anti.with_mid_velocity(0.37).velocity(y), fresh.velocity(y), atol=1e-12
    )
    assert anti.with_mid_velocity(0.37).case.mid_velocity == 0.37
    band = anti.member(1.0)  # all the shear at the moving wall
    assert band.shear(np.array([40.0]))[0] == pytest.approx(0, abs=1e-12)
    assert band.case.mid_velocity == pytest.approx(anti.mid_velocity_range[0])
    with pytest.raises(ParameterError, match=r"fraction must be in \[0, 1\]"):
        anti.member(1.2)
    with pytest.raises(ParameterError, match="mid_velocity must be in"):
        anti.with_mid_velocity(0.99)


def test_warm_start_gives_the_same_solution_in_fewer_iterations():
    a = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, wall_phi=0.56)
    b = a.replace(slip=1.0, friction_ratio=0.4)  # the volume-fraction problem is unchanged
    cold = solve_plane_shear(b)
    warm = solve_plane_shear(b, warm_start=solve_plane_shear(a))
    y = np.linspace(0, 40, 81)
    np.testing.assert_allclose(warm.velocity(y), cold.velocity(y), atol=1e-10)
    assert (
        warm.convergence["phi"]["newton_iterations"] < cold.convergence["phi"]["newton_iterations"]
    )


def test_constant_phi_with_gravity_against_solve_bvp():
    """Constant phi under gravity: p_c = N + phi_0 y and lambda = (p_c - r N)/(ell^2 p_c);
    the velocity checked against solve_bvp on the third-order system."""
    from scipy.integrate import solve_bvp

    N, phi0, r, K, ell, yb = 23.0, 0.6, 0.33, 1.65, 10.0, 15.0
    case = PlaneShear(
        gap=23,
        slip=K,
        friction_ratio=r,
        wall_phi=phi0,
        gravity=True,
        normal_stress=N,
        base_at=yb,
        constant_phi=True,
    )
    sol = solve_plane_shear(case)

    def lam(y):
        p = N + phi0 * y
        return (p - r * N) / (ell**2 * p)

    y0 = np.linspace(0, yb, 50)
    ref = solve_bvp(
        lambda y, z: np.vstack([z[1], z[2], lam(y) * z[1]]),
        lambda a, b: np.array([a[0] - 1 - K * a[1], b[0], b[1]]),
        y0,
        np.vstack([1 - y0 / yb, -np.ones_like(y0) / yb, 0 * y0]),
        tol=1e-10,
    )
    assert ref.success
    y = np.linspace(0, yb, 101)
    np.testing.assert_allclose(sol.velocity(y), ref.sol(y)[0], atol=1e-8)
    np.testing.assert_allclose(sol.p_c(y), N + phi0 * y)


class ExponentialClosure:
    """Another closure, Pi = exp(k (phi - phi_ref)) on (0.5, 0.65): the model takes it."""

    phi_min, phi_max, k, phi_ref = 0.5, 0.65, 60.0, 0.58

    def check_volume_fraction(self, phi, name="phi"):
        phi = np.asarray(phi, dtype=float)
        if not np.all((phi > self.phi_min) & (phi < self.phi_max)):
            raise ParameterError(f"{name} must be in ({self.phi_min}, {self.phi_max})")

    def pressure(self, phi):
        return np.exp(self.k * (np.asarray(phi, dtype=float) - self.phi_ref))

    def pressure_derivative(self, phi):
        return self.k * self.pressure(phi)

    def pressure_second_derivative(self, phi):
        return self.k**2 * self.pressure(phi)

    def pressure_and_derivatives(self, phi):
        P = self.pressure(phi)
        return P, self.k * P, self.k**2 * P

    def volume_fraction(self, p_c):
        return self.phi_ref + np.log(np.asarray(p_c, dtype=float)) / self.k


def test_another_closure_plugs_in():
    from dilatancy import CriticalStateClosure

    closure = ExponentialClosure()
    assert isinstance(closure, CriticalStateClosure)
    case = PlaneShear(
        gap=40, slip=1.0, friction_ratio=0.3, mean_phi=0.585, wall_phi=0.57, closure=closure
    )
    sol = solve_plane_shear(case)
    y = np.linspace(0, 40, 2001)
    assert np.trapezoid(sol.phi(y), y) / 40 == pytest.approx(0.585, abs=1e-6)
    # (2.9b) with this closure: p_c = Pi - ell^2 Pi' phi'' is uniform.
    P0, P1, _ = closure.pressure_and_derivatives(sol.phi(y[1:-1]))
    p_c = P0 - 100 * P1 * sol.phi_second_derivative(y[1:-1])
    np.testing.assert_allclose(p_c, sol.p_c(y[1:-1]), rtol=1e-6)
    with pytest.raises(ParameterError, match=r"wall_phi must be in \(0.5, 0.65\)"):
        case.replace(wall_phi=0.66)


def test_no_solution_with_a_positive_pressure_is_refused():
    """Walls far denser than the mean with a long ell: (2.9b) balances only with p_c < 0,
    where lambda < 0 and the shear rate would oscillate; refused, not returned."""
    case = PlaneShear(gap=40, ell=30, slip=1.0, friction_ratio=0.3, wall_phi=0.62, mean_phi=0.585)
    with pytest.raises(ParameterError, match="positive critical-state pressure"):
        solve_plane_shear(case)


def test_every_returned_solution_meets_its_conditions_over_a_parameter_grid():
    """Over a grid of gaps, lengths and volume fractions each case either returns a profile
    that satisfies the mean, the wall values, p_c > 0 and a one-signed shear rate, or
    raises one of the library's errors: never a wrong number."""
    import itertools

    from dilatancy.errors import DilatancyError

    outcomes = {"solved": 0, "refused": 0}
    for W, ell, wall, mean in itertools.product(
        [20.0, 40.0], [5.0, 20.0], [0.55, 0.59, 0.62], [0.57, 0.6]
    ):
        case = PlaneShear(
            gap=W, ell=ell, slip=1.0, friction_ratio=0.3, wall_phi=wall, mean_phi=mean
        )
        try:
            sol = solve_plane_shear(case)
        except DilatancyError:
            outcomes["refused"] += 1
            continue
        outcomes["solved"] += 1
        y = np.linspace(0, W, 2001)
        f = sol.fields(y)
        assert np.trapezoid(f["phi"], y) / W == pytest.approx(mean, abs=1e-6)
        assert f["phi"][0] == pytest.approx(wall, abs=1e-12)
        assert np.all(f["p_c"] > 0)
        shear = sol.shear(y)
        assert np.all(shear <= 1e-9 * np.max(np.abs(shear)))
    # Both branches are exercised (14 solved, 10 refused when written).
    assert outcomes["solved"] >= 10 and outcomes["refused"] >= 1, outcomes


def test_normal_stress_condition_reproduces_the_mean_condition():
    """Without gravity, p_c = N (3.4b) in place of the mean (3.4a): with N the P of a
    mean-phi solution, the same phi and u to roundoff, and the mean comes back."""
    mean = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.56, mean_phi=0.585)
    a = solve_plane_shear(mean)
    y = np.linspace(0, 40, 101)
    P = float(a.fields(y)["p_c"][0])
    b = solve_plane_shear(mean.replace(mean_phi=None, normal_stress=P))
    assert np.max(np.abs(b.phi(y) - a.phi(y))) < 1e-10
    assert np.max(np.abs(b.velocity(y) - a.velocity(y))) < 1e-10
    assert abs(b.phi.integral / 40 - 0.585) < 1e-10
    assert np.allclose(b.fields(y)["p_c"], P, rtol=1e-12)
    # Constant phi under N: phi = Pi^-1(N).
    c = solve_plane_shear(mean.replace(mean_phi=None, normal_stress=P, constant_phi=True))
    assert abs(float(c.phi(y)[0]) - float(NottJackson1992().volume_fraction(P))) < 1e-12


@pytest.mark.parametrize("alpha", [1e-30, 1e-12, 1e3, 1e10])
def test_the_scale_of_pi_factors_out_without_gravity(alpha):
    """Without gravity alpha only scales the stresses (MODEL.md section 4): the same phi
    and u, p_c in proportion, for a Pi in any unit (the Newton system's pivot test does not
    depend on the unit of the pressure constant)."""
    base = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.56, mean_phi=0.585)
    scaled = base.replace(closure=NottJackson1992(alpha=alpha))
    y = np.linspace(0, 40, 81)
    ref, sol = solve_plane_shear(base), solve_plane_shear(scaled)
    np.testing.assert_allclose(sol.phi(y), ref.phi(y), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.velocity(y), ref.velocity(y), rtol=0, atol=1e-10)
    np.testing.assert_allclose(sol.p_c(y), ref.p_c(y) * alpha / 4e-7, rtol=1e-10)


def test_constant_phi_records_no_wall_values_it_does_not_use():
    """Without gravity constant phi sits at the mean: the metadata say the wall values are
    unused (None) rather than repeat a default nobody asked for; with gravity the uniform
    phi is the wall value and it is recorded."""
    flat = PlaneShear(gap=40, slip=1.0, friction_ratio=0.3, mean_phi=0.585, constant_phi=True)
    assert flat.inputs()["wall_phi"] is None and flat.inputs()["base_phi"] is None
    attrs = solve_plane_shear(flat).to_dataset().attrs
    assert attrs["wall_phi"] is None and attrs["mean_phi"] == 0.585
    heavy = PlaneShear(
        gap=23, slip=1.0, friction_ratio=0.3, wall_phi=0.6, gravity=True, normal_stress=23,
        constant_phi=True,
    )  # fmt: skip
    assert heavy.inputs()["wall_phi"] == 0.6


def test_constant_phi_in_the_largest_unit_of_stress():
    """lambda = (p_c + sigma/mu)/(ell^2 Pi) takes the ratio of stresses first: with Pi near
    the largest float, ell^2 Pi alone would overflow and make lambda vanish (a linear
    profile, silently)."""
    base = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, mean_phi=0.585, constant_phi=True)
    huge = base.replace(closure=NottJackson1992(alpha=1e302))
    y = np.linspace(0, 40, 41)
    np.testing.assert_allclose(
        solve_plane_shear(huge).velocity(y), solve_plane_shear(base).velocity(y), atol=1e-12
    )
