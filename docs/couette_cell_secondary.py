"""The coupled system of MODEL.md 10.3 (swirl and meridional flow, phi, p, p_c, th) on a
small Couette cell under gravity: an experiment, not part of the library (see
docs/couette_cell.md, "The secondary flow").

Stage A: phi natural at every wall.  Then a pure swirl with phi = phi(z) is an exact
solution (MODEL.md 10.1): the full system must return u_r = u_z = 0.
Stage B: phi at the inner cylinder pulled from its stage-A trace to phi_0 by continuation
(t = 0 .. 1); phi then varies with r and under gravity the curl of the weight drives the
secondary flow.  The wall value is imposed either strongly (Dirichlet dofs of phi, the
(2.9b) rows at the wall removed: the mass equation is tested in p_c's space, the same
space as phi's) or through a boundary multiplier of order k - 2 (the first version).

Run: .venv/bin/python docs/couette_cell_secondary.py NR ORDER [options]
  --grading P        radial mesh r = R_i + G s^P (default 3)
  --phi-bc B         strong (default) or multiplier
  --phi-0 X          phi at the inner cylinder in stage B (default 0.58)
  --solver S         pardiso (needs `pip install mkl`), umfpack, superlu (NGSolve's) or
                     superlu-scipy (the library's Newton solve); default pardiso if MKL
                     loads, else umfpack
  --no-condense      no static condensation of the element-interior dofs
  --steps N          continuation steps in stage B (default 2)
  --eps E            regularisation of gdot relative to u_w / d_p (default 1e-8)
  --z-factor F       F times as many elements in z (default 1: about square at mid-gap)
  --json FILE        append a one-line JSON summary
  --svd              the smallest singular values of the Jacobian at the start, and their fields
  --mass             (default) the total mass fixed, that of stage A's start
  --load             the loaded lid instead: the lid stays at z = H (the steady state of a lid
                     that moved until its load balanced), the mass is free, and the global
                     multiplier enforces int_lid (-sigma_zz - N) r dr = 0, -sigma_zz = p -
                     sigma'_zz = p + mu (Lam_rr + Lam_tt), the whole normal traction the medium
                     puts on the lid
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import time

import ngsolve as ng
import numpy as np
from ngsolve.meshes import MakeStructured2DMesh

from dilatancy.errors import ConvergenceError
from dilatancy.fem.cell import CouetteCell
from dilatancy.fem.closure_forms import closure_expressions
from dilatancy.fem.newton import newton
from dilatancy.fem.swirl import _Swirl
from dilatancy.rheology.closures import NottJackson1992

R_I, R_O, H = 20.0, 60.0, 20.0
K, RATIO, ELL, N = 1.65, 0.33, 10.0, 23.0
MU, YIELD_EXPONENT = 0.36, 1.1  # the start-up solver's defaults
MU_B = (YIELD_EXPONENT - 1) / (YIELD_EXPONENT * MU)
PHI_BAR = 0.6
#: The regularisation of gdot (relative to u_w / d_p) and the elements in z per element
#: across the gap, times H / G (set by run()).
SETTINGS = {"eps": 1e-8, "z_factor": 1.0}
CLOSURE = NottJackson1992()
FIELDS = [*"ur ut uz srr stt srt srz stz lrr ltt lrt lrz ltz th p phi pc".split(), "m_i", "m_o"]
FIELDS.append("lam_M")


def option(name, default, kind=str):
    if name in sys.argv:
        return kind(sys.argv[sys.argv.index(name) + 1])
    return default


def lid_stress(U):
    """-sigma_zz = p - sigma'_zz = p + mu (Lam_rr + Lam_tt): the normal stress the medium puts
    on the lid (sigma = -p I + mu Lam, Lam traceless, as in E_u)."""
    return U[14] + MU * (U[8] + U[9])


def level(F, U, V, constraint, mass):
    """The row of the global multiplier lam_M (whose column is the uniform source in the
    mass equation): the total mass (``constraint == "mass"``: mean phi = ``mass``) or the load
    on the lid (``"load"``: int_lid (-sigma_zz - N) r dr = 0)."""
    if constraint == "mass":
        F += (U[15] - mass) * V[19] * ng.x * ng.dx
    elif constraint == "load":
        F += (lid_stress(U) - N) * V[19] * ng.x * ng.ds("top")
    else:
        raise ValueError(f"constraint must be 'mass' or 'load', got {constraint!r}")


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


def build(mesh, order, phi_wall, phi_bc, condense):
    """The residual form.  ``phi_wall`` None: phi natural at every wall (stage A);
    otherwise phi = phi_wall at the inner cylinder, strongly (``phi_bc == "strong"``: the
    caller sets the Dirichlet values) or by a multiplier of order k - 2."""
    k = order
    r = ng.x
    strong = phi_wall is not None and phi_bc == "strong"
    spaces = [
        ng.H1(mesh, order=k, dirichlet="left|right"),  # u_r
        ng.H1(mesh, order=k, dirichlet="right"),  # u_theta
        ng.H1(mesh, order=k, dirichlet="bottom|top"),  # u_z
        *[ng.H1(mesh, order=k) for _ in range(10)],  # S, Lam
        ng.H1(mesh, order=k - 1),  # th
        ng.H1(mesh, order=k - 1),  # p
        ng.H1(mesh, order=k - 1, dirichlet="left" if strong else ""),  # phi
        ng.H1(mesh, order=k - 1),  # p_c
        ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("left")),  # m_i
        ng.H1(mesh, order=k - 1, definedon=mesh.Boundaries("right")),  # m_o
        ng.NumberSpace(mesh),  # lam_M (mass)
    ]
    if phi_wall is not None and not strong:  # m_phi, one order below phi
        spaces.append(ng.H1(mesh, order=max(1, k - 2), definedon=mesh.Boundaries("left")))
    X = ng.FESpace(spaces)
    U, V = X.TrialFunction(), X.TestFunction()
    ur, ut, uz, srr, stt, srt, srz, stz, lrr, ltt, lrt, lrz, ltz, th, p, phi, pc = U[:17]
    m_i, m_o, lam_M = U[17:20]
    # tests: E_S (Theta, ze), E_Lam (Psi), E_u (v), E_p (xi); phi's and p_c's spaces are the
    # same: (2.9b) is tested in phi's (its rows at a phi-Dirichlet wall drop out with the
    # dofs), the mass equation in p_c's
    vr, vt, vz, arr, att, art, arz, atz, brr, btt, brt, brz, btz, ze, xi, chi, eta = V[:17]
    n_i, n_o = V[17:19]  # V[19]: the mass constraint's test
    S = tensor(srr, stt, srt, srz, stz)
    Lam = tensor(lrr, ltt, lrt, lrz, ltz)
    Theta = tensor(arr, att, art, arz, atz)
    Psi = tensor(brr, btt, brt, brz, btz)
    Pi, dPi, d2Pi = closure_expressions(CLOSURE, phi)
    grad_Pi = dPi * ng.grad(phi)
    eps = ng.Parameter(SETTINGS["eps"])
    gdot = ng.sqrt(2 * dot(S, S) + eps**2)
    Du, div_u = strain(ur, ut, uz, r)
    Dv, div_v = strain(vr, vt, vz, r)
    dx, ds = ng.dx, ng.ds
    F = ng.BilinearForm(X, condense=condense)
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
    # E_mass div(phi u) = 0 (div u itself, not th), the total mass fixed by lam_M (fixed lid)
    F += (phi * div_u + ur * ng.grad(phi)[0] + uz * ng.grad(phi)[1]) * eta * r * dx
    F += lam_M * eta * r * dx
    # wall constraints: slip (3.2a) as a strain rate, member S_rt = 0 at the outer wall
    F += (ut - 1.0 - 2 * K * srt) * n_i * r * ds("left") + srt * n_o * r * ds("right")
    if phi_wall is not None and not strong:  # phi = phi_wall by m_phi, its flux in (2.9b)
        m_phi, n_phi = U[20], V[20]
        F += (m_phi * chi + (phi - phi_wall) * n_phi) * r * ds("left")
    return X, F, U, V


class Solver:
    """Newton's method with a choice of sparse direct solver and static condensation."""

    def __init__(self, name, log):
        self.name, self.log = name, log
        self.seconds = {"assemble": 0.0, "factor": 0.0, "other": 0.0}
        self.steps = 0

    def solve_linear(self, F, rhs, du):
        X = F.space
        t0 = time.perf_counter()
        if self.name == "superlu-scipy":
            from dilatancy.fem.newton import _solve_linearised

            free = X.FreeDofs()
            mask = np.array([free[i] for i in range(len(free))], dtype=bool)
            du.FV().NumPy()[:] = _solve_linearised(F.mat, rhs.FV().NumPy(), mask, "")
        elif F.condense:
            inv = F.mat.Inverse(X.FreeDofs(True), inverse=self.name)
            rhs.data += F.harmonic_extension_trans * rhs
            du.data = inv * rhs
            du.data += F.harmonic_extension * du
            du.data += F.inner_solve * rhs
        else:
            inv = F.mat.Inverse(X.FreeDofs(), inverse=self.name)
            du.data = inv * rhs
        self.seconds["factor"] += time.perf_counter() - t0

    def predict(self, F, state, change_data):
        """Move the Dirichlet data (``change_data`` sets them in ``state``) and the free dofs
        along the tangent: ``J_ff dU_f = -J_fd dU_d`` at the old state (whose residual is
        zero), so that Newton starts close to the new solution."""
        free = F.space.FreeDofs()
        mask = np.array([free[i] for i in range(len(free))], dtype=bool)
        F.AssembleLinearization(state.vec)
        old = state.vec.CreateVector()
        old.data = state.vec
        change_data()
        jump = state.vec.CreateVector()
        jump.data = state.vec - old
        jump.FV().NumPy()[mask] = 0.0
        rhs = state.vec.CreateVector()
        rhs.data = F.mat * jump
        du = state.vec.CreateVector()
        self.solve_linear(F, rhs, du)
        du.FV().NumPy()[~mask] = 0.0
        state.vec.data -= du
        if F.condense:  # the element interiors' response to the new wall data
            state.vec.data += F.harmonic_extension * jump

    def newton(self, F, state, label, max_iterations=25, tol=1e-10, floor=1e-7):
        X = F.space
        free = X.FreeDofs()
        mask = np.array([free[i] for i in range(len(free))], dtype=bool)
        res, du = state.vec.CreateVector(), state.vec.CreateVector()
        previous = np.inf
        for it in range(1, max_iterations + 1):
            t0 = time.perf_counter()
            F.Apply(state.vec, res)
            residual = float(np.linalg.norm(res.FV().NumPy()[mask]))
            F.AssembleLinearization(state.vec)
            self.seconds["assemble"] += time.perf_counter() - t0
            self.solve_linear(F, res, du)
            du.FV().NumPy()[~mask] = 0.0
            state.vec.data -= du
            rel = float(np.linalg.norm(du.FV().NumPy()[mask])) / max(
                float(np.linalg.norm(state.vec.FV().NumPy()[mask])), 1e-300
            )
            self.steps += 1
            self.log(
                f"{label}: Newton {it}: |du|/|U| {rel:.2e}, residual {residual:.2e}, "
                f"{time.perf_counter() - t0:.2f} s"
            )
            if not np.isfinite(rel):
                raise RuntimeError(f"{label}: not finite")
            if rel < tol or (rel < floor and rel > 0.3 * previous):
                return it
            previous = rel
        raise RuntimeError(f"{label}: no convergence in {max_iterations} steps ({previous:.2e})")


def radial_nodes(nr, grading):
    s = np.linspace(0.0, 1.0, nr + 1)
    return R_I + (R_O - R_I) * s**grading


def make_mesh(nr, grading):
    nz = max(1, math.ceil(SETTINGS["z_factor"] * nr * H / (R_O - R_I) - 1e-9))
    nodes = radial_nodes(nr, grading)
    grid = np.linspace(0.0, 1.0, nr + 1)

    def mapping(s, t):
        return (float(np.interp(s, grid, nodes)), H * t)

    return MakeStructured2DMesh(quads=True, nx=nr, ny=nz, mapping=mapping), nz


def set_on_left(field, value, mesh):
    """Set the dofs of ``field`` on the inner cylinder to interpolate ``value``."""
    region = mesh.Boundaries("left")
    tmp = ng.GridFunction(field.space)
    tmp.Set(value, definedon=region)
    dofs = field.space.GetDofs(region)
    chosen = np.array([dofs[i] for i in range(len(dofs))], dtype=bool)
    field.vec.FV().NumPy()[chosen] = tmp.vec.FV().NumPy()[chosen]


def gauss(a, b, n=8):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (a + b), 0.5 * (b - a) * w


class Streamfunction:
    """psi(r, z) = int_{R_i}^r r' phi u_z dr' (the mass-flux stream function,
    r phi u_z = psi,r, r phi u_r = -psi,z), by Gauss quadrature element by element in r
    (exact to round-off for the polynomial fields)."""

    def __init__(self, mesh, state, nodes):
        self.mesh, self.uz, self.phi, self.nodes = (
            mesh,
            state.components[2],
            state.components[15],
            nodes,
        )

    def flux(self, r, z):
        pts = self.mesh(r, z)
        return r * self.uz(pts).ravel() * self.phi(pts).ravel()

    def across(self, z, r_end=None):
        """psi at the element nodes (or up to r_end) at height z."""
        segs = list(zip(self.nodes[:-1], self.nodes[1:], strict=True))
        if r_end is not None:
            segs = [(a, min(b, r_end)) for a, b in segs if a < r_end]
        xs, ws = zip(*(gauss(a, b) for a, b in segs), strict=True)
        x, w = np.concatenate(xs), np.concatenate(ws)
        vals = self.flux(x, np.full_like(x, z)) * w
        return np.concatenate([[0.0], np.cumsum(vals.reshape(len(segs), -1).sum(axis=1))])

    def value(self, r, z):
        return self.across(z, r)[-1]

    def profile(self, z, sub=8):
        """psi at the radii splitting each element into ``sub`` equal parts, at height z."""
        edges = np.concatenate(
            [
                np.linspace(a, b, sub + 1)[:-1]
                for a, b in zip(self.nodes[:-1], self.nodes[1:], strict=True)
            ]
            + [self.nodes[-1:]]
        )
        xs, ws = zip(*(gauss(a, b, 6) for a, b in itertools.pairwise(edges)), strict=True)
        x, w = np.concatenate(xs), np.concatenate(ws)
        vals = (self.flux(x, np.full_like(x, z)) * w).reshape(edges.size - 1, -1).sum(axis=1)
        return edges, np.concatenate([[0.0], np.cumsum(vals)])

    def extremum(self):
        from scipy.optimize import minimize

        zz = np.linspace(0.0, H, 41)
        profiles = [self.profile(z) for z in zz]
        table = np.array([p for _, p in profiles])
        j = np.unravel_index(np.argmax(np.abs(table)), table.shape)
        sign = np.sign(table[j])
        best = minimize(
            lambda x: -sign * self.value(x[0], x[1]),
            x0=[profiles[0][0][j[1]], zz[j[0]]],
            method="Nelder-Mead",
            options={"xatol": 1e-5, "fatol": 1e-15, "maxiter": 300},
        )
        defect = float(np.max(np.abs(table[:, -1])))
        return sign * -best.fun, best.x, defect


def slice_means(mesh, state, nodes, z):
    """Means over the horizontal slice at height z, weighted by r (int f r dr / int r dr),
    by Gauss quadrature per element of point values (not the form's expression): p and
    -sigma_zz = p + mu (Lam_rr + Lam_tt)."""
    xs, ws = zip(*(gauss(a, b) for a, b in itertools.pairwise(nodes)), strict=True)
    r, w = np.concatenate(xs), np.concatenate(ws) * np.concatenate(xs)
    pts = mesh(r, np.full_like(r, z))
    c = state.components
    p = c[14](pts).ravel()
    normal = p + MU * (c[8](pts).ravel() + c[9](pts).ravel())
    return {"p": float(np.sum(p * w) / np.sum(w)), "normal": float(np.sum(normal * w) / np.sum(w))}


def levels(mesh, state, nodes):
    """The quantities that set the level: the mean phi (the mass over the volume), the mean
    p and -sigma_zz on the lid, the mean p at mid-height."""
    phi = state.components[15]
    mean_phi = ng.Integrate(phi * ng.x, mesh, order=8) / ng.Integrate(ng.x, mesh)
    lid = slice_means(mesh, state, nodes, H)
    return {
        "mean_phi": float(mean_phi),
        "lid_p": lid["p"],
        "lid_normal": lid["normal"],
        "p_mid": slice_means(mesh, state, nodes, 0.5 * H)["p"],
    }


def inner_torque(mesh, state, nz):
    """Torque / (2 pi) on the inner cylinder over the height: int mu_w p R_i^2 dz (friction
    (3.2b) with N_n = p, as the form has it), in rho_p g d_p^3 units; Gauss per element."""
    zs = np.linspace(0.0, H, nz + 1)
    xs, ws = zip(*(gauss(a, b) for a, b in itertools.pairwise(zs)), strict=True)
    z, w = np.concatenate(xs), np.concatenate(ws)
    p = state.components[14](mesh(np.full_like(z, R_I), z)).ravel()
    return float(RATIO * MU * R_I**2 * np.sum(p * w))


def default_solver() -> str:
    """MKL Pardiso when NGSolve can load MKL (``pip install mkl``), else UMFPACK (in the
    wheel): tried on a 1 x 1 system."""
    mesh = MakeStructured2DMesh(nx=1, ny=1)
    space = ng.H1(mesh, order=1)
    u, v = space.TnT()
    form = ng.BilinearForm(u * v * ng.dx).Assemble()
    try:
        form.mat.Inverse(space.FreeDofs(), inverse="pardiso")
    except Exception:
        return "umfpack"
    return "pardiso"


def run(
    nr: int,
    order: int = 3,
    grading: float = 3.0,
    phi_bc: str = "strong",
    phi_0: float = 0.58,
    solver: str | None = None,
    condense: bool = True,
    steps: int = 2,
    log=print,
    svd: bool = False,
    eps: float = 1e-8,
    z_factor: float = 1.0,
    constraint: str = "mass",
) -> dict:
    """Stage A and stage B on an ``nr`` x ``ceil(nr H / G)`` mesh of order ``order``
    (``phi`` and ``p``, ``p_c``, ``th`` one lower), radial nodes ``R_i + G s^grading``;
    returns the summary (vortex strength, torque, mass defect, timings).  ``constraint``:
    "mass" (the total mass fixed, that of the start) or "load" (the lid's load N)."""
    SETTINGS.update(eps=eps, z_factor=z_factor)
    solver = Solver(solver or default_solver(), log)
    ng.SetNumThreads(2)
    wall = time.perf_counter()
    mesh, nz = make_mesh(nr, grading)
    nodes = radial_nodes(nr, grading)
    log(
        f"mesh {nr} x {nz}, order {order}, grading s^{grading}, first element "
        f"{nodes[1] - nodes[0]:.3g} d_p, phi bc {phi_bc}, solver {solver.name}, "
        f"condense {condense}, constraint {constraint}"
    )
    # start: the swirl of the uniform-phi cell on this mesh (the library's swirl block),
    # phi = Pi^-1(p(z))
    cell = CouetteCell(
        R_I,
        R_O,
        H,
        K,
        RATIO,
        wall_phi=PHI_BAR,
        normal_stress=N,
        constant_phi=True,
        base="frictionless",
        outer_slip=0.0,
    )
    with ng.TaskManager():
        swirl = _Swirl(ng, cell, mesh, order, None, None)
        sw_space = swirl.space(rigid=False)
        sw_state = ng.GridFunction(sw_space)
        swirl.guess(sw_state)
        swirl.eps.Set(1e-8)
        try:
            newton(swirl.form(sw_space, False), sw_state, "swirl start", [], None)
        except ConvergenceError as exc:  # a start only: the coupled Newton goes on from it
            log(f"  swirl start not converged to the tolerance ({exc}); going on from it")
        X, F, U, V = build(mesh, order, None, phi_bc, condense)
        M_total = ng.Integrate(ng.CoefficientFunction(1.0) * ng.x, mesh)
        z = np.linspace(0, H, 2001)
        phi_z = CLOSURE.volume_fraction(N + PHI_BAR * (H - z))
        phi_cf = ng.VoxelCoefficient((R_I, 0.0), (R_O, H), np.column_stack([phi_z, phi_z]), True)
        mass = ng.Integrate(phi_cf * ng.x, mesh) / M_total
        level(F, U, V, constraint, mass)
        state = ng.GridFunction(X)
        comp = {n: state.components[i] for i, n in enumerate(FIELDS)}
        sw = sw_state.components
        for name, i in (("ut", 0), ("srt", 1), ("stz", 2), ("lrt", 3), ("ltz", 4)):
            comp[name].vec.data = sw[i].vec  # same mesh and order: same dofs
        comp["phi"].Set(phi_cf)
        comp["p"].Set(N + PHI_BAR * (H - ng.y))
        comp["pc"].Set(N + PHI_BAR * (H - ng.y))
        if svd:
            report_singular(F, X, state)
            return {}
        t0 = time.perf_counter()
        its = solver.newton(F, state, "stage A")
        log(f"stage A: {its} steps, {time.perf_counter() - t0:.1f} s, ndof {X.ndof}")
        torque_a = inner_torque(mesh, state, nz)
        log(f"  stage A torque {torque_a:.8g}")
        rr = np.linspace(R_I, R_O, 41)
        R, Z = np.meshgrid(rr, np.linspace(0, H, 21))
        pts = mesh(R.ravel(), Z.ravel())
        zero = {n: float(np.max(np.abs(comp[n](pts)))) for n in ("ur", "uz", "th")}
        phi_a = comp["phi"](pts).reshape(R.shape)
        zero["phi_r"] = float(np.max(np.abs(phi_a - phi_a[:, :1])))
        log("  stage A structural zero: " + str({k: f"{v:.2e}" for k, v in zero.items()}))
        levels_a = levels(mesh, state, nodes)
        log("  stage A levels: " + str({k: f"{v:.10g}" for k, v in levels_a.items()}))
        summary = {
            "nr": nr,
            "nz": nz,
            "order": order,
            "grading": grading,
            "phi_bc": phi_bc,
            "phi_0": phi_0,
            "solver": solver.name,
            "condense": condense,
            "ndof": X.ndof,
            "eps": eps,
            "stage_a_zero": zero,
            "stage_a_steps": its,
            "stage_a_torque": torque_a,
            "stage_a_torque_over_mu": torque_a / MU,
            "constraint": constraint,
            "stage_a_levels": levels_a,
        }
        summary.update(
            stage_b(
                mesh, order, state, phi_0, phi_bc, condense, solver, steps, nodes, nz, constraint
            )
        )
    summary["seconds"] = round(time.perf_counter() - wall, 1)
    summary["newton_steps"] = solver.steps
    summary["timing"] = {k: round(v, 1) for k, v in solver.seconds.items()}
    return summary


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    args = [a for a in args if sys.argv[sys.argv.index(a) - 1] not in OPTIONS_WITH_VALUE]
    summary = run(
        int(args[0]) if args else 6,
        int(args[1]) if len(args) > 1 else 3,
        grading=option("--grading", 3.0, float),
        phi_bc=option("--phi-bc", "strong"),
        phi_0=option("--phi-0", 0.58, float),
        solver=option("--solver", None),
        condense="--no-condense" not in sys.argv,
        steps=option("--steps", 2, int),
        svd="--svd" in sys.argv,
        eps=option("--eps", 1e-8, float),
        z_factor=option("--z-factor", 1.0, float),
        constraint="load" if "--load" in sys.argv else "mass",
    )
    print(json.dumps(summary))
    if "--json" in sys.argv:
        with open(option("--json", ""), "a") as out:
            out.write(json.dumps(summary) + "\n")


OPTIONS_WITH_VALUE = (
    "--grading",
    "--phi-bc",
    "--phi-0",
    "--solver",
    "--steps",
    "--json",
    "--eps",
    "--z-factor",
)


def stage_b(mesh, order, state_a, phi_0, phi_bc, condense, solver, steps, nodes, nz, constraint):
    """Continuation t = 0 .. 1 of phi at the inner cylinder, from its stage-A trace; the mass
    that of stage A or the lid's load N (``constraint``)."""
    trace = ng.GridFunction(state_a.components[15].space)
    trace.vec.data = state_a.components[15].vec
    t = ng.Parameter(0.0)
    wall_value = (1 - t) * trace + t * phi_0
    X, F, U, V = build(mesh, order, wall_value, phi_bc, condense)
    mass = ng.Integrate(trace * ng.x, mesh) / ng.Integrate(ng.x, mesh)
    level(F, U, V, constraint, mass)
    state = ng.GridFunction(X)
    for i in range(20):
        state.components[i].vec.data = state_a.components[i].vec
    saved = state.vec.CreateVector()
    done, stride = 0.0, 1.0 / steps
    t0 = time.perf_counter()
    while done < 1.0 - 1e-12:
        target = min(1.0, done + stride)
        t.Set(target)
        saved.data = state.vec
        if phi_bc == "strong":  # Euler predictor: the linearised response to the new wall data
            solver.predict(F, state, lambda: set_on_left(state.components[15], wall_value, mesh))
        try:
            its = solver.newton(F, state, f"stage B t={target:.4g}", max_iterations=15)
        except RuntimeError as exc:
            solver.log(f"  t = {target:.4g} failed: {exc}")
            state.vec.data = saved
            stride *= 0.5
            if stride < 1 / 256:
                raise RuntimeError("stage B: continuation stalled") from None
            continue
        done = target
        solver.log(f"  t = {target:.4g}: {its} steps")
    seconds_b = time.perf_counter() - t0
    psi = Streamfunction(mesh, state, nodes)
    value, where, defect = psi.extremum()
    torque = inner_torque(mesh, state, nz)
    # the upward mass flux at mid-height: psi at the radius where u_z changes sign (smooth
    # in the fields: d psi / dr = 0 there), and the rms meridional speed (mass weighted)
    radii_mid, psi_mid = psi.profile(0.5 * H)
    j = int(np.argmax(np.abs(psi_mid)))
    from scipy.optimize import minimize_scalar

    lo, hi = radii_mid[max(j - 1, 0)], radii_mid[min(j + 1, radii_mid.size - 1)]
    sign = np.sign(psi_mid[j])
    best = minimize_scalar(
        lambda r: -sign * psi.value(r, 0.5 * H),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-9},
    )
    flux_mid = float(-sign * best.fun)
    ur_, uz_, phi_ = state.components[0], state.components[2], state.components[15]
    area = ng.Integrate(ng.x, mesh, order=2 * order + 2)
    speed_rms = math.sqrt(
        ng.Integrate(phi_ * (ur_**2 + uz_**2) * ng.x, mesh, order=3 * order + 2) / area
    )
    zz = np.linspace(0, H, 81)
    phi_w = state.components[15](mesh(np.full_like(zz, R_I), zz)).ravel()
    rr = np.concatenate([np.linspace(R_I, R_I + 2, 401), np.linspace(R_I + 2, R_O, 381)])
    Rg, Zg = np.meshgrid(rr, zz)
    pts = mesh(Rg.ravel(), Zg.ravel())
    phi = state.components[15](pts)
    ur = state.components[0](pts).reshape(Rg.shape)
    uz = state.components[2](pts)
    radii = R_I + np.array([0.0, 0.05, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0])
    mid = mesh(radii, np.full_like(radii, 0.5 * H))
    profiles = {
        name: [float(x) for x in state.components[FIELDS.index(name)](mid).ravel()]
        for name in ("ut", "uz", "phi", "p", "pc", "th")
    }
    out = {
        "mid_height_radii": [float(x) for x in radii - R_I],
        "mid_height": profiles,
        "psi_max": value,
        "flux_mid": flux_mid,
        "flux_mid_at": float(best.x),
        "speed_rms": speed_rms,
        "psi_at": [round(float(x), 4) for x in where],
        "psi_Ro_defect": defect,
        "torque": torque,
        "torque_over_mu": torque / MU,
        "uz_max": float(np.max(np.abs(uz))),
        "ur_lid": float(ur[-1, np.argmax(np.abs(ur[-1]))]),
        "phi_wall_error": float(np.max(np.abs(phi_w - phi_0))),
        "phi_min": float(np.min(phi)),
        "seconds_b": round(seconds_b, 1),
        **levels(mesh, state, nodes),
    }
    solver.log(
        f"  psi: extremum {value:.6e} at r, z = {where[0]:.3f}, {where[1]:.3f}; "
        f"max |psi(R_o, z)| {defect:.2e}; torque {torque:.8g}; phi at R_i off by "
        f"{out['phi_wall_error']:.2e}, min phi {out['phi_min']:.5f}; mid-height flux "
        f"{flux_mid:.8e} at r = {best.x:.4f}; rms speed {speed_rms:.8e}; mean phi "
        f"{out['mean_phi']:.10g}, lid p {out['lid_p']:.10g}, lid -sigma_zz "
        f"{out['lid_normal']:.10g}, mid-height p {out['p_mid']:.10g}"
    )
    return out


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
