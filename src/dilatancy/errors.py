"""Exceptions raised by dilatancy.

Every input check raises :class:`ParameterError` naming the parameter and its allowed
range; a solver that does not converge raises :class:`ConvergenceError` with its residual.
The command line turns either into a one-line message and a non-zero exit status.

A message names a parameter by its Python name (``mean_phi``), so that the command line
can show it as its option (``--mean-phi``) and nothing else: a name with an underscore as
it is, a one-word name as the message's first word or between two backquote characters
(:func:`named`).  A name in single quotes (``'friction_ratio'``) is a value typed by the
user or a key of a file, and is shown as written.
"""

from __future__ import annotations

__all__ = [
    "ConvergenceError",
    "DegenerateProblemError",
    "DilatancyError",
    "InadmissibleError",
    "MissingParameterError",
    "OutputError",
    "ParameterError",
    "named",
]


def named(name: str) -> str:
    """A parameter as a message names it: ``mean_phi`` as it is, ``slip`` between two
    backquote characters (a one-word name is marked, so that it is not taken for a word of
    the prose)."""
    return name if "_" in name else f"`{name}`"


class DilatancyError(Exception):
    """Base class of the errors this library raises on purpose."""


class ParameterError(DilatancyError, ValueError):
    """An input outside its allowed range; the message names it and the range."""


class MissingParameterError(ParameterError):
    """A parameter without which there is no case was not given (on the command line:
    a malformed command, exit status 2)."""


class OutputError(DilatancyError, OSError):
    """A file or directory that cannot be written; the message names it and the reason."""


class InadmissibleError(ParameterError):
    """Inputs for which the model has no admissible solution: a mid-gap velocity outside the
    family, a volume fraction that needs a non-compressive ``p_c``, a shear rate that would
    change sign.  A property of the inputs, not a failure of the solver (sweeps file it with
    the inadmissible parameters)."""


class DegenerateProblemError(ParameterError):
    """A boundary-value problem whose solution is not unique and no member was selected."""


class ConvergenceError(DilatancyError, RuntimeError):
    """A solver that did not converge; ``residual`` is its last residual norm, ``reason``
    the message without it."""

    def __init__(self, message: str, residual: float) -> None:
        super().__init__(f"{message} (residual {residual:.3e})")
        self.reason = message  # the message without its residual
        self.residual = residual
