"""Parameter sweeps of a flow: a grid of cases solved on all cores, summarised.

Each swept option becomes a dimension of the result; every case contributes the scalar
``summary()`` of its solution (:class:`~dilatancy.solution.PlaneShearSolution`,
:class:`~dilatancy.solution.AnnularShearSolution`) and a ``status`` (0 solved, 1 the
solver did not converge, 2 the parameters are inadmissible, e.g. a mid-plane velocity
outside the family, or a combination of swept values that is not valid; a value that
no combination makes valid is refused before the sweep, :func:`check_swept_values`).
A failed case never stops the sweep and never passes for a number: its summary is NaN
and its status says why.  Cases along the last axis are solved in sequence, each
warm-started from its neighbour.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, TextIO

import numpy as np
import xarray as xr

from dilatancy.errors import ConvergenceError, DilatancyError, ParameterError, named
from dilatancy.flows.rate_dependent import RateDependentSolution
from dilatancy.io import check_output_file, write_csv, write_netcdf
from dilatancy.models import RATE_MODEL_OPTIONS, model_spec, solve_rate_model
from dilatancy.options import case_from_options, flow_options
from dilatancy.progress import ProgressBar
from dilatancy.simulation import solve_steady
from dilatancy.solution import PlaneShearSolution, ShearSolution

__all__ = [
    "SUMMARY",
    "SweepProgress",
    "check_swept_values",
    "parse_values",
    "run_sweep",
    "summary_names",
    "write_sweep",
]

#: Summary quantities of plane shear, in output order (see PlaneShearSolution.summary).
SUMMARY = PlaneShearSolution.SUMMARY


def summary_names(flow: str, model: str = "dsouza-nott") -> tuple[str, ...]:
    """The summary quantities of ``flow`` solved with ``model``, in output order."""
    if model_spec(model).rate_dependent:
        return RateDependentSolution.SUMMARY
    return flow_options(flow).solution.SUMMARY


STATUS = {0: "solved", 1: "did not converge", 2: "inadmissible parameters"}


#: Most cases one sweep solves (about 10 minutes on 2 cores; each case keeps 7 numbers).
MAX_CASES = 1_000_000


def parse_values(option: str, text: str) -> np.ndarray:
    """Values of a swept option: ``start:stop:count`` (inclusive, evenly spaced), a
    comma-separated list, or one number."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            first, last = float(start), float(stop)
            n = int(count)
        else:
            return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ParameterError(
            f"{named(option)} must be a number, a list a,b,c or a range start:stop:count, "
            f"got {text!r}"
        ) from None
    if n < 1:
        raise ParameterError(
            f"{named(option)}: the count of start:stop:count must be >= 1, got {count!r} "
            f"in {text!r}"
        )
    if n > MAX_CASES:
        raise ParameterError(
            f"{named(option)}: count {n} is above the {MAX_CASES} cases a sweep takes"
        )
    return np.linspace(first, last, n)


#: Rows of a sweep submitted to the pool ahead of the workers, per worker.
ROWS_IN_FLIGHT_PER_WORKER = 4

#: Combinations of the other swept values tried for a value that fails with their first.
MAX_VALUE_CHECKS = 10_000


def check_swept_values(
    fixed: Mapping[str, Any],
    axes: Mapping[str, np.ndarray],
    check: Callable[[dict[str, Any]], None],
) -> None:
    """Refuse a swept value that no combination of the other swept values makes valid.

    ``check(options)`` raises :class:`ParameterError` for options that do not make a case.
    Each value of each axis is checked with the other axes at their first values, and, if
    that fails, with their other combinations in turn (up to :data:`MAX_VALUE_CHECKS`):
    a value that fails with every one (a friction ratio of 1.5, say) is an input error,
    raised as the first failure; one that fails only with some (an inner radius above
    some of the swept outer radii) is left to the sweep, whose cases it cannot make get
    status 2.  Without axes, ``fixed`` itself is checked.
    """
    if not axes:
        check(dict(fixed))
        return
    for name, values in axes.items():
        others = {k: v for k, v in axes.items() if k != name}
        for value in values:
            error = _error_of_every_combination(fixed, others, {name: float(value)}, check)
            if error is not None:
                raise error


def _error_of_every_combination(
    fixed: Mapping[str, Any],
    others: Mapping[str, np.ndarray],
    value: Mapping[str, float],
    check: Callable[[dict[str, Any]], None],
) -> ParameterError | None:
    """The first failure of ``value`` if it fails with every combination of ``others``
    tried (up to :data:`MAX_VALUE_CHECKS`, first values first); None if one passes or
    the limit is reached."""
    first_error = None
    combinations = itertools.product(*others.values())
    for combination in itertools.islice(combinations, MAX_VALUE_CHECKS):
        swept = {k: float(x) for k, x in zip(others, combination, strict=True)}
        try:
            check({**fixed, **swept, **value})
        except ParameterError as exc:
            first_error = first_error or exc
            continue
        return None
    exhausted = math.prod(len(v) for v in others.values()) <= MAX_VALUE_CHECKS
    return first_error if exhausted else None


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel the pending rows and terminate the worker processes of ``pool``."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public handle on them
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)


def _solve_row(
    base: Mapping[str, Any], rows: Sequence[Mapping[str, float]], flow: str = "plane-shear"
) -> list:
    """Solve one row of cases in order, warm-starting each from the previous one (the
    Dsouza-Nott models; a rate-dependent ``model`` in ``base`` is solved cold)."""
    out = []
    model = model_spec(base.get("model", "dsouza-nott"))
    names = summary_names(flow, model.name)
    previous: ShearSolution | None = None
    dn_base = {k: v for k, v in base.items() if k != "model"}
    if model.name == "constant-phi":
        dn_base["constant_phi"] = True
    for changes in rows:
        try:
            if model.rate_dependent:
                rate = solve_rate_model({**base, **changes}, flow)
                summary = rate.summary()
                out.append((0, [summary[k] for k in names]))
                continue
            case = case_from_options({**dn_base, **changes}, flow)
            warm = (
                previous if previous is not None and previous.case.domain == case.domain else None
            )
            solution = solve_steady(case, warm_start=warm)
            summary = solution.summary()
            out.append((0, [summary[k] for k in names]))
            previous = solution
        except ConvergenceError:
            out.append((1, [np.nan] * len(names)))
        except (ParameterError, DilatancyError):
            out.append((2, [np.nan] * len(names)))
    return out


class SweepProgress(ProgressBar):
    """The sweep's progress, ``progress(done, total, elapsed)``: cases done and the ETA."""

    def __init__(self, stream: TextIO | None = None) -> None:
        super().__init__("sweep", stream)

    def __call__(self, done: int, total: int, elapsed: float) -> None:
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = f"{(total - done) / rate:5.1f}" if rate > 0 else "   --"  # no rate yet
        self.update(done / total, f"{done}/{total} cases, ETA {eta} s")


def run_sweep(
    base: Mapping[str, Any],
    axes: Mapping[str, np.ndarray],
    workers: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    flow: str = "plane-shear",
) -> xr.Dataset:
    """Solve ``flow`` on the grid ``axes`` (option name -> values) around ``base``.

    Parameters
    ----------
    base : mapping
        Fixed options of the flow by name (``"friction_ratio"`` ...).
    axes : mapping of str to ndarray
        Swept options and their values; the grid is their outer product, in this order.
    workers : int, optional
        Processes (default: the number of cores).
    progress : callable, optional
        ``progress(done, total, elapsed_seconds)`` after each finished row.
    flow : str
        ``"plane-shear"`` or ``"annular-shear"``.

    Returns
    -------
    xarray.Dataset
        One variable per summary quantity (:func:`summary_names`) plus ``status``, with
        the swept options as dimensions and ``base`` in the attributes.
    """
    if not axes:
        raise ParameterError("a sweep needs at least one swept option")
    model = model_spec(base.get("model", "dsouza-nott"))
    options = dict(flow_options(flow).options)
    if model.rate_dependent:
        options = {**options, **RATE_MODEL_OPTIONS}
    names_out = summary_names(flow, model.name)
    for name in axes:
        if name not in options or options[name][0] is not float:
            raise ParameterError(f"cannot sweep {name!r}: not a numeric {flow} option")
        if name in base:
            raise ParameterError(f"{named(name)} is both fixed and swept")
    names = list(axes)
    values = [np.asarray(axes[n], dtype=float) for n in names]
    shape = tuple(v.size for v in values)
    total = math.prod(shape)
    if total > MAX_CASES:
        raise ParameterError(f"a sweep of {total} cases is above the {MAX_CASES} it takes")
    # Rows: all combinations of the leading axes; along each row the last axis varies.
    lead = list(np.ndindex(*shape[:-1])) if len(shape) > 1 else [()]
    rows = [
        [
            {**{names[d]: float(values[d][i]) for d, i in enumerate(index)}, names[-1]: float(v)}
            for v in values[-1]
        ]
        for index in lead
    ]
    status = np.zeros(shape, dtype=np.int8)
    data = np.full((len(names_out), *shape), np.nan)
    workers = workers or os.cpu_count() or 1
    start = time.perf_counter()
    done = 0

    def store(index: tuple[int, ...], results: list) -> None:
        nonlocal done
        for j, (code, row) in enumerate(results):
            status[(*index, j)] = code
            data[(slice(None), *index, j)] = row
        done += len(results)
        if progress is not None:
            progress(done, total, time.perf_counter() - start)

    if workers == 1 or len(rows) == 1:
        for index, row in zip(lead, rows, strict=True):
            store(index, _solve_row(dict(base), row, flow))
    else:
        context = multiprocessing.get_context("fork" if sys.platform == "linux" else "spawn")
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
        try:
            # A bounded window of rows in flight (not every row at once): an interrupt then
            # has little to cancel and collect, and ends the command at once.
            queued = iter(zip(lead, rows, strict=True))
            pending: dict[Any, tuple[int, ...]] = {}

            def submit_next() -> None:
                item = next(queued, None)
                if item is not None:
                    pending[pool.submit(_solve_row, dict(base), item[1], flow)] = item[0]

            for _ in range(ROWS_IN_FLIGHT_PER_WORKER * workers):
                submit_next()
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    store(pending.pop(future), future.result())
                    submit_next()
        except BaseException:
            # Interrupted (Ctrl-C, SIGTERM) or failed: drop the rows not started and end the
            # workers now, rather than letting them finish the grid.
            _stop(pool)
            raise
        pool.shutdown()

    dims = [n for n in names]
    ds = xr.Dataset(
        {name: (dims, data[k]) for k, name in enumerate(names_out)},
        coords={d: v for d, v in zip(dims, values, strict=True)},
    )
    ds["status"] = (
        dims,
        status,
        {
            "flag_values": list(STATUS),
            "flag_meanings": " ".join(s.replace(" ", "_") for s in STATUS.values()),
        },
    )
    ds.attrs.update({k: v for k, v in base.items()})
    ds.attrs["flow"] = flow
    ds.attrs["swept"] = " ".join(dims)
    ds.attrs["cases"] = total
    ds.attrs["failed"] = int(np.count_nonzero(status))
    return ds


#: Sweep file formats by suffix (matched in any case).
SWEEP_FORMATS = {".nc": "netcdf", ".csv": "csv"}


def write_sweep(ds: xr.Dataset, path: str | os.PathLike[str]) -> None:
    """Write a sweep: NetCDF for ``.nc``, CSV with one row per case (long format) for
    ``.csv`` (any case); another suffix is refused."""
    if check_output_file(path, SWEEP_FORMATS) == "netcdf":
        flow = ds.attrs.get("flow", "plane-shear")
        texts = {**flow_options(flow).options, **RATE_MODEL_OPTIONS}
        described = ds.copy()
        for dim in ds.attrs["swept"].split():
            text = next((t for k, (_, t) in texts.items() if k == dim), dim)
            described[dim].attrs.setdefault("long_name", f"swept: {text}")
        write_netcdf(described, path, f"sweep of {flow}: summary per case", "write_sweep")
        return
    table = ds.to_dataframe().reset_index()
    summary = summary_names(
        ds.attrs.get("flow", "plane-shear"), ds.attrs.get("model", "dsouza-nott")
    )
    columns = [*ds.attrs["swept"].split(), *summary, "status"]
    write_csv(
        xr.Dataset(
            {c: ("row", table[c].to_numpy(dtype=int if c == "status" else float)) for c in columns}
        ),
        path,
        columns,
    )
