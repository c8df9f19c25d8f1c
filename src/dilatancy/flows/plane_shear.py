"""Steady, fully developed plane Couette flow (section 3 of Dsouza & Nott 2020).

Geometry: the moving wall is at ``y = 0`` (velocity ``u_w`` along x), the stationary
wall at ``y = W``; gravity, when present, points to +y.  Units: lengths in ``d_p``,
velocities in ``u_w``, stresses in ``rho_p g d_p`` (any consistent unit without gravity).

With ``u = (u(y), 0, 0)``, ``div u = 0`` and ``p = p_c``; the balances (3.1) give a
uniform shear stress ``sigma_yx = tau`` and ``dp_c/dy = phi``.  With ``u' < 0`` the
x-balance integrates to a linear equation for the velocity once ``phi`` is known,

    ell^2 Pi(phi) u''' = (p_c + tau/mu) u',          tau/mu = -(mu_w/mu) p_c(0),

(the friction condition (3.2b) at the moving wall fixes ``tau``), and (2.9b) gives the
volume-fraction equation ``p_c = Pi(phi) - ell^2 Pi'(phi) phi''``.  This module only
*declares* these problems as :class:`~dilatancy.solvers.problem.SecondOrderProblem` objects;
:func:`dilatancy.solve_plane_shear` hands them to a solver.  With ``v = u'`` the velocity
equation is the second-order linear ``v'' = lambda(y) v``; the volume fraction obeys the
second-order ``phi'' = (Pi(phi) - p_c)/(ell^2 Pi'(phi))``.

Two cases (figures 2 and 3 of the paper):

* no gravity: ``p_c = P`` uniform (fixed by the mean volume fraction (3.4a)), ``phi`` set
  at both walls (3.4c,d), slip and friction (3.2) at both walls.  The two friction
  conditions coincide, so the velocity is a one-parameter *family*; a member is selected
  by the mid-plane velocity ``u(W/2)``.  Every member is an affine combination of the two
  extreme members, which have ``u' = 0`` at the stationary wall (all the shear in a band
  at the moving wall) or at the moving wall.
* gravity: ``p_c(0) = N`` (3.4b), ``phi(0) = phi_0``, slip and friction at the top wall;
  a non-shearing base (3.3) with ``phi' = 0`` (3.4e) at ``y_b <= W``, rigid below.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass, replace

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import DegenerateProblemError, ParameterError
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.solvers.problem import FieldValues, SecondOrderProblem

__all__ = ["PlaneShear"]

Array = NDArray[np.float64]

#: 101 uniform points on [0, 1]: the trapezoidal rule of the starting pressure.
_UNIT_POINTS = np.linspace(0.0, 1.0, 101)


def _finite(name: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class PlaneShear:
    """Parameters of steady plane shear, validated on construction.

    Parameters
    ----------
    gap : float
        Couette gap ``W`` in ``d_p``, > 0.
    slip : float
        Slip coefficient ``K`` of (3.2a), >= 0 (0 is no slip).
    friction_ratio : float
        Wall-to-material friction ratio ``mu_w/mu`` of (3.2b), in (0, 1]; 1 is the
        fully rough wall.
    wall_phi : float or None
        ``phi_0``, the volume fraction at the moving wall (3.4c).  Without gravity also
        the default for ``base_phi``.  Not needed for constant-phi shear without gravity.
    ell : float
        Non-local length ``ell`` in ``d_p``, > 0 (default 10).
    base_phi : float or None
        ``phi_1``, the volume fraction at the stationary wall (3.4d), no-gravity case.
    mean_phi : float or None
        ``phi_bar``, the mean volume fraction (3.4a), no-gravity case (required there).
    mid_velocity : float or None
        ``u(W/2)/u_w``: selects the member of the no-gravity velocity family.  Default
        0.5 (the antisymmetric member) when ``base_phi == wall_phi``; required otherwise.
    gravity : bool
        Gravity along +y, with the normal stress ``normal_stress`` on the moving wall.
    normal_stress : float or None
        ``N`` in ``rho_p g d_p``, > 0 (gravity case, required there).
    base_at : float or None
        ``y_b`` in ``d_p``, in (0, W]: where the non-shearing base conditions (3.3),
        (3.4e) are imposed (gravity case, default ``W``); the material below is rigid.
    constant_phi : bool
        Hold ``phi`` uniform (the incompressible comparison of figure 2b): ``phi``
        equals ``mean_phi`` without gravity and ``wall_phi`` with gravity.  The closure
        then drops out; under gravity ``p_c`` follows from the balance alone and the
        ``Pi`` of the O(ell^2) term is replaced by ``p_c`` (equal at leading order).
    closure : CriticalStateClosure
        ``Pi(phi)``; default :class:`NottJackson1992` (3.5).
    """

    gap: float
    slip: float
    friction_ratio: float
    wall_phi: float | None = None
    ell: float = 10.0
    base_phi: float | None = None
    mean_phi: float | None = None
    mid_velocity: float | None = None
    gravity: bool = False
    normal_stress: float | None = None
    base_at: float | None = None
    constant_phi: bool = False
    closure: CriticalStateClosure = field(default_factory=NottJackson1992)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("gap", "slip", "friction_ratio", "ell"):
            set_(self, name, _finite(name, getattr(self, name)))
        for name in (
            "wall_phi",
            "base_phi",
            "mean_phi",
            "mid_velocity",
            "normal_stress",
            "base_at",
        ):
            if getattr(self, name) is not None:
                set_(self, name, _finite(name, getattr(self, name)))
        if self.gap <= 0:
            raise ParameterError(f"gap must be > 0 (W in d_p), got {self.gap!r}")
        if self.ell <= 0:
            raise ParameterError(f"ell must be > 0 (in d_p), got {self.ell!r}")
        if self.slip < 0:
            raise ParameterError(f"slip must be >= 0 (K), got {self.slip!r}")
        if not 0 < self.friction_ratio <= 1:
            raise ParameterError(
                f"friction_ratio must be in (0, 1] (mu_w/mu), got {self.friction_ratio!r}"
            )
        closure = self.closure
        if self.gravity:
            self._validate_gravity(closure)
        else:
            self._validate_no_gravity(closure)

    def _validate_gravity(self, closure: CriticalStateClosure) -> None:
        for name in ("mean_phi", "base_phi", "mid_velocity"):
            if getattr(self, name) is not None:
                raise ParameterError(f"{name} applies only without gravity")
        if self.normal_stress is None:
            raise ParameterError("normal_stress is required with gravity (N > 0, rho_p g d_p)")
        if self.normal_stress <= 0:
            raise ParameterError(
                f"normal_stress must be > 0 (N in rho_p g d_p), got {self.normal_stress!r}"
            )
        if self.wall_phi is None:
            raise ParameterError("wall_phi is required with gravity")
        closure.check_volume_fraction(self.wall_phi, "wall_phi")
        if self.base_at is None:
            object.__setattr__(self, "base_at", self.gap)
        if not 0 < self.base_at <= self.gap:
            raise ParameterError(
                f"base_at must be in (0, {self.gap:g}] (0 < y_b <= W), got {self.base_at!r}"
            )

    def _validate_no_gravity(self, closure: CriticalStateClosure) -> None:
        for name in ("normal_stress", "base_at"):
            if getattr(self, name) is not None:
                raise ParameterError(f"{name} applies only with gravity")
        if self.mean_phi is None:
            raise ParameterError("mean_phi is required without gravity")
        closure.check_volume_fraction(self.mean_phi, "mean_phi")
        if not self.constant_phi:
            if self.wall_phi is None:
                raise ParameterError("wall_phi is required (unless constant_phi)")
            closure.check_volume_fraction(self.wall_phi, "wall_phi")
            if self.base_phi is None:
                object.__setattr__(self, "base_phi", self.wall_phi)
            closure.check_volume_fraction(self.base_phi, "base_phi")
        symmetric = self.constant_phi or self.base_phi == self.wall_phi
        if self.mid_velocity is None:
            if not symmetric:
                raise DegenerateProblemError(
                    "without gravity the velocity is a one-parameter family (the two wall "
                    "friction conditions coincide); with base_phi != wall_phi there is no "
                    "symmetric member: give mid_velocity (u(W/2)/u_w) to select one"
                )
            object.__setattr__(self, "mid_velocity", 0.5)

    # ------------------------------------------------------------------ derived
    @property
    def extent(self) -> float:
        """Length of the deforming layer: ``y_b`` with gravity, ``W`` without."""
        return float(self.base_at) if self.gravity else self.gap

    def replace(self, **changes: object) -> PlaneShear:
        """A copy with some parameters changed (validated again)."""
        return replace(self, **changes)

    def inputs(self) -> dict[str, object]:
        """Every input as plain values (closure parameters flattened), for metadata."""
        out: dict[str, object] = {}
        for f in fields(self):
            if f.name == "closure":
                continue
            out[f.name] = getattr(self, f.name)
        out["closure"] = type(self.closure).__name__
        if is_dataclass(self.closure):
            out.update({f.name: getattr(self.closure, f.name) for f in fields(self.closure)})
        else:
            for name in ("phi_min", "phi_max"):
                out[name] = getattr(self.closure, name)
        return out

    # ------------------------------------------------------------------ phi(y)
    def volume_fraction_problem(self) -> SecondOrderProblem:
        """The volume-fraction problem: (2.9b) with the y-balance (3.1b).

        The field is ``phi`` on ``[0, L]`` and the equation
        ``phi'' = (Pi(phi) - p_c) / (ell^2 Pi'(phi))``.
        No gravity: ``p_c = P`` is the one unknown constant, with ``phi(0) = phi_0``,
        ``phi(W) = phi_1`` and the mean (3.4a).  Gravity: ``p_c = N + integral_0^y phi``
        (the balance integrated with (3.4b)), with ``phi(0) = phi_0`` and
        ``phi'(y_b) = 0`` (3.4e).
        """
        if self.constant_phi:
            raise ParameterError("constant_phi has no volume-fraction problem")
        Pi = self.closure
        ell2 = self.ell**2

        def rate(phi: Array, p_c: Array | float) -> Array:
            """``(Pi - p_c)/(ell^2 Pi')``: ``phi''`` by (2.9b)."""
            P0, P1, _ = Pi.pressure_and_derivatives(phi)
            return (P0 - p_c) / (ell2 * P1)

        def rate_and_partials(phi: Array, p_c: Array | float) -> tuple[Array, Array, Array]:
            """:func:`rate` and its partial derivatives in ``phi`` and ``p_c``."""
            P0, P1, P2 = Pi.pressure_and_derivatives(phi)
            inverse = 1.0 / (ell2 * P1)
            value = (P0 - p_c) * inverse
            return value, 1.0 / ell2 - value * P2 / P1, -inverse

        def admissible(phi: Array) -> bool:
            return bool(phi.min() > Pi.phi_min and phi.max() < Pi.phi_max)

        if self.gravity:
            N, phi0 = self.normal_stress, self.wall_phi

            def equation(y: Array, f: FieldValues, p: Array) -> Array:
                return f.d2w - rate(f.w, N + f.running_integral)

            def jacobian(y: Array, f: FieldValues, p: Array):
                value, d_phi, d_pc = rate_and_partials(f.w, N + f.running_integral)
                partials = {"d2w": 1.0, "w": -d_phi, "running_integral": -d_pc}
                return f.d2w - value, partials, np.zeros((y.size, 0))

            def conditions(ends: Mapping[str, float], p: Array) -> Array:
                return np.array([ends["w_a"] - phi0, ends["dw_b"]])

            condition_partials = {"w_a": np.array([1.0, 0.0]), "dw_b": np.array([0.0, 1.0])}
            parameters = 0
        else:
            W, phi0, phi1, mean = self.gap, self.wall_phi, self.base_phi, self.mean_phi

            def equation(y: Array, f: FieldValues, p: Array) -> Array:
                return f.d2w - rate(f.w, p[0])

            def jacobian(y: Array, f: FieldValues, p: Array):
                value, d_phi, d_pc = rate_and_partials(f.w, p[0])
                return f.d2w - value, {"d2w": 1.0, "w": -d_phi}, -d_pc[:, None]

            def conditions(ends: Mapping[str, float], p: Array) -> Array:
                return np.array(
                    [ends["w_a"] - phi0, ends["w_b"] - phi1, ends["integral"] / W - mean]
                )

            condition_partials = {
                "w_a": np.array([1.0, 0.0, 0.0]),
                "w_b": np.array([0.0, 1.0, 0.0]),
                "integral": np.array([0.0, 0.0, 1.0 / W]),
            }
            parameters = 1

        no_dp = np.zeros((2 + parameters, parameters))
        return SecondOrderProblem(
            domain=(0.0, self.extent),
            equation=equation,
            equation_jacobian=jacobian,
            conditions=conditions,
            conditions_jacobian=lambda ends, p: (condition_partials, no_dp),
            parameters=parameters,
            admissible=admissible,
        )

    def volume_fraction_guess(self) -> tuple[Callable[[Array], Array], Array]:
        """A starting profile ``phi(y)`` and constants for :meth:`volume_fraction_problem`.

        The wall values relax over ``0.4 ell`` (dilated wall layers are thinner than
        ``ell``; this choice halves Newton's iterations on the paper's cases) to an
        interior plateau; without gravity the
        plateau is chosen so the mean is ``phi_bar`` exactly, with gravity it is the local
        ``Pi^-1(N)``.
        """
        ell, Pi = self.ell, self.closure
        if self.gravity:
            phi_inf = float(Pi.volume_fraction(self.normal_stress))
            phi0 = self.wall_phi
            d = 0.4 * ell
            return (lambda y: phi_inf + (phi0 - phi_inf) * np.exp(-y / d)), np.zeros(0)

        W, phi0, phi1, mean = self.gap, self.wall_phi, self.base_phi, self.mean_phi
        d = min(0.4 * ell, W / 4)
        # Mean of the two boundary-layer shapes exp(-y/d), exp(-(W-y)/d) over [0, W].
        m = d * (1 - math.exp(-W / d)) / W
        plateau = (mean - m * (phi0 + phi1)) / (1 - 2 * m)
        plateau = min(max(plateau, mean), 0.5 * (mean + Pi.phi_max))

        def guess(y: Array) -> Array:
            e0, e1 = np.exp(-y / d), np.exp(-(W - y) / d)
            return plateau + (phi0 - plateau) * e0 + (phi1 - plateau) * e1

        # P: the layer average of p_c = Pi - ell^2 Pi' phi'' (2.9b) over the guess, whose
        # curvature is (phi - plateau)/d^2 (trapezoidal rule on 101 points).
        phi = guess(W * _UNIT_POINTS)
        p_c = Pi.pressure(phi) - (ell / d) ** 2 * Pi.pressure_derivative(phi) * (phi - plateau)
        return guess, np.array([(p_c.sum() - 0.5 * (p_c[0] + p_c[-1])) / (p_c.size - 1)])

    def critical_pressure(self, phi: Callable[[Array], Array], running_integral, constants):
        """``p_c(y)`` from a volume-fraction solution: ``P`` (no gravity) or
        ``N + integral_0^y phi`` (gravity)."""
        if self.gravity:
            N = self.normal_stress
            return lambda y: N + running_integral(y)
        P = float(constants[0])
        return lambda y: np.full(np.shape(y), P)

    # ------------------------------------------------------------------ u(y)
    def shear_shape_problem(self, coefficient: Callable[[Array], Array]) -> SecondOrderProblem:
        """The linear problem for the shape ``s`` of the shear rate, ``u' = c s``.

        With ``v = u'`` the velocity equation (3.1a) reads ``v'' = lambda(y) v`` (see
        :meth:`velocity_coefficient`).  The conditions are the end values
        ``(s(0), s(L))``; the members need ``(1, 0)`` (``u'(L) = 0``: the base (3.3)
        with gravity, the extreme member with all the shear at the moving wall
        without) and ``(0, 1)`` (the other extreme, no gravity).
        :meth:`velocity_from_shape` then imposes the slip conditions.
        """

        memo: list = [None, None]  # the last points and lambda there

        def lam(y: Array) -> Array:
            if memo[0] is not y:
                memo[0], memo[1] = y, coefficient(y)
            return memo[1]

        def equation(y: Array, f: FieldValues, p: Array) -> Array:
            return f.d2w - lam(y) * f.w

        def jacobian(y: Array, f: FieldValues, p: Array):
            partials = {"d2w": 1.0, "w": -lam(y)}
            return f.d2w - lam(y) * f.w, partials, np.zeros((y.size, 0))

        def conditions(ends: Mapping[str, float], p: Array) -> Array:
            return np.array([ends["w_a"], ends["w_b"]])

        partials = {"w_a": np.array([1.0, 0.0]), "w_b": np.array([0.0, 1.0])}
        return SecondOrderProblem(
            domain=(0.0, self.extent),
            equation=equation,
            equation_jacobian=jacobian,
            conditions=conditions,
            conditions_jacobian=lambda ends, p: (partials, np.zeros((2, 0))),
            linear=True,
        )

    #: End values ``(s(0), s(L))`` of the shear-rate shape for the band at the moving
    #: wall (and the gravity base) and for the band at the stationary wall.
    BAND_AT_MOVING_WALL = (1.0, 0.0)
    BAND_AT_STATIONARY_WALL = (0.0, 1.0)

    def velocity_from_shape(
        self, s_at_moving_wall: float, s_integral: float
    ) -> tuple[float, float]:
        """``u(0)`` and the amplitude ``c`` of ``u' = c s`` from the slip conditions (3.2a);
        then ``u(y) = u(0) + c integral_0^y s``.

        ``s_at_moving_wall`` is ``s(0)`` and ``s_integral`` ``integral_0^L s``.  Slip at
        the moving wall, ``u(0) = 1 + K c s(0)``, and at the far end either slip at
        ``y = W`` (``u(W) = -K c s(W)``) or ``u(y_b) = 0`` at the base; both give
        ``c (integral_0^L s + K) = -1`` because ``s`` vanishes at one end.
        """
        K = self.slip
        c = -1.0 / (s_integral + K)
        return 1.0 + K * c * s_at_moving_wall, c

    def velocity_coefficient(
        self, phi: Callable[[Array], Array], p_c: Callable[[Array], Array]
    ) -> Callable[[Array], Array]:
        """``lambda(y) = (p_c + tau/mu) / (ell^2 Pi)`` with ``tau/mu = -(mu_w/mu) p_c(0)``.

        ``Pi`` is ``Pi(phi(y))``, or ``p_c(y)`` under :attr:`constant_phi`.
        """
        r, ell2 = self.friction_ratio, self.ell**2
        p_wall = float(p_c(np.array([0.0]))[0])
        if self.constant_phi:
            return lambda y: (p_c(y) - r * p_wall) / (ell2 * p_c(y))
        Pi = self.closure
        return lambda y: (p_c(y) - r * p_wall) / (ell2 * Pi.pressure(phi(y)))
