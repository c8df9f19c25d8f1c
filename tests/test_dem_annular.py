"""DEM annular shear: ring binning (exact areas and volumes), inputs, and the pipeline end
to end on the smoke preset (2-D discs, a smooth outer wall, 3-D spheres)."""

import json
import shutil

import numpy as np
import pytest
import xarray as xr

from dilatancy.cli import main
from dilatancy.dem import binning
from dilatancy.dem.annular import (
    SMOOTH_WALL_DIAMETER,
    DemAnnularShear,
    annular_preset,
)
from dilatancy.dem.annular_collect import load_annular_config, read_annular_samples
from dilatancy.dem.binning import ring_areas, ring_profiles, shell_volumes
from dilatancy.errors import ParameterError

EDGES = np.arange(0.0, 15.0, 1.0)


# ---------------------------------------------------------------- ring binning
def test_ring_areas_sum_to_the_disc_and_match_monte_carlo():
    rng = np.random.default_rng(1)
    c, a = rng.uniform(0.0, 12.0, 300), rng.uniform(0.3, 0.7, 300)
    np.testing.assert_allclose(ring_areas(c, a, EDGES).sum(axis=1), np.pi * a**2, rtol=1e-12)
    # One disc straddling two edges, against sampled points (2e6: error ~ 5e-4).
    centre, radius = 2.7, 0.55
    points = rng.uniform(-radius, radius, (2_000_000, 2))
    points = points[(points**2).sum(axis=1) < radius**2]
    points[:, 0] += centre
    sampled = np.histogram(np.hypot(*points.T), EDGES)[0] / len(points) * np.pi * radius**2
    exact = ring_areas(np.array([centre]), np.array([radius]), EDGES)[0]
    np.testing.assert_allclose(exact, sampled, atol=2e-3)
    assert exact[2] > 0.7 and exact[3] > 0.1  # it really straddles r = 3


def test_a_disc_inside_the_first_circle_and_on_the_axis():
    # A disc holding the axis: its part inside r < 1 is the whole unit circle.
    inside = ring_areas(np.array([0.2]), np.array([1.5]), np.array([0.0, 1.0, 5.0]))[0]
    np.testing.assert_allclose(inside, [np.pi, np.pi * (1.5**2 - 1.0)], rtol=1e-12)


def test_shell_volumes_sum_to_the_sphere_converge_and_match_monte_carlo(monkeypatch):
    rng = np.random.default_rng(2)
    c, a = rng.uniform(0.0, 12.0, 200), rng.uniform(0.3, 0.7, 200)
    volumes = shell_volumes(c, a, EDGES)
    np.testing.assert_allclose(volumes.sum(axis=1), 4 / 3 * np.pi * a**3, rtol=1e-12)
    monkeypatch.setattr(binning, "_SHELL_NODES", 96)
    fine = shell_volumes(c, a, EDGES)
    assert np.max(np.abs(volumes - fine)) < 1e-7 * np.max(4 / 3 * np.pi * a**3)
    centre, radius = 3.3, 0.55
    points = rng.uniform(-radius, radius, (2_000_000, 3))
    points = points[(points**2).sum(axis=1) < radius**2]
    points[:, 0] += centre
    sampled = np.histogram(np.hypot(points[:, 0], points[:, 1]), EDGES)[0]
    sampled = sampled / len(points) * 4 / 3 * np.pi * radius**3
    exact = shell_volumes(np.array([centre]), np.array([radius]), EDGES)[0]
    np.testing.assert_allclose(exact, sampled, atol=1e-3)
    assert exact[2] > 0.05 and exact[3] > 0.5  # it straddles r = 3


def test_ring_profiles_weight_velocities_by_the_part_inside():
    # Two discs in one ring with different speeds: u is their area-weighted mean.
    phi, u = ring_profiles(
        np.array([5.0, 5.0]), np.array([0.4, 0.2]), np.array([1.0, 0.0]), np.array([4.0, 6.0])
    )
    area = np.pi * (0.4**2 + 0.2**2)
    np.testing.assert_allclose(phi, area / (np.pi * (36 - 16)), rtol=1e-12)
    np.testing.assert_allclose(u, 0.16 / 0.2, rtol=1e-12)


# ---------------------------------------------------------------- inputs
def test_inputs_are_checked_with_the_parameter_named():
    for bad, name in (
        ({"dimension": 4}, "dimension"),
        ({"outer_radius": 6.0}, "outer_radius - inner_radius"),
        ({"inner_radius": 1.0}, "inner_radius"),
        ({"mean_phi": 0.95}, "mean_phi"),
        ({"mean_phi": 0.7, "dimension": 3}, "mean_phi"),
        ({"dimension": 3, "depth": 2.5}, "depth"),
        ({"inertia_number": float("nan")}, "inertia_number"),
        ({"bin_width": 20.0}, "bin_width"),
    ):
        with pytest.raises(ParameterError, match=name):
            annular_preset("smoke", **bad)


def test_walls_are_touching_rings_at_their_surfaces():
    config = DemAnnularShear()
    for inner, diameter in ((True, config.wall_diameter), (False, config.wall_diameter)):
        radius, per_ring, rings = config.wall_ring(inner)
        spacing = 2 * radius * np.sin(np.pi / per_ring)
        assert 0.95 * diameter < spacing <= diameter
        assert rings == 1
        assert radius == (
            config.inner_radius - diameter / 2 if inner else config.outer_radius + diameter / 2
        )
    smooth = config.replace(smooth_outer_wall=True, dimension=3, depth=4.0, mean_phi=0.6)
    radius, per_ring, rings = smooth.wall_ring(False)
    assert radius == smooth.outer_radius + SMOOTH_WALL_DIAMETER / 2
    assert rings == round(4.0 / SMOOTH_WALL_DIAMETER)
    # The particle count gives the target mean phi over the annulus.
    assert config.particles * config.mean_particle_size / config.cell_size == pytest.approx(
        config.phi, rel=1e-3
    )
    assert config.wall_speed == pytest.approx(config.shear_rate * config.gap)
    assert config.rotation_period == pytest.approx(
        2 * np.pi * config.inner_radius / config.wall_speed
    )


# ---------------------------------------------------------------- the pipeline
lammps = pytest.importorskip("lammps")


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    from dilatancy.dem.pipeline import run_annular_shear

    out = tmp_path_factory.mktemp("annular") / "smoke"
    summary = run_annular_shear(annular_preset("smoke"), out)
    return out, summary


def test_smoke_profile_format_and_summary(smoke_run):
    out, summary = smoke_run
    header = (out / "profile.csv").read_text().splitlines()[0].split(",")
    assert header == ["r", "u", "phi", "u_err", "phi_err", "inertia_number"]
    data = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], 4.5 + np.arange(6))  # ring centres, R_i = 4
    assert np.all((data[:, 2] > 0.6) & (data[:, 2] < 0.9))  # area fractions of discs
    assert data[0, 1] > data[-1, 1]  # the medium turns with the inner wall
    assert np.all(data[:, 3:5] >= 0)
    with xr.open_dataset(out / "profile.nc") as ds:
        assert "r" in ds.coords and ds.attrs["flow"] == "annular-shear"
        assert ds.attrs["lammps_version"].startswith("LAMMPS ")
        assert "inner_wall_torque" in ds.attrs and "outer_wall_slip_velocity" in ds.attrs
    inner, outer = summary["inner_wall"], summary["outer_wall"]
    assert inner["normal_stress"] > 0 and outer["normal_stress"] > 0
    # The shear stress is T / (2 pi R^2) at each wall.
    assert inner["shear_stress"] == pytest.approx(inner["torque"] / (2 * np.pi * 4.0**2))
    assert outer["shear_stress"] == pytest.approx(outer["torque"] / (2 * np.pi * 10.0**2))
    assert abs(summary["torque_balance"]) < 0.3


def test_the_wall_torques_close_the_angular_momentum_balance(smoke_run):
    """Over each sample interval the angular momentum of the discs about the axis (orbital
    and spin, from the dumps) changes by the angular impulse of the two walls (from the
    per-atom forces and torques of the wall particles): an independent check of the torque
    measurement.  The contact law applies its tangential force at one radius from each
    centre, not at the contact point, so internal contacts do not conserve angular
    momentum exactly: the balance holds to O(overlap), here 1 %, not to roundoff."""
    out, _ = smoke_run
    config = load_annular_config(out)
    samples = read_annular_samples(out, config)
    derived = json.loads((out / "config.json").read_text())["derived"]
    interval = derived["sample_interval"] * derived["timestep"]
    change = np.diff(samples.angular_momentum)
    impulse = -samples.torque[1:].sum(axis=1) * interval
    assert np.abs(impulse).mean() > 1.0  # the walls do act
    slope = np.polyfit(impulse, change, 1)[0]
    assert slope == pytest.approx(1.0, abs=0.02)
    assert np.abs(change - impulse).sum() < 0.03 * np.abs(impulse).sum()
    # A wrong sign of either wall's torque would break it.
    wrong = -(samples.torque[1:, 0] - samples.torque[1:, 1]) * interval
    assert np.abs(change - wrong).sum() > 0.3 * np.abs(impulse).sum()


def test_resume_after_losing_the_last_segment_reproduces_the_run(smoke_run, tmp_path):
    from dilatancy.dem.pipeline import run_annular_shear

    out, _ = smoke_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["segments"] = manifest["segments"][:-1]
    (copy / "manifest.json").write_text(json.dumps(manifest))
    (copy / "profile.csv").unlink()
    run_annular_shear(annular_preset("smoke"), copy, resume=True)
    np.testing.assert_array_equal(
        np.loadtxt(copy / "profile.csv", delimiter=",", skiprows=1),
        np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1),
    )


def test_command_line_refuses_a_changed_or_plane_run(smoke_run, tmp_path, capsys):
    out, _ = smoke_run
    args = ["dem", "annular-shear", "--preset", "smoke", "--output", str(out), "--resume"]
    assert main([*args, "--seed", "3"]) == 1
    assert "--seed" in capsys.readouterr().err
    plane = tmp_path / "plane"
    plane.mkdir()
    (plane / "manifest.json").write_text("{}")
    (plane / "config.json").write_text(json.dumps({"inputs": {}}))
    assert (
        main(["dem", "annular-shear", "--preset", "smoke", "--output", str(plane), "--resume"]) == 1
    )
    err = capsys.readouterr().err
    assert "a run of plane-shear" in err and len(err.strip().splitlines()) == 1
    assert (
        main(
            [
                "dem",
                "annular-shear",
                "--preset",
                "smoke",
                "--dimension",
                "5",
                "--output",
                str(tmp_path / "x"),
            ]
        )
        == 1
    )
    assert "dimension must be 2" in capsys.readouterr().err


@pytest.mark.parametrize("control", [[], ["--stress-controlled"]], ids=["fixed", "stress"])
def test_export_runs_as_one_deck_and_collects(tmp_path, capsys, control):
    from dilatancy.dem.collect import collect
    from dilatancy.dem.lammps import run_lammps

    out = tmp_path / "exported"
    args = ["dem", "annular-shear", "--preset", "smoke", *control, "--export", str(out)]
    assert main(args) == 0
    assert "in.annular_shear" in capsys.readouterr().out
    assert "srun lmp -in in.annular_shear" in (out / "job.slurm").read_text()
    run_lammps(out / "in.annular_shear", out)
    summary = collect(out)
    assert summary["flow"] == "annular-shear" and summary["samples_averaged"] >= 4


@pytest.mark.parametrize(
    "overrides",
    [{"smooth_outer_wall": True}, {"dimension": 3, "depth": 3.0}],
    ids=["smooth-outer-wall", "spheres"],
)
def test_smooth_outer_wall_and_spheres(tmp_path, overrides):
    from dilatancy.dem.pipeline import run_annular_shear

    config = annular_preset("smoke", **overrides)
    summary = run_annular_shear(config, tmp_path / "run")
    data = np.loadtxt(tmp_path / "run" / "profile.csv", delimiter=",", skiprows=1)
    edges = config.inner_radius + np.arange(data.shape[0] + 1) * config.bin_width
    rings = np.pi * np.diff(edges**2) * (config.depth if config.dimension == 3 else 1.0)
    # The ring fractions add up to the measured mean (both from the exact parts inside).
    assert np.sum(data[:, 2] * rings) / rings.sum() == pytest.approx(
        summary["mean_phi_measured"], rel=1e-6
    )
    low, high = (0.45, 0.66) if config.dimension == 3 else (0.7, 0.9)
    assert low < summary["mean_phi_measured"] < high
    assert data[0, 1] > data[-1, 1]
    assert summary["outer_wall"]["torque"] > 0


def test_stress_control_holds_the_radial_stress_on_the_outer_wall(tmp_path):
    """The outer wall's servo: its radius moves, and the radial stress on it averages to
    ``N`` (within the block error and the smoke run's short average)."""
    from dilatancy.dem.pipeline import run_annular_shear

    config = annular_preset("smoke", stress_controlled=True, normal_stress=2.0)
    summary = run_annular_shear(config, tmp_path / "run")
    samples = read_annular_samples(tmp_path / "run", config)
    assert np.ptp(samples.outer_radius) > 0.01  # the wall moved
    outer = summary["outer_wall"]
    assert outer["normal_stress"] == pytest.approx(2.0, abs=0.1 + 3 * outer["normal_stress_err"])
    assert summary["outer_radius"] == pytest.approx(samples.outer_radius[-10:].mean(), abs=0.05)
    # Rings cover the smallest annulus of the run, all of it, at about the configured width.
    data = np.loadtxt(tmp_path / "run" / "profile.csv", delimiter=",", skiprows=1)
    width = summary["bin_width"]
    assert abs(width - config.bin_width) <= config.bin_width / (2 * data.shape[0])
    assert data[-1, 0] + width / 2 == pytest.approx(samples.outer_radius.min(), abs=1e-12)


def test_seeds_combine_and_the_profile_feeds_the_annular_fit(smoke_run, tmp_path, capsys):
    from dilatancy.dem.pipeline import run_annular_shear

    out, _ = smoke_run
    second = tmp_path / "seed2"
    run_annular_shear(annular_preset("smoke", seed=2), second)
    pooled = tmp_path / "pooled"
    assert main(["dem", "collect", str(out), str(second), "--output", str(pooled)]) == 0
    header = (pooled / "profile.csv").read_text().splitlines()[0]
    assert header.startswith("r,u,phi,u_err,phi_err")
    with xr.open_dataset(pooled / "profile.nc") as ds:
        assert "r" in ds.coords
    runs = [np.loadtxt(d / "profile.csv", delimiter=",", skiprows=1) for d in (out, second)]
    combined = np.loadtxt(pooled / "profile.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(combined[:, 1], 0.5 * (runs[0][:, 1] + runs[1][:, 1]))
    # The annular fit reads the r column; a (3.5) closure with a range for discs.
    summary = json.loads((out / "summary.json").read_text())
    data = runs[0]
    fit_json = tmp_path / "fit.json"
    args = [
        "fit", str(out / "profile.csv"), "--flow", "annular-shear",
        "--inner-radius", "4", "--outer-radius", f"{summary['outer_radius']!r}",
        "--phi-min", "0.6", "--phi-max", "0.9069", "--alpha", "0.01",
        "--mean-phi", f"{summary['mean_phi_measured']!r}",
        "--wall-phi", f"{float(data[0, 2])!r}", "--outer-phi", f"{float(data[-1, 2])!r}",
        "--free", "slip,friction-ratio", "--bin-width", "1", "--output", str(fit_json),
    ]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    fitted = json.loads(fit_json.read_text())
    assert fitted["dof"] == 2 * data.shape[0] - 2
    assert fitted["slip"]["value"] >= 0 and 0 < fitted["friction_ratio"]["value"] <= 1
