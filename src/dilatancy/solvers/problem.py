"""The declaration of a boundary-value problem, independent of any numerics.

A problem has ``F`` named fields ``w_f(x)`` on ``[a, b]`` and ``k`` unknown constants
``c`` (a uniform pressure, say).  Each field has its own second-order equation,

    R_f(x, {w_g, w_g', w_g'', W_g}, c) = 0,        W_g(x) = integral_a^x w_g dx,

which may involve every field, its first two derivatives and its running integral (so a
balance such as ``dp_c/dy = phi`` can be eliminated), evaluated point by point.  The
``2 F + k`` conditions are *linear functionals* of the fields plus the constants: values
and first derivatives at the ends, and integrals with a weight (the annular mean
``integral phi r dr``), each a :class:`Condition`.  A solver
(:mod:`dilatancy.solvers.collocation`) turns the declaration into numbers.

The linearisation of the equations (Newton's method needs it) either comes with the
problem, written by hand for speed, or is computed by the solver from the residual itself
by the complex step (:func:`complex_step_linearisation`), which is exact to roundoff
because each residual depends on the fields at its own point only.  A hand-written one is
checked against the complex step by :func:`linearisation_mismatch` in the tests of every
flow.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dilatancy.solvers.complex_step import COMPLEX_STEP

__all__ = [
    "Condition",
    "EndValue",
    "Integral",
    "LocalValues",
    "Problem",
    "Quantity",
    "complex_step_linearisation",
    "linearisation_mismatch",
]

Array = NDArray[np.float64]

#: What an equation may use of a field at a point: the value (0), its first or second
#: derivative (1, 2), or its running integral from ``a`` ("integral").
Order = int | Literal["integral"]
#: A local quantity: ``(field, order)``.
Quantity = tuple[str, Order]
#: Partial derivatives of the equations: ``{(equation field, field, order): coefficient}``,
#: each coefficient an array of shape (m,) over the collocation points, or a float for a
#: coefficient that is the same at every point (a shorthand; the engine keeps an operator
#: block while its float coefficients repeat, compared by value).
Partials = Mapping[tuple[str, str, Order], Array | float]


class LocalValues:
    """The fields at the collocation points and what an equation may use of them.

    ``values(field)`` is ``w_f`` (shape (m,)), ``values(field, 1)`` and
    ``values(field, 2)`` its derivatives, ``values(field, "integral")`` its running
    integral; each is computed on first use.  ``compute(field, order)`` does the work.
    """

    __slots__ = ("_compute", "_values")

    def __init__(self, compute: Callable[[str, Order], Array]) -> None:
        self._compute = compute
        self._values: dict[Quantity, Array] = {}

    def __call__(self, name: str, order: Order = 0) -> Array:
        key = (name, order)
        value = self._values.get(key)
        if value is None:
            value = self._values[key] = self._compute(name, order)
        return value

    @property
    def used(self) -> tuple[Quantity, ...]:
        """The quantities requested so far."""
        return tuple(self._values)


class EndValue(NamedTuple):
    """``d^order w_field / dx^order`` at the end ``"a"`` or ``"b"`` (order 0 or 1)."""

    field: str
    end: Literal["a", "b"]
    order: int = 0


class Integral(NamedTuple):
    """``integral_a^b weight(x) w_field(x) dx`` (``weight`` None: 1)."""

    field: str
    weight: Callable[[Array], Array] | None = None


class Condition(NamedTuple):
    """A linear condition ``sum_i t_i F_i(w) + sum_j k_j c_j = value``.

    Attributes
    ----------
    terms : tuple of (float, EndValue or Integral)
        Coefficients and functionals of the fields.
    value : float
        The right-hand side.
    constants : tuple of (float, int)
        Coefficients of the unknown constants, by index.
    """

    terms: tuple[tuple[float, EndValue | Integral], ...]
    value: float = 0.0
    constants: tuple[tuple[float, int], ...] = ()


Residual = Callable[[Array, LocalValues, Array], Mapping[str, Array]]
Linearisation = Callable[
    [Array, LocalValues, Array], tuple[Mapping[str, Array], Partials, Mapping[str, Array]]
]


@dataclass(frozen=True)
class Problem:
    """A system of second-order (integro-)differential equations with linear conditions.

    Parameters
    ----------
    domain : (float, float)
        The interval ``(a, b)``, ``a < b``.
    fields : tuple of str
        Names of the unknown fields; each has one equation (the residual of the same name).
    residual : callable
        ``residual(x, values, c) -> {field: R_f}``: ``x`` shape (m,) the collocation
        points, ``values`` a :class:`LocalValues`, ``c`` shape (k,); each ``R_f`` shape
        (m,).  It must be pointwise (each ``R_f[i]`` depends on the quantities at point
        ``i`` only) and written with operations that accept complex numbers.
    conditions : tuple of Condition
        ``2 F + k`` linear conditions.
    constants : int
        Number ``k`` of unknown constants.
    linearisation : callable, optional
        ``linearisation(x, values, c) -> (R, partials, dR_dc)``: the residual, its
        partials ``{(equation, field, order): array (m,)}`` (missing ones are zero) and
        ``{equation: array (m, k)}``; a float partial stands for the same value at every
        point.  Default: the complex step of ``residual``.
    admissible : callable, optional
        ``admissible({field: values}) -> bool``: whether an iterate may be evaluated
        (volume fractions inside the closure's domain); steps leaving it are shortened.
    linear : bool
        True when the residual is affine in the fields and constants (one step is exact).
    """

    domain: tuple[float, float]
    fields: tuple[str, ...]
    residual: Residual
    conditions: tuple[Condition, ...]
    constants: int = 0
    linearisation: Linearisation | None = None
    admissible: Callable[[Mapping[str, Array]], bool] | None = None
    linear: bool = False

    def __post_init__(self) -> None:
        expected = 2 * len(self.fields) + self.constants
        if len(self.conditions) != expected:
            raise ValueError(
                f"{len(self.fields)} fields and {self.constants} constants need {expected} "
                f"conditions, got {len(self.conditions)}"
            )
        for condition in self.conditions:
            for _, functional in condition.terms:
                if functional.field not in self.fields:
                    raise ValueError(f"condition on unknown field {functional.field!r}")


def complex_step_linearisation(
    problem: Problem, x: Array, values: LocalValues, c: Array
) -> tuple[dict[str, Array], dict[tuple[str, str, Order], Array], dict[str, Array]]:
    """The linearisation of ``problem.residual`` at ``(values, c)`` by the complex step.

    Because the residual is pointwise, perturbing one quantity by ``i h`` at *all* points
    at once gives its partial at every point from one evaluation:
    ``dR_f/dq = Im R_f(q + i h) / h``.  The residual is evaluated once for the quantities
    it uses, then once per quantity and once per constant.
    """
    R = {name: np.asarray(r, dtype=float) for name, r in problem.residual(x, values, c).items()}
    used = values.used
    h = COMPLEX_STEP
    partials: dict[tuple[str, str, Order], Array] = {}
    for quantity in used:

        def perturbed(name: str, order: Order = 0, q: Quantity = quantity) -> Array:
            base = values(name, order)
            return base + 1j * h if (name, order) == q else base

        shifted = LocalValues(perturbed)
        for equation, r in problem.residual(x, shifted, c).items():
            partials[(equation, *quantity)] = np.imag(r) / h
    dR_dc = {name: np.zeros((x.size, problem.constants)) for name in R}
    for j in range(problem.constants):
        cj = c.astype(complex)
        cj[j] += 1j * h
        for equation, r in problem.residual(x, values, cj).items():
            dR_dc[equation][:, j] = np.imag(r) / h
    return R, partials, dR_dc


def linearisation_mismatch(problem: Problem, x: Array, fields: Mapping[str, Callable]) -> float:
    """Largest difference between ``problem.linearisation`` and the complex step.

    ``fields`` maps each field name to a function ``f(x, order)`` giving the value of
    the field's quantity of that order at ``x`` (shape (m,)).  The difference is relative
    to the largest partial of each (equation, quantity) pair, so a partial written a
    factor too small or with a wrong sign shows as a mismatch of order one.
    """
    if problem.linearisation is None:
        return 0.0

    def compute(name: str, order: Order) -> Array:
        return np.asarray(fields[name](x, order), dtype=float)

    rng = np.random.default_rng(0)
    c = 1.0 + 0.1 * rng.random(problem.constants)
    R, given, given_dc = problem.linearisation(x, LocalValues(compute), c)
    values = LocalValues(compute)
    R_ref, reference, reference_dc = complex_step_linearisation(problem, x, values, c)
    worst = max(float(np.max(np.abs(R[name] - R_ref[name]))) for name in R_ref)
    for key in set(given) | set(reference):
        a = np.broadcast_to(np.asarray(given.get(key, 0.0), dtype=float), x.shape)
        b = np.broadcast_to(np.asarray(reference.get(key, 0.0), dtype=float), x.shape)
        scale = max(float(np.max(np.abs(b))), float(np.max(np.abs(a))), 1e-300)
        worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    for name, b in reference_dc.items():
        a = np.asarray(given_dc.get(name, np.zeros_like(b)), dtype=float).reshape(b.shape)
        scale = max(float(np.max(np.abs(b))) if b.size else 0.0, 1e-300)
        if b.size:
            worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    return worst
