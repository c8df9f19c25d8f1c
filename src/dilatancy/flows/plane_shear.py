"""Steady, fully developed plane Couette flow (section 3 of Dsouza & Nott 2020).

Geometry: the moving wall is at ``y = 0`` (velocity ``u_w`` along x), the stationary
wall at ``y = W``; gravity, when present, points to +y.  Units: lengths in ``d_p``,
velocities in ``u_w``, stresses in ``rho_p g d_p`` (any consistent unit without gravity).

With ``u = (u(y), 0, 0)``, ``div u = 0`` and ``p = p_c``; the balances (3.1) give a
uniform shear stress ``sigma_yx = tau`` and ``dp_c/dy = phi``.  With ``u' < 0`` the
x-balance integrates to a linear equation for the velocity once ``phi`` is known,

    ell^2 Pi(phi) u''' = (p_c + tau/mu) u',          tau/mu = -(mu_w/mu) p_c(0),

(the friction condition (3.2b) at the moving wall fixes ``tau``), and (2.9b) gives the
volume-fraction equation ``p_c = Pi(phi) - ell^2 Pi'(phi) phi''``.  This module states
the flow: its coordinate, walls and their conditions, and the balances; the rheology
(:class:`~dilatancy.rheology.dsouza_nott.DsouzaNott`) states the reduced equations and
:mod:`dilatancy.flows.steady_shear` solves them in stages.  With ``s = u'`` the velocity
equation is the second-order linear ``s'' = lambda(y) s``; the volume fraction obeys
(2.9b) with ``lap phi = phi''``.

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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import DegenerateProblemError, MissingParameterError, ParameterError, named
from dilatancy.flows.base import UNIFORM_PRESSURE, FlowCase, rheology_of
from dilatancy.flows.geometry import PLANAR
from dilatancy.flows.registry import Fitting, Flow, RateModels
from dilatancy.parameters import RHEOLOGY_OPTIONS
from dilatancy.rheology.closures import CriticalStateClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.rheology.walls import check_friction_ratio, check_slip, wall_shear_stress_over_mu
from dilatancy.solution import PlaneShearSolution
from dilatancy.solvers.collocation import CollocationSolution, FieldSolution
from dilatancy.solvers.problem import Condition, EndValue, Integral, LocalValues
from dilatancy.validation import finite, width

__all__ = ["PlaneShear"]

Array = NDArray[np.float64]
Field = Callable[[Array], Array]

#: Gap over ell beyond which the volume fraction's wall layers may not be resolved (the
#: message of a failed solve says so).
WIDE_GAP = 1000.0
#: 101 uniform points on [0, 1]: the trapezoidal rule of the starting pressure.
_UNIT_POINTS = np.linspace(0.0, 1.0, 101)


@dataclass(frozen=True, init=False)
class PlaneShear(FlowCase):
    """Steady plane shear: the flow (gap, walls, gravity) and its rheology, validated.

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
    ell : float, optional
        Non-local length ``ell`` in ``d_p``, > 0 (default 10): sets that of ``rheology``.
    base_phi : float or None
        ``phi_1``, the volume fraction at the stationary wall (3.4d), no-gravity case.
    mean_phi : float or None
        ``phi_bar``, the mean volume fraction (3.4a), no-gravity case: it or
        ``normal_stress`` is required there.
    mid_velocity : float or None
        ``u(W/2)/u_w``: selects the member of the no-gravity velocity family.  Default
        0.5 (the antisymmetric member) when ``base_phi == wall_phi``; required otherwise.
    gravity : bool
        Gravity along +y, with the normal stress ``normal_stress`` on the moving wall.
    normal_stress : float or None
        ``N`` in ``rho_p g d_p``, > 0: required with gravity; without gravity the other
        volume-fraction condition of (3.4), ``p_c = N`` instead of the mean (the steady
        state of a stress-controlled cell), in the unit of ``Pi``.
    base_at : float or None
        ``y_b`` in ``d_p``, in (0, W]: where the non-shearing base conditions (3.3),
        (3.4e) are imposed (gravity case, default ``W``); the material below is rigid.
    constant_phi : bool, optional
        Hold ``phi`` uniform (the incompressible comparison of figure 2b): ``phi``
        equals ``mean_phi`` without gravity and ``wall_phi`` with gravity; under gravity
        ``p_c`` follows from the balance alone.  Sets that of ``rheology``.
    closure : CriticalStateClosure, optional
        ``Pi(phi)`` (default :class:`NottJackson1992` (3.5)): sets that of ``rheology``.
    rheology : DsouzaNott, optional
        The rheology; ``ell``, ``closure`` and ``constant_phi``, where given, override its
        own.  ``case.ell``, ``case.closure`` and ``case.constant_phi`` read it.
    """

    gap: float
    slip: float
    friction_ratio: float
    wall_phi: float | None
    base_phi: float | None
    mean_phi: float | None
    mid_velocity: float | None
    gravity: bool
    normal_stress: float | None
    base_at: float | None
    rheology: DsouzaNott

    geometry = PLANAR
    #: End values ``(s(0), s(L))`` of the shear-rate shape for the band at the moving
    #: wall (and the gravity base) and for the band at the stationary wall.
    BAND_AT_MOVING_WALL = (1.0, 0.0)
    BAND_AT_STATIONARY_WALL = (0.0, 1.0)

    def __init__(
        self,
        gap: float,
        slip: float,
        friction_ratio: float,
        wall_phi: float | None = None,
        ell: float | None = None,
        base_phi: float | None = None,
        mean_phi: float | None = None,
        mid_velocity: float | None = None,
        gravity: bool = False,
        normal_stress: float | None = None,
        base_at: float | None = None,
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
        optional = {
            "wall_phi": wall_phi,
            "base_phi": base_phi,
            "mean_phi": mean_phi,
            "mid_velocity": mid_velocity,
            "normal_stress": normal_stress,
            "base_at": base_at,
        }
        for name, value in optional.items():
            set_(self, name, None if value is None else finite(name, value))
        set_(self, "gravity", bool(gravity))
        if self.gravity:
            self._validate_gravity(self.closure)
        else:
            self._validate_no_gravity(self.closure)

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
        if self.base_at is not None:
            raise ParameterError("base_at applies only with gravity")
        if (self.mean_phi is None) == (self.normal_stress is None):
            raise ParameterError(
                "without gravity give one of mean_phi (the mean phi) and normal_stress (N on "
                "the walls): the volume-fraction condition (3.4a) or (3.4b)"
            )
        if self.mean_phi is not None:
            closure.check_volume_fraction(self.mean_phi, "mean_phi")
        elif not self.normal_stress > 0:
            raise ParameterError(f"normal_stress must be > 0 (N), got {self.normal_stress!r}")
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

    @property
    def domain(self) -> tuple[float, float]:
        """The deforming layer ``(0, extent)``."""
        return (0.0, self.extent)

    @property
    def span(self) -> tuple[float, float]:
        """The whole gap ``(0, W)`` (the fields extend rigidly below ``y_b``)."""
        return (0.0, self.gap)

    @property
    def has_family(self) -> bool:
        """Whether the velocity is a one-parameter family (no gravity)."""
        return not self.gravity

    @property
    def mid_point(self) -> float:
        """Where ``mid_velocity`` is measured: ``W/2``."""
        return self.gap / 2

    def inputs(self) -> dict[str, object]:
        """Every input as plain values (closure parameters flattened), for metadata."""
        rheology = self.rheology.inputs()
        out: dict[str, object] = {}
        for name in ("gap", "slip", "friction_ratio", "wall_phi"):
            out[name] = getattr(self, name)
        out["ell"] = rheology.pop("ell")
        for name in ("base_phi", "mean_phi", "mid_velocity", "gravity", "normal_stress", "base_at"):
            out[name] = getattr(self, name)
        out["constant_phi"] = rheology.pop("constant_phi")
        out.update(rheology)
        if self.constant_phi and not self.gravity:
            # phi is uniform at the mean (or Pi^-1(N)): the wall values are not used.
            out["wall_phi"] = out["base_phi"] = None
        return out

    # ------------------------------------------------------------------ phi(y)
    @property
    def pressure_constants(self) -> int:
        """The uniform ``P`` without gravity and with the mean given; none otherwise
        (``p_c`` is hydrostatic, or ``N``)."""
        return 0 if self.gravity or self.normal_stress is not None else 1

    def volume_fraction_conditions(self) -> tuple[Condition, ...]:
        """No gravity: ``phi(0) = phi_0``, ``phi(W) = phi_1`` (3.4c,d) and the mean (3.4a).
        Gravity: ``phi(0) = phi_0`` and ``phi'(y_b) = 0`` (3.4e)."""
        if self.gravity:
            return (
                Condition(((1.0, EndValue("phi", "a")),), self.wall_phi),
                Condition(((1.0, EndValue("phi", "b", 1)),), 0.0),
            )
        walls = (
            Condition(((1.0, EndValue("phi", "a")),), self.wall_phi),
            Condition(((1.0, EndValue("phi", "b")),), self.base_phi),
        )
        if self.normal_stress is not None:
            return walls
        return (*walls, Condition(((1.0 / self.gap, Integral("phi")),), self.mean_phi))

    def critical_pressure(
        self, x: Array, values: LocalValues, constants: Array
    ) -> tuple[Array, dict[Any, Array], Array]:
        """``p_c`` from the y-balance (3.1b): ``P`` (no gravity, shape (1,)) or
        ``N + integral_0^y phi`` (gravity, with (3.4b)), and its partials."""
        if self.gravity:
            p_c = self.normal_stress + values("phi", "integral")
            return p_c, {"integral": 1.0}, np.zeros((x.size, 0))
        if self.normal_stress is not None:
            return np.array([self.normal_stress]), {}, np.zeros((1, 0))
        # P itself (shape (1,), broadcast over the points).
        return constants[:1], {}, UNIFORM_PRESSURE

    def critical_pressure_field(self, phi: FieldSolution, constants: Array) -> Field:
        """``p_c(y)`` from a volume-fraction solution: ``P`` (no gravity) or
        ``N + integral_0^y phi`` (gravity)."""
        if self.gravity:
            N = self.normal_stress
            return lambda y: N + phi.running_integral(y)
        P = float(constants[0]) if self.normal_stress is None else self.normal_stress
        return lambda y: np.full(np.shape(y), P)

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
        if mean is None:  # p_c = N: the plateau Pi^-1(N), layers of the same shape
            plateau = float(Pi.volume_fraction(self.normal_stress))
            E = math.exp(-W / d)

            def layer_n(distance: Array) -> Array:
                return (np.exp(-distance / d) - E) / (1 - E)

            def guess_n(y: Array) -> Array:
                return plateau + (phi0 - plateau) * layer_n(y) + (phi1 - plateau) * layer_n(W - y)

            return guess_n, np.zeros(0)
        # Boundary-layer shapes e(0) = 1, e(W) = 0 (and mirrored), so that the guess takes
        # the wall values exactly and stays between them and the plateau; m their mean.
        E = math.exp(-W / d)
        m = (d * (1 - E) - W * E) / ((1 - E) * W)
        plateau = (mean - m * (phi0 + phi1)) / (1 - 2 * m)
        plateau = min(max(plateau, mean), 0.5 * (mean + Pi.phi_max))

        def layer(distance: Array) -> Array:
            return (np.exp(-distance / d) - E) / (1 - E)

        def guess(y: Array) -> Array:
            return plateau + (phi0 - plateau) * layer(y) + (phi1 - plateau) * layer(W - y)

        # P: the layer average of p_c = Pi - ell^2 Pi' phi'' (2.9b) over the guess, whose
        # curvature is (phi - plateau + E (phi0 + phi1 - 2 plateau)/(1 - E))/d^2
        # (trapezoidal rule on 101 points).
        y = W * _UNIT_POINTS
        phi = guess(y)
        curvature = (phi - plateau + E * (phi0 + phi1 - 2 * plateau) / (1 - E)) / d**2
        p_c = self.rheology.critical_state_pressure(phi, curvature)
        return guess, np.array([(p_c.sum() - 0.5 * (p_c[0] + p_c[-1])) / (p_c.size - 1)])

    def continuation(self) -> tuple[dict[str, float], dict[str, float]]:
        """Wall values of the nearly uniform state (the mean without gravity,
        ``Pi^-1(N)`` with gravity) and the requested ones."""
        if self.gravity:
            start = {"wall_phi": float(self.closure.volume_fraction(self.normal_stress))}
        elif self.normal_stress is not None:
            phi_n = float(self.closure.volume_fraction(self.normal_stress))
            start = {"wall_phi": phi_n, "base_phi": phi_n}
        else:
            start = {"wall_phi": self.mean_phi, "base_phi": self.mean_phi}
        return start, {name: getattr(self, name) for name in start}

    def volume_fraction_inputs(self) -> str:
        """The inputs that decide whether (2.9b) has a solution, for error messages."""
        if self.gravity:
            names = ("gap", "ell", "wall_phi", "normal_stress", "base_at")
        elif self.normal_stress is not None:
            names = ("gap", "ell", "wall_phi", "base_phi", "normal_stress")
        else:
            names = ("gap", "ell", "wall_phi", "base_phi", "mean_phi")
        text = ", ".join(f"{n}={getattr(self, n):g}" for n in names)
        if not self.gravity and self.mean_phi is not None and self.gap < self.ell:
            text += (
                " (with a gap much below ell a mean far from the wall values needs a "
                "strongly curved phi and a large p_c: a badly conditioned problem, "
                "outside the scale separation of the model)"
            )
        if self.gap > WIDE_GAP * self.ell:
            text += (
                f" (a gap above {WIDE_GAP:g} ell: wall layers a fraction of ell thick across "
                "the whole gap need more Chebyshev points than the solver's limit; the "
                "layers do not interact at this width, so a narrower gap gives them)"
            )
        return text

    def constant_phi_fields(self) -> tuple[Field, Field]:
        """``phi`` and ``p_c`` of constant-phi shear: ``phi = phi_bar`` and ``P = Pi(phi_bar)``
        without gravity (or ``P = N`` and ``phi = Pi^-1(N)``); ``phi = phi_0`` and
        ``p_c = N + phi_0 y`` with gravity."""
        if self.gravity:
            phi_c, N = self.wall_phi, self.normal_stress

            def p_c(y: Array) -> Array:
                return N + phi_c * np.asarray(y, dtype=float)
        else:
            if self.normal_stress is not None:
                P = self.normal_stress
                phi_c = float(self.closure.volume_fraction(P))
            else:
                phi_c = self.mean_phi
                P = float(self.closure.pressure(phi_c))

            def p_c(y: Array) -> Array:
                return np.full(np.shape(y), P)

        def phi(y: Array) -> Array:
            return np.full(np.shape(y), phi_c)

        return phi, p_c

    # ------------------------------------------------------------------ u(y)
    def shear_stress_profile(self, p_c: Field, phi: Field | None = None) -> Field:
        """``sigma_yx/mu``: uniform by the x-balance (3.1a), ``-(mu_w/mu) p_c(0)`` by the
        friction condition (3.2b) at the moving wall."""
        tau = wall_shear_stress_over_mu(self.friction_ratio, float(p_c(np.array([0.0]))[0]))
        return lambda y: np.full(np.shape(y), tau)

    @property
    def shape_end_values(self) -> tuple[tuple[float, float], ...]:
        """The shapes needed: ``(1, 0)`` (``u'(L) = 0``: the base (3.3) with gravity, the
        member with all the shear at the moving wall without), and ``(0, 1)`` without
        gravity (the other extreme)."""
        if self.gravity:
            return (self.BAND_AT_MOVING_WALL,)
        return (self.BAND_AT_MOVING_WALL, self.BAND_AT_STATIONARY_WALL)

    def velocity_from_shape(self, shape: CollocationSolution) -> tuple[float, float]:
        """``u(0)`` and the amplitude ``c`` of ``u' = c s`` from the slip conditions (3.2a);
        then ``u(y) = u(0) + c integral_0^y s``.

        Slip at the moving wall, ``u(0) = 1 + K c s(0)``, and at the far end either slip
        at ``y = W`` (``u(W) = -K c s(W)``) or ``u(y_b) = 0`` at the base; both give
        ``c (integral_0^L s + K) = -1`` because ``s`` vanishes at one end and is 1 at
        the other.
        """
        K = self.slip
        c = -1.0 / (shape.integral + K)
        return 1.0 + K * c * float(shape.w[0]), c


#: The options of plane shear: name -> (type, help).  ``bool`` marks a flag.
PLANE_SHEAR_OPTIONS: dict[str, tuple[type, str]] = {
    "gap": (float, "Couette gap W in d_p (> 0)"),
    "ell": RHEOLOGY_OPTIONS["ell"],
    "slip": (float, "slip coefficient K (>= 0)"),
    "friction_ratio": (float, "wall friction ratio mu_w/mu, in (0, 1]"),
    "wall_phi": (float, "phi at the moving wall (without gravity also the default at the other)"),
    "base_phi": (float, "phi at the stationary wall (no-gravity case)"),
    "mean_phi": (float, "mean phi over the gap (no-gravity case)"),
    "mid_velocity": (float, "u(W/2)/u_w: the member of the no-gravity family (default 0.5)"),
    "gravity": (bool, "gravity along +y, with normal_stress on the moving wall"),
    "normal_stress": (
        float,
        "normal stress N on the moving wall, rho_p g d_p (> 0); without gravity p_c = N "
        "instead of mean_phi (a stress-controlled cell)",
    ),
    "base_at": (float, "y_b in d_p where the non-shearing base sits, in (0, W] (default W)"),
    **{k: v for k, v in RHEOLOGY_OPTIONS.items() if k != "ell"},
}


def rate_loading(options: Mapping[str, Any]) -> Any:
    """The :class:`~dilatancy.flows.rate_dependent.ShearLoading` of plane shear for the
    rate-dependent models: uniform ``pressure`` without gravity; with gravity the load
    ``normal_stress`` on the moving wall plus the weight of a uniform ``phi``."""
    from dilatancy.flows.rate_dependent import ShearLoading

    if "gap" not in options:
        raise MissingParameterError("missing required option `gap`")
    speed = options["wall_speed"]
    if options.get("gravity"):
        if "pressure" in options:
            raise ParameterError(
                "pressure applies without gravity; with gravity give normal_stress"
            )
        if "normal_stress" not in options:
            raise ParameterError("normal_stress is required with gravity (N > 0, rho_p g d_p)")
        return ShearLoading.plane(
            options["gap"],
            speed,
            options["normal_stress"],
            options.get("phi", 0.6),
            options.get("slip", 0.0),
        )
    for name in ("normal_stress", "phi"):
        if name in options:
            raise ParameterError(f"{named(name)} applies only with gravity")
    return ShearLoading.plane(
        options["gap"], speed, options.get("pressure", 1.0), slip=options.get("slip", 0.0)
    )


FLOW = Flow(
    name="plane-shear",
    case=PlaneShear,
    solution=PlaneShearSolution,
    options=PLANE_SHEAR_OPTIONS,
    required=("gap", "slip", "friction_ratio"),
    flags=("gravity", "constant_phi"),
    # Without gravity the problem is degenerate (a family, MODEL.md) and the stress
    # uniform; the mass is set by the mean phi or, stress-controlled, by the load.
    fitting=Fitting(
        wall_phi=("wall_phi", "base_phi"),
        mean_phi_alternatives=("normal_stress",),
        family=True,
        uniform_stress=True,
    ),
    # Under gravity the load sets the state: one wall phi, and the constant-phi model's
    # uniform phi is its wall value.
    fitting_with_gravity=Fitting(
        wall_phi=("wall_phi",), uniform_phi="wall_phi", mean_phi_alternatives=None
    ),
    rate_models=RateModels(
        geometry=("gap", "gravity", "normal_stress"), walls=("slip",), loading=rate_loading
    ),
)
