"""Inputs of a homogeneous-shear calibration: :class:`DemCalibration` (defaults,
validation, the quantities derived from the inputs: contact law, time step, shear rate,
segment lengths, strain budgets), the one-line help of each input for the command line,
the presets ``smoke`` and ``quick``, the seeds of the packings of a run's pressures and
the names of its cases.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from dilatancy.dem.config import (
    EFFECTIVE_MASS,
    ROLLING_HELP,
    check_rolling_friction,
    check_strain_steady_and_seed,
    contact_parameters,
    from_preset,
    particle_set,
    rolling_parameters,
)
from dilatancy.errors import ParameterError
from dilatancy.rheology.inertia import shear_rate_at_inertia_number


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
    rolling_friction : float
        Rolling resistance ``mu_r`` in [0, 1], as in the plane-shear runs
        (:func:`~dilatancy.dem.config.rolling_parameters`); 0 (default): none.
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
    rolling_friction: float = 0.0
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
        check_rolling_friction(self)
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
    def rolling(self) -> dict[str, float] | None:
        """The rolling resistance (:func:`~dilatancy.dem.config.rolling_parameters`)."""
        return rolling_parameters(self.contact, self.overlap, self.rolling_friction, self.dimension)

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
        return float(shear_rate_at_inertia_number(inertia_number, pressure))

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
    "working_pressure": "pressure where the stiffness gives `overlap` (the plane-shear one)",
    "friction": "contact friction coefficient (default 0.5)",
    "restitution": "normal restitution coefficient (default 0.7)",
    "overlap": "overlap / d_p at the working pressure (default 0.005)",
    "rolling_friction": ROLLING_HELP,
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


#: Step between the seeds of the packings of a run's pressures.
PACKING_SEED_STRIDE = 7919


def packing_seed(seed: int, pressures: Sequence[float], pressure: float) -> int:
    """Seed of the initial configuration of ``pressure`` in a run of ``pressures``."""
    return int(seed) + PACKING_SEED_STRIDE * list(pressures).index(pressure)


def case_name(pressure: float, inertia_number: float) -> str:
    return f"p{pressure:g}_I{inertia_number:g}"
