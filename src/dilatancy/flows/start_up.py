"""Unsteady plane shear with dilation: start-up from rest, oscillatory shear, relaxation to
the steady state (the study announced at the end of Dsouza & Nott 2020).

The equations are derived in ``docs/unsteady.md``; in short, with ``y`` from the moving
wall, the shear velocity ``u(y, t)``, the normal velocity ``v(y, t)`` (relative to the
moving wall) and ``phi(y, t)``:

    mass         d phi/dt + d(phi v)/dy = 0
    x-momentum   rho_p phi (du/dt + v du/dy) = d sigma_yx/dy        (particle inertia)
    y-momentum   d sigma_yy/dy = 0                                  (quasi-static)

with the stress (2.9a-c) of :mod:`dilatancy.rheology.dsouza_nott` evaluated on
``D'_xy = u_y/2``, ``D'_yy = 2 v_y/3``, ``div u = v_y``, their Laplacians, and
``gdot = (u_y^2 + gdot_0^2)^(1/2)`` (``gdot ~ |u_y|`` as (2.9) assumes
``div u / gdot << 1``; ``gdot_0`` regularises the plugs and the start from rest).

Walls: slip (3.2a) and a regularised Coulomb friction ``sigma_yx = -mu_w sigma_yy
u_y / gdot`` (3.2b where the wall shears, no stress where it does not) at both walls for
``u``; impermeable walls (``v = 0`` at the moving wall, ``v = dW/dt`` at the stationary
one) and ``phi`` held at the wall values (3.4c,d) for ``v``.  Two controls: a fixed gap
(the normal stress follows) or a normal stress ``N`` on the moving wall (the gap ``W(t)``
follows).

Numerics: Chebyshev collocation on ``xi = y / W(t)`` in ``[0, 1]`` (the operators of
:mod:`dilatancy.solvers.spectral`), the areal mass ``psi = W phi`` as the state so that
the discrete mass ``integral psi dxi`` is a linear invariant kept exactly, and the
variable-step BDF2 of :mod:`dilatancy.solvers.time_stepping` with a complex-step
Jacobian of this module's residual.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from dilatancy.errors import ConvergenceError, ParameterError
from dilatancy.io import write_netcdf
from dilatancy.parameters import MAX_POINTS, MAX_PROFILE_VALUES
from dilatancy.rheology.closures import CriticalStateClosure, NottJackson1992
from dilatancy.rheology.dsouza_nott import (
    bulk_plastic_modulus,
    critical_state_pressure,
    deviatoric_stress_over_mu,
    mean_pressure,
)
from dilatancy.rheology.inertia import inertia_number
from dilatancy.rheology.walls import check_friction_ratio, check_slip
from dilatancy.solvers.spectral import grid
from dilatancy.solvers.time_stepping import (
    IntegrationReport,
    StepFailure,
    integrate,
)
from dilatancy.validation import finite, length

__all__ = [
    "DEFAULT_FRICTION",
    "DEFAULT_YIELD_EXPONENT",
    "StartUp",
    "StartUpSolution",
    "homogeneous_dilation_rate",
    "solve_start_up",
]

Array = NDArray[np.float64]

#: Default material friction ``mu``: the quasi-static ``tau/p`` this project's DEM
#: calibration measured for the paper's spheres (docs/validation.md, ``mu_s = 0.361``).
DEFAULT_FRICTION = 0.36
#: Default yield-surface exponent ``n``: "typically slightly greater than unity" (paper,
#: below (2.2)); not measured here, so a placeholder to be fitted to DEM transients.
DEFAULT_YIELD_EXPONENT = 1.1


def homogeneous_dilation_rate(
    phi: ArrayLike, normal_stress: float, closure: CriticalStateClosure, mu: float, n: float
) -> Array:
    """``d phi / d gamma`` of homogeneous shear under the normal stress ``N`` (``ell``-free,
    ideal walls): ``-phi (1 - N/Pi(phi)) / (mu_b + 4 mu / 3)``.

    From (2.9a,c) with ``D'_yy = 2 v_y / 3`` and ``sigma_yy = -N``: the dilation rate
    ``v_y / gdot = (1 - N/Pi)/(mu_b + 4 mu/3)``; in terms of the pressure ``p`` of (2.9c)
    it is ``(1 - p/Pi)/mu_b``.  The independent check of the start-up solver.
    """
    phi = np.asarray(phi, dtype=float)
    bulk = bulk_plastic_modulus(mu, n) + 4.0 * mu / 3.0
    return -phi * (1.0 - normal_stress / closure.pressure(phi)) / bulk


@dataclass(frozen=True)
class StartUp:
    """Plane shear started from rest: the inputs, validated.

    Parameters
    ----------
    gap : float
        Initial gap ``W_0`` in ``d_p``, > 0 (the gap itself with a fixed gap).
    slip : float
        Slip coefficient ``K`` of (3.2a) at both walls, >= 0.
    friction_ratio : float
        ``mu_w/mu`` of (3.2b) at both walls, in (0, 1].
    initial_phi : float or callable
        ``phi(y, t = 0)``: a number (uniform) or a function of ``y`` in ``[0, W_0]``
        (a measured profile), inside the closure's domain.
    strain : float
        Strain to run, ``u_w t / W_0``, > 0.
    wall_phi, base_phi : float or None
        ``phi`` held at the moving and the stationary wall (3.4c,d); default: the initial
        profile's value at the moving wall (and ``base_phi`` defaults to ``wall_phi``).
        The initial state takes these values at the walls (see ``initial_layer``).
    normal_stress : float or None
        ``N`` on the moving wall, > 0, in the unit of ``Pi``: the gap then follows
        (stress control).  None: fixed gap.
    gravity : bool
        Gravity along +y (stresses in ``rho_p g d_p``): ``d sigma_yy/dy = -phi``
        (compression negative: ``p_c`` grows with depth as in (3.1b)), and the
        stationary wall is the non-shearing base (3.3), (3.4e): ``u = u_y = 0`` and
        ``phi_y = 0`` there (``base_phi`` does not apply).
    ell : float
        Non-local length in ``d_p``, > 0 (default 10).
    friction : float
        Material friction ``mu``, > 0 (default :data:`DEFAULT_FRICTION`): with ``n`` it
        sets ``mu_b = (n - 1)/(n mu)``.  With ``friction_slope`` it is ``mu_s`` of
        ``mu(I) = mu_s + b_mu I``.
    friction_slope : float
        ``b_mu`` >= 0 of a weak rate dependence ``mu(I) = mu_s + b_mu I`` (default 0: the
        rate-independent model), ``I = gdot d_p sqrt(rho_p / Pi(phi))`` the local inertia
        number; the wall friction is ``(mu_w/mu) mu(I)`` at the wall, so that ``mu_w/mu``
        stays the paper's parameter.  It selects the member of the steady family with
        unequal walls (docs/unsteady.md section 5); ``mu_b`` keeps ``mu_s``.
    yield_exponent : float
        ``n`` > 1 of the yield condition (2.2) (default :data:`DEFAULT_YIELD_EXPONENT`).
    inertia_number : float
        ``I = (u_w/W_0) d_p (rho_p/p_ref)^(1/2)``, > 0 (default 1e-3, the paper's bound),
        with ``p_ref = N`` (stress control) or ``Pi`` of the initial mean ``phi``
        (fixed gap).  It sets the particle inertia of the x-momentum balance.
    regularisation : float
        ``gdot_0`` over ``u_w / W_0``, > 0 (default 0.1: a tenth of the mean shear
        rate; in a band of width ``ell`` it changes the stress by ``(gdot_0/gdot)^2/2``,
        ~ 1e-3, and the results converge as it is lowered, docs/unsteady.md).
    oscillation : (float, float) or None
        ``(amplitude, period)``: wall velocity ``amplitude sin(2 pi t / period)`` (over
        ``u_w``, period in strain units ``W_0/u_w``) instead of the impulsive start.
    ramp : float
        Strain over which the wall velocity rises smoothly from 0 (``(1 - cos)/2``), > 0
        (default 1e-2): an impulsive start in the limit, without the jump of the wall
        velocity that no implicit step can take.
    initial_layer : float
        Thickness ``delta`` in ``d_p``, > 0 (default 2), over which the initial profile
        meets the wall values: ``phi(y, 0) = phi_i(y) + (phi_0 - phi_i(0)) e^(-y/delta)
        + (phi_1 - phi_i(W)) e^(-(W-y)/delta)``, the wall layer of the packing at rest (a
        profile with a jump at the wall has no collocation representation).
    closure : CriticalStateClosure
        ``Pi(phi)``, default (3.5).
    nodes : int
        Chebyshev collocation points, >= 12 (default 48).
    rtol : float
        Relative tolerance of the time integration, in [1e-7, 0.1) (default 1e-5).
    """

    gap: float
    slip: float
    friction_ratio: float
    initial_phi: float | Callable[[Array], Array]
    strain: float
    wall_phi: float | None = None
    base_phi: float | None = None
    normal_stress: float | None = None
    gravity: bool = False
    ell: float = 10.0
    friction: float = DEFAULT_FRICTION
    friction_slope: float = 0.0
    yield_exponent: float = DEFAULT_YIELD_EXPONENT
    inertia_number: float = 1e-3
    regularisation: float = 0.1
    oscillation: tuple[float, float] | None = None
    ramp: float = 1e-2
    initial_layer: float = 2.0
    closure: CriticalStateClosure = field(default_factory=NottJackson1992)
    nodes: int = 48
    rtol: float = 1e-5

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "gap", length("gap", self.gap, "W_0 in d_p"))
        set_(self, "ell", length("ell", self.ell))
        set_(self, "strain", finite("strain", self.strain))
        if not self.strain > 0:
            raise ParameterError(f"strain must be > 0 (u_w t / W_0), got {self.strain!r}")
        set_(self, "slip", check_slip(self.slip))
        set_(self, "friction_ratio", check_friction_ratio(self.friction_ratio))
        for name in ("friction", "friction_slope", "yield_exponent"):
            set_(self, name, finite(name, getattr(self, name)))
        if self.friction_slope < 0:
            raise ParameterError(
                f"friction_slope must be >= 0 (b_mu of mu = mu_s + b_mu I), got "
                f"{self.friction_slope!r}"
            )
        if not self.friction > 0:
            raise ParameterError(f"friction must be > 0 (mu), got {self.friction!r}")
        if not self.yield_exponent > 1:
            raise ParameterError(
                f"yield_exponent must be > 1 (n of the yield condition), got "
                f"{self.yield_exponent!r}"
            )
        for name in ("inertia_number", "regularisation", "ramp", "initial_layer"):
            value = finite(name, getattr(self, name))
            if not value > 0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
            set_(self, name, value)
        if self.oscillation is None and not self.ramp < self.strain:
            raise ParameterError(
                f"ramp must be below strain ({self.strain!r}): the wall would never reach "
                f"its full velocity, got {self.ramp!r}"
            )
        if not isinstance(self.nodes, (int, np.integer)) or not 12 <= self.nodes <= 400:
            raise ParameterError(f"nodes must be an integer in [12, 400], got {self.nodes!r}")
        rtol = finite("rtol", self.rtol)
        if not 1e-7 <= rtol < 0.1:
            raise ParameterError(
                f"rtol must be in [1e-7, 0.1) (below, Newton's corrections reach the roundoff "
                f"of the stiff residual), got {self.rtol!r}"
            )
        set_(self, "rtol", rtol)
        if self.normal_stress is not None:
            N = finite("normal_stress", self.normal_stress)
            if not N > 0:
                raise ParameterError(f"normal_stress must be > 0 (N), got {N!r}")
            set_(self, "normal_stress", N)
        if self.oscillation is not None:
            amplitude, period = (
                finite(n, v)
                for n, v in zip(
                    ("oscillation amplitude", "oscillation period"), self.oscillation, strict=True
                )
            )
            if not amplitude > 0 or not period > 0:
                raise ParameterError(
                    f"oscillation must be AMPLITUDE,PERIOD with both > 0, got {self.oscillation!r}"
                )
            set_(self, "oscillation", (amplitude, period))
        # Initial profile and wall values.
        y = self.gap * np.linspace(0.0, 1.0, 11)
        phi0 = self.initial_profile(y)
        self.closure.check_volume_fraction(phi0, "initial_phi")
        if self.wall_phi is None:
            set_(self, "wall_phi", float(phi0[0]))
        set_(self, "wall_phi", finite("wall_phi", self.wall_phi))
        self.closure.check_volume_fraction(self.wall_phi, "wall_phi")
        set_(self, "gravity", bool(self.gravity))
        if self.gravity:
            if self.normal_stress is None:
                raise ParameterError(
                    "gravity needs normal_stress (N on the moving wall, rho_p g d_p); a fixed "
                    "gap under gravity is not offered"
                )
            if self.base_phi is not None:
                raise ParameterError(
                    "base_phi applies only without gravity (the base has phi_y = 0)"
                )
            return
        if self.base_phi is None:
            set_(self, "base_phi", self.wall_phi)
        set_(self, "base_phi", finite("base_phi", self.base_phi))
        self.closure.check_volume_fraction(self.base_phi, "base_phi")

    def replace(self, **changes: object) -> StartUp:
        """A copy with some inputs changed (validated again)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ derived
    @property
    def stress_controlled(self) -> bool:
        return self.normal_stress is not None

    @property
    def bulk_plastic_modulus(self) -> float:
        """``mu_b = (n - 1)/(n mu)``."""
        return bulk_plastic_modulus(self.friction, self.yield_exponent)

    def initial_profile(self, y: Array) -> Array:
        """``phi(y, 0)`` as given (before the wall values are imposed)."""
        if callable(self.initial_phi):
            return np.asarray(self.initial_phi(np.asarray(y, dtype=float)), dtype=float)
        value = finite("initial_phi", self.initial_phi)
        return np.full(np.shape(y), value)

    def wall_velocity(self, t: float) -> float:
        """Velocity of the moving wall over ``u_w`` at time ``t`` (in ``d_p/u_w``)."""
        strain = t / self.gap
        if self.oscillation is not None:
            amplitude, period = self.oscillation
            return amplitude * math.sin(2 * math.pi * strain / period)
        if strain >= self.ramp:
            return 1.0
        return 0.5 * (1 - math.cos(math.pi * strain / self.ramp))

    def inputs(self) -> dict[str, object]:
        """Every input as plain values, for metadata."""
        out: dict[str, object] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "initial_phi":
                value = "profile" if callable(value) else float(value)
            elif f.name == "closure":
                out["closure"] = type(value).__name__
                out.update({c.name: getattr(value, c.name) for c in fields(value)})
                continue
            out[f.name] = value
        out["bulk_plastic_modulus"] = self.bulk_plastic_modulus
        return out


class _System:
    """The semi-discrete equations ``M dz/dt = f(t, z)`` of a :class:`StartUp`.

    State ``z = [u (n), psi (n), v (n), W, q]`` on the Chebyshev points ``xi_j`` of
    ``[0, 1]``: ``psi = W phi`` the areal mass, ``q = dW/dt`` (stress control) or the
    normal stress ``N(t)`` on the walls (fixed gap).  Rows: ``u`` slip (nodes 0, n-1),
    friction (1, n-2), momentum (2..n-3); ``psi`` mass everywhere; ``v`` impermeability
    (0, n-1), wall ``phi`` (1, n-2), the y-balance ``d sigma_yy/dxi = 0`` (2..n-3); ``W``
    and ``q`` as above.  With gravity the base rows are ``u = u_y = 0`` and ``phi_y = 0``,
    the balance is ``d sigma_yy/dy = -phi``, and ``p_c`` is a further block of ``n``
    algebraic unknowns: (2.9b) at the interior points, the balance at the two ends.
    """

    def __init__(self, case: StartUp) -> None:
        self.case = case
        n = self.n = case.nodes
        g = grid((0.0, 1.0), n)
        self.xi = g.y
        self.D, self.D2 = g.D, g.D2
        self.D3 = g.D @ g.D2
        self.quadrature = g.quadrature
        self.cumulative = g.cumulative
        self.interpolation_matrix = g.interpolation_matrix
        self.u = slice(0, n)
        self.psi = slice(n, 2 * n)
        self.v = slice(2 * n, 3 * n)
        self.iW, self.iq = 3 * n, 3 * n + 1
        self.size = 3 * n + 2
        if case.gravity:
            # p_c carried as a field: (2.9b) at the interior points, the y-balance at the
            # walls, so phi_yy is never needed at a wall.
            self.pc = slice(3 * n + 2, 4 * n + 2)
            self.size = 4 * n + 2
        mass = np.zeros(self.size)
        mass[self.u][2:-2] = 1.0
        mass[self.psi] = 1.0
        if case.stress_controlled:
            mass[self.iW] = 1.0
        self.mass = mass
        self.mu_b = case.bulk_plastic_modulus
        phi_ref = float(self.initial_mean())
        p_ref = (
            case.normal_stress if case.stress_controlled else float(case.closure.pressure(phi_ref))
        )
        self.reference_pressure = p_ref
        #: rho_p u_w^2 in the stress unit: I^2 W_0^2 p_ref (lengths in d_p).
        self.inertia = case.inertia_number**2 * case.gap**2 * p_ref
        #: gdot_0 in u_w / d_p.
        self.gdot_0 = case.regularisation / case.gap

    def initial_state(self) -> Array:
        case = self.case
        z = np.zeros(self.size)
        phi = self.initial_phi_nodes()
        z[self.psi] = case.gap * phi
        z[self.iW] = case.gap
        if case.stress_controlled:
            z[self.iq] = 0.0
        else:
            z[self.iq] = float(case.closure.pressure(self.initial_mean()))
        if case.gravity:  # hydrostatic: p_c = N + integral_0^y phi (stress control only)
            z[self.pc] = case.normal_stress + case.gap * (self.cumulative @ phi)
        return z

    def initial_phi_nodes(self) -> Array:
        case = self.case
        y, W, delta = case.gap * self.xi, case.gap, case.initial_layer
        given = case.initial_profile(y)
        phi = given + (case.wall_phi - given[0]) * np.exp(-y / delta)
        if not case.gravity:  # the base keeps phi_y = 0 with gravity
            phi += (case.base_phi - given[-1]) * np.exp(-(W - y) / delta)
            phi[-1] = case.base_phi
        phi[0] = case.wall_phi
        case.closure.check_volume_fraction(phi, "initial_phi (with the wall layers)")
        return phi

    def initial_mean(self) -> float:
        return float(self.quadrature @ self.initial_phi_nodes())

    # ------------------------------------------------------------------ fields
    def fields(self, t: float, z: NDArray) -> dict[str, NDArray]:
        """Every field of the state (batch axes first), in the physical units."""
        case = self.case
        u, psi, v = z[..., self.u], z[..., self.psi], z[..., self.v]
        W = z[..., self.iW, None]
        phi = psi / W

        def dy(values: NDArray, matrix: Array, order: int) -> NDArray:
            return (values @ matrix.T) / W**order

        Pi, dPi, _ = case.closure.pressure_and_derivatives(phi)
        p_c_of_phi = critical_state_pressure(Pi, dPi, dy(phi, self.D2, 2), case.ell)  # (2.9b)
        p_c = z[..., self.pc] if case.gravity else p_c_of_phi
        u_y, u_yyy = dy(u, self.D, 1), dy(u, self.D3, 3)
        v_y, v_yyy = dy(v, self.D, 1), dy(v, self.D3, 3)
        gdot = np.sqrt(u_y**2 + self.gdot_0**2)
        # mu(I) = mu_s + b_mu I, I = gdot d_p sqrt(rho_p/Pi) (self.inertia = rho_p u_w^2).
        mu = case.friction + case.friction_slope * inertia_number(gdot, Pi, self.inertia)
        shear_stress = mu * deviatoric_stress_over_mu(u_y / 2, u_yyy / 2, p_c, Pi, gdot, case.ell)
        p = mean_pressure(p_c, Pi, gdot, v_y, v_yyy, self.mu_b, case.ell)
        normal_stress = -p + mu * deviatoric_stress_over_mu(
            2 * v_y / 3, 2 * v_yyy / 3, p_c, Pi, gdot, case.ell
        )
        return {
            "u": u,
            "v": v,
            "phi": phi,
            "p": p,
            "p_c": p_c,
            "p_c_of_phi": p_c_of_phi,
            "shear_rate": u_y,
            "dilation_rate": v_y,
            "shear_stress": shear_stress,
            "normal_stress": normal_stress,
            "gdot": gdot,
            "friction": mu * np.ones_like(gdot),
            "W": W[..., 0],
        }

    def __call__(self, t: float, z: NDArray) -> NDArray:
        case = self.case
        F = self.fields(t, z)
        W = F["W"][..., None]
        u, v, phi, u_y = F["u"], F["v"], F["phi"], F["shear_rate"]
        sigma_yx, sigma_yy, gdot = F["shear_stress"], F["normal_stress"], F["gdot"]
        q = z[..., self.iq]
        W_t = q[..., None] if case.stress_controlled else np.zeros_like(W)
        xi = self.xi
        out = np.empty_like(z)

        # u: slip (3.2a), friction (3.2b, regularised), momentum with particle inertia.
        fu = out[..., self.u]
        fu[..., 0] = u[..., 0] - case.wall_velocity(t) - case.slip * u_y[..., 0]
        # The wall friction is (mu_w/mu) mu(I) at the wall (= mu_w when b_mu = 0).
        friction = sigma_yx + case.friction_ratio * F["friction"] * sigma_yy * u_y / gdot
        fu[..., 1] = friction[..., 0]
        if case.gravity:  # the non-shearing base (3.3)
            fu[..., -1] = u[..., -1]
            fu[..., -2] = u_y[..., -1]
        else:
            fu[..., -1] = u[..., -1] + case.slip * u_y[..., -1]
            fu[..., -2] = friction[..., -1]
        force = (sigma_yx @ self.D.T) / W
        fu[..., 2:-2] = ((xi * W_t - v) * u_y + force / (self.inertia * phi))[..., 2:-2]

        # psi = W phi: d psi/dt = -d/dxi [phi (v - xi dW/dt)].
        out[..., self.psi] = -(phi * (v - xi * W_t)) @ self.D.T

        # v: impermeable walls, phi held at the walls, quasi-static y-balance.
        fv = out[..., self.v]
        fv[..., 0] = v[..., 0]
        fv[..., -1] = v[..., -1] - W_t[..., 0]
        fv[..., 1] = phi[..., 0] - case.wall_phi
        if case.gravity:  # phi_y = 0 at the base (3.4e); d sigma_yy/dy = -rho_p g phi
            fv[..., -2] = (phi @ self.D.T)[..., -1]
            balance = (sigma_yy @ self.D.T) / W + phi
            fv[..., 2:-2] = balance[..., 2:-2]
            fp = out[..., self.pc]
            fp[..., 1:-1] = (F["p_c"] - F["p_c_of_phi"])[..., 1:-1]
            fp[..., 0] = balance[..., 0]
            fp[..., -1] = balance[..., -1]
        else:
            fv[..., -2] = phi[..., -1] - case.base_phi
            fv[..., 2:-2] = (sigma_yy @ self.D.T)[..., 2:-2]

        if case.stress_controlled:
            out[..., self.iW] = q
            out[..., self.iq] = sigma_yy[..., 0] + case.normal_stress
        else:
            out[..., self.iW] = W[..., 0] - case.gap
            out[..., self.iq] = q + sigma_yy[..., 0]
        return out

    def check(self, t: float, z: Array) -> None:
        phi = z[self.psi] / z[self.iW]
        closure = self.case.closure
        outside = ~((phi > closure.phi_min) & (phi < closure.phi_max))
        if np.any(outside):
            j = int(np.argmax(outside))
            raise StepFailure(
                f"phi = {phi[j]:.6g} at y = {self.xi[j] * z[self.iW]:.4g} d_p (strain "
                f"{t / self.case.gap:.4g}) left the closure's domain ({closure.phi_min:g}, "
                f"{closure.phi_max:g})"
            )
        if not z[self.iW] > 0:
            raise StepFailure(f"the gap closed (strain {t / self.case.gap:.4g})")


@dataclass(frozen=True)
class StartUpSolution:
    """The fields of a start-up over time.

    Attributes
    ----------
    case : StartUp
    dataset : xarray.Dataset
        Dimensions ``t`` (strain ``u_w t / W_0``) and ``y`` (``y = xi W_0``, ``xi`` in
        ``[0, 1]``: with stress control the point ``y`` sits at ``y W(t)/W_0``, see the
        variable ``position``).  Fields ``u``, ``v``, ``phi``, ``p``, ``p_c``,
        ``shear_rate``, ``dilation_rate``, ``shear_stress``, ``normal_stress`` on
        ``(t, y)`` (``v`` and the stresses NaN at ``t = 0``: the state at rest is not yet
        in balance); ``W``, ``N`` (``-sigma_yy`` at the moving wall), wall shear stresses
        and slip velocities on ``t``; the inputs and the integration report in attributes.
    report : IntegrationReport
    nodal : xarray.Dataset
        On ``t``, from the collocation nodes: ``mass`` (``integral phi dy``) and
        ``mid_velocity`` (``u(W/2)``).
    """

    case: StartUp
    dataset: xr.Dataset
    report: IntegrationReport
    nodal: xr.Dataset

    def write(self, path: str | Path) -> Path:
        """Write the dataset to NetCDF (``.nc``), atomically."""
        path = Path(path)
        if path.suffix != ".nc":
            raise ParameterError(f"start-up output must be a .nc file, got {str(path)!r}")
        return write_netcdf(
            self.dataset, path, "start-up of plane shear from rest", "StartUpSolution.write"
        )

    def at_strain(self, strain: float) -> xr.Dataset:
        """The profiles at the output strain nearest ``strain``."""
        return self.dataset.sel(t=strain, method="nearest")

    def mass(self) -> Array:
        """``integral_0^W phi dy`` at each output time, from the collocation nodes."""
        return np.asarray(self.nodal["mass"])

    def summary(self) -> dict[str, float]:
        ds = self.dataset
        last = ds.isel(t=-1)
        mass = self.mass()
        return {
            "strain": float(ds.t[-1]),
            "final_gap": float(last.W),
            "final_normal_stress": float(last.N),
            "final_mid_velocity": float(self.nodal["mid_velocity"][-1]),
            "final_mean_phi": float(mass[-1] / float(last.W)),
            "mass_drift": float(np.max(np.abs(mass / mass[0] - 1))),
            **{k: float(v) for k, v in self.report.as_dict().items()},
        }


def _output_strains(case: StartUp, outputs: int | ArrayLike) -> Array:
    if np.ndim(outputs) == 0:
        count = int(outputs)  # type: ignore[arg-type]
        if count < 2:
            raise ParameterError(f"outputs must be >= 2, got {outputs!r}")
        if case.oscillation is not None:  # equally spaced, to follow the periods
            strains = case.strain * np.arange(1, count + 1) / count
        else:  # geometric from a thousandth of the strain: the transient is short
            strains = case.strain * np.geomspace(1e-3, 1.0, count)
    else:
        strains = np.asarray(outputs, dtype=float)
        if strains.ndim != 1 or strains.size == 0 or np.any(np.diff(strains) <= 0):
            raise ParameterError("output strains must be an increasing list")
        if strains[0] <= 0 or strains[-1] > case.strain * (1 + 1e-12):
            raise ParameterError(
                f"output strains must lie in (0, {case.strain:g}] (the strain run)"
            )
    return strains


def solve_start_up(
    case: StartUp,
    outputs: int | ArrayLike = 40,
    points: int = 201,
    progress: Callable[[float, float], None] | None = None,
) -> StartUpSolution:
    """Integrate a :class:`StartUp` and return its fields at the output strains.

    Parameters
    ----------
    case : StartUp
    outputs : int or array_like
        Number of output strains (default 40), spaced geometrically from a thousandth of
        the strain run to all of it, or the strains themselves
        (increasing, in ``(0, strain]``); the initial state is output too.
    points : int
        Output points across the gap, uniform in ``xi`` (default 201, >= 2).
    progress : callable, optional
        ``progress(strain_done, strain_total)`` after each step.

    Raises
    ------
    ConvergenceError
        When the integration stalls (Newton fails at every step size, or ``phi`` leaves
        the closure's domain at every step size); the message gives the strain reached.
    """
    if not isinstance(points, (int, np.integer)) or not 2 <= points <= MAX_POINTS:
        raise ParameterError(f"points must be an integer in [2, {MAX_POINTS}], got {points!r}")
    strains = _output_strains(case, outputs)
    if strains.size * points > MAX_PROFILE_VALUES:
        raise ParameterError(
            f"outputs x points must be at most {MAX_PROFILE_VALUES:.0e} (about 30 MB per "
            f"field), got {strains.size} x {points}: fewer outputs or points"
        )
    system = _System(case)
    T = case.gap  # strain unit in d_p / u_w
    z0 = system.initial_state()
    # Absolute tolerances a tenth of rtol times each block's scale: velocities in u_w,
    # psi in W_0, W in W_0, q in p_ref (stress control: dW/dt in u_w).
    atol = np.full(system.size, 0.1 * case.rtol)
    atol[system.psi] *= case.gap
    atol[system.iW] *= case.gap
    if not case.stress_controlled:
        atol[system.iq] *= system.reference_pressure
    try:
        states, report = integrate(
            system,
            system.mass,
            z0,
            strains[-1] * T,
            rtol=case.rtol,
            atol=atol,
            first_step=(1e-6 if case.gravity else 1e-9) * T,
            output_times=strains * T,
            max_step=0.25 * T,
            check=system.check,
            progress=None if progress is None else (lambda t: progress(t / T, strains[-1])),
        )
    except ConvergenceError as exc:
        hint = ""
        reached = getattr(exc, "reached", None)
        if reached is not None:  # the time of the stop, in the user's strain
            hint = f" (at strain {reached / T:.6g} of {strains[-1]:g})"
        if case.gravity:
            hint += (
                " (under gravity only a start in hydrostatic balance can be integrated: "
                "initial_phi hydrostatic, docs/unsteady.md section 8)"
            )
        raise ConvergenceError(
            f"start-up did not complete: {exc.reason}{hint}", exc.residual
        ) from None
    all_states = np.vstack([z0, states])
    all_strains = np.concatenate([[0.0], strains])
    return _solution(case, system, all_strains, all_states, report, points)


def _solution(
    case: StartUp,
    system: _System,
    strains: Array,
    states: Array,
    report: IntegrationReport,
    points: int,
) -> StartUpSolution:
    F = system.fields(0.0, states)
    xi = np.linspace(0.0, 1.0, points)
    P = system.interpolation_matrix(xi)
    names = (
        "u",
        "v",
        "phi",
        "p",
        "p_c",
        "shear_rate",
        "dilation_rate",
        "shear_stress",
        "normal_stress",
    )
    stress_unit = "rho_p g d_p" if case.gravity else "stress unit of Pi"
    units = {
        "u": "u_w",
        "v": "u_w",
        "phi": "1",
        "p": stress_unit,
        "p_c": stress_unit,
        "shear_rate": "u_w/d_p",
        "dilation_rate": "u_w/d_p",
        "shear_stress": stress_unit,
        "normal_stress": stress_unit,
    }
    W = F["W"]
    # At t = 0 only the state at rest (u, phi, W) is meaningful: its algebraic fields (v
    # and the stresses) are not in balance until the first step enforces the algebraic
    # rows, so they are NaN in the output.
    algebraic = ("v", "p", "dilation_rate", "shear_stress", "normal_stress")
    for name in algebraic:
        F[name] = np.array(F[name], dtype=float)
        F[name][0] = np.nan
    data = {name: (("t", "y"), F[name] @ P.T, {"units": units[name]}) for name in names}
    data["position"] = (("t", "y"), W[:, None] * xi[None, :], {"units": "d_p"})
    data["W"] = ("t", W, {"units": "d_p", "long_name": "gap"})
    N = -F["normal_stress"][:, 0]
    if case.stress_controlled:
        N[0] = case.normal_stress  # imposed, also at rest
    data["N"] = ("t", N, {"long_name": "normal stress on the moving wall", "units": stress_unit})
    data["moving_wall_shear_stress"] = ("t", F["shear_stress"][:, 0], {"units": stress_unit})
    base = F["shear_stress"][:, -1]
    if case.gravity:
        # At the rigid base u_y = 0, so the stress law's value there (gdot = gdot_0) is not
        # resolved; the shear stress of the layer is that of the moving wall.
        base = np.full_like(base, np.nan)
    data["stationary_wall_shear_stress"] = ("t", base, {"units": stress_unit})
    wall_u = np.array([case.wall_velocity(s * case.gap) for s in strains])
    data["wall_velocity"] = ("t", wall_u, {"units": "u_w"})
    data["moving_wall_slip"] = ("t", F["u"][:, 0] - wall_u, {"units": "u_w"})
    data["stationary_wall_slip"] = ("t", F["u"][:, -1], {"units": "u_w"})
    attrs: dict[str, Any] = {
        "flow": "plane start-up",
        "control": "normal stress" if case.stress_controlled else "fixed gap",
        **case.inputs(),
        "reference_pressure": system.reference_pressure,
        **{f"integration_{k}": v for k, v in report.as_dict().items()},
    }
    ds = xr.Dataset(
        data,
        coords={
            "t": ("t", strains, {"long_name": "strain u_w t / W_0", "units": "1"}),
            "y": (
                "y",
                case.gap * xi,
                {"units": "d_p", "long_name": "distance xi W_0 from the moving wall at rest"},
            ),
        },
        attrs=attrs,
    )
    mid = system.interpolation_matrix(np.array([0.5]))[0]
    nodal = xr.Dataset(
        {
            "mass": ("t", W * (F["phi"] @ system.quadrature)),
            "mid_velocity": ("t", F["u"] @ mid),
        },
        coords={"t": strains},
    )
    return StartUpSolution(case=case, dataset=ds, report=report, nodal=nodal)
