"""The command line: output formats, case files, figures, and one-line errors."""

import os
import stat
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from dilatancy.cli import main

NO_GRAVITY = [
    "--gap",
    "40",
    "--slip",
    "1.65",
    "--friction-ratio",
    "0.33",
    "--wall-phi",
    "0.56",
    "--mean-phi",
    "0.585",
]
GRAVITY = [
    "--gap",
    "23",
    "--slip",
    "1.65",
    "--friction-ratio",
    "0.33",
    "--wall-phi",
    "0.59",
    "--gravity",
    "--normal-stress",
    "23",
]


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_plane_shear_csv_is_plain_with_full_precision(tmp_path, capsys):
    path = tmp_path / "p.csv"
    code, _, err = run(
        ["plane-shear", *NO_GRAVITY, "--points", "11", "--output", str(path)], capsys
    )
    assert code == 0, err
    lines = path.read_text().splitlines()
    assert lines[0].split(",")[:4] == ["y", "u", "phi", "p_c"]
    assert len(lines) == 12 and not any(line.startswith("#") for line in lines)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], np.linspace(0, 40, 11))
    # Full precision: values round-trip exactly through the text.
    from dilatancy import PlaneShear, solve_plane_shear

    sol = solve_plane_shear(
        PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.56, mean_phi=0.585)
    )
    np.testing.assert_array_equal(data[:, 1], sol.fields(np.linspace(0, 40, 11))["u"])


def test_gravity_base_at_and_rigid_region(tmp_path, capsys):
    path = tmp_path / "g.csv"
    code, _, err = run(
        ["plane-shear", *GRAVITY, "--base-at", "10", "--points", "24", "--output", str(path)],
        capsys,
    )
    assert code == 0, err
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    below = data[:, 0] >= 10
    np.testing.assert_allclose(data[below, 1], 0, atol=1e-12)
    np.testing.assert_allclose(data[below, 2], data[below, 2][0])
    assert data[0, 3] == pytest.approx(23.0)


def test_netcdf_output_carries_every_input(tmp_path, capsys):
    path = tmp_path / "p.nc"
    code, _, err = run(["plane-shear", *NO_GRAVITY, "--output", str(path)], capsys)
    assert code == 0, err
    with xr.open_dataset(path) as ds:
        assert ds.sizes["y"] == 201
        for key in (
            "gap",
            "ell",
            "slip",
            "friction_ratio",
            "wall_phi",
            "base_phi",
            "mean_phi",
            "mid_velocity",
            "gravity",
            "constant_phi",
            "alpha",
            "phi_min",
            "phi_max",
        ):
            assert key in ds.attrs, key
        assert ds.attrs["slip"] == 1.65 and ds.attrs["gravity"] == 0
        assert ds.attrs["phi_residual"] < 1e-9
        # CF: the scale u_w is not a UDUNITS unit, so it is in the long name
        assert ds["u"].attrs["units"] == "1"
        assert ds["u"].attrs["long_name"] == "streamwise velocity u_x over the wall speed u_w"


def test_case_file_with_command_line_override(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text(
        'gap = 40\nslip = 1.65\n"friction-ratio" = 0.33\n"wall-phi" = 0.56\n'
        '"mean_phi" = 0.585\npoints = 5\n'
    )
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(["plane-shear", "--case", str(case), "--output", str(a)], capsys)[0] == 0
    assert (
        run(["plane-shear", "--case", str(case), "--slip", "0.5", "--output", str(b)], capsys)[0]
        == 0
    )
    ua = np.loadtxt(a, delimiter=",", skiprows=1)[:, 1]
    ub = np.loadtxt(b, delimiter=",", skiprows=1)[:, 1]
    assert ua.size == 5 and ub[0] > ua[0]  # less slip at the moving wall


BAD = [
    (["--wall-phi", "0.7"], "--wall-phi must be in (0.5, 0.63)"),
    (["--mean-phi", "0.64"], "--mean-phi must be in"),
    (["--base-phi", "0.49", "--mid-velocity", "0.5"], "--base-phi must be in"),
    (["--phi-min", "0.6", "--phi-max", "0.55"], "--phi-min and --phi-max must satisfy"),
    (["--gap", "0"], "--gap must be > 0"),
    (["--ell", "-2"], "--ell must be > 0"),
    (["--slip", "-1"], "--slip must be >= 0"),
    (["--friction-ratio", "1.5"], "--friction-ratio must be in (0, 1]"),
    (["--friction-ratio", "0"], "--friction-ratio must be in (0, 1]"),
    (["--mid-velocity", "0.99"], "--mid-velocity must be in ["),
    (["--base-phi", "0.57"], "one-parameter family"),
    (["--points", "1"], "--points must be an integer in [2, 100000]"),
    (["--gap", "wide"], "argument --gap: invalid float value: 'wide'"),
    (["--gap", "nan"], "--gap must be a finite number"),
    (["--mean-phi", "0.6299", "--wall-phi", "0.5001"], "residual"),
]


@pytest.mark.parametrize("extra, message", BAD)
def test_bad_input_is_one_line(tmp_path, capsys, extra, message):
    code, _out, err = run(
        ["plane-shear", *NO_GRAVITY, *extra, "--output", str(tmp_path / "x.csv")], capsys
    )
    assert code != 0
    assert err.count("\n") == 1 and message in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--normal-stress", "-1"], "--normal-stress must be > 0"),
        (["--base-at", "30"], "--base-at must be in (0, 23]"),
        (["--base-at", "0"], "--base-at must be in (0, 23]"),
    ],
)
def test_bad_gravity_input_is_one_line(tmp_path, capsys, extra, message):
    code, _, err = run(
        ["plane-shear", *GRAVITY, *extra, "--output", str(tmp_path / "x.csv")], capsys
    )
    assert code != 0 and err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--slip", "1", "--friction-ratio", "0.3", "--mean-phi", "0.58", "--wall-phi", "0.56"],
            "missing required option --gap",
        ),
        (
            ["--gap", "40", "--slip", "1", "--friction-ratio", "0.3", "--wall-phi", "0.56"],
            "give one of --mean-phi",
        ),
        (
            [
                "--gap",
                "23",
                "--slip",
                "1",
                "--friction-ratio",
                "0.3",
                "--wall-phi",
                "0.56",
                "--gravity",
            ],
            "--normal-stress is required",
        ),
    ],
)
def test_missing_options(tmp_path, capsys, args, message):
    code, _, err = run(["plane-shear", *args, "--output", str(tmp_path / "x.csv")], capsys)
    assert code != 0 and err.count("\n") == 1 and message in err, err


def test_missing_output_and_bad_case_file(tmp_path, capsys):
    code, _, err = run(["plane-shear", *NO_GRAVITY], capsys)
    assert code == 2 and err.count("\n") == 1 and "--output" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("gap = 40\nspeed = 3\n")
    code, _, err = run(["plane-shear", "--case", str(bad), "--output", "x.csv"], capsys)
    assert code != 0 and "unknown option 'speed'" in err and err.count("\n") == 1


def test_console_script_error_has_no_traceback(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "dilatancy.cli",
            "plane-shear",
            *NO_GRAVITY,
            "--gap",
            "-3",
            "--output",
            str(tmp_path / "x.csv"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 1
    assert proc.stderr.strip() == "dilatancy: error: --gap must be > 0 (W in d_p), got -3.0"


def test_figures_command_writes_plots_and_data(tmp_path, capsys):
    code, _out, err = run(["figures", "--output", str(tmp_path), "--points", "41"], capsys)
    assert code == 0, err
    for name in ("figure2.png", "figure3.png", "annular.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    csvs = sorted(p.name for p in tmp_path.glob("*.csv"))
    assert csvs == [
        "annular_annulus.csv",
        "annular_annulus_constant_phi.csv",
        "figure2_dw_dp.csv",
        "figure2_dw_half_dp.csv",
        "figure2_dw_half_dp_constant_phi.csv",
        "figure2_fully_rough.csv",
        "figure3_base_at_W.csv",
        "figure3_base_at_ell.csv",
    ]
    data = np.loadtxt(tmp_path / "figure3_base_at_W.csv", delimiter=",", skiprows=1)
    assert data.shape == (41, 6) and data[0, 2] == pytest.approx(0.59)


def test_figures_override_of_wall_phi(tmp_path, capsys):
    code, _, err = run(
        ["figures", "--output", str(tmp_path), "--figure3-wall-phi", "0.6", "--points", "5"], capsys
    )
    assert code == 0, err
    data = np.loadtxt(tmp_path / "figure3_base_at_W.csv", delimiter=",", skiprows=1)
    assert data[0, 2] == pytest.approx(0.6)
    code, _, err = run(["figures", "--output", str(tmp_path), "--figure3-wall-phi", "0.65"], capsys)
    assert code != 0 and "--figure3-wall-phi must be in" in err


def test_importing_the_library_does_not_import_matplotlib():
    code = (
        "import sys, dilatancy, dilatancy.cli, dilatancy.figures; "
        "print('matplotlib' in sys.modules)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "False"


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_outputs_respect_the_umask(tmp_path, umask, mode):
    """Files are written through a private temporary file, but end with the mode a plain
    open() gives under the umask, like any Unix tool's output."""
    from dilatancy.io import write_json

    old = os.umask(umask)
    try:
        path = write_json({"a": 1}, tmp_path / "out.json")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == mode
