"""The secondary flow of the Couette cell (gravity with variable phi, dilatancy.fem.meridional,
MODEL.md 10.3): the structural zero of the pure swirl (phi natural at every wall), phi at its
wall value, the load on the lid, the sense of the vortex, the slice mass balance, the torque
balance, rate independence, the rigid base, the command line, and (slow) the agreement of
the vortex and the torque over three graded meshes."""

import math

import numpy as np
import pytest

ngsolve = pytest.importorskip("ngsolve")

from dilatancy.cli import main  # noqa: E402
from dilatancy.fem import CouetteCell, solve_couette_cell  # noqa: E402
from dilatancy.fem.solution import SecondaryFlowSolution  # noqa: E402

R_I, R_O, H, N = 20.0, 60.0, 20.0, 23.0
PHI_0 = 0.58


def cell(**changes):
    """The small cell of docs/couette_cell.md ("The secondary flow"): R_i = 20, R_o = 60,
    H = 20, K = 1.65, mu_w/mu = 0.33, phi_0 = 0.58, N = 23, a frictionless base."""
    given = {
        "slip": 1.65,
        "friction_ratio": 0.33,
        "wall_phi": PHI_0,
        "normal_stress": N,
        "base": "frictionless",
        "outer_slip": 0.0,
    }
    given.update(changes)
    return CouetteCell(R_I, R_O, H, **given)


@pytest.fixture(scope="module")
def coarse():
    """3 x 3 elements of order 3 (phi, p, p_c, th of order 2), radial nodes R_i + G s^3."""
    return solve_couette_cell(cell(), resolution=3, order=3)


def test_the_coupled_solver_is_chosen_for_gravity_with_variable_phi(coarse):
    assert isinstance(coarse, SecondaryFlowSolution)
    assert coarse.mesh_info["elements_z"] == 3  # 2 * resolution * H / G
    stages = {record["stage"] for record in coarse.history}
    assert "coupled, phi natural (a pure swirl)" in stages
    assert "coupled, phi to its wall value" in stages


def test_the_pure_swirl_is_exact_with_phi_natural(coarse):
    """Stage A from the swirl (MODEL.md 10.1): with phi natural at every wall the full
    system's solution is a pure swirl with phi = phi(z): u_r = u_z = th = 0 and phi
    independent of r to round-off, while the swirl is O(1)."""
    from dilatancy.fem.meridional import Meridional
    from dilatancy.fem.swirl import _mesh, _Swirl

    case = cell()
    mesh, _ = _mesh(ngsolve, case, 3)
    swirl = _Swirl(
        ngsolve, case.replace(constant_phi=True, wall_phi=0.6, outer_phi=None), mesh, 3, None, None
    )
    _, swirl_state = swirl.solve([], None, 1e-8)
    coupled = Meridional(ngsolve, case, mesh, 3)
    names = ("u_theta", "S_rt", "S_tz", "Lam_rt", "Lam_tz", "m_i", "m_o")
    state = coupled.pure_swirl(swirl_state, names, [], None, 1e-8)
    r, z = np.meshgrid(np.linspace(R_I, R_O, 41), np.linspace(0.0, H, 21))
    points = mesh(r.ravel(), z.ravel())

    def values(name):
        return np.asarray(state.components[coupled.index(name)](points)).reshape(r.shape)

    assert np.max(np.abs(values("u_r"))) < 1e-9
    assert np.max(np.abs(values("u_z"))) < 1e-9
    assert np.max(np.abs(values("th"))) < 1e-12
    phi = values("phi")
    assert np.max(np.abs(phi - phi[:, :1])) < 1e-10
    assert np.max(phi) - np.min(phi) > 1e-4  # phi does vary, with depth
    assert values("u_theta")[10, 0] > 0.1
    # against the column solved in z alone (solve_bvp): 9.7e-7 in phi, 7.0e-6 in p on 3 x 3
    # (1.3e-7 and 1.3e-6 on 6 x 6), against a variation of phi of 2.2e-4 with depth
    from dilatancy.fem.meridional import pure_swirl_column

    z_column, phi_column, p_column = pure_swirl_column(case)
    across = mesh(np.full(z_column.size, 0.5 * (R_I + R_O)), z_column)
    for name, column, tolerance in (("phi", phi_column, 3e-6), ("p", p_column, 2e-5)):
        solved = np.asarray(state.components[coupled.index(name)](across)).ravel()
        assert np.max(np.abs(solved - column)) < tolerance, name


def test_phi_takes_its_wall_value_and_is_dilated_at_the_wall_only(coarse):
    z = np.linspace(0.0, H, 41)
    wall = coarse.fields(np.full(z.shape, R_I), z)["phi"]
    assert np.max(np.abs(wall - PHI_0)) < 1e-12
    r, zz = np.meshgrid(np.linspace(R_I, R_O, 81), z)
    assert np.min(coarse.fields(r, zz)["phi"]) > PHI_0 - 1e-9


def test_the_lid_carries_the_load_and_the_mass_is_free(coarse):
    """The mean of -sigma_zz = p + mu (Lam_rr + Lam_tt) over the lid, by quadrature of point
    values (not the form's row), is N; p alone is not (sigma'_zz is not zero under the lid
    once the meridional flow runs); the mass drawn out of the dilated layer leaves the cell,
    so the mean phi is below the hydrostatic column's."""
    from dilatancy.fem.meridional import hydrostatic_start

    lid = coarse.lid_means()
    assert abs(lid["normal_stress"] - N) < 1e-9 * N
    assert abs(lid["p"] - N) > 1e-3 * N
    _, p = hydrostatic_start(cell())
    column_phi = float(np.mean(cell().closure.volume_fraction(p)))
    assert coarse.mean_phi() < column_phi - 1e-3
    # p at mid-height stays near its hydrostatic value (a fixed mass would double it)
    mid = coarse.fields(np.linspace(R_I, R_O, 11), np.full(11, 0.5 * H))["p"]
    assert np.all(np.abs(mid / np.interp(0.5 * H, np.linspace(0, H, p.size), p) - 1) < 0.02)


def test_one_vortex_up_the_inner_cylinder(coarse):
    """One toroidal cell: up along the inner cylinder, outward under the lid, down in the
    outer part (Krishnaraj & Nott 2016: opposite to the uppermost Taylor vortex of a fluid):
    psi > 0 inside, u_z > 0 at the inner wall at mid-height, u_r > 0 under the lid."""
    f = coarse.fields(np.array([R_I + 0.5, R_I + 15.0]), np.full(2, 0.5 * H))
    assert f["u_z"][0] > 0 > f["u_z"][1]
    assert coarse.fields(R_I + 5.0, H - 0.5)["u_r"] > 0
    vortex = coarse.vortex()
    assert vortex["psi_extremum"] > 0
    assert R_I < vortex["psi_extremum_r"] < R_I + 0.5 * (R_O - R_I)
    r, z = np.meshgrid(np.linspace(R_I, R_O, 41), np.linspace(0, H, 21))
    # one cell: psi keeps its sign, up to the slice mass defect (psi(R_o) is not exactly 0)
    assert np.min(coarse.fields(r, z)["streamfunction"]) > -coarse.mass_defect()


def test_slice_mass_balance(coarse):
    """psi(R_o, z) is the net mass flux through a horizontal slice: zero in the continuum;
    the discrete defect is a small fraction of the vortex; psi(R_i, z) = 0 by definition."""
    assert coarse.mass_defect() < 0.02 * coarse.vortex()["psi_extremum"]
    z = np.linspace(0.0, H, 5)
    assert np.all(coarse.streamfunction(np.full(5, R_I), z) == 0.0)


def test_streamfunction_is_the_integral_of_the_mass_flux(coarse):
    """Against an independent quadrature: psi(r, z) = int r' phi u_z dr' by the trapezoidal
    rule on 20001 points (error ~1e-8 of psi)."""
    r = np.linspace(R_I, R_I + 12.0, 20001)
    f = coarse.fields(r, np.full(r.size, 0.5 * H))
    integrand = r * f["phi"] * f["u_z"]
    trapezoid = np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(r))
    psi = coarse.streamfunction(R_I + 12.0, 0.5 * H)
    assert abs(psi - trapezoid) < 1e-6 * abs(psi)


def test_pressure_follows_the_critical_state(coarse):
    """The secondary flow is slow (th / gdot ~ 1e-7), so (2.9c) gives p = p_c to that
    order; p and p_c are separate fields of the discrete system."""
    f = coarse.fields(np.linspace(R_I, R_O, 11), np.full(11, 0.5 * H))
    assert np.max(np.abs(f["p"] / f["p_c"] - 1)) < 1e-5


def test_torque_balance(coarse):
    """Over the height the outer cylinder carries the inner one's torque (frictionless
    base and lid): the weak reaction of the coupled momentum rows, to round-off."""
    inner = coarse.inner_torque_total_over_mu()
    assert math.isclose(coarse.fixed_walls_torque_over_mu(), inner, rel_tol=1e-8)
    assert inner > 0.33 * R_I**2 * N * H  # friction mu_w p, p >= N


def test_rate_independence(coarse):
    """Doubling u_w doubles every velocity and the stream function and leaves p and phi
    (eps is relative to u_w, so the regularised problem is exactly homogeneous)."""
    fast = solve_couette_cell(cell(wall_velocity=2.0), resolution=3, order=3)
    r, z = np.meshgrid(np.linspace(R_I, R_O, 9), np.linspace(0, H, 5))
    a, b = coarse.fields(r, z), fast.fields(r, z)
    for name in ("u_r", "u_theta", "u_z", "streamfunction", "shear_rate"):
        scale = np.max(np.abs(a[name]))
        assert np.max(np.abs(b[name] - 2 * a[name])) < 1e-7 * scale, name
    for name in ("p", "phi"):
        assert np.max(np.abs(b[name] - a[name])) < 1e-9 * np.max(np.abs(a[name])), name


def test_rigid_base():
    """The rigid base (3.3) with the meridional flow: u = 0 and S_tz = S_rz = 0 on it; the
    fixed walls together balance the inner wall's torque, and the vortex turns the same
    way."""
    solution = solve_couette_cell(cell(base="rigid"), resolution=3, order=3)
    r = np.linspace(R_I, R_O, 21)
    base = solution.fields(r, np.zeros(r.size))
    for name in ("u_r", "u_theta", "u_z"):
        assert np.max(np.abs(base[name])) < 1e-12, name
    inner = solution.inner_torque_total_over_mu()
    assert math.isclose(solution.fixed_walls_torque_over_mu(), inner, rel_tol=1e-7)
    assert solution.vortex()["psi_extremum"] > 0


def test_free_surface_without_surcharge():
    """A free surface with N = 0 (flat to first order): the solve converges (the pure
    swirl's column starts stage A); p stays positive on the top on this mesh (sigma'_zz
    carries part of the zero normal stress); the elevation's phi-weighted mean is zero by
    Gauss quadrature on the mesh's elements (the mean load condition, to round-off); the
    surface stands higher next to the inner cylinder than at mid-gap (the outer corner's
    value is not converged, docs/couette_cell.md); the vortex is stronger than under the
    lid's N = 23."""
    solution = solve_couette_cell(
        cell(top="free-surface", normal_stress=0.0), resolution=3, order=3
    )
    nodes = np.asarray(solution.radial_nodes)
    x, w = np.polynomial.legendre.leggauss(8)
    half = 0.5 * np.diff(nodes)[:, None]
    r = (0.5 * (nodes[:-1] + nodes[1:])[:, None] + half * x).ravel()
    weight = (half * w).ravel() * r
    top = solution.fields(r, np.full(r.size, H))
    assert np.min(top["p"]) > 0.05
    h = solution.surface_elevation(r)
    assert abs(np.sum(top["phi"] * h * weight)) < 1e-10 * np.sum(np.abs(top["phi"] * h) * weight)
    near, mid = solution.surface_elevation(np.array([R_I + 2.0, 0.5 * (R_I + R_O)]))
    assert near > mid + 0.1  # 0.28 against -0.01 on 6 x 6 and 8 x 8
    assert solution.vortex()["psi_extremum"] > 3 * 4.9e-3  # 4.94e-3 under N = 23 on 6 x 6
    ds = solution.to_dataset((21, 11))
    assert np.allclose(ds.surface_elevation, solution.surface_elevation(ds.r.values))
    assert ds.attrs["surface_elevation_max_abs"] == solution.surface_elevation_max_abs()
    assert ds.attrs["surface_elevation_max_abs"] >= float(np.max(np.abs(ds.surface_elevation)))


def test_rigid_base_below_a_free_surface_with_a_small_surcharge():
    """A rigid base below a free surface under N = 0.2 converges (from the swirl of the
    pure swirl's column; with a uniform-phi swirl stage A failed for N <= 5): u = 0 on the
    base, the vortex turns the same way and is stronger than under the lid's N = 23
    (2.5e-3 on 6 x 6 to 12 x 12), the surface stands higher next to the inner cylinder than
    at mid-gap."""
    solution = solve_couette_cell(
        cell(base="rigid", top="free-surface", normal_stress=0.2), resolution=3, order=3
    )
    base = solution.fields(np.linspace(R_I, R_O, 11), np.zeros(11))
    assert max(np.max(np.abs(base[name])) for name in ("u_r", "u_theta", "u_z")) < 1e-12
    assert solution.vortex()["psi_extremum"] > 3 * 2.5e-3
    near, mid = solution.surface_elevation(np.array([R_I + 2.0, 0.5 * (R_I + R_O)]))
    assert near > mid + 0.1


def test_free_surface_of_the_swirl_alone_is_flat():
    """With constant phi the top carries -sigma_zz = p = N everywhere: no elevation."""
    case = cell(top="free-surface", constant_phi=True, wall_phi=0.6, normal_stress=2.0)
    solution = solve_couette_cell(case, resolution=3, order=3)
    assert np.all(solution.surface_elevation(np.linspace(R_I, R_O, 5)) == 0.0)
    assert solution.to_dataset((5, 5)).attrs["surface_elevation_max_abs"] == 0.0


def test_command_line_writes_the_secondary_flow(tmp_path, capsys):
    import xarray as xr

    out, fig = tmp_path / "cell.nc", tmp_path / "cell.png"
    args = ["couette-cell", "--inner-radius", "20", "--outer-radius", "60", "--height", "20"]
    args += ["--slip", "1.65", "--friction-ratio", "0.33", "--wall-phi", "0.58"]
    args += ["--normal-stress", "23", "--base", "frictionless", "--resolution", "3"]
    args += ["--points", "21,11", "--output", str(out), "--figure", str(fig)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "secondary flow: stream function extremum" in printed
    with xr.open_dataset(out) as ds:
        assert float(np.abs(ds.u_z).max()) > 1e-6
        assert float(ds.streamfunction.max()) > 0
        assert ds.attrs["secondary_flow"].startswith("computed")
        assert math.isclose(ds.attrs["lid_mean_normal_stress"], 23.0, rel_tol=1e-9)
        assert ds.attrs["friction"] == 0.36
    assert fig.stat().st_size > 10_000


@pytest.mark.slow
def test_mesh_convergence():
    """6 x 6, 8 x 8, 12 x 12 graded meshes of order 3 (about 25 min on 2 cores): the vortex
    strength, the mid-height mass flux and the rms meridional speed agree to 1 % (measured:
    0.45 %, 0.55 %, 0.36 %; not monotone, so no order is claimed, docs/couette_cell.md), the
    torque to 1e-4 (3e-5), and the slice mass defect falls with the mesh."""
    sizes = (6, 8, 12)
    runs = [solve_couette_cell(cell(), resolution=n, order=3) for n in sizes]
    vortices = [s.vortex() for s in runs]
    for key in ("psi_extremum", "mid_height_flux", "meridional_speed_rms"):
        values = [v[key] for v in vortices]
        assert max(values) - min(values) < 0.01 * abs(values[-1]), key
    torques = [s.inner_torque_total_over_mu() for s in runs]
    assert max(torques) - min(torques) < 1e-4 * torques[-1]
    defects = [s.mass_defect() for s in runs]
    assert defects[0] > defects[1] > defects[2]


def test_command_line_free_surface(tmp_path, capsys):
    """--top free-surface with no surcharge: the elevation in the file and one summary line;
    without gravity the choice is refused in one line."""
    import xarray as xr

    out = tmp_path / "surface.nc"
    args = ["couette-cell", "--inner-radius", "20", "--outer-radius", "60", "--height", "20"]
    args += ["--slip", "1.65", "--friction-ratio", "0.33", "--outer-slip", "0"]
    common = [*args, "--top", "free-surface", "--resolution", "3", "--points", "21,11"]
    given = [*common, "--wall-phi", "0.58", "--normal-stress", "0", "--base", "frictionless"]
    assert main([*given, "--output", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "free surface: elevation +" in printed and "at mid-gap" in printed
    with xr.open_dataset(out) as ds:
        assert ds.surface_elevation.dims == ("r",)
        assert float(ds.surface_elevation[0]) > 0
    refused = [*common, "--no-gravity", "--mean-phi", "0.6", "--constant-phi"]
    assert main([*refused, "--output", str(tmp_path / "x.nc")]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs gravity" in err[0]
