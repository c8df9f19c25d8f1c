"""Atomic writing of profile files (CSV, NetCDF, JSON): a file is either complete or absent."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # xarray is imported by the code that builds datasets
    import xarray as xr

__all__ = ["atomic_write", "read_profile_csv", "write_csv", "write_json", "write_netcdf"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp)`` on a temporary file beside ``path``, then rename it onto ``path``.

    The file gets the mode a plain ``open`` would give it (``0666`` less the umask), not
    the private ``0600`` of the temporary file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        writer(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_csv(dataset: xr.Dataset, path: str | os.PathLike[str], columns: list[str]) -> Path:
    """Write ``columns`` of a 1-D dataset as plain CSV: one header row, full precision."""
    data = np.column_stack([np.asarray(dataset[c], dtype=float) for c in columns])

    def writer(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(",".join(columns) + "\n")
            for row in data:
                fh.write(",".join(repr(float(v)) for v in row) + "\n")

    return atomic_write(path, writer)


def _netcdf_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    """Attributes NetCDF can store: booleans as 0/1, None as the string 'none'."""
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        if isinstance(value, bool):
            out[key] = int(value)
        elif value is None:
            out[key] = "none"
        elif isinstance(value, (dict, list, tuple)) and not isinstance(value, str):
            out[key] = json.dumps(value)
        else:
            out[key] = value
    return out


def write_netcdf(dataset: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write a dataset to NetCDF atomically, with attributes made storable."""
    ds = dataset.copy()
    ds.attrs = _netcdf_attrs(ds.attrs)
    for name in ds.variables:
        ds[name].attrs = _netcdf_attrs(ds[name].attrs)
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp))


def write_json(data: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write JSON atomically (indented, keys in insertion order)."""

    def writer(tmp: Path) -> None:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")

    return atomic_write(path, writer)


def read_profile_csv(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a plain CSV profile (one header row) into a dict of float arrays."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
