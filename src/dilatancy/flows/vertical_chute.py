"""Fully developed flow down a vertical chute: granular material falling under gravity
between two stationary vertical walls a distance ``W`` apart.

The classic test of the Cosserat model of Mohan, Rao & Nott (2002), from which the paper's
``ell ~ 10 d_p`` comes.  Geometry: ``x`` across the channel from one wall (``x = 0``) to
the other (``x = W``), gravity and the flow along ``z``; lengths in ``d_p``, stresses in
``rho_p g d_p``.

With ``u = (0, 0, u(x))``, ``div u = 0`` and ``p = p_c``: the x-balance makes ``p_c = P``
uniform across the channel, and the z-balance ``d sigma_xz/dx = -phi`` makes the shear stress
the weight of the material between ``x`` and the axis::

    |sigma_xz(x)| = integral_x^(W/2) phi dx',     zero on the axis,

linear across the channel when phi is uniform.  Each wall carries half the weight by the
friction condition (3.2b), ``|sigma_xz(0)| = F(W/2) = (mu_w/mu) mu P`` with ``F`` the
running integral of phi.  That is what fixes ``P`` in a chute (as in Janssen's silo):
given the material friction ``mu`` (``friction``), ``P = F(W/2) / ((mu_w/mu) mu)``, a
condition on the volume fraction's integral.  Alternatively ``P`` is given by the mean
volume fraction (3.4a) or as ``N``; then the model, which needs only ``sigma/mu =
(mu_w/mu) P (1 - F(x)/F(W/2))``, implies ``mu = F(W/2) / ((mu_w/mu) P)``, reported with
the wall stress ratio ``F(W/2)/P``.  With
``s = u'`` the reduced (2.9a) is ``s'' = lambda(x) s``, ``lambda = (P - |sigma_xz|/mu) /
(ell^2 Pi(phi))``: positive, so the shear concentrates at the walls around a plug.

The flow is symmetric about the axis: it is solved on the half channel ``0 < x < W/2``
with ``phi(0) = phi_w`` (3.4c), ``phi'(W/2) = 0``, ``s(W/2) = 0`` and the slip condition
(3.2a) ``u(0) = K u'(0)``.  Rate independence leaves the velocity's magnitude free: it is
given in units of the **axis velocity** ``u(W/2)`` (the discharge per unit width, in the
same unit, is in the summary).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ParameterError
from dilatancy.flows.base import UNIFORM_PRESSURE, FlowCase, rheology_of
from dilatancy.flows.geometry import PLANAR
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.flows.registry import Fitting, Flow
from dilatancy.parameters import RHEOLOGY_OPTIONS
from dilatancy.rheology.closures import CriticalStateClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.rheology.walls import check_friction_ratio, check_slip, wall_shear_stress_over_mu
from dilatancy.solution import DESCRIPTIONS, UNITS, ShearSolution
from dilatancy.solvers.collocation import CollocationSolution, FieldSolution
from dilatancy.solvers.problem import Condition, EndValue, Integral, LocalValues
from dilatancy.validation import finite, width

__all__ = ["FLOW", "VerticalChute", "VerticalChuteSolution"]

#: The conditions that fix the uniform pressure, one of which a case gives.
PRESSURE_CONDITIONS = ("friction", "mean_phi", "normal_stress")

Array = NDArray[np.float64]
Field = Callable[[Array], Array]


@dataclass(frozen=True, init=False)
class VerticalChute(FlowCase):
    """Fully developed vertical chute flow: the channel, its walls and the rheology.

    Parameters
    ----------
    gap : float
        Channel width ``W`` in ``d_p``, > 0.
    slip : float
        Slip coefficient ``K`` of (3.2a) at both walls, >= 0.
    friction_ratio : float
        ``mu_w/mu`` of (3.2b) at both walls, in (0, 1].
    wall_phi : float or None
        ``phi`` at both walls (3.4c,d); not used with ``constant_phi``.
    ell : float, optional
        Non-local length in ``d_p`` (default 10): sets that of ``rheology``.
    friction : float or None
        The material friction ``mu`` (> 0): the walls carry the weight at their friction
        limit, ``(mu_w/mu) mu P = integral_0^(W/2) phi``, which fixes ``P``.  Exactly one
        of ``friction``, ``mean_phi`` and ``normal_stress`` is given.
    mean_phi : float or None
        ``phi_bar`` over the channel (3.4a), which fixes ``P``.
    normal_stress : float or None
        ``N = P`` on the walls in ``rho_p g d_p``, > 0.
    constant_phi : bool, optional
        Hold ``phi`` uniform at ``mean_phi`` (or ``Pi^-1(N)``): the shear stress is then
        linear across the channel.
    closure : CriticalStateClosure, optional
        ``Pi(phi)`` in ``rho_p g d_p`` (default (3.5)): sets that of ``rheology``.
    rheology : DsouzaNott, optional
        The rheology; ``ell``, ``closure`` and ``constant_phi`` override its own.
    """

    gap: float
    slip: float
    friction_ratio: float
    wall_phi: float | None
    friction: float | None
    mean_phi: float | None
    normal_stress: float | None
    rheology: DsouzaNott

    geometry = PLANAR
    #: ``s(0) = 1`` at the wall, ``s(W/2) = 0`` on the axis: the one shear-rate shape.
    SHAPE = (1.0, 0.0)
    has_family = False
    mid_velocity = None

    def __init__(
        self,
        gap: float,
        slip: float,
        friction_ratio: float,
        wall_phi: float | None = None,
        ell: float | None = None,
        friction: float | None = None,
        mean_phi: float | None = None,
        normal_stress: float | None = None,
        constant_phi: bool | None = None,
        closure: CriticalStateClosure | None = None,
        rheology: DsouzaNott | None = None,
    ) -> None:
        set_ = object.__setattr__
        set_(
            self,
            "rheology",
            rheology_of(rheology, ell=ell, closure=closure, constant_phi=constant_phi),
        )
        set_(self, "gap", width("gap", gap, "W in d_p"))
        set_(self, "slip", check_slip(slip))
        set_(self, "friction_ratio", check_friction_ratio(friction_ratio))
        for name, value in (
            ("wall_phi", wall_phi),
            ("friction", friction),
            ("mean_phi", mean_phi),
            ("normal_stress", normal_stress),
        ):
            set_(self, name, None if value is None else finite(name, value))
        given = [n for n in PRESSURE_CONDITIONS if getattr(self, n) is not None]
        if len(given) != 1:
            raise ParameterError(
                "give one of friction (mu: the walls carry the weight), mean_phi (the mean "
                f"phi) and normal_stress (N on the walls), got {', '.join(given) or 'none'}"
            )
        closure = self.closure
        if self.mean_phi is not None:
            closure.check_volume_fraction(self.mean_phi, "mean_phi")
        for name, meaning in (("friction", "mu"), ("normal_stress", "N in rho_p g d_p")):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ParameterError(f"{name} must be > 0 ({meaning}), got {value!r}")
        if not self.constant_phi:
            if self.wall_phi is None:
                raise ParameterError("wall_phi is required (unless constant_phi)")
            closure.check_volume_fraction(self.wall_phi, "wall_phi")

    # ------------------------------------------------------------------ derived
    @property
    def domain(self) -> tuple[float, float]:
        """The half channel ``(0, W/2)`` that is solved (the flow is symmetric)."""
        return (0.0, self.gap / 2)

    @property
    def span(self) -> tuple[float, float]:
        """The whole channel ``(0, W)`` the profiles cover."""
        return (0.0, self.gap)

    @property
    def mid_point(self) -> float:
        """The axis ``W/2``."""
        return self.gap / 2

    def inputs(self) -> dict[str, object]:
        """Every input as plain values (closure parameters flattened), for metadata."""
        rheology = self.rheology.inputs()
        out: dict[str, object] = {"flow": "vertical-chute"}
        for name in ("gap", "slip", "friction_ratio", "wall_phi"):
            out[name] = getattr(self, name)
        out["ell"] = rheology.pop("ell")
        for name in PRESSURE_CONDITIONS:
            out[name] = getattr(self, name)
        out["constant_phi"] = rheology.pop("constant_phi")
        out.update(rheology)
        if self.constant_phi:
            out["wall_phi"] = None  # phi is uniform: the wall value is not used
        out["velocity_unit"] = "axis velocity u(W/2)"
        return out

    # ------------------------------------------------------------------ phi(x)
    @property
    def pressure_constants(self) -> int:
        """The uniform ``P`` (from the weight or the mean); none with ``P = N``."""
        return 0 if self.normal_stress is not None else 1

    def volume_fraction_conditions(self) -> tuple[Condition, ...]:
        """``phi(0) = phi_w`` (3.4c), ``phi'(W/2) = 0`` (symmetry), and the condition on
        ``P``: the weight ``integral_0^(W/2) phi = (mu_w/mu) mu P`` or the mean (3.4a)
        ``(2/W) integral_0^(W/2) phi = phi_bar``."""
        walls = (
            Condition(((1.0, EndValue("phi", "a")),), self.wall_phi),
            Condition(((1.0, EndValue("phi", "b", 1)),), 0.0),
        )
        if self.normal_stress is not None:
            return walls
        if self.friction is not None:
            weight = Condition(
                ((1.0, Integral("phi")),), 0.0, ((-self.friction_ratio * self.friction, 0),)
            )
            return (*walls, weight)
        return (*walls, Condition(((2.0 / self.gap, Integral("phi")),), self.mean_phi))

    def uniform_state(self) -> tuple[float, float]:
        """``(phi, P)`` of the uniform state that meets this case's condition on ``P``:
        ``Pi(phi) = N``, ``phi = phi_bar``, or ``(W/2) phi = (mu_w/mu) mu Pi(phi)``."""
        closure = self.closure
        if self.normal_stress is not None:
            return float(closure.volume_fraction(self.normal_stress)), self.normal_stress
        if self.mean_phi is not None:
            return self.mean_phi, float(closure.pressure(self.mean_phi))
        from scipy.optimize import brentq

        carried = self.friction_ratio * self.friction
        half = self.gap / 2

        def excess(phi: float) -> float:  # increasing: Pi rises steeply towards phi_max
            return carried * float(closure.pressure(phi)) - half * phi

        span = closure.phi_max - closure.phi_min
        lo, hi = closure.phi_min + 1e-12 * span, closure.phi_max - 1e-12 * span
        if not excess(lo) < 0 < excess(hi):
            raise ParameterError(
                f"no uniform state carries the weight for friction={self.friction:g}, "
                f"friction_ratio={self.friction_ratio:g}, gap={self.gap:g}"
            )
        phi = float(brentq(excess, lo, hi, xtol=1e-15, rtol=1e-15))
        return phi, float(closure.pressure(phi))

    def critical_pressure(
        self, x: Array, values: LocalValues, constants: Array
    ) -> tuple[Array, dict[Any, Array], Array]:
        """``p_c = P``, uniform by the x-balance: the unknown constant or ``N``."""
        if self.normal_stress is not None:
            return np.array([self.normal_stress]), {}, np.zeros((1, 0))
        return constants[:1], {}, UNIFORM_PRESSURE

    def critical_pressure_field(self, phi: FieldSolution, constants: Array) -> Field:
        """``p_c(x) = P`` of a solved volume fraction."""
        P = float(constants[0]) if self.normal_stress is None else self.normal_stress
        return lambda x: np.full(np.shape(x), P)

    def _plane_equivalent(self, **changes: Any) -> PlaneShear:
        """Plane shear without gravity over the same width, walls and ``P`` condition:
        its volume fraction is this flow's (both have a uniform ``p_c``, symmetric walls),
        so its starting profile and continuation serve here."""
        inputs = {
            "gap": self.gap,
            "slip": self.slip,
            "friction_ratio": self.friction_ratio,
            "wall_phi": self.wall_phi,
            "mean_phi": self.mean_phi,
            "normal_stress": self.normal_stress,
            "rheology": self.rheology,
            **changes,
        }
        inputs.pop("friction", None)
        return PlaneShear(**inputs)

    def volume_fraction_guess(self) -> tuple[Field, Array]:
        """The starting profile of plane shear between the same walls (on the half); with
        ``friction`` that of the uniform state's ``P``, and ``P`` the constant."""
        if self.friction is None:
            return self._plane_equivalent().volume_fraction_guess()
        P = self.uniform_state()[1]
        guess, _ = self._plane_equivalent(friction=None, normal_stress=P).volume_fraction_guess()
        return guess, np.array([P])

    def continuation(self) -> tuple[dict[str, float], dict[str, float]]:
        """From the uniform state to the wall value."""
        return {"wall_phi": self.uniform_state()[0]}, {"wall_phi": self.wall_phi}

    def volume_fraction_inputs(self) -> str:
        """The inputs that decide whether (2.9b) has a solution, for error messages."""
        last = next(n for n in PRESSURE_CONDITIONS if getattr(self, n) is not None)
        names = ("gap", "ell", "wall_phi", "friction_ratio", last)
        return ", ".join(f"{n}={getattr(self, n):g}" for n in names)

    def constant_phi_fields(self) -> tuple[Field, Field]:
        """``phi`` and ``P`` of the uniform state (:meth:`uniform_state`)."""
        phi_c, P = self.uniform_state()
        return (lambda x: np.full(np.shape(x), phi_c)), (lambda x: np.full(np.shape(x), P))

    # ------------------------------------------------------------------ u(x)
    def shear_stress_profile(self, p_c: Field, phi: Field) -> Field:
        """``sigma/mu`` on the half channel: ``-(mu_w/mu) P (1 - F(x)/F(W/2))``, the weight
        between ``x`` and the axis (z-balance) over the friction limit (3.2b) at the wall.

        The sign is that of the reduced equations (:meth:`DsouzaNott.shear_rate_coefficient`
        takes the stress opposite to the shear rate's sign); the magnitude is what enters.
        """
        P = float(p_c(np.array([0.0]))[0])
        at_wall = wall_shear_stress_over_mu(self.friction_ratio, P)
        half = self.gap / 2
        if self.constant_phi:
            return lambda x: at_wall * (1.0 - np.asarray(x, dtype=float) / half)
        weight = float(phi.running_integral(np.array([half]))[0])
        return lambda x: at_wall * (1.0 - phi.running_integral(x) / weight)

    @property
    def shape_end_values(self) -> tuple[tuple[float, float], ...]:
        """The one shape: ``s(0) = 1``, ``s(W/2) = 0``."""
        return (self.SHAPE,)

    def velocity_from_shape(self, shape: CollocationSolution) -> tuple[float, float]:
        """``u(0)`` and ``c`` of ``u' = c s``: slip ``u(0) = K c s(0)`` (3.2a) at the wall
        at rest and the axis velocity ``u(W/2) = u(0) + c integral s = 1`` (the unit)."""
        K = self.slip
        s_wall = float(shape.w[0])
        c = 1.0 / (shape.integral + K * s_wall)
        return K * c * s_wall, c


#: Columns of the chute's profile files, in order.
CHUTE_COLUMNS = ["x", "u", "phi", "p_c", "shear_rate", "sigma_xz_over_mu"]


@dataclass(frozen=True)
class VerticalChuteSolution(ShearSolution):
    """Fully developed chute flow from :func:`dilatancy.solve_steady` (``x`` across the
    channel), the half solved mirrored onto the whole channel."""

    COLUMNS: ClassVar[list[str]] = CHUTE_COLUMNS
    UNITS: ClassVar[dict[str, str]] = {
        **UNITS,
        "x": "d_p",
        "u": "u(W/2)",
        "shear_rate": "u(W/2) / d_p",
        "sigma_xz_over_mu": "rho_p g d_p",
    }
    DESCRIPTIONS: ClassVar[dict[str, str]] = {
        **DESCRIPTIONS,
        "x": "distance from a wall across the channel",
        "u": "velocity u_z down the chute, over the axis velocity",
        "p_c": "critical-state pressure (= -sigma_xx, uniform)",
        "shear_rate": "shear rate |du/dx|",
        "sigma_xz_over_mu": "shear stress sigma_xz (the weight between x and the axis, signed "
        "as du/dx) divided by the material friction mu",
    }
    #: The keys of :meth:`summary`, in output order.
    SUMMARY: ClassVar[tuple[str, ...]] = (
        "wall_slip_velocity",
        "mean_velocity",
        "shear_decay_length",
        "phi_wall",
        "phi_centre",
        "pressure",
        "wall_stress_ratio",
        "implied_friction",
    )

    def _half(self, x: ArrayLike) -> tuple[Array, Array]:
        """``x`` checked to lie in ``[0, W]``, its mirror image in the half channel and
        the sign of ``u'`` there (+1 towards the axis from ``x = 0``)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        W = self.case.gap
        if not np.all((x >= 0) & (x <= W)):  # also refuses NaN
            raise ParameterError(f"x must be finite and in [0, {W:g}] (the channel)")
        mirrored = np.minimum(x, W - x)
        return mirrored, np.where(x <= W / 2, 1.0, -1.0)

    def fields(self, x: ArrayLike) -> dict[str, Array]:
        """Every field at ``x`` (any points in ``[0, W]``), each of shape (m,)."""
        half, sign = self._half(x)
        return {
            "x": np.atleast_1d(np.asarray(x, dtype=float)),
            "u": self.velocity(half),
            "phi": self.phi(half),
            "p_c": self.p_c(half),
            "shear_rate": np.abs(self.shear(half)),
            "sigma_xz_over_mu": -sign * self.shear_stress(half),
        }

    @property
    def weight_per_wall(self) -> float:
        """``integral_0^(W/2) phi dx``: the weight each wall carries, ``rho_p g d_p``."""
        half = self.case.gap / 2
        if self.phi_solution is None:  # constant phi
            return float(self.phi(np.array([0.0]))[0]) * half
        return float(self.phi_solution.field("phi").running_integral(np.array([half]))[0])

    def summary(self) -> dict[str, float]:
        """Scalars of the flow (velocities over the axis velocity, stresses in
        ``rho_p g d_p``).

        ``wall_slip_velocity`` ``u(0)``; ``mean_velocity`` the discharge per unit width
        over ``W``; ``shear_decay_length`` where the shear rate falls to 1/e of its wall
        value; ``phi_wall``, ``phi_centre``; ``pressure`` ``P``; ``wall_stress_ratio``
        ``|sigma_xz|/P`` at a wall (the weight per wall over ``P``, which the walls must
        mobilise); ``implied_friction`` the material ``mu`` this state needs,
        ``wall_stress_ratio / (mu_w/mu)``.
        """
        member = self.members[0]
        g = member.shape.grid
        mean = float(g.quadrature @ member.velocity(g.y)) / (self.case.gap / 2)
        P = float(self.p_c(np.array([0.0]))[0])
        ratio = self.weight_per_wall / P
        return {
            "wall_slip_velocity": float(self.velocity(np.array([0.0]))[0]),
            "mean_velocity": mean,
            "shear_decay_length": float(self._decay_length()),
            "phi_wall": float(self.phi(np.array([0.0]))[0]),
            "phi_centre": float(self.phi(np.array([self.case.gap / 2]))[0]),
            "pressure": P,
            "wall_stress_ratio": ratio,
            "implied_friction": ratio / self.case.friction_ratio,
        }


#: The options of the chute: name -> (type, help).
VERTICAL_CHUTE_OPTIONS: dict[str, tuple[type, str]] = {
    "gap": (float, "channel width W in d_p (> 0)"),
    "slip": (float, "slip coefficient K at both walls (>= 0)"),
    "friction_ratio": (float, "wall friction ratio mu_w/mu at both walls, in (0, 1]"),
    "wall_phi": (float, "phi at both walls"),
    "friction": (
        float,
        "material friction mu (> 0): the walls carry the weight at their friction limit, "
        "which sets P (or give mean_phi or normal_stress)",
    ),
    "mean_phi": (float, "mean phi across the channel, which sets P"),
    "normal_stress": (float, "P = N on the walls, rho_p g d_p (> 0)"),
    **RHEOLOGY_OPTIONS,
}

FLOW = Flow(
    name="vertical-chute",
    case=VerticalChute,
    solution=VerticalChuteSolution,
    options=VERTICAL_CHUTE_OPTIONS,
    required=("gap", "slip", "friction_ratio"),
    flags=("constant_phi",),
    fit_bounds={"friction": (0.01, 5.0)},
    # The pressure is closed by one of the weight at the walls' friction, the mean phi
    # or the wall load.
    fitting=Fitting(wall_phi=("wall_phi",), mean_phi_alternatives=("friction", "normal_stress")),
)
