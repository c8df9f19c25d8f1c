"""The spectral collocation solver on problems with exact solutions, and its failures."""

import numpy as np
import pytest

from dilatancy import ConvergenceError
from dilatancy.solvers.chebyshev import chebyshev_coefficients, lobatto_points, solve, solve_at
from dilatancy.solvers.problem import BoundaryValueProblem


def quadratic_problem(a=0.0, b=1.0):
    """u'' = (3/2) u^2, u(0) = 4, u(1) = 1: exact u = 4/(1+y)^2 (a nonlinear classic)."""
    return BoundaryValueProblem(
        names=("u", "du"),
        domain=(a, b),
        rhs=lambda y, z: np.stack([z[1], 1.5 * z[0] ** 2]),
        rhs_jacobian=lambda y, z: np.stack(
            [np.stack([0 * y, 1 + 0 * y]), np.stack([3 * z[0], 0 * y])]
        ),
        conditions=lambda za, zb: np.array([za[0] - 4, zb[0] - 1]),
        conditions_jacobian=lambda za, zb: (
            np.array([[1.0, 0], [0, 0]]),
            np.array([[0.0, 0], [1, 0]]),
        ),
    )


def linear_guess(y):
    return np.stack([4 - 3 * y, -3 + 0 * y])


def test_nonlinear_exact_solution_to_roundoff():
    sol = solve(quadratic_problem(), linear_guess, tol=1e-12)
    y = np.linspace(0, 1, 101)
    np.testing.assert_allclose(sol(y)[0], 4 / (1 + y) ** 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.derivative(y)[0], -8 / (1 + y) ** 3, atol=1e-10)
    assert sol.newton_iterations >= 1 and sol.residual < 1e-10


def test_spectral_convergence_under_refinement():
    """Errors fall exponentially with the number of points (log-linear fit)."""
    y = np.linspace(0, 1, 101)
    points = np.array([6, 8, 10, 12, 14])
    errors = np.array(
        [
            np.max(np.abs(solve_at(quadratic_problem(), linear_guess, p)(y)[0] - 4 / (1 + y) ** 2))
            for p in points
        ]
    )
    assert np.all(np.diff(errors) < 0)
    slope = np.polyfit(points, np.log10(errors), 1)[0]
    assert slope < -0.4  # more than a decade per two points


def test_chebyshev_coefficients_of_a_polynomial():
    x = np.cos(np.pi * np.arange(9) / 8)
    c = chebyshev_coefficients(2 * x**3 - x)  # = T3/2 + T1/2
    np.testing.assert_allclose(c, [0, 0.5, 0, 0.5, 0, 0, 0, 0, 0], atol=1e-15)


def test_points_are_ascending():
    y = lobatto_points((2.0, 5.0), 8)
    assert y[0] == 2.0 and y[-1] == 5.0 and np.all(np.diff(y) > 0)


def test_singular_problem_reports_residual():
    """u'' = -u on [0, pi] with u(0) = 0, u(pi) = 1 has no solution."""
    problem = BoundaryValueProblem(
        names=("u", "du"),
        domain=(0.0, np.pi),
        rhs=lambda y, z: np.stack([z[1], -z[0]]),
        rhs_jacobian=lambda y, z: np.broadcast_to(
            np.array([[0.0, 1.0], [-1.0, 0.0]])[:, :, None], (2, 2, y.size)
        ),
        conditions=lambda za, zb: np.array([za[0], zb[0] - 1]),
        conditions_jacobian=lambda za, zb: (
            np.array([[1.0, 0], [0, 0]]),
            np.array([[0, 0], [1.0, 0]]),
        ),
        linear=True,
    )
    with pytest.raises(ConvergenceError, match="residual"):
        solve(problem, lambda y: np.zeros((2, y.size)), max_points=129)


def test_unresolved_problem_says_so():
    with pytest.raises(ConvergenceError, match=r"decayed only to .*residual"):
        solve(quadratic_problem(), linear_guess, tol=1e-14, initial_points=5, max_points=9)
