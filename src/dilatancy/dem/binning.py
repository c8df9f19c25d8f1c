"""Profiles from particle data: slab-volume binning.

Each sphere contributes to each bin the part of its volume lying inside the bin's slab
(exact sphere-slab intersection), so ``phi`` shows no false layering from counting
centres, and velocities are averaged with the same volume weights.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["bin_edges", "slab_profiles", "slab_volumes"]

Array = NDArray[np.float64]


def bin_edges(extent: float, width: float) -> Array:
    """Edges ``0, width, ..., n width`` of the whole bins fitting in ``[0, extent]``."""
    n = int(np.floor(extent / width + 1e-9))
    if n < 1:
        raise ValueError(f"no bin of width {width} fits in {extent}")
    return np.arange(n + 1) * width


def slab_volumes(centres: Array, radii: Array, edges: Array) -> Array:
    """Volume of each sphere inside each slab ``[edges[k], edges[k+1])``.

    ``V = pi [r^2 s - s^3/3]`` between the clipped offsets ``s`` of the slab faces from
    the centre.  Shapes: ``centres`` and ``radii`` (n,), ``edges`` (m+1,); returns (n, m).
    """
    c = np.asarray(centres, dtype=float)[:, None]
    r = np.asarray(radii, dtype=float)[:, None]
    lo = np.clip(edges[None, :-1] - c, -r, r)
    hi = np.clip(edges[None, 1:] - c, -r, r)

    def primitive(s: Array) -> Array:
        return np.pi * (r * r * s - s**3 / 3.0)

    return primitive(hi) - primitive(lo)


def slab_profiles(
    y: Array, radii: Array, velocity: Array, edges: Array, area: float
) -> tuple[Array, Array]:
    """Volume fraction and volume-weighted mean velocity per bin.

    Parameters
    ----------
    y, radii, velocity : ndarray, shape (n,)
        Sphere centre coordinates across the bins, radii and streamwise velocities.
    edges : ndarray, shape (m+1,)
        Bin edges.
    area : float
        Cross-section ``L D`` of the periodic cell.

    Returns
    -------
    phi, u : ndarray, shape (m,)
        ``u`` is NaN in a bin holding no particle volume.
    """
    volumes = slab_volumes(y, radii, edges)
    solid = volumes.sum(axis=0)
    phi = solid / (area * np.diff(edges))
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(
            solid > 0, (volumes * np.asarray(velocity)[:, None]).sum(axis=0) / solid, np.nan
        )
    return phi, u
