"""Steady, fully developed annular (cylindrical Couette) shear, no gravity (MODEL.md s. 6).

Geometry: the inner wall ``r = R_i`` moves at ``u_w`` along ``theta``, the outer wall
``r = R_o`` is fixed; ``r`` from the axis, in ``d_p``.  The same reduction holds for a
2-D packing of discs (plane strain, closure parameters of discs) and for a 3-D annulus
uniform along the axis.  With ``u = u(r) e_theta`` and ``s = r d(u/r)/dr`` (the rate of
strain relative to rigid rotation, ``gdot = |s|``):

* the radial balance and ``p = p_c`` make ``p_c = P`` uniform, fixed by the **area**
  mean ``(2/(R_o^2 - R_i^2)) integral phi r dr = phi_bar``; (2.9b) with
  ``lap phi = phi'' + phi'/r`` and ``phi(R_i) = phi_0``, ``phi(R_o) = phi_1``;
* the azimuthal balance ``d(r^2 sigma_rtheta)/dr = 0`` gives ``|sigma_rtheta| = T/r^2``,
  friction at the moving wall ``T/R_i^2 = mu_w P``; (2.9a) with the tensor Laplacian
  ``s'' + s'/r - 4 s/r^2`` is then linear in ``s``;
* slip at both walls, ``u(R_i) - u_w = K s(R_i)`` and ``u(R_o) = -K_o s(R_o)``.

Friction at the outer wall cannot also hold (it carries less shear stress), so three
constants meet two slip conditions: the velocity is a **one-parameter family** between
the extremes ``s(R_o) = 0`` (all the shear at the inner wall; the default, where the
shear stress is largest) and ``s(R_i) = 0``, selected by the mid-gap velocity.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import MissingParameterError, ParameterError, named
from dilatancy.flows.base import UNIFORM_PRESSURE, FlowCase, rheology_of
from dilatancy.flows.geometry import CYLINDRICAL
from dilatancy.flows.registry import Fitting, Flow, RateModels
from dilatancy.parameters import RHEOLOGY_OPTIONS
from dilatancy.rheology.closures import CriticalStateClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.rheology.walls import check_friction_ratio, check_slip, wall_shear_stress_over_mu
from dilatancy.solution import AnnularShearSolution
from dilatancy.solvers.collocation import CollocationSolution, FieldSolution
from dilatancy.solvers.problem import Condition, EndValue, Integral, LocalValues
from dilatancy.validation import check_annulus, finite, length

__all__ = ["AnnularShear"]

Array = NDArray[np.float64]
Field = Callable[[Array], Array]


@dataclass(frozen=True, init=False)
class AnnularShear(FlowCase):
    """Steady annular shear: the cell (radii, walls) and its rheology, validated.

    Parameters
    ----------
    inner_radius, outer_radius : float
        ``R_i < R_o`` in ``d_p`` from the axis; the inner wall moves.
    slip : float
        Slip coefficient ``K`` at the inner wall, >= 0.
    friction_ratio : float
        ``mu_w/mu`` at the inner wall, in (0, 1].
    wall_phi : float or None
        ``phi_0 = phi(R_i)`` (not needed for constant phi).
    mean_phi : float
        ``phi_bar``, the area mean.
    outer_slip : float or None
        ``K_o`` at the outer wall, >= 0 (default: ``slip``).
    outer_phi : float or None
        ``phi_1 = phi(R_o)`` (default: ``wall_phi``).
    mid_velocity : float or None
        ``u((R_i + R_o)/2)/u_w``: selects the member of the family.  Default (None) the
        member with all the shear at the inner wall, ``s(R_o) = 0``.
    ell, closure, constant_phi, rheology
        The rheology, as for :class:`~dilatancy.PlaneShear`.
    """

    inner_radius: float
    outer_radius: float
    slip: float
    friction_ratio: float
    wall_phi: float | None
    mean_phi: float
    outer_slip: float
    outer_phi: float | None
    mid_velocity: float | None
    rheology: DsouzaNott

    geometry = CYLINDRICAL
    #: End values ``(s(R_i), s(R_o))`` of the shapes of the two extreme members.
    BAND_AT_INNER_WALL = (1.0, 0.0)
    BAND_AT_OUTER_WALL = (0.0, 1.0)

    def __init__(
        self,
        inner_radius: float,
        outer_radius: float,
        slip: float,
        friction_ratio: float,
        wall_phi: float | None = None,
        mean_phi: float | None = None,
        outer_slip: float | None = None,
        outer_phi: float | None = None,
        mid_velocity: float | None = None,
        ell: float | None = None,
        closure: CriticalStateClosure | None = None,
        constant_phi: bool | None = None,
        rheology: DsouzaNott | None = None,
    ) -> None:
        set_ = object.__setattr__
        set_(
            self,
            "rheology",
            rheology_of(rheology, ell=ell, closure=closure, constant_phi=constant_phi),
        )
        set_(self, "inner_radius", length("inner_radius", inner_radius, "R_i in d_p from the axis"))
        set_(self, "outer_radius", length("outer_radius", outer_radius, "R_o in d_p from the axis"))
        set_(self, "slip", check_slip(slip))
        set_(self, "friction_ratio", check_friction_ratio(friction_ratio))
        if mean_phi is None:
            raise ParameterError("mean_phi is required (the area mean of phi)")
        set_(self, "mean_phi", finite("mean_phi", mean_phi))
        set_(
            self,
            "outer_slip",
            self.slip if outer_slip is None else check_slip(outer_slip, "outer_slip"),
        )
        for name, value in (("wall_phi", wall_phi), ("mid_velocity", mid_velocity)):
            set_(self, name, None if value is None else finite(name, value))
        if outer_phi is None:
            outer_phi = self.wall_phi
        set_(self, "outer_phi", None if outer_phi is None else finite("outer_phi", outer_phi))
        check_annulus(self.inner_radius, self.outer_radius)
        closure = self.closure
        closure.check_volume_fraction(self.mean_phi, "mean_phi")
        if not self.constant_phi:
            if self.wall_phi is None:
                raise ParameterError("wall_phi is required (unless constant_phi)")
            closure.check_volume_fraction(self.wall_phi, "wall_phi")
            closure.check_volume_fraction(self.outer_phi, "outer_phi")

    # ------------------------------------------------------------------ derived
    @property
    def domain(self) -> tuple[float, float]:
        """``(R_i, R_o)``."""
        return (self.inner_radius, self.outer_radius)

    span = domain

    @property
    def gap(self) -> float:
        """``R_o - R_i``."""
        return self.outer_radius - self.inner_radius

    @property
    def has_family(self) -> bool:
        """The velocity is a one-parameter family."""
        return True

    @property
    def mid_point(self) -> float:
        """Where ``mid_velocity`` is measured: ``(R_i + R_o)/2``."""
        return 0.5 * (self.inner_radius + self.outer_radius)

    def replace(self, **changes: object) -> AnnularShear:
        """A copy with some parameters changed (validated again).  An outer value that
        equals the inner one (its default) follows a change of the inner one: ``slip``
        carries ``outer_slip`` along, ``wall_phi`` carries ``outer_phi``."""
        followers = {"slip": "outer_slip", "wall_phi": "outer_phi"}
        changes = dict(changes)
        for inner, outer in followers.items():
            if (
                inner in changes
                and outer not in changes
                and getattr(self, outer) == getattr(self, inner)
            ):
                changes[outer] = None
        return super().replace(**changes)

    def inputs(self) -> dict[str, object]:
        """Every input as plain values (closure parameters flattened), for metadata."""
        out: dict[str, object] = {"flow": "annular-shear"}
        for f in fields(self):
            if f.name != "rheology":
                out[f.name] = getattr(self, f.name)
        out.update(self.rheology.inputs())
        if self.constant_phi:  # phi is uniform at the mean: the wall values are not used
            out["wall_phi"] = out["outer_phi"] = None
        return out

    # ------------------------------------------------------------------ phi(r)
    @property
    def pressure_constants(self) -> int:
        """The uniform ``P``."""
        return 1

    def volume_fraction_conditions(self) -> tuple[Condition, ...]:
        """``phi(R_i) = phi_0``, ``phi(R_o) = phi_1`` and the area mean."""
        area = 0.5 * (self.outer_radius**2 - self.inner_radius**2)
        return (
            Condition(((1.0, EndValue("phi", "a")),), self.wall_phi),
            Condition(((1.0, EndValue("phi", "b")),), self.outer_phi),
            Condition(((1.0 / area, Integral("phi", self.geometry.mean_weight)),), self.mean_phi),
        )

    def critical_pressure(
        self, x: Array, values: LocalValues, constants: Array
    ) -> tuple[Array, dict[Any, Array], Array]:
        """``p_c = P`` (the radial balance), with its partials."""
        return constants[:1], {}, UNIFORM_PRESSURE  # shape (1,): broadcast

    def critical_pressure_field(self, phi: FieldSolution, constants: Array) -> Field:
        """``p_c(r) = P``."""
        P = float(constants[0])
        return lambda r: np.full(np.shape(r), P)

    def volume_fraction_guess(self) -> tuple[Callable[[Array], Array], Array]:
        """Wall layers relaxing over ``0.4 ell`` to a plateau that makes the area mean
        exact, and ``P`` the area average of (2.9b) over that profile."""
        R_i, R_o, Pi = self.inner_radius, self.outer_radius, self.closure
        G = R_o - R_i
        d = min(0.4 * self.ell, G / 4)
        E = math.exp(-G / d)
        area = 0.5 * (R_o**2 - R_i**2)
        # Layer shapes (exp(-t/d) - E)/(1 - E), t the distance from a wall: 1 there, 0 at the
        # other wall, so that the guess takes the wall values exactly.  Their area means,
        # from the integrals of exp(-(r - R_i)/d) r and exp(-(R_o - r)/d) r in closed form:
        m0 = (R_i * d * (1 - E) + d * d * (1 - E) - d * G * E) / area
        m1 = (R_o * d * (1 - E) - d * d * (1 - E) + d * G * E) / area
        m0, m1 = (m0 - E) / (1 - E), (m1 - E) / (1 - E)
        phi0, phi1, mean = self.wall_phi, self.outer_phi, self.mean_phi
        plateau = (mean - m0 * phi0 - m1 * phi1) / (1 - m0 - m1)
        plateau = min(max(plateau, mean), 0.5 * (mean + Pi.phi_max))

        def guess(r: Array) -> Array:
            e0 = (np.exp(-(r - R_i) / d) - E) / (1 - E)
            e1 = (np.exp(-(R_o - r) / d) - E) / (1 - E)
            return plateau + (phi0 - plateau) * e0 + (phi1 - plateau) * e1

        r = np.linspace(R_i, R_o, 201)
        x0, x1 = np.exp(-(r - R_i) / d) / (1 - E), np.exp(-(R_o - r) / d) / (1 - E)
        lap = (phi0 - plateau) * x0 * (1 / d**2 - 1 / (d * r)) + (phi1 - plateau) * x1 * (
            1 / d**2 + 1 / (d * r)
        )
        p_c = self.rheology.critical_state_pressure(guess(r), lap)
        weights = np.full(r.size, r[1] - r[0]) * r
        weights[[0, -1]] *= 0.5
        return guess, np.array([float(weights @ p_c / weights.sum())])

    def continuation(self) -> tuple[dict[str, float], dict[str, float]]:
        """From uniform walls at the mean to the requested wall values."""
        start = {"wall_phi": self.mean_phi, "outer_phi": self.mean_phi}
        return start, {name: getattr(self, name) for name in start}

    def volume_fraction_inputs(self) -> str:
        """The inputs that decide whether (2.9b) has a solution, for error messages."""
        names = ("inner_radius", "outer_radius", "ell", "wall_phi", "outer_phi", "mean_phi")
        return ", ".join(f"{n}={getattr(self, n):g}" for n in names)

    def constant_phi_fields(self) -> tuple[Field, Field]:
        """``phi = phi_bar`` and ``p_c = Pi(phi_bar)``."""
        phi_c = self.mean_phi
        P = float(self.closure.pressure(phi_c))
        return (lambda r: np.full(np.shape(r), phi_c)), (lambda r: np.full(np.shape(r), P))

    # ------------------------------------------------------------------ u(r)
    def shear_stress_profile(self, p_c: Field, phi: Field | None = None) -> Field:
        """``sigma_rtheta/mu = -(T/mu)/r^2`` with ``T/mu = (mu_w/mu) P R_i^2`` (friction at
        the moving wall)."""
        R_i = self.inner_radius
        wall_stress = wall_shear_stress_over_mu(self.friction_ratio, float(p_c(np.array([R_i]))[0]))
        torque = -wall_stress * R_i**2
        return lambda r: -torque / np.asarray(r, dtype=float) ** 2

    @property
    def shape_end_values(self) -> tuple[tuple[float, float], ...]:
        """``(1, 0)``: all the shear at the inner wall; ``(0, 1)``: at the outer wall."""
        return (self.BAND_AT_INNER_WALL, self.BAND_AT_OUTER_WALL)

    def velocity_from_shape(self, shape: CollocationSolution) -> tuple[float, float]:
        """``u(R_i)`` and the amplitude ``c`` of ``s = c shape`` from the slip conditions.

        With ``u/r = u(R_i)/R_i + c integral_(R_i)^r shape/r' dr'``, the slip conditions
        ``u(R_i) = 1 + K c s_i`` and ``u(R_o) = -K_o c s_o`` give
        ``c = -1 / (R_i J + K s_i + K_o s_o R_i/R_o)``, ``J = integral shape/r dr``.
        """
        R_i, R_o = self.domain
        g = shape.grid
        J = float(g.quadrature @ (shape.w / g.y))
        s_i, s_o = float(shape.w[0]), float(shape.w[-1])
        c = -1.0 / (R_i * J + self.slip * s_i + self.outer_slip * s_o * R_i / R_o)
        return 1.0 + self.slip * c * s_i, c


#: The options of annular shear (MODEL.md section 6): name -> (type, help).
ANNULAR_SHEAR_OPTIONS: dict[str, tuple[type, str]] = {
    "inner_radius": (float, "R_i in d_p from the axis (> 0); the inner wall moves at u_w"),
    "outer_radius": (float, "R_o in d_p from the axis (> R_i); the outer wall is fixed"),
    "slip": (float, "slip coefficient K at the inner wall (>= 0)"),
    "outer_slip": (float, "slip coefficient K_o at the outer wall (>= 0; default `slip`)"),
    "friction_ratio": (float, "wall friction ratio mu_w/mu at the inner wall, in (0, 1]"),
    "wall_phi": (float, "phi at the inner wall (also the default at the outer wall)"),
    "outer_phi": (float, "phi at the outer wall (default wall_phi)"),
    "mean_phi": (float, "area mean of phi over the annulus"),
    "mid_velocity": (
        float,
        "u((R_i+R_o)/2)/u_w: the member of the family (default: all the shear at the inner "
        "wall, s(R_o) = 0)",
    ),
    **RHEOLOGY_OPTIONS,
}


def annulus_extent(options: Mapping[str, Any]) -> tuple[float | None, float | None]:
    """``(R_i, R_o - R_i)`` from the options (None for what they do not give)."""
    inner, outer = options.get("inner_radius"), options.get("outer_radius")
    width = None if inner is None or outer is None else float(outer) - float(inner)
    return (None if inner is None else float(inner)), width


def rate_loading(options: Mapping[str, Any]) -> Any:
    """The :class:`~dilatancy.flows.rate_dependent.ShearLoading` of annular shear for the
    rate-dependent models: a uniform ``pressure`` and ``slip``, ``outer_slip`` (3.2a)."""
    from dilatancy.flows.rate_dependent import ShearLoading

    for name in ("inner_radius", "outer_radius"):
        if name not in options:
            raise MissingParameterError(f"missing required option {named(name)}")
    return ShearLoading.annular(
        options["inner_radius"],
        options["outer_radius"],
        options["wall_speed"],
        options.get("pressure", 1.0),
        options.get("slip", 0.0),
        options.get("outer_slip", 0.0),
    )


FLOW = Flow(
    name="annular-shear",
    case=AnnularShear,
    solution=AnnularShearSolution,
    options=ANNULAR_SHEAR_OPTIONS,
    required=("inner_radius", "outer_radius", "slip", "friction_ratio", "mean_phi"),
    flags=("constant_phi",),
    extent=annulus_extent,
    curved=True,
    fitting=Fitting(
        wall_phi=("wall_phi", "outer_phi"),
        requires={
            "outer_slip": (
                "mid_velocity",
                "the default member (all the shear at the inner wall) has s(R_o) = 0, so "
                "the outer slip has no effect",
            )
        },
    ),
    rate_models=RateModels(
        geometry=("inner_radius", "outer_radius"),
        walls=("slip", "outer_slip"),
        loading=rate_loading,
    ),
)
