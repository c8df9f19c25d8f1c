"""Critical-state closures ``p_c = Pi(phi)`` relating pressure and volume fraction.

The non-local model needs ``Pi``, its first two derivatives (``Pi'`` enters (2.9b) and
the Jacobians of the boundary-value problems) and its inverse (the local relation
``phi = Pi^-1(p_c)``, used in (2.7)).  Any object satisfying :class:`CriticalStateClosure`
can be plugged into the rheology and the flows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError

__all__ = [
    "CLOSURE_FORMS",
    "CriticalStateClosure",
    "NottJackson1992",
    "PowerLawClosure",
    "ThresholdClosure",
]


def _real_or_complex(phi: ArrayLike) -> NDArray[np.float64]:
    """``phi`` as a float array, or complex if it is (the complex-step derivative of a
    solver's residual evaluates the closure at ``phi + i h``)."""
    phi = np.asarray(phi)
    return phi if phi.dtype.kind == "c" else phi.astype(float, copy=False)


@runtime_checkable
class CriticalStateClosure(Protocol):
    """Interface of a critical-state closure ``p_c = Pi(phi)``.

    Implementations must be strictly increasing on their open domain
    ``(phi_min, phi_max)`` and raise :class:`~dilatancy.errors.ParameterError` for
    volume fractions outside it.
    """

    phi_min: float
    phi_max: float

    def pressure(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi(phi)``, same shape as ``phi``."""
        ...

    def pressure_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``dPi/dphi``, same shape as ``phi``."""
        ...

    def pressure_second_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``d^2 Pi/dphi^2``, same shape as ``phi``."""
        ...

    def volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """Inverse ``Pi^-1(p_c)`` for ``p_c > 0``, same shape as ``p_c``."""
        ...

    def pressure_and_derivatives(self, phi: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """``(Pi, Pi', Pi'')`` at once (what Newton's method needs), each shaped as ``phi``;
        unchecked, and written so that complex ``phi`` pass (the complex-step derivative)."""
        ...

    def check_volume_fraction(self, phi: ArrayLike, name: str = "phi") -> None:
        """Raise :class:`ParameterError` unless every ``phi`` is in ``(phi_min, phi_max)``."""
        ...


@dataclass(frozen=True)
class NottJackson1992:
    """Closure (3.5) of Dsouza & Nott (2020), proposed by Nott & Jackson (1992).

    ``Pi(phi) = alpha (phi - phi_min)^2 / (phi_max - phi)^5`` for ``phi >= phi_min``
    (and 0 below, a state this library never evaluates: inputs must lie strictly
    inside ``(phi_min, phi_max)``).

    Parameters
    ----------
    alpha : float
        Material constant, in the stress unit (``rho_p g d_p`` with gravity).
        Default ``4e-7`` as printed in the paper.
    phi_min : float
        Loose random packing: ``Pi`` vanishes there.  Default 0.50.
    phi_max : float
        Dense random packing: ``Pi`` diverges there.  Default 0.63.

    Notes
    -----
    The paper does not print ``phi_min`` and ``phi_max``.  The defaults 0.50 / 0.63 are
    inferred from its statement that ``alpha = 4e-7`` gives ``phi ~ 0.617`` at
    ``p = 15 rho_p g d_p``: they give ``Pi(0.617) = 14.75`` (0.50 / 0.64 would give
    ``phi = 0.627`` instead).  Treat them as assumptions and override when needed.
    """

    alpha: float = 4e-7
    phi_min: float = 0.50
    phi_max: float = 0.63
    #: The parameters a calibration fits (and a closure file must give).
    FITTED: ClassVar[tuple[str, ...]] = ("alpha", "phi_min", "phi_max")
    #: The parameter in the stress unit (a change of stress unit multiplies it).
    STRESS: ClassVar[str] = "alpha"

    def __post_init__(self) -> None:
        for name in ("alpha", "phi_min", "phi_max"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise ParameterError(f"{name} must be a finite number, got {value!r}")
        if self.alpha <= 0:
            raise ParameterError(f"alpha must be > 0, got {self.alpha!r}")
        if not 0 <= self.phi_min < self.phi_max < 1:
            raise ParameterError(
                "phi_min and phi_max must satisfy 0 <= phi_min < phi_max < 1, "
                f"got phi_min={self.phi_min!r}, phi_max={self.phi_max!r}"
            )

    def check_volume_fraction(self, phi: ArrayLike, name: str = "phi") -> None:
        """Raise :class:`ParameterError` unless ``phi_min < phi < phi_max`` everywhere."""
        values = np.asarray(phi, dtype=float)
        inside = (values > self.phi_min) & (values < self.phi_max)
        if not np.all(inside):
            bad = float(values[~inside].ravel()[0])
            raise ParameterError(
                f"{name} must be in ({self.phi_min:g}, {self.phi_max:g}) "
                f"(phi_min, phi_max), got {bad!r}"
            )

    def pressure(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi(phi)`` (3.5), same shape as ``phi``.

        Raises
        ------
        ParameterError
            For ``phi`` outside ``(phi_min, phi_max)`` (the formula is not the closure
            there); :meth:`pressure_and_derivatives`, for Newton iterates, does not check.
        """
        phi = _real_or_complex(phi)
        self.check_volume_fraction(phi)
        return self.alpha * (phi - self.phi_min) ** 2 / (self.phi_max - phi) ** 5

    def pressure_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi'(phi) = Pi (2/(phi - phi_min) + 5/(phi_max - phi))``; ``phi`` checked as in
        :meth:`pressure`."""
        phi = np.asarray(phi, dtype=float)
        self.check_volume_fraction(phi)
        a, b = phi - self.phi_min, self.phi_max - phi
        return self.alpha * a * (2 * b + 5 * a) / b**6

    def pressure_second_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi''(phi) = alpha (2 b^2 + 20 a b + 30 a^2) / b^7`` with ``a = phi - phi_min``,
        ``b = phi_max - phi``; ``phi`` checked as in :meth:`pressure`."""
        phi = np.asarray(phi, dtype=float)
        self.check_volume_fraction(phi)
        a, b = phi - self.phi_min, self.phi_max - phi
        return self.alpha * (2 * b**2 + 20 * a * b + 30 * a**2) / b**7

    def pressure_and_derivatives(
        self, phi: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(Pi, Pi', Pi'')`` with shared subexpressions, each shaped as ``phi``.

        With ``a = phi - phi_min`` and ``b = phi_max - phi``: ``Pi'/Pi = 2/a + 5/b`` and
        ``Pi''/Pi = 2/a^2 + 20/(a b) + 30/b^2 = (Pi'/Pi)^2 - 2/a^2 + 5/b^2``.
        """
        phi = _real_or_complex(phi)
        a, b = phi - self.phi_min, self.phi_max - phi
        ia, ib = 1.0 / a, 1.0 / b
        ib2 = ib * ib
        P0 = a * a
        P0 *= ib2
        P0 *= ib2
        P0 *= ib
        P0 *= self.alpha
        g1 = 2.0 * ia
        g1 += 5.0 * ib
        g2 = g1 * g1
        g2 -= 2.0 * ia * ia
        g2 += 5.0 * ib2
        return P0, P0 * g1, P0 * g2

    def volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """Inverse ``Pi^-1(p_c)`` for ``p_c > 0``, same shape as ``p_c``.

        With ``b = phi_max - phi``, ``D = phi_max - phi_min`` and ``s = ln b``,
        ``g(s) = 2 ln(D - e^s) - 5 s - ln(p_c/alpha)`` is decreasing and concave, so
        Newton's method started where ``g <= 0`` (``Pi <= p_c``) climbs monotonically to
        the root, quadratically, to machine precision.  Two starts have ``Pi <= p_c``:
        ``b = (alpha D^2 / p_c)^(1/5)`` (as ``Pi <= alpha D^2 / b^5``) when it is below
        ``D``, and ``b = D - (p_c (D/2)^5 / alpha)^(1/2)`` when that is above ``D/2``;
        the smaller ``b`` (the larger ``Pi``) is taken.

        Raises
        ------
        ParameterError
            If a ``p_c`` is not finite and positive.
        """
        p_c = np.asarray(p_c, dtype=float)
        if np.any(~np.isfinite(p_c)) or np.any(p_c <= 0):
            raise ParameterError("p_c must be finite and > 0 to invert Pi(phi)")
        alpha, D = self.alpha, self.phi_max - self.phi_min
        dense = (alpha * D * D / p_c) ** 0.2
        loose = D - np.sqrt(p_c * (0.5 * D) ** 5 / alpha)
        b = np.where(dense < D, dense, D)
        b = np.where(loose >= 0.5 * D, np.minimum(b, loose), b)
        s = np.log(b)
        target = np.log(p_c / alpha)
        with np.errstate(divide="ignore", invalid="ignore"):  # judged below, not warned
            for _ in range(50):
                e = np.exp(s)
                g = 2.0 * np.log(D - e) - 5.0 * s - target
                step = g / (-2.0 * e / (D - e) - 5.0)
                s = s - step
                if np.all(np.abs(step) <= 4 * np.finfo(float).eps * np.maximum(1.0, np.abs(s))):
                    break
            phi = self.phi_max - np.exp(s)
        inside = np.isfinite(phi) & (phi > self.phi_min) & (phi < self.phi_max)
        if not np.all(inside):  # p_c so small or large that phi rounds onto an end
            bad = float(p_c[~inside].ravel()[0]) if p_c.ndim else float(p_c)
            raise ParameterError(
                f"p_c = {bad:g} is beyond what double precision resolves of Pi^-1 "
                f"(phi within rounding of phi_min or phi_max)"
            )
        return phi


class _AboveCriticalState:
    """What the closures of stiff grains share: the domain ``(phi_c, phi_max)``, above the
    rigid grains' critical volume fraction ``phi_c`` (where ``Pi`` vanishes), up to a
    geometric bound ``phi_max``; ``Pi`` and its derivatives from
    ``pressure_and_derivatives``; the inverse checked against the domain."""

    FORM: ClassVar[str]  # the name in messages and closure files
    FITTED: ClassVar[tuple[str, ...]]
    phi_c: float
    phi_max: float

    def _check_parameters(self, positive: tuple[str, ...]) -> None:
        for name in (*self.FITTED, "phi_max"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise ParameterError(f"{name} must be a finite number, got {value!r}")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 < self.phi_c < self.phi_max < 1:
            raise ParameterError(
                "phi_c and phi_max must satisfy 0 < phi_c < phi_max < 1, "
                f"got phi_c={self.phi_c!r}, phi_max={self.phi_max!r}"
            )

    @property
    def phi_min(self) -> float:
        """Lower end of the domain: ``phi_c``."""
        return self.phi_c

    def check_volume_fraction(self, phi: ArrayLike, name: str = "phi") -> None:
        """Raise :class:`ParameterError` unless ``phi_c < phi < phi_max`` everywhere."""
        values = np.asarray(phi, dtype=float)
        inside = (values > self.phi_c) & (values < self.phi_max)
        if not np.all(inside):
            bad = float(values[~inside].ravel()[0])
            raise ParameterError(
                f"{name} must be in ({self.phi_c:g}, {self.phi_max:g}) "
                f"('phi_c', 'phi_max' of the {self.FORM} closure), got {bad!r}"
            )

    def pressure_and_derivatives(
        self, phi: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        raise NotImplementedError

    def pressure(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi(phi)``, same shape as ``phi``."""
        return self.pressure_and_derivatives(phi)[0]

    def pressure_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi'(phi)``, same shape as ``phi``."""
        return self.pressure_and_derivatives(phi)[1]

    def pressure_second_derivative(self, phi: ArrayLike) -> NDArray[np.float64]:
        """``Pi''(phi)``, same shape as ``phi``."""
        return self.pressure_and_derivatives(phi)[2]

    def unchecked_volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """``phi_qs(p_c)``, the formula of the inverse without the domain checks, for
        fits to measured ``phi(p)`` (it may round to ``phi_c``, or pass ``phi_max``)."""
        raise NotImplementedError

    def volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """Inverse ``Pi^-1(p_c)`` for ``p_c > 0``, same shape as ``p_c``.

        Raises
        ------
        ParameterError
            If a ``p_c`` is not finite and positive, or its ``phi`` is not below
            ``phi_max``, or not above ``phi_c`` in double precision (where ``Pi`` is steep
            enough that the excess over ``phi_c`` is below its rounding, as on the flat part
            of a sharp knee: ``Pi'`` is then not finite there).
        """
        p_c = np.asarray(p_c, dtype=float)
        if np.any(~np.isfinite(p_c)) or np.any(p_c <= 0):
            raise ParameterError("p_c must be finite and > 0 to invert Pi(phi)")
        phi = self.unchecked_volume_fraction(p_c)
        inside = (phi > self.phi_c) & (phi < self.phi_max)
        if not np.all(inside):
            bad = float(p_c[~inside].ravel()[0]) if p_c.ndim else float(p_c)
            raise ParameterError(
                f"p_c = {bad:g} gives phi outside ({self.phi_c:g}, {self.phi_max:g}) "
                f"(the domain of the {self.FORM} closure, phi_c excluded)"
            )
        return phi


@dataclass(frozen=True)
class PowerLawClosure(_AboveCriticalState):
    """A critical-state line of soft (finite-stiffness) frictional spheres.

    ``Pi(phi) = alpha (phi - phi_c)^beta`` for ``phi > phi_c``: the pressure vanishes at the
    critical volume fraction of rigid grains, ``phi_c``, and grows as a power of the
    compaction beyond it that elastic contacts allow (Hertz contacts, overlap
    ``delta ~ p^(2/3)``, suggest ``beta ~ 3/2``).  Unlike (3.5) it has no divergence: the
    DEM packings it describes may exceed the ``phi_max`` of (3.5).  It is an alternative
    ``dilatancy dem calibrate`` offers when (3.5) does not fit the measured
    ``phi(p, I -> 0)``.  ``Pi' = beta Pi / (phi - phi_c)``, ``Pi'' = (beta - 1) Pi' /
    (phi - phi_c)``, ``Pi^-1(p) = phi_c + (p / alpha)^(1/beta)``.

    Parameters
    ----------
    alpha : float
        Pressure scale, in the stress unit, > 0.
    phi_c : float
        Critical volume fraction of rigid grains (``Pi`` vanishes there), in (0, 1).
    beta : float
        Exponent, > 0.
    phi_max : float
        Upper end of the domain (a geometric bound, not a fit parameter): ``Pi`` is used
        only below it.  Default 0.7405, the close packing of equal spheres.
    """

    alpha: float
    phi_c: float
    beta: float
    phi_max: float = 0.7405
    FORM: ClassVar[str] = "power-law"
    #: The parameters a calibration fits (``phi_max`` is a bound, not fitted).
    FITTED: ClassVar[tuple[str, ...]] = ("alpha", "phi_c", "beta")
    #: The parameter in the stress unit (a change of stress unit multiplies it).
    STRESS: ClassVar[str] = "alpha"

    def __post_init__(self) -> None:
        self._check_parameters(positive=("alpha", "beta"))

    def pressure_and_derivatives(
        self, phi: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(Pi, Pi', Pi'')``, each shaped as ``phi``; complex ``phi`` pass (the
        complex-step derivative)."""
        a = _real_or_complex(phi) - self.phi_c
        with np.errstate(invalid="ignore"):  # NaN below phi_c: Newton's method rejects it
            P0 = self.alpha * a**self.beta
        P1 = self.beta * P0 / a
        return P0, P1, (self.beta - 1.0) * P1 / a

    def unchecked_volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """``phi_c + (p_c / alpha)^(1/beta)`` (no domain checks)."""
        return self.phi_c + (np.asarray(p_c, dtype=float) / self.alpha) ** (1.0 / self.beta)


@dataclass(frozen=True)
class ThresholdClosure(_AboveCriticalState):
    """A rigid-grain critical state below a threshold pressure, logarithmic compression above.

    ``phi_qs(p) = phi_c + (slope / k) ln(1 + (p / p_knee)^k)``, so that

    ``Pi(phi) = p_knee (exp(k (phi - phi_c) / slope) - 1)^(1/k)`` for ``phi > phi_c``.

    Below ``p_knee`` the critical-state volume fraction stays at the rigid grains' ``phi_c``
    (it rises as ``(p/p_knee)^k``: flat for a sharp knee, ``k >> 1``); above it, it grows by
    ``slope`` per e-fold of pressure, the critical-state line ``v = Gamma - lambda ln p`` of
    soil mechanics written for ``phi``.  This is the shape the homogeneous-shear calibration
    of stiff frictional spheres measures (``docs/validation.md``), which neither (3.5) nor
    the power law can take.  With ``E = exp(k (phi - phi_c)/slope)``:
    ``Pi' = Pi E / (slope (E - 1))`` and ``Pi'' = Pi E (E - k) / (slope (E - 1))^2``.  For a
    sharp knee (``k > 1``) ``Pi'`` is large just above ``phi_c`` (infinite at it), so
    curvature of ``phi`` there costs a large pressure in (2.9b); below the knee, where
    ``phi`` differs from ``phi_c`` by less than its rounding, the inverse is refused.

    Parameters
    ----------
    phi_c : float
        Critical volume fraction of the rigid grains (``Pi -> 0`` there), in (0, 1).
    p_knee : float
        Pressure of the knee, in the stress unit, > 0.
    slope : float
        ``d phi / d ln p`` well above the knee, > 0.
    k : float
        Sharpness of the knee, > 0.
    phi_max : float
        Upper end of the domain (a geometric bound, not a fit parameter).  Default 0.7405,
        the close packing of equal spheres.
    """

    phi_c: float
    p_knee: float
    slope: float
    k: float
    phi_max: float = 0.7405
    FORM: ClassVar[str] = "threshold"
    #: The parameters a calibration fits (``phi_max`` is a bound, not fitted).
    FITTED: ClassVar[tuple[str, ...]] = ("phi_c", "p_knee", "slope", "k")
    #: The parameter in the stress unit (a change of stress unit multiplies it).
    STRESS: ClassVar[str] = "p_knee"

    def __post_init__(self) -> None:
        self._check_parameters(positive=("p_knee", "slope", "k"))

    def pressure_and_derivatives(
        self, phi: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(Pi, Pi', Pi'')``, each shaped as ``phi``; complex ``phi`` pass (the
        complex-step derivative)."""
        # With x = phi - phi_c and m = 1 - 1/E = -expm1(-k x / slope) in (0, 1), written so
        # that nothing overflows for a sharp knee or far above it:
        # Pi = p_knee e^(x/slope) m^(1/k), Pi'/Pi = 1/(slope m),
        # Pi''/Pi' = (1 - k (1 - m))/(slope m).
        x = _real_or_complex(phi) - self.phi_c
        m = -np.expm1(-self.k * x / self.slope)
        with np.errstate(invalid="ignore"):  # NaN below phi_c: Newton's method rejects it
            P0 = self.p_knee * np.exp(x / self.slope) * m ** (1.0 / self.k)
        P1 = P0 / (self.slope * m)
        return P0, P1, P1 * (1.0 - self.k * (1.0 - m)) / (self.slope * m)

    def unchecked_volume_fraction(self, p_c: ArrayLike) -> NDArray[np.float64]:
        """``phi_c + (slope/k) ln(1 + (p_c/p_knee)^k)`` (no domain checks), as
        ``logaddexp(0, k ln(p_c/p_knee))`` so that a sharp knee does not overflow."""
        log_ratio = np.log(np.asarray(p_c, dtype=float) / self.p_knee)
        return self.phi_c + self.slope / self.k * np.logaddexp(0.0, self.k * log_ratio)


#: Closures by the name closure files and fits give their form.
CLOSURE_FORMS: dict[str, type[CriticalStateClosure]] = {
    "nott-jackson-1992": NottJackson1992,
    "power-law": PowerLawClosure,
    "threshold": ThresholdClosure,
}
