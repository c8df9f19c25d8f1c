"""Rolling resistance of the DEM contacts (``rolling_friction``, ``pair_style granular``).

Tiny LAMMPS decks (a few spheres, a few hundred steps): ``pair_style granular`` as
:func:`~dilatancy.dem.deck.granular_pair_style` writes it gives the forces and the
trajectories of ``gran/hertz/history``, and its rolling resistance stops a rolling
contact at the rate its torque cap ``mu_r R_eff F_n`` predicts.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from dilatancy.dem.calibration import DemCalibration, calibration_preset
from dilatancy.dem.calibration.deck import segment_deck
from dilatancy.dem.config import contact_parameters, preset, rolling_parameters
from dilatancy.dem.deck import data_file, granular_pair_style, pair_style, setup_deck
from dilatancy.errors import ParameterError

pytest.importorskip("lammps")

from dilatancy.dem.lammps import run_lammps

CONTACT = contact_parameters(1.0, 0.005, 0.7)
FRICTION = 0.5


def _read_dump(path: Path) -> np.ndarray:
    """Snapshots of a text ``dump custom`` (sorted by id): an array (snapshot, atom, column)."""
    lines = path.read_text().splitlines()
    snapshots, k = [], 0
    while k < len(lines):
        count = int(lines[k + 3])
        rows = lines[k + 9 : k + 9 + count]
        snapshots.append([[float(v) for v in row.split()] for row in rows])
        k += 9 + count
    return np.array(snapshots)


def _run(
    tmp_path: Path,
    name: str,
    atoms: list[tuple[int, float, float, float, float, float]],
    motion: list[tuple[tuple[float, float, float], tuple[float, float, float]]],
    pair: str,
    steps: int,
    body: list[str],
    columns: str,
) -> np.ndarray:
    """Run ``atoms`` (type, diameter, density, x, y, z) with velocities and spins
    ``motion`` under ``pair`` for ``steps``; every step's ``columns`` of each atom."""
    directory = tmp_path / name
    directory.mkdir()
    extent = max(max(abs(a[k]) for a in atoms) for k in (3, 4, 5)) + 5.0
    box = ((-extent, extent),) * 3
    (directory / "data.txt").write_text(data_file("rolling test", atoms, 1, box))
    lines = [
        "units lj",
        "atom_style sphere",
        "dimension 3",
        "boundary p p p",
        "newton off",
        "read_data data.txt",
        "comm_modify vel yes",
        "neighbor 0.3 bin",
        "neigh_modify delay 0 every 1 check yes",
        f"timestep {CONTACT['timestep']!r}",
        pair,
    ]
    for n, (v, w) in enumerate(motion, start=1):
        lines += [
            f"group atom{n} id {n}",
            f"velocity atom{n} set {v[0]!r} {v[1]!r} {v[2]!r}",
            f"set atom {n} omega {w[0]!r} {w[1]!r} {w[2]!r}",
        ]
    lines += [
        *body,
        f"dump out all custom 1 out.txt id {columns}",
        "dump_modify out sort id format float %.17g",
        f"run {steps}",
    ]
    (directory / "in.test").write_text("\n".join(lines) + "\n")
    run_lammps(directory / "in.test", directory)
    return _read_dump(directory / "out.txt")[:, :, 1:]


# Two contacts held still (no time integration), each pressed with a normal velocity and
# sheared by the spins: one sticks (its tangential spring loads for the whole run), one
# slides (the spring reaches the Coulomb cap at once).  i at the origin side, j along n.
NORMALS = (np.array([0.6, 0.8, 0.0]), np.array([0.0, 0.6, -0.8]))
RADII = ((0.5, 0.55), (0.45, 0.5))
OVERLAPS = (0.005, 0.01)
HELD = [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 2e-4)),
    ((-0.02 * 0.6, -0.02 * 0.8, 0.0), (1e-4, -2e-4, 1e-4)),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 3.0)),
    ((0.0, 0.01 * 0.6, -0.01 * 0.8), (2.0, -1.0, 0.5)),
]


def _held_pairs() -> list[tuple[int, float, float, float, float, float]]:
    atoms = []
    for k, (n, (ri, rj), delta) in enumerate(zip(NORMALS, RADII, OVERLAPS, strict=True)):
        origin = np.array([10.0 * k, 0.0, 0.0])
        for r, centre in ((ri, origin), (rj, origin + (ri + rj - delta) * n)):
            atoms.append((1, 2 * r, 1.0, *map(float, centre)))
    return atoms


def _held(tmp_path: Path, name: str, pair: str, steps: int = 300) -> np.ndarray:
    return _run(tmp_path, name, _held_pairs(), HELD, pair, steps, [], "fx fy fz tqx tqy tqz")


def test_granular_style_gives_the_contact_forces_of_gran_hertz_history(tmp_path: Path) -> None:
    """Same normal, damping and tangential forces every step, sticking and sliding; the
    torque differs only by its arm: ``R - delta/2`` (centre of the overlap) against ``R``."""
    reference = _held(tmp_path, "gran", pair_style(CONTACT, FRICTION))
    granular = _held(tmp_path, "granular", granular_pair_style(CONTACT, FRICTION))
    no_rolling = {"k_roll": 10.0, "gamma_roll": 1.0, "mu_roll": 0.0}
    rolling_zero = _held(tmp_path, "rolling0", granular_pair_style(CONTACT, FRICTION, no_rolling))
    force, torque = reference[:, :, :3], reference[:, :, 3:]
    scale = np.abs(force).max()
    assert np.abs(force[-1, 2]).max() > 0.1  # the contacts carry load
    assert np.abs(granular[:, :, :3] - force).max() < 1e-9 * scale
    arms = [
        1 - delta / (2 * r)
        for (ri, rj), delta in zip(RADII, OVERLAPS, strict=True)
        for r in (ri, rj)
    ]
    expected = torque * np.array(arms)[None, :, None]
    assert np.abs(granular[:, :, 3:] - expected).max() < 1e-9 * np.abs(torque).max()
    # The sticking contact's spring loads over the run (a wrong spring law would show).
    tangential = force - np.einsum("sai,i->sa", force, NORMALS[0])[..., None] * NORMALS[0]
    growth = np.linalg.norm(tangential[-1, 0]) / np.linalg.norm(tangential[1, 0])
    assert growth > 10
    # rolling sds with mu_roll = 0 adds nothing.
    np.testing.assert_array_equal(rolling_zero, granular)


def test_granular_style_with_another_tangential_law_fails_the_comparison(
    tmp_path: Path,
) -> None:
    """The comparison can fail: ``tangential linear_history`` (spring without the contact
    radius) or a tangential damping ratio of 1 give other forces."""
    reference = _held(tmp_path, "gran", pair_style(CONTACT, FRICTION), steps=100)
    base = granular_pair_style(CONTACT, FRICTION)
    ratio = f"{CONTACT['gamma_t'] / CONTACT['gamma_n']!r} {FRICTION!r}"
    assert ratio in base
    for name, pair in (
        ("linear", base.replace("mindlin", "linear_history")),
        ("damping", base.replace(ratio, f"1.0 {FRICTION!r}")),
    ):
        other = _held(tmp_path, name, pair, steps=100)
        error = np.abs(other[:, :, :3] - reference[:, :, :3]).max()
        assert error > 1e-3 * np.abs(reference[:, :, :3]).max(), name


# Free pairs colliding obliquely with spins (sticking and sliding contacts; approach
# speeds of the working pressure's velocity scale, peak overlaps 0.5-1.4 % of d_p),
# integrated until well after they separate.
COLLISIONS = [  # d_i, d_j, offset along x, approach speed, spin of i (z), spin of j (x)
    (1.0, 1.0, 0.0, 0.3, 0.0, 0.0),
    (1.0, 1.1, 0.3, 0.5, 2.0, 0.0),
    (0.9, 1.0, 0.6, 0.3, -3.0, 1.0),
    (1.1, 0.9, 0.1, 0.2, 5.0, -2.0),
    (1.0, 1.0, 0.8, 0.4, 0.0, 3.0),
]


def _collisions(tmp_path: Path, name: str, pair: str) -> np.ndarray:
    atoms, motion = [], []
    for k, (di, dj, b, u, wi, wj) in enumerate(COLLISIONS):
        x = 10.0 * k
        atoms.append((1, di, 1.0, x, 0.0, 0.0))
        atoms.append((1, dj, 1.0, x + b, 0.5 * (di + dj) + 0.05, 0.0))
        motion += [((0.0, 0.0, 0.0), (0.0, 0.0, wi)), ((0.0, -u, 0.0), (wj, 0.0, 0.0))]
    body = ["fix integrate all nve/sphere"]
    columns = "x y z vx vy vz omegax omegay omegaz"
    return _run(tmp_path, name, atoms, motion, pair, 1000, body, columns)


def test_granular_style_gives_the_collisions_of_gran_hertz_history(tmp_path: Path) -> None:
    """After the collisions: velocity changes within 1e-4 of their size (normal and
    tangential impulses), spin changes within 1.5 % (the torque arm ``R - delta/2``: a peak
    delta / 2R of 1.4 %), positions within 1e-4 d_p; the same with ``rolling sds`` at
    ``mu_roll = 0``."""
    reference = _collisions(tmp_path, "gran", pair_style(CONTACT, FRICTION))
    start, end = reference[0], reference[-1]
    dv, dw = np.abs(end[:, 3:6] - start[:, 3:6]).max(), np.abs(end[:, 6:] - start[:, 6:]).max()
    assert dv > 0.1 and dw > 0.1
    no_rolling = {"k_roll": 10.0, "gamma_roll": 1.0, "mu_roll": 0.0}
    for name, rolling in (("granular", None), ("rolling0", no_rolling)):
        other = _collisions(tmp_path, name, granular_pair_style(CONTACT, FRICTION, rolling))[-1]
        assert np.abs(other[:, 3:6] - end[:, 3:6]).max() < 1e-4 * dv
        assert np.abs(other[:, 6:] - end[:, 6:]).max() < 1.5e-2 * dw
        assert np.abs(other[:, :3] - end[:, :3]).max() < 1e-4


def _rolling_pair(tmp_path: Path, name: str, mu_r: float, steps: int) -> np.ndarray:
    """Two unit spheres pressed together by the working overlap, held in place, spinning
    in opposite senses about z (no slip at the contact: pure relative rolling)."""
    delta, spin = 0.005, 1.0
    atoms = [(1, 1.0, 1.0, 0.0, 0.0, 0.0), (1, 1.0, 1.0, 1.0 - delta, 0.0, 0.0)]
    motion = [((0.0, 0.0, 0.0), (0.0, 0.0, spin)), ((0.0, 0.0, 0.0), (0.0, 0.0, -spin))]
    rolling = rolling_parameters(CONTACT, 0.005, mu_r)
    pair = granular_pair_style(CONTACT, FRICTION, rolling)
    body = ["fix integrate all nve/sphere", "fix hold all setforce 0.0 0.0 0.0"]
    return _run(tmp_path, name, atoms, motion, pair, steps, body, "omegaz tqz")


def test_rolling_resistance_stops_a_rolling_contact_at_its_torque_cap(tmp_path: Path) -> None:
    """Without rolling resistance the counter-rotating pair keeps its spins (no slip, no
    tangential force); with ``mu_r`` the spins fall at ``mu_r R_eff F_n / I`` (the capped
    torque; ``I = 0.4 m R^2``, ``F_n = K_n sqrt(R_eff) delta^(3/2)``)."""
    free = _rolling_pair(tmp_path, "free", 0.0, 200)
    np.testing.assert_allclose(free[:, 0, 0], 1.0, atol=1e-12)
    mu_r, steps = 0.1, 200
    rolling = _rolling_pair(tmp_path, "rolling", mu_r, steps)
    spin = rolling[:, 0, 0]
    # Held still at the overlap 0.005 (no normal velocity): F_n = K_n sqrt(R_eff) delta^1.5.
    normal_force = CONTACT["kn"] * math.sqrt(0.25) * 0.005**1.5
    cap = mu_r * 0.25 * normal_force
    inertia = 0.4 * (math.pi / 6) * 0.5**2
    rate = cap / inertia
    # Past the spring's loading (a few steps), the torque sits at its cap.
    torque = np.abs(rolling[:, 0, 1])
    np.testing.assert_allclose(torque[20:], cap, rtol=1e-9)
    t = np.arange(len(spin)) * CONTACT["timestep"]
    slope = np.polyfit(t[20:], spin[20:], 1)[0]
    assert slope == pytest.approx(-rate, rel=1e-6)
    assert spin[-1] < 1.0 - 0.5 * rate * t[-1]  # it decelerates
    np.testing.assert_allclose(rolling[:, 1, 0], -spin, rtol=1e-12)  # equal and opposite


def test_rolling_parameters_and_range() -> None:
    """No rolling resistance at mu_r = 0; the spring and dashpot of the tangential law at
    the working overlap; mu_r outside [0, 1] refused, naming the option."""
    assert rolling_parameters(CONTACT, 0.005, 0.0) is None
    r = rolling_parameters(CONTACT, 0.005, 0.2)
    assert r is not None
    a_w = math.sqrt(0.25 * 0.005)
    assert r["k_roll"] == pytest.approx(CONTACT["kt"] * a_w)
    assert r["gamma_roll"] == pytest.approx(math.pi / 12 * CONTACT["gamma_t"] * a_w)
    assert r["mu_roll"] == 0.2
    for bad in (-0.1, 1.5, float("nan"), float("inf")):
        with pytest.raises(ParameterError, match="rolling_friction must be in"):
            preset("smoke", rolling_friction=bad)
        with pytest.raises(ParameterError, match="rolling_friction must be in"):
            calibration_preset("smoke", rolling_friction=bad)


def test_decks_without_rolling_resistance_keep_gran_hertz_history(tmp_path: Path) -> None:
    """mu_r = 0 writes the decks of before (``gran/hertz/history``, no granular style);
    mu_r > 0 writes ``pair_style granular`` with ``rolling sds`` in every stage that has
    friction."""
    plain, rolling = preset("smoke"), preset("smoke", rolling_friction=0.1)
    deck = setup_deck(plain, "data.initial", "prepared.restart")
    assert "granular" not in deck and deck.count("pair_style gran/hertz/history") == 2
    deck = setup_deck(rolling, "data.initial", "prepared.restart")
    assert deck.count("pair_style gran/hertz/history") == 1  # the frictionless compression
    assert deck.count("pair_style granular") == 1 and " rolling sds " in deck
    calibration = DemCalibration(pressures=(1.0,), rolling_friction=0.1)
    assert " rolling sds " in segment_deck(calibration, 1.0, 1e-2, "a", "b", 1)
    deck = segment_deck(DemCalibration(pressures=(1.0,)), 1.0, 1e-2, "a", "b", 1)
    c = DemCalibration(pressures=(1.0,)).contact
    expected = (
        f"pair_style gran/hertz/history {c['kn']!r} {c['kt']!r} {c['gamma_n']!r} "
        f"{c['gamma_t']!r} 0.5 1\npair_coeff * *\n"
    )
    assert expected in deck


def test_rolling_friction_recorded_and_resume_refuses_another(tmp_path: Path) -> None:
    """config.json records mu_r and the rolling coefficients; a resume with another mu_r
    is refused naming the option."""
    from dilatancy.dem.calibration.runner import run_calibration
    from dilatancy.dem.lammps import DemError

    config = calibration_preset(
        "smoke", pressures=(1.0,), inertia_numbers=(0.05,), rolling_friction=0.1
    )
    out = tmp_path / "run"
    run_calibration(config, out, ranks=1)
    record = json.loads((out / "config.json").read_text())
    assert record["inputs"]["rolling_friction"] == 0.1
    assert record["mu_roll"] == 0.1 and record["k_roll"] > 0
    with pytest.raises(DemError, match=re.escape("rolling_friction 0.1 (asked 0.2)")):
        run_calibration(config.replace(rolling_friction=0.2), out, ranks=1, resume=True)
