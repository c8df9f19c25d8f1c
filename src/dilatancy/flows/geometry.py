"""Coordinates of fully developed shear flows: what the operators of the model become.

A fully developed shear flow has one coordinate ``x`` (``y`` across a plane layer, ``r``
from the axis of an annulus), a velocity ``u(x)`` along the walls and a shear-rate
component ``s = 2 D'_(x, along)``.  The model needs two Laplacians in that coordinate:

* of a scalar (``phi``, in (2.9b)): ``lap f = f'' + a_1 f'``,
* of the deviatoric rate tensor ``D'`` (in (2.9a)), which for such a flow keeps only its
  shear component: twice it is ``lap_s = s'' + a_1 s' + a_0 s``,

and the weight of an average over the cross-section (``1`` or ``r``).  Plane shear:
``s = u'``, ``a_1 = a_0 = 0``.  Annular shear (MODEL.md section 6): ``s = r d(u/r)/dr =
u' - u/r``, ``a_1 = 1/r`` and ``a_0 = -4/r^2`` (the turning basis; a scalar Laplacian of
``s`` would miss it), mean weight ``r``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dilatancy.solvers.problem import LocalValues

__all__ = ["CYLINDRICAL", "PLANAR", "Geometry"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Geometry:
    """The operators of one coordinate system.

    Attributes
    ----------
    coordinate : str
        ``"y"`` or ``"r"``.
    curved : bool
        Whether ``x`` is a radius (the operators above with ``a_1 = 1/r``).
    """

    coordinate: str
    curved: bool

    def scalar_laplacian(self, x: Array, values: LocalValues, name: str) -> Array:
        """``lap f = f'' + a_1 f'`` of the field ``name`` at the points ``x``, shape (m,)."""
        if self.curved:
            return values(name, 2) + values(name, 1) / x
        return values(name, 2)

    def scalar_laplacian_partials(self, x: Array) -> dict[int, Array | float]:
        """``{order: d(lap f)/d f^(order)}`` for orders 1 and 2 (arrays shape (m,), or a
        float where the same at every point)."""
        return {1: 1.0 / x, 2: 1.0} if self.curved else {2: 1.0}

    def shear_laplacian(self, x: Array, values: LocalValues, name: str) -> Array:
        """``lap_s = s'' + a_1 s' + a_0 s`` (twice the shear component of ``lap D'``) of
        the field ``name`` at the points ``x``, shape (m,)."""
        if self.curved:
            return values(name, 2) + values(name, 1) / x - 4.0 * values(name) / x**2
        return values(name, 2)

    def shear_laplacian_partials(self, x: Array) -> dict[int, Array | float]:
        """``{order: d(lap_s)/d s^(order)}`` for orders 0, 1 and 2 (arrays shape (m,), or a
        float where the same at every point)."""
        if self.curved:
            return {0: -4.0 / x**2, 1: 1.0 / x, 2: 1.0}
        return {2: 1.0}

    def mean_weight(self, x: Array) -> Array:
        """Weight of a cross-section average: 1 (plane) or ``r`` (annulus)."""
        return x if self.curved else np.ones_like(x)


PLANAR = Geometry("y", curved=False)
CYLINDRICAL = Geometry("r", curved=True)
