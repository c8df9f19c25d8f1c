"""The DEM pipeline end to end on the smoke preset (LAMMPS from PyPI): run, profile
format, resume after a kill, export for a cluster and collect."""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dilatancy.cli import main
from dilatancy.dem import preset
from dilatancy.dem.deck import FLOW_DENSITY
from dilatancy.dem.lammps import DemError
from dilatancy.dem.pipeline import export_run, run_plane_shear

pytest.importorskip("lammps")


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dem") / "smoke"
    summary = run_plane_shear(preset("smoke"), out)
    return out, summary


def test_smoke_profile_format_and_metadata(smoke_run):
    out, summary = smoke_run
    lines = (out / "profile.csv").read_text().splitlines()
    assert lines[0].split(",")[:5] == ["y", "u", "phi", "u_err", "phi_err"]
    data = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], [1.0, 3.0, 5.0, 7.0])  # bin centres, 2 d_p bins
    assert np.all((data[:, 2] > 0.3) & (data[:, 2] < 0.75))
    assert np.all(data[:, 3:5] >= 0)
    assert data[0, 1] > data[-1, 1]  # the medium moves with the top wall
    with xr.open_dataset(out / "profile.nc") as ds:
        assert ds.attrs["input_seed"] == preset("smoke").seed
        assert ds.attrs["lammps_version"].startswith("LAMMPS ")
        assert ds.attrs["strain_averaged"] > 0
        assert "top_wall_friction_ratio" in ds.attrs
    assert summary["top_wall"]["normal_stress"] > 0
    assert 0 < summary["mean_phi_measured"] < 0.62
    assert summary["inertia_number_local_median"] > 0


def test_local_inertia_number_is_the_shear_rate_over_the_root_of_the_pressure(smoke_run):
    """The profile's inertia number by hand: I = u_w |du/dy| d_p sqrt(rho_p / p), with the
    rate from the profile's own velocity and p the mean of the two walls' normal stresses
    (the y-balance makes it uniform without gravity; d_p = rho_p = 1 in the DEM units)."""
    out, summary = smoke_run
    data = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    y, u, inertia = data[:, 0], data[:, 1], data[:, 5]
    pressure = 0.5 * (
        summary["top_wall"]["normal_stress"] + summary["bottom_wall"]["normal_stress"]
    )
    rate = np.abs(np.gradient(u * preset("smoke").wall_speed, y))
    np.testing.assert_allclose(inertia, rate / math.sqrt(pressure), rtol=1e-12)


def test_wall_forces_close_the_momentum_balance_of_the_layer(smoke_run):
    """The x-momentum of the flowing spheres (from the dumps) changes by the impulse of the
    forces the two walls exert (from walls*.txt, averaged over every step of each sample
    interval): an independent check of the wall-force measurement."""
    out, _ = smoke_run
    derived = json.loads((out / "config.json").read_text())["derived"]
    interval = derived["sample_interval"] * derived["timestep"]
    force_on_flow = {}
    for path in out.glob("walls*.txt"):
        for row in np.atleast_2d(np.loadtxt(path)):
            force_on_flow[int(row[0])] = -(row[1] + row[4])  # minus (top + bottom), x
    momentum = {}
    for path in (out / "raw").glob("dump.*.txt"):
        atoms = np.loadtxt(path, skiprows=9)  # id type radius x y z vx vy vz
        flow = atoms[:, 1] <= 3
        mass = FLOW_DENSITY * 4.0 / 3.0 * np.pi * atoms[flow, 2] ** 3
        momentum[int(path.name.split(".")[1])] = float(np.sum(mass * atoms[flow, 6]))
    steps = sorted(momentum)
    assert set(steps[1:]) <= set(force_on_flow)
    impulse = sum(force_on_flow[step] for step in steps[1:]) * interval
    change = momentum[steps[-1]] - momentum[steps[0]]
    total_mass = FLOW_DENSITY * derived["particles"] * np.pi / 6  # order of magnitude
    assert abs(change) > 0.05 * total_mass * derived["wall_speed"]  # the layer was set moving
    assert impulse == pytest.approx(change, rel=0.05)


def test_resume_after_losing_the_last_segment_reproduces_the_run(smoke_run, tmp_path):
    """Resume from the last restart: rerunning the lost segment gives the same profile."""
    out, _ = smoke_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    assert len(manifest["segments"]) >= 2
    manifest["segments"] = manifest["segments"][:-1]  # as if killed during the last one
    (copy / "manifest.json").write_text(json.dumps(manifest))
    (copy / "profile.csv").unlink()
    run_plane_shear(preset("smoke"), copy, resume=True)
    np.testing.assert_array_equal(
        np.loadtxt(copy / "profile.csv", delimiter=",", skiprows=1),
        np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1),
    )


@pytest.mark.parametrize("damaged", ["manifest.json", "config.json"])
def test_resume_with_a_damaged_run_file_is_one_line(smoke_run, tmp_path, capsys, damaged):
    """--resume of a run whose manifest.json or config.json is damaged (a truncated write
    by another program, an edit) names the file; nothing runs, no traceback."""
    out, _ = smoke_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / damaged).write_text((copy / damaged).read_text()[:-7])
    code = main(["dem", "plane-shear", "--preset", "smoke", "--output", str(copy), "--resume"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1
    assert f"{damaged} is damaged: not valid JSON" in err[0]


def _processes_in(directory):
    """PIDs of processes whose working directory is ``directory``."""
    found = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                if os.readlink(proc / "cwd") == str(directory):
                    found.append(int(proc.name))
            except OSError:
                continue
    return found


def test_kill_and_resume_from_the_command_line(tmp_path):
    out = tmp_path / "killed"
    args = [
        "dem",
        "plane-shear",
        "--preset",
        "smoke",
        "--strain-average",
        "2.0",
        "--output",
        str(out),
    ]
    proc = subprocess.Popen(
        [sys.executable, "-m", "dilatancy.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    manifest = out / "manifest.json"
    deadline = time.time() + 60
    while time.time() < deadline:
        if manifest.exists() and json.loads(manifest.read_text() or "{}").get("segments"):
            break
        time.sleep(0.05)
    time.sleep(0.1)  # into the next segment: LAMMPS is running
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    assert proc.returncode != 0
    done = len(json.loads(manifest.read_text())["segments"])
    assert not (out / "profile.csv").exists()  # killed before the end
    assert _processes_in(out) == []  # no LAMMPS left running there
    assert main([*args, "--resume"]) == 0
    final = json.loads(manifest.read_text())["segments"]
    assert [s["segment"] for s in final] == list(range(1, len(final) + 1))
    assert len(final) >= done and (out / "profile.csv").exists()


def test_existing_run_and_changed_options_are_refused(smoke_run, capsys):
    out, _ = smoke_run
    assert main(["dem", "plane-shear", "--preset", "smoke", "--output", str(out)]) != 0
    assert "already holds a run" in capsys.readouterr().err
    assert (
        main(
            [
                "dem",
                "plane-shear",
                "--preset",
                "smoke",
                "--seed",
                "7",
                "--output",
                str(out),
                "--resume",
            ]
        )
        != 0
    )
    assert "other options: --seed 20200217 (asked 7)" in capsys.readouterr().err


def test_gravity_smoke(tmp_path):
    summary = run_plane_shear(preset("smoke", gravity=True, normal_stress=5.0), tmp_path / "g")
    # The top wall carries the imposed normal stress on average.
    assert summary["top_wall"]["normal_stress"] == pytest.approx(5.0, rel=0.2)
    assert summary["antisymmetry_error"] is None


def test_export_runs_as_one_deck_and_collects(tmp_path):
    config = preset("smoke")
    out = export_run(config, tmp_path / "cluster", ranks=4)
    deck = (out / "in.plane_shear").read_text()
    assert "jump SELF segment_loop" in deck and "write_restart restart/segment" in deck
    assert "srun lmp -in in.plane_shear" in (out / "job.slurm").read_text()
    # The segments a run here would take at most: 1.5 strain units in segments of 0.5.
    assert "variable segment loop 3" in deck
    from dilatancy.dem.lammps import run_lammps

    with pytest.raises(DemError, match="already holds a run or an export"):
        export_run(config, out, ranks=4)
    run_lammps(out / "in.plane_shear", out, ranks=1)
    # Collected elsewhere (as a run still going would be), the run directory is untouched;
    # collected in place, the same profile.
    before = sorted(p.name for p in out.iterdir())
    elsewhere = tmp_path / "peek"
    assert main(["dem", "collect", str(out), "--output", str(elsewhere)]) == 0
    assert sorted(p.name for p in out.iterdir()) == before
    assert main(["dem", "collect", str(out)]) == 0
    data = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == 4 and np.all(np.isfinite(data[:, :5]))
    assert (elsewhere / "profile.csv").read_bytes() == (out / "profile.csv").read_bytes()


def test_two_ranks_give_a_profile(tmp_path):
    summary = run_plane_shear(
        preset("smoke", strain_average=0.5, strain_steady=0.0), tmp_path / "mpi", ranks=2
    )
    assert summary["samples_averaged"] >= 4


def test_combine_seeds(smoke_run, tmp_path, capsys):
    """Two seeds pooled: the mean of the two profiles, errors from their scatter."""
    out, _ = smoke_run
    other = tmp_path / "seed2"
    run_plane_shear(preset("smoke", seed=7), other)
    combined = tmp_path / "combined"
    own = (out / "profile.csv").read_bytes()
    assert main(["dem", "collect", str(out), str(other), "--output", str(combined)]) == 0
    assert (out / "profile.csv").read_bytes() == own  # a run's own profile is left as it is
    a = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    b = np.loadtxt(other / "profile.csv", delimiter=",", skiprows=1)
    c = np.loadtxt(combined / "profile.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(c[:, 1], 0.5 * (a[:, 1] + b[:, 1]))
    np.testing.assert_allclose(c[:, 3], np.abs(a[:, 1] - b[:, 1]) / 2)  # std/sqrt(2), 2 runs
    summary = json.loads((combined / "summary.json").read_text())
    assert summary["seeds"] == [preset("smoke").seed, 7]
    assert main(["dem", "collect", str(out), str(out), "--output", str(combined)]) != 0
    assert "share a seed" in capsys.readouterr().err
    assert main(["dem", "collect", str(out), str(other)]) != 0
    assert "needs --output" in capsys.readouterr().err
    assert main(["dem", "collect", str(out), str(other), "--output", str(other)]) != 0
    assert "is one of the runs it pools" in capsys.readouterr().err


def test_stress_controlled_without_gravity(tmp_path):
    """The top wall pushed by N without gravity: the walls carry N, the gap adjusts."""
    config = preset("smoke", stress_controlled=True, normal_stress=1.0)
    assert config.pressure == 1.0 and config.normal_stress_wall
    summary = run_plane_shear(config, tmp_path / "p")
    for wall in ("top_wall", "bottom_wall"):
        assert summary[wall]["normal_stress"] == pytest.approx(1.0, rel=0.2)
    assert summary["antisymmetry_error"] is not None
    # The bins cover the whole (smallest) gap, not the whole bins that fit in it: the
    # strip at the stationary wall, where a band may sit, is in the profile.
    from dilatancy.dem.collect import smallest_gap

    y = np.loadtxt(tmp_path / "p" / "profile.csv", delimiter=",", skiprows=1)[:, 0]
    width = summary["bin_width"]
    assert abs(width - config.bin_width) <= config.bin_width / (2 * y.size)
    np.testing.assert_allclose(y[-1] + width / 2, smallest_gap(tmp_path / "p"), rtol=1e-12)


def test_pooling_stress_controlled_runs_leaves_their_own_profiles(tmp_path):
    """Two stress-controlled seeds (gaps that differ) pool on the bins of the smaller gap,
    each run keeping its own profile over its own whole gap; a refused pooling (a shared
    seed) touches nothing."""
    from dilatancy.dem.collect import combine, smallest_gap

    runs = []
    for seed in (1, 2):
        config = preset("smoke", stress_controlled=True, normal_stress=1.0, seed=seed)
        run_plane_shear(config, tmp_path / f"s{seed}")
        runs.append(tmp_path / f"s{seed}")
    own = [(r / "profile.csv").read_bytes() for r in runs]
    summary = combine(runs, tmp_path / "pooled")
    assert [(r / "profile.csv").read_bytes() for r in runs] == own
    y = np.loadtxt(tmp_path / "pooled" / "profile.csv", delimiter=",", skiprows=1)[:, 0]
    extent = min(smallest_gap(r) for r in runs)
    np.testing.assert_allclose(y[-1] + summary["bin_width"] / 2, extent, rtol=1e-12)
    with pytest.raises(DemError, match="share a seed"):
        combine([runs[0], runs[0]], tmp_path / "again")
    assert not (tmp_path / "again").exists()
