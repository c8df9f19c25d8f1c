"""Steady annular shear oracles (MODEL.md section 6): the constant-phi Bessel closed form and
the solve_bvp formulation, checked against their equations, each other and the torque
balance."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad, simpson

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.reference.annular_bvp import solve_annular_with_solve_bvp
from dilatancy.reference.closed_forms import annular_constant_phi
from dilatancy.rheology.closures import NottJackson1992

# (R_i, R_o, K, K_o, mu_w/mu, ell): nu^2 = 4 - ratio (R_i/ell)^2 > 0 in each.
CLOSED_FORM_CASES = [
    (10.0, 50.0, 0.5, 0.5, 0.8, 10.0),
    (10.0, 50.0, 0.5, 0.5, 1.0, 10.0),
    (20.0, 60.0, 1.65, 0.0, 0.33, 10.0),
    (1.0, 30.0, 0.0, 2.0, 0.9, 5.0),
    (100.0, 400.0, 0.95, 0.3, 0.0, 10.0),
]


def annulus(**overrides):
    """An annular case as the plain attribute bag the solve_bvp reference accepts."""
    values = dict(
        inner_radius=10.0,
        outer_radius=50.0,
        slip=0.5,
        outer_slip=0.5,
        friction_ratio=0.8,
        wall_phi=0.55,
        outer_phi=0.55,
        mean_phi=0.6,
        ell=10.0,
        constant_phi=True,
        closure=NottJackson1992(),
    )
    values.update(overrides)
    return SimpleNamespace(**values)


def derivative(f, r, h):
    """Fourth-order central difference of ``f`` (vectorised in ``r``) at ``r``."""
    return (-f(r + 2 * h) + 8 * f(r + h) - 8 * f(r - h) + f(r - 2 * h)) / (12 * h)


@pytest.mark.parametrize("member", ["inner", "outer"])
@pytest.mark.parametrize("R_i, R_o, K, K_o, ratio, ell", CLOSED_FORM_CASES)
def test_closed_form_solves_its_problem(R_i, R_o, K, K_o, ratio, ell, member):
    """s'' + s'/r - 4 s/r^2 = lambda s, u' = s + u/r, both slips and the member's condition."""

    def field(name):
        return lambda r: annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, r, member)[name]

    length = min(ell, R_i)  # the shortest scale of s: ell, or r ~ R_i through 1/r^2
    h = 1e-3 * length  # truncation ~ (h/length)^4 ~ 1e-12, roundoff ~ 1e-16 length/h
    r = np.linspace(R_i + 2 * h, R_o - 2 * h, 301)
    out = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, r, member)
    u, s, ds = out["u"], out["s"], out["ds"]
    scale = np.max(np.abs(s))
    d2s = derivative(field("ds"), r, h)
    lam = (1 - ratio * R_i**2 / r**2) / ell**2
    residual = d2s + ds / r - 4 * s / r**2 - lam * s
    assert np.max(np.abs(residual)) < 1e-9 * scale / length**2
    assert np.max(np.abs(derivative(field("s"), r, h) - ds)) < 1e-9 * scale / length
    assert np.max(np.abs(derivative(field("u"), r, h) - (s + u / r))) < 1e-9 * scale
    assert np.all(s < 0)

    walls = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, np.array([R_i, R_o]), member)
    (u_i, u_o), (s_i, s_o) = walls["u"], walls["s"]
    assert abs(u_i - 1 - K * s_i) < 1e-14
    assert abs(u_o + K_o * s_o) < 1e-14
    if member == "inner":
        assert s_o == pytest.approx(0, abs=1e-15) and u_o == pytest.approx(0, abs=1e-15)
    else:
        assert s_i == pytest.approx(0, abs=1e-15) and u_i == pytest.approx(1, abs=1e-14)


@pytest.mark.parametrize("member", ["inner", "outer"])
def test_closed_form_quadrature_matches_quad(member):
    """u/r - u(R_i)/R_i = integral s/r: the Gauss-Legendre sums against scipy's quad."""
    R_i, R_o, K, K_o, ratio, ell = CLOSED_FORM_CASES[0]

    def s_over_r(x):
        return annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, x, member)["s"] / x

    r = np.linspace(R_i, R_o, 9)
    u = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, r, member)["u"]
    w = [u[0] / R_i + quad(s_over_r, R_i, x, epsabs=1e-14, epsrel=1e-13)[0] for x in r]
    assert np.max(np.abs(np.array(w) * r - u)) < 1e-12


def test_closed_form_evaluates_any_shape_and_order():
    R_i, R_o, K, K_o, ratio, ell = CLOSED_FORM_CASES[0]
    r = np.linspace(R_o, R_i, 12).reshape(3, 4)  # unsorted, 2-D
    out = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, r)
    flat = annular_constant_phi(R_i, R_o, K, K_o, ratio, ell, np.sort(r.ravel()))
    assert out["u"].shape == (3, 4)
    np.testing.assert_allclose(np.sort(out["u"].ravel()), np.sort(flat["u"]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("ratio", [0.8, 1.0])
def test_solve_bvp_constant_phi_matches_closed_form(ratio):
    case = annulus(friction_ratio=ratio)
    sol = solve_annular_with_solve_bvp(case)
    assert sol.names == ("u", "s", "ds")
    r = np.linspace(case.inner_radius, case.outer_radius, 201)
    u, s, _ds = sol.sol(r)
    exact = annular_constant_phi(10.0, 50.0, 0.5, 0.5, ratio, 10.0, r)
    assert np.max(np.abs(u - exact["u"])) < 1e-8  # observed 1.6e-9 (1e-12 at tol 1e-10)
    assert np.max(np.abs(s - exact["s"])) < 1e-8


VARIABLE_CASES = {
    "narrow_core": dict(inner_radius=20.0, outer_radius=60.0),
    "wide_core": dict(inner_radius=100.0, outer_radius=140.0),
}


@pytest.fixture(scope="module", params=sorted(VARIABLE_CASES))
def variable(request):
    """A variable-phi case and its solve_bvp solutions at two tolerances."""
    case = annulus(constant_phi=False, **VARIABLE_CASES[request.param])
    return case, {tol: solve_annular_with_solve_bvp(case, tol=tol) for tol in (1e-6, 1e-9)}


def test_variable_phi_self_convergence(variable):
    case, sols = variable
    r = np.linspace(case.inner_radius, case.outer_radius, 201)
    coarse, fine = sols[1e-6].sol(r), sols[1e-9].sol(r)
    names = sols[1e-9].names
    for name in ("phi", "u", "s"):
        k = names.index(name)
        assert np.max(np.abs(coarse[k] - fine[k])) < 1e-6, name  # observed ~2e-8
    k = names.index("P")
    assert abs(coarse[k, 0] - fine[k, 0]) < 1e-5 * fine[k, 0]


def test_variable_phi_constraints(variable):
    case, sols = variable
    sol = sols[1e-9]
    names = sol.names
    R_i, R_o = case.inner_radius, case.outer_radius
    r = np.linspace(R_i, R_o, 20001)
    z = sol.sol(r)
    phi, u, s = z[names.index("phi")], z[names.index("u")], z[names.index("s")]
    mean = simpson(phi * r, x=r) * 2 / (R_o**2 - R_i**2)
    assert abs(mean - case.mean_phi) < 1e-9
    assert phi[0] == pytest.approx(case.wall_phi, abs=1e-12)
    assert phi[-1] == pytest.approx(case.outer_phi, abs=1e-12)
    assert u[0] - 1 - case.slip * s[0] == pytest.approx(0, abs=1e-10)
    assert s[-1] == pytest.approx(0, abs=1e-12) and u[-1] == pytest.approx(0, abs=1e-12)
    assert np.all(s[:-1] < 0)
    assert np.all(np.diff(phi[: r.size // 4]) > 0)  # phi rises away from the inner wall


def test_variable_phi_torque_balance(variable):
    """sigma_rtheta/mu from (2.9a) with the solved fields equals -T/(mu r^2) everywhere."""
    case, sols = variable
    sol = sols[1e-9]
    names = sol.names
    R_i, R_o, ell = case.inner_radius, case.outer_radius, case.ell
    r = np.linspace(R_i, R_o, 1003)[1:-1]  # mostly off the collocation nodes
    z = sol.sol(r)
    phi, P, s, ds = (z[names.index(k)] for k in ("phi", "P", "s", "ds"))
    d2s = sol.sol(r, 1)[names.index("ds")]  # the spline's derivative, not the ODE's
    keep = np.abs(s) > 1e-4 * np.max(np.abs(s))
    laplacian = d2s + ds / r - 4 * s / r**2
    stress = (P * s - ell**2 * case.closure.pressure(phi) * laplacian) / np.abs(s)
    torque = case.friction_ratio * P * R_i**2  # T / mu
    relative = np.abs(stress * r**2 / torque + 1)[keep]
    assert relative.size > r.size // 2
    assert np.max(relative) < 1e-5


@pytest.mark.parametrize(
    "R_i, ratio, ell", [(20.0, 1.0, 10.0), (100.0, 0.8, 10.0), (30.0, 0.5, 10.0)]
)
def test_closed_form_refuses_imaginary_order(R_i, ratio, ell):
    with pytest.raises(ValueError, match="nu"):
        annular_constant_phi(R_i, 2 * R_i, 0.5, 0.5, ratio, ell, np.array([R_i]))


def test_closed_form_refuses_bad_input():
    with pytest.raises(ValueError, match="r must lie"):
        annular_constant_phi(10.0, 50.0, 0.5, 0.5, 0.8, 10.0, np.array([9.0]))
    with pytest.raises(ValueError, match="member"):
        annular_constant_phi(10.0, 50.0, 0.5, 0.5, 0.8, 10.0, np.array([10.0]), "middle")


def test_solve_bvp_refuses_phi_outside_the_closure():
    with pytest.raises(ParameterError, match="wall_phi"):
        solve_annular_with_solve_bvp(annulus(constant_phi=False, wall_phi=0.7))


def test_solve_bvp_failure_is_a_convergence_error():
    """A mean of 0.629 with walls at 0.501 would need wall layers far thinner than ell; the
    iterates leave (phi_min, phi_max), reported as ConvergenceError, not as a result."""
    case = annulus(
        constant_phi=False,
        inner_radius=20.0,
        outer_radius=60.0,
        mean_phi=0.629,
        wall_phi=0.501,
        outer_phi=0.501,
    )
    with pytest.raises(ConvergenceError):
        solve_annular_with_solve_bvp(case)
