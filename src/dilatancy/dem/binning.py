"""Profiles from particle data: slab-volume binning.

Each sphere contributes to each bin the part of its volume lying inside the bin's slab
(exact sphere-slab intersection), so ``phi`` shows no false layering from counting
centres, and velocities are averaged with the same volume weights.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "bin_edges",
    "covering_bin_edges",
    "ring_areas",
    "ring_profiles",
    "shell_volumes",
    "slab_profiles",
    "slab_volumes",
]

Array = NDArray[np.float64]


def bin_edges(extent: float, width: float) -> Array:
    """Edges ``0, width, ..., n width`` of the whole bins fitting in ``[0, extent]``."""
    n = int(np.floor(extent / width + 1e-9))
    if n < 1:
        raise ValueError(f"no bin of width {width} fits in {extent}")
    return np.arange(n + 1) * width


def covering_bin_edges(extent: float, width: float) -> Array:
    """Edges of ``n`` equal bins covering ``[0, extent]`` exactly, their width as close to
    ``width`` as whole bins allow (``n = round(extent / width)``, at least 1); the edges
    of :func:`bin_edges` when ``extent`` is a whole number of ``width``.

    A layer whose wall moves (stress control, gravity on a free wall) is rarely a whole
    number of bins: whole bins from one wall would drop the strip at the other, where a
    shear band may sit.
    """
    if not extent > 0:
        raise ValueError(f"no bin fits in an extent of {extent}")
    n = max(1, int(np.rint(extent / width)))
    if abs(extent - n * width) <= 1e-9 * width:
        return np.arange(n + 1) * width
    return np.linspace(0.0, extent, n + 1)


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


def _disc_in_circle(distance: Array, radius: Array, circle: Array) -> Array:
    """Area of a disc of ``radius`` centred ``distance`` from the origin inside the circle
    of radius ``circle`` about the origin (the lens area of two intersecting circles)."""
    d, a, R = np.broadcast_arrays(distance, radius, circle)
    d = np.maximum(d, 1e-300)
    with np.errstate(invalid="ignore"):
        cos_a = np.clip((d * d + a * a - R * R) / (2 * d * a), -1.0, 1.0)
        cos_r = np.clip((d * d + R * R - a * a) / (2 * d * np.maximum(R, 1e-300)), -1.0, 1.0)
        kite = np.sqrt(np.maximum((-d + a + R) * (d + a - R) * (d - a + R) * (d + a + R), 0.0))
    lens = a * a * np.arccos(cos_a) + R * R * np.arccos(cos_r) - 0.5 * kite
    return np.where(
        d >= a + R,
        0.0,
        np.where(d <= R - a, np.pi * a * a, np.where(d <= a - R, np.pi * R * R, lens)),
    )


def ring_areas(distances: Array, radii: Array, edges: Array) -> Array:
    """Area of each disc inside each ring ``edges[k] <= r < edges[k+1]`` (exact).

    Shapes: ``distances`` (centre distances from the axis) and ``radii`` (n,), ``edges``
    (m+1,); returns (n, m).  The difference of two lens areas (disc inside the circles of
    radius ``edges[k+1]`` and ``edges[k]``).
    """
    d = np.asarray(distances, dtype=float)[:, None]
    a = np.asarray(radii, dtype=float)[:, None]
    inside = _disc_in_circle(d, a, np.asarray(edges, dtype=float)[None, :])
    return np.diff(inside, axis=1)


#: Gauss-Legendre nodes per smooth piece of the integral over the height of a sphere.
_SHELL_NODES = 24


def shell_volumes(distances: Array, radii: Array, edges: Array) -> Array:
    """Volume of each sphere inside each cylindrical shell ``edges[k] <= r < edges[k+1]``.

    The slice of a sphere (centre ``c`` from the axis, radius ``a``) at height ``z`` is a
    disc of radius ``sqrt(a^2 - z^2)`` whose area inside a circle of radius ``R`` is the
    lens area; the volume inside the cylinder is its integral over ``z``.  The integrand
    is smooth except where the slice touches the circle, at ``a^2 - z^2 = (R -+ c)^2``:
    the integral is split there and each piece is integrated by Gauss-Legendre on the
    substitution ``z = a sin(theta)`` (which removes the square-root ends).  Accurate to
    about 1e-7 of the sphere volume.  Shapes as :func:`ring_areas`; returns (n, m).
    """
    c = np.asarray(distances, dtype=float)
    a = np.asarray(radii, dtype=float)
    edges = np.asarray(edges, dtype=float)
    nodes, weights = np.polynomial.legendre.leggauss(_SHELL_NODES)
    inside = np.empty((c.size, edges.size))
    for k, R in enumerate(edges):
        # theta in [0, pi/2] (the integrand is even in z); breaks where the slice radius
        # a cos(theta) equals |R - c| or R + c.
        breaks = [np.zeros_like(c), np.full_like(c, np.pi / 2)]
        for s in (np.abs(R - c), R + c):
            ratio = np.clip(s / a, 0.0, 1.0)
            breaks.append(np.arccos(ratio))
        t = np.sort(np.stack(breaks), axis=0)  # (4, n)
        total = np.zeros_like(c)
        for lo, hi in itertools.pairwise(t):
            half = 0.5 * (hi - lo)
            theta = 0.5 * (hi + lo)[None, :] + half[None, :] * nodes[:, None]
            slice_radius = a[None, :] * np.cos(theta)
            area = _disc_in_circle(c[None, :], slice_radius, np.array(R))
            dz = a[None, :] * np.cos(theta)  # dz = a cos(theta) dtheta
            total += half * np.sum(weights[:, None] * area * dz, axis=0)
        inside[:, k] = 2.0 * total
    return np.diff(inside, axis=1)


def ring_profiles(
    distances: Array,
    radii: Array,
    velocity: Array,
    edges: Array,
    depth: float | None = None,
) -> tuple[Array, Array]:
    """Area (2-D) or volume (3-D) fraction and the weighted mean velocity per ring.

    Parameters
    ----------
    distances, radii, velocity : ndarray, shape (n,)
        Particle centre distances from the axis, radii, azimuthal velocities.
    edges : ndarray, shape (m+1,)
        Ring edges (radii).
    depth : float or None
        None: discs (area fractions).  Otherwise spheres in a cell of this axial length
        (volume fractions).

    Returns
    -------
    phi, u : ndarray, shape (m,)
        ``u`` is NaN in a ring holding no particle.
    """
    edges = np.asarray(edges, dtype=float)
    ring = np.pi * np.diff(edges**2)
    if depth is None:
        parts = ring_areas(distances, radii, edges)
    else:
        parts = shell_volumes(distances, radii, edges)
        ring = ring * depth
    solid = parts.sum(axis=0)
    phi = solid / ring
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(solid > 0, (parts * np.asarray(velocity)[:, None]).sum(axis=0) / solid, np.nan)
    return phi, u
