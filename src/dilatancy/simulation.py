"""Facade: solve a flow's steady state and wrap the stages in its solution object."""

from __future__ import annotations

from typing import Any

from dilatancy.errors import ParameterError
from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.flows.registry import flow_of_case
from dilatancy.flows.steady_shear import solve_stages
from dilatancy.solution import (
    AnnularShearSolution,
    PlaneShearSolution,
    ShearSolution,
    VelocityMember,
    family_fraction,
)

__all__ = ["solve_annular_shear", "solve_plane_shear", "solve_steady"]


def _check_tolerance(tol: Any) -> None:
    if not (isinstance(tol, (int, float)) and 1e-15 <= tol < 1):
        raise ParameterError(f"tol must be in [1e-15, 1) (relative accuracy), got {tol!r}")


def solve_steady(
    case: PlaneShear | AnnularShear,
    tol: float = 1e-10,
    warm_start: ShearSolution | None = None,
    select: bool = True,
) -> ShearSolution:
    """Solve the steady state of a shear flow (plane or annular shear).

    Parameters
    ----------
    case : PlaneShear or AnnularShear
        The validated flow and rheology.
    tol : float
        Relative accuracy target of the spectral solver (Newton update and Chebyshev
        coefficient tail of each field).
    warm_start : ShearSolution, optional
        A solution of a nearby case (same layer): its volume fraction starts Newton's
        method, which saves most iterations in sweeps and fits.
    select : bool
        Where the velocity is a family (no gravity), select the member given by
        ``case.mid_velocity`` (checking it is admissible).  False returns the member with
        all the shear at the moving wall, for callers that pick members with
        :meth:`ShearSolution.member` themselves.

    Returns
    -------
    PlaneShearSolution or AnnularShearSolution

    Raises
    ------
    ConvergenceError
        When a stage does not converge (the message carries the residual).
    InadmissibleError
        A :class:`ParameterError`: when ``mid_velocity`` lies outside the admissible range
        of the family (the message gives the range), the volume fraction needs a
        ``p_c <= 0``, or no admissible velocity exists.
    """
    _check_tolerance(tol)
    previous = warm_start.phi_solution if warm_start is not None else None
    stages = solve_stages(case, tol, previous)
    curved = case.geometry.curved
    members = tuple(
        VelocityMember(shape, u_a, c, curved)
        for shape, (u_a, c) in zip(stages.shapes, stages.velocities, strict=True)
    )
    kind = flow_of_case(case).solution
    fraction = 1.0
    if case.has_family and select and case.mid_velocity is not None:
        # The family u = t u_A + (1 - t) u_B of the two extreme members.
        fraction = family_fraction(members, case.mid_point, case.mid_velocity)
    return kind(
        case=case,
        phi=stages.phi,
        p_c=stages.p_c,
        phi_second_derivative=stages.phi_second_derivative,
        members=members,
        fraction=fraction,
        shear_stress=stages.shear_stress,
        phi_solution=stages.phi_solution,
        convergence=stages.convergence,
    )


def solve_plane_shear(
    case: PlaneShear,
    tol: float = 1e-10,
    warm_start: PlaneShearSolution | None = None,
    select: bool = True,
) -> PlaneShearSolution:
    """Solve steady plane shear (section 3 of Dsouza & Nott 2020); see :func:`solve_steady`."""
    if not isinstance(case, PlaneShear):
        raise ParameterError(f"case must be a PlaneShear, got {type(case).__name__}")
    return solve_steady(case, tol, warm_start, select)


def solve_annular_shear(
    case: AnnularShear,
    tol: float = 1e-10,
    warm_start: AnnularShearSolution | None = None,
    select: bool = True,
) -> AnnularShearSolution:
    """Solve steady annular (cylindrical Couette) shear (MODEL.md section 6); see
    :func:`solve_steady`."""
    if not isinstance(case, AnnularShear):
        raise ParameterError(f"case must be an AnnularShear, got {type(case).__name__}")
    return solve_steady(case, tol, warm_start, select)
