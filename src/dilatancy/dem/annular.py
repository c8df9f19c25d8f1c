"""DEM of annular (cylindrical Couette) shear: inputs, presets and the LAMMPS input.

The particles fill the annulus between an inner wall (radius ``R_i``, rotating so that
its surface moves at ``u_w``) and a fixed outer wall (radius ``R_o``), the geometry of
the experiment of Vatsa, Fazelpour, Gautam, Daniels & Nott (J. Fluid Mech. 2025) and of
section 6 of ``MODEL.md``.  ``dimension 2``: discs in a plane (LAMMPS ``dimension 2``,
``fix enforce2d``, unit areal density), the bidisperse mixture of the 2-D calibration
(:data:`~dilatancy.dem.config.DISC_DIAMETERS`: diameters 5/6 and 7/6 in equal numbers,
O'Hern et al. 2003, which does not crystallise); ``dimension 3``: the spheres of the
plane-shear runs in an annulus periodic along the axis (``z``), no gravity.

Conventions (as in plane shear):

* each wall is a ring (3-D: a stack of rings, one per ``d_w`` along the axis) of glued
  particles of diameter ``d_w``, neighbours touching (their number rounded up, so they
  overlap slightly; wall-wall pairs are excluded from the contacts); the **wall surface**
  is the circle tangent to the wall particles on the side of the medium: the inner
  wall's centres sit at ``R_i - d_w/2``, the outer wall's at ``R_o + d_w/2``;
* ``u_w`` is the speed of the inner wall surface, ``omega R_i``;
* a smooth outer wall (``smooth_outer_wall``) is a ring of small particles
  (:data:`SMOOTH_WALL_DIAMETER`) with the same contact law: a frictional wall whose bumps
  are below 0.02 ``d_p`` for a unit particle, in place of the rough one;
* the mean phi is the particle area (volume) between the two wall surfaces over
  ``pi (R_o^2 - R_i^2)`` (times the depth); the shear strain is ``u_w t / (R_o - R_i)``
  and the nominal inertia number ``I = (u_w / (R_o - R_i)) d_p sqrt(rho_p / p)`` at the
  working pressure ``p`` (the local I, larger near the inner wall, is measured).

Atom types: the flowing particles first (2 disc or 3 sphere sizes), then the inner wall,
then the outer wall.  Preparation: the particles are placed on a loose lattice in the
annulus with their diameters shrunk, grown to full size frictionless with damping
(``fix adapt``), settled, and friction is switched on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dilatancy.dem.config import (
    ROLLING_HELP,
    SegmentedShearRun,
    check_positive,
    check_run_inputs,
    contact_parameters,
    from_preset,
    particle_set,
    rolling_parameters,
)
from dilatancy.dem.deck import data_file, pair_style, segment_loop
from dilatancy.errors import ParameterError
from dilatancy.rheology.inertia import shear_rate_at_inertia_number

__all__ = [
    "ANNULAR_OPTION_HELP",
    "ANNULAR_PRESETS",
    "SMOOTH_WALL_DIAMETER",
    "DemAnnularShear",
    "annular_preset",
    "initial_configuration",
    "segment_deck",
    "setup_deck",
    "single_run_deck",
]

#: Diameter of the particles of a smooth outer wall, d_p.
SMOOTH_WALL_DIAMETER = 0.25
FLOW_DENSITY = 1.0
WALL_DENSITY = 10.0  # as the plane-shear walls
#: Default mean phi.  Discs: the mean the stress-controlled quick run settles to under
#: ``N = p_w`` (0.831); at 0.82 the fixed annulus is barely loaded (wall stresses 0.003
#: ``p_w``, local I up to 0.2 at the inner wall).  Spheres: as dense as the plane-shear runs.
DEFAULT_MEAN_PHI = {2: 0.83, 3: 0.60}
#: The allowed range of the mean phi: (dimension) -> (lower, upper), exclusive.
MEAN_PHI_RANGE = {2: (0.5, 0.88), 3: (0.3, 0.66)}


@dataclass(frozen=True)
class DemAnnularShear(SegmentedShearRun):
    """A DEM annular-shear run (inputs; everything else is derived).

    Parameters
    ----------
    dimension : int
        2 (discs in a plane, area fractions, forces per unit length) or 3 (spheres,
        periodic along the axis).
    stress_controlled : bool
        False: the outer wall is fixed (the area, hence the mean phi, is imposed).  True:
        the outer wall is pushed radially with ``normal_stress`` (its radius follows a
        servo, :func:`_outer_wall_servo`); ``mean_phi`` then only sets the particle count
        and the starting radius, and ``outer_radius`` is the starting one.
    normal_stress : float
        ``N``, the radial stress on the outer wall with stress control (stress unit, > 0).
    inner_radius, outer_radius : float
        ``R_i`` and ``R_o``, the wall surfaces, in d_p (``R_o - R_i >= 4``).
    depth : float
        Axial period of the 3-D cell, d_p (a multiple of the wall diameters); unused in 2-D.
    mean_phi : float or None
        Target mean area (2-D) or volume (3-D) fraction between the wall surfaces.
        None: :data:`DEFAULT_MEAN_PHI` of the dimension (stored as that number, so that a
        run's ``config.json`` records what it used).
    wall_diameter : float
        ``d_w`` of the wall particles (inner wall, and the outer wall unless smooth), d_p.
    smooth_outer_wall : bool
        A smooth (small-bump, frictional) outer wall instead of a rough one.
    inertia_number : float
        Nominal ``I`` (see the module docstring); it sets the wall speed.
    working_pressure : float
        Pressure scale of the contact stiffness and of the nominal I.
    friction, restitution, overlap : float
        Contact law, as in plane shear (0.5, 0.7, 0.005).
    rolling_friction : float
        Rolling resistance ``mu_r`` in [0, 1], as in plane shear
        (:func:`~dilatancy.dem.config.rolling_parameters`); 0 (default): none.
    strain_steady, strain_average, strain_segment : float
        Strain allowed for the transient, averaged at steady state, per LAMMPS segment.
    samples_per_strain : int
        Profile samples per strain unit.
    bin_width : float
        Ring width of the profiles, d_p.
    blocks : int
        Blocks of the standard errors.
    seed : int
        Random seed of the initial packing.
    """

    dimension: int = 2
    stress_controlled: bool = False
    normal_stress: float = 1.0
    inner_radius: float = 15.0
    outer_radius: float = 40.0
    depth: float = 10.0
    mean_phi: float | None = None
    wall_diameter: float = 1.0
    smooth_outer_wall: bool = False
    inertia_number: float = 4e-3
    working_pressure: float = 1.0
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
    seed: int = 20250113

    def __post_init__(self) -> None:
        if self.dimension not in (2, 3):
            raise ParameterError(
                f"dimension must be 2 (discs) or 3 (spheres), got {self.dimension!r}"
            )
        if self.mean_phi is None:
            object.__setattr__(self, "mean_phi", DEFAULT_MEAN_PHI[self.dimension])
        positive = (
            "normal_stress",
            "inner_radius",
            "outer_radius",
            "depth",
            "wall_diameter",
            "inertia_number",
            "working_pressure",
            "overlap",
            "strain_average",
            "strain_segment",
            "bin_width",
        )
        check_positive(self, positive)
        if self.inner_radius < 2 * self.wall_diameter:
            raise ParameterError(
                f"inner_radius must be >= 2 wall diameters, got {self.inner_radius!r}"
            )
        if self.outer_radius - self.inner_radius < 4:
            raise ParameterError(
                "outer_radius - inner_radius must be >= 4 d_p, got "
                f"{self.outer_radius - self.inner_radius!r}"
            )
        if self.bin_width > self.gap / 2:
            raise ParameterError(
                f"bin_width must be at most half the gap R_o - R_i ({self.gap / 2:g} d_p), "
                f"got {self.bin_width!r}"
            )
        low, high = MEAN_PHI_RANGE[self.dimension]
        if not low < self.phi < high:
            raise ParameterError(
                f"mean_phi must be in ({low}, {high}) in {self.dimension}-D, got {self.phi!r}"
            )
        check_run_inputs(self)
        if self.dimension == 3:
            if self.depth < 2:
                raise ParameterError(f"depth must be >= 2 d_p in 3-D, got {self.depth!r}")
            for diameter in (self.wall_diameter, self.outer_wall_diameter):
                if abs(self.depth / diameter - round(self.depth / diameter)) > 1e-9:
                    raise ParameterError(
                        f"depth must be a multiple of the wall diameter {diameter!r} "
                        "(the walls are stacks of rings)"
                    )

    # ------------------------------------------------------------ derived values
    @property
    def phi(self) -> float:
        """The target mean phi (``mean_phi``, set to the default by then)."""
        return float(self.mean_phi)

    @property
    def gap(self) -> float:
        """``R_o - R_i``, d_p."""
        return self.outer_radius - self.inner_radius

    @property
    def diameters(self) -> tuple[float, ...]:
        return particle_set(self.dimension)[0]

    @property
    def number_fractions(self) -> tuple[float, ...]:
        return particle_set(self.dimension)[1]

    @property
    def flow_types(self) -> int:
        """Number of flowing particle types (types 1..n)."""
        return len(self.diameters)

    @property
    def mean_particle_size(self) -> float:
        """Mean particle area (2-D) or volume (3-D)."""
        pairs = zip(self.diameters, self.number_fractions, strict=True)
        if self.dimension == 2:
            return math.pi / 4 * sum(f * d**2 for d, f in pairs)
        return math.pi / 6 * sum(f * d**3 for d, f in pairs)

    @property
    def cell_size(self) -> float:
        """Area (2-D) or volume (3-D) between the wall surfaces."""
        area = math.pi * (self.outer_radius**2 - self.inner_radius**2)
        return area if self.dimension == 2 else area * self.depth

    @property
    def axial_length(self) -> float:
        """Length along the axis over which forces act: ``depth`` (3-D), 1 (2-D, per length)."""
        return self.depth if self.dimension == 3 else 1.0

    @property
    def particles(self) -> int:
        """Number of flowing particles."""
        return round(self.phi * self.cell_size / self.mean_particle_size)

    @property
    def outer_wall_diameter(self) -> float:
        return SMOOTH_WALL_DIAMETER if self.smooth_outer_wall else self.wall_diameter

    def wall_ring(self, inner: bool) -> tuple[float, int, int]:
        """(radius of the centres, particles per ring, rings along the axis) of a wall."""
        diameter = self.wall_diameter if inner else self.outer_wall_diameter
        radius = self.inner_radius - diameter / 2 if inner else self.outer_radius + diameter / 2
        per_ring = math.ceil(2 * math.pi * radius / diameter - 1e-9)
        rings = round(self.depth / diameter) if self.dimension == 3 else 1
        return radius, per_ring, rings

    @property
    def wall_atoms(self) -> int:
        """Particles in both walls."""
        return sum(n * k for _, n, k in (self.wall_ring(True), self.wall_ring(False)))

    @property
    def pressure(self) -> float:
        return float(self.working_pressure)

    @property
    def shear_rate(self) -> float:
        """Nominal ``gdot = u_w / (R_o - R_i) = I sqrt(p / rho_p) / d_p``."""
        return float(shear_rate_at_inertia_number(self.inertia_number, self.pressure))

    @property
    def wall_speed(self) -> float:
        """``u_w`` at the inner wall surface."""
        return self.shear_rate * self.gap

    @property
    def rotation_period(self) -> float:
        """Period of the inner wall's rotation, ``2 pi R_i / u_w``."""
        return 2 * math.pi * self.inner_radius / self.wall_speed

    @property
    def contact(self) -> dict[str, float]:
        return contact_parameters(self.pressure, self.overlap, self.restitution, self.dimension)

    @property
    def rolling(self) -> dict[str, float] | None:
        """The rolling resistance (:func:`~dilatancy.dem.config.rolling_parameters`)."""
        return rolling_parameters(self.contact, self.overlap, self.rolling_friction, self.dimension)


ANNULAR_OPTION_HELP: dict[str, str] = {
    "stress_controlled": "push the outer wall radially with normal_stress (default: fixed area)",
    "normal_stress": "N, radial stress on the outer wall with stress_controlled (default 1)",
    "dimension": "2: bidisperse discs in a plane (default); 3: spheres, periodic along the axis",
    "inner_radius": "R_i, the rotating inner wall surface, d_p",
    "outer_radius": "R_o, the fixed outer wall surface, d_p",
    "depth": "axial period of the 3-D annulus, d_p (a multiple of the wall diameter)",
    "mean_phi": "target mean area (2-D) / volume (3-D) fraction (default 0.83 / 0.60)",
    "wall_diameter": "diameter d_w of the glued wall particles, d_p (default 1)",
    "smooth_outer_wall": f"smooth frictional outer wall (particles of {SMOOTH_WALL_DIAMETER} d_p)",
    "inertia_number": "nominal I = (u_w/(R_o - R_i)) d_p sqrt(rho_p/p); the local I is measured",
    "working_pressure": "pressure scale of the contact stiffness and the nominal I (default 1)",
    "friction": "contact friction coefficient (default 0.5)",
    "restitution": "normal restitution coefficient (default 0.7)",
    "overlap": "target overlap / d_p at the working pressure (default 0.005)",
    "rolling_friction": ROLLING_HELP,
    "strain_steady": "most strain allowed to reach steady state",
    "strain_average": "strain units averaged at steady state",
    "strain_segment": "strain per LAMMPS segment (a restart file after each)",
    "samples_per_strain": "profile samples per strain unit",
    "bin_width": "ring width of the profiles, d_p (default 2; presets quick and paper: 1)",
    "blocks": "blocks for the standard errors",
    "seed": "random seed of the initial packing",
}

ANNULAR_PRESETS: dict[str, dict[str, Any]] = {
    # Tests the pipeline, not the physics: a small 2-D annulus sheared fast.
    "smoke": {
        "inner_radius": 4.0,
        "outer_radius": 10.0,
        "inertia_number": 0.05,
        "overlap": 0.01,
        "strain_steady": 0.5,
        "strain_average": 1.0,
        "strain_segment": 0.5,
        "samples_per_strain": 10,
        "bin_width": 1.0,
        "blocks": 2,
    },
    # 2-D, R_i = 15, R_o = 40 (about 4400 discs): minutes per strain unit on one core.
    "quick": {
        "inner_radius": 15.0,
        "outer_radius": 40.0,
        "inertia_number": 2e-3,
        "strain_steady": 10.0,
        "strain_average": 10.0,
        "bin_width": 1.0,
    },
    # A larger, slower cell (R_i = 20, R_o = 60, I = 1e-3): for a cluster.
    "paper": {
        "inner_radius": 20.0,
        "outer_radius": 60.0,
        "inertia_number": 1e-3,
        "strain_steady": 10.0,
        "strain_average": 20.0,
        "bin_width": 1.0,
        "blocks": 10,
    },
}


def annular_preset(name: str, **overrides: Any) -> DemAnnularShear:
    """A preset of :data:`ANNULAR_PRESETS` with overrides (any field)."""
    return from_preset(DemAnnularShear, ANNULAR_PRESETS, name, "DEM annular", **overrides)


# ---------------------------------------------------------------------- LAMMPS input
def _lattice(config: DemAnnularShear) -> tuple[np.ndarray, float]:
    """Lattice sites in the annulus (at least ``particles``) and their spacing.

    A square (2-D) or cubic (3-D) lattice, sites kept at least half a spacing inside both
    wall surfaces; the spacing shrinks by 1 % until the sites suffice.
    """
    n = config.particles
    spacing = (config.cell_size / n) ** (1 / config.dimension)
    reach = config.outer_radius
    for _ in range(200):
        m = math.ceil(reach / spacing)
        axis = (np.arange(-m, m + 1)) * spacing
        x, y = (a.ravel() for a in np.meshgrid(axis, axis))
        r = np.hypot(x, y)
        keep = (r >= config.inner_radius + spacing / 2) & (r <= config.outer_radius - spacing / 2)
        plane = np.column_stack([x[keep], y[keep]])
        if config.dimension == 2:
            sites = np.column_stack([plane, np.zeros(len(plane))])
        else:
            layers = max(1, math.floor(config.depth / spacing))
            z = (np.arange(layers) + 0.5) * config.depth / layers
            # The layers are at least one spacing apart (depth >= 2 d_p is required).
            sites = np.vstack([np.column_stack([plane, np.full(len(plane), zk)]) for zk in z])
        if len(sites) >= n:
            return sites, spacing
        spacing *= 0.99
    raise ParameterError("mean_phi too high: the particles do not fit the annulus")


def initial_scale(config: DemAnnularShear) -> float:
    """Factor by which the diameters start shrunk so that the lattice sites do not overlap."""
    _, spacing = _lattice(config)
    return min(1.0, 0.9 * spacing / max(config.diameters))


def initial_configuration(config: DemAnnularShear) -> str:
    """A LAMMPS data file: the walls and the particles on lattice sites chosen at random.

    Diameters are drawn in the exact number fractions (rounded), shuffled with ``seed``;
    the data file holds the full diameters (the preparation shrinks and regrows them).
    """
    rng = np.random.default_rng(config.seed)
    sites, spacing = _lattice(config)
    chosen = sites[rng.choice(len(sites), size=config.particles, replace=False)]
    counts = [round(f * config.particles) for f in config.number_fractions]
    counts[-1] += config.particles - sum(counts)
    kinds = np.repeat(np.arange(1, config.flow_types + 1), counts)
    rng.shuffle(kinds)
    atoms = []
    jitter = 0.02 * spacing
    for kind, (x, y, z) in zip(kinds, chosen, strict=True):
        dx, dy = rng.uniform(-jitter, jitter, 2)
        atoms.append(
            (
                int(kind),
                config.diameters[kind - 1],
                FLOW_DENSITY,
                float(x + dx),
                float(y + dy),
                float(z),
            )
        )
    inner_type, outer_type = config.flow_types + 1, config.flow_types + 2
    for wall_type, inner in ((inner_type, True), (outer_type, False)):
        radius, per_ring, rings = config.wall_ring(inner)
        diameter = config.wall_diameter if inner else config.outer_wall_diameter
        for k in range(rings):
            z = (k + 0.5) * diameter if config.dimension == 3 else 0.0
            for j in range(per_ring):
                angle = 2 * math.pi * j / per_ring
                x, y = radius * math.cos(angle), radius * math.sin(angle)
                atoms.append((wall_type, diameter, WALL_DENSITY, x, y, z))
    half = config.outer_radius + 2 * config.outer_wall_diameter + 1.0
    z_range = (0.0, config.depth) if config.dimension == 3 else (-0.5, 0.5)
    title = "dilatancy annular shear: initial configuration"
    return data_file(title, atoms, config.flow_types + 2, ((-half, half), (-half, half), z_range))


def _groups(config: DemAnnularShear) -> list[str]:
    k = config.flow_types
    return [
        f"group flow type 1:{k}",
        f"group inner type {k + 1}",
        f"group outer type {k + 2}",
        "group walls union inner outer",
    ]


def _common(config: DemAnnularShear, skin: float = 0.3) -> list[str]:
    """Settings a restart file does not carry."""
    return [
        f"neighbor {skin!r} bin",
        "neigh_modify delay 0 every 1 check yes exclude group walls walls",
        "comm_modify vel yes",
        f"timestep {config.contact['timestep']!r}",
    ]


def _integrate(config: DemAnnularShear) -> str:
    return "fix flow_integrate flow nve/sphere" + (" disc" if config.dimension == 2 else "")


def _plane(config: DemAnnularShear) -> list[str]:
    """Discs stay in the plane (defined after every fix that changes forces)."""
    return ["fix plane all enforce2d"] if config.dimension == 2 else []


def _header(config: DemAnnularShear) -> list[str]:
    return ["units lj", "atom_style sphere 1", f"dimension {config.dimension}"]


def setup_deck(config: DemAnnularShear, data_file: str, restart_out: str) -> str:
    """Grow the particles frictionless to full size, settle, switch friction on."""
    dt = config.contact["timestep"]
    rate = math.sqrt(config.pressure)
    grow = max(200, math.ceil(50.0 / rate / dt))
    settle = max(200, math.ceil(20.0 / rate / dt))
    k = config.flow_types
    density = "density/disc" if config.dimension == 2 else "density"
    lines = [
        "# dilatancy DEM annular shear: preparation",
        *_header(config),
        "boundary f f p",
        "newton off",
        f"read_data {data_file}",
        f"set type 1*{k} {density} {FLOW_DENSITY!r}",
        f"set type {k + 1}*{k + 2} {density} {WALL_DENSITY!r}",
        *_groups(config),
        # A wider skin while the diameters grow.
        *_common(config, skin=0.5),
        pair_style(config.contact, 0.0),
        _integrate(config),
        f"fix flow_damping flow viscous {0.5 * rate!r}",
        f"variable grow equal ramp({initial_scale(config)!r},1.0)",
        "fix grow flow adapt 1 atom diameter v_grow scale yes reset no",
        *_plane(config),
        "thermo 2000",
        "thermo_style custom step time ke",
        f"run {grow}",
        "unfix grow",
        f"run {settle}",
        "unfix flow_damping",
        pair_style(config.contact, config.friction, config.rolling),
        f"run {settle}",
        "reset_timestep 0",
        f"write_restart {restart_out}",
    ]
    return "\n".join(lines) + "\n"


def _motion(config: DemAnnularShear) -> list[str]:
    """The inner wall turns about the axis at ``omega = u_w / R_i``; the outer one is
    fixed (no fix integrates it, so its per-atom forces are the contact forces) or, with
    stress control, follows the servo."""
    lines = [
        f"fix inner_motion inner move rotate 0.0 0.0 0.0 0.0 0.0 1.0 {config.rotation_period!r}"
    ]
    return lines + (_outer_wall_servo(config) if config.stress_controlled else [])


#: Speed of the outer wall, in units of ``u_w`` (nominal), per unit relative stress error.
SERVO_GAIN = 0.5


def _outer_wall_radius() -> list[str]:
    """``c_outer_radius``: the mean distance of the outer wall's centres from the axis."""
    return [
        "variable ring_radius atom sqrt(x*x+y*y)",
        "compute outer_radius outer reduce ave v_ring_radius",
    ]


def _outer_wall_servo(config: DemAnnularShear) -> list[str]:
    """The outer wall as a ring whose radius ``R`` follows the radial stress on it.

    The radius moves at ``dR/dt = g u_w (sigma - N) / N`` (``g`` = :data:`SERVO_GAIN`;
    ``sigma`` the radial force of the flow on the wall over ``2 pi R_surface D``), every
    step: LAMMPS ``fix controller`` with a proportional gain only integrates exactly this.
    Each wall particle keeps its angle and moves radially with the ring (``fix move
    variable``, from the positions stored when the segment starts).  The rate is slow
    against the contact time and fast against the strain: a 100 % stress error moves the
    wall by ``g`` d_p per d_p of inner-wall travel.
    """
    d = config.outer_wall_diameter
    speed = SERVO_GAIN * config.wall_speed
    # fix controller, every step: R += -Kp alpha dt (sigma - N), with Kp = 1.
    alpha = -speed / config.normal_stress
    return [
        *_outer_wall_radius(),
        "thermo_style custom step c_outer_radius",
        "run 0 post no",
        "variable outer_start_radius equal $(c_outer_radius:%.17g)",
        "variable outer_wall_radius internal ${outer_start_radius}",
        "fix outer_start outer store/state 0 x y",
        "variable outer_scale equal v_outer_wall_radius/v_outer_start_radius-1.0",
        "variable outer_dx atom f_outer_start[1]*v_outer_scale",
        "variable outer_dy atom f_outer_start[2]*v_outer_scale",
        # In 3-D the axial position is held too (NULL would let fix move integrate it).
        *(["variable outer_dz atom 0.0"] if config.dimension == 3 else []),
        "fix outer_motion outer move variable v_outer_dx v_outer_dy "
        f"{'v_outer_dz' if config.dimension == 3 else 'NULL'} NULL NULL NULL",
        # c_outer_sums[2]: the radial force on the outer wall (defined with the sampling).
        "variable outer_stress equal "
        f"c_outer_sums[2]/(2*PI*(v_outer_wall_radius-{d / 2!r})*{config.axial_length!r})",
        f"fix outer_servo all controller 1 {alpha!r} 1.0 0.0 0.0 v_outer_stress "
        f"{config.normal_stress!r} outer_wall_radius",
    ]


def _sampling(config: DemAnnularShear, walls_file: str, dump_dir: str) -> list[str]:
    """Torque about the axis and radial force of the flow on each wall, every step averaged
    over each sample interval, and particle dumps.

    The torque on a wall is the sum over its particles of ``x f_y - y f_x + t_z`` (the
    moments of the contact forces about the axis plus the contact torques on the glued
    particles): the torque on the rigid wall.  The radial force is ``sum (x f_x + y f_y)/r``.
    """
    n = config.sample_interval
    columns = " ".join(f"c_{wall}_sums[{i}]" for wall in ("inner", "outer") for i in (1, 2))
    radius = [] if config.stress_controlled else _outer_wall_radius()
    return [
        *radius,
        "compute contact_torque all property/atom tqz",
        "variable axial_torque atom x*fy-y*fx+c_contact_torque",
        "variable radial_force atom (x*fx+y*fy)/sqrt(x*x+y*y)",
        "compute inner_sums inner reduce sum v_axial_torque v_radial_force",
        "compute outer_sums outer reduce sum v_axial_torque v_radial_force",
        f"fix wall_output all ave/time 1 {n} {n} {columns} c_outer_radius file {walls_file}",
        f"dump profile_dump flow custom {n} {dump_dir}/dump.*.txt "
        "id type radius mass x y z vx vy vz omegaz",
        "dump_modify profile_dump sort id",
        f"thermo {n}",
        "thermo_style custom step time ke c_inner_sums[1] c_outer_sums[1]",
    ]


def _restart_preamble(config: DemAnnularShear, restart_in: str) -> list[str]:
    """From a restart file to the shearing state: contacts, integration, wall motion."""
    return [
        *_header(config),
        "newton off",
        f"read_restart {restart_in}",
        *_common(config),
        pair_style(config.contact, config.friction, config.rolling),
        _integrate(config),
        *_motion(config),
        *_plane(config),
    ]


def segment_deck(
    config: DemAnnularShear, restart_in: str, restart_out: str, walls_file: str, dump_dir: str
) -> str:
    """Shear for one segment from ``restart_in``, sampling, then write ``restart_out``."""
    lines = [
        "# dilatancy DEM annular shear: one shear segment",
        *_restart_preamble(config, restart_in),
        *_sampling(config, walls_file, dump_dir),
        f"run {config.segment_steps}",
        f"write_restart {restart_out}",
    ]
    return "\n".join(lines) + "\n"


def single_run_deck(config: DemAnnularShear, segments: int) -> str:
    """Preparation and ``segments`` shear segments in one deck (a restart after each).

    After the preparation the deck starts afresh (``clear``) from its restart file, as a
    segment run here does, so both see the same commands.
    """
    lines = [
        setup_deck(config, "data.initial", "restart/prepared.restart"),
        "# shear: from the prepared packing, as the segments of a local run",
        "clear",
        *_restart_preamble(config, "restart/prepared.restart"),
        *_sampling(config, "walls.txt", "raw"),
        *segment_loop(segments, config.segment_steps),
    ]
    return "\n".join(lines) + "\n"
