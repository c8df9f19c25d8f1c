"""Inputs of a DEM plane-shear simulation, their defaults, the derived contact parameters,
and the presets ``smoke``, ``quick`` and ``paper``.

Units: lengths in ``d_p`` (the mean particle diameter), density ``rho_p = 1``, and
stresses in a working pressure unit: ``rho_p g d_p`` with gravity (``g = 1``), the chosen
``working_pressure`` (default 1) without.  Time is then in ``d_p sqrt(rho_p / p)``.

Conventions (they matter near phi = 0.6, where the packing jams):

* a wall is one layer of spheres of diameter ``d_w`` on a square lattice of spacing ``d_w``
  (touching neighbours) in the x-z plane; its **wall plane** is the plane tangent to the
  wall spheres on the side of the medium (sphere centres +- d_w/2);
* the gap ``W`` is the distance between the two wall planes, and ``y`` runs from the
  moving (top) wall plane into the medium, as in the continuum model;
* the mean volume fraction is the particle volume between the two wall planes (each
  sphere counted by the part of its volume inside) divided by ``L D W``.  The number of
  particles is set from the requested mean; the realised mean (particles nestle into the
  dimples of the wall lattice) is measured and reported.

Contacts: Hertz-Mindlin with history (LAMMPS ``gran/hertz/history``), friction
coefficient 0.5, restitution 0.7 (at the working overlap), ``K_t = 2 K_n / 7``,
``gamma_t = gamma_n / 2``.  ``K_n`` is chosen so that a contact carrying ``p d_p^2`` at
the working pressure overlaps by ``overlap`` (default 0.5 % of ``d_p``), and the time step
is 1/50 of the contact time there (at most 1/40 is required).

Rolling resistance (``rolling_friction`` ``mu_r`` > 0, default 0): a contact torque that
resists the relative rolling of two spheres, capped at ``mu_r R_eff |F_n|``
(:func:`rolling_parameters`).  With ``mu_r = 0`` the decks keep ``gran/hertz/history``;
with ``mu_r > 0`` they use ``pair_style granular`` with the same normal, tangential and
damping law (:func:`dilatancy.dem.deck.pair_style`) plus ``rolling sds``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, TypeVar

from dilatancy.errors import ParameterError
from dilatancy.rheology.inertia import shear_rate_at_inertia_number

__all__ = [
    "OPTION_HELP",
    "PRESETS",
    "DemPlaneShear",
    "contact_parameters",
    "preset",
    "rolling_parameters",
]

T = TypeVar("T")

#: Particle diameters (in d_p) and their number fractions (figure 1 of the paper).
DIAMETERS = (0.9, 1.0, 1.1)
NUMBER_FRACTIONS = (0.3, 0.4, 0.3)
#: Mean particle volume, pi/6 <d^3>.
MEAN_VOLUME = math.pi / 6 * sum(f * d**3 for d, f in zip(DIAMETERS, NUMBER_FRACTIONS, strict=True))
#: 2-D discs: a bidisperse mixture of diameter ratio 1.4, equal numbers, mean diameter d_p
#: (the usual mixture that keeps discs from crystallising: O'Hern, Silbert, Liu & Nagel,
#: Phys. Rev. E 68, 011306, 2003; a monodisperse 2-D packing orders hexagonally).
DISC_DIAMETERS = (5.0 / 6.0, 7.0 / 6.0)
DISC_NUMBER_FRACTIONS = (0.5, 0.5)


def particle_set(dimension: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(diameters, number fractions) of the flowing particles: the discs of 2-D runs or
    the spheres of 3-D ones."""
    if dimension == 2:
        return DISC_DIAMETERS, DISC_NUMBER_FRACTIONS
    return DIAMETERS, NUMBER_FRACTIONS


#: Effective mass of a contact of two unit particles of unit density: spheres (3-D) and
#: discs of unit areal density (2-D, ``set density/disc``).
EFFECTIVE_MASS = {3: math.pi / 12, 2: math.pi / 8}


def contact_parameters(
    pressure: float, overlap: float, restitution: float, dimension: int = 3
) -> dict[str, float]:
    """Contact parameters of ``pair_style gran/hertz/history`` and the time step.

    ``K_n``: a contact of two unit particles (``R_eff = 1/4``) carrying ``pressure d_p^2``
    (3-D; ``pressure d_p``, a force per length, in 2-D: numerically the same with
    ``d_p = 1``) overlaps by ``overlap``: ``K_n sqrt(R_eff) delta^(3/2) = p``.  Linearised
    there (stiffness ``k = 1.5 K_n sqrt(R_eff delta)``, mass ``m_eff``
    (:data:`EFFECTIVE_MASS`: pi/12 for spheres, pi/8 for discs)), the damping
    ``gamma_n`` gives the restitution ``e = exp(-pi zeta / sqrt(1 - zeta^2))``, and the
    contact time is ``t_c = pi / sqrt(k/m_eff - (c/2m_eff)^2)``; the time step is
    ``t_c / 50``.

    Parameters
    ----------
    pressure : float
        The working pressure (stress unit), > 0.
    overlap : float
        Target overlap / d_p at that pressure.
    restitution : float
        Normal restitution coefficient at that overlap, in (0, 1).
    dimension : int
        3 (spheres) or 2 (discs).

    Returns
    -------
    dict
        ``kn``, ``kt``, ``gamma_n``, ``gamma_t``, ``contact_time``, ``timestep``.
    """
    r_eff, m_eff, delta, p = 0.25, EFFECTIVE_MASS[dimension], overlap, pressure
    kn = p / (math.sqrt(r_eff) * delta**1.5)
    k = 1.5 * kn * math.sqrt(r_eff * delta)
    log_e = math.log(restitution)
    zeta = -log_e / math.sqrt(math.pi**2 + log_e**2)
    c = 2 * zeta * math.sqrt(m_eff * k)  # c = m_eff gamma_n sqrt(R_eff delta)
    gamma_n = c / (m_eff * math.sqrt(r_eff * delta))
    t_c = math.pi / math.sqrt(k / m_eff - (c / (2 * m_eff)) ** 2)
    return {
        "kn": kn,
        "kt": 2.0 / 7.0 * kn,
        "gamma_n": gamma_n,
        "gamma_t": 0.5 * gamma_n,
        "contact_time": t_c,
        "timestep": t_c / 50.0,
    }


def rolling_parameters(
    contact: dict[str, float], overlap: float, rolling_friction: float, dimension: int = 3
) -> dict[str, float] | None:
    """Coefficients of LAMMPS ``rolling sds k_roll gamma_roll mu_roll``, or None for
    ``rolling_friction = 0`` (no rolling resistance).

    The rolling model (Luding, Granular Matter 10, 235, 2008; LAMMPS ``pair_style
    granular``) is a spring-dashpot-slider on the rolling displacement ``xi_r`` (the time
    integral of ``v_r = R_eff (omega_i - omega_j) x n``): a pseudo-force ``F_r = k_roll
    xi_r + gamma_roll v_r``, capped at ``mu_roll |F_n|``, exerts the torque ``R_eff n x
    F_r``.  So the largest rolling torque is ``mu_r R_eff |F_n|`` (``R_eff = d/4`` for two
    equal spheres).  Its spring and dashpot are a choice, taken equal to the tangential
    ones of the contact law at the working overlap (``k_roll = k_t``, ``gamma_roll =
    gamma_t``; the LAMMPS examples give them the tangential ones' order of magnitude):
    ``gran/hertz/history`` scales its
    tangential spring ``K_t`` and damping ``gamma_t`` by the contact radius ``a =
    sqrt(R_eff delta)`` (and the damping by ``m_eff``), while the rolling spring and
    dashpot are linear, so ``k_roll = K_t a_w`` (force/length) and ``gamma_roll = m_eff
    gamma_t a_w`` (mass/time), with ``a_w = sqrt(R_eff overlap)`` of two unit particles at
    the working overlap.  In steady shear the torque mostly sits at its cap, which ``mu_r``
    alone sets; the spring only sets the small elastic rotation before a contact rolls.

    Parameters
    ----------
    contact : dict
        The contact law (:func:`contact_parameters`).
    overlap : float
        The working overlap / d_p the contact law was built for.
    rolling_friction : float
        ``mu_r`` >= 0 (dimensionless).
    dimension : int
        3 (spheres) or 2 (discs): the effective mass of :data:`EFFECTIVE_MASS`.

    Returns
    -------
    dict or None
        ``k_roll``, ``gamma_roll``, ``mu_roll``; None when ``rolling_friction`` is 0.
    """
    if rolling_friction == 0:
        return None
    a_w = math.sqrt(0.25 * overlap)
    return {
        "k_roll": contact["kt"] * a_w,
        "gamma_roll": EFFECTIVE_MASS[dimension] * contact["gamma_t"] * a_w,
        "mu_roll": float(rolling_friction),
    }


def check_rolling_friction(config: Any) -> None:
    """``rolling_friction`` a finite number in [0, 1] (the torque cap over ``R_eff
    |F_n|``), or a :class:`ParameterError`."""
    value = config.rolling_friction
    if not (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and 0 <= value <= 1
    ):
        raise ParameterError(f"rolling_friction must be in [0, 1], got {value!r}")


def check_positive(config: Any, names: tuple[str, ...]) -> None:
    """Each input of ``names`` is a finite number > 0, or a :class:`ParameterError`."""
    for name in names:
        value = getattr(config, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")


def check_strain_steady_and_seed(config: Any) -> None:
    """``strain_steady`` finite and >= 0 (it bounds the run), ``seed`` an integer >= 0
    (numpy's generator of the initial packing takes no negative seed)."""
    value = config.strain_steady
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ParameterError(f"strain_steady must be a finite number >= 0, got {value!r}")
    seed = config.seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")


def check_run_inputs(config: Any) -> None:
    """The checks every sheared-wall DEM run shares: contact law, strain schedule,
    sampling, rate (``friction``, ``restitution``, ``overlap``, ``strain_steady``,
    ``seed``, ``samples_per_strain``, ``blocks``, ``inertia_number``)."""
    check_strain_steady_and_seed(config)
    if not config.inertia_number < 0.5:
        # Dense flow: above, the layer is no longer the quasi-static one (the calibration
        # has the same bound).
        raise ParameterError(
            f"inertia_number must be in (0, 0.5) (dense flow), got {config.inertia_number!r}"
        )
    if not 0 <= config.friction <= 10:
        raise ParameterError(f"friction must be in [0, 10], got {config.friction!r}")
    check_rolling_friction(config)
    if not 0 < config.restitution < 1:
        raise ParameterError(f"restitution must be in (0, 1), got {config.restitution!r}")
    if config.overlap >= 0.05:
        raise ParameterError(f"overlap must be < 0.05 (d_p), got {config.overlap!r}")
    samples = config.samples_per_strain
    if int(samples) != samples or samples < 2:
        raise ParameterError("samples_per_strain must be an integer >= 2")
    if int(config.blocks) != config.blocks or config.blocks < 2:
        raise ParameterError("blocks must be an integer >= 2")


class SegmentedShearRun:
    """The time schedule of a DEM run sheared between walls, in segments with samples.

    Needs ``shear_rate`` (the nominal one, 1/time), ``contact`` (with ``timestep``),
    ``samples_per_strain`` and ``strain_segment`` of the dataclass it is mixed into.
    """

    shear_rate: float
    contact: dict[str, float]
    samples_per_strain: int
    strain_segment: float

    @property
    def steps_per_strain(self) -> int:
        """Time steps per unit strain ``1 / (gdot dt)``."""
        return math.ceil(1.0 / (self.shear_rate * self.contact["timestep"]))

    @property
    def sample_interval(self) -> int:
        """Steps between profile samples."""
        return max(1, self.steps_per_strain // int(self.samples_per_strain))

    @property
    def segment_steps(self) -> int:
        """Steps per segment (a multiple of the sample interval)."""
        per = max(1, round(self.strain_segment * self.steps_per_strain / self.sample_interval))
        return per * self.sample_interval

    def inputs(self) -> dict[str, Any]:
        """Every input, for metadata."""
        return asdict(self)

    def replace(self: T, **changes: Any) -> T:
        """A copy with some inputs changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class DemPlaneShear(SegmentedShearRun):
    """A DEM plane-shear run.

    Parameters
    ----------
    gravity : bool
        False: case (a), fixed gap, no gravity, given ``mean_phi``.  True: case (b),
        gravity along -Y (into the medium from the top wall) and ``normal_stress`` on a
        top wall free to move in y.
    stress_controlled : bool
        Without gravity: push the top wall with ``normal_stress`` instead of fixing the
        gap (the pressure, hence I, is then imposed; ``mean_phi`` only sets the particle
        count and the initial gap).  Implied by ``gravity``.
    length, depth : float
        Periodic cell sizes ``L`` (x, the shear direction) and ``D`` (z), in d_p.
    gap : float
        ``W`` in d_p: between the wall planes (fixed gap), or the initial gap (gravity).
    mean_phi : float
        Target mean volume fraction (fixed gap), in (0.3, 0.66).
    normal_stress : float
        ``N`` on the top wall (gravity or stress-controlled), in the stress unit, > 0.
    wall_diameter : float
        ``d_w``: 1.0 (d_p) or 0.5.
    inertia_number : float
        Nominal ``I = gdot d_p sqrt(rho_p / p)`` with ``gdot = u_w / W`` and ``p`` the
        working pressure; it sets the wall speed.  The local I is measured and reported.
    working_pressure : float or None
        Pressure scale of the contact stiffness and of the nominal I.  Default: 1
        (fixed gap), ``N`` (stress-controlled), ``N + mean_phi W / 2`` (gravity: the
        mid-depth pressure).
    friction, restitution, overlap : float
        Contact friction coefficient, normal restitution, target overlap / d_p.
    rolling_friction : float
        Rolling resistance ``mu_r`` in [0, 1]: the contact torque is capped at ``mu_r
        R_eff |F_n|`` (:func:`rolling_parameters`); 0 (default): none.
    strain_steady : float
        Largest strain allowed to reach steady state before averaging starts anyway
        (the run then says it was not steady).
    strain_average : float
        Strain units averaged at steady state.
    strain_segment : float
        Strain per LAMMPS segment (a restart file after each).
    samples_per_strain : int
        Profile samples per strain unit.
    bin_width : float
        Profile bin width in d_p (2 in the paper).
    blocks : int
        Blocks for the standard errors.
    seed : int
        Random seed of the initial configuration.
    """

    gravity: bool = False
    stress_controlled: bool = False
    length: float = 60.0
    depth: float = 40.0
    gap: float = 40.0
    mean_phi: float = 0.585
    normal_stress: float = 23.0
    wall_diameter: float = 1.0
    inertia_number: float = 1e-3
    working_pressure: float | None = None
    friction: float = 0.5
    restitution: float = 0.7
    overlap: float = 0.005
    rolling_friction: float = 0.0
    strain_steady: float = 10.0
    strain_average: float = 10.0
    strain_segment: float = 1.0
    samples_per_strain: int = 20
    bin_width: float = 2.0
    blocks: int = 5
    seed: int = 20200217

    def __post_init__(self) -> None:
        positive = (
            "length",
            "depth",
            "gap",
            "normal_stress",
            "inertia_number",
            "overlap",
            "strain_average",
            "strain_segment",
            "bin_width",
        )
        check_positive(self, positive)
        check_run_inputs(self)
        if not 0.3 < self.mean_phi < 0.66:
            raise ParameterError(f"mean_phi must be in (0.3, 0.66), got {self.mean_phi!r}")
        if self.wall_diameter not in (0.5, 1.0):
            raise ParameterError(
                f"wall_diameter must be 1.0 or 0.5 (d_p), got {self.wall_diameter!r}"
            )
        if self.working_pressure is not None and not self.working_pressure > 0:
            raise ParameterError(f"working_pressure must be > 0, got {self.working_pressure!r}")
        for name, size in (("length", self.length), ("depth", self.depth)):
            if abs(size / self.wall_diameter - round(size / self.wall_diameter)) > 1e-9:
                raise ParameterError(
                    f"{name} must be a multiple of wall_diameter (the wall lattice is periodic)"
                )
        if self.bin_width > self.gap / 2:
            raise ParameterError(
                f"bin_width must be at most half the gap ({self.gap / 2:g} d_p), got "
                f"{self.bin_width!r}"
            )

    # ------------------------------------------------------------ derived values
    @property
    def normal_stress_wall(self) -> bool:
        """Whether the top wall is pushed by ``normal_stress`` (free in y)."""
        return self.gravity or self.stress_controlled

    @property
    def pressure(self) -> float:
        """The working pressure (stress unit)."""
        if self.working_pressure is not None:
            return float(self.working_pressure)
        if self.gravity:
            return self.normal_stress + self.mean_phi * self.gap / 2
        if self.stress_controlled:
            return self.normal_stress
        return 1.0

    @property
    def particles(self) -> int:
        """Number of flowing particles: ``mean_phi L D W / <V>``."""
        return round(self.mean_phi * self.length * self.depth * self.gap / MEAN_VOLUME)

    @property
    def wall_atoms(self) -> int:
        """Spheres in one wall."""
        return round(self.length / self.wall_diameter) * round(self.depth / self.wall_diameter)

    @property
    def shear_rate(self) -> float:
        """Nominal ``gdot = I sqrt(p / rho_p) / d_p``."""
        return float(shear_rate_at_inertia_number(self.inertia_number, self.pressure))

    @property
    def wall_speed(self) -> float:
        """``u_w = gdot W``."""
        return self.shear_rate * self.gap

    @property
    def contact(self) -> dict[str, float]:
        """Contact parameters of ``pair_style gran/hertz/history`` and the time step
        (:func:`contact_parameters` at the working pressure)."""
        return contact_parameters(self.pressure, self.overlap, self.restitution)

    @property
    def rolling(self) -> dict[str, float] | None:
        """The rolling resistance (:func:`rolling_parameters`), None without."""
        return rolling_parameters(self.contact, self.overlap, self.rolling_friction)


#: The help of ``rolling_friction`` (every DEM run).
ROLLING_HELP = "rolling resistance mu_r in [0, 1]: torque cap mu_r R_eff F_n (default 0: none)"

#: One-line help per input, for the command line.
OPTION_HELP: dict[str, str] = {
    "gravity": "case (b): gravity, normal stress on a top wall free in y (default: fixed gap)",
    "stress_controlled": "no gravity, but the top wall pushed by normal_stress (imposes p and I)",
    "length": "periodic cell length L along the shear, d_p",
    "depth": "periodic cell depth D (vorticity direction), d_p",
    "gap": "W between the wall planes (initial W with gravity), d_p",
    "mean_phi": "target mean volume fraction between the wall planes",
    "normal_stress": "N on the top wall: with `gravity` (rho_p g d_p) or "
    "stress_controlled (the working pressure's unit)",
    "wall_diameter": "wall sphere diameter d_w: 1 or 0.5 (d_p)",
    "inertia_number": "nominal I = (u_w/W) d_p sqrt(rho_p/p); the local I is measured",
    "working_pressure": "pressure scale of stiffness and nominal I (1; gravity: N + phi W/2)",
    "friction": "contact friction coefficient (default 0.5)",
    "restitution": "normal restitution coefficient (default 0.7)",
    "overlap": "target overlap / d_p at the working pressure (default 0.005)",
    "rolling_friction": ROLLING_HELP,
    "strain_steady": "most strain allowed to reach steady state",
    "strain_average": "strain units averaged at steady state",
    "strain_segment": "strain per LAMMPS segment (a restart file after each)",
    "samples_per_strain": "profile samples per strain unit",
    "bin_width": "profile bin width, d_p (default 2)",
    "blocks": "blocks for the standard errors",
    "seed": "random seed of the initial packing",
}

PRESETS: dict[str, dict[str, Any]] = {
    # Tests the pipeline, not the physics: a tiny cell sheared fast for a few strain units.
    "smoke": {
        "length": 4.0,
        "depth": 4.0,
        "gap": 8.0,
        "inertia_number": 0.05,
        "overlap": 0.01,
        "strain_steady": 0.5,
        "strain_average": 1.0,
        "strain_segment": 0.5,
        "samples_per_strain": 10,
        "blocks": 2,
    },
    # L = D = 10, W = 40: dilated wall layers and the velocity profile in < 30 min on 2 cores.
    "quick": {
        "length": 10.0,
        "depth": 10.0,
        "gap": 40.0,
        "inertia_number": 4e-3,
        "strain_steady": 6.0,
        "strain_average": 10.0,
        "strain_segment": 1.0,
        "samples_per_strain": 20,
        "blocks": 5,
    },
    # The cell of the paper (60 x 40 x 40, I = 1e-3): for a cluster.
    "paper": {
        "length": 60.0,
        "depth": 40.0,
        "gap": 40.0,
        "inertia_number": 1e-3,
        "strain_steady": 10.0,
        "strain_average": 10.0,
        "strain_segment": 1.0,
        "samples_per_strain": 20,
        "blocks": 10,
    },
}


def from_preset(
    kind: type[T], presets: dict[str, dict[str, Any]], name: str, what: str, **overrides: Any
) -> T:
    """``kind`` built from the preset ``name`` with ``overrides`` (fields of ``kind``);
    ``what`` names the options in the error for an unknown one."""
    if name not in presets:
        raise ParameterError(f"preset must be one of {', '.join(presets)}, got {name!r}")
    known = {f.name for f in fields(kind)}
    for key in overrides:
        if key not in known:
            raise ParameterError(f"unknown {what} option {key!r}")
    return kind(**{**presets[name], **overrides})


def preset(name: str, **overrides: Any) -> DemPlaneShear:
    """A preset with overrides (any :class:`DemPlaneShear` field)."""
    return from_preset(DemPlaneShear, PRESETS, name, "DEM", **overrides)
