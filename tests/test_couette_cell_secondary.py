"""The coupled secondary-flow experiment (docs/couette_cell_secondary.py, MODEL.md 10.3, not
yet in the library): the structural zero of stage A (phi natural at every wall: a pure
swirl), phi held at its wall value, the sense of the vortex, the slice mass balance, the
loaded lid's load condition, and (slow) the mesh convergence of the vortex strength and the
torque on graded meshes."""

import importlib.util
import math
from pathlib import Path

import pytest

ngsolve = pytest.importorskip("ngsolve")

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "couette_cell_secondary.py"


def _experiment():
    spec = importlib.util.spec_from_file_location("couette_cell_secondary", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def experiment():
    return _experiment()


@pytest.fixture(scope="module")
def coarse(experiment):
    """6 x 3 elements of order 3 (phi of order 2), radial nodes R_i + G s^3."""
    return experiment.run(6, 3, log=lambda line: None)


def test_stage_a_is_a_pure_swirl(coarse):
    """phi natural at every wall: u_r = u_z = 0, div u = 0 and phi = phi(z) to round-off,
    while the swirl is O(1) (MODEL.md 10.1)."""
    zero = coarse["stage_a_zero"]
    assert zero["ur"] < 1e-9
    assert zero["uz"] < 1e-9
    assert zero["th"] < 1e-12
    assert zero["phi_r"] < 1e-10
    assert coarse["mid_height"]["ut"][0] > 0.1


def test_phi_takes_its_wall_value(coarse):
    """Imposed strongly: phi(R_i, z) = phi_0 at every height, and phi >= phi_0 inside
    (dilated at the wall only)."""
    assert coarse["phi_wall_error"] < 1e-12
    assert coarse["phi_min"] > coarse["phi_0"] - 1e-9


def test_vortex_sense(coarse):
    """One toroidal cell: up along the inner cylinder, outward under the lid, down in the
    outer part of the gap (Krishnaraj & Nott 2016: opposite to the uppermost Taylor vortex
    of a fluid)."""
    uz = coarse["mid_height"]["uz"]
    radii = coarse["mid_height_radii"]
    assert uz[0] > 0  # at the inner cylinder
    assert min(u for u, x in zip(uz, radii, strict=True) if x >= 10) < 0
    assert coarse["ur_lid"] > 0
    assert coarse["psi_max"] > 0
    assert coarse["flux_mid"] > 0


def test_slice_mass_balance(coarse):
    """psi(R_o, z) is the net mass flux through a horizontal slice: zero in the continuum;
    the discrete defect is a small fraction of the vortex."""
    assert coarse["psi_Ro_defect"] < 0.02 * coarse["psi_max"]


def test_pressure_follows_the_critical_state(coarse):
    """The secondary flow is slow (th / gdot ~ 1e-7), so (2.9c) gives p = p_c to that
    order; p and p_c are separate fields of the discrete system."""
    p, pc = coarse["mid_height"]["p"], coarse["mid_height"]["pc"]
    assert max(abs(a - b) / b for a, b in zip(p, pc, strict=True)) < 1e-5


@pytest.fixture(scope="module")
def loaded(experiment):
    """The same mesh with the loaded lid (``constraint="load"``): the mass free, the mean
    normal stress on the lid held at N; 4 steps of the continuation (2 halve once)."""
    return experiment.run(6, 3, steps=4, constraint="load", log=lambda line: None)


def test_loaded_lid_carries_n(experiment, coarse, loaded):
    """The load condition: the mean of -sigma_zz = p - sigma'_zz over the lid (weighted by
    r; point values by quadrature, not the form's row) is N in stage A and in stage B, to the
    solver's tolerance.  The fixed-mass cell is not loaded at N: its lid carries about 57,
    and p alone on the lid is not -sigma_zz once the meridional flow runs."""
    n = experiment.N
    assert abs(loaded["stage_a_levels"]["lid_normal"] - n) < 1e-9 * n
    assert abs(loaded["lid_normal"] - n) < 1e-9 * n
    assert coarse["lid_normal"] > 2 * n
    assert abs(loaded["lid_p"] - loaded["lid_normal"]) > 1e-3 * n


def test_loaded_lid_frees_the_mass(coarse, loaded):
    """Fixed mass: the mean phi of stage B is stage A's to round-off.  Loaded lid: the mass
    taken out of the dilated wall layer leaves the cell, and p at mid-height stays near its
    hydrostatic value N + phi (H - z) instead of doubling."""
    assert abs(coarse["mean_phi"] - coarse["stage_a_levels"]["mean_phi"]) < 1e-12
    assert loaded["mean_phi"] < loaded["stage_a_levels"]["mean_phi"] - 1e-3
    assert abs(loaded["p_mid"] / loaded["stage_a_levels"]["p_mid"] - 1) < 0.02
    assert coarse["p_mid"] / coarse["stage_a_levels"]["p_mid"] > 2


def test_loaded_stage_a_is_a_pure_swirl(loaded):
    """The load condition keeps the structural zero of stage A (MODEL.md 10.1)."""
    zero = loaded["stage_a_zero"]
    assert zero["ur"] < 1e-9
    assert zero["uz"] < 1e-9
    assert zero["th"] < 1e-12
    assert zero["phi_r"] < 1e-10


def test_loaded_vortex_sense(loaded):
    """The loaded lid's vortex turns the same way as the fixed-mass one."""
    assert loaded["psi_max"] > 0
    assert loaded["flux_mid"] > 0
    assert loaded["ur_lid"] > 0
    assert loaded["psi_Ro_defect"] < 0.02 * loaded["psi_max"]


def observed_order(values, sizes):
    """The order q with |f1 - f2| / |f2 - f3| = (n1^-q - n2^-q) / (n2^-q - n3^-q) for
    meshes of n1 < n2 < n3 elements (bisection; refinement ratios need not be equal)."""
    d12, d23 = abs(values[0] - values[1]), abs(values[1] - values[2])
    target = d12 / d23
    n1, n2, n3 = sizes

    def ratio(q):
        return (n1**-q - n2**-q) / (n2**-q - n3**-q)

    lo, hi = 0.1, 12.0
    if not ratio(lo) < target < ratio(hi):
        return lo if target <= ratio(lo) else hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def test_observed_order_helper():
    sizes = (6, 12, 24)
    values = [1.0 + 3.0 * n**-3.5 for n in sizes]
    assert math.isclose(observed_order(values, sizes), 3.5, rel_tol=1e-6)


@pytest.mark.slow
def test_mesh_convergence(experiment):
    """Order 3 (phi of order 2) on 8 x 4, 16 x 8, 24 x 12 graded meshes (about 6 min on 2
    cores): the torque, the mid-height flux and the rms meridional speed converge at an
    observed order of at least 2.5, and the slice mass defect falls with the mesh."""
    sizes = (8, 16, 24)
    runs = [experiment.run(n, 3, log=lambda line: None) for n in sizes]
    for key in ("torque", "flux_mid", "speed_rms"):
        assert observed_order([r[key] for r in runs], sizes) > 2.5, key
    defects = [r["psi_Ro_defect"] for r in runs]
    assert defects[0] > defects[1] > defects[2]
