"""
Fitting the model to a DEM profile
==================================

The committed DEM run ``docs/data/ps_gravity`` sheared spheres in a 10 x 10 ``d_p``
periodic cell between walls of spheres of diameter ``d_p``, under gravity, in the
conditions of figure 3 of the paper (the top wall moving and free in ``y`` under a load
``N = 23 rho_p g d_p``; the gap settled at about ``22 d_p``). Its
``profile.csv`` holds bin averages of ``u`` and ``phi`` with their errors. Here the
velocity is fitted with phi held at its measured mean, the wall slip ``K`` and friction
ratio ``mu_w/mu`` free, first with the paper's ``ell = 10`` and then with ``ell`` free
too. The model is averaged over each 2 ``d_p`` bin, as the DEM values are. (On the
command line: ``dilatancy fit docs/data/ps_gravity/profile.csv --gravity ...``.)
"""

import json
from pathlib import Path

import numpy as np

import dilatancy
from dilatancy.fitting import fit_profile, read_profile
from dilatancy.plotting import plot_fit

# The committed data of the clone the package is installed from (pip install -e).
run = Path(dilatancy.__file__).resolve().parents[2] / "docs" / "data" / "ps_gravity"
summary = json.loads((run / "summary.json").read_text())
data = read_profile(run / "profile.csv")
velocity = {name: data[name] for name in ("y", "u", "u_err")}

options = {
    "gap": summary["gap"],
    "gravity": True,
    "normal_stress": summary["top_wall"]["normal_stress"],
    "constant_phi": True,
    "wall_phi": float(np.mean(data["phi"])),
    # The closure calibrated for these spheres sets the domain phi must lie in.
    "closure": str(run / "closure.toml"),
}
for free in (["slip", "friction_ratio"], ["slip", "friction_ratio", "ell"]):
    fit = fit_profile(velocity, options, free, bin_width=2.0)
    print(
        f"free {', '.join(free)}: rms u {fit.residual_rms:.4f}, reduced chi2 "
        f"{fit.chi2 / fit.dof:.3g}, at a bound of the fit: {', '.join(fit.at_bound)}"
    )
    for name, value in fit.values.items():
        print(f"    {name} = {value:.3g} +- {fit.stderr[name]:.2g}")

# %%
# With ``ell = 10`` the model cannot bend the velocity as sharply as the DEM does (the
# slip runs to a large value and the friction ratio to its lower bound); with ``ell`` free the
# fit wants ``ell`` of about 0.4 ``d_p``, not 10, and a fully rough wall (``mu_w/mu`` at its
# upper bound 1): the finding of :doc:`/validation`.
y = np.linspace(0, summary["gap"], 201)
model = {"y": y, **fit.solution.fields(y)}
ell, error = fit.values["ell"], fit.stderr["ell"]
fig = plot_fit(velocity, model, f"ps_gravity: fitted ell = {ell:.2f} +- {error:.2f} d_p")
