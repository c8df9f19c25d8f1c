"""Homogeneous simple shear at controlled pressure: the calibration of the closure.

The particles of the plane-shear runs (spheres of 0.9, 1.0, 1.1 ``d_p``, the same contact
law and stiffness) are sheared without walls, in a triclinic periodic cell deformed at a
constant shear rate (Lees-Edwards conditions: LAMMPS ``fix deform/pressure`` with ``xy
erate`` and ``remap v``), while the cell height ``L_y`` is adjusted to hold the normal
stress ``P_yy`` at its target (``y pressure``, a proportional controller).  Pressure and
shear rate fixed set the inertia number ``I = gdot d_p sqrt(rho_p / P_yy)``.  Each case
(one pressure, one inertia number) is sheared in segments of one strain unit (a restart
file after each, resumable) until the volume fraction and the stress ratio are steady
over ``strain_average`` strain units; then ``phi``, ``mu = tau / P_yy``, the mean pressure
and the coordination number are averaged, with block standard errors.

Units as in :mod:`dilatancy.dem.config`: ``d_p``, ``rho_p = 1``, stresses in the unit of
``working_pressure`` (the contact stiffness gives ``overlap`` at the working pressure, as
in the plane-shear run the calibration is meant for).  The cases of one pressure are run
from the highest inertia number down, each starting from the last state of the one
before (a shorter transient); the first from an isotropic compression to the pressure.

Why ``P_yy`` and not the mean pressure: in simple shear the model's stress (2.9a) is
``-p I`` plus a pure shear, so ``sigma_yy = -p``; the walls of a plane-shear run measure
``sigma_yy``.  The DEM has small normal-stress differences: both pressures are reported.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.dem.collect import inputs_as
from dilatancy.dem.config import (
    EFFECTIVE_MASS,
    check_strain_steady_and_seed,
    contact_parameters,
    from_preset,
    particle_set,
)
from dilatancy.dem.lammps import (
    DemError,
    check_resumable,
    lammps_version,
    read_time_averages,
    run_lammps,
)
from dilatancy.dem.steady import block_average, steady_start
from dilatancy.errors import ParameterError
from dilatancy.io import atomic_write, read_toml, write_json

__all__ = [
    "CALIBRATION_PRESETS",
    "CaseResult",
    "DemCalibration",
    "calibration_preset",
    "collect_case",
    "fit_and_write_closure",
    "pool_calibrations",
    "run_calibration",
    "write_calibration",
]

Array = NDArray[np.float64]
#: Closure forms a calibration fits, in the order of preference: the paper's (3.5), then the
#: power law (three parameters each), then the threshold form (four).
CLOSURE_PREFERENCE = ("nott-jackson-1992", "power-law", "threshold")
#: ``progress(done, total, started_at)`` in strain units (as
#: :class:`dilatancy.dem.pipeline.DemProgress`).
Progress = Callable[[float, float, float], None]

LOOSE_SPACING = 1.2  # lattice spacing of the initial gas, > the largest diameter
#: Bins of the velocity profile across the cell (a check that the shear stays homogeneous).
PROFILE_BINS = 5
#: A case drifts when its phi_drift exceeds this many standard errors of the drift.
DRIFT_LIMIT = 3.0
THERMO_LINE = re.compile(r"^\s*(\d+)\s+[-0-9.eE+]+")


@dataclass(frozen=True)
class DemCalibration:
    """A set of homogeneous-shear runs over pressures and inertia numbers.

    Parameters
    ----------
    pressures : tuple of float
        Target normal stresses ``P_yy`` (stress unit), each > 0.
    inertia_numbers : tuple of float
        Inertia numbers, each in (0, 0.5); run from the largest down.
    particles : int
        Number of spheres in the periodic cell (>= 50).
    working_pressure : float
        Pressure at which the contact stiffness gives ``overlap`` (stress unit).  Use the
        working pressure of the plane-shear run the closure is meant for.
    friction, restitution, overlap : float
        Contact friction, normal restitution and overlap / d_p at the working pressure
        (defaults as in the plane-shear runs: 0.5, 0.7, 0.005).
    strain_steady : float
        Largest strain allowed for the transient before averaging starts anyway (the
        case is then reported as not steady).
    preshear : float
        Strain sheared at the largest inertia number before the first case of each
        pressure is judged steady or averaged: the isotropically compressed packing is
        denser than the critical state at ``p >~ working_pressure`` and dilates to it
        over several strain units, slowly enough to pass a loose steady-state test.
    strain_average : float
        Strain units averaged at steady state.
    samples_per_strain : int
        Samples (each an average over every time step since the last) per strain unit.
    blocks : int
        Blocks of the standard errors.
    phi_tolerance, mu_tolerance : float
        Steady when the means of ``phi`` and ``mu`` over each strain unit of the averaging
        span stay within these of their common mean.
    seed : int
        Random seed of the initial configuration.
    dimension : int
        3: the spheres of the plane-shear runs (diameters 0.9, 1.0, 1.1); 2: bidisperse
        discs (:data:`DISC_DIAMETERS`) in a plane (LAMMPS ``dimension 2``, ``fix
        enforce2d``, unit areal density): ``phi`` is then the area fraction and stresses
        are forces per length.
    """

    pressures: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
    inertia_numbers: tuple[float, ...] = (1e-2, 3e-3, 1e-3)
    particles: int = 1000
    working_pressure: float = 1.0
    friction: float = 0.5
    restitution: float = 0.7
    overlap: float = 0.005
    strain_steady: float = 3.0
    preshear: float = 0.0
    strain_average: float = 3.0
    samples_per_strain: int = 20
    blocks: int = 3
    phi_tolerance: float = 0.002
    mu_tolerance: float = 0.03
    seed: int = 20200217
    strain_segment: float = field(default=1.0)
    dimension: int = 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "pressures", tuple(float(p) for p in self.pressures))
        object.__setattr__(self, "inertia_numbers", tuple(float(i) for i in self.inertia_numbers))
        if not self.pressures:
            raise ParameterError("pressures must list at least one pressure")
        for p in self.pressures:
            if not (math.isfinite(p) and p > 0):
                raise ParameterError(f"pressures must be finite and > 0, got {p!r}")
        if len(set(self.pressures)) != len(self.pressures):
            raise ParameterError("pressures must not repeat a value")
        if not self.inertia_numbers:
            raise ParameterError("inertia_numbers must list at least one inertia number")
        for i in self.inertia_numbers:
            if not (math.isfinite(i) and 0 < i < 0.5):
                raise ParameterError(f"inertia_numbers must be in (0, 0.5), got {i!r}")
        if len(set(self.inertia_numbers)) != len(self.inertia_numbers):
            raise ParameterError("inertia_numbers must not repeat a value")
        if int(self.particles) != self.particles or self.particles < 50:
            raise ParameterError(f"particles must be an integer >= 50, got {self.particles!r}")
        for name in ("working_pressure", "overlap", "strain_average", "strain_segment"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        check_strain_steady_and_seed(self)
        if not (math.isfinite(self.preshear) and self.preshear >= 0):
            raise ParameterError(f"preshear must be a finite number >= 0, got {self.preshear!r}")
        if self.overlap >= 0.05:
            raise ParameterError(f"overlap must be < 0.05 (d_p), got {self.overlap!r}")
        if not 0 <= self.friction <= 10:
            raise ParameterError(f"friction must be in [0, 10], got {self.friction!r}")
        if not 0 < self.restitution < 1:
            raise ParameterError(f"restitution must be in (0, 1), got {self.restitution!r}")
        if int(self.samples_per_strain) != self.samples_per_strain or self.samples_per_strain < 4:
            raise ParameterError("samples_per_strain must be an integer >= 4")
        if int(self.blocks) != self.blocks or self.blocks < 2:
            raise ParameterError("blocks must be an integer >= 2")
        for name in ("phi_tolerance", "mu_tolerance"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} must be > 0")
        if self.dimension not in (2, 3):
            raise ParameterError(
                f"dimension must be 2 (discs) or 3 (spheres), got {self.dimension!r}"
            )

    # ------------------------------------------------------------ derived values
    @property
    def contact(self) -> dict[str, float]:
        """Contact law: the same stiffness and damping as the plane-shear run."""
        return contact_parameters(
            self.working_pressure, self.overlap, self.restitution, self.dimension
        )

    @property
    def diameters(self) -> tuple[float, ...]:
        """Particle diameters (d_p) by atom type."""
        return particle_set(self.dimension)[0]

    @property
    def number_fractions(self) -> tuple[float, ...]:
        """Number fraction of each diameter."""
        return particle_set(self.dimension)[1]

    def overlap_at(self, pressure: float) -> float:
        """Typical overlap / d_p at ``pressure`` (Hertz: ``delta ~ p^(2/3)``)."""
        return self.overlap * (pressure / self.working_pressure) ** (2.0 / 3.0)

    def timestep(self, pressure: float) -> float:
        """1/50 of the contact time at ``pressure``: the working contact law linearised at
        the overlap of that pressure (``k = 1.5 K_n sqrt(R_eff delta)``, damping
        ``c = m_eff gamma_n sqrt(R_eff delta)``, ``R_eff = 1/4``, ``m_eff`` of
        :data:`~dilatancy.dem.config.EFFECTIVE_MASS`)."""
        c, r_eff, m_eff = self.contact, 0.25, EFFECTIVE_MASS[self.dimension]
        root = math.sqrt(r_eff * self.overlap_at(pressure))
        k, damping = 1.5 * c["kn"] * root, m_eff * c["gamma_n"] * root
        return math.pi / math.sqrt(k / m_eff - (damping / (2 * m_eff)) ** 2) / 50.0

    @staticmethod
    def shear_rate(pressure: float, inertia_number: float) -> float:
        """``gdot = I sqrt(p / rho_p) / d_p``."""
        return inertia_number * math.sqrt(pressure)

    def steps_per_strain(self, pressure: float, inertia_number: float) -> int:
        return math.ceil(
            1.0 / (self.shear_rate(pressure, inertia_number) * self.timestep(pressure))
        )

    def sample_interval(self, pressure: float, inertia_number: float) -> int:
        return max(1, self.steps_per_strain(pressure, inertia_number) // self.samples_per_strain)

    def segment_steps(self, pressure: float, inertia_number: float) -> int:
        n = self.sample_interval(pressure, inertia_number)
        per = max(1, round(self.strain_segment * self.samples_per_strain))
        return per * n

    def skipped_strain(self, inertia_number: float) -> float:
        """Strain at the start of a case that is never judged or averaged: the pre-shear
        of the first (fastest) case of each pressure."""
        return self.preshear if inertia_number == max(self.inertia_numbers) else 0.0

    def strain_budget(self, inertia_number: float) -> float:
        """Most strain a case runs: pre-shear, transient and average."""
        return self.skipped_strain(inertia_number) + self.strain_steady + self.strain_average

    def packing_seed(self, pressure: float) -> int:
        """Seed of the initial configuration of ``pressure``'s packing (one per pressure
        of the run, from ``seed`` and the pressure's place in ``pressures``)."""
        return packing_seed(self.seed, self.pressures, pressure)

    def cases(self) -> list[tuple[float, float]]:
        """``(pressure, inertia_number)`` in run order: per pressure, I from high to low."""
        ordered = sorted(self.inertia_numbers, reverse=True)
        return [(p, i) for p in self.pressures for i in ordered]

    def inputs(self) -> dict[str, Any]:
        record = asdict(self)
        record["pressures"] = list(self.pressures)
        record["inertia_numbers"] = list(self.inertia_numbers)
        return record

    def replace(self, **changes: Any) -> DemCalibration:
        return replace(self, **changes)


#: One-line help per input, for the command line.
CALIBRATION_HELP: dict[str, str] = {
    "pressures": "target normal stresses P_yy, comma-separated (stress unit)",
    "inertia_numbers": "inertia numbers, comma-separated, each in (0, 0.5)",
    "particles": "spheres in the periodic cell",
    "working_pressure": "pressure where the stiffness gives --overlap (the plane-shear one)",
    "friction": "contact friction coefficient (default 0.5)",
    "restitution": "normal restitution coefficient (default 0.7)",
    "overlap": "overlap / d_p at the working pressure (default 0.005)",
    "strain_steady": "most strain allowed for the transient of each case",
    "preshear": "strain sheared at the fastest I before each pressure's first case is judged",
    "strain_average": "strain units averaged at steady state",
    "samples_per_strain": "samples per strain unit",
    "blocks": "blocks for the standard errors",
    "phi_tolerance": "steady when phi over each strain unit stays within this",
    "mu_tolerance": "steady when mu over each strain unit stays within this",
    "seed": "random seed of the initial configurations",
    "dimension": "3: spheres (default); 2: bidisperse discs (area fraction, force/length)",
}

CALIBRATION_PRESETS: dict[str, dict[str, Any]] = {
    # Tests the pipeline, not the physics: 120 spheres, fast shear, eight short cases.
    "smoke": {
        "pressures": (0.5, 1.0, 2.0, 4.0),
        "inertia_numbers": (0.05, 0.02),
        "particles": 120,
        "overlap": 0.01,
        "strain_steady": 0.0,
        "strain_average": 1.0,
        "strain_segment": 0.5,
        "samples_per_strain": 8,
        "blocks": 2,
    },
    # Five pressures over a factor 100 (overlaps 0.1 % to 2.3 % of d_p), three inertia
    # numbers to extrapolate to I -> 0: about an hour on 2 cores.
    "quick": {
        "pressures": (0.1, 0.3, 1.0, 3.0, 10.0),
        "inertia_numbers": (1e-2, 3e-3, 1e-3),
        "particles": 1000,
        # The compressed start is denser than critical at p >~ p_w and relaxes over 3-5
        # strain units (docs/validation.md): shear it off first, and judge steadiness at
        # the 0.001 that the closure needs.
        "preshear": 10.0,
        "phi_tolerance": 0.001,
    },
}


def calibration_preset(name: str, **overrides: Any) -> DemCalibration:
    """A calibration preset with overrides (any :class:`DemCalibration` field)."""
    return from_preset(DemCalibration, CALIBRATION_PRESETS, name, "calibration", **overrides)


# ---------------------------------------------------------------------- LAMMPS input
#: Step between the seeds of the packings of a run's pressures.
PACKING_SEED_STRIDE = 7919


def packing_seed(seed: int, pressures: Sequence[float], pressure: float) -> int:
    """Seed of the initial configuration of ``pressure`` in a run of ``pressures``."""
    return int(seed) + PACKING_SEED_STRIDE * list(pressures).index(pressure)


def case_name(pressure: float, inertia_number: float) -> str:
    return f"p{pressure:g}_I{inertia_number:g}"


def particle_volume(config: DemCalibration) -> float:
    """Total volume of the spheres, pi/6 sum d^3, or (2-D) area of the discs, pi/4 sum d^2
    (with the diameters of the data file)."""
    pairs = zip(_counts(config), config.diameters, strict=True)
    if config.dimension == 2:
        return math.pi / 4 * sum(n * d**2 for n, d in pairs)
    return math.pi / 6 * sum(n * d**3 for n, d in pairs)


def _counts(config: DemCalibration) -> list[int]:
    counts = [round(f * config.particles) for f in config.number_fractions]
    counts[-1] += config.particles - sum(counts)
    return counts


def initial_configuration(config: DemCalibration, seed: int) -> str:
    """A LAMMPS data file: the particles on a jittered loose cubic (square, in 2-D) lattice,
    triclinic box."""
    rng = np.random.default_rng(seed)
    diameters = config.diameters
    kinds = np.repeat(np.arange(1, len(diameters) + 1), _counts(config))
    rng.shuffle(kinds)
    dim = config.dimension
    n = math.ceil(config.particles ** (1 / dim) - 1e-9)
    size = n * LOOSE_SPACING
    z_range = f"0.0 {size!r} zlo zhi" if dim == 3 else "-0.5 0.5 zlo zhi"
    lines = [
        "dilatancy homogeneous shear: initial configuration",
        "",
        f"{config.particles} atoms",
        f"{len(diameters)} atom types",
        "",
        f"0.0 {size!r} xlo xhi",
        f"0.0 {size!r} ylo yhi",
        z_range,
        "0.0 0.0 0.0 xy xz yz",
        "",
        "Atoms # sphere",
        "",
    ]
    for m, kind in enumerate(kinds):
        i, j, k = m % n, (m // n) % n, m // (n * n)
        jitter = rng.uniform(-0.05, 0.05, 3)
        x, y, z = ((np.array([i, j, k]) + 0.5) * LOOSE_SPACING + jitter).tolist()
        if dim == 2:
            z = 0.0
        lines.append(f"{m + 1} {kind} {diameters[kind - 1]!r} 1.0 {x!r} {y!r} {z!r}")
    return "\n".join(lines) + "\n"


def _header(config: DemCalibration) -> list[str]:
    """Units and dimension of every deck."""
    return ["units lj", "atom_style sphere", f"dimension {config.dimension}"]


def _preamble(config: DemCalibration, pressure: float) -> list[str]:
    c = config.contact
    lines = [
        "neighbor 0.3 bin",
        "neigh_modify delay 0 every 1 check yes",
        "comm_modify vel yes",
        f"timestep {config.timestep(pressure)!r}",
        f"pair_style gran/hertz/history {c['kn']!r} {c['kt']!r} {c['gamma_n']!r} "
        f"{c['gamma_t']!r} {config.friction!r} 1",
        "pair_coeff * *",
        "fix integrate all nve/sphere" + (" disc" if config.dimension == 2 else ""),
    ]
    if config.dimension == 2:
        lines.append("fix plane all enforce2d")
    return lines


def preparation_deck(config: DemCalibration, pressure: float, restart_out: str) -> str:
    """Compress the gas isotropically to ``pressure`` (friction on), then relax."""
    rate = math.sqrt(pressure)  # 1 / (time unit d_p sqrt(rho_p / p))
    dt = config.timestep(pressure)
    steps = math.ceil(60.0 / rate / dt)
    # Proportional control of each box length (normalised error): slow enough for the
    # stiff packing (gain x modulus / p well below the inverse crossing time).
    axes = "xyz"[: config.dimension]
    control = " ".join(f"{a} pressure {pressure!r} {0.005 * rate!r}" for a in axes)
    lines = [
        "# dilatancy homogeneous shear: isotropic compression to the pressure",
        *_header(config),
        "boundary p p p",
        "newton off",
        "read_data data.initial",
        # Discs: unit areal density (mass pi d^2 / 4), as the contact law assumes.
        *(["set group all density/disc 1.0"] if config.dimension == 2 else []),
        *_preamble(config, pressure),
        f"fix damping all viscous {0.5 * rate!r}",
        f"fix compress all deform/pressure 1 {control} "
        f"couple {axes} normalize/pressure yes max/rate {0.01 * rate!r} remap x",
        "thermo 2000",
        "thermo_style custom step time ke press vol",
        f"run {steps}",
        f"write_restart {restart_out}",
    ]
    return "\n".join(lines) + "\n"


def segment_deck(
    config: DemCalibration,
    pressure: float,
    inertia_number: float,
    restart_in: str,
    restart_out: str,
    k: int,
) -> str:
    """Shear one segment at (pressure, I) from ``restart_in``; samples to ``*.k.txt``."""
    gdot = config.shear_rate(pressure, inertia_number)
    n = config.sample_interval(pressure, inertia_number)
    gain = 0.5 * gdot  # normalised error: the cell height relaxes within a small strain
    lines = [
        "# dilatancy homogeneous shear: one segment at controlled P_yy",
        *_header(config),
        "newton off",
        f"read_restart {restart_in}",
        "reset_timestep 0",
        *_preamble(config, pressure),
        "compute fluctuation all temp/deform",
        "compute stress all pressure fluctuation",
        f"fix shear all deform/pressure 1 xy erate {gdot!r} y pressure {pressure!r} "
        f"{gain!r} normalize/pressure yes max/rate {0.2 * gdot!r} remap v flip yes",
        "fix_modify shear temp fluctuation press stress",
        # Lees-Edwards boundaries do not conserve momentum: the whole packing random-walks
        # along x (seen here: 100 times the shear velocity after 15 strain units), which a
        # periodic cell never damps and which enters the kinetic stress through the
        # fluctuation velocities.  A uniform translation is a symmetry of the flow:
        # remove it.
        f"fix no_drift all momentum {max(1, n // 10)} linear 1 1 "
        f"{1 if config.dimension == 3 else 0}",
        "variable box_volume equal vol",
        "variable box_height equal ly",
        "compute contacts all contact/atom",
        "compute coordination all reduce ave c_contacts",
        # Every step averaged: stresses and the box fluctuate on the contact time.
        f"fix samples all ave/time 1 {n} {n} c_stress[1] c_stress[2] c_stress[3] "
        f"c_stress[4] c_stress[5] c_stress[6] v_box_volume v_box_height "
        f"file samples.{k}.txt",
        f"fix coordination all ave/time {n} 1 {n} c_coordination file coordination.{k}.txt",
        f"compute layers all chunk/atom bin/1d y lower {1.0 / PROFILE_BINS!r} units reduced",
        f"fix velocity_profile all ave/chunk 1 {n} {n} layers vx file profile.{k}.txt",
        f"thermo {n}",
        "thermo_style custom step time c_stress[2] c_stress[4] vol",
        f"run {config.segment_steps(pressure, inertia_number)}",
        f"write_restart {restart_out}",
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- reading and analysis
@dataclass(frozen=True)
class CaseResult:
    """Steady averages of one case, with block standard errors."""

    pressure: float  # target P_yy
    inertia_number: float  # nominal, from the target
    phi: float
    phi_err: float
    mu: float  # -P_xy / P_yy
    mu_err: float
    pressure_yy: float
    pressure_yy_err: float
    pressure_mean: float
    pressure_mean_err: float
    coordination: float
    coordination_err: float
    inertia_number_measured: float
    shear_homogeneity: float  # largest |u_bin - u_linear| / (gdot L_y) over the bins
    steady: bool
    strain_total: float
    strain_averaged: float
    # Mean x-velocity of the packing relative to the cell's streaming profile (0 at the
    # bottom, gdot L_y at the top), over gdot L_y: -1/2 for a packing at rest in the lab
    # frame, where `fix momentum` holds it.  The fluctuation velocities then carry a
    # uniform -gdot L_y / 2 along x: it adds phi (I L_y / 2 d_p)^2 P_yy to P_xx (so a
    # third of that to the mean pressure reported, 5e-4 of it at I = 1e-2 in a cell of
    # 10 d_p), nothing to P_yy (the controlled stress, against which phi is measured) or
    # to P_xy (the mean of the y fluctuations is zero), so phi and mu are unaffected.
    translation: float = 0.0
    phi_drift: float = 0.0  # mean phi of the second half of the average minus the first
    phi_scatter: float = math.nan  # std of one-unit means of phi over the late pre-shear

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _segment_files(directory: Path, stem: str, segments: int) -> list[Path]:
    return [directory / f"{stem}.{k}.txt" for k in range(1, segments + 1)]


def _profiles(directory: Path, segments: int) -> list[Array]:
    """Per sample, the mean vx of each of the PROFILE_BINS layers (ave/chunk output)."""
    out = []
    for path in _segment_files(directory, "profile", segments):
        lines = [t for t in path.read_text().splitlines() if t and not t.startswith("#")]
        i = 0
        while i < len(lines):
            head = lines[i].split()
            count = int(head[1])
            block = np.array([lines[i + 1 + j].split() for j in range(count)], dtype=float)
            out.append(block[:, 3])
            i += 1 + count
    return out


def read_case(
    directory: Path, config: DemCalibration, pressure: float, inertia_number: float, segments: int
) -> dict[str, Array]:
    """Time series of a case over its finished segments, in strain order."""
    if segments < 1:
        raise DemError(f"{directory}: no finished segment")
    steps_per_segment = config.segment_steps(pressure, inertia_number)
    columns: dict[str, list] = {k: [] for k in ("strain", "stress", "volume", "height", "z")}
    profiles = _profiles(directory, segments)
    for k in range(1, segments + 1):
        samples = read_time_averages([directory / f"samples.{k}.txt"])
        contacts = read_time_averages([directory / f"coordination.{k}.txt"])
        for step in sorted(samples):
            if step not in contacts:
                continue
            row = samples[step]
            columns["strain"].append(
                ((k - 1) * steps_per_segment + step)
                * config.timestep(pressure)
                * config.shear_rate(pressure, inertia_number)
            )
            columns["stress"].append(row[0:6])
            columns["volume"].append(row[6])
            columns["height"].append(row[7])
            columns["z"].append(contacts[step][0])
    series = {k: np.asarray(v, dtype=float) for k, v in columns.items()}
    n = series["strain"].size
    series["profile"] = np.asarray(profiles[:n], dtype=float)
    return series


def collect_case(
    directory: Path, config: DemCalibration, pressure: float, inertia_number: float, segments: int
) -> CaseResult:
    """Steady averages of a case (over the last ``strain_average`` units if never steady)."""
    whole = read_case(directory, config, pressure, inertia_number, segments)
    scatter = _preshear_scatter(whole, config, inertia_number)
    s = _after_preshear(whole, config, inertia_number)
    stress = s["stress"]
    phi = particle_volume(config) / s["volume"]
    p_yy = stress[:, 1]
    mu = -stress[:, 3] / p_yy
    start = _steady_start(phi, mu, config)
    steady = start is not None
    per_strain = int(config.samples_per_strain)
    wanted = round(config.strain_average * per_strain)
    first = start if steady else max(0, phi.size - wanted)
    window = slice(first, None)
    n = phi[window].size
    blocks = int(min(config.blocks, max(2, n // 2)))
    if n < 2 * blocks:
        raise DemError(f"{directory}: only {n} samples to average (need {2 * blocks})")
    p_mean = stress[:, 0:3].mean(axis=1)
    values = np.column_stack([phi, mu, p_yy, p_mean, s["z"]])[window]
    mean, err = block_average(values, blocks)
    gdot = config.shear_rate(pressure, inertia_number)
    # Homogeneity of the shear: layer velocities against the imposed linear profile.
    profile = s["profile"][window].mean(axis=0)
    height = float(s["height"][window].mean())
    centres = (np.arange(PROFILE_BINS) + 0.5) / PROFILE_BINS * height
    linear = gdot * (centres - centres.mean())
    homogeneity = float(np.max(np.abs(profile - profile.mean() - linear)) / (gdot * height))
    # Uniform translation of the packing relative to the streaming profile of the cell
    # (mean streaming velocity gdot L_y / 2, from 0 at the bottom to gdot L_y at the top).
    translation = float((profile.mean() - 0.5 * gdot * height) / (gdot * height))
    # Drift: the mean of the second half of the averaged span minus the first (judged in
    # pooled_errors).
    half = n // 2
    drift = float(phi[window][half:].mean() - phi[window][:half].mean())
    return CaseResult(
        pressure=pressure,
        inertia_number=inertia_number,
        phi=float(mean[0]),
        phi_err=float(err[0]),
        mu=float(mean[1]),
        mu_err=float(err[1]),
        pressure_yy=float(mean[2]),
        pressure_yy_err=float(err[2]),
        pressure_mean=float(mean[3]),
        pressure_mean_err=float(err[3]),
        coordination=float(mean[4]),
        coordination_err=float(err[4]),
        inertia_number_measured=float(gdot / math.sqrt(mean[2])),
        shear_homogeneity=homogeneity,
        steady=steady,
        strain_total=float(s["strain"][-1]),
        strain_averaged=float(s["strain"][-1] - s["strain"][first]),
        translation=translation,
        phi_drift=drift,
        phi_scatter=scatter,
    )


def _preshear_scatter(
    series: dict[str, Array], config: DemCalibration, inertia_number: float
) -> float:
    """Standard deviation of phi between strain units over the second half of the
    pre-shear (relaxed by then), or NaN without one of at least 4 units.

    Blocks of one strain unit underestimate the error when phi wanders over several units
    (seen in 1000-sphere cells); this long series measures the scatter of a one-unit mean.
    """
    skip = config.skipped_strain(inertia_number)
    units = int(skip // 2)
    if units < 2:
        return math.nan
    phi = particle_volume(config) / series["volume"]
    strain = series["strain"]
    means = [
        float(phi[(strain >= skip - k - 1) & (strain < skip - k)].mean()) for k in range(units)
    ]
    return float(np.std(means, ddof=1))


def _steady_start(phi: Array, mu: Array, config: DemCalibration) -> int | None:
    windows = math.ceil(config.strain_average - 1e-9)
    return steady_start(
        np.column_stack([phi, mu]),
        int(config.samples_per_strain),
        np.array([config.phi_tolerance, config.mu_tolerance]),
        min_windows=max(2, windows),
    )


# ---------------------------------------------------------------------- running
def _write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def load_calibration(directory: Path) -> DemCalibration:
    path = directory / "config.json"
    if not path.exists():
        raise DemError(f"{directory} is not a calibration directory (no config.json)")
    return inputs_as(path, DemCalibration)


def _after_preshear(
    series: dict[str, Array], config: DemCalibration, inertia_number: float
) -> dict[str, Array]:
    """The samples after the pre-shear of the case (all of them for the slower cases)."""
    keep = series["strain"] >= config.skipped_strain(inertia_number) - 1e-9
    return {k: v[keep] for k, v in series.items()}


def _case_finished(directory: Path, config: DemCalibration, p: float, i: float, done: int) -> bool:
    strain = done * config.strain_segment
    if strain >= config.strain_budget(i) - 1e-9:
        return True
    if strain < config.skipped_strain(i) + config.strain_average - 1e-9:
        return False
    s = _after_preshear(read_case(directory, config, p, i, done), config, i)
    phi = particle_volume(config) / s["volume"]
    return _steady_start(phi, -s["stress"][:, 3] / s["stress"][:, 1], config) is not None


def run_calibration(
    config: DemCalibration,
    output: str | Path,
    ranks: int = 1,
    resume: bool = False,
    progress: Progress | None = None,
) -> list[CaseResult]:
    """Run (or resume) every case of ``config`` in ``output``; return their steady results.

    Layout: ``config.json``, ``manifest.json`` (finished stages, written atomically after
    each), and per case ``cases/p<P>_I<I>/`` with its decks, restart files, sample files
    and ``result.json``.  A killed run resumes from the last finished segment.
    """
    out = Path(output)
    manifest_path = out / "manifest.json"
    if resume:
        if not manifest_path.exists():
            raise DemError(f"--resume: {out} holds no calibration to resume (no manifest.json)")
        check_resumable(load_calibration(out), config, out)
        manifest = json.loads(manifest_path.read_text())
    else:
        if manifest_path.exists():
            raise DemError(f"{out} already holds a calibration: use --resume, or another --output")
        out.mkdir(parents=True, exist_ok=True)
        write_json(
            {"inputs": config.inputs(), "lammps_version": lammps_version(), **config.contact},
            out / "config.json",
        )
        manifest = {"cases": {}}
        write_json(manifest, manifest_path)
    cases = config.cases()
    total = sum(config.strain_budget(i) for _, i in cases)
    done_total = sum(
        len(manifest["cases"].get(case_name(p, i), {}).get("segments", [])) * config.strain_segment
        for p, i in cases
    )
    started_at = done_total
    results = []
    previous: dict[float, Path] = {}
    for p, i in cases:
        name = case_name(p, i)
        directory = out / "cases" / name
        directory.mkdir(parents=True, exist_ok=True)
        state = manifest["cases"].setdefault(name, {"prepared": False, "segments": []})
        _discard_unfinished(directory, len(state["segments"]))
        if not state["prepared"]:
            if p in previous:  # start from the last state of the faster case
                state["start"] = f"{previous[p].parent.name}/{previous[p].name}"
                (directory / "start.restart").write_bytes(previous[p].read_bytes())
            else:
                seed = config.packing_seed(p)
                _write_text(directory / "data.initial", initial_configuration(config, seed))
                _write_text(directory / "prepare.in", preparation_deck(config, p, "start.restart"))
                run_lammps(directory / "prepare.in", directory, ranks, log="log.prepare")
            state["prepared"] = True
            write_json(manifest, manifest_path)
        steps = config.segment_steps(p, i)
        while not _case_finished(directory, config, p, i, len(state["segments"])):
            k = len(state["segments"]) + 1
            restart_in = "start.restart" if k == 1 else f"segment.{k - 1}.restart"
            deck = f"segment.{k}.in"
            _write_text(
                directory / deck,
                segment_deck(config, p, i, restart_in, f"segment.{k}.restart", k),
            )
            base = done_total

            def on_line(line: str, base: float = base, steps: int = steps) -> None:
                match = THERMO_LINE.match(line)
                if match and progress is not None:
                    done = base + int(match.group(1)) / steps * config.strain_segment
                    progress(done, total, started_at)

            run_lammps(directory / deck, directory, ranks, log=f"log.segment.{k}", on_line=on_line)
            state["segments"].append(k)
            write_json(manifest, manifest_path)
            done_total += config.strain_segment
        segments = len(state["segments"])
        result = collect_case(directory, config, p, i, segments)
        write_json(result.as_dict(), directory / "result.json")
        results.append(result)
        previous[p] = directory / f"segment.{segments}.restart"
    return results


def _discard_unfinished(directory: Path, done: int) -> None:
    """Remove what a killed segment wrote after the last finished one."""
    for path in directory.glob("*.txt"):
        match = re.fullmatch(r"\w+\.(\d+)\.txt", path.name)
        if match and int(match.group(1)) > done:
            path.unlink()


# ---------------------------------------------------------------------- the closure
CASE_COLUMNS = [
    "pressure",
    "inertia_number",
    "phi",
    "phi_err",
    "mu",
    "mu_err",
    "pressure_yy",
    "pressure_yy_err",
    "pressure_mean",
    "pressure_mean_err",
    "coordination",
    "coordination_err",
    "inertia_number_measured",
    "shear_homogeneity",
    "steady",
    "strain_total",
    "strain_averaged",
    "translation",
    "phi_drift",
    "drifting",
    "phi_err_block",
    "mu_err_block",
    "phi_scatter",
    "seed",
    "packing_seed",
]
#: Columns written as integers.
INTEGER_COLUMNS = ("seed", "packing_seed")


#: Inputs that must agree for calibration runs to be pooled: the same contact law, and the
#: same cell (packings of another size scatter, and may sit, differently).
POOLED_INPUTS = (
    "working_pressure",
    "friction",
    "restitution",
    "overlap",
    "dimension",
    "particles",
)


def write_calibration(
    results: list[CaseResult], config: DemCalibration, directory: str | Path
) -> dict[str, Any]:
    """Fit the closure and the friction law to the cases of a run; write
    ``calibration.csv``, ``closure.toml`` and ``calibration.png`` in ``directory``.
    Returns the report (see :func:`fit_and_write_closure`)."""
    out = Path(directory)
    meta = json.loads((out / "config.json").read_text()) if (out / "config.json").exists() else {}
    calibration = {
        "lammps_version": meta.get("lammps_version", "unknown"),
        **config.inputs(),
        "kn": config.contact["kn"],
        "kt": config.contact["kt"],
        "gamma_n": config.contact["gamma_n"],
    }
    cases = [
        dict(r.as_dict(), seed=config.seed, packing_seed=config.packing_seed(r.pressure))
        for r in results
    ]
    return fit_and_write_closure(cases, calibration, out)


def pool_calibrations(directories: list[Path], output: str | Path) -> dict[str, Any]:
    """Fit one closure to the cases of several calibration runs with the same contact law
    and cell size.

    Each directory holds a finished calibration (its ``calibration.toml``).  Runs of
    different ``--seed`` are different packings, pooled as independent samples (see
    :func:`~dilatancy.closure_fit.combine_packings`).  A run with the same ``--seed`` as
    an earlier one is a re-run: its pressures replace the earlier run's cases at those
    pressures, all of them (one packing per pressure and seed); list a refined re-run of
    some pressures after the run it refines.  The report's ``replaced`` says which run
    replaced which where.  Nothing is written unless the closure can be fitted.
    """
    if not directories:
        raise DemError("pooling needs at least one calibration directory")
    out = Path(output)
    if any(out.resolve() == Path(d).resolve() for d in directories):
        raise DemError(f"--output {out} is one of the runs it pools: choose another directory")
    if (out / "config.json").exists():  # a calibration run's own record would be replaced
        raise DemError(f"--output {out} is a calibration run: choose another directory")
    # (pressure, seed) -> the cases of that packing, and the run they came from.
    packings: dict[tuple[float, int], list[dict[str, Any]]] = {}
    sources: dict[tuple[float, int], str] = {}
    settings: list[dict[str, Any]] = []
    replaced: dict[tuple[str, str], list[float]] = {}
    for directory in directories:
        calibration, data = read_calibration_record(Path(directory))
        if settings:
            contact, first = _pooled_inputs(calibration), _pooled_inputs(settings[0])
            differ = [
                f"{k} {contact[k]} against {first[k]}" for k in contact if contact[k] != first[k]
            ]
            if differ:
                raise DemError(
                    f"{directory}: another contact law or cell than {directories[0]} "
                    f"({'; '.join(differ)}): such runs are not pooled"
                )
        settings.append(calibration)
        run: dict[tuple[float, int], list[dict[str, Any]]] = {}
        for recorded in data:
            case = _with_seeds(recorded, calibration, directory)
            run.setdefault((float(case["pressure"]), int(case["seed"])), []).append(case)
        for key, cases in run.items():
            if key in sources and sources[key] != str(directory):
                replaced.setdefault((str(directory), sources[key]), []).append(key[0])
            packings[key] = cases
            sources[key] = str(directory)
    _check_distinct_packings(packings, sources)
    order = sorted(packings)
    cases = [
        dict(c, source=sources[k])
        for k in order
        for c in sorted(packings[k], key=lambda c: -c["inertia_number"])  # as a run: I down
    ]
    # The settings every run shares (the protocol of one run, such as its pre-shear, is not
    # the pool's); then what the pool covers.
    reference = {
        k: v
        for k, v in settings[0].items()
        if k not in ("seed", "seeds", "sources") and all(c.get(k) == v for c in settings[1:])
    }
    reference["sources"] = [str(d) for d in directories]
    reference["pressures"] = sorted({k[0] for k in packings})
    reference["inertia_numbers"] = sorted({c["inertia_number"] for c in cases}, reverse=True)
    reference["seeds"] = sorted({k[1] for k in packings})
    report = fit_and_write_closure(cases, reference, out, record_on_failure=False)
    report["replaced"] = [
        f"{new} replaces {old} at p = {', '.join(f'{p:g}' for p in sorted(set(ps)))}"
        for (new, old), ps in replaced.items()
    ]
    return report


def _pooled_inputs(calibration: dict[str, Any]) -> dict[str, Any]:
    """The :data:`POOLED_INPUTS` of a run (runs written before 2-D calibrations existed
    are of spheres)."""
    return {k: calibration.get(k, 3 if k == "dimension" else None) for k in POOLED_INPUTS}


#: Keys every recorded case must have, with numbers for values.
_CASE_NUMBERS = (
    "pressure",
    "inertia_number",
    "inertia_number_measured",
    "phi",
    "phi_err",
    "mu",
    "mu_err",
)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def read_calibration_record(directory: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The ``[calibration]`` table and the ``[[data]]`` cases of a finished calibration's
    ``calibration.toml``, checked to hold what pooling needs.

    Raises
    ------
    DemError
        Naming the file and what is missing or malformed in it.
    """
    if not directory.is_dir():
        raise DemError(f"{directory} is not a directory (a calibration run or pooled output)")
    path = directory / "calibration.toml"
    if not path.exists():
        raise DemError(f"{directory} holds no finished calibration (no calibration.toml)")
    try:
        record = read_toml(path, "calibration record")
    except ParameterError as exc:
        raise DemError(str(exc)) from None
    calibration, data = record.get("calibration"), record.get("data")
    if not isinstance(calibration, dict) or not isinstance(data, list) or not data:
        raise DemError(f"{path} lacks its [calibration] table or its [[data]] cases")
    pressures = calibration.get("pressures")
    if not isinstance(pressures, list) or not all(_is_number(p) for p in pressures):
        raise DemError(f"{path}: [calibration] lacks its list of pressures")
    if "sources" in calibration:  # a pooled output: every case says its seed
        sources = calibration["sources"]
        if not isinstance(sources, list) or not all(isinstance(x, str) for x in sources):
            raise DemError(f"{path}: [calibration] sources must be a list of paths")
    elif not _is_integer(calibration.get("seed")):
        raise DemError(f"{path}: [calibration] lacks an integer seed")
    for i, case in enumerate(data):
        for key in _CASE_NUMBERS:
            value = case.get(key) if isinstance(case, dict) else None
            if not _is_number(value):
                raise DemError(f"{path}: case {i + 1} of [[data]] lacks a number {key}")
            if not math.isfinite(value):
                raise DemError(f"{path}: case {i + 1} of [[data]] has {key} = {value}")
        if not isinstance(case.get("steady"), bool):
            raise DemError(f"{path}: case {i + 1} of [[data]] lacks steady (true or false)")
        seeds = [k for k in ("seed", "packing_seed") if k in case]
        if seeds and (len(seeds) < 2 or not all(_is_integer(case[k]) for k in seeds)):
            raise DemError(f"{path}: case {i + 1} of [[data]] needs integers seed and packing_seed")
        if case["pressure"] not in pressures and "seed" not in case:
            raise DemError(f"{path}: case {i + 1} has a pressure its run did not measure")
    return calibration, data


def _with_seeds(case: dict[str, Any], calibration: dict[str, Any], directory: Path) -> dict:
    """A recorded case with its ``seed`` and ``packing_seed``, filled in from the run's
    inputs for records written before they were kept per case."""
    if "seed" in case:
        return case
    # A pooled output of that time mixes seeds without saying which: refused.
    if "sources" in calibration:
        raise DemError(
            f"{directory} pools runs without recording their seeds: pool the runs "
            f"it came from ({', '.join(calibration['sources'])})"
        )
    seed = int(calibration["seed"])
    initial = packing_seed(seed, calibration["pressures"], float(case["pressure"]))
    return dict(case, seed=seed, packing_seed=initial)


def _check_distinct_packings(
    packings: dict[tuple[float, int], list[dict[str, Any]]], sources: dict[tuple[float, int], str]
) -> None:
    """Refuse two seeds whose packings at one pressure started from the same configuration
    (their seeds differ by a multiple of :data:`PACKING_SEED_STRIDE`): not independent."""
    started: dict[tuple[float, int], tuple[float, int]] = {}
    for key, cases in packings.items():
        initial = (key[0], int(cases[0]["packing_seed"]))
        if initial in started:
            other = started[initial]
            raise DemError(
                f"{sources[other]} (seed {other[1]}) and {sources[key]} (seed {key[1]}) "
                f"start pressure {key[0]:g} from the same configuration: not independent "
                "packings (choose another --seed)"
            )
        started[initial] = key


def pooled_errors(cases: list[dict[str, Any]], blocks: int) -> list[dict[str, Any]]:
    """Standard errors of ``phi`` and ``mu`` from the scatter of block means pooled over
    the cases of each packing (a pressure and a ``seed``; ``blocks`` blocks per case).

    Three blocks per case give an error that is itself uncertain by about +-50 %
    (a chi-square with 2 degrees of freedom); the block scatter of all the cases at one
    pressure (same packing, same fluctuations) estimates it with ``2 x cases`` degrees of
    freedom.  Each case keeps its own estimate as ``phi_err_block``/``mu_err_block`` and
    gets the pooled one as ``phi_err``/``mu_err``; ``drifting`` is judged on it.  Packings
    of other seeds fluctuate independently and are pooled separately.
    """
    groups: dict[tuple[float, Any], list[dict[str, Any]]] = {}
    for case in cases:
        groups.setdefault((float(case["pressure"]), case.get("seed")), []).append(case)
    out = []
    for group in groups.values():
        pooled = {}
        for name in ("phi", "mu"):
            # Block-mean variance of a case: (err^2 blocks); pooled over the group.
            own = [c.get(f"{name}_err_block", c[f"{name}_err"]) for c in group]
            variance = np.mean([e**2 * blocks for e in own])
            pooled[name] = math.sqrt(variance / blocks)
        # The scatter of one-unit means over a long pre-shear, when the pressure has one,
        # bounds the error from below (blocks miss a wander slower than a block).
        scatter = [c.get("phi_scatter", math.nan) for c in group]
        scatter = [x for x in scatter if math.isfinite(x)]
        if scatter:
            units = min(float(c.get("strain_averaged", blocks)) for c in group)
            pooled["phi"] = max(pooled["phi"], max(scatter) / math.sqrt(max(units, 1.0)))
        for case in group:
            record = dict(case)
            for name in ("phi", "mu"):
                record[f"{name}_err_block"] = case.get(f"{name}_err_block", case[f"{name}_err"])
                record[f"{name}_err"] = pooled[name]
            # Each half has sqrt(2) times the error of the whole: their difference twice it.
            drift = float(case.get("phi_drift", 0.0))
            record["drifting"] = bool(abs(drift) > DRIFT_LIMIT * 2.0 * pooled["phi"])
            out.append(record)
    return out


def _csv_value(case: dict[str, Any], column: str) -> str:
    value = case.get(column)
    if column in INTEGER_COLUMNS and value is not None:
        return str(int(value))
    return repr(float(math.nan if value is None else value))


def _write_record(out: Path, cases: list[dict[str, Any]], calibration: dict[str, Any]) -> None:
    """``calibration.csv`` and ``calibration.toml``: the cases, which later poolings read."""
    from dilatancy.closure_file import toml_text

    out.mkdir(parents=True, exist_ok=True)
    rows = [",".join(CASE_COLUMNS)]
    rows += [",".join(_csv_value(c, k) for k in CASE_COLUMNS) for c in cases]
    atomic_write(out / "calibration.csv", lambda t: t.write_text("\n".join(rows) + "\n"))
    record = {"calibration": calibration, "data": cases}
    atomic_write(
        out / "calibration.toml",
        lambda t: t.write_text(
            toml_text(record, "homogeneous-shear cases of dilatancy dem calibrate")
        ),
    )


def fit_and_write_closure(
    cases: list[dict[str, Any]],
    calibration: dict[str, Any],
    out: Path,
    record_on_failure: bool = True,
) -> dict[str, Any]:
    """Fit the closure and the friction law to homogeneous-shear cases; write
    ``calibration.csv``, ``calibration.toml`` (the cases), ``closure.toml`` and
    ``calibration.png`` in ``out``.

    With ``record_on_failure`` (a calibration run) the cases are written first, and kept
    when no closure can be fitted (a later pooling can use them), and the closure and figure
    of an earlier attempt in ``out`` are removed; without it (a pooling) nothing is written
    unless the fit succeeds.

    The errors of ``phi`` and ``mu`` are pooled over the cases of each packing
    (:func:`pooled_errors`).  Drifting cases are left out, and so is a packing left with
    fewer than two inertia numbers.  Packings of several seeds at one pressure are
    combined as independent samples, with their scatter beyond their own errors measured
    (:func:`~dilatancy.closure_fit.combine_packings`; the report's ``packings`` table).
    The closure written is the first acceptable fit (see
    :mod:`dilatancy.closure_fit`) of :data:`CLOSURE_PREFERENCE` ((3.5), the power law, the
    threshold form), else the best by chi-square per degree of freedom among the fits with
    degrees of freedom left, marked ``acceptable = false``.
    """
    from dilatancy.closure_file import write_closure_file
    from dilatancy.closure_fit import (
        combine_packings,
        fit_closure,
        fit_friction_law,
        quasi_static_packings,
    )

    cases = pooled_errors(cases, int(calibration.get("blocks", 3)))
    if record_on_failure:
        _write_record(out, cases, calibration)
        for name in ("closure.toml", "calibration.png"):  # an earlier attempt's, not these
            (out / name).unlink(missing_ok=True)
    usable_cases = [c for c in cases if not c["drifting"]]
    excluded = [case_name(c["pressure"], c["inertia_number"]) for c in cases if c["drifting"]]
    kept: dict[tuple[float, Any], list[dict[str, Any]]] = {}
    for c in usable_cases:
        kept.setdefault((c["pressure"], c.get("seed")), []).append(c)
    usable_cases = [c for group in kept.values() if len(group) >= 2 for c in group]
    # A packing left with one inertia number cannot be extrapolated to I = 0.
    alone = [
        case_name(p, group[0]["inertia_number"]) + ("" if seed is None else f" (seed {seed})")
        for (p, seed), group in kept.items()
        if len(group) < 2
    ]
    where = (
        f"; the cases are in {out / 'calibration.csv'} (pool them with another run: "
        "dem fit-closure)"
        if record_on_failure
        else "; nothing written"
    )
    if not usable_cases:
        raise DemError(
            f"no packing keeps two non-drifting inertia numbers (drifting: "
            f"{', '.join(excluded) or 'none'}){where}"
        )
    packings = quasi_static_packings(usable_cases)
    points, scatter = combine_packings(packings)
    fits = {}
    for form in CLOSURE_PREFERENCE:
        try:
            fits[form] = fit_closure(points, form, dimension=int(calibration.get("dimension", 3)))
        except ParameterError as exc:
            fits[form] = exc
    usable = {k: f for k, f in fits.items() if not isinstance(f, Exception)}
    if not usable:
        raise DemError(f"no closure could be fitted: {fits['nott-jackson-1992']}{where}")
    chosen = next(
        (k for k in CLOSURE_PREFERENCE if k in usable and usable[k].acceptable),
        None,
    )
    if chosen is None:  # the best test passed by a fit with something left to test
        tested = {k: f for k, f in usable.items() if f.dof > 0} or usable
        chosen = min(tested, key=lambda k: tested[k].chi2 / max(tested[k].dof, 1))
    fit = usable[chosen]
    friction = fit_friction_law(usable_cases)
    report: dict[str, Any] = {
        "closure": {"form": chosen, **fit.values, "stderr": fit.stderr},
        "fits": {
            k: (
                {"error": str(f)}
                if isinstance(f, Exception)
                else {
                    **f.values,
                    "stderr": f.stderr,
                    "correlation": f.correlation.tolist(),
                    "chi2": f.chi2,
                    "dof": f.dof,
                    "probability": f.probability,
                    "rms_phi": f.rms,
                    "at_bound": list(f.at_bound),
                    "acceptable": f.acceptable,
                }
            )
            for k, f in fits.items()
        },
        "friction": {
            "law": "mu = mu_s + b_mu I",
            "mu_s": friction.intercept,
            "mu_s_err": friction.intercept_err,
            "b_mu": friction.slope,
            "b_mu_err": friction.slope_err,
            "chi2": friction.chi2,
            "dof": friction.dof,
        },
        "calibration": {
            "stress_unit": "the working pressure's unit (rho_p g d_p with gravity)",
            "pressure_measured": "P_yy (normal stress on the shear planes)",
            **calibration,
            "steady_cases": sum(bool(c["steady"]) for c in cases),
            "cases": len(cases),
            "excluded_as_drifting": excluded,
            "excluded_as_alone": alone,
            "cases_fitted": len(usable_cases),
        },
        "quasi_static": points,
        "data": cases,
    }
    if scatter.dof > 0:
        report["packings"] = {
            "scatter": scatter.std,
            "chi2_without_scatter": scatter.chi2,
            "dof": scatter.dof,
            "probability_without_scatter": scatter.probability,
            "quasi_static": packings,
        }
    comment = (
        "Critical-state closure p_c = Pi(phi) calibrated by dilatancy dem calibrate:\n"
        "homogeneous simple shear at controlled P_yy, phi extrapolated linearly to I -> 0.\n"
        f"Chosen form: {chosen} (chi2 {fit.chi2:.3g} for {fit.dof} dof, "
        f"P = {fit.probability:.3g}; acceptable: {fit.acceptable})."
    )
    if not record_on_failure:
        _write_record(out, cases, calibration)
    write_closure_file(report, out / "closure.toml", comment)
    try:
        from dilatancy.plotting import plot_calibration, save_figure
    except ImportError:  # matplotlib is optional; an older figure would not be this fit's
        (out / "calibration.png").unlink(missing_ok=True)
    else:
        save_figure(plot_calibration(cases, points, usable, friction), out / "calibration.png")
    return report
