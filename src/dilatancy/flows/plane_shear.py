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
*declares* these problems as :class:`~dilatancy.solvers.BoundaryValueProblem` objects;
:func:`dilatancy.solve_plane_shear` hands them to a solver.

Two cases (figures 2 and 3 of the paper):

* no gravity: ``p_c = P`` uniform (fixed by the mean volume fraction (3.4a)), ``phi`` set
  at both walls (3.4c,d), slip and friction (3.2) at both walls.  The two friction
  conditions coincide, so the velocity is a one-parameter *family*; a member is selected
  by the mid-plane velocity ``u(W/2)``.  Every member is an affine combination of the two
  extreme members, which have ``u' = 0`` at the stationary (``moving_wall_band``) or the
  moving (``stationary_wall_band``) wall.
* gravity: ``p_c(0) = N`` (3.4b), ``phi(0) = phi_0``, slip and friction at the top wall;
  a non-shearing base (3.3) with ``phi' = 0`` (3.4e) at ``y_b <= W``, rigid below.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import DegenerateProblemError, ParameterError
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.solvers.problem import BoundaryValueProblem

__all__ = ["PlaneShear", "VelocityMember"]

Array = NDArray[np.float64]
VelocityMember = Literal["moving_wall_band", "stationary_wall_band", "base"]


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
        for name in ("alpha", "phi_min", "phi_max"):
            if hasattr(self.closure, name):
                out[name] = getattr(self.closure, name)
        return out

    # ------------------------------------------------------------------ phi(y)
    def volume_fraction_problem(self) -> BoundaryValueProblem:
        """The volume-fraction problem: (2.9b) with the y-balance (3.1b).

        No gravity: states ``(phi, phi', Q, P)`` with ``Q' = phi`` (so ``Q(W) = W phi_bar``
        imposes (3.4a)) and the uniform ``p_c = P`` as a constant state.
        Gravity: states ``(phi, phi', p_c)`` with ``p_c' = phi`` on ``[0, y_b]``.
        """
        if self.constant_phi:
            raise ParameterError("constant_phi has no volume-fraction problem")
        Pi = self.closure
        ell2 = self.ell**2

        def dphi2(phi: Array, p_c: Array) -> tuple[Array, Array, Array]:
            """``phi'' = (Pi - p_c)/(ell^2 Pi')`` and its partial derivatives."""
            P0, P1, P2 = (
                Pi.pressure(phi),
                Pi.pressure_derivative(phi),
                Pi.pressure_second_derivative(phi),
            )
            value = (P0 - p_c) / (ell2 * P1)
            d_phi = (1.0 - (P0 - p_c) * P2 / P1**2) / ell2
            d_pc = -1.0 / (ell2 * P1)
            return value, d_phi, d_pc

        def admissible(z: Array) -> bool:
            return bool(np.all((z[0] > Pi.phi_min) & (z[0] < Pi.phi_max)))

        if self.gravity:
            N, phi0 = self.normal_stress, self.wall_phi

            def rhs(y: Array, z: Array) -> Array:
                return np.stack([z[1], dphi2(z[0], z[2])[0], z[0]])

            def jac(y: Array, z: Array) -> Array:
                J = np.zeros((3, 3, y.size))
                _, d_phi, d_pc = dphi2(z[0], z[2])
                J[0, 1] = 1.0
                J[1, 0], J[1, 2] = d_phi, d_pc
                J[2, 0] = 1.0
                return J

            def bc(za: Array, zb: Array) -> Array:
                return np.array([za[0] - phi0, za[2] - N, zb[1]])

            ga = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 0, 0]])
            gb = np.array([[0, 0, 0], [0, 0, 0], [0, 1.0, 0]])
            names: tuple[str, ...] = ("phi", "dphi", "p_c")
        else:
            W, phi0, phi1, mean = self.gap, self.wall_phi, self.base_phi, self.mean_phi

            def rhs(y: Array, z: Array) -> Array:
                return np.stack([z[1], dphi2(z[0], z[3])[0], z[0], np.zeros_like(y)])

            def jac(y: Array, z: Array) -> Array:
                J = np.zeros((4, 4, y.size))
                _, d_phi, d_pc = dphi2(z[0], z[3])
                J[0, 1] = 1.0
                J[1, 0], J[1, 3] = d_phi, d_pc
                J[2, 0] = 1.0
                return J

            def bc(za: Array, zb: Array) -> Array:
                return np.array([za[0] - phi0, zb[0] - phi1, za[2], zb[2] - W * mean])

            ga = np.zeros((4, 4))
            gb = np.zeros((4, 4))
            ga[0, 0] = gb[1, 0] = ga[2, 2] = gb[3, 2] = 1.0
            names = ("phi", "dphi", "Q", "p_c")

        return BoundaryValueProblem(
            names=names,
            domain=(0.0, self.extent),
            rhs=rhs,
            rhs_jacobian=jac,
            conditions=bc,
            conditions_jacobian=lambda za, zb: (ga, gb),
            admissible=admissible,
        )

    def volume_fraction_guess(self) -> Callable[[Array], Array]:
        """A starting profile for :meth:`volume_fraction_problem`.

        Both walls' values relax over ``ell`` to an interior plateau; without gravity the
        plateau is chosen so the mean is ``phi_bar`` exactly, with gravity it is the local
        ``Pi^-1(N)``.
        """
        ell, Pi = self.ell, self.closure
        if self.gravity:
            phi_inf = float(Pi.volume_fraction(self.normal_stress))
            phi0, N = self.wall_phi, self.normal_stress

            def guess(y: Array) -> Array:
                e = np.exp(-y / ell)
                phi = phi_inf + (phi0 - phi_inf) * e
                dphi = -(phi0 - phi_inf) * e / ell
                p_c = N + phi_inf * y + (phi0 - phi_inf) * ell * (1 - e)
                return np.stack([phi, dphi, p_c])

            return guess

        W, phi0, phi1, mean = self.gap, self.wall_phi, self.base_phi, self.mean_phi
        d = min(ell, W / 4)
        # Mean of the two boundary-layer shapes exp(-y/d), exp(-(W-y)/d) over [0, W].
        m = d * (1 - math.exp(-W / d)) / W
        plateau = (mean - m * (phi0 + phi1)) / (1 - 2 * m)
        plateau = min(max(plateau, mean), 0.5 * (mean + Pi.phi_max))
        P = float(Pi.pressure(plateau))

        def guess(y: Array) -> Array:
            e0, e1 = np.exp(-y / d), np.exp(-(W - y) / d)
            phi = plateau + (phi0 - plateau) * e0 + (phi1 - plateau) * e1
            dphi = -(phi0 - plateau) * e0 / d + (phi1 - plateau) * e1 / d
            Q = (
                plateau * y
                + (phi0 - plateau) * d * (1 - e0)
                + (phi1 - plateau) * d * (e1 - math.exp(-W / d))
            )
            return np.stack([phi, dphi, Q, np.full_like(y, P)])

        return guess

    # ------------------------------------------------------------------ u(y)
    def velocity_problem(
        self,
        coefficient: Callable[[Array], Array],
        member: VelocityMember,
    ) -> BoundaryValueProblem:
        """The linear velocity problem ``u''' = lambda(y) u'`` with its wall conditions.

        States ``(u, u', u'')``.  ``coefficient(y)`` returns ``lambda(y) =
        (p_c - (mu_w/mu) p_c(0)) / (ell^2 Pi)`` (see :meth:`velocity_coefficient`).

        ``member`` picks the conditions besides slip (3.2a) at the moving wall:
        ``"base"`` the non-shearing base (3.3) at ``y_b`` (gravity);
        ``"moving_wall_band"`` slip at ``y = W`` and ``u'(W) = 0``;
        ``"stationary_wall_band"`` slip at ``y = W`` and ``u'(0) = 0``.
        """
        K, L = self.slip, self.extent

        def rhs(y: Array, z: Array) -> Array:
            return np.stack([z[1], z[2], coefficient(y) * z[1]])

        def jac(y: Array, z: Array) -> Array:
            J = np.zeros((3, 3, y.size))
            J[0, 1] = J[1, 2] = 1.0
            J[2, 1] = coefficient(y)
            return J

        ga = np.zeros((3, 3))
        gb = np.zeros((3, 3))
        ga[0, 0], ga[0, 1] = 1.0, -K  # u(0) - u_w = +K u'(0)   (n_y = +1)
        if member == "base":
            gb[1, 0] = 1.0  # u(y_b) = 0
            gb[2, 1] = 1.0  # u'(y_b) = 0
        elif member in ("moving_wall_band", "stationary_wall_band"):
            gb[1, 0], gb[1, 1] = 1.0, K  # u(W) - 0 = -K u'(W)     (n_y = -1)
            if member == "moving_wall_band":
                gb[2, 1] = 1.0
            else:
                ga[2, 1] = 1.0
        else:
            raise ValueError(f"unknown velocity member {member!r}")
        offset = np.array([-1.0, 0.0, 0.0])

        def bc(za: Array, zb: Array) -> Array:
            return ga @ za + gb @ zb + offset

        return BoundaryValueProblem(
            names=("u", "du", "d2u"),
            domain=(0.0, L),
            rhs=rhs,
            rhs_jacobian=jac,
            conditions=bc,
            conditions_jacobian=lambda za, zb: (ga, gb),
            linear=True,
        )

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
