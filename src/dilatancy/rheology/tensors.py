"""Tensor helpers on stacks of 3x3 tensors, shape (..., 3, 3)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["check_tensor", "deviator", "double_dot", "trace"]

Array = NDArray[np.float64]


def check_tensor(name: str, value: ArrayLike) -> Array:
    """``value`` as a float array of 3x3 tensors, shape (..., 3, 3), or a ValueError."""
    value = np.asarray(value, dtype=float)
    if value.ndim < 2 or value.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3), got {value.shape}")
    return value


def trace(a: Array) -> Array:
    """``tr(a)`` of shape (...)."""
    return np.trace(a, axis1=-2, axis2=-1)


def deviator(a: Array) -> Array:
    """``a - tr(a) I / 3``, same shape."""
    return a - trace(a)[..., None, None] * np.eye(3) / 3


def double_dot(a: Array, b: Array) -> Array:
    """``a : b = a_ij b_ij``, shape (...)."""
    return np.einsum("...ij,...ij->...", a, b)
