"""From the raw output of a DEM run to profile files.

Reads ``config.json``, the wall-force files (``walls*.txt``) and the particle dumps
(``raw/dump.<step>.txt``) of a run directory, whether it ran here (segments) or on a
cluster (one deck), and writes ``profile.csv``, ``profile.nc`` and ``summary.json``.
Profiles use bins of ``bin_width`` from the top (moving) wall plane, values at bin
centres, ``phi`` by slab volume; steady state is detected on the top-wall shear stress
and the velocity profile, and the averages and their block standard errors are taken
over the steady samples.
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from dilatancy.conventions import provenance
from dilatancy.dem.binning import covering_bin_edges, slab_profiles
from dilatancy.dem.config import DemPlaneShear
from dilatancy.dem.lammps import DemError, read_time_averages
from dilatancy.dem.steady import block_average, steady_start
from dilatancy.errors import ParameterError
from dilatancy.io import read_json, write_csv, write_json, write_netcdf
from dilatancy.rheology.inertia import inertia_number

__all__ = ["PROFILE_COLUMNS", "Samples", "collect", "combine", "load_config", "read_samples"]

Array = NDArray[np.float64]
T = TypeVar("T")
PROFILE_COLUMNS = ["y", "u", "phi", "u_err", "phi_err", "inertia_number"]

#: Stationarity tolerances of the steady-state detector: velocity in u_w, stress relative.
VELOCITY_TOLERANCE = 0.05
STRESS_TOLERANCE = 0.15


def load_config(directory: Path, kind: type[T] = DemPlaneShear) -> T:
    """The run's inputs from ``config.json``, as a ``kind`` (the plane-shear inputs by
    default)."""
    path = directory / "config.json"
    if not path.exists():
        raise DemError(f"{directory} is not a DEM run directory (no config.json)")
    return inputs_as(path, kind)


#: What each kind of run directory is called in messages.
RUN_KINDS = {
    "DemPlaneShear": "DEM plane-shear",
    "DemAnnularShear": "DEM annular-shear",
    "DemCalibration": "calibration",
}


def inputs_as(path: Path, kind: type[T]) -> T:
    """The ``inputs`` of a ``config.json`` as a ``kind``, or a :class:`DemError` saying
    the file holds another kind of run (a calibration's inputs given to a shear run, say)."""
    record = read_json(path)
    try:
        return kind(**record["inputs"])
    except ParameterError as exc:  # the right kind, an input out of today's range
        raise DemError(f"{path}: {exc}") from None
    except (TypeError, KeyError, ValueError):
        inputs = record.get("inputs") if isinstance(record, dict) else None
        label = RUN_KINDS.get(kind.__name__, kind.__name__)
        if isinstance(inputs, dict) and "pressures" in inputs and label != "calibration":
            raise DemError(
                f"{path.parent} holds a calibration (dem calibrate), not a {label} run: "
                "its cases are read by dem fit-closure"
            ) from None
        raise DemError(
            f"{path.parent}: its config.json does not hold the inputs of a {label} run "
            "(another kind of run, or a damaged file)"
        ) from None


@dataclass
class Samples:
    """Sampled profiles and wall data, one row per sample (shear strain ``strain``)."""

    strain: Array  # (n,)
    phi: Array  # (n, bins)
    u: Array  # (n, bins), in u_w
    gap: Array  # (n,) distance between the wall planes
    top_force: Array  # (n, 3) force of the flow on the top wall
    bottom_force: Array  # (n, 3)
    edges: Array  # (bins + 1,)
    mean_phi: Array  # (n,) particle volume between the wall planes / (L D W)


def read_samples(directory: Path, config: DemPlaneShear, extent: float | None = None) -> Samples:
    """Bin every dump of the run (steps with wall data only), in step order.

    The bins cover ``[0, extent]`` (default: the smallest gap of the run) at a width as
    close to ``config.bin_width`` as whole bins allow; runs pooled share one extent.
    """
    walls = read_time_averages(sorted(directory.glob("walls*.txt")))
    dumps = {}
    for path in (directory / "raw").glob("dump.*.txt"):
        match = re.fullmatch(r"dump\.(\d+)\.txt", path.name)
        if match:
            dumps[int(match.group(1))] = path
    steps = sorted(set(dumps) & set(walls))
    if len(steps) < 2:
        raise DemError(f"{directory}: fewer than 2 samples with both dumps and wall data")
    dt = config.contact["timestep"]
    area = config.length * config.depth
    # Bins cover the smallest gap of the run (the top wall moves under a normal stress),
    # all of it, at a width as close to the configured one as whole bins allow: the wall
    # file's top-wall centre height gives the gap, top_y - d_w.
    smallest_gap = min(walls[step][6] for step in steps) - config.wall_diameter
    if extent is not None and not 0 < extent <= smallest_gap:
        raise DemError(f"{directory}: bins to y = {extent:g} exceed its gap {smallest_gap:g}")
    edges = covering_bin_edges(smallest_gap if extent is None else extent, config.bin_width)
    out: dict[str, list] = {k: [] for k in ("phi", "u", "gap", "top", "bottom", "mean_phi")}
    for step in steps:
        data = np.loadtxt(dumps[step], skiprows=9, ndmin=2)
        kind, radius, Y, vx = data[:, 1], data[:, 2], data[:, 4], data[:, 6]
        flow = kind <= 3
        top_plane = Y[kind == 5].mean() - config.wall_diameter / 2
        bottom_plane = Y[kind == 4].mean() + config.wall_diameter / 2
        y = top_plane - Y[flow]
        phi, u = slab_profiles(y, radius[flow], vx[flow] / config.wall_speed, edges, area)
        gap = top_plane - bottom_plane
        whole, _ = slab_profiles(y, radius[flow], vx[flow], np.array([0.0, gap]), area)
        out["phi"].append(phi)
        out["u"].append(u)
        out["gap"].append(gap)
        out["mean_phi"].append(whole[0])
        out["top"].append(walls[step][0:3])
        out["bottom"].append(walls[step][3:6])
    return Samples(
        strain=np.array(steps) * dt * config.shear_rate,
        phi=np.array(out["phi"]),
        u=np.array(out["u"]),
        gap=np.array(out["gap"]),
        top_force=np.array(out["top"]),
        bottom_force=np.array(out["bottom"]),
        edges=edges,
        mean_phi=np.array(out["mean_phi"]),
    )


def steady_sample(samples: Samples, config: DemPlaneShear) -> int | None:
    """First steady sample (None if the run never became steady)."""
    area = config.length * config.depth
    tau = np.abs(samples.top_force[:, 0]) / area
    series = np.column_stack([tau, np.nan_to_num(samples.u)])
    scale = max(float(np.mean(tau[len(tau) // 2 :])), 1e-12)
    tolerance = np.r_[STRESS_TOLERANCE * scale, np.full(samples.u.shape[1], VELOCITY_TOLERANCE)]
    windows = math.ceil(config.strain_average - 1e-9)  # one window per strain unit
    return steady_start(series, int(config.samples_per_strain), tolerance, min_windows=windows)


def averaging_window(
    strain: Array, start: int | None, config: Any, directory: Path
) -> tuple[int, int, int]:
    """``(first sample, samples, blocks)`` averaged: from the steady start, or, when the run
    never became steady, the last ``strain_average`` units and none of the first
    ``strain_steady`` (the same window in a finished run; a run still going, collected
    early, is not averaged over its transient)."""
    wanted = round(config.strain_average * int(config.samples_per_strain))
    if start is None:
        past_transient = int(np.searchsorted(strain, config.strain_steady + 1e-9))
        if past_transient >= strain.size:
            raise DemError(
                f"{directory}: not steady, and at strain {strain[-1]:.2f} not yet past "
                f"strain_steady = {config.strain_steady:g}: nothing to average yet"
            )
        first = max(0, strain.size - wanted, past_transient)
    else:
        first = start
    n = strain[first:].size
    blocks = int(min(config.blocks, max(2, n // 2)))
    if n < 2 * blocks:
        raise DemError(f"{directory}: only {n} samples to average (need {2 * blocks})")
    return first, n, blocks


def _extrapolate(values: Array, centres: Array, at: float) -> float:
    """Linear extrapolation from the two bins nearest ``at``."""
    (a, b) = (0, 1) if at < centres.mean() else (-1, -2)
    slope = (values[b] - values[a]) / (centres[b] - centres[a])
    return float(values[a] + slope * (at - centres[a]))


def _wall_summary(stress: Array, err: Array, i: int, slip: float) -> dict[str, float]:
    """Shear and normal stress (columns ``i``, ``i + 1``), their ratio and the slip."""
    return {
        "shear_stress": float(stress[i]),
        "shear_stress_err": float(err[i]),
        "normal_stress": float(stress[i + 1]),
        "normal_stress_err": float(err[i + 1]),
        "friction_ratio": float(stress[i] / stress[i + 1]),
        "slip_velocity": float(slip),
    }


def run_flow(directory: Path) -> str:
    """The flow of a run directory: ``plane-shear`` or ``annular-shear`` (``config.json``)."""
    path = directory / "config.json"
    if not path.exists():
        raise DemError(f"{directory} is not a DEM run directory (no config.json)")
    return read_json(path).get("flow", "plane-shear")


def smallest_gap(directory: Path) -> float:
    """The smallest gap between the wall planes over the samples of a plane run."""
    config = load_config(directory)
    walls = read_time_averages(sorted(directory.glob("walls*.txt")))
    if not walls:
        raise DemError(f"{directory}: no wall data")
    return min(row[6] for row in walls.values()) - config.wall_diameter


def collect(
    directory: str | Path, output: str | Path | None = None, extent: float | None = None
) -> dict[str, Any]:
    """Analyse a run directory and write ``profile.csv``, ``profile.nc``, ``summary.json``
    (plane or annular shear, as its ``config.json`` says) into ``output`` (default: the
    run directory).  A run still going can be collected into another directory: what it
    has written so far is analysed and the run is left as it was.

    Returns the summary.
    """
    directory = Path(directory)
    target = directory if output is None else Path(output)
    if run_flow(directory) == "annular-shear":
        from dilatancy.dem.annular_collect import collect_annular

        summary, columns = collect_annular(directory, extent)
        _write_profile(
            target,
            columns["r"],
            columns["u"],
            columns["phi"],
            columns["u_err"],
            columns["phi_err"],
            columns["inertia_number"],
            summary,
            coordinate="r",
        )
        return summary
    config = load_config(directory)
    samples = read_samples(directory, config, extent)
    start = steady_sample(samples, config)
    steady = start is not None
    first, n, blocks = averaging_window(samples.strain, start, config, directory)
    window = slice(first, None)
    area = config.length * config.depth
    phi, phi_err = block_average(samples.phi[window], blocks)
    u, u_err = block_average(samples.u[window], blocks)
    stresses = np.column_stack(
        [
            np.abs(samples.top_force[window, 0]) / area,
            np.abs(samples.top_force[window, 1]) / area,
            np.abs(samples.bottom_force[window, 0]) / area,
            np.abs(samples.bottom_force[window, 1]) / area,
            samples.gap[window],
            samples.mean_phi[window],
        ]
    )
    stress, stress_err = block_average(stresses, blocks)
    centres = 0.5 * (samples.edges[1:] + samples.edges[:-1])
    gap = float(stress[4])
    # Local inertia number from the measured shear rate and pressure.
    shear_rate = np.abs(np.gradient(u * config.wall_speed, centres))
    if config.gravity:
        pressure = (
            stress[1]
            + np.concatenate([[0.0], np.cumsum(0.5 * (phi[1:] + phi[:-1]) * np.diff(centres))])
            + phi[0] * centres[0]
        )
    else:
        pressure = np.full_like(centres, 0.5 * (stress[1] + stress[3]))
    inertia = inertia_number(shear_rate, pressure)
    half = n // 2
    drift = np.nanmax(
        np.abs(
            samples.u[first : first + half].mean(axis=0) - samples.u[first + half :].mean(axis=0)
        )
    )
    summary: dict[str, Any] = {
        "steady": steady,
        "steady_from_strain": float(samples.strain[first]),
        "strain_averaged": float(samples.strain[-1] - samples.strain[first]),
        "samples_averaged": n,
        "blocks": blocks,
        "bin_width": float(samples.edges[1] - samples.edges[0]),
        "gap": gap,
        "mean_phi_measured": float(stress[5]),
        "top_wall": _wall_summary(stress, stress_err, 0, 1.0 - _extrapolate(u, centres, 0.0)),
        "bottom_wall": _wall_summary(stress, stress_err, 2, _extrapolate(u, centres, gap)),
        "inertia_number_nominal": config.inertia_number,
        "inertia_number_local_median": float(np.nanmedian(inertia)),
        "inertia_number_local_max": float(np.nanmax(inertia)),
        "velocity_drift_between_halves": float(drift),
        "antisymmetry_error": None if config.gravity else float(np.nanmax(np.abs(u + u[::-1] - 1))),
        "overlap_estimate": config.overlap
        * (max(stress[1], stress[3]) / config.pressure) ** (2 / 3),
    }
    meta_path = directory / "config.json"
    meta = read_json(meta_path)
    summary["lammps_version"] = meta.get("lammps_version", "unknown")
    summary["inputs"] = meta["inputs"]
    _write_profile(target, centres, u, phi, u_err, phi_err, inertia, summary)
    return summary


def _write_profile(
    directory: Path,
    centres: Array,
    u: Array,
    phi: Array,
    u_err: Array,
    phi_err: Array,
    inertia: Array,
    summary: dict[str, Any],
    error_kind: str = "block standard error",
    coordinate: str = "y",
) -> None:
    """Write ``profile.csv``, ``profile.nc`` (summary in the attributes), ``summary.json``.

    ``coordinate``: ``y`` (plane shear, from the moving wall plane) or ``r`` (annular
    shear, from the axis).
    """
    c = coordinate
    where = "bin centre, from the moving wall plane" if c == "y" else "ring centre, from the axis"
    ds = xr.Dataset(
        {
            "u": (c, u, {"units": "u_w"}),
            "phi": (c, phi, {"units": "1"}),
            "u_err": (c, u_err, {"units": "u_w", "long_name": f"{error_kind} of u"}),
            "phi_err": (c, phi_err, {"units": "1", "long_name": f"{error_kind} of phi"}),
            "inertia_number": (c, inertia, {"units": "1", "long_name": "local I"}),
        },
        coords={c: (c, centres, {"units": "d_p", "long_name": where})},
    )
    flat = {k: v for k, v in summary.items() if not isinstance(v, (dict, list))}
    for key, value in summary.items():
        if key != "inputs" and isinstance(value, dict):
            flat.update({f"{key}_{k}": v for k, v in value.items()})
    flat.update({f"input_{k}": v for k, v in summary["inputs"].items()})
    ds.attrs.update(flat)
    directory.mkdir(parents=True, exist_ok=True)
    write_csv(ds, directory / "profile.csv", [c, *PROFILE_COLUMNS[1:]])
    flow = "plane shear" if c == "y" else "annular shear"
    write_netcdf(ds, directory / "profile.nc", f"DEM {flow}: binned steady profile", "collect")
    # Its inputs are the summary's own "inputs" (the run's configuration, defaults included).
    write_json({"provenance": provenance("collect"), **summary}, directory / "summary.json")


def combine(directories: list[Path], output: Path) -> dict[str, Any]:
    """Pool independent runs (e.g. several seeds) into one profile in ``output``.

    Each run is collected on its own (into a scratch directory, its own profile left as it
    is), over the smallest gap of all of them; the combined profile is the mean over runs and its
    errors are the standard error of that mean from the scatter between runs (which also
    covers a band that wanders between walls in a small cell).  The runs must have the
    same inputs apart from ``seed``.
    """
    if len(directories) < 2:
        raise DemError("combining needs at least two run directories")
    if any(Path(output).resolve() == Path(d).resolve() for d in directories):
        raise DemError(f"output {output} is one of the runs it pools: choose another")
    # The inputs and seeds first, from the runs' records: a pooling refused touches nothing.
    for d in directories:
        run_flow(Path(d))  # a DEM run directory, or a one-line error
    records = [read_json(Path(d) / "config.json") for d in directories]
    reference = {k: v for k, v in records[0]["inputs"].items() if k != "seed"}
    for d, record in zip(directories, records, strict=True):
        inputs = {k: v for k, v in record["inputs"].items() if k != "seed"}
        differ = sorted(k for k in {*inputs, *reference} if inputs.get(k) != reference.get(k))
        if differ:
            raise DemError(
                f"{d}: inputs differ from {directories[0]} beyond the seed: "
                + ", ".join(f"{k} {inputs.get(k)!r} against {reference.get(k)!r}" for k in differ)
            )
    seeds = [record["inputs"]["seed"] for record in records]
    if len(set(seeds)) != len(seeds):
        raise DemError("the runs share a seed: they are not independent")
    # Runs whose wall moved (stress control) are binned alike, to the smallest gap (or
    # annulus) of all of them, each into a scratch directory: a run's own profile (over
    # its own whole gap) is left as it is.
    if run_flow(Path(directories[0])) == "annular-shear":
        from dilatancy.dem.annular_collect import smallest_annulus

        extent = min(smallest_annulus(Path(d)) for d in directories)
    else:
        extent = min(smallest_gap(Path(d)) for d in directories)
    with tempfile.TemporaryDirectory() as scratch:
        targets = [Path(scratch) / str(i) for i in range(len(directories))]
        summaries = [
            collect(d, target, extent) for d, target in zip(directories, targets, strict=True)
        ]
        profiles = [
            np.loadtxt(t / "profile.csv", delimiter=",", skiprows=1, ndmin=2) for t in targets
        ]
    if any(not np.allclose(p[:, 0], profiles[0][:, 0]) for p in profiles):
        raise DemError("the runs' profiles are on different bins: they cannot be combined")
    stack = np.stack(profiles)  # (runs, bins, columns)
    n = stack.shape[0]
    mean = stack.mean(axis=0)
    err = stack.std(axis=0, ddof=1) / np.sqrt(n)
    summary: dict[str, Any] = {
        "runs": [str(d) for d in directories],
        "seeds": seeds,
        "steady_runs": sum(bool(s["steady"]) for s in summaries),
        "strain_averaged_total": float(sum(s["strain_averaged"] for s in summaries)),
        "bin_width": summaries[0].get("bin_width"),
        "inputs": {**summaries[0]["inputs"], "seed": None},
        "lammps_version": summaries[0]["lammps_version"],
        "per_run": [{k: v for k, v in s.items() if k != "inputs"} for s in summaries],
    }
    _write_profile(
        Path(output),
        mean[:, 0],
        mean[:, 1],
        mean[:, 2],
        err[:, 1],
        err[:, 2],
        mean[:, 5],
        summary,
        error_kind="standard error over runs",
        coordinate="r" if run_flow(Path(directories[0])) == "annular-shear" else "y",
    )
    return summary
