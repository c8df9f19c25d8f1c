"""The coupled system of MODEL.md 10.3 (swirl and meridional flow, phi, p, p_c, th) on a
small Couette cell under gravity: an experiment, not part of the library (see
docs/couette_cell.md, "The secondary flow").

Stage A: phi natural at every wall.  Then a pure swirl with phi = phi(z) is an exact
solution (MODEL.md 10.1): the full system must return u_r = u_z = 0.
Stage B: phi at the inner cylinder pulled from its stage-A trace to phi_0 by continuation
(t = 0 .. 1) through a boundary multiplier; phi then varies with r and under gravity the
curl of the weight drives the secondary flow.

Run: .venv/bin/python docs/couette_cell_secondary.py [NR] [ORDER] [--svd] [--stage-b PHI_0]
(--svd: the smallest singular values of the Jacobian at the start, and their fields)
"""

from __future__ import annotations

import math
import sys
import time

import ngsolve as ng
import numpy as np
from ngsolve.meshes import MakeStructured2DMesh

from dilatancy.fem import CouetteCell, solve_couette_cell
from dilatancy.fem.closure_forms import closure_expressions
from dilatancy.fem.newton import newton
from dilatancy.rheology.closures import NottJackson1992

R_I, R_O, H = 20.0, 60.0, 20.0
K, RATIO, ELL, N = 1.65, 0.33, 10.0, 23.0
MU, YIELD_EXPONENT = 0.36, 1.1  # the start-up solver's defaults
MU_B = (YIELD_EXPONENT - 1) / (YIELD_EXPONENT * MU)
CLOSURE = NottJackson1992()
FIELDS = [*"ur ut uz srr stt srt srz stz lrr ltt lrt lrz ltz th p phi pc".split(), "m_i", "m_o"]
FIELDS.append("lam_M")


def tensor(rr, tt, rt, rz, tz):
    return {"rr": rr, "tt": tt, "rt": rt, "rz": rz, "tz": tz}


def dot(A, B):
    """Full contraction of symmetric traceless-in-zz axisymmetric tensors (zz = -rr - tt);
    entries may be vectors (gradients), contracted by ``*``."""
    return (
        A["rr"] * B["rr"]
        + A["tt"] * B["tt"]
        + (A["rr"] + A["tt"]) * (B["rr"] + B["tt"])
        + 2 * (A["rt"] * B["rt"] + A["rz"] * B["rz"] + A["tz"] * B["tz"])
    )


def turning(A, B):
    """M(A):M(B) of MODEL.md 10.1."""
    return (
        8 * A["rt"] * B["rt"]
        + 2 * (A["rr"] - A["tt"]) * (B["rr"] - B["tt"])
        + 2 * A["tz"] * B["tz"]
        + 2 * A["rz"] * B["rz"]
    )


def grads(A):
    return {k: ng.grad(v) for k, v in A.items()}


def strain(ur, ut, uz, r):
    """D'(u) and div u (MODEL.md 10.1 kinematics)."""
    div = ng.grad(ur)[0] + ur / r + ng.grad(uz)[1]
    D = tensor(
        ng.grad(ur)[0] - div / 3,
        ur / r - div / 3,
        0.5 * (ng.grad(ut)[0] - ut / r),
        0.5 * (ng.grad(ur)[1] + ng.grad(uz)[0]),
        0.5 * ng.grad(ut)[1],
    )
    return D, div


def build(mesh, order, phi_wall):
    k = order
    r = ng.x
    spaces = [
        ng.H1(mesh, order=k, dirichlet="left|right"),  # u_r
        ng.H1(mesh, order=k, dirichlet="right"),  # u_theta
        ng.H1(mesh, order=k, dirichlet="bottom|top"),  # u_z
        *[ng.H1(mesh, order=k) for _ in range(10)],  # S, Lam
        ng.H1(mesh, order=k - 1),  # th
        ng.H1(mesh, order=k - 1),  # p
        ng.H1(mesh, order=k - 1),  # phi: the multiplier of the mass constraint (TH-like)
        ng.H1(mesh, order=k - 1),  # p_c
        ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("left")),  # m_i
        ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("right")),  # m_o
        ng.NumberSpace(mesh),  # lam_M (mass)
    ]
    if phi_wall is not None:  # m_phi, one order below phi
        spaces.append(ng.H1(mesh, order=max(1, k - 2), definedon=mesh.Boundaries("left")))
    X = ng.FESpace(spaces)
    U, V = X.TrialFunction(), X.TestFunction()
    ur, ut, uz, srr, stt, srt, srz, stz, lrr, ltt, lrt, lrz, ltz, th, p, phi, pc = U[:17]
    m_i, m_o, lam_M = U[17:20]
    # tests: E_S (Theta, ze), E_Lam (Psi), E_u (v), E_p (xi), E_mass (eta: phi's space),
    # E_pc (chi: p_c's space)
    vr, vt, vz, arr, att, art, arz, atz, brr, btt, brt, brz, btz, ze, xi, eta, chi = V[:17]
    n_i, n_o = V[17:19]  # V[19]: the mass constraint's test, used by the caller
    S = tensor(srr, stt, srt, srz, stz)
    Lam = tensor(lrr, ltt, lrt, lrz, ltz)
    Theta = tensor(arr, att, art, arz, atz)
    Psi = tensor(brr, btt, brt, brz, btz)
    Pi, dPi, d2Pi = closure_expressions(CLOSURE, phi)
    grad_Pi = dPi * ng.grad(phi)
    eps = ng.Parameter(1e-8)
    gdot = ng.sqrt(2 * dot(S, S) + eps**2)
    Du, div_u = strain(ur, ut, uz, r)
    Dv, div_v = strain(vr, vt, vz, r)
    dx, ds = ng.dx, ng.ds
    F = ng.BilinearForm(X)
    # E_S and the dilation rate
    F += (dot(tensor(*(S[c] - Du[c] for c in S)), Theta) + (th - div_u) * ze) * r * dx
    # E_Lam: (gdot/2) Lam:Psi - p_c S:Psi + ell^2 (lap S, Pi Psi); Lam = sigma'/mu
    gS, gPsi = grads(S), grads(Psi)
    grad_PiPsi = {c: Pi * gPsi[c] + Psi[c] * grad_Pi for c in Psi}
    F += (
        (
            0.5 * gdot * dot(Lam, Psi)
            - pc * dot(S, Psi)
            - ELL**2 * (dot(gS, grad_PiPsi) + Pi * turning(S, Psi) / r**2)
        )
        * r
        * dx
    )
    F += m_i * brt * r * ds("left") + m_o * brt * r * ds("right")
    # E_u: momentum with the weight -phi e_z; friction mu_w p at the inner wall (theta)
    F += (MU * dot(Lam, Dv) - p * div_v + phi * vz) * r * dx
    F += -(RATIO * MU * p * vt * r) * ds("left")
    # E_p (2.9c) times gdot
    F += (gdot * (p - pc) + MU_B * pc * th) * xi * r * dx
    F += ELL**2 * MU_B * ng.grad(th) * (Pi * ng.grad(xi) + xi * grad_Pi) * r * dx
    # E_pc (2.9b)
    F += (
        ((pc - Pi) * chi - ELL**2 * ng.grad(phi) * (dPi * ng.grad(chi) + chi * d2Pi * ng.grad(phi)))
        * r
        * dx
    )
    # E_mass div(phi u) = 0 (div u itself, not th: tested in phi's space, as a pressure),
    # with the total mass fixed by lam_M (fixed lid)
    F += (phi * div_u + ur * ng.grad(phi)[0] + uz * ng.grad(phi)[1]) * eta * r * dx
    F += lam_M * eta * r * dx
    # wall constraints: slip (3.2a) as a strain rate, member S_rt = 0 at the outer wall
    F += (ut - 1.0 - 2 * K * srt) * n_i * r * ds("left") + srt * n_o * r * ds("right")
    if phi_wall is not None:  # phi = phi_wall at the inner cylinder; m_phi its flux in E_pc
        m_phi, n_phi = U[20], V[20]
        F += (m_phi * chi + (phi - phi_wall) * n_phi) * r * ds("left")
    return X, F, U, V


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    nr = int(args[0]) if args else 6
    order = int(args[1]) if len(args) > 1 else 3
    ng.SetNumThreads(2)
    nz = max(1, math.ceil(nr * H / (R_O - R_I)))
    mesh = MakeStructured2DMesh(
        quads=True,
        nx=nr,
        ny=nz,
        mapping=lambda s, t: (R_I + (R_O - R_I) * s**1.5, H * t),
    )
    # start: the swirl of the uniform-phi cell (same mesh law), phi = Pi^-1(p(z))
    phi_bar = 0.6
    cell = CouetteCell(
        R_I,
        R_O,
        H,
        K,
        RATIO,
        wall_phi=phi_bar,
        normal_stress=N,
        constant_phi=True,
        base="frictionless",
        outer_slip=0.0,
    )
    swirl = solve_couette_cell(cell, resolution=nr, order=order)
    with ng.TaskManager():
        X, F, U, V = build(mesh, order, None)
        M_total = ng.Integrate(ng.CoefficientFunction(1.0) * ng.x, mesh)
        z = np.linspace(0, H, 2001)
        phi_z = CLOSURE.volume_fraction(N + phi_bar * (H - z))
        phi_cf = ng.VoxelCoefficient((R_I, 0.0), (R_O, H), np.column_stack([phi_z, phi_z]), True)
        mass = ng.Integrate(phi_cf * ng.x, mesh)
        F += (U[15] - mass / M_total) * V[19] * ng.x * ng.dx
        state = ng.GridFunction(X)
        names = FIELDS
        comp = {n: state.components[i] for i, n in enumerate(names)}
        sw = swirl.state.components
        for name, i in (("ut", 0), ("srt", 1), ("stz", 2), ("lrt", 3), ("ltz", 4)):
            comp[name].vec.data = sw[i].vec  # same mesh and order: same dofs
        comp["phi"].Set(phi_cf)
        comp["p"].Set(N + phi_bar * (H - ng.y))
        comp["pc"].Set(N + phi_bar * (H - ng.y))
        history: list = []
        probe = mesh(np.array([25.0, 40.0, 59.0]), np.array([5.0, 10.0, 15.0]))
        print("start: S_rt", comp["srt"](probe).ravel(), "Lam_rt", comp["lrt"](probe).ravel())
        if "--svd" in sys.argv:  # the Jacobian at the start
            report_singular(F, X, state)
            return
        t0 = time.perf_counter()
        try:
            its = newton(F, state, "stage A", history, print, max_iterations=25)
            print(
                f"stage A converged in {its} steps, {time.perf_counter() - t0:.1f} s, ndof {X.ndof}"
            )
        except Exception as exc:  # report, do not hide
            print(f"stage A FAILED: {exc}")
            return
        rr = np.linspace(R_I, R_O, 41)
        zz = np.linspace(0, H, 21)
        R, Z = np.meshgrid(rr, zz)
        pts = mesh(R.ravel(), Z.ravel())
        for name in ("ur", "uz", "th"):
            print(f"  max |{name}| = {np.max(np.abs(comp[name](pts))):.3e}")
        phi_vals = comp["phi"](pts).reshape(R.shape)
        spread = np.max(np.abs(phi_vals - phi_vals[:, :1]))
        print(f"  phi: max |phi - phi(z) at R_i| over r = {spread:.3e}")
        print(f"  phi range {phi_vals.min():.5f} .. {phi_vals.max():.5f}")
        if "--stage-b" in sys.argv:
            stage_b(mesh, order, state, float(sys.argv[sys.argv.index("--stage-b") + 1]))


def stage_b(mesh, order, state_a, phi_0):
    """Continuation t = 0 .. 1 of phi at the inner cylinder, from its stage-A trace."""
    trace = ng.GridFunction(state_a.components[15].space)
    trace.vec.data = state_a.components[15].vec
    t = ng.Parameter(0.0)
    X, F, U, V = build(mesh, order, (1 - t) * trace + t * phi_0)
    mass = ng.Integrate(trace * ng.x, mesh) / ng.Integrate(ng.x, mesh)
    F += (U[15] - mass) * V[19] * ng.x * ng.dx
    state = ng.GridFunction(X)
    for i in range(20):
        state.components[i].vec.data = state_a.components[i].vec
    saved = state.vec.CreateVector()
    done, stride, history = 0.0, 0.25, []
    while done < 1.0:
        target = min(1.0, done + stride)
        t.Set(target)
        saved.data = state.vec
        t0 = time.perf_counter()
        try:
            its = newton(F, state, f"stage B t={target:.4g}", history, print, max_iterations=15)
        except Exception as exc:
            print(f"  t = {target:.4g} failed: {exc}")
            state.vec.data = saved
            stride *= 0.5
            if stride < 1 / 256:
                print("stage B FAILED: continuation stalled")
                t.Set(target)
                report_singular(F, X, state)
                return
            continue
        done = target
        if done >= 1.0:
            streamfunction(mesh, state)
        rr = np.linspace(R_I, R_O, 41)
        zz = np.linspace(0, H, 21)
        Rg, Zg = np.meshgrid(rr, zz)
        pts = mesh(Rg.ravel(), Zg.ravel())
        ur = state.components[0](pts).reshape(Rg.shape)
        uz = state.components[2](pts).reshape(Rg.shape)
        phi = state.components[15](pts).reshape(Rg.shape)
        print(
            f"  t = {target:.4g}: {its} steps, {time.perf_counter() - t0:.1f} s; "
            f"max|u_r| {np.max(np.abs(ur)):.3e}, max|u_z| {np.max(np.abs(uz)):.3e}, "
            f"u_z(R_i+1, H/2) {uz[10, 1]:+.3e}, phi {phi.min():.4f} .. {phi.max():.4f}"
        )


def streamfunction(mesh, state):
    """The mass-flux stream function of the meridional flow, r phi u_z = d psi/dr,
    r phi u_r = -d psi/dz, psi(R_i, z) = 0, by quadrature across the gap at each height;
    psi(R_o, z) = 0 is the discrete mass balance of each horizontal slice."""
    rr = np.linspace(R_I, R_O, 801)
    zz = np.linspace(0, H, 81)
    Rg, Zg = np.meshgrid(rr, zz)
    pts = mesh(Rg.ravel(), Zg.ravel())
    uz = state.components[2](pts).reshape(Rg.shape)
    phi = state.components[15](pts).reshape(Rg.shape)
    flux = Rg * phi * uz
    psi = np.concatenate(
        [
            np.zeros((zz.size, 1)),
            np.cumsum(0.5 * (flux[:, 1:] + flux[:, :-1]) * np.diff(rr), axis=1),
        ],
        axis=1,
    )
    j = np.unravel_index(np.argmax(np.abs(psi)), psi.shape)
    print(
        f"  psi: max |psi| {np.abs(psi).max():.4e} (sign {np.sign(psi[j]):+.0f}) at r = "
        f"{rr[j[1]]:.1f}, z = {zz[j[0]]:.1f}; max |psi(R_o, z)| {np.abs(psi[:, -1]).max():.2e}"
    )
    ur = state.components[0](pts).reshape(Rg.shape)
    k = np.argmax(np.abs(ur[-1]))
    base = ur[0, np.argmax(np.abs(ur[0]))]
    print(f"  u_r at the lid: {ur[-1, k]:+.3e} at r = {rr[k]:.1f}; at the base {base:+.3e}")


def report_singular(F, X, state, count=6):
    """Smallest singular values of the (row/column equilibrated) Jacobian, and which
    fields carry the corresponding null vectors."""
    import scipy.sparse as sp

    F.AssembleLinearization(state.vec)
    v, c, i = F.mat.CSR()
    A = sp.csr_matrix((np.array(v), np.array(c), np.array(i)), shape=(X.ndof, X.ndof))
    free = np.array([X.FreeDofs()[j] for j in range(X.ndof)])
    Af = A[free][:, free].toarray()
    for _ in range(5):
        Af = Af / np.maximum(np.max(np.abs(Af), axis=1), 1e-300)[:, None]
        Af = Af / np.maximum(np.max(np.abs(Af), axis=0), 1e-300)[None, :]
    _, s, vt = np.linalg.svd(Af)
    comp = np.concatenate([np.full(sp_.ndof, j) for j, sp_ in enumerate(X.components)])[free]
    print(f"  singular values (equilibrated): largest {s[0]:.3e}, smallest {s[-count:]}")
    small = np.sum(s < 1e-10 * s[0])
    print(f"  {small} below 1e-10 of the largest, of {s.size}; next {s[-count - 8 : -count]}")
    for m in range(1, 4):
        weights = np.bincount(comp, weights=vt[-m] ** 2, minlength=len(X.components))
        top = np.argsort(-weights)[:4]
        print(
            f"  null vector {m}: "
            + ", ".join(f"{FIELDS[j] if j < len(FIELDS) else j} {weights[j]:.2f}" for j in top)
        )


if __name__ == "__main__":
    main()
