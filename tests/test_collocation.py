"""The spectral collocation engine and primitives on problems with exact solutions."""

import numpy as np
import pytest
from scipy.integrate import quad

from dilatancy import ConvergenceError
from dilatancy.solvers.collocation import solve, solve_at, solve_linear
from dilatancy.solvers.problem import (
    Condition,
    EndValue,
    Integral,
    Problem,
    linearisation_mismatch,
)
from dilatancy.solvers.spectral import chebyshev_coefficients, grid


def value(field, end, order=0, coefficient=1.0, rhs=0.0):
    """The condition ``coefficient * d^order w_field/dx^order (end) = rhs``."""
    return Condition(((coefficient, EndValue(field, end, order)),), rhs)


def quadratic_problem(linearisation=True, **extra):
    """u'' = (3/2) u^2, u(0) = 4, u(1) = 1: exact u = 4/(1+y)^2 (a nonlinear classic)."""

    def residual(y, v, c):
        return {"u": v("u", 2) - 1.5 * v("u") ** 2}

    def by_hand(y, v, c):
        partials = {("u", "u", 2): 1.0, ("u", "u", 0): -3 * v("u")}
        return residual(y, v, c), partials, {"u": np.zeros((y.size, 0))}

    return Problem(
        domain=(0.0, 1.0),
        fields=("u",),
        residual=residual,
        conditions=(value("u", "a", rhs=4.0), value("u", "b", rhs=1.0)),
        linearisation=by_hand if linearisation else None,
        **extra,
    )


def linear_guess(y):
    return 4 - 3 * y


def exact_quadratic(x, order):
    """Quantities of the exact solution 4/(1+x)^2 for the linearisation check."""
    return {0: 4 / (1 + x) ** 2, 1: -8 / (1 + x) ** 3, 2: 24 / (1 + x) ** 4}[order]


def test_nonlinear_exact_solution_to_roundoff():
    sol = solve(quadratic_problem(), linear_guess, tol=1e-12)
    y = np.linspace(0, 1, 101)
    np.testing.assert_allclose(sol(y), 4 / (1 + y) ** 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.derivative(y), -8 / (1 + y) ** 3, atol=1e-10)
    np.testing.assert_allclose(sol.running_integral(y), 4 - 4 / (1 + y), atol=1e-12)
    assert sol.integral == pytest.approx(2.0, abs=1e-12)
    # The residual of the collocated D2 is at roundoff ~ eps N^4 max|w| (~2e-8 for N = 72).
    assert sol.residual < 1e-7 and sol.newton_iterations >= 2


def test_complex_step_linearisation_gives_the_same_newton_iterates():
    """Without a hand-written linearisation the engine differentiates the residual by the
    complex step: the same solution in the same number of iterations."""
    by_hand = solve_at(quadratic_problem(), linear_guess, 17, tol=1e-12)
    automatic = solve_at(quadratic_problem(linearisation=False), linear_guess, 17, tol=1e-12)
    np.testing.assert_allclose(automatic.w, by_hand.w, rtol=0, atol=1e-14)
    assert automatic.newton_iterations == by_hand.newton_iterations


def test_a_wrong_partial_is_caught_by_the_linearisation_check():
    """A partial written 5x too small still converges (slowly) to the right answer; the
    check against the complex step flags it at once."""
    good = quadratic_problem()
    y = np.linspace(0.05, 0.95, 9)
    fields = {"u": exact_quadratic}
    assert linearisation_mismatch(good, y, fields) < 1e-12

    def wrong(y, v, c):
        R, partials, dc = good.linearisation(y, v, c)
        return R, {**partials, ("u", "u", 0): partials["u", "u", 0] / 5}, dc

    bad = Problem(**{**good.__dict__, "linearisation": wrong})
    assert linearisation_mismatch(bad, y, fields) > 0.5


def test_unknown_constant_and_integral_condition():
    """w'' = c with w(0) = w(1) = 0 and integral w = -1: exact c = 12, w = 6y(y - 1)."""
    problem = Problem(
        domain=(0.0, 1.0),
        fields=("w",),
        residual=lambda y, v, c: {"w": v("w", 2) - c[0]},
        conditions=(value("w", "a"), value("w", "b"), Condition(((1.0, Integral("w")),), -1.0)),
        constants=1,
        linear=True,
    )
    sol = solve(problem, np.zeros_like, constants=[0.0])
    assert sol.constants[0] == pytest.approx(12.0, rel=1e-12)
    y = np.linspace(0, 1, 11)
    np.testing.assert_allclose(sol(y), 6 * y * (y - 1), atol=1e-13)


def test_two_coupled_fields_with_a_weighted_integral():
    """a_yy = b, b_yy = -a on [1, 2] (so the fourth derivative of a is -a), with a
    weighted-integral condition: against the exact exponential basis fitted to the four
    conditions."""
    y0, y1 = 1.0, 2.0

    def residual(y, v, c):
        return {"a": v("a", 2) - v("b"), "b": v("b", 2) + v("a")}

    conditions = (
        value("a", "a", rhs=1.0),
        value("a", "b", order=1, rhs=0.0),
        value("b", "a", rhs=0.0),
        Condition(((1.0, Integral("a", lambda r: r)),), 0.5),  # integral a r dr = 1/2
    )
    problem = Problem((y0, y1), ("a", "b"), residual, conditions, linear=True)
    sol = solve(problem, {"a": np.zeros_like, "b": np.zeros_like}, tol=1e-12)
    lam = np.exp(1j * np.pi * (2 * np.arange(4) + 1) / 4)  # lambda^4 = -1

    def weighted(k):
        def part(f):
            return quad(lambda r: f(np.exp(lam[k] * r) * r), y0, y1, epsabs=1e-14)[0]

        return part(np.real) + 1j * part(np.imag)

    M = np.array(
        [
            np.exp(lam * y0),
            lam * np.exp(lam * y1),
            lam**2 * np.exp(lam * y0),
            [weighted(k) for k in range(4)],
        ]
    )
    C = np.linalg.solve(M, np.array([1.0, 0.0, 0.0, 0.5]))
    y = np.linspace(y0, y1, 21)
    np.testing.assert_allclose(sol["a"](y), (np.exp(np.outer(y, lam)) @ C).real, atol=1e-11)
    exact_b = (np.exp(np.outer(y, lam)) @ (C * lam**2)).real
    np.testing.assert_allclose(sol["b"](y), exact_b, atol=1e-11)
    assert sol["a"].weighted_integral(lambda r: r) == pytest.approx(0.5, abs=1e-12)


def test_a_problem_states_the_right_number_of_conditions():
    def eq(y, v, c):
        return {"w": v("w", 2)}

    with pytest.raises(ValueError, match="need 3 conditions"):
        Problem((0.0, 1.0), ("w",), eq, (value("w", "a"),), constants=1)
    with pytest.raises(ValueError, match="unknown field"):
        Problem((0.0, 1.0), ("w",), eq, (value("w", "a"), value("x", "b")))


def helmholtz(k2):
    """w'' = k2 w: linear, homogeneous."""
    return Problem(
        domain=(0.0, np.pi),
        fields=("w",),
        residual=lambda y, v, c: {"w": v("w", 2) - k2 * v("w")},
        conditions=(value("w", "a"), value("w", "b")),
        linear=True,
    )


def test_linear_problem_with_several_right_hand_sides():
    """w'' = w on [0, pi]: w = sinh(pi - y)/sinh(pi) and sinh(y)/sinh(pi)."""
    a, b = solve_linear(helmholtz(1.0), [(1.0, 0.0), (0.0, 1.0)], tol=1e-12)
    y = np.linspace(0, np.pi, 21)
    # to the tolerance asked for: the roundoff of the LU solve (second-derivative rows
    # ~N^4 = 1e6 beside O(1) condition rows) is 1e-15 to 2e-13, depending on the LAPACK
    np.testing.assert_allclose(a(y), np.sinh(np.pi - y) / np.sinh(np.pi), rtol=0, atol=1e-12)
    np.testing.assert_allclose(b(y), np.sinh(y) / np.sinh(np.pi), rtol=0, atol=1e-12)
    assert a.points == b.points and a.residual < 1e-10


def test_singular_problem_reports_residual():
    """w'' = -w on [0, pi] with w(0) = 0, w(pi) = 1 has no solution."""
    with pytest.raises(ConvergenceError, match=r"singular Newton system.*residual"):
        solve_linear(helmholtz(-1.0), [(0.0, 1.0)], max_points=129)


def test_newton_systems_are_judged_in_any_unit_of_the_unknowns():
    """Scaling an unknown (a pressure in another unit: a column of J) changes neither the
    solution nor the verdict; a rank-deficient or non-finite system is refused, each with
    its own message."""
    from dilatancy.solvers.collocation import _solve_linear

    rng = np.random.default_rng(3)
    J = np.asfortranarray(rng.normal(size=(6, 6)) + 6 * np.eye(6))
    rhs = rng.normal(size=6)
    x = _solve_linear(J, rhs, 0.0)
    for scale in (1e-20, 1e20):
        scaled = J.copy(order="F")
        scaled[:, 2] *= scale
        y = _solve_linear(scaled, rhs, 0.0)
        np.testing.assert_allclose(y * np.where(np.arange(6) == 2, scale, 1.0), x, rtol=1e-12)
    deficient = J.copy(order="F")
    deficient[:, 4] = deficient[:, 1]
    with pytest.raises(ConvergenceError, match="singular Newton system"):
        _solve_linear(deficient, rhs, 0.0)
    for bad in (np.inf, np.nan):
        broken = J.copy(order="F")
        broken[5, 0] = bad
        with pytest.raises(ConvergenceError, match="non-finite entries"):
            _solve_linear(broken, rhs, 0.0)


def test_unresolved_problem_says_so():
    with pytest.raises(ConvergenceError, match=r"decayed only to .*residual"):
        solve(quadratic_problem(), linear_guess, tol=1e-14, initial_points=5, max_points=9)


def test_newton_failure_says_so():
    """A guess outside the admissible set cannot be evaluated."""
    fenced = quadratic_problem(admissible=lambda fields: bool(np.all(fields["u"] < 2)))
    with pytest.raises(ConvergenceError, match="residual"):
        solve(fenced, lambda y: 1.5 + 0 * y)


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
