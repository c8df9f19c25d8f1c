"""Steady-state detection and block averages for sampled DEM time series."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["block_average", "steady_start"]

Array = NDArray[np.float64]


def steady_start(
    series: Array,
    window: int,
    tolerance: Array | float,
    min_windows: int = 2,
) -> int | None:
    """The first sample from which the series is stationary, or None.

    ``series`` has shape (n_samples, n_quantities) (e.g. the wall shear stress and the
    velocity in each bin).  It is cut into consecutive windows of ``window`` samples; the
    state is steady from window ``j`` on when at least ``min_windows`` windows follow
    from ``j`` (the span to be averaged) and the mean of every one of them stays within
    ``tolerance`` (per quantity, absolute) of their common mean.  Returns the first
    sample of that window.  Demanding the whole averaging span keeps a short quiet tail
    of a wandering series from passing for a steady state.
    """
    series = np.asarray(series, dtype=float)
    if series.ndim == 1:
        series = series[:, None]
    tol = np.broadcast_to(np.asarray(tolerance, dtype=float), series.shape[1:])
    min_windows = max(2, int(min_windows))
    n_windows = series.shape[0] // window if window >= 1 else 0
    if n_windows < min_windows:
        return None
    means = series[: n_windows * window].reshape(n_windows, window, -1).mean(axis=1)
    for j in range(n_windows - min_windows + 1):
        overall = means[j:].mean(axis=0)
        if np.all(np.abs(means[j:] - overall) <= tol):
            return j * window
    return None


def block_average(samples: Array, blocks: int) -> tuple[Array, Array]:
    """Mean and standard error from ``blocks`` contiguous block means.

    ``samples`` has shape (n_samples, ...); the standard error is
    ``std(block means, ddof=1) / sqrt(blocks)``, which accounts for correlation between
    successive samples when blocks are longer than the correlation time.
    """
    samples = np.asarray(samples, dtype=float)
    n = samples.shape[0] // blocks
    if n < 1:
        raise ValueError(f"{samples.shape[0]} samples cannot make {blocks} blocks")
    means = samples[: n * blocks].reshape(blocks, n, *samples.shape[1:]).mean(axis=1)
    return means.mean(axis=0), means.std(axis=0, ddof=1) / np.sqrt(blocks)
