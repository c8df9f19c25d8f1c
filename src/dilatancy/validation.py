"""Checks of scalar inputs shared by the rheology and the flows."""

from __future__ import annotations

import math

from dilatancy.errors import ParameterError

__all__ = ["MAX_LENGTH", "finite", "length"]

#: Largest length (gap, radius, ell) in d_p: far beyond any granular cell, and small enough
#: that squares and exponentials of lengths over ell stay finite.
MAX_LENGTH = 1e6


def finite(name: str, value: object) -> float:
    """``value`` as a finite float, or a :class:`ParameterError` naming ``name``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    return number


def length(name: str, value: object, meaning: str = "in d_p") -> float:
    """``value`` as a length in ``(0, MAX_LENGTH]`` d_p, or a :class:`ParameterError`."""
    number = finite(name, value)
    if not number > 0:
        raise ParameterError(f"{name} must be > 0 ({meaning}), got {value!r}")
    if number > MAX_LENGTH:
        raise ParameterError(f"{name} must be <= {MAX_LENGTH:g} ({meaning}), got {value!r}")
    return number
