"""
A sweep: how far the shear reaches into the layer
=================================================

The figure-2 layer (``W = 40``, mean phi 0.585, ``phi_0 = 0.56``) over a grid of the two
wall parameters, the slip coefficient ``K`` and the friction ratio ``mu_w/mu``: 24 x 24
cases on all cores in about a second. The map shows the slip velocity at the moving wall
and, as contours, the shear decay length (where the shear rate has fallen to 1/e of its
value at the moving wall): the decay length depends on the friction ratio alone, as the
closed form of constant phi, ``ell sqrt(mu/(mu - mu_w))``, says. The same sweep on the
command line::

    dilatancy sweep --gap 40 --wall-phi 0.56 --mean-phi 0.585 \\
        --slip 0.5:3:24 --friction-ratio 0.1:0.9:24 --output sweep.nc
"""

import numpy as np
from matplotlib.figure import Figure

from dilatancy.sweep import parse_values, run_sweep

axes = {
    "slip": parse_values("slip", "0.5:3:24"),
    "friction_ratio": parse_values("friction_ratio", "0.1:0.9:24"),
}
sweep = run_sweep({"gap": 40, "wall_phi": 0.56, "mean_phi": 0.585}, axes)
print(sweep)
print("cases not solved:", int(np.count_nonzero(sweep.status)))

# %%
# The swept options are the dimensions of the dataset (``friction-ratio`` becomes
# ``friction_ratio``); ``sweep.to_netcdf("sweep.nc")`` or
# :func:`dilatancy.sweep.write_sweep` saves it.
fig = Figure(figsize=(6.5, 4.8), layout="constrained")
ax = fig.subplots()
slip = sweep.slip_moving_wall.transpose("friction_ratio", "slip")
mesh = ax.pcolormesh(sweep.slip, sweep.friction_ratio, slip, shading="nearest")
fig.colorbar(mesh, ax=ax, label=r"slip at the moving wall $(u_w - u(0))/u_w$")
# (NaN where the shear rate does not fall to 1/e of its wall value within the layer:
# at friction ratios near 1 the profile is nearly linear; contour leaves those out.)
decay = sweep.shear_decay_length.transpose("friction_ratio", "slip")
lines = ax.contour(sweep.slip, sweep.friction_ratio, decay, colors="white", linewidths=0.8)
ax.clabel(lines, fontsize="small", fmt="%.0f")
ax.set_xlabel(r"slip coefficient $K$")
ax.set_ylabel(r"friction ratio $\mu_w/\mu$")
ax.set_title(
    r"$W=40$, $\bar\phi=0.585$, $\phi_0=0.56$; contours: shear decay length $/d_p$",
    fontsize="small",
)
