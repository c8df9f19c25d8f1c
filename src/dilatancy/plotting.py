"""Plots of plane-shear profiles in the layout of Dsouza & Nott (2020), figures 2 and 3.

The only module that imports matplotlib (lazily, and only its object-oriented
:class:`~matplotlib.figure.Figure`, never pyplot or an interactive backend), so importing
:mod:`dilatancy` never does.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dilatancy.io import atomic_write

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "plot_calibration",
    "plot_comparison",
    "plot_couette_cell",
    "plot_fit",
    "plot_profiles",
    "plot_start_up",
    "save_figure",
]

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


#: Axis label of each flow's coordinate.
COORDINATE_LABELS = {"y": r"$y/d_p$ (from the moving wall)", "r": r"$r/d_p$ (from the axis)"}


def plot_profiles(
    profiles: Mapping[str, xr.Dataset],
    labels: Mapping[str, str],
    title: str,
    data: Mapping[str, xr.Dataset] | None = None,
    coordinate: str = "y",
) -> Any:
    """Two panels, (a) ``phi`` and (b) ``u/u_w`` against the flow's coordinate: ``y`` down
    from the moving wall (plane shear) or ``r`` out from the axis (annular shear).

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

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.5))
    ax_phi, ax_u = fig.subplots(1, 2, sharey=True)
    for key, ds in profiles.items():
        style = STYLES.get(key, {})
        ax_phi.plot(ds["phi"], ds[coordinate], label=labels.get(key, key), **style)
        ax_u.plot(ds["u"], ds[coordinate], label=labels.get(key, key), **style)
    for key, ds in (data or {}).items():
        ax_phi.plot(ds["phi"], ds[coordinate], "--o", ms=3, label=key)
        ax_u.plot(ds["u"], ds[coordinate], "--o", ms=3, label=key)
    ax_phi.set_xlabel(r"volume fraction $\phi$")
    ax_u.set_xlabel(r"velocity $u_x/u_w$" if coordinate == "y" else r"velocity $u_\theta/u_w$")
    ax_phi.set_ylabel(COORDINATE_LABELS[coordinate])
    if coordinate == "y":
        ax_phi.invert_yaxis()
    ax_phi.set_title("(a)", loc="left")
    ax_u.set_title("(b)", loc="left")
    # Out of the curves' way: u falls from the moving wall, at the top (y) or bottom (r).
    ax_u.legend(fontsize="small", loc="lower right" if coordinate == "y" else "upper right")
    for ax in (ax_phi, ax_u):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_figure(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Save a figure as PNG atomically."""
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=150))


def plot_fit(
    data: Mapping[str, Any], model: Mapping[str, Any], title: str, coordinate: str = "y"
) -> Any:
    """Data (with error bars when given) against the fitted model: u and phi against the
    flow's coordinate (``"y"``, or ``"r"`` in annular shear, drawn outwards).

    ``data`` and ``model`` map the coordinate, ``"u"`` (and ``"phi"``) to arrays, e.g. a
    profile read by :func:`dilatancy.fitting.read_profile` and the solution's ``fields``.
    """
    from matplotlib.figure import Figure

    panels = ["u", "phi"] if "phi" in data else ["u"]
    fig = Figure(figsize=(4.5 * len(panels), 4.5))
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)
    labels = {"u": r"velocity $u_x/u_w$", "phi": r"volume fraction $\phi$"}
    for ax, name in zip(axes[0], panels, strict=True):
        ax.errorbar(
            data[name],
            data[coordinate],
            xerr=data.get(f"{name}_err"),
            fmt="o",
            ms=3,
            color="tab:gray",
            label="data",
        )
        ax.plot(model[name], model[coordinate], "-", color="tab:blue", label="fit")
        ax.set_xlabel(labels[name])
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(COORDINATE_LABELS.get(coordinate, f"${coordinate}/d_p$"))
    if coordinate == "y":
        axes[0][0].invert_yaxis()
    axes[0][-1].legend(fontsize="small")
    fig.suptitle(title, fontsize="medium")
    # Fixed margins (tight_layout costs a fifth of a second, a fifth of the whole command).
    fig.subplots_adjust(left=0.6 / fig.get_figwidth(), right=0.98, bottom=0.12, top=0.88)
    return fig


def plot_calibration(
    cases: list[Mapping[str, Any]],
    quasi_static: list[Mapping[str, float]],
    fits: Mapping[str, Any],
    friction: Any,
) -> Any:
    """Calibration of the closure: (a) ``phi`` against ``p`` per inertia number with the
    quasi-static limit and the fitted closures, (b) ``mu`` against ``I`` with the linear
    friction law.

    Parameters
    ----------
    cases : list of mappings
        Steady cases (``pressure_yy``, ``phi``, ``phi_err``, ``mu``, ``mu_err``,
        ``inertia_number``, ``inertia_number_measured``).
    quasi_static : list of mappings
        ``pressure``, ``phi``, ``phi_err`` per pressure (``I -> 0``).
    fits : mapping of str to :class:`~dilatancy.closure_fit.ClosureFit`
        Fitted closures by form.
    friction : :class:`~dilatancy.closure_fit.LinearFit`
        ``mu = mu_s + b_mu I``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import numpy as np
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(10, 4.2))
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
            label=f"DEM, I = {inertia:g}",
        )
    ax_phi.errorbar(
        [q["pressure"] for q in quasi_static],
        [q["phi"] for q in quasi_static],
        yerr=[q["phi_err"] for q in quasi_static],
        fmt="ks",
        ms=5,
        mfc="none",
        capsize=2,
        label="I -> 0 (extrapolated)",
    )
    pressures = np.array([q["pressure"] for q in quasi_static])
    grid = np.geomspace(pressures.min() / 1.5, pressures.max() * 1.5, 200)
    styles = {"nott-jackson-1992": "-", "power-law": "--", "threshold": "-."}
    from dilatancy.closure_fit import quasi_static_volume_fraction

    for form, fit in fits.items():
        try:
            phi = quasi_static_volume_fraction(fit.closure(), grid)
        except Exception:  # a fitted closure whose domain ends inside the plotted range
            continue
        ax_phi.plot(
            grid,
            phi,
            "k" + styles.get(form, ":"),
            lw=1,
            label=f"{form}: chi2/dof = {fit.chi2:.3g}/{fit.dof}",
        )
    ax_phi.set_xscale("log")
    ax_phi.xaxis.set_minor_formatter(NullFormatter())
    ax_phi.set_xlabel("p = P_yy")
    ax_phi.set_ylabel("phi")
    ax_phi.set_title("(a) critical state phi(p)")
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
    line = np.linspace(0.0, inertia.max() * 1.1, 50)
    ax_mu.plot(
        line,
        friction.intercept + friction.slope * line,
        "k-",
        lw=1,
        label=f"mu = {friction.intercept:.3f} + {friction.slope:.3g} I",
    )
    ax_mu.set_xlabel("I")
    ax_mu.set_ylabel("mu = tau / P_yy")
    ax_mu.set_title("(b) friction")
    ax_mu.legend(fontsize=7)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.13, top=0.9, wspace=0.28)
    return fig


def plot_comparison(
    data: Mapping[str, Any],
    models: Mapping[str, Mapping[str, Any]],
    title: str,
    coordinate: str = "y",
    data_label: str = "DEM",
) -> Any:
    """Measured profiles (with error bars) against several fitted models: u and phi
    against ``y`` (plane shear) or ``r`` (annular shear); the phi panel only if the data
    have phi.

    Parameters
    ----------
    data : mapping
        The coordinate, ``u``, ``phi`` and optionally ``u_err``, ``phi_err`` (arrays,
        shape (n,)).
    models : mapping of str to mapping or None
        Per label, the coordinate, ``u``, ``phi`` of a model (arrays of one shape); None
        for a model that could not be fitted (listed in the legend, nothing drawn).
    title : str
        Figure title.
    coordinate : str
        ``y`` (from the moving wall, drawn downwards) or ``r`` (from the axis).
    data_label : str
        Legend of the measured points.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    with_phi = "phi" in data
    fig = Figure(figsize=(9 if with_phi else 4.8, 4.8))
    axes = fig.subplots(1, 2 if with_phi else 1, sharey=True, squeeze=False)[0]
    ax_phi, ax_u = (axes[0], axes[1]) if with_phi else (None, axes[0])
    for ax, name in ((ax_phi, "phi"), (ax_u, "u")):
        if ax is None:
            continue
        ax.errorbar(
            data[name],
            data[coordinate],
            xerr=data.get(f"{name}_err"),
            fmt="o",
            ms=3,
            color="black",
            label=data_label,
            zorder=3,
        )
        for i, (label, model) in enumerate(models.items()):
            # Distinct dashes: models that coincide (homogeneous shear) all stay visible.
            style = ("-", "--", "-.", ":")[i % 4]
            if model is None:  # a model that could not be fitted: in the legend only
                ax.plot([], [], style, lw=1.2, color="0.6", label=label)
                continue
            ax.plot(model[name], model[coordinate], style, lw=1.2, label=label)
        ax.grid(alpha=0.3)
    first = axes[0]
    if ax_phi is not None:
        ax_phi.set_xlabel(r"volume fraction $\phi$")
    if coordinate == "r":
        ax_u.set_xlabel(r"velocity $u_\theta/u_w$")
        first.set_ylabel(r"$r/d_p$ (from the axis)")
    else:
        ax_u.set_xlabel(r"velocity $u_x/u_w$")
        first.set_ylabel(r"$y/d_p$ (from the moving wall)")
        first.invert_yaxis()
    ax_u.legend(fontsize="x-small", loc="lower right")
    fig.suptitle(title, fontsize="medium")
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.12, top=0.9, wspace=0.08)
    return fig


def plot_start_up(dataset: xr.Dataset, strains: int = 6) -> Any:
    """phi(y) and u(y) at several strains, and the gap ``W`` (stress control) or the
    normal stress ``N`` (fixed gap) against strain, of a start-up dataset
    (:class:`dilatancy.flows.start_up.StartUpSolution`)."""
    import numpy as np
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.6), layout="constrained")
    ax_phi, ax_u, ax_w = fig.subplots(1, 3)
    t = np.asarray(dataset.t)
    picks = np.unique(np.round(np.linspace(0, t.size - 1, strains)).astype(int))
    if dataset.attrs.get("oscillation", "none") == "none":
        ax_w.set_xscale("log")  # a start-up: the transient is short
    colours = [f"C{i}" for i in range(len(picks))]
    for colour, i in zip(colours, picks, strict=True):
        at = dataset.isel(t=int(i))
        y = np.asarray(at.position)
        label = f"strain {t[i]:.3g}"
        ax_phi.plot(y, at.phi, color=colour, label=label)
        ax_u.plot(y, at.u, color=colour, label=label)
    ax_phi.set(xlabel=COORDINATE_LABELS["y"], ylabel=r"$\phi$")
    ax_u.set(xlabel=COORDINATE_LABELS["y"], ylabel=r"$u/u_w$")
    ax_u.legend(fontsize="small")
    later = t > 0
    if dataset.attrs.get("control") == "normal stress":
        ax_w.plot(t[later], dataset.W[later], color="k")
        ax_w.set(xlabel="strain", ylabel=r"gap $W/d_p$")
    else:
        ax_w.plot(t[later], dataset.N[later], color="k")
        ax_w.set(xlabel="strain", ylabel=r"normal stress $N$ (unit of $\Pi$)")
    return fig


def plot_dem_profiles(profiles: Mapping[str, Any], inertia_bound: float = 1e-3) -> Any:
    """``u(y)``, ``phi(y)`` (with their standard errors) and the local inertia number of
    several DEM plane-shear profiles, for comparing runs (seeds, rates, roughnesses).

    ``profiles`` maps a label to a structured array or mapping with the columns of a
    run's ``profile.csv`` (``y``, ``u``, ``phi``, ``u_err``, ``phi_err``,
    ``inertia_number``); ``inertia_bound`` is drawn on the local-I panel (the paper's
    quasi-static bound 1e-3).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.8), layout="constrained")
    ax_u, ax_phi, ax_i = fig.subplots(1, 3, sharey=True)
    for label, p in profiles.items():
        ax_u.errorbar(p["u"], p["y"], xerr=p["u_err"], marker="o", ms=3, label=label)
        ax_phi.errorbar(p["phi"], p["y"], xerr=p["phi_err"], marker="o", ms=3, label=label)
        ax_i.semilogx(p["inertia_number"], p["y"], marker="o", ms=3, label=label)
    ax_i.axvline(inertia_bound, color="0.5", ls="--", lw=0.8)
    ax_u.invert_yaxis()
    ax_u.set(xlabel=r"$u/u_w$", ylabel=r"$y$ ($d_p$, from the moving wall)")
    ax_phi.set(xlabel=r"$\phi$")
    ax_i.set(xlabel="local $I$")
    ax_u.legend(fontsize=8)
    return fig


def plot_couette_cell(dataset: xr.Dataset) -> Any:
    """phi and u_theta over the meridional half-plane (colour maps; streamlines of the
    meridional flow where it is not zero), and the torque per unit height against depth,
    of a Couette-cell dataset (:meth:`dilatancy.fem.CouetteCellSolution.to_dataset`)."""
    import numpy as np
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    ax_phi, ax_u, ax_t = fig.subplots(1, 3)
    r, z = np.asarray(dataset.r), np.asarray(dataset.z)
    u_r, u_z = np.asarray(dataset.u_r), np.asarray(dataset.u_z)
    meridional = bool(np.any(u_r) or np.any(u_z))
    for ax, name, label in ((ax_phi, "phi", r"$\phi$"), (ax_u, "u_theta", r"$u_\theta/u_w$")):
        mesh = ax.pcolormesh(r, z, np.asarray(dataset[name]), shading="gouraud")
        fig.colorbar(mesh, ax=ax, label=label)
        if meridional:
            ax.streamplot(r, z, u_r, u_z, color="w", linewidth=0.7, density=0.8)
        ax.set(xlabel=r"$r/d_p$", ylabel=r"$z/d_p$", aspect="equal")
    title = "meridional flow: streamlines" if meridional else "no meridional flow (exact)"
    ax_phi.set_title(title, fontsize="small")
    depth = float(z[-1]) - z
    ax_t.plot(dataset.torque_over_mu, depth, color="k", label="inner cylinder (friction)")
    outer = np.asarray(dataset.outer_torque_over_mu)
    if np.all(np.isfinite(outer)):
        ax_t.plot(outer, depth, color="tab:red", ls="--", label="outer cylinder")
    ax_t.invert_yaxis()
    ax_t.set(xlabel=r"torque per height $T/(2\pi\mu)$", ylabel=r"depth $(H - z)/d_p$")
    ax_t.legend(fontsize="small")
    return fig
