"""The staged solve of a steady, fully developed shear flow of the Dsouza-Nott rheology.

For every such flow (plane or annular shear, with or without gravity) the reduced
equations decouple, and the solve runs in stages, each a
:class:`~dilatancy.solvers.problem.Problem` for the collocation engine:

1. the volume fraction ``phi``: (2.9b) with the flow's balance for ``p_c`` (uniform and
   unknown, fixed by the mean; or hydrostatic under gravity) and its wall conditions;
2. the shear stress from the flow's balance and its friction condition, and so the
   coefficient ``lambda`` of the reduced (2.9a), ``lap_s = lambda s``;
3. the shear-rate *shapes*: the linear problem for ``s`` with unit end values (one shape
   per extreme member of the velocity family, or the one profile under gravity);
4. the members: the flow's slip conditions fix the velocity of each shape.

This module knows the rheology's equations only through
:class:`~dilatancy.rheology.dsouza_nott.DsouzaNott` and the geometry only through the
flow (:mod:`dilatancy.flows`); it returns the pieces a solution object assembles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from dilatancy.errors import ConvergenceError, InadmissibleError
from dilatancy.flows.geometry import Geometry
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.solvers.collocation import CollocationSolution, FieldSolution, solve, solve_linear
from dilatancy.solvers.problem import Condition, EndValue, LocalValues, Problem

__all__ = ["ShearFlow", "SteadyShearStages", "solve_stages", "volume_fraction_problem"]

Array = NDArray[np.float64]
Field = Callable[[Array], Array]

#: Most continuation steps tried before a volume-fraction problem is declared unsolvable.
MAX_CONTINUATION_STEPS = 24
#: Tolerance of the volume-fraction stage relative to the requested one: ``Pi`` is steep
#: (``Pi'/Pi ~ 10^2`` at ``phi ~ 0.6``), so the velocity amplifies errors in phi through
#: ``lambda ~ 1/Pi(phi)``; phi is resolved finer than the velocity.
PHI_TOLERANCE_FACTOR = 0.1


class ShearFlow(Protocol):
    """What a steady shear flow states for the staged solve (see :mod:`dilatancy.flows`)."""

    rheology: DsouzaNott
    geometry: Geometry

    @property
    def domain(self) -> tuple[float, float]:
        """The deforming layer ``(a, b)``."""
        ...

    @property
    def pressure_constants(self) -> int:
        """Unknown constants of the volume-fraction problem (1: a uniform ``P``; 0)."""
        ...

    def volume_fraction_conditions(self) -> tuple[Condition, ...]:
        """The ``2 + pressure_constants`` conditions on ``phi`` (and ``P``)."""
        ...

    def critical_pressure(
        self, x: Array, values: LocalValues, constants: Array
    ) -> tuple[Array, dict[Any, Array], Array]:
        """``p_c`` at the collocation points from the balance (shape (m,), or (1,) if
        uniform), with its partials in the local quantities of ``phi`` (``{order: array}``)
        and in the constants (shape (m, k), or (1, k) if the same at every point)."""
        ...

    def critical_pressure_field(self, phi: FieldSolution, constants: Array) -> Field:
        """``p_c(x)`` of a solved volume fraction."""
        ...

    def volume_fraction_guess(self) -> tuple[Field, Array]:
        """A starting ``phi(x)`` and constants."""
        ...

    def continuation(self) -> tuple[dict[str, float], dict[str, float]]:
        """Wall values of a nearly uniform state and the requested ones (by parameter)."""
        ...

    def replace(self, **changes: object) -> ShearFlow: ...

    def volume_fraction_inputs(self) -> str:
        """The inputs that decide whether (2.9b) has a solution, for error messages."""
        ...

    def check_volume_fraction_solution(self, solution: CollocationSolution) -> None:
        """Raise :class:`~dilatancy.errors.InadmissibleError` if the solved volume fraction
        does not satisfy what the balances need (e.g. ``P > 0``)."""
        ...

    def constant_phi_fields(self) -> tuple[Field, Field]:
        """``phi(x)`` and ``p_c(x)`` of the constant-phi variant."""
        ...

    def shear_stress_profile(self, p_c: Field, phi: Field) -> Field:
        """``sigma/mu(x)`` (the shear component) from the balance and wall friction, given
        the solved ``p_c`` and ``phi`` (a :class:`FieldSolution`, or a function of ``x``
        for constant phi)."""
        ...

    @property
    def shape_end_values(self) -> tuple[tuple[float, float], ...]:
        """``(s(a), s(b))`` of the shear-rate shape of each extreme member."""
        ...

    def velocity_from_shape(self, shape: CollocationSolution) -> tuple[float, float]:
        """``(u(a), c)`` of the member ``s = c shape`` from the slip conditions."""
        ...


def volume_fraction_problem(flow: ShearFlow) -> Problem:
    """Stage 1: (2.9b) for ``phi`` with the flow's ``p_c`` balance and wall conditions.

    The residual is :meth:`DsouzaNott.volume_fraction_residual` with ``lap phi`` of the
    flow's geometry; its linearisation is assembled from the rheology's and the flow's
    partials by the chain rule (the tests compare it with the complex step).
    """
    rheology, geometry = flow.rheology, flow.geometry
    closure = rheology.closure

    def residual(x: Array, v: LocalValues, c: Array) -> dict[str, Array]:
        lap = geometry.scalar_laplacian(x, v, "phi")
        p_c = flow.critical_pressure(x, v, c)[0]
        return {"phi": rheology.volume_fraction_residual(v("phi"), lap, p_c, partials=False)}

    def linearisation(x: Array, v: LocalValues, c: Array):
        lap = geometry.scalar_laplacian(x, v, "phi")
        p_c, dpc, dpc_dc = flow.critical_pressure(x, v, c)
        R, d_phi, d_lap, d_pc = rheology.volume_fraction_residual(v("phi"), lap, p_c)
        # Chain rule: R depends on phi directly, on lap phi (the geometry's derivatives)
        # and on p_c (the flow's balance: the running integral, or the constants).
        partials = {("phi", "phi", 0): d_phi}
        for order, coefficient in geometry.scalar_laplacian_partials(x).items():
            partials["phi", "phi", order] = d_lap * coefficient
        for order, coefficient in dpc.items():
            key = ("phi", "phi", order)
            partials[key] = partials.get(key, 0.0) + d_pc * coefficient
        return {"phi": R}, partials, {"phi": d_pc[:, None] * dpc_dc}

    def admissible(fields: dict[str, Array]) -> bool:
        phi = fields["phi"]
        return bool(phi.min() > closure.phi_min and phi.max() < closure.phi_max)

    return Problem(
        domain=flow.domain,
        fields=("phi",),
        residual=residual,
        conditions=flow.volume_fraction_conditions(),
        constants=flow.pressure_constants,
        linearisation=linearisation,
        admissible=admissible,
    )


def shear_rate_problem(flow: ShearFlow, coefficient: Field) -> Problem:
    """Stage 3: the linear problem ``lap_s = lambda(x) s`` for a shear-rate shape.

    The conditions are the end values ``s(a) = 1, s(b) = 0`` (replaced by
    :func:`solve_linear` with each row of :attr:`ShearFlow.shape_end_values`).
    """
    geometry = flow.geometry
    a, b = flow.domain

    def residual(x: Array, v: LocalValues, c: Array) -> dict[str, Array]:
        return {"s": geometry.shear_laplacian(x, v, "s") - coefficient(x) * v("s")}

    def linearisation(x: Array, v: LocalValues, c: Array):
        lam = coefficient(x)
        partials = {
            ("s", "s", order): p for order, p in geometry.shear_laplacian_partials(x).items()
        }
        partials["s", "s", 0] = partials.get(("s", "s", 0), 0.0) - lam
        R = geometry.shear_laplacian(x, v, "s") - lam * v("s")
        return {"s": R}, partials, {"s": np.zeros((x.size, 0))}

    conditions = (
        Condition(((1.0, EndValue("s", "a")),), 1.0),
        Condition(((1.0, EndValue("s", "b")),), 0.0),
    )
    return Problem(
        domain=(a, b),
        fields=("s",),
        residual=residual,
        conditions=conditions,
        linearisation=linearisation,
        linear=True,
    )


@dataclass(frozen=True)
class SteadyShearStages:
    """The results of the stages, for a solution object to assemble.

    Attributes
    ----------
    phi, p_c, phi_second_derivative : callable
        Fields on the deforming layer (``x`` shape (m,) to shape (m,)).
    shear_stress : callable
        ``sigma/mu(x)``, the shear component over ``mu``, from the balance.
    shapes : tuple of CollocationSolution
        The shear-rate shape of each extreme member (one under gravity).
    velocities : tuple of (float, float)
        ``(u(a), c)`` of each member (``s = c shape``).
    phi_solution : CollocationSolution or None
        Stage 1's solution (None for constant phi): a warm start for nearby solves.
    convergence : dict
        Per stage (``"phi"``, ``"u"``): points, Newton iterations, residual, tail.
    """

    phi: Field
    p_c: Field
    phi_second_derivative: Field
    shear_stress: Field
    shapes: tuple[CollocationSolution, ...]
    velocities: tuple[tuple[float, float], ...]
    phi_solution: CollocationSolution | None
    convergence: dict[str, dict[str, Any]]


def _info(sol: CollocationSolution) -> dict[str, Any]:
    return {
        "points": sol.points,
        "newton_iterations": sol.newton_iterations,
        "residual": sol.residual,
        "coefficient_tail": sol.coefficient_tail,
    }


def solve_volume_fraction(
    flow: ShearFlow, tol: float, warm_start: CollocationSolution | None = None
) -> CollocationSolution:
    """Stage 1 with fall-backs: a warm start, the flow's guess, then continuation in the
    wall values from a nearly uniform state (halving the step when Newton fails)."""
    problem = volume_fraction_problem(flow)
    if warm_start is not None and warm_start.grid.domain == problem.domain:
        try:
            return solve(
                problem, warm_start, warm_start.constants, tol=tol, initial_points=warm_start.points
            )
        except ConvergenceError:
            pass
    guess, constants = flow.volume_fraction_guess()
    try:
        return solve(problem, guess, constants, tol=tol)
    except ConvergenceError as first_error:
        failure = first_error
    start, target = flow.continuation()
    current = flow.replace(**start)
    sol = solve(volume_fraction_problem(current), *current.volume_fraction_guess(), tol=tol)
    s, ds = 0.0, 0.25
    for _ in range(MAX_CONTINUATION_STEPS):
        trial_s = min(1.0, s + ds)
        values = {k: start[k] + trial_s * (target[k] - start[k]) for k in start}
        trial = flow.replace(**values)
        try:
            sol = solve(
                volume_fraction_problem(trial),
                sol,
                sol.constants,
                tol=tol,
                initial_points=sol.points,
            )
            s = trial_s
            if s >= 1.0:
                return sol
            ds = min(2 * ds, 0.5)
        except ConvergenceError as exc:
            ds /= 2
            failure = exc
            if ds < 1e-3:
                break
    raise ConvergenceError(
        f"volume-fraction problem did not converge (continuation stalled at {s:.3f} of the "
        f"way to the wall values; last: {failure.reason})",
        failure.residual,
    )


def solve_stages(
    flow: ShearFlow, tol: float, warm_start: CollocationSolution | None = None
) -> SteadyShearStages:
    """Run the stages for ``flow`` at relative accuracy ``tol``.

    After stage 1 the flow checks what its balances need of the volume fraction
    (:meth:`ShearFlow.check_volume_fraction_solution`, such as ``P > 0``).

    Raises
    ------
    ConvergenceError
        When a stage does not converge; the message carries the residual.
    InadmissibleError
        When the shear rate of a member would change sign (no admissible velocity), or the
        flow refuses the volume fraction (:meth:`ShearFlow.check_volume_fraction_solution`).
    """
    convergence: dict[str, dict[str, Any]] = {}
    vf: CollocationSolution | None = None
    if flow.rheology.constant_phi:
        phi, p_c = flow.constant_phi_fields()

        def d2phi(x: Array) -> Array:
            return np.zeros(np.shape(x))

        points = 33
    else:
        try:
            vf = solve_volume_fraction(flow, PHI_TOLERANCE_FACTOR * tol, warm_start)
        except ConvergenceError as exc:
            raise ConvergenceError(
                f"{exc.reason}: no volume-fraction profile found "
                f"for {flow.volume_fraction_inputs()}",
                exc.residual,
            ) from None
        flow.check_volume_fraction_solution(vf)
        convergence["phi"] = _info(vf)
        phi = vf.field("phi")
        p_c = flow.critical_pressure_field(phi, vf.constants)

        def d2phi(x: Array) -> Array:
            return vf.derivative(x, 2)

        points = vf.points

    rheology = flow.rheology
    sigma = flow.shear_stress_profile(p_c, phi)

    def coefficient(x: Array) -> Array:
        return rheology.shear_rate_coefficient(phi(x), p_c(x), sigma(x))

    # Same grid as phi (refined if the shear-rate shape needs it): no interpolation.
    shapes = solve_linear(
        shear_rate_problem(flow, coefficient), flow.shape_end_values, tol=tol, initial_points=points
    )
    for shape in shapes:  # lambda > 0 keeps every shape one-signed; check, never assume
        if shape.w.min() < -1e-9 * np.abs(shape.w).max():
            raise InadmissibleError(
                "the shear rate of an extreme member changes sign inside the layer "
                "(lambda is not positive): no admissible velocity"
            )
    convergence["u"] = _info(max(shapes, key=lambda sol: sol.points))
    return SteadyShearStages(
        phi=phi,
        p_c=p_c,
        phi_second_derivative=d2phi,
        shear_stress=sigma,
        shapes=tuple(shapes),
        velocities=tuple(flow.velocity_from_shape(shape) for shape in shapes),
        phi_solution=vf,
        convergence=convergence,
    )
