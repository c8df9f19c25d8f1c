"""The declaration of a boundary-value problem, independent of any numerics.

A flow states its unknown as a scalar field ``w(y)`` on ``[a, b]`` plus ``k`` unknown
constants ``p`` (a uniform pressure, say), governed by one second-order equation

    R(y, w, w', w'', W, p) = 0,        W(y) = integral_a^y w dy,

(the running integral lets a balance such as ``dp_c/dy = phi`` be eliminated), and
``2 + k`` conditions on the end values ``w(a), w(b), w'(a), w'(b)``, the integral
``integral_a^b w dy`` and ``p``.  A solver (:mod:`dilatancy.solvers.collocation`) turns
that into numbers.  Jacobians are analytic, which makes Newton's method exact and cheap.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["END_VALUES", "FieldValues", "SecondOrderProblem"]

Array = NDArray[np.float64]

#: Names of the end values a condition may depend on.
END_VALUES = ("w_a", "w_b", "dw_a", "dw_b", "integral")


class FieldValues:
    """The field at the collocation points (``w``, shape (m,)) and what the equation may use
    of it there: ``dw``, ``d2w`` and ``running_integral``, each computed on first use."""

    __slots__ = ("_compute", "_values", "w")

    def __init__(self, w: Array, compute: Callable[[str], Array]) -> None:
        self.w = w
        self._compute = compute
        self._values: dict[str, Array] = {}

    def _get(self, name: str) -> Array:
        value = self._values.get(name)
        if value is None:
            value = self._values[name] = self._compute(name)
        return value

    @property
    def dw(self) -> Array:
        """``dw/dy``."""
        return self._get("dw")

    @property
    def d2w(self) -> Array:
        """``d^2w/dy^2``."""
        return self._get("d2w")

    @property
    def running_integral(self) -> Array:
        """``integral_a^y w dy``."""
        return self._get("running_integral")


@dataclass(frozen=True)
class SecondOrderProblem:
    """A scalar second-order (integro-)differential boundary-value problem.

    Parameters
    ----------
    domain : (float, float)
        The interval ``(a, b)``, ``a < b``.
    equation : callable
        ``equation(y, f, p) -> R`` with ``y`` shape (m,), ``f`` a :class:`FieldValues`
        of arrays shape (m,), ``p`` shape (k,); returns shape (m,).
    equation_jacobian : callable
        ``equation_jacobian(y, f, p) -> (R, partials, dR_dp)``: the equation together
        with its linearisation (Newton needs both at every iterate); ``partials`` maps
        ``"w"``, ``"dw"``, ``"d2w"``, ``"running_integral"`` to arrays shape (m,) or to
        floats (a uniform coefficient; missing keys are zero), ``dR_dp`` has shape (m, k).
    conditions : callable
        ``conditions(ends, p) -> g`` of shape (2 + k,), ``ends`` mapping the names of
        :data:`END_VALUES` to floats.
    conditions_jacobian : callable
        ``conditions_jacobian(ends, p) -> (partials, dg_dp)``: ``partials`` maps names of
        :data:`END_VALUES` to arrays shape (2 + k,), ``dg_dp`` has shape (2 + k, k).
    parameters : int
        Number ``k`` of unknown constants.
    admissible : callable, optional
        ``admissible(w) -> bool``: whether a Newton iterate may be evaluated (e.g. volume
        fractions inside the closure's domain); steps leaving the set are shortened.
    linear : bool
        True when ``R`` is linear in ``(w, p)`` and ``g`` affine: one Newton step is exact.
    """

    domain: tuple[float, float]
    equation: Callable[[Array, FieldValues, Array], Array]
    equation_jacobian: Callable[
        [Array, FieldValues, Array], tuple[Array, Mapping[str, Array], Array]
    ]
    conditions: Callable[[Mapping[str, float], Array], Array]
    conditions_jacobian: Callable[[Mapping[str, float], Array], tuple[Mapping[str, Array], Array]]
    parameters: int = 0
    admissible: Callable[[Array], bool] | None = None
    linear: bool = False
