"""The declaration of a two-point boundary-value problem, independent of any numerics.

A flow states its unknowns as a first-order system ``z' = f(y, z)`` on ``[a, b]`` with
``n`` conditions ``g(z(a), z(b)) = 0`` (unknown constants, such as a uniform pressure,
are states with zero derivative).  A solver in :mod:`dilatancy.solvers` turns that into
numbers.  This is the same form :func:`scipy.integrate.solve_bvp` takes, plus analytic
Jacobians, which make Newton's method exact and cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoundaryValueProblem"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class BoundaryValueProblem:
    """A first-order two-point boundary-value problem ``z' = f(y, z)``, ``g(z(a), z(b)) = 0``.

    Parameters
    ----------
    names : tuple of str, length n
        Names of the state components, in order (e.g. ``("phi", "dphi", "p_c")``).
    domain : (float, float)
        The interval ``(a, b)``, ``a < b``.
    rhs : callable
        ``rhs(y, z) -> f`` with ``y`` shape (m,), ``z`` shape (n, m), ``f`` shape (n, m).
    rhs_jacobian : callable
        ``rhs_jacobian(y, z) -> df/dz`` of shape (n, n, m).
    conditions : callable
        ``conditions(za, zb) -> g`` with ``za, zb`` shape (n,), ``g`` shape (n,).
    conditions_jacobian : callable
        ``conditions_jacobian(za, zb) -> (dg/dza, dg/dzb)``, each shape (n, n).
    admissible : callable, optional
        ``admissible(z) -> bool`` for ``z`` shape (n, m): whether a Newton iterate may be
        evaluated (e.g. volume fractions inside the closure's domain).  Steps leaving
        the admissible set are shortened.
    linear : bool
        True when ``f`` is linear in ``z`` and ``g`` affine: one Newton step is exact.
    """

    names: tuple[str, ...]
    domain: tuple[float, float]
    rhs: Callable[[Array, Array], Array]
    rhs_jacobian: Callable[[Array, Array], Array]
    conditions: Callable[[Array, Array], Array]
    conditions_jacobian: Callable[[Array, Array], tuple[Array, Array]]
    admissible: Callable[[Array], bool] | None = None
    linear: bool = False

    @property
    def size(self) -> int:
        """Number of state components ``n``."""
        return len(self.names)
