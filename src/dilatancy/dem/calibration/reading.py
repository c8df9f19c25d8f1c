"""Reading a calibration's outputs: the time series of a case from its segments' raw
files (samples, coordination, velocity profiles), steady-state detection, the steady
averages of a case with block standard errors (:class:`CaseResult`), and the inputs of a
calibration directory (its ``config.json``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.dem.calibration.config import DemCalibration
from dilatancy.dem.calibration.deck import PROFILE_BINS, particle_volume
from dilatancy.dem.collect import inputs_as
from dilatancy.dem.lammps import DemError, read_time_averages
from dilatancy.dem.steady import block_average, steady_start
from dilatancy.rheology import inertia

Array = NDArray[np.float64]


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
        inertia_number_measured=float(inertia.inertia_number(gdot, mean[2])),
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
