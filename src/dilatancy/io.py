"""Atomic writing of profile files (CSV, NetCDF, JSON): a file is either complete or absent."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dilatancy.errors import OutputError, ParameterError

if TYPE_CHECKING:  # xarray is imported by the code that builds datasets
    import xarray as xr

__all__ = [
    "atomic_write",
    "check_output_directory",
    "check_output_file",
    "profile_dimension",
    "read_json",
    "read_profile_csv",
    "read_toml",
    "write_csv",
    "write_json",
    "write_netcdf",
]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def atomic_write(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp)`` on a temporary file beside ``path``, then rename it onto ``path``.

    The file gets the mode a plain ``open`` would give it (``0666`` less the umask), not
    the private ``0600`` of the temporary file.

    Raises
    ------
    OutputError
        If the file (or its directory) cannot be written, naming the path and the reason.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write {path}: it is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {_reason(exc)}") from None
    try:
        writer(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {_reason(exc)}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _existing_ancestor(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe_directory(directory: Path, shown: Path, option: str) -> None:
    """Fail unless a file can be created in ``directory`` (or, if it does not exist yet,
    unless its first existing ancestor accepts a new directory)."""
    ancestor = _existing_ancestor(directory)
    if not ancestor.is_dir():
        raise OutputError(f"{option} {shown}: {ancestor} is not a directory")
    try:
        if ancestor == directory.absolute():
            fd, probe = tempfile.mkstemp(dir=ancestor, prefix=".dilatancy-probe.")
            os.close(fd)
            os.unlink(probe)
        else:
            os.rmdir(tempfile.mkdtemp(dir=ancestor, prefix=".dilatancy-probe."))
    except OSError as exc:
        raise OutputError(f"{option} {shown}: cannot write there: {_reason(exc)}") from None


def check_output_file(
    path: str | os.PathLike[str], formats: Mapping[str, str], option: str = "output"
) -> str:
    """Check, before any work, that ``path`` can be written in one of ``formats``.

    ``formats`` maps suffixes (lower case, with the dot) to format names; the suffix of
    ``path`` is matched case-insensitively.  Returns the format name.

    Raises
    ------
    ParameterError
        For a suffix not in ``formats`` (the message lists them).
    OutputError
        For a directory, or a place where no file can be created.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path} is a directory (give a file name)")
    suffix = path.suffix.lower()
    if suffix not in formats:
        known = ", ".join(formats)
        raise ParameterError(
            f"{option} {path}: unknown format {suffix or '(no suffix)'!r}; use one of {known}"
        )
    _probe_directory(path.parent, path, option)
    return formats[suffix]


def check_output_directory(
    path: str | os.PathLike[str], option: str = "output", files: Sequence[str] = ()
) -> None:
    """Check, before any work, that ``path`` is (or can become) a writable directory, and
    that none of the ``files`` the work will write there is in the way (a directory of that
    name): a command that writes several files fails before the first, not after it."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {path} is a file, not a directory")
    _probe_directory(path, path, option)
    for name in files:
        if (path / name).is_dir():
            raise OutputError(f"{option} {path}: {name} is a directory, not a file")


def write_csv(
    dataset: xr.Dataset | Mapping[str, Any], path: str | os.PathLike[str], columns: list[str]
) -> Path:
    """Write ``columns`` of a 1-D dataset (or a mapping of equal-length arrays) as plain
    CSV: one header row, full precision; integer variables (a status code) as integers."""
    arrays = [np.asarray(dataset[c]) for c in columns]
    text = [
        [str(int(v)) for v in a] if a.dtype.kind in "biu" else [repr(float(v)) for v in a]
        for a in arrays
    ]

    def writer(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(",".join(columns) + "\n")
            for row in zip(*text, strict=True):
                fh.write(",".join(row) + "\n")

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


def write_netcdf(
    dataset: xr.Dataset,
    path: str | os.PathLike[str],
    title: str | None = None,
    call: str = "dilatancy.io.write_netcdf",
) -> Path:
    """Write a dataset to NetCDF atomically, self-describing by the CF-1.10 conventions
    (:func:`dilatancy.conventions.cf_dataset`: ``title``, the package version, the command
    line or ``call`` with the time, the paper; ``units`` and ``long_name`` on every
    variable), with attributes made storable."""
    from dilatancy.conventions import cf_dataset

    ds = cf_dataset(dataset, title or str(dataset.attrs.get("title", "dilatancy output")), call)
    ds.attrs = _netcdf_attrs(ds.attrs)
    for name in ds.variables:
        ds[name].attrs = _netcdf_attrs(ds[name].attrs)
    # A coordinate has no missing values: no _FillValue (CF 2.5.1), which xarray would add.
    encoding = {name: {"_FillValue": None} for name in ds.coords}
    return atomic_write(path, lambda tmp: ds.to_netcdf(tmp, encoding=encoding))


def write_json(data: dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write JSON atomically (indented, keys in insertion order)."""

    def writer(tmp: Path) -> None:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")

    return atomic_write(path, writer)


def read_profile_csv(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a plain CSV profile (one header row) into a dict of float arrays.

    Header names are stripped of surrounding spaces (``y, u`` reads as ``y`` and ``u``).

    Raises
    ------
    ValueError
        If the file is empty, has no data rows, repeats a column, or a row is not numeric
        or has another number of values than the header.
    """
    # utf-8-sig: an Excel export starts with a byte-order mark, which is not part of "y".
    with open(path, encoding="utf-8-sig") as fh:
        lines = [line for line in fh.read().splitlines() if line.strip()]
    if not lines:
        raise ValueError("the file is empty")
    header = [name.strip() for name in lines[0].split(",")]
    if len(set(header)) != len(header):
        raise ValueError(f"a column name repeats in the header {lines[0]!r}")
    if len(lines) < 2:
        raise ValueError("the file has a header but no data rows")
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise ValueError(f"line {number} has {len(cells)} values, the header {len(header)}")
        try:
            rows.append([float(cell) for cell in cells])
        except ValueError:
            raise ValueError(f"line {number} is not numeric: {line!r}") from None
    data = np.array(rows, dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def profile_dimension(path: str | os.PathLike[str]) -> int | None:
    """The dimension (2: discs, 3: spheres) of the DEM run a profile comes from, from the
    ``summary.json`` beside it that ``dilatancy dem collect`` writes; None without one."""
    summary = Path(path).parent / "summary.json"
    try:
        value = json.loads(summary.read_text(encoding="utf-8")).get("dimension")
    except (OSError, ValueError, AttributeError):
        return None
    return value if value in (2, 3) else None


def read_toml(path: str | os.PathLike[str], option: str) -> dict[str, Any]:
    """Parse a TOML file named by ``option`` (e.g. ``case``).

    Raises
    ------
    ParameterError
        If the file cannot be read or is not valid TOML (naming ``option`` and the path).
    """
    import tomllib

    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise ParameterError(f"{option}: cannot read {path}: {_reason(exc)}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{option}: {path} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{option}: {path} is not a text (UTF-8) file") from None


def read_json(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse a JSON object the package wrote (a run's ``config.json``, ``manifest.json``).

    Raises
    ------
    ParameterError
        If the file cannot be read or is damaged (not JSON, not UTF-8): one line naming
        the file and what is wrong, never a traceback.
    """
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(f"cannot read {path}: {_reason(exc)}") from None
    except json.JSONDecodeError as exc:
        raise ParameterError(
            f"{path} is damaged: not valid JSON ({exc.msg} at line {exc.lineno}, column "
            f"{exc.colno})"
        ) from None
    except UnicodeDecodeError:
        raise ParameterError(f"{path} is damaged: not a text (UTF-8) file") from None
    if not isinstance(data, dict):
        raise ParameterError(
            f"{path} is damaged: a JSON object expected, got a {type(data).__name__}"
        )
    return data
