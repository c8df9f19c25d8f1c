"""DEM plane shear with LAMMPS: the particle simulations the continuum model is tested against.

``config`` (inputs, defaults, presets), ``deck`` (LAMMPS input and data files),
``lammps`` (locating and running the PyPI build), ``binning`` (slab-volume profiles),
``steady`` (steady-state detection), ``collect`` (raw output -> profile files) and
``pipeline`` (segmented, resumable runs).
"""

from dilatancy.dem.config import PRESETS, DemPlaneShear, preset

__all__ = ["PRESETS", "DemPlaneShear", "preset"]
