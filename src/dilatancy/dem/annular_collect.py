"""From the raw output of a DEM annular-shear run to profile files.

Profiles in the continuum solver's conventions: rings of ``bin_width`` from the inner
wall surface, values at ring centres ``r``; ``u`` the azimuthal velocity over ``u_w``,
``phi`` the area (2-D) or volume (3-D) fraction from the exact part of each particle
inside each ring (:func:`~dilatancy.dem.binning.ring_profiles`).  Steady state is
detected on the inner-wall torque and the velocity profile (as the plane-shear runs do on
the wall shear stress); averages and block standard errors over the steady samples.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dilatancy.dem.annular import DemAnnularShear
from dilatancy.dem.binning import covering_bin_edges, ring_profiles
from dilatancy.dem.collect import (
    STRESS_TOLERANCE,
    VELOCITY_TOLERANCE,
    averaging_window,
    load_config,
)
from dilatancy.dem.lammps import DemError, read_time_averages
from dilatancy.dem.steady import block_average, steady_start
from dilatancy.io import read_json
from dilatancy.rheology.inertia import inertia_number

__all__ = [
    "PROFILE_COLUMNS",
    "AnnularSamples",
    "collect_annular",
    "load_annular_config",
    "read_annular_samples",
    "steady_annular_sample",
]

Array = NDArray[np.float64]
PROFILE_COLUMNS = ["r", "u", "phi", "u_err", "phi_err", "inertia_number"]


def load_annular_config(directory: Path) -> DemAnnularShear:
    """The run's inputs from ``config.json``."""
    return load_config(directory, DemAnnularShear)


@dataclass
class AnnularSamples:
    """Sampled profiles and wall data, one row per sample."""

    strain: Array  # (n,) u_w t / (R_o - R_i)
    phi: Array  # (n, rings)
    u: Array  # (n, rings), azimuthal velocity in u_w
    torque: Array  # (n, 2) torque of the flow on the inner, outer wall (total)
    radial_force: Array  # (n, 2) radial force of the flow on the inner, outer wall
    angular_momentum: Array  # (n,) of the flowing particles about the axis (with spins)
    outer_radius: Array  # (n,) of the outer wall surface (moves with stress control)
    mean_phi: Array  # (n,) between the wall surfaces
    edges: Array  # (rings + 1,) ring radii, up to the smallest outer radius of the run


def _dumps(directory: Path) -> dict[int, Path]:
    found = {}
    for path in (directory / "raw").glob("dump.*.txt"):
        match = re.fullmatch(r"dump\.(\d+)\.txt", path.name)
        if match:
            found[int(match.group(1))] = path
    return found


def smallest_annulus(directory: Path) -> float:
    """``R_o - R_i`` of the smallest annulus over the wall samples of a run."""
    config = load_annular_config(directory)
    walls = read_time_averages(sorted(directory.glob("walls*.txt")))
    if not walls:
        raise DemError(f"{directory}: no wall data")
    outer = min(row[4] for row in walls.values()) - config.outer_wall_diameter / 2
    return float(outer) - config.inner_radius


def read_annular_samples(
    directory: Path, config: DemAnnularShear, extent: float | None = None
) -> AnnularSamples:
    """Bin every dump of the run that has wall data, in step order."""
    walls = read_time_averages(sorted(directory.glob("walls*.txt")))
    dumps = _dumps(directory)
    steps = sorted(set(dumps) & set(walls))
    if len(steps) < 2:
        raise DemError(f"{directory}: fewer than 2 samples with both dumps and wall data")
    rows = np.array([walls[s] for s in steps])
    # Columns: torque and radial force on the inner wall, on the outer wall, and the mean
    # radius of the outer wall's centres (its surface is half a wall diameter inside).
    outer_radius = rows[:, 4] - config.outer_wall_diameter / 2
    # Rings cover the smallest annulus of the run (the outer wall moves under a stress),
    # all of it, at a width as close to the configured one as whole rings allow; pooled
    # runs share one ``extent`` (from the inner wall).
    smallest = float(outer_radius.min()) - config.inner_radius
    if extent is not None and not 0 < extent <= smallest:
        raise DemError(f"{directory}: rings to R_i + {extent:g} exceed its annulus {smallest:g}")
    edges = config.inner_radius + covering_bin_edges(
        smallest if extent is None else extent, config.bin_width
    )
    depth = config.depth if config.dimension == 3 else None
    out: dict[str, list] = {k: [] for k in ("phi", "u", "L", "mean")}
    for step, radius_out in zip(steps, outer_radius, strict=True):
        # id type radius mass x y z vx vy vz omegaz
        data = np.loadtxt(dumps[step], skiprows=9, ndmin=2)
        radius, mass, x, y = data[:, 2], data[:, 3], data[:, 4], data[:, 5]
        vx, vy, spin = data[:, 7], data[:, 8], data[:, 10]
        r = np.hypot(x, y)
        u_theta = (x * vy - y * vx) / r
        phi, u = ring_profiles(r, radius, u_theta / config.wall_speed, edges, depth)
        whole, _ = ring_profiles(
            r, radius, u_theta, np.array([config.inner_radius, radius_out]), depth
        )
        # Moment of inertia of a disc m a^2 / 2, of a sphere 2 m a^2 / 5.
        inertia = (0.5 if config.dimension == 2 else 0.4) * mass * radius**2
        out["L"].append(float(np.sum(mass * (x * vy - y * vx)) + np.sum(inertia * spin)))
        out["phi"].append(phi)
        out["u"].append(u)
        out["mean"].append(whole[0])
    dt = config.contact["timestep"]
    return AnnularSamples(
        strain=np.array(steps) * dt * config.shear_rate,
        phi=np.array(out["phi"]),
        u=np.array(out["u"]),
        torque=rows[:, [0, 2]],
        radial_force=rows[:, [1, 3]],
        angular_momentum=np.array(out["L"]),
        outer_radius=outer_radius,
        mean_phi=np.array(out["mean"]),
        edges=edges,
    )


def steady_annular_sample(samples: AnnularSamples, config: DemAnnularShear) -> int | None:
    """First steady sample (None if the run never became steady)."""
    torque = np.abs(samples.torque[:, 0])
    series = np.column_stack([torque, np.nan_to_num(samples.u)])
    scale = max(float(np.mean(torque[len(torque) // 2 :])), 1e-12)
    tolerance = np.r_[STRESS_TOLERANCE * scale, np.full(samples.u.shape[1], VELOCITY_TOLERANCE)]
    windows = math.ceil(config.strain_average - 1e-9)
    return steady_start(series, int(config.samples_per_strain), tolerance, min_windows=windows)


def _extrapolate(values: Array, centres: Array, at: float) -> float:
    """Linear extrapolation from the two rings nearest ``at``."""
    (a, b) = (0, 1) if at < centres.mean() else (-1, -2)
    slope = (values[b] - values[a]) / (centres[b] - centres[a])
    return float(values[a] + slope * (at - centres[a]))


def collect_annular(
    directory: Path, extent: float | None = None
) -> tuple[dict[str, Any], dict[str, Array]]:
    """Analyse an annular run directory: the summary and the profile columns.

    The caller writes them (:func:`dilatancy.dem.collect.collect`).  Wall stresses: the
    shear stress ``|T| / (2 pi R^2 D)`` and the normal stress ``|F_r| / (2 pi R D)`` at
    each wall surface (``D`` the depth in 3-D, 1 in 2-D: per unit length), their ratio,
    the slip velocities (extrapolated from the two nearest rings), the torque balance
    ``(T_inner + T_outer) / |T_inner|`` with its block error (zero in steady state), and
    the local inertia number ``|r d(u/r)/dr| d_p sqrt(rho_p / p)`` with ``p`` the mean of
    the two wall normal stresses (the radial balance makes ``p`` uniform).
    """
    config = load_annular_config(directory)
    samples = read_annular_samples(directory, config, extent)
    start = steady_annular_sample(samples, config)
    steady = start is not None
    first, n, blocks = averaging_window(samples.strain, start, config, directory)
    window = slice(first, None)
    phi, phi_err = block_average(samples.phi[window], blocks)
    u, u_err = block_average(samples.u[window], blocks)
    balance = (samples.torque[window, 0] + samples.torque[window, 1]) / np.abs(
        samples.torque[window, 0]
    ).mean()
    walls = np.column_stack(
        [
            np.abs(samples.torque[window]),
            np.abs(samples.radial_force[window]),
            balance,
            samples.mean_phi[window],
            samples.outer_radius[window],
        ]
    )
    wall, wall_err = block_average(walls, blocks)
    centres = 0.5 * (samples.edges[1:] + samples.edges[:-1])
    D = config.axial_length
    radii = (config.inner_radius, float(wall[6]))
    shear = [wall[i] / (2 * math.pi * radii[i] ** 2 * D) for i in (0, 1)]
    shear_err = [wall_err[i] / (2 * math.pi * radii[i] ** 2 * D) for i in (0, 1)]
    normal = [wall[2 + i] / (2 * math.pi * radii[i] * D) for i in (0, 1)]
    normal_err = [wall_err[2 + i] / (2 * math.pi * radii[i] * D) for i in (0, 1)]
    slips = (1.0 - _extrapolate(u, centres, radii[0]), _extrapolate(u, centres, radii[1]))
    pressure = 0.5 * (normal[0] + normal[1])
    omega = u / centres
    rate = np.abs(centres * np.gradient(omega, centres)) * config.wall_speed
    inertia = inertia_number(rate, pressure) if pressure > 0 else np.full_like(rate, np.nan)

    def wall_summary(i: int) -> dict[str, float]:
        return {
            "radius": float(radii[i]),
            "torque": float(wall[i] / D),
            "torque_err": float(wall_err[i] / D),
            "shear_stress": float(shear[i]),
            "shear_stress_err": float(shear_err[i]),
            "normal_stress": float(normal[i]),
            "normal_stress_err": float(normal_err[i]),
            "friction_ratio": float(shear[i] / normal[i]) if normal[i] > 0 else float("nan"),
            "slip_velocity": float(slips[i]),
        }

    summary: dict[str, Any] = {
        "flow": "annular-shear",
        "steady": steady,
        "steady_from_strain": float(samples.strain[first]),
        "strain_averaged": float(samples.strain[-1] - samples.strain[first]),
        "samples_averaged": n,
        "blocks": blocks,
        "bin_width": float(samples.edges[1] - samples.edges[0]),
        "dimension": config.dimension,
        "mean_phi_measured": float(wall[5]),
        "mean_phi_measured_err": float(wall_err[5]),
        "stress_controlled": config.stress_controlled,
        "outer_radius": float(wall[6]),
        "outer_radius_err": float(wall_err[6]),
        "torque_per": "unit depth (3-D) or total (2-D, forces per unit length)",
        "inner_wall": wall_summary(0),
        "outer_wall": wall_summary(1),
        "torque_balance": float(wall[4]),
        "torque_balance_err": float(wall_err[4]),
        "inertia_number_nominal": config.inertia_number,
        "inertia_number_local_median": float(np.nanmedian(inertia)),
        "inertia_number_local_max": float(np.nanmax(inertia)),
        "overlap_estimate": config.overlap * (max(normal) / config.pressure) ** (2 / 3),
    }
    meta = read_json(directory / "config.json")
    summary["lammps_version"] = meta.get("lammps_version", "unknown")
    summary["inputs"] = meta["inputs"]
    columns = {
        "r": centres,
        "u": u,
        "phi": phi,
        "u_err": u_err,
        "phi_err": phi_err,
        "inertia_number": inertia,
    }
    return summary, columns
