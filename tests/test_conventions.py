"""Every NetCDF the package writes is self-describing (CF-1.10): global ``Conventions``,
``title``, ``source``, ``history`` (command line or API call, UTC time), ``references``;
``units`` and ``long_name`` on every variable and coordinate (scales in the long name);
flags as integer ``flag_values`` with ``flag_meanings``."""

import importlib.util
import json
import re
import shutil
import subprocess

import numpy as np
import pytest
import xarray as xr

from dilatancy import __version__, solve_steady
from dilatancy.cli import main
from dilatancy.flows.annular_shear import AnnularShear
from dilatancy.flows.plane_shear import PlaneShear

CASE = ["--gap", "40", "--mean-phi", "0.585", "--wall-phi", "0.56", "--friction-ratio", "0.33"]
START_UP = [
    *["start-up", "--gap", "20", "--slip", "1", "--friction-ratio", "0.5"],
    *["--initial-phi", "0.585", "--wall-phi", "0.57", "--strain", "0.3", "--nodes", "16"],
    *["--outputs", "3", "--points", "11"],
]
TIME = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ"


def check_cf(path, command=None, call=None):
    """The CF attributes of one file; returns the dataset."""
    ds = xr.load_dataset(path)
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds.attrs["title"].strip()
    assert ds.attrs["source"] == f"dilatancy {__version__}"
    assert "Dsouza" in ds.attrs["references"] and "Nott" in ds.attrs["references"]
    if command is not None:
        assert re.fullmatch(rf"{TIME}: dilatancy {command} .*", ds.attrs["history"])
        assert str(path) in ds.attrs["history"]
    if call is not None:
        assert re.fullmatch(rf"{TIME}: {re.escape(call)} \(Python API\)", ds.attrs["history"])
    for name in ds.variables:
        attrs = ds[name].attrs
        assert attrs.get("long_name", "").strip(), name
        if "flag_values" in attrs:
            values = np.asarray(attrs["flag_values"])
            assert values.dtype.kind == "i", (name, values)
            assert len(attrs["flag_meanings"].split()) == values.size
            assert "units" not in attrs
            assert set(np.unique(ds[name].values)) <= set(values.tolist())
        else:
            assert attrs["units"] == "1", (name, attrs)  # every scale is in the long name
    return ds


def test_profiles_from_the_api_and_the_command_line(tmp_path, capsys):
    case = PlaneShear(gap=40, slip=1, friction_ratio=0.5, wall_phi=0.56, mean_phi=0.585)
    ds = check_cf(solve_steady(case).write(tmp_path / "p.nc"), call="PlaneShearSolution.write")
    assert (
        ds["y"].attrs["long_name"] == "distance from the moving wall over the particle diameter d_p"
    )
    assert ds["u"].attrs["long_name"].endswith("over the wall speed u_w")
    assert "plane Couette" in ds.attrs["title"]
    annulus = AnnularShear(
        inner_radius=20, outer_radius=60, slip=1.65, friction_ratio=0.33, wall_phi=0.56,
        mean_phi=0.585,
    )  # fmt: skip
    ds = check_cf(solve_steady(annulus).write(tmp_path / "a.nc"), call="AnnularShearSolution.write")
    assert "annular" in ds.attrs["title"]
    out = tmp_path / "cli.nc"
    assert main(["plane-shear", *CASE, "--slip", "1", "--output", str(out)]) == 0
    check_cf(out, command="plane-shear")
    # The command line is forgotten once the command ends: a later API call is recorded as such.
    check_cf(solve_steady(case).write(tmp_path / "q.nc"), call="PlaneShearSolution.write")


def test_a_rate_model_profile(tmp_path):
    out = tmp_path / "ngf.nc"
    args = ["annular-shear", "--model", "ngf", "--inner-radius", "20", "--outer-radius", "60"]
    assert main([*args, "--wall-speed", "0.05", "--output", str(out)]) == 0
    ds = check_cf(out, command="annular-shear")
    assert "ngf" in ds.attrs["title"]


def test_a_sweep_with_its_status_flags(tmp_path):
    out = tmp_path / "s.nc"
    args = ["sweep", *CASE, "--slip", "0.5:2:3", "--mid-velocity", "0.5,2"]
    assert main([*args, "--output", str(out)]) == 0
    ds = check_cf(out, command="sweep")
    assert ds["status"].attrs["flag_meanings"] == "solved did_not_converge inadmissible_parameters"
    np.testing.assert_array_equal(ds["status"].attrs["flag_values"], [0, 1, 2])
    assert 2 in ds["status"].values  # mid-velocity 2 is outside the family: flagged
    assert ds["slip"].attrs["long_name"].startswith("swept: slip coefficient K")
    assert ds["shear_decay_length"].attrs["long_name"].endswith("over the particle diameter d_p")


def test_a_start_up(tmp_path):
    out = tmp_path / "s.nc"
    assert main([*START_UP, "--output", str(out)]) == 0
    ds = check_cf(out, command="start-up")
    assert ds["v"].attrs["long_name"] == (
        "velocity u_y relative to the moving wall, +y into the medium over the wall speed u_w"
    )
    assert ds["N"].attrs["long_name"].endswith("over the stress unit of the closure Pi")


def test_a_dem_profile(tmp_path):
    ds = check_cf(write_dem_profile(tmp_path), call="collect")
    assert ds.attrs["title"] == "DEM plane shear: binned steady profile"
    assert ds.attrs["input_seed"] == 1


#: A small Couette cell (NGSolve).
CELL = ["couette-cell", "--inner-radius", "20", "--outer-radius", "60", "--height", "20"]
CELL += ["--slip", "1.65", "--friction-ratio", "0.33", "--outer-slip", "0", "--wall-phi"]
CELL += ["0.6", "--normal-stress", "23", "--constant-phi", "--base", "frictionless"]
CELL += ["--resolution", "6", "--points", "5,5"]


def write_dem_profile(directory):
    """A DEM profile as ``dilatancy dem collect`` writes it."""
    from dilatancy.dem.collect import _write_profile

    y = np.arange(1.0, 10.0, 2.0)
    ones = np.ones_like(y)
    _write_profile(directory, y, 1 - y / 10, 0.6 * ones, 0.01 * ones, 1e-3 * ones, 1e-3 * ones,
                   {"inputs": {"seed": 1}})  # fmt: skip
    return directory / "profile.nc"


def test_a_couette_cell(tmp_path):
    pytest.importorskip("ngsolve")
    out = tmp_path / "cell.nc"
    assert main([*CELL, "--output", str(out)]) == 0
    check_cf(out, command="couette-cell")


@pytest.mark.slow
def test_the_ioos_compliance_checker_finds_no_cf_errors(tmp_path):
    """``compliance-checker --test cf:1.10`` (PyPI ``compliance-checker``, on PATH: it
    runs offline) reports no error on one file of each kind: every high-priority check
    passes (a float coordinate with xarray's default _FillValue fails one)."""
    checker = shutil.which("compliance-checker")
    if checker is None:
        pytest.skip("compliance-checker is not installed (pip install compliance-checker)")
    files = [tmp_path / f"{name}.nc" for name in ("profile", "sweep", "start_up", "cell")]
    assert main(["plane-shear", *CASE, "--slip", "1", "--output", str(files[0])]) == 0
    assert main(["sweep", *CASE, "--slip", "0.5:2:3", "--output", str(files[1])]) == 0
    assert main([*START_UP, "--output", str(files[2])]) == 0
    if importlib.util.find_spec("ngsolve") is not None:
        assert main([*CELL, "--output", str(files[3])]) == 0
    else:
        files.pop()
    dem = tmp_path / "dem"
    files.append(write_dem_profile(dem))
    for path in files:
        out = subprocess.run(
            [checker, "--test", "cf:1.10", "--criteria", "strict", "--format", "json",
             "--output", str(path.with_suffix(".json")), str(path)],
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        report = json.loads(path.with_suffix(".json").read_text())
        (result,) = report.values()
        high = result["high_priorities"]
        failed = [c for c in high if c["value"][0] < c["value"][1]]
        assert not failed, (path.name, failed, out.stderr)


def write_model_profile(path):
    """A profile (y, u, phi) of the model itself, as a fit or a comparison reads it."""
    case = PlaneShear(gap=40, slip=1.5, friction_ratio=0.4, wall_phi=0.56, mean_phi=0.585)
    y = np.linspace(1.0, 39.0, 20)
    fields = solve_steady(case).fields(y)
    columns = zip(y, fields["u"], fields["phi"], strict=True)
    rows = ["y,u,phi", *(f"{a:.17g},{b:.17g},{c:.17g}" for a, b, c in columns)]
    path.write_text("\n".join(rows) + "\n")
    return path


def check_provenance(record, command):
    """The provenance a JSON output opens with: version, command line, references."""
    assert record["source"] == f"dilatancy {__version__}"
    assert re.fullmatch(rf"{TIME}: dilatancy {command} .*", record["history"])
    assert "Dsouza" in record["references"]
    return record["inputs"]


def test_json_outputs_carry_the_version_the_command_and_every_input(tmp_path):
    """fit.json and comparison.json: the provenance, and every input held fixed by a fit,
    the defaults the command line did not give (ell, the closure's parameters) included."""
    profile = write_model_profile(tmp_path / "profile.csv")
    fit = tmp_path / "fit.json"
    given = ["--gap", "40", "--mean-phi", "0.585", "--wall-phi", "0.56", "--base-phi", "0.56"]
    free = ["--free", "slip,friction-ratio"]
    assert main(["fit", str(profile), *given, *free, "--output", str(fit)]) == 0
    report = json.loads(fit.read_text())
    inputs = check_provenance(report["provenance"], "fit")
    assert inputs["free"] == ["slip", "friction_ratio"] and inputs["flow"] == "plane-shear"
    assert inputs["slip"] == pytest.approx(1.5, rel=1e-6)  # free: its fitted value
    assert inputs["ell"] == 10.0 and inputs["phi_min"] == 0.5 and inputs["phi_max"] == 0.63
    assert report["fixed"]["ell"] == 10.0 and report["fixed"]["alpha"] == 4e-7
    assert "slip" not in report["fixed"] and report["fixed"]["gap"] == 40.0

    out = tmp_path / "models"
    args = ["compare", str(profile), "--gap", "40", "--wall-phi", "0.56"]
    args += ["--models", "dsouza-nott,constant-phi"]
    assert main([*args, "--output", str(out)]) == 0
    comparison = json.loads((out / "comparison.json").read_text())
    inputs = check_provenance(comparison["provenance"], "compare")
    assert inputs["models"] == ["dsouza-nott", "constant-phi"]
    for row in comparison["models"]:
        assert row["fixed"]["ell"] == 10.0 and row["fixed"]["phi_max"] == 0.63, row["model"]
        assert not set(row["free"]) & set(row["fixed"])
