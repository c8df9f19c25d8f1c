"""``closure.toml``: a calibrated closure, with its errors and the data it came from.

Written by ``dilatancy dem calibrate``; read by every solver command through
``closure`` (a path) and by :func:`read_closure_file`.  Layout::

    [closure]              # the closure the solvers use
    form = "nott-jackson-1992"   # or "power-law", "threshold"
    alpha = 4e-07
    phi_min = 0.5
    phi_max = 0.63
    [closure.stderr]       # standard errors of the fitted parameters
    ...
    [fits.nott-jackson-1992]   # every form tried: values, stderr, chi2, dof, probability
    [fits.power-law]
    [fits.threshold]
    [friction]             # mu = mu_s + b_mu I
    [calibration]          # contact law, stiffness, cell, LAMMPS version
    [[quasi_static]]       # phi(p, I -> 0) per pressure, seeds combined
    [packings]             # with several seeds: their scatter and phi(p, I -> 0) per seed
    [[data]]               # every case: p, I, phi, mu, coordination, errors, steady, seed

Only ``[closure]`` is read back; the rest documents the calibration.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

from dilatancy.errors import ParameterError
from dilatancy.io import atomic_write, read_toml
from dilatancy.rheology.closures import CLOSURE_FORMS, CriticalStateClosure

__all__ = ["closure_from_table", "read_closure_file", "toml_text", "write_closure_file"]


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def toml_text(data: Mapping[str, Any], comment: str = "") -> str:
    """TOML for nested mappings of numbers, strings, booleans, lists and lists of tables."""
    lines = [f"# {line}" for line in comment.splitlines()]

    def table(prefix: str, body: Mapping[str, Any], array: bool = False) -> None:
        scalars = {
            k: v
            for k, v in body.items()
            if not isinstance(v, (dict, list))
            or (isinstance(v, list) and not (v and isinstance(v[0], dict)))
        }
        if prefix:
            lines.append("")
            lines.append(f"[[{prefix}]]" if array else f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{_key(k)} = {_value(v)}")
        for k, v in body.items():
            name = f"{prefix}.{_key(k)}" if prefix else _key(k)
            if isinstance(v, dict):
                table(name, v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    table(name, item, array=True)

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"


def write_closure_file(data: Mapping[str, Any], path: str | os.PathLike[str], comment: str) -> Path:
    """Write ``data`` (with a ``closure`` table) as TOML atomically; check it reads back."""
    text = toml_text(data, comment)
    closure_from_table(tomllib.loads(text), str(path))
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def closure_from_table(data: Mapping[str, Any], source: str) -> CriticalStateClosure:
    """The closure of a parsed ``closure.toml``."""
    table = data.get("closure")
    if not isinstance(table, Mapping):
        raise ParameterError(f"closure: {source} has no [closure] table")
    if "form" not in table:
        raise ParameterError(f"closure: the [closure] table of {source} lacks form")
    form = table["form"]
    if form not in CLOSURE_FORMS:
        raise ParameterError(
            f"closure: form in {source} must be one of {', '.join(CLOSURE_FORMS)}, got {form!r}"
        )
    kind = CLOSURE_FORMS[form]
    names = [f.name for f in fields(kind)]
    values = {}
    for name, value in table.items():
        if name in ("form", "stderr"):
            continue
        if name not in names:
            raise ParameterError(f"closure: {form} has no parameter {name!r} ({source})")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"closure: {name!r} must be a number in {source}")
        values[name] = float(value)
    # A calibrated closure states every parameter; defaults are not filled in silently.
    missing = [n for n in kind.FITTED if n not in values]
    if missing:
        raise ParameterError(
            f"closure: {source} lacks {', '.join(map(repr, missing))} of the {form} closure"
        )
    return kind(**values)


def read_closure_file(path: str | os.PathLike[str]) -> CriticalStateClosure:
    """The closure of a ``closure.toml`` (``[closure]`` table).

    Raises
    ------
    ParameterError
        If the file cannot be read, is not TOML, or its closure is incomplete or invalid.
    """
    data = read_toml(path, "closure")
    try:
        return closure_from_table(data, str(path))
    except ParameterError as exc:
        message = str(exc)
        if not message.startswith("closure"):
            message = f"closure: {path}: {message}"
        raise ParameterError(message) from None
