"""Figures of profiles, fits, comparisons, start-ups, sweeps, calibrations and the
Couette cell, in the layout of Dsouza & Nott (2020), figures 2 and 3.

The only module that imports matplotlib (lazily, and only its object-oriented
:class:`~matplotlib.figure.Figure`, never pyplot or an interactive backend), so importing
:mod:`dilatancy` never does.

Every profile is drawn the way the paper draws it: (a) ``phi`` and (b) the velocity on
the horizontal axes, the coordinate (``y`` from the moving wall, or ``r`` from the axis of
an annulus whose inner wall moves) on the vertical axis with the moving wall on top.
Curves that coincide are drawn with markers and named in a note; every axis carries its
unit; no axis uses offset notation.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dilatancy.errors import ParameterError
from dilatancy.io import atomic_write

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "COORDINATE_LABELS",
    "FIGURE_FORMATS",
    "VELOCITY_LABELS",
    "figure_format",
    "figure_suffix",
    "fit_subtitle",
    "fraction_label",
    "plot_calibration",
    "plot_comparison",
    "plot_couette_cell",
    "plot_dem_profiles",
    "plot_fit",
    "plot_profile_data",
    "plot_profiles",
    "plot_start_up",
    "plot_sweep",
    "save_figure",
    "start_up_subtitle",
    "value_with_error",
]

#: Figure formats by suffix (matched in any case): the format follows the file name.
FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}

#: Line styles per curve key, following the paper (solid model curves, red dash-dot for
#: the variants, black dotted for the fully rough wall).
STYLES: dict[str, dict[str, Any]] = {
    "dw_dp": {"color": "tab:blue", "ls": "-"},
    "dw_half_dp": {"color": "tab:green", "ls": "-"},
    "dw_half_dp_constant_phi": {"color": "tab:red", "ls": "-."},
    "fully_rough": {"color": "black", "ls": ":"},
    "base_at_W": {"color": "tab:blue", "ls": "-"},
    "base_at_ell": {"color": "tab:red", "ls": "-."},
    "annulus": {"color": "tab:blue", "ls": "-"},
    "annulus_constant_phi": {"color": "tab:red", "ls": "-."},
    "plane": {"color": "tab:gray", "ls": ":"},
}

#: Axis label of each flow's coordinate (lengths in particle diameters).
COORDINATE_LABELS = {"y": r"$y/d_p$ (from the moving wall)", "r": r"$r/d_p$ (from the axis)"}

#: Axis label of the velocity in each flow's coordinate.
VELOCITY_LABELS = {"y": r"velocity $u_x/u_w$", "r": r"velocity $u_\theta/u_w$"}

#: Axis label of a stress in the unit of the model without a DEM stress unit.
PRESSURE_LABEL = r"pressure $p_c/(\rho_p g d_p)$"

#: Markers for curves that coincide with one drawn before them.
_MARKERS = ("o", "s", "^", "v", "D", "P")

#: Two curves coincide when they differ by less than this fraction of the axis span.
_COINCIDENT = 2e-3


def fraction_label(dimension: int | None = 3) -> str:
    """The axis label of ``phi``: the area fraction of discs (``dimension`` 2) or the
    solid (volume) fraction of spheres (3, and the continuum model)."""
    return r"area fraction $\phi$" if dimension == 2 else r"solid fraction $\phi$"


def figure_format(path: str | os.PathLike[str], option: str = "figure") -> str:
    """The format of a figure file from its suffix (``.png``, ``.pdf``, ``.svg``, any case).

    Raises
    ------
    ParameterError
        For another suffix, naming ``option`` and the suffixes allowed.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise ParameterError(
            f"{option} {path}: unknown format {suffix or '(no suffix)'!r}; "
            f"use one of {', '.join(FIGURE_FORMATS)}"
        )
    return FIGURE_FORMATS[suffix]


def figure_suffix(name: str, option: str = "figure_format") -> str:
    """The suffix of the figure format ``name`` (``png``, ``pdf`` or ``svg``, any case),
    for a command that names its figures itself.

    Parameters
    ----------
    name : str
        A format of :data:`FIGURE_FORMATS`.
    option : str
        The argument or option the format came from, named in the error.

    Returns
    -------
    str
        ``".png"``, ``".pdf"`` or ``".svg"``.

    Raises
    ------
    ParameterError
        For another name, naming ``option`` and the formats allowed.
    """
    suffixes = {kind: suffix for suffix, kind in FIGURE_FORMATS.items()}
    if name.lower() not in suffixes:
        raise ParameterError(f"{option} {name!r}: unknown format; use one of {', '.join(suffixes)}")
    return suffixes[name.lower()]


def save_figure(fig: Any, path: str | os.PathLike[str], option: str = "figure") -> Path:
    """Save a figure atomically in the format its suffix names (:data:`FIGURE_FORMATS`).

    Raises
    ------
    ParameterError
        For an unknown suffix (nothing is written).
    """
    kind = figure_format(path, option)
    metadata = {"Creator": "dilatancy"} if kind in ("pdf", "svg") else None
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=kind, dpi=150, metadata=metadata))


def value_with_error(value: float, error: float | None, digits: int = 2) -> str:
    """``value +- error`` with the error to ``digits`` significant figures and the value
    to the same decimal place (``1.2346, 0.0234 -> "1.235 ± 0.023"``); without a finite
    error, the value to three significant figures."""
    if not math.isfinite(value):
        return f"{value}"
    if error is None or not math.isfinite(error) or error <= 0:
        return f"{value:.3g}"
    place = digits - 1 - math.floor(math.log10(error))  # decimals of the last digit kept
    if place <= 0:  # an error of 10 or more: integers
        scale = 10.0 ** (-place)
        return f"{round(value / scale) * scale:.0f} ± {round(error / scale) * scale:.0f}"
    return f"{value:.{place}f} ± {error:.{place}f}"


#: Symbols of fitted parameters in figure titles, by Python name (others are shown as
#: their option).
SYMBOLS = {
    "slip": "$K$",
    "friction_ratio": r"$\mu_w/\mu$",
    "wall_phi": r"$\phi_0$",
    "base_phi": r"$\phi_1$",
    "mean_phi": r"$\bar\phi$",
    "ell": r"$\ell/d_p$",
    "mid_velocity": r"$u_{mid}/u_w$",
}


def fit_subtitle(result: Any) -> str:
    """The fitted parameters of a :class:`~dilatancy.fitting.FitResult` in one line, each
    to the significant figures of its error (:func:`value_with_error`), then
    ``chi2/dof``."""
    parts = []
    for name, value in result.values.items():
        symbol = SYMBOLS.get(name.replace("-", "_"), name)
        if name in result.at_bound:
            parts.append(f"{symbol} = {value:.3g} (at its bound)")
        else:
            parts.append(f"{symbol} = {value_with_error(value, result.stderr.get(name))}")
    return ", ".join(parts) + rf"; $\chi^2$/dof = {result.chi2:.3g}/{result.dof}"


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _plain_ticks(fig: Any) -> None:
    """No offset notation (``1e-7+2.3e1``) on any linear axis of ``fig``."""
    from matplotlib.ticker import ScalarFormatter

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            formatter = axis.get_major_formatter()
            if isinstance(formatter, ScalarFormatter):
                formatter.set_useOffset(False)
                formatter.set_scientific(False)


def _readable_limits(values: Any, relative: float = 1e-3) -> tuple[float, float] | None:
    """Limits at least ``relative`` of the values' magnitude wide, or None if the values
    span that already: a quantity constant to 1e-12 is drawn flat with plain tick labels,
    not as its rounding noise."""
    import numpy as np

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    low, high = float(v.min()), float(v.max())
    middle, half = 0.5 * (low + high), 0.5 * (high - low)
    least = relative * max(abs(middle), 1e-12)
    return (middle - least, middle + least) if half < least else None


def _readable_range(ax: Any, values: Any, axis: str = "y") -> None:
    """An axis of at least :func:`_readable_limits` for ``values``."""
    limits = _readable_limits(values)
    if limits is not None:
        (ax.set_ylim if axis == "y" else ax.set_xlim)(*limits)


def _wall_on_top(ax: Any, coordinate: str) -> None:
    """The coordinate's label and the axis inverted, so the moving wall (``y = 0``, or
    the inner wall ``r = R_i`` of an annulus) is on top as in the paper."""
    ax.set_ylabel(COORDINATE_LABELS.get(coordinate, f"${coordinate}/d_p$"))
    ax.yaxis.set_inverted(True)


def _coincides(a: tuple[Any, Any], b: tuple[Any, Any], span: float) -> bool:
    """Whether curves ``(values, coordinate)`` ``a`` and ``b`` cover one interval and
    differ nowhere by more than :data:`_COINCIDENT` of ``span``."""
    import numpy as np

    va, ya = (np.asarray(v, float) for v in a)
    vb, yb = (np.asarray(v, float) for v in b)
    if va.size < 2 or vb.size < 2 or not span > 0:
        return False
    tol = _COINCIDENT * span
    ends_a, ends_b = (ya.min(), ya.max()), (yb.min(), yb.max())
    scale = max(abs(ends_a[1] - ends_a[0]), 1e-12)
    if abs(ends_a[0] - ends_b[0]) > 1e-6 * scale or abs(ends_a[1] - ends_b[1]) > 1e-6 * scale:
        return False
    order_a, order_b = np.argsort(ya), np.argsort(yb)
    on_a = np.interp(ya[order_a], yb[order_b], vb[order_b])
    finite = np.isfinite(on_a) & np.isfinite(va[order_a])
    return bool(finite.any() and np.all(np.abs(on_a[finite] - va[order_a][finite]) <= tol))


def _draw_curves(ax: Any, curves: Sequence[tuple[str, Any, Any, dict[str, Any]]]) -> list[Any]:
    """Draw ``(label, values, coordinate, style)`` curves; one that coincides with a
    curve drawn before it gets hollow markers (at points offset from those of any other)
    and a note in the panel naming both.  Returns the line handles."""
    import numpy as np

    finite = [np.asarray(v, float) for _, v, _, _ in curves]
    finite = [v[np.isfinite(v)] for v in finite]
    values = np.concatenate(finite) if finite else np.array([])
    span = float(np.ptp(values)) if values.size else 0.0
    span = span if span > 0 else max(float(np.abs(values).max(initial=0.0)), 1.0)
    handles, drawn = [], []
    groups: dict[str, list[str]] = {}  # the first of coinciding curves -> the others
    for label, v, y, style in curves:
        same = [other for other, curve in drawn if _coincides((v, y), curve, span)]
        style = dict(style)
        if same:
            n = len(np.asarray(v))
            step = max(n // 10, 1)
            k = sum(len(g) for g in groups.values())
            style.update(
                marker=_MARKERS[k % len(_MARKERS)],
                mfc="none",
                ms=5,
                markevery=(((k + 1) * step) // 3 % step, step),
            )
            groups.setdefault(same[0], []).append(label)
        (line,) = ax.plot(v, y, label=label, **style)
        handles.append(line)
        drawn.append((label, (v, y)))
    if groups:  # above the panel, beside its letter, clear of the curves
        notes = "; ".join(f"{', '.join(g)} = {first}" for first, g in groups.items())
        width = int(ax.get_position().width * ax.figure.get_figwidth() * 12)
        text = "\n".join(_wrap(f"coincide (markers): {notes}", max(width, 20)))
        ax.set_title(text, loc="right", fontsize="x-small")
    return handles


def _figure_legend(fig: Any, handles: Sequence[Any], labels: Sequence[str]) -> None:
    """One legend for every panel, below them."""
    longest = max((len(t) for t in labels), default=0)
    # A row of long labels would run off the figure: one per line beyond ~60 characters.
    ncol = min(len(labels), 1 if longest > 60 else 3 if longest > 28 else 4)
    fig.legend(handles, labels, loc="outside lower center", ncol=max(ncol, 1), fontsize="small")


def _wrap(text: str, width: int) -> list[str]:
    """Lines of at most about ``width`` visible characters, of similar lengths, never
    broken inside ``$...$`` (mathtext)."""
    import re

    words = re.findall(r"(?:\$[^$]*\$|\S)+", text)

    def visible(word: str) -> int:  # a command such as \phi shows as one character
        return len(re.sub(r"\\[a-zA-Z]+", "x", re.sub(r"[${}_^]", "", word)))

    # As many lines as the width needs, balanced (no last line of one word).
    total = sum(visible(w) + 1 for w in words)
    width = math.ceil(total / max(math.ceil(total / max(width, 1)), 1)) + 1
    lines: list[str] = []
    for word in words:
        if lines and visible(lines[-1]) + 1 + visible(word) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines


def _title(fig: Any, title: str, subtitle: str | None = None) -> None:
    """A title and, under it, the parameters (both wrapped to the figure's width)."""
    width = int(fig.get_figwidth() * 12)
    lines = _wrap(title, width) if title else []
    lines += _wrap(subtitle, width) if subtitle else []
    fig.suptitle("\n".join(lines), fontsize="medium")


def plot_profiles(
    profiles: Mapping[str, xr.Dataset],
    labels: Mapping[str, str],
    title: str,
    data: Mapping[str, xr.Dataset] | None = None,
    coordinate: str = "y",
    subtitle: str | None = None,
) -> Any:
    """Two panels, (a) ``phi`` and (b) ``u/u_w``, against the flow's coordinate: ``y``
    from the moving wall (plane shear) or ``r`` from the axis (annular shear), the moving
    wall on top; one legend below both.

    Parameters
    ----------
    profiles : mapping of str to xarray.Dataset
        Model profiles (variables ``u``, ``phi`` on the coordinate), one per curve.
    labels : mapping of str to str
        Legend label per key of ``profiles``.
    title : str
        Figure title.
    data : mapping of str to xarray.Dataset, optional
        Measured profiles (e.g. DEM) drawn as dashed lines with markers.
    coordinate : str
        ``"y"`` or ``"r"``.
    subtitle : str, optional
        The parameters, in a smaller line under the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(9, 5.2)
    ax_phi, ax_u = fig.subplots(1, 2, sharey=True)
    for ax, name in ((ax_phi, "phi"), (ax_u, "u")):
        curves = [
            (labels.get(key, key), ds[name], ds[coordinate], STYLES.get(key, {}))
            for key, ds in profiles.items()
        ]
        curves += [
            (key, ds[name], ds[coordinate], {"ls": "--", "marker": "o", "ms": 3})
            for key, ds in (data or {}).items()
        ]
        handles = _draw_curves(ax, curves)
        ax.grid(alpha=0.3)
    ax_phi.set_xlabel(fraction_label())
    ax_u.set_xlabel(VELOCITY_LABELS.get(coordinate, r"velocity $u/u_w$"))
    _wall_on_top(ax_phi, coordinate)
    ax_phi.set_title("(a)", loc="left")
    ax_u.set_title("(b)", loc="left")
    _figure_legend(fig, handles, [h.get_label() for h in handles])
    _title(fig, title, subtitle)
    _plain_ticks(fig)
    return fig


def _data_points(ax: Any, data: Mapping[str, Any], name: str, coordinate: str, **style: Any):
    """Measured points of ``name`` against the coordinate, with error bars when given."""
    return ax.errorbar(
        data[name],
        data[coordinate],
        xerr=data.get(f"{name}_err"),
        fmt="o",
        ms=3,
        capsize=0,
        **style,
    )


def plot_fit(
    data: Mapping[str, Any],
    model: Mapping[str, Any],
    title: str,
    coordinate: str = "y",
    subtitle: str | None = None,
    dimension: int | None = 3,
) -> Any:
    """Data (with error bars when given) against the fitted model: (a) ``phi`` (when the
    data have it) and (b) ``u`` against the flow's coordinate, the moving wall on top.

    ``data`` and ``model`` map the coordinate, ``"u"`` (and ``"phi"``) to arrays, e.g. a
    profile read by :func:`dilatancy.fitting.read_profile` and the solution's ``fields``;
    ``subtitle`` states the fitted parameters (see :func:`value_with_error`);
    ``dimension`` 2 labels ``phi`` an area fraction (discs).
    """
    panels = ["phi", "u"] if "phi" in data else ["u"]
    fig = _figure(4.5 * len(panels), 5.0)
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    labels = {"u": VELOCITY_LABELS.get(coordinate, "velocity"), "phi": fraction_label(dimension)}
    for ax, name, letter in zip(axes, panels, "ab", strict=False):
        points = _data_points(ax, data, name, coordinate, color="tab:gray", label="data")
        (line,) = ax.plot(model[name], model[coordinate], "-", color="tab:blue", label="fit")
        ax.set_xlabel(labels[name])
        ax.grid(alpha=0.3)
        if len(panels) > 1:
            ax.set_title(f"({letter})", loc="left")
    _wall_on_top(axes[0], coordinate)
    axes[-1].legend([points, line], ["data", "fit"], fontsize="small", loc="best")
    _title(fig, title, subtitle)
    _plain_ticks(fig)
    return fig


def plot_profile_data(
    data: Mapping[str, Any], title: str, coordinate: str = "y", dimension: int | None = 3
) -> Any:
    """A profile as written (a model profile or a measured one with ``*_err`` columns):
    ``phi``, ``u`` and, when present, ``p_c`` and the local inertia number against the
    coordinate, the moving wall on top."""
    import numpy as np

    panels = [n for n in ("phi", "u", "p_c", "inertia_number") if n in data]
    fig = _figure(3.6 * len(panels) + 0.6, 4.6)
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    labels = {
        "phi": fraction_label(dimension),
        "u": VELOCITY_LABELS.get(coordinate, "velocity"),
        "p_c": PRESSURE_LABEL,
        "inertia_number": r"local inertia number $I$",
    }
    measured = any(f"{n}_err" in data for n in panels)
    for ax, name, letter in zip(axes, panels, "abcd", strict=False):
        if measured:
            _data_points(ax, data, name, coordinate, color="black")
        else:
            ax.plot(np.asarray(data[name]), np.asarray(data[coordinate]), color="tab:blue")
        if name == "inertia_number":
            ax.set_xscale("log")
        else:
            _readable_range(ax, data[name], axis="x")
        ax.set_xlabel(labels[name])
        ax.set_title(f"({letter})", loc="left")
        ax.grid(alpha=0.3)
    _wall_on_top(axes[0], coordinate)
    _title(fig, title)
    _plain_ticks(fig)
    return fig


def plot_calibration(
    cases: list[Mapping[str, Any]],
    quasi_static: list[Mapping[str, float]],
    fits: Mapping[str, Any],
    friction: Any,
    chosen: str | None = None,
    dimension: int | None = 3,
) -> Any:
    """Calibration of the closure: (a) ``phi`` against ``p`` per inertia number with the
    quasi-static limit and the fitted closures (over the pressures measured; the chosen
    one drawn thick and marked), (b) ``mu`` against ``I`` with the linear friction law.

    Parameters
    ----------
    cases : list of mappings
        Steady cases (``pressure_yy``, ``phi``, ``phi_err``, ``mu``, ``mu_err``,
        ``inertia_number``, ``inertia_number_measured``); pressures in the working
        pressure ``p_w``.
    quasi_static : list of mappings
        ``pressure``, ``phi``, ``phi_err`` per pressure (``I -> 0``).
    fits : mapping of str to :class:`~dilatancy.closure_fit.ClosureFit`
        Fitted closures by form.
    friction : :class:`~dilatancy.closure_fit.LinearFit`
        ``mu = mu_s + b_mu I``.
    chosen : str, optional
        The form written to ``closure.toml``.
    dimension : int, optional
        2 for discs (area fractions), 3 for spheres.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import numpy as np
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    from dilatancy.closure_fit import quasi_static_volume_fraction

    fig = _figure(10.5, 4.8)
    ax_phi, ax_mu = fig.subplots(1, 2)
    for inertia in sorted({c["inertia_number"] for c in cases}, reverse=True):
        group = [c for c in cases if c["inertia_number"] == inertia]
        ax_phi.errorbar(
            [c["pressure_yy"] for c in group],
            [c["phi"] for c in group],
            yerr=[c["phi_err"] for c in group],
            fmt="o",
            ms=4,
            capsize=2,
            label=f"DEM, $I = {inertia:g}$",
        )
    ax_phi.errorbar(
        [q["pressure"] for q in quasi_static],
        [q["phi"] for q in quasi_static],
        yerr=[q["phi_err"] for q in quasi_static],
        fmt="ks",
        ms=5,
        mfc="none",
        capsize=2,
        label=r"$I \to 0$ (extrapolated)",
    )
    pressures = np.array([q["pressure"] for q in quasi_static])
    grid = np.geomspace(pressures.min(), pressures.max(), 200)  # over the data only
    styles = {"nott-jackson-1992": "-", "power-law": "--", "threshold": "-."}
    for form, fit in fits.items():
        try:
            phi = quasi_static_volume_fraction(fit.closure(), grid)
        except Exception:  # a fitted closure whose domain ends inside the plotted range
            continue
        mark = form == chosen
        ax_phi.plot(
            grid,
            phi,
            styles.get(form, ":"),
            color="tab:red" if mark else "k",
            lw=2.2 if mark else 1,
            zorder=4 if mark else 2,
            label=rf"{form}{' (chosen)' if mark else ''}: $\chi^2$/dof = {fit.chi2:.3g}/{fit.dof}",
        )
    ax_phi.set_xscale("log")
    ax_phi.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax_phi.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax_phi.xaxis.set_minor_formatter(NullFormatter())
    ax_phi.set_xlabel(r"pressure $P_{yy}/p_w$ ($p_w$: working pressure)")
    ax_phi.set_ylabel(fraction_label(dimension))
    ax_phi.set_title(r"(a) critical state $\phi(p)$", loc="left")
    ax_phi.legend(fontsize=7)
    inertia = np.array([c["inertia_number_measured"] for c in cases])
    ax_mu.errorbar(
        inertia,
        [c["mu"] for c in cases],
        yerr=[c["mu_err"] for c in cases],
        fmt="o",
        ms=4,
        capsize=2,
        label="DEM (all pressures)",
    )
    line = np.linspace(inertia.min(), inertia.max(), 50)  # over the data only
    ax_mu.plot(
        line,
        friction.intercept + friction.slope * line,
        "k-",
        lw=1,
        label=rf"$\mu = {friction.intercept:.3f} + {friction.slope:.3g}\,I$",
    )
    ax_mu.set_xlabel(r"inertia number $I$ (measured)")
    ax_mu.set_ylabel(r"friction $\mu = \tau/P_{yy}$")
    ax_mu.set_title("(b) friction", loc="left")
    ax_mu.legend(fontsize=7)
    _plain_ticks(fig)
    return fig


def plot_comparison(
    data: Mapping[str, Any],
    models: Mapping[str, Mapping[str, Any] | None],
    title: str,
    coordinate: str = "y",
    data_label: str = "DEM",
    dimension: int | None = 3,
) -> Any:
    """Measured profiles (with error bars) against several fitted models: (a) ``phi``
    (if the data have it) and (b) ``u`` against ``y`` (plane shear) or ``r`` (annular
    shear), the moving wall on top; one legend below the panels, where a model that
    could not be fitted is named ("fit failed").  Models that coincide are drawn with
    markers and named in a note.

    Parameters
    ----------
    data : mapping
        The coordinate, ``u``, ``phi`` and optionally ``u_err``, ``phi_err`` (arrays,
        shape (n,)).
    models : mapping of str to mapping or None
        Per label, the coordinate, ``u``, ``phi`` of a model (arrays of one shape); None
        for a model that could not be fitted (named in the legend, nothing drawn).
    title : str
        Figure title.
    coordinate : str
        ``y`` (from the moving wall) or ``r`` (from the axis).
    data_label : str
        Legend of the measured points.
    dimension : int, optional
        2 labels ``phi`` an area fraction (discs).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import numpy as np

    with_phi = "phi" in data
    fig = _figure(9 if with_phi else 5.0, 5.4)
    axes = fig.subplots(1, 2 if with_phi else 1, sharey=True, squeeze=False)[0]
    ax_phi, ax_u = (axes[0], axes[1]) if with_phi else (None, axes[0])
    dashes = ("-", "--", "-.", ":")
    for ax, name, letter in ((ax_phi, "phi", "a"), (ax_u, "u", "b")):
        if ax is None:
            continue
        points = _data_points(ax, data, name, coordinate, color="black", label=data_label, zorder=3)
        curves = []
        for i, (label, model) in enumerate(models.items()):
            if model is None:
                continue
            values = np.asarray(model[name], float)
            if not np.isfinite(values).any():
                continue  # a model without this field (phi of a rate model without one)
            style = {"ls": dashes[i % 4], "lw": 1.3, "color": f"C{i}"}
            curves.append((label, values, model[coordinate], style))
        _draw_curves(ax, curves)
        ax.grid(alpha=0.3)
        if with_phi:
            ax.set_title(f"({letter})", loc="left")
    handles, labels = [points], [data_label]
    from matplotlib.lines import Line2D

    for i, (label, model) in enumerate(models.items()):
        if model is None:
            handles.append(Line2D([], [], ls="none", marker="x", color="0.5"))
            labels.append(f"{label}: fit failed")
        else:
            handles.append(Line2D([], [], ls=dashes[i % 4], lw=1.3, color=f"C{i}"))
            labels.append(label)
    if ax_phi is not None:
        ax_phi.set_xlabel(fraction_label(dimension))
    ax_u.set_xlabel(VELOCITY_LABELS.get(coordinate, "velocity"))
    _wall_on_top(axes[0], coordinate)
    _figure_legend(fig, handles, labels)
    _title(fig, title)
    _plain_ticks(fig)
    return fig


def start_up_subtitle(attrs: Mapping[str, Any]) -> str:
    """The parameters of a start-up dataset in one line: ``W_0``, ``K``, ``mu_w/mu``, the
    initial ``phi``, ``N`` (stress control), ``ell`` and gravity."""
    parts = [rf"$W_0={attrs['gap']:g}$"] if "gap" in attrs else []
    for key, symbol in (("slip", "K"), ("friction_ratio", r"\mu_w/\mu"), ("ell", r"\ell")):
        if key in attrs and attrs[key] is not None:
            parts.append(rf"${symbol}={float(attrs[key]):.3g}$")
    initial = attrs.get("initial_phi")
    if initial is not None:
        try:
            parts.append(rf"$\phi_i={float(initial):.4g}$")
        except (TypeError, ValueError):
            parts.append(rf"$\phi_i$: {initial}")
    normal = attrs.get("normal_stress")
    if normal not in (None, "none"):
        parts.append(rf"$N={float(normal):.3g}$")
    if attrs.get("gravity") in (True, 1):
        parts.append("gravity")
    return ", ".join(parts)


def plot_start_up(dataset: xr.Dataset, strains: int = 6) -> Any:
    """(a) ``phi`` and (b) ``u/u_w`` against ``y`` (the moving wall on top) at several
    strains, and (c) the gap ``W`` (stress control) or the normal stress ``N`` (fixed
    gap) against strain, of a start-up dataset
    (:class:`dilatancy.flows.start_up.StartUpSolution`); the parameters in the title."""
    import numpy as np

    fig = _figure(11.5, 4.8)
    ax_phi, ax_u, ax_w = fig.subplots(1, 3)
    ax_u.sharey(ax_phi)
    t = np.asarray(dataset.t)
    picks = np.unique(np.round(np.linspace(0, t.size - 1, strains)).astype(int))
    if dataset.attrs.get("oscillation", "none") in ("none", None):
        ax_w.set_xscale("log")  # a start-up: the transient is short
    profiles = [dataset.isel(t=int(i)) for i in picks]
    for ax, name in ((ax_phi, "phi"), (ax_u, "u")):
        curves = [
            (
                f"strain {t[i]:.3g}",
                np.asarray(at[name]),
                np.asarray(at.position),
                {"color": f"C{k}"},
            )
            for k, (i, at) in enumerate(zip(picks, profiles, strict=True))
        ]
        handles = _draw_curves(ax, curves)
    ax_phi.set_xlabel(fraction_label())
    ax_u.set_xlabel(VELOCITY_LABELS["y"])
    _wall_on_top(ax_phi, "y")
    ax_u.tick_params(labelleft=False)
    ax_phi.set_title("(a)", loc="left")
    ax_u.set_title("(b)", loc="left")
    ax_phi.legend(handles, [h.get_label() for h in handles], fontsize="small", loc="best")
    ax_phi.grid(alpha=0.3)
    ax_u.grid(alpha=0.3)
    later = t > 0
    gravity = dataset.attrs.get("gravity") in (True, 1)
    stress = r"$/(\rho_p g d_p)$" if gravity else " (unit of $\\Pi$)"
    if dataset.attrs.get("control") == "normal stress":
        values = np.asarray(dataset.W)[later]
        ax_w.plot(t[later], values, color="k")
        ax_w.set(xlabel=r"strain $u_w t/W_0$", ylabel=r"gap $W/d_p$")
    else:
        values = np.asarray(dataset.N)[later]
        ax_w.plot(t[later], values, color="k")
        ax_w.set(xlabel=r"strain $u_w t/W_0$", ylabel=f"normal stress $N${stress}")
    _readable_range(ax_w, values)
    ax_w.set_title("(c)", loc="left")
    ax_w.grid(alpha=0.3)
    _title(fig, "Start-up of plane shear", start_up_subtitle(dataset.attrs))
    _plain_ticks(fig)
    return fig


def plot_dem_profiles(
    profiles: Mapping[str, Any], inertia_bound: float = 1e-3, dimension: int | None = 3
) -> Any:
    """``phi(y)``, ``u(y)`` (with their standard errors) and the local inertia number of
    several DEM plane-shear profiles, for comparing runs (seeds, rates, roughnesses); the
    moving wall on top.

    ``profiles`` maps a label to a structured array or mapping with the columns of a
    run's ``profile.csv`` (``y``, ``u``, ``phi``, ``u_err``, ``phi_err``,
    ``inertia_number``); ``inertia_bound`` is drawn on the local-I panel (the paper's
    quasi-static bound 1e-3).
    """
    fig = _figure(11, 4.8)
    ax_phi, ax_u, ax_i = fig.subplots(1, 3, sharey=True)
    for label, p in profiles.items():
        ax_phi.errorbar(p["phi"], p["y"], xerr=p["phi_err"], marker="o", ms=3, label=label)
        ax_u.errorbar(p["u"], p["y"], xerr=p["u_err"], marker="o", ms=3, label=label)
        ax_i.semilogx(p["inertia_number"], p["y"], marker="o", ms=3, label=label)
    ax_i.axvline(inertia_bound, color="0.5", ls="--", lw=0.8)
    _wall_on_top(ax_phi, "y")
    ax_phi.set(xlabel=fraction_label(dimension))
    ax_u.set(xlabel=VELOCITY_LABELS["y"])
    ax_i.set(xlabel=r"local inertia number $I$")
    for ax, letter in zip((ax_phi, ax_u, ax_i), "abc", strict=True):
        ax.set_title(f"({letter})", loc="left")
        ax.grid(alpha=0.3)
    handles, labels = ax_u.get_legend_handles_labels()
    _figure_legend(fig, handles, labels)  # below the panels, clear of the profiles
    _plain_ticks(fig)
    return fig


#: Axis labels of the summary quantities of a sweep (with their units).
SWEEP_LABELS = {
    "slip_moving_wall": r"slip $u_s/u_w$ at the moving wall",
    "slip_stationary_wall": r"slip $u_s/u_w$ at the stationary wall",
    "slip_inner_wall": r"slip $u_s/u_w$ at the inner wall",
    "slip_outer_wall": r"slip $u_s/u_w$ at the outer wall",
    "shear_decay_length": r"shear decay length $/d_p$",
    "phi_wall": r"$\phi$ at the moving wall",
    "phi_centre": r"$\phi$ at mid-gap",
    "shear_stress_over_mu": r"$\sigma_{yx}/(\mu\,\rho_p g d_p)$",
    "stress_ratio_at_base_over_mu": r"$|\sigma_{yx}/\sigma_{yy}|/\mu$ at the base",
    "torque_over_mu": r"torque $T/(\mu\,\rho_p g d_p^3)$",
    "stress_ratio_at_outer_wall_over_mu": r"$|\sigma_{r\theta}/\sigma_{rr}|/\mu$ at $R_o$",
    "wall_friction": r"wall friction $\mu_w$",
    "yield_point": r"yield point $/d_p$",
    "mid_velocity": r"$u/u_w$ at mid-layer",
    "wall_inertia_number": r"inertia number $I$ at the moving wall",
}


#: A quantity whose values over a sweep's cases differ by no more than this fraction of
#: their magnitude is constant: its map is one colour with the value written on it.
_CONSTANT = 1e-9

#: The colour of a constant quantity's map.
_CONSTANT_COLOUR = "#bcd4e6"

#: At most this many tick labels along the horizontal and the vertical axis of a map.
_MAP_TICKS = (6, 8)


def _constant_value(values: Any, failed: Any) -> float | None:
    """The value of a quantity that is the same in every case that solved (to relative
    :data:`_CONSTANT`; cases where it is not defined are left out), else None."""
    import numpy as np

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & ~np.asarray(failed, dtype=bool)]
    if v.size == 0:
        return None
    low, high = float(v.min()), float(v.max())
    if high - low > _CONSTANT * max(abs(low), abs(high)):
        return None
    return float(np.mean(v))


def _tick_labels(values: Any) -> list[str]:
    """Labels of ticks at ``values``: the fewest significant figures (two to six) that
    give each value to 1e-3 of itself and tell every label from the others."""
    for digits in range(2, 7):
        labels = [f"{v:.{digits}g}" for v in values]
        pairs = zip(labels, values, strict=True)
        close = all(abs(float(t) - v) <= 1e-3 * abs(v) for t, v in pairs)
        if close and len(set(labels)) == len(labels):
            return labels
    return [f"{v:g}" for v in values]


def _swept_ticks(ax: Any, rows: Any, columns: Any) -> None:
    """Ticks of a map at the swept values (the centres of its cells); every second, third...
    one when there are more than :data:`_MAP_TICKS`; labels by :func:`_tick_labels`."""
    import numpy as np

    for values, most, set_ticks in (
        (columns, _MAP_TICKS[0], ax.set_xticks),
        (rows, _MAP_TICKS[1], ax.set_yticks),
    ):
        values = np.asarray(values, dtype=float)
        shown = values[:: max(1, math.ceil(values.size / most))]
        set_ticks(shown, _tick_labels(shown))


def _state_constant(ax: Any, value: float, failed: Any, height: float) -> None:
    """Write on a panel the value of a quantity constant over the sweep (instead of its
    scale), centred at ``height`` of the axes."""
    ax.text(
        0.5,
        height,
        f"{value:.6g} in every case" + (" solved" if failed.any() else ""),
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize="small",
        bbox={"facecolor": "white", "edgecolor": "0.5", "alpha": 0.9},
    )


def plot_sweep(
    swept: Mapping[str, Any],
    quantities: Mapping[str, Any],
    status: Any,
    title: str,
) -> Any:
    """A sweep: with one swept parameter, each summary quantity against it (failed
    cases marked on the axis); with two, a map of each quantity over both (failed cases
    grey), its ticks at the swept values (the centres of the cells); a quantity that is
    the same in every case that solved (to relative :data:`_CONSTANT`, such as phi at a
    wall where it is an input) has its value written on its panel (a map is then one
    colour, without a colour bar).

    Parameters
    ----------
    swept : mapping of str to ndarray
        The swept values by option name, one or two, in the order of the arrays' axes.
    quantities : mapping of str to ndarray
        Summary quantities, each of shape ``(len(a),)`` or ``(len(a), len(b))``.
    status : ndarray
        Status codes of the same shape (0 solved).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import numpy as np

    names = list(swept)
    if len(names) not in (1, 2):
        raise ParameterError(
            f"a sweep of one or two parameters can be drawn, this one has {len(names)} "
            f"({', '.join(names)})"
        )
    shown = {k: np.asarray(v, float) for k, v in quantities.items()}
    shown = {k: v for k, v in shown.items() if np.isfinite(v).any()} or shown
    n = len(shown)
    columns = min(n, 4)
    rows = math.ceil(n / columns)
    fig = _figure(3.3 * columns + 0.5, 3.0 * rows + 0.8)
    axes = np.atleast_1d(fig.subplots(rows, columns, squeeze=False)).ravel()
    failed = np.asarray(status) != 0
    label = {
        name: f"{name.replace('_', ' ')} {SYMBOLS[name]}" if name in SYMBOLS else name
        for name in names
    }
    for ax, (name, values) in zip(axes, shown.items(), strict=False):
        if len(names) == 1:
            x = np.asarray(swept[names[0]], float)
            ax.plot(x, values, "o-", ms=3, color="tab:blue")
            _readable_range(ax, values)
            constant = _constant_value(values, failed)
            if constant is not None:  # a flat line: say its value, not its rounding
                _state_constant(ax, constant, failed, height=0.85)
            if failed.any():
                low = np.nanmin(values) if np.isfinite(values).any() else 0.0
                ax.plot(x[failed], np.full(failed.sum(), low), "x", color="tab:red", label="failed")
                ax.legend(fontsize="x-small")
            ax.set_xlabel(label[names[0]])
        else:
            from matplotlib.colors import ListedColormap

            a, b = (np.asarray(swept[k], float) for k in names)
            low, high = _readable_limits(values) or (None, None)
            constant = _constant_value(values, failed)
            mesh = ax.pcolormesh(
                b,
                a,
                np.ma.masked_invalid(values),
                shading="nearest",
                vmin=low,
                vmax=high,
                **({} if constant is None else {"cmap": ListedColormap([_CONSTANT_COLOUR])}),
            )
            if failed.any():  # failed cases grey; a value that does not apply stays blank
                ax.pcolormesh(
                    b,
                    a,
                    np.ma.masked_where(~failed, np.ones(failed.shape)),
                    shading="nearest",
                    cmap=ListedColormap(["0.6"]),
                )
            if constant is None:
                fig.colorbar(mesh, ax=ax)
            else:  # one colour, and the value itself instead of a bar of rounding noise
                _state_constant(ax, constant, failed, height=0.5)
            _swept_ticks(ax, a, b)
            ax.set(xlabel=label[names[1]], ylabel=label[names[0]])
        blank = len(names) == 2 and bool((~np.isfinite(values) & ~failed).any())
        panel = SWEEP_LABELS.get(name, name) + (" (blank: not defined)" if blank else "")
        ax.set_title(panel, fontsize="small")
    for ax in axes[n:]:
        ax.set_visible(False)
    note = f"; {int(failed.sum())} failed case(s)" + (" (grey)" if len(names) == 2 else " (x)")
    _title(fig, title + (note if failed.any() else ""))
    _plain_ticks(fig)
    return fig


def plot_couette_cell(dataset: xr.Dataset) -> Any:
    """phi and u_theta over the meridional half-plane (colour maps; streamlines of the
    meridional flow where it is not zero), and the torque per unit height against depth,
    of a Couette-cell dataset (:meth:`dilatancy.fem.CouetteCellSolution.to_dataset`)."""
    import numpy as np

    fig = _figure(12, 4.4)
    ax_phi, ax_u, ax_t = fig.subplots(1, 3)
    r, z = np.asarray(dataset.r), np.asarray(dataset.z)
    u_r, u_z = np.asarray(dataset.u_r), np.asarray(dataset.u_z)
    meridional = bool(np.any(u_r) or np.any(u_z))
    for ax, name, label in (
        (ax_phi, "phi", fraction_label()),
        (ax_u, "u_theta", r"$u_\theta/u_w$"),
    ):
        mesh = ax.pcolormesh(r, z, np.asarray(dataset[name]), shading="gouraud")
        fig.colorbar(mesh, ax=ax, label=label, location="bottom", shrink=0.9)
        if meridional:
            ax.streamplot(r, z, u_r, u_z, color="w", linewidth=0.7, density=0.8)
        ax.set(xlabel=r"$r/d_p$ (from the axis)", ylabel=r"$z/d_p$ (above the base)")
        ax.set_aspect("equal")
    title = "meridional flow: streamlines" if meridional else "no meridional flow (exact)"
    ax_phi.set_title(title, fontsize="small")
    depth = float(z[-1]) - z
    ax_t.plot(dataset.torque_over_mu, depth, color="k", label="inner cylinder (friction)")
    outer = np.asarray(dataset.outer_torque_over_mu)
    if np.all(np.isfinite(outer)):
        ax_t.plot(outer, depth, color="tab:red", ls="--", label="outer cylinder")
    ax_t.yaxis.set_inverted(True)
    ax_t.set(
        xlabel=r"torque per height $T/(2\pi\mu\,\rho_p g d_p^3)$",
        ylabel=r"depth $(H - z)/d_p$ (below the "
        + ("free surface)" if dataset.attrs.get("top") == "free-surface" else "lid)"),
    )
    ax_t.legend(fontsize="small")
    _plain_ticks(fig)
    return fig
