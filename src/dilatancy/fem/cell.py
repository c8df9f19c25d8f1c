"""The cylindrical Couette cell (MODEL.md section 10): geometry, walls, load and rheology.

Geometry: the meridional half-plane ``R_i < r < R_o``, ``0 < z < H`` (fill height), ``r``
from the axis and ``z`` up from the base, both in ``d_p``.  The inner cylinder turns at
``u_w`` (along ``e_theta``), the outer cylinder and the base are fixed; gravity, when on,
is ``-e_z`` (body force ``-phi e_z``, stresses in ``rho_p g d_p``).  The top is a lid that
carries the normal stress ``N``.  Velocities are in the unit of ``wall_velocity``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from dilatancy.errors import ParameterError
from dilatancy.flows.base import FlowCase, rheology_of
from dilatancy.flows.start_up import DEFAULT_FRICTION, DEFAULT_YIELD_EXPONENT
from dilatancy.parameters import RHEOLOGY_OPTIONS
from dilatancy.rheology.closures import CriticalStateClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott, bulk_plastic_modulus
from dilatancy.rheology.walls import check_friction_ratio, check_slip
from dilatancy.validation import check_annulus, finite, length

__all__ = ["BASES", "COUETTE_CELL_OPTIONS", "TOPS", "CouetteCell"]

#: The base conditions: ``"rigid"`` (3.3): ``u = 0`` and ``d_n u = 0``; ``"frictionless"``:
#: ``u_z = 0``, no shear traction, natural higher-order fluxes.
BASES = ("rigid", "frictionless")
#: The top conditions: ``"lid"``: ``u_z = 0``, frictionless, mean ``-sigma_zz = N``;
#: ``"free-surface"``: the same to first order, with the elevation as an output.
TOPS = ("lid", "free-surface")


@dataclass(frozen=True, init=False)
class CouetteCell(FlowCase):
    """A cylindrical Couette cell: geometry, walls, load and rheology, validated.

    Parameters
    ----------
    inner_radius, outer_radius : float
        ``R_i < R_o`` in ``d_p`` from the axis; the inner cylinder turns.
    height : float
        Fill height ``H`` in ``d_p`` (base at ``z = 0``, lid at ``z = H``).
    slip : float
        Slip coefficient ``K`` of (3.2a) at the inner cylinder, >= 0.
    friction_ratio : float
        ``mu_w/mu`` of (3.2b) at the inner cylinder, in (0, 1].
    wall_phi : float or None
        ``phi_0``: phi at the inner cylinder (3.4), the shearing wall; the uniform phi with
        gravity and ``constant_phi``.
    outer_phi : float or None
        ``phi_1`` at the outer cylinder (default ``wall_phi``); no gravity, variable phi.
        With gravity and variable phi the outer cylinder has ``d_n phi = 0`` (it barely
        shears: the member ``S_rt = 0`` there), as the base and the lid.
    mean_phi : float or None
        Volume mean of phi (``(2 / (R_o^2 - R_i^2)) integral phi r dr``, phi being
        independent of z): fixes the uniform ``p_c = P`` without gravity (required there).
    normal_stress : float or None
        ``N``, the normal stress on the lid in ``rho_p g d_p`` (> 0), or the surcharge on a
        free surface (>= 0; > 0 with ``constant_phi``): required with gravity (mass then
        follows from the load, (3.4b)); not used without.
    outer_slip : float or None
        ``K_o`` at the outer cylinder (default ``slip``).  With the member ``S_rt = 0`` at
        the outer wall it does not enter: ``u_theta(R_o) = -2 K_o S_rt = 0``.
    base : {"rigid", "frictionless"}
        The base: rigid (3.3), ``u = 0`` and ``d_n u = 0``; or frictionless.
    top : {"lid", "free-surface"}
        A lid carrying ``N`` (frictionless), or a free surface under a surcharge ``N``, flat
        to first order in its elevation: a steady surface is a streamline (``u_z = 0``), it
        carries no shear traction, and its mean normal stress is ``N``, which is the lid's
        problem; the normal stress's variation along it sets the elevation
        ``h(r) = (-sigma_zz(r, H) - N) / phi(r, H)`` (its phi-weighted mean is zero: the mass
        is kept), reported by the solution.  Gravity only.
    gravity : bool
        Gravity along ``-z`` (default True).
    wall_velocity : float
        ``u_w`` of the inner cylinder, > 0 (default 1: velocities in ``u_w``).
    friction : float
        Material friction ``mu`` > 0 (default :data:`DEFAULT_FRICTION`).  Only the
        secondary flow (gravity with variable phi) depends on it: the swirl alone is
        solved for ``sigma'/mu``.
    yield_exponent : float
        ``n`` > 1 of the yield condition (2.2), setting ``mu_b = (n - 1)/(n mu)`` of (2.9c)
        (default :data:`DEFAULT_YIELD_EXPONENT`); the secondary flow only.
    ell, closure, constant_phi, rheology
        The rheology, as for :class:`~dilatancy.AnnularShear`.

    Raises
    ------
    ParameterError
        For an input outside its range (the message names it), or a combination the model
        does not define.

    Notes
    -----
    Gravity with variable phi drives the secondary (meridional) flow: the wall value
    ``phi_0`` makes phi vary with ``r``, and the curl of the weight ``phi,r e_theta`` forces
    ``u_r``, ``u_z`` (MODEL.md 10.1); :func:`~dilatancy.fem.solve_couette_cell` then solves
    the coupled system (:mod:`dilatancy.fem.meridional`).  In every other case the swirl is
    the whole flow.
    """

    inner_radius: float
    outer_radius: float
    height: float
    slip: float
    friction_ratio: float
    wall_phi: float | None
    outer_phi: float | None
    mean_phi: float | None
    normal_stress: float | None
    outer_slip: float
    base: str
    top: str
    gravity: bool
    wall_velocity: float
    friction: float
    yield_exponent: float
    rheology: DsouzaNott

    def __init__(
        self,
        inner_radius: float,
        outer_radius: float,
        height: float,
        slip: float,
        friction_ratio: float,
        wall_phi: float | None = None,
        outer_phi: float | None = None,
        mean_phi: float | None = None,
        normal_stress: float | None = None,
        outer_slip: float | None = None,
        base: str = "rigid",
        top: str = "lid",
        gravity: bool = True,
        wall_velocity: float = 1.0,
        friction: float = DEFAULT_FRICTION,
        yield_exponent: float = DEFAULT_YIELD_EXPONENT,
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
        set_(self, "inner_radius", length("inner_radius", inner_radius, "R_i in d_p"))
        set_(self, "outer_radius", length("outer_radius", outer_radius, "R_o in d_p"))
        set_(self, "height", length("height", height, "fill height H in d_p"))
        check_annulus(self.inner_radius, self.outer_radius)
        set_(self, "slip", check_slip(slip))
        set_(self, "friction_ratio", check_friction_ratio(friction_ratio))
        set_(
            self,
            "outer_slip",
            self.slip if outer_slip is None else check_slip(outer_slip, "outer_slip"),
        )
        for name, value, allowed in (("base", base, BASES), ("top", top, TOPS)):
            if value not in allowed:
                raise ParameterError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")
            set_(self, name, value)
        set_(self, "gravity", bool(gravity))
        speed = finite("wall_velocity", wall_velocity)
        if not speed > 0:
            raise ParameterError(f"wall_velocity must be > 0 (u_w), got {wall_velocity!r}")
        set_(self, "wall_velocity", speed)
        set_(self, "friction", finite("friction", friction))
        if not self.friction > 0:
            raise ParameterError(f"friction must be > 0 (mu), got {friction!r}")
        set_(self, "yield_exponent", finite("yield_exponent", yield_exponent))
        if not self.yield_exponent > 1:
            raise ParameterError(
                f"yield_exponent must be > 1 (n of the yield condition), got {yield_exponent!r}"
            )
        for name, value in (
            ("wall_phi", wall_phi),
            ("mean_phi", mean_phi),
            ("normal_stress", normal_stress),
        ):
            set_(self, name, None if value is None else finite(name, value))
        set_(
            self,
            "outer_phi",
            self.wall_phi if outer_phi is None else finite("outer_phi", outer_phi),
        )
        if self.gravity:
            self._validate_gravity()
        else:
            self._validate_no_gravity()

    def _validate_gravity(self) -> None:
        N = self.normal_stress
        if N is None:
            raise ParameterError(
                "normal_stress is required with gravity (N on the top, rho_p g d_p)"
            )
        if self.top == "free-surface" and not self.constant_phi:
            if not N >= 0:
                raise ParameterError(
                    "normal_stress must be >= 0 with a free surface (the surcharge N, "
                    f"rho_p g d_p), got {N!r}"
                )
        elif self.top == "free-surface":
            if not N > 0:
                raise ParameterError(
                    "normal_stress must be > 0 with constant_phi (p_c = N at the top: the "
                    f"swirl loses its stress there as N -> 0), got {N!r}"
                )
        elif not N > 0:
            raise ParameterError(
                "normal_stress must be > 0 on a lid (N in rho_p g d_p; an unloaded top is "
                f"top = 'free-surface', which takes N >= 0), got {N!r}"
            )
        if self.mean_phi is not None:
            raise ParameterError(
                "mean_phi applies only without gravity (with gravity the lid load N fixes the mass)"
            )
        if self.wall_phi is None:
            raise ParameterError(
                "wall_phi is required with gravity (phi_0 at the inner cylinder; the uniform "
                "phi with constant_phi)"
            )
        if self.outer_phi != self.wall_phi:
            raise ParameterError(
                "outer_phi applies only without gravity (with gravity phi is uniform, or "
                "d_n phi = 0 at the outer cylinder)"
            )
        self.closure.check_volume_fraction(self.wall_phi, "wall_phi")

    def _validate_no_gravity(self) -> None:
        if self.top == "free-surface":
            raise ParameterError("top = 'free-surface' needs gravity (its elevation is set by it)")
        if self.normal_stress is not None:
            raise ParameterError(
                "normal_stress applies only with gravity (without it mean_phi fixes p_c)"
            )
        if self.mean_phi is None:
            raise ParameterError("mean_phi is required without gravity (the volume mean of phi)")
        self.closure.check_volume_fraction(self.mean_phi, "mean_phi")
        if not self.constant_phi:
            if self.wall_phi is None:
                raise ParameterError("wall_phi is required (unless constant_phi)")
            self.closure.check_volume_fraction(self.wall_phi, "wall_phi")
            self.closure.check_volume_fraction(self.outer_phi, "outer_phi")

    # ------------------------------------------------------------------ derived
    @property
    def gap(self) -> float:
        """``R_o - R_i`` in ``d_p``."""
        return self.outer_radius - self.inner_radius

    @property
    def secondary_flow(self) -> bool:
        """Whether a meridional flow is forced: gravity with variable phi (MODEL.md 10.1)."""
        return self.gravity and not self.constant_phi

    @property
    def bulk_plastic_modulus(self) -> float:
        """``mu_b = (n - 1)/(n mu)`` of (2.9c)."""
        return bulk_plastic_modulus(self.friction, self.yield_exponent)

    @property
    def uniform_phi(self) -> float | None:
        """The uniform phi of a constant-phi cell (``mean_phi`` without gravity,
        ``wall_phi`` with it), None for variable phi."""
        if not self.constant_phi:
            return None
        return self.wall_phi if self.gravity else self.mean_phi

    def replace(self, **changes: object) -> CouetteCell:
        """A copy with some parameters changed (validated again)."""
        current = {f.name: getattr(self, f.name) for f in fields(self)}
        current.update(changes)
        return CouetteCell(**current)  # type: ignore[arg-type]

    def inputs(self) -> dict[str, object]:
        """Every input as plain values (closure parameters flattened), for metadata."""
        out: dict[str, object] = {"flow": "couette-cell"}
        for f in fields(self):
            if f.name != "rheology":
                out[f.name] = getattr(self, f.name)
        out.update(self.rheology.inputs())
        return out


#: The options of the Couette cell: name -> (type, help); ``bool`` is a flag.
COUETTE_CELL_OPTIONS: dict[str, tuple[type, str]] = {
    "inner_radius": (float, "R_i in d_p from the axis (> 0); the inner cylinder turns at u_w"),
    "outer_radius": (float, "R_o in d_p from the axis (> R_i); the outer cylinder is fixed"),
    "height": (float, "fill height H in d_p (> 0): base at z = 0, lid at z = H"),
    "slip": (float, "slip coefficient K at the inner cylinder (>= 0), (3.2a) as a strain rate"),
    "outer_slip": (
        float,
        "K_o at the outer cylinder (>= 0; default `slip`; inert with S_rt = 0 there)",
    ),
    "friction_ratio": (float, "wall friction ratio mu_w/mu at the inner cylinder, in (0, 1]"),
    "wall_phi": (
        float,
        "phi_0 at the inner cylinder (3.4); the uniform phi with gravity and constant_phi",
    ),
    "outer_phi": (
        float,
        "phi at the outer cylinder (no gravity; default wall_phi; with gravity d_n phi = 0 there)",
    ),
    "mean_phi": (float, "volume mean of phi (no gravity: fixes the uniform p_c)"),
    "normal_stress": (float, "N on the lid in rho_p g d_p (> 0; with gravity)"),
    "friction": (
        float,
        f"material friction mu (> 0; default {DEFAULT_FRICTION}); the secondary flow only",
    ),
    "yield_exponent": (
        float,
        f"n of the yield condition (> 1; default {DEFAULT_YIELD_EXPONENT}), "
        "mu_b = (n - 1)/(n mu) of (2.9c); the secondary flow only",
    ),
    "base": (str, "rigid (u = 0, d_n u = 0; default) or frictionless"),
    "top": (
        str,
        "lid (carries N, frictionless; default) or free-surface (surcharge N >= 0, flat to "
        "first order: its elevation is an output)",
    ),
    **RHEOLOGY_OPTIONS,
}
