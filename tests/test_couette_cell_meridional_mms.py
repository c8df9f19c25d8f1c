"""A manufactured solution of the Couette cell's full coupled system (MODEL.md 10.6, 3).

Chosen smooth fields ``u*`` (all three components, ``u.n = 0`` on the walls, the swirl's
shear keeping ``gdot* > 0``), ``phi*`` varying in ``r`` and ``z``, ``p*``, ``Lam*`` (five
components), ``p_c* = Pi(phi*)``; ``S* = D'(u*)`` and ``th* = div u*``.  The forcing of each
equation is written here from the strong form of MODEL.md 10.1 ((2.9a) and (2.9c) multiplied
by ``gdot``, (2.9b), the tensor Laplacian with its turning-basis terms, the divergence of
the stress in cylindrical coordinates, ``div(phi u)``) with the boundary fluxes of every
natural condition, the slip (3.2a) in both tangential directions, the member, the lid's load
and, for a rigid base, (3.3); the friction (3.2b) enters as its value at the chosen fields.
The forcing is handed to the library's residual form as its ``source``.  The
discrete solution converges to the chosen fields only if that weak form is consistent with
the strong one, every term included: observed orders in ``u`` (order 3) and ``phi``
(order 2) under halving of the mesh.
"""

import itertools
import math

import pytest

ngsolve = pytest.importorskip("ngsolve")

from dilatancy.fem import CouetteCell  # noqa: E402
from dilatancy.fem.closure_forms import closure_expressions  # noqa: E402
from dilatancy.fem.meridional import Meridional, inner_wall_friction  # noqa: E402
from dilatancy.fem.newton import newton  # noqa: E402
from dilatancy.fem.swirl import _mesh, _set_on_boundary  # noqa: E402

R_I, R_O, H, N = 20.0, 60.0, 20.0, 23.0
COMPONENTS = ("rr", "tt", "rt", "rz", "tz")


def cell(base):
    return CouetteCell(
        R_I, R_O, H, 1.65, 0.33, wall_phi=0.59, normal_stress=N, base=base, outer_slip=0.0
    )


def d(f, v):
    return f.Diff(v)


def contract(A, B):
    """``A:B`` of symmetric traceless tensors kept as five components (``zz = -rr - tt``)."""
    return (
        A["rr"] * B["rr"]
        + A["tt"] * B["tt"]
        + (A["rr"] + A["tt"]) * (B["rr"] + B["tt"])
        + 2 * (A["rt"] * B["rt"] + A["rz"] * B["rz"] + A["tz"] * B["tz"])
    )


def exact(case):
    """The chosen fields, as coefficient functions of ``r = x`` and ``z = y``."""
    ng = ngsolve
    r, z = ng.x, ng.y
    X, Z = (r - R_I) / (R_O - R_I), z / H
    pi = math.pi
    u = {
        "r": 2e-3 * ng.sin(pi * X) * ng.sin(pi * Z) * (1 + 0.3 * X),
        "t": 0.8 * ng.exp(-(r - R_I) / 15) * (1 + 0.1 * ng.sin(0.15 * z)),
        "z": -3e-3 * ng.cos(0.8 * pi * X) * ng.sin(pi * Z),
    }
    phi = 0.6 + 0.008 * ng.sin(0.5 * pi * X) - 0.004 * Z + 0.002 * X * Z
    Pi, dPi, _ = closure_expressions(case.closure, phi)
    p = Pi * (1 + 0.02 * ng.sin(pi * X) * ng.cos(0.5 * pi * Z))
    Lam = {
        "rr": 0.03 * ng.cos(pi * X) * (1 + Z),
        "tt": -0.02 * ng.sin(pi * Z) + 0.01 * X,
        "rt": -0.33 * (R_I / r) ** 2 * (1 + 0.05 * ng.cos(0.1 * z)),
        "rz": 0.02 * ng.sin(0.1 * (r - R_I)) * ng.cos(0.07 * z),
        "tz": 0.015 * ng.cos(0.05 * (r - R_I)) * Z,
    }
    div = d(u["r"], r) + u["r"] / r + d(u["z"], z)
    S = {
        "rr": d(u["r"], r) - div / 3,
        "tt": u["r"] / r - div / 3,
        "rt": 0.5 * (d(u["t"], r) - u["t"] / r),
        "rz": 0.5 * (d(u["r"], z) + d(u["z"], r)),
        "tz": 0.5 * d(u["t"], z),
    }
    return {"u": u, "phi": phi, "Pi": Pi, "dPi": dPi, "p": p, "Lam": Lam, "S": S, "th": div}


def manufactured(coupled):
    """The exact fields and the forcing ``source(V)`` of every equation."""
    ng, case = ngsolve, coupled.case
    r, z = ng.x, ng.y
    e = exact(case)
    u, phi, Pi, dPi, p, Lam, S, th = (
        e[k] for k in ("u", "phi", "Pi", "dPi", "p", "Lam", "S", "th")
    )
    p_c = Pi  # p_c* = Pi(phi*): (2.9b)'s forcing is its ell^2 term
    mu, mu_b, ell, U = case.friction, case.bulk_plastic_modulus, case.ell, case.wall_velocity
    eps = coupled.eps
    n = ng.specialcf.normal(2)

    def L(f):  # the scalar Laplacian d_rr + d_r / r + d_zz
        return d(d(f, r), r) + d(f, r) / r + d(d(f, z), z)

    def d_n(f):
        return d(f, r) * n[0] + d(f, z) * n[1]

    # the tensor Laplacian (MODEL.md 10.1)
    lap = {
        "rr": L(S["rr"]) - 2 * (S["rr"] - S["tt"]) / r**2,
        "tt": L(S["tt"]) + 2 * (S["rr"] - S["tt"]) / r**2,
        "rt": L(S["rt"]) - 4 * S["rt"] / r**2,
        "rz": L(S["rz"]) - S["rz"] / r**2,
        "tz": L(S["tz"]) - S["tz"] / r**2,
    }
    gdot = ng.sqrt(2 * contract(S, S) + (eps * U) ** 2)
    # the stress sigma = -p I + mu Lam, in full
    sig = {c: mu * Lam[c] for c in COMPONENTS}
    sig["zz"] = -mu * (Lam["rr"] + Lam["tt"]) - p
    sig["rr"], sig["tt"] = sig["rr"] - p, sig["tt"] - p
    div_sigma = {
        "r": d(sig["rr"], r) + d(sig["rz"], z) + (sig["rr"] - sig["tt"]) / r,
        "t": d(sig["rt"], r) + d(sig["tz"], z) + 2 * sig["rt"] / r,
        "z": d(sig["rz"], r) + d(sig["zz"], z) + sig["rz"] / r,
    }
    traction = {
        "r": sig["rr"] * n[0] + sig["rz"] * n[1],
        "t": sig["rt"] * n[0] + sig["tz"] * n[1],
        "z": sig["rz"] * n[0] + sig["zz"] * n[1],
    }
    f_Lam = {c: 0.5 * gdot * Lam[c] - p_c * S[c] + ell**2 * Pi * lap[c] for c in COMPONENTS}
    f_p = gdot * (p - p_c) + mu_b * p_c * th - ell**2 * mu_b * Pi * L(th)
    f_pc = p_c - Pi + ell**2 * dPi * L(phi)
    f_mass = phi * th + u["r"] * d(phi, r) + u["z"] * d(phi, z)
    dn_S = {c: d_n(S[c]) for c in COMPONENTS}
    # components of the higher-order flux that a multiplier carries on each wall
    carried = {"left": ("rt", "rz"), "right": ("rt",), "top": (), "bottom": ()}
    if coupled.rigid:
        carried["bottom"] = ("tz", "rz")

    def source(V):
        dx, ds = ng.dx, ng.ds
        Psi = {c: V[f"Lam_{c}"] for c in COMPONENTS}
        v = {"r": V["u_r"], "t": V["u_theta"], "z": V["u_z"]}
        out = contract(f_Lam, Psi) * r * dx
        for wall, kept in carried.items():
            flux = {c: (0 * dn_S[c] if c in kept else dn_S[c]) for c in COMPONENTS}
            out += -(ell**2) * Pi * contract(flux, Psi) * r * ds(wall)
        out += -sum(((div_sigma[k] - (phi if k == "z" else 0)) * v[k] for k in v), 0) * r * dx
        for wall in ("left", "right", "top", "bottom"):
            out += sum((traction[k] * v[k] for k in v), 0) * r * ds(wall)
        wall = {"u_theta": u["t"], "u_z": u["z"], "p": p, "Lam_rr": Lam["rr"]}
        t_theta, t_z = inner_wall_friction(wall, case)  # the data of (3.2b), as imposed
        out += -(t_theta * v["t"] + t_z * v["z"]) * r * ds("left")
        out += f_p * V["p"] * r * dx + ell**2 * mu_b * Pi * d_n(th) * V["p"] * r * ds()
        out += f_pc * V["phi"] * r * dx - ell**2 * dPi * d_n(phi) * V["phi"] * r * ds()
        out += f_mass * V["p_c"] * r * dx
        lid = p + mu * (Lam["rr"] + Lam["tt"])
        out += (lid - N) * V["lam_N"] * r * ds("top")
        slip = u["t"] - U - 2 * case.slip * S["rt"]
        slip_z = u["z"] - 2 * case.slip * S["rz"]
        out += (slip * V["m_i"] + slip_z * V["m_iz"]) * r * ds("left")
        out += S["rt"] * V["m_o"] * r * ds("right")
        if coupled.rigid:
            out += (S["tz"] * V["m_b"] + S["rz"] * V["m_bz"]) * r * ds("bottom")
        return out

    return e, source


def solve(base, resolution):
    """The discrete solution of the forced system on the secondary flow's graded mesh, from
    the interpolated exact fields; returns ``(L2 error of u, L2 error of phi)``, weight r."""
    ng = ngsolve
    case = cell(base)
    mesh, _ = _mesh(ng, case, resolution)
    coupled = Meridional(ng, case, mesh, 3)
    coupled.eps.Set(1e-8)
    e, source = manufactured(coupled)
    space = coupled.space(phi_dirichlet=True)
    state = ng.GridFunction(space)
    start = {
        "u_r": e["u"]["r"],
        "u_theta": e["u"]["t"],
        "u_z": e["u"]["z"],
        **{f"S_{c}": e["S"][c] for c in COMPONENTS},
        **{f"Lam_{c}": e["Lam"][c] for c in COMPONENTS},
        "th": e["th"],
        "p": e["p"],
        "phi": e["phi"],
        "p_c": e["Pi"],
    }
    for name, value in start.items():
        state.components[coupled.index(name)].Set(value)
    # the Dirichlet data: u_theta at the outer cylinder (and the base), phi at the inner
    for wall in ("right", "bottom") if base == "rigid" else ("right",):
        _set_on_boundary(state.components[coupled.index("u_theta")], e["u"]["t"], mesh, wall)
    _set_on_boundary(state.components[coupled.index("phi")], e["phi"], mesh, "left")
    with ng.TaskManager():
        newton(coupled.form(space, source), state, "manufactured", [], None, floor=coupled.floor)
    r = ng.x

    def error(fields, exact_fields):
        total = sum(
            (
                (state.components[coupled.index(f)] - x) ** 2
                for f, x in zip(fields, exact_fields, strict=True)
            ),
            0,
        )
        return math.sqrt(ng.Integrate(total * r, mesh, order=12))

    u_error = error(("u_r", "u_theta", "u_z"), (e["u"]["r"], e["u"]["t"], e["u"]["z"]))
    return u_error, error(("phi",), (e["phi"],))


def observed_orders(base, sizes):
    """The observed orders of u and phi between successive meshes of ``sizes``."""
    errors = [solve(base, n) for n in sizes]
    return [
        tuple(math.log2(a / b) for a, b in zip(coarse, fine, strict=True))
        for coarse, fine in itertools.pairwise(errors)
    ]


@pytest.mark.parametrize("base", ["frictionless", "rigid"])
def test_manufactured_solution_converges_at_the_elements_order(base):
    """Order 3 (phi, p, p_c, th of order 2) on 3 x 3 and 6 x 6 graded meshes: u at an
    observed order of at least 2.7 and phi at least 2.5 (measured 3.3 and 2.8 frictionless,
    3.0 and 2.7 rigid).  An inconsistent term would make the error stall."""
    ((order_u, order_phi),) = observed_orders(base, (3, 6))
    assert order_u > 2.7
    assert order_phi > 2.5


@pytest.mark.slow
@pytest.mark.parametrize("base", ["frictionless", "rigid"])
def test_manufactured_solution_in_the_asymptotic_range(base):
    """6 x 6 to 12 x 12 (about 3 min each): u and phi at observed orders of at least 2.8
    (the scalar fields of order 2, whose L2 errors fall as h^3, feed u_theta through the
    friction (3.2b) and Pi; docs/couette_cell.md gives the measured orders by field)."""
    ((order_u, order_phi),) = observed_orders(base, (6, 12))
    assert order_u > 2.8
    assert order_phi > 2.8
