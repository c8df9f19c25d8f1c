"""Checks of scalar inputs shared by the rheology and the flows."""

from __future__ import annotations

import math

from dilatancy.errors import ParameterError

__all__ = ["MAX_LENGTH", "MIN_WIDTH", "check_annulus", "finite", "length", "width"]

#: Largest length (gap, radius, ell) in d_p: far beyond any granular cell, and small enough
#: that squares and exponentials of lengths over ell stay finite.
MAX_LENGTH = 1e6
#: Smallest width of a layer (gap, annulus, channel) in d_p: a continuum needs at least a
#: particle across it (below, (2.9) solves, but describes nothing).
MIN_WIDTH = 1.0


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


def width(name: str, value: object, meaning: str = "in d_p") -> float:
    """A layer's width as :func:`length`, and at least :data:`MIN_WIDTH` (one particle)."""
    number = length(name, value, meaning)
    if number < MIN_WIDTH:
        raise ParameterError(
            f"{name} must be >= {MIN_WIDTH:g} ({meaning}: at least one particle across), "
            f"got {value!r}"
        )
    return number


def check_annulus(inner_radius: float, outer_radius: float) -> None:
    """Refuse an annulus narrower than :data:`MIN_WIDTH` (``R_o - R_i``, one particle)."""
    if not outer_radius >= inner_radius + MIN_WIDTH:
        raise ParameterError(
            f"outer_radius must be >= inner_radius + {MIN_WIDTH:g} = "
            f"{inner_radius + MIN_WIDTH:g} (R_o - R_i at least one particle), "
            f"got {outer_radius!r}"
        )
