"""
Comparing models on one DEM profile
===================================

:func:`dilatancy.compare.compare_models` fits several models to one measured profile
with the same residuals, weights and walls (the slip law (3.2a) is fitted for every
model), and :func:`~dilatancy.compare.write_comparison` writes the table, the verdict and
the figure that ``dilatancy compare`` writes. Here the committed gravity run
``docs/data/ps_gravity`` (the conditions of figure 3) against Dsouza-Nott with the
calibrated closure and ``ell = 10``, phi held uniform, and the gradient expansion of
mu(I) of Bouzid et al. (2013); :doc:`/models` describes every model, and
:doc:`/validation` (section 3b) has all five on every committed run.
"""

import json
import tempfile
import tomllib
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.image import imread

import dilatancy
from dilatancy.closure_file import read_closure_file
from dilatancy.compare import compare_models, write_comparison
from dilatancy.dem.config import DemPlaneShear
from dilatancy.fitting import read_profile

# The committed data of the clone the package is installed from (pip install -e).
data_dir = Path(dilatancy.__file__).resolve().parents[2] / "docs" / "data"
run = data_dir / "ps_gravity"
summary = json.loads((run / "summary.json").read_text())
data = read_profile(run / "profile.csv")
closure = read_closure_file(run / "closure.toml")
calibration = tomllib.loads((data_dir / "calibration" / "closure.toml").read_text())

options = {
    "gap": summary["gap"],
    "gravity": True,
    "normal_stress": summary["top_wall"]["normal_stress"],
    "closure": str(run / "closure.toml"),
    # The DEM's phi at the wall as the starting value, inside the closure's domain.
    "wall_phi": max(float(data["phi"][0]), closure.phi_min + 5e-3),
    # The rate-dependent model needs the wall speed (in the run's stress unit) and
    # starts from the calibrated quasi-static friction.
    "wall_speed": DemPlaneShear(**summary["inputs"]).wall_speed,
    "static_friction": calibration["friction"]["mu_s"],
}
models = ["dsouza-nott", "constant-phi", "bouzid"]
fits = compare_models(data, options, models, "plane-shear", bin_width=2.0)

with tempfile.TemporaryDirectory() as directory:
    write_comparison(fits, data, "plane-shear", directory, bin_width=2.0)
    print((Path(directory) / "comparison.md").read_text())
    image = imread(Path(directory) / "comparison.png")

# %%
# The figure ``comparison.png``, as the command writes it:
fig = Figure(figsize=(image.shape[1] / 110, image.shape[0] / 110), layout="constrained")
ax = fig.subplots()
ax.imshow(image)
ax.set_axis_off()
