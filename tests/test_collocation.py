"""The spectral collocation solver and primitives on problems with exact solutions."""

import numpy as np
import pytest

from dilatancy import ConvergenceError
from dilatancy.solvers.collocation import solve, solve_at, solve_linear
from dilatancy.solvers.problem import SecondOrderProblem
from dilatancy.solvers.spectral import chebyshev_coefficients, grid


def quadratic_problem():
    """u'' = (3/2) u^2, u(0) = 4, u(1) = 1: exact u = 4/(1+y)^2 (a nonlinear classic)."""

    def jac(y, f, p):
        return f.d2w - 1.5 * f.w**2, {"d2w": np.ones_like(y), "w": -3 * f.w}, np.zeros((y.size, 0))

    partials = {"w_a": np.array([1.0, 0]), "w_b": np.array([0.0, 1])}
    return SecondOrderProblem(
        domain=(0.0, 1.0),
        equation=lambda y, f, p: f.d2w - 1.5 * f.w**2,
        equation_jacobian=jac,
        conditions=lambda e, p: np.array([e["w_a"] - 4, e["w_b"] - 1]),
        conditions_jacobian=lambda e, p: (partials, np.zeros((2, 0))),
    )


def linear_guess(y):
    return 4 - 3 * y


def test_spectral_operators_on_exp():
    g = grid((1.0, 3.0), 17)
    f = np.exp(g.y)
    assert np.max(np.abs(g.D @ f - f)) < 1e-12
    assert np.max(np.abs(g.D2 @ f - f)) < 1e-10
    assert np.max(np.abs(g.cumulative @ f - (f - np.e))) < 1e-13
    assert g.quadrature @ f == pytest.approx(np.exp(3) - np.e, rel=1e-14)
    t = np.array([1.5, 2.2])
    np.testing.assert_allclose(g.interpolation_matrix(t) @ f, np.exp(t), rtol=1e-14)
    assert g.y[0] == 1.0 and g.y[-1] == 3.0 and np.all(np.diff(g.y) > 0)


def test_chebyshev_coefficients_of_a_polynomial():
    x = np.cos(np.pi * np.arange(9) / 8)
    c = chebyshev_coefficients(2 * x**3 - x)  # = T3/2 + T1/2
    np.testing.assert_allclose(c, [0, 0.5, 0, 0.5, 0, 0, 0, 0, 0], atol=1e-15)


def test_nonlinear_exact_solution_to_roundoff():
    sol = solve(quadratic_problem(), linear_guess, tol=1e-12)
    y = np.linspace(0, 1, 101)
    np.testing.assert_allclose(sol(y), 4 / (1 + y) ** 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.derivative(y), -8 / (1 + y) ** 3, atol=1e-10)
    np.testing.assert_allclose(sol.running_integral(y), 4 - 4 / (1 + y), atol=1e-12)
    assert sol.integral == pytest.approx(2.0, abs=1e-12)
    # The residual of the collocated D2 is at roundoff ~ eps N^4 max|w| (~2e-8 for N = 72).
    assert sol.residual < 1e-7 and sol.newton_iterations >= 2


def test_spectral_convergence_under_refinement():
    """Errors fall exponentially with the number of points (log-linear fit)."""
    y = np.linspace(0, 1, 101)
    points = np.array([6, 8, 10, 12, 14])
    errors = np.array(
        [
            np.max(np.abs(solve_at(quadratic_problem(), linear_guess, p)(y) - 4 / (1 + y) ** 2))
            for p in points
        ]
    )
    assert np.all(np.diff(errors) < 0), errors
    assert np.polyfit(points, np.log10(errors), 1)[0] < -0.4  # > a decade per 2 points


def test_unknown_constant_and_integral_condition():
    """w'' = c with w(0) = w(1) = 0 and integral w = -1: exact c = 12, w = 6y(y - 1)."""
    partials = {
        "w_a": np.array([1.0, 0, 0]),
        "w_b": np.array([0, 1.0, 0]),
        "integral": np.array([0, 0, 1.0]),
    }
    problem = SecondOrderProblem(
        domain=(0.0, 1.0),
        equation=lambda y, f, p: f.d2w - p[0],
        equation_jacobian=lambda y, f, p: (
            f.d2w - p[0],
            {"d2w": np.ones_like(y)},
            -np.ones((y.size, 1)),
        ),
        conditions=lambda e, p: np.array([e["w_a"], e["w_b"], e["integral"] + 1]),
        conditions_jacobian=lambda e, p: (partials, np.zeros((3, 1))),
        parameters=1,
        linear=True,
    )
    sol = solve(problem, np.zeros_like, parameters=[0.0])
    assert sol.p[0] == pytest.approx(12.0, rel=1e-12)
    y = np.linspace(0, 1, 11)
    np.testing.assert_allclose(sol(y), 6 * y * (y - 1), atol=1e-13)


def helmholtz(k2):
    """w'' = k2 w: linear, homogeneous."""
    partials = {"w_a": np.array([1.0, 0]), "w_b": np.array([0, 1.0])}
    return SecondOrderProblem(
        domain=(0.0, np.pi),
        equation=lambda y, f, p: f.d2w - k2 * f.w,
        equation_jacobian=lambda y, f, p: (
            f.d2w - k2 * f.w,
            {"d2w": np.ones_like(y), "w": -k2 * np.ones_like(y)},
            np.zeros((y.size, 0)),
        ),
        conditions=lambda e, p: np.array([e["w_a"], e["w_b"]]),
        conditions_jacobian=lambda e, p: (partials, np.zeros((2, 0))),
        linear=True,
    )


def test_linear_problem_with_several_right_hand_sides():
    """w'' = w on [0, pi]: w = sinh(pi - y)/sinh(pi) and sinh(y)/sinh(pi)."""
    a, b = solve_linear(helmholtz(1.0), [(1.0, 0.0), (0.0, 1.0)], tol=1e-12)
    y = np.linspace(0, np.pi, 21)
    np.testing.assert_allclose(a(y), np.sinh(np.pi - y) / np.sinh(np.pi), atol=1e-13)
    np.testing.assert_allclose(b(y), np.sinh(y) / np.sinh(np.pi), atol=1e-13)
    assert a.points == b.points and a.residual < 1e-10


def test_singular_problem_reports_residual():
    """w'' = -w on [0, pi] with w(0) = 0, w(pi) = 1 has no solution."""
    with pytest.raises(ConvergenceError, match=r"singular Newton system.*residual"):
        solve_linear(helmholtz(-1.0), [(0.0, 1.0)], max_points=129)


def test_unresolved_problem_says_so():
    with pytest.raises(ConvergenceError, match=r"decayed only to .*residual"):
        solve(quadratic_problem(), linear_guess, tol=1e-14, initial_points=5, max_points=9)


def test_newton_failure_says_so():
    """A guess outside the admissible set cannot be evaluated."""
    problem = quadratic_problem()
    fenced = SecondOrderProblem(**{**problem.__dict__, "admissible": lambda w: bool(np.all(w < 2))})
    with pytest.raises(ConvergenceError, match="residual"):
        solve(fenced, lambda y: 1.5 + 0 * y)
