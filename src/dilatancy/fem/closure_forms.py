"""The closure ``Pi(phi)`` (3.5) and its derivatives as NGSolve coefficient expressions.

The closures of :mod:`dilatancy.rheology.closures` evaluate numpy arrays; the finite-element
forms need the same formulas as symbolic expressions of a field (NGSolve differentiates
them for Newton's method).  Each supported closure is written here once more, checked
against its numpy form by value in the tests.
"""

from __future__ import annotations

from typing import Any

from dilatancy.errors import ParameterError
from dilatancy.rheology.closures import (
    CriticalStateClosure,
    NottJackson1992,
    PowerLawClosure,
    ThresholdClosure,
)

__all__ = ["closure_expressions"]


def closure_expressions(closure: CriticalStateClosure, phi: Any) -> tuple[Any, Any, Any]:
    """``(Pi, Pi', Pi'')`` of ``closure`` at the coefficient expression ``phi``.

    Parameters
    ----------
    closure : CriticalStateClosure
        :class:`NottJackson1992` (3.5), :class:`PowerLawClosure` or
        :class:`ThresholdClosure`.
    phi : ngsolve.CoefficientFunction
        The volume fraction (a field, a trial function or a constant).

    Returns
    -------
    tuple of ngsolve.CoefficientFunction
        ``Pi(phi)``, ``dPi/dphi``, ``d2Pi/dphi2`` in the closure's stress unit.

    Raises
    ------
    ParameterError
        For a closure of another kind.
    """
    if isinstance(closure, NottJackson1992):
        a, b = phi - closure.phi_min, closure.phi_max - phi
        alpha = closure.alpha
        Pi = alpha * a**2 / b**5
        dPi = alpha * (2 * a / b**5 + 5 * a**2 / b**6)
        d2Pi = alpha * (2 / b**5 + 20 * a / b**6 + 30 * a**2 / b**7)
        return Pi, dPi, d2Pi
    if isinstance(closure, PowerLawClosure):
        a = phi - closure.phi_c
        Pi = closure.alpha * a**closure.beta
        dPi = closure.beta * Pi / a
        return Pi, dPi, (closure.beta - 1.0) * dPi / a
    if isinstance(closure, ThresholdClosure):
        from dilatancy.fem._ngsolve import ngsolve

        E = ngsolve().exp(closure.k * (phi - closure.phi_c) / closure.slope)
        Pi = closure.p_knee * (E - 1) ** (1.0 / closure.k)
        dPi = Pi * E / (closure.slope * (E - 1))
        d2Pi = Pi * E * (E - closure.k) / (closure.slope * (E - 1)) ** 2
        return Pi, dPi, d2Pi
    raise ParameterError(
        "the Couette-cell solver takes the closures NottJackson1992, PowerLawClosure and "
        f"ThresholdClosure, got {type(closure).__name__}"
    )
