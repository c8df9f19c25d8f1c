"""The stress-explicit non-local constitutive relation (2.9) of Dsouza & Nott (2020).

    (2.9a) sigma = -p I + (2 mu / gdot) (p_c D' - ell^2 Pi lap D')
    (2.9b) p_c   = Pi(phi) - ell^2 Pi'(phi) lap phi
    (2.9c) p     = p_c (1 - mu_b div u / gdot) + ell^2 Pi (mu_b / gdot) lap(div u)

with ``mu_b = (n - 1)/(n mu)`` the bulk plastic modulus, valid for ``Yhat ~ 1`` and
``div u / gdot << 1`` as in the paper.  The relation is pointwise once the fields and
their Laplacians are known, so it is evaluated here from arrays on any grid: a solver
supplies ``phi``, ``D'``, ``div u`` and their Laplacians however it discretises them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.rheology.dsouza_nott import (
    bulk_plastic_modulus,
    critical_state_pressure,
    deviatoric_stress_over_mu,
    mean_pressure,
)
from dilatancy.rheology.tensors import check_tensor, double_dot

__all__ = ["NonlocalStress", "bulk_plastic_modulus", "nonlocal_stress"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class NonlocalStress:
    """Result of :func:`nonlocal_stress`.

    Attributes
    ----------
    sigma : ndarray, shape (..., 3, 3)
        Cauchy stress (compression negative), (2.9a).
    p : ndarray, shape (...)
        Pressure, (2.9c).
    p_c : ndarray, shape (...)
        Non-local critical-state pressure, (2.9b).
    """

    sigma: Array
    p: Array
    p_c: Array


def nonlocal_stress(
    phi: ArrayLike,
    D_dev: ArrayLike,
    div_u: ArrayLike,
    lap_phi: ArrayLike,
    lap_D_dev: ArrayLike,
    lap_div_u: ArrayLike,
    *,
    mu: float,
    n: float,
    ell: float = 10.0,
    closure: CriticalStateClosure | None = None,
) -> NonlocalStress:
    """Evaluate the non-local stress (2.9a-c) from fields and their Laplacians.

    Parameters
    ----------
    phi : array_like, shape (...)
        Volume fraction, inside the closure's ``(phi_min, phi_max)``.
    D_dev : array_like, shape (..., 3, 3)
        Deviatoric deformation rate ``D'`` (traceless, symmetric); ``gdot`` must be > 0.
    div_u : array_like, shape (...)
        Volumetric rate ``div u``.
    lap_phi, lap_D_dev, lap_div_u : array_like
        Laplacians of ``phi`` (shape (...)), ``D'`` (shape (..., 3, 3)) and ``div u``.
    mu : float
        Material friction coefficient, > 0.
    n : float
        Yield-surface exponent, > 1 (enters through ``mu_b``).
    ell : float
        Non-local length, >= 0, in the unit of the grid (``d_p`` here).
    closure : CriticalStateClosure, optional
        ``Pi(phi)``; default :class:`NottJackson1992`.

    Returns
    -------
    NonlocalStress
    """
    if not mu > 0:
        raise ParameterError(f"mu must be > 0 (material friction coefficient), got {mu!r}")
    if not n > 1:
        raise ParameterError(f"n must be > 1 (yield-surface exponent), got {n!r}")
    if not ell >= 0:
        raise ParameterError(f"ell must be >= 0, got {ell!r}")
    closure = closure if closure is not None else NottJackson1992()
    phi = np.asarray(phi, dtype=float)
    closure.check_volume_fraction(phi)
    D_dev = check_tensor("D_dev", D_dev)
    lap_D_dev = check_tensor("lap_D_dev", lap_D_dev)
    div_u, lap_phi, lap_div_u = (np.asarray(a, dtype=float) for a in (div_u, lap_phi, lap_div_u))
    gdot = np.sqrt(2 * double_dot(D_dev, D_dev))
    if np.any(gdot <= 0):
        raise ParameterError("the shear rate gdot = (2 D':D')^(1/2) must be > 0")
    Pi, dPi, _ = closure.pressure_and_derivatives(phi)
    mu_b = bulk_plastic_modulus(mu, n)
    p_c = critical_state_pressure(Pi, dPi, lap_phi, ell)
    p = mean_pressure(p_c, Pi, gdot, div_u, lap_div_u, mu_b, ell)
    tensor = (..., None, None)
    deviatoric = mu * deviatoric_stress_over_mu(
        D_dev, lap_D_dev, p_c[tensor], Pi[tensor], gdot[tensor], ell
    )
    sigma = -p[tensor] * np.eye(3) + deviatoric
    return NonlocalStress(sigma=sigma, p=p, p_c=p_c)
