"""What every steady shear flow shares: its rheology, read through the case."""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from dilatancy.errors import InadmissibleError, ParameterError
from dilatancy.flows.steady_shear import volume_fraction_problem
from dilatancy.rheology.closures import CriticalStateClosure
from dilatancy.rheology.dsouza_nott import DsouzaNott
from dilatancy.solvers.collocation import CollocationSolution
from dilatancy.solvers.problem import Problem

__all__ = ["UNIFORM_PRESSURE", "FlowCase", "rheology_of"]

#: ``d p_c / d P`` of a uniform ``p_c = P``, shape (1, 1): broadcast over the points by a
#: flow's ``critical_pressure`` (read only).
UNIFORM_PRESSURE = np.ones((1, 1))
UNIFORM_PRESSURE.setflags(write=False)


def rheology_of(rheology: DsouzaNott | None, **given: Any) -> DsouzaNott:
    """The rheology of a flow: ``rheology`` (default :class:`DsouzaNott`) with those of its
    parameters that are given (not None) applied."""
    base = rheology if rheology is not None else DsouzaNott()
    changes = {k: v for k, v in given.items() if v is not None}
    return base.replace(**changes) if changes else base


class FlowCase:
    """Mixin of the flow dataclasses: ``case.ell``, ``case.closure`` and
    ``case.constant_phi`` read the rheology (as the command line and case files give
    them), :meth:`replace` copies with changes (``ell`` and the like change the rheology)."""

    rheology: DsouzaNott

    @property
    def ell(self) -> float:
        """Non-local length of the rheology, in ``d_p``."""
        return self.rheology.ell

    @property
    def closure(self) -> CriticalStateClosure:
        """``Pi(phi)`` of the rheology."""
        return self.rheology.closure

    @property
    def constant_phi(self) -> bool:
        """Whether the rheology holds phi uniform."""
        return self.rheology.constant_phi

    def replace(self, **changes: object) -> Any:
        """A copy with some parameters changed (validated again)."""
        current = {f.name: getattr(self, f.name) for f in fields(self)}  # type: ignore[arg-type]
        current.update(changes)
        return type(self)(**current)

    def volume_fraction_problem(self) -> Problem:
        """The volume-fraction problem of this case (stage 1 of the solve)."""
        if self.constant_phi:
            raise ParameterError("constant_phi has no volume-fraction problem")
        return volume_fraction_problem(self)

    def volume_fraction_inputs(self) -> str:
        """The inputs that decide whether (2.9b) has a solution, for error messages."""
        raise NotImplementedError

    def check_volume_fraction_solution(self, solution: CollocationSolution) -> None:
        """Refuse a volume fraction whose uniform ``p_c`` is not compressive: (2.9b) can
        balance with ``p_c <= 0`` (walls much denser than the mean for a long ``ell``), but
        the model needs a compressive ``p_c`` (and ``lambda > 0``)."""
        if solution.constants.size and not solution.constants[0] > 0:
            raise InadmissibleError(
                f"no solution with a positive critical-state pressure "
                f"(p_c = {solution.constants[0]:.3g}) for {self.volume_fraction_inputs()}"
            )
