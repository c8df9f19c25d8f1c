"""Figures: the format follows the suffix, the moving wall is on top of every profile
plot, curves are told apart (legends, markers where curves coincide, failed models named),
axes carry units without offset notation; ``dilatancy plot`` draws every kind of file."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from dilatancy.cli import main
from dilatancy.errors import ParameterError

pytest.importorskip("matplotlib")

from dilatancy import plotting
from dilatancy.plot_files import plot_file, read_plot_file

#: The first bytes of each format.
MAGIC = {".png": b"\x89PNG\r\n\x1a\n", ".pdf": b"%PDF-", ".svg": b"<?xml"}

#: A plane-shear case of the command line (figure 2, d_w = d_p).
CASE = ["--gap", "40", "--mean-phi", "0.585", "--wall-phi", "0.56", "--friction-ratio", "0.33"]

#: A short start-up from rest.
START_UP = [
    *["start-up", "--gap", "20", "--slip", "1", "--friction-ratio", "0.5"],
    *["--initial-phi", "0.585", "--wall-phi", "0.57", "--strain", "0.5", "--nodes", "16"],
    *["--outputs", "4", "--points", "21"],
]


def _texts(legend):
    return [t.get_text() for t in legend.get_texts()]


@pytest.mark.parametrize("suffix", [".png", ".pdf", ".svg", ".PDF"])
def test_the_format_follows_the_suffix(tmp_path, suffix):
    from matplotlib.figure import Figure

    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    path = plotting.save_figure(fig, tmp_path / f"f{suffix}")
    assert path.read_bytes()[: len(MAGIC[suffix.lower()])] == MAGIC[suffix.lower()]


def test_an_unknown_figure_suffix_is_refused_and_nothing_written(tmp_path):
    from matplotlib.figure import Figure

    message = r"--plot .*f\.jpg: unknown format '\.jpg'; use one of \.png, \.pdf, \.svg$"
    with pytest.raises(ParameterError, match=message):
        plotting.save_figure(Figure(), tmp_path / "f.jpg", "--plot")
    assert list(tmp_path.iterdir()) == []


def test_start_up_figure_in_the_format_of_its_suffix(tmp_path, capsys):
    for suffix in (".pdf", ".svg"):
        figure = tmp_path / f"s{suffix}"
        args = [*START_UP, "--output", str(tmp_path / "s.nc"), "--figure", str(figure)]
        assert main(args) == 0, capsys.readouterr().err
        assert figure.read_bytes()[: len(MAGIC[suffix])] == MAGIC[suffix]
    # An unknown suffix is refused before the integration: no NetCDF either.
    out = tmp_path / "t.nc"
    assert main([*START_UP, "--output", str(out), "--figure", str(tmp_path / "s.jpg")]) == 1
    err = capsys.readouterr().err
    assert "--figure" in err and "'.jpg'" in err and ".png, .pdf, .svg" in err
    assert not out.exists()


def test_fit_plot_takes_svg_and_pdf(tmp_path, capsys):
    y = np.linspace(0.5, 39.5, 20)
    profile = tmp_path / "dem.csv"
    profile.write_text("y,u\n" + "".join(f"{a},{1 - a / 40}\n" for a in y))
    for suffix in (".svg", ".pdf"):
        plot = tmp_path / f"fit{suffix}"
        args = ["fit", str(profile), *CASE, "--slip", "1", "--free", "slip"]
        assert main([*args, "--output", str(tmp_path / "fit.json"), "--plot", str(plot)]) == 0
        assert plot.read_bytes()[: len(MAGIC[suffix])] == MAGIC[suffix]
    capsys.readouterr()
    assert main([*args, "--output", str(tmp_path / "g.json"), "--plot", "g.tiff"]) == 1
    assert "--plot g.tiff: unknown format '.tiff'" in capsys.readouterr().err
    assert not (tmp_path / "g.json").exists()


def test_figures_and_compare_take_the_format_of_their_figures(tmp_path, capsys):
    out = tmp_path / "figures"
    assert main(["figures", "--output", str(out), "--points", "5", "--format", "svg"]) == 0
    for name in ("figure2", "figure3", "annular"):
        assert (out / f"{name}.svg").read_bytes()[:5] == MAGIC[".svg"]
    assert not list(out.glob("*.png"))
    y = np.linspace(0.5, 39.5, 20)
    profile = tmp_path / "dem.csv"
    profile.write_text("y,u,phi\n" + "".join(f"{a},{1 - a / 40},0.58\n" for a in y))
    args = ["compare", str(profile), "--gap", "40", "--models", "constant-phi"]
    assert main([*args, "--output", str(tmp_path / "cmp"), "--format", "PDF"]) == 0
    assert (tmp_path / "cmp" / "comparison.pdf").read_bytes()[:5] == MAGIC[".pdf"]
    assert not (tmp_path / "cmp" / "comparison.png").exists()
    assert "comparison.csv, .json, .md, .pdf" in capsys.readouterr().out


@pytest.mark.parametrize(
    "command",
    [
        ["figures", "--points", "5"],
        ["compare", "missing.csv", "--gap", "40", "--models", "constant-phi"],
    ],
)
def test_an_unknown_figure_format_is_refused_before_any_work(tmp_path, capsys, command):
    out = tmp_path / "out"
    assert main([*command, "--output", str(out), "--format", "jpg"]) == 1
    err = capsys.readouterr().err
    assert err == "dilatancy: error: --format 'jpg': unknown format; use one of png, pdf, svg\n"
    assert not out.exists()  # nothing solved, read or written


def test_the_library_names_the_figure_format_it_refuses(tmp_path):
    from dilatancy.compare import comparison_files
    from dilatancy.dem.figures import dem_figure_files
    from dilatancy.figures import figure_files, write_figures

    assert comparison_files("svg")[-1] == "comparison.svg"
    assert dem_figure_files({"figure2": ["runs/a"]}, "pdf") == [
        "figure2_dem_a.pdf",
        "figure2_dem_a.json",
    ]
    assert "figure3.png" in figure_files()
    message = r"^figure_format 'tiff': unknown format; use one of png, pdf, svg$"
    for call in (
        lambda: comparison_files("tiff"),
        lambda: write_figures(tmp_path, points=5, figure_format="tiff"),
    ):
        with pytest.raises(ParameterError, match=message):
            call()
    assert list(tmp_path.iterdir()) == []


def test_value_with_error_keeps_the_digits_the_error_allows():
    assert plotting.value_with_error(1.23456, 0.0234) == "1.235 ± 0.023"
    assert plotting.value_with_error(0.00693, 0.38) == "0.01 ± 0.38"
    assert plotting.value_with_error(55.1537, 30.2) == "55 ± 30"
    assert plotting.value_with_error(1234.0, 560.0) == "1230 ± 560"
    assert plotting.value_with_error(0.80909, 0.000321) == "0.80909 ± 0.00032"
    assert plotting.value_with_error(0.123456, float("nan")) == "0.123"
    assert plotting.value_with_error(0.123456, None) == "0.123"


def test_fit_subtitle_rounds_each_value_to_its_error():
    result = SimpleNamespace(
        values={"slip": 55.1537, "friction_ratio": 0.4, "wall_phi": 0.80909},
        stderr={"slip": 30.2, "friction_ratio": 0.0, "wall_phi": 0.000321},
        at_bound=["friction_ratio"],
        chi2=44470.0,
        dof=47,
    )
    assert plotting.fit_subtitle(result) == (
        r"$K$ = 55 ± 30, $\mu_w/\mu$ = 0.4 (at its bound), $\phi_0$ = 0.80909 ± 0.00032; "
        r"$\chi^2$/dof = 4.45e+04/47"
    )


def test_profiles_plane_and_annular_have_the_moving_wall_on_top(figure2):
    from dilatancy.figures import LABELS
    from dilatancy.presets import annular_cases
    from dilatancy.simulation import solve_steady

    plane = {k: s.to_dataset(41) for k, s in figure2.items()}
    fig = plotting.plot_profiles(plane, LABELS, "figure 2")
    ax_phi, ax_u = fig.axes
    top, bottom = ax_phi.get_ylim()
    assert bottom < 0.5 and top > 39.5  # inverted: the moving wall y = 0 on top
    assert ax_phi.get_xlabel() == r"solid fraction $\phi$"
    assert ax_u.get_xlabel() == r"velocity $u_x/u_w$"
    assert ax_phi.get_ylabel() == r"$y/d_p$ (from the moving wall)"
    # One legend, below both panels, with every curve.
    assert _texts(fig.legends[0]) == [LABELS[k] for k in plane]
    # In (a), the fully rough wall's phi is that of d_w = d_p: drawn with markers and named.
    lines = {line.get_label(): line for line in ax_phi.get_lines()}
    assert lines[LABELS["fully_rough"]].get_marker() not in ("None", "", None)
    assert lines[LABELS["dw_dp"]].get_marker() in ("None", "", None)
    note = ax_phi.get_title(loc="right").replace("\n", " ")  # wrapped to the panel
    assert LABELS["fully_rough"] in note and LABELS["dw_dp"] in note
    assert ax_u.get_title(loc="right") == ""  # the velocities differ: no note
    annulus = {k: solve_steady(c).to_dataset(41) for k, c in annular_cases(0.56).items()}
    fig = plotting.plot_profiles(annulus, LABELS, "annulus", coordinate="r")
    ax_phi, ax_u = fig.axes
    top, bottom = ax_phi.get_ylim()
    assert bottom <= 20 and top >= 60  # inverted: the inner (moving) wall on top
    assert ax_u.get_xlabel() == r"velocity $u_\theta/u_w$"


def test_a_start_up_figure_is_drawn_as_the_steady_ones(tmp_path, capsys):
    import xarray as xr

    out = tmp_path / "s.nc"
    args = ["start-up", "--gap", "23", "--slip", "1.65", "--friction-ratio", "0.33"]
    args += ["--initial-phi", "hydrostatic", "--wall-phi", "0.59", "--gravity"]
    args += ["--normal-stress", "23", "--strain", "0.5", "--outputs", "4", "--points", "21"]
    assert main([*args, "--output", str(out)]) == 0, capsys.readouterr().err
    fig = plotting.plot_start_up(xr.load_dataset(out))
    ax_phi, ax_u, ax_gap = fig.axes
    assert ax_phi.get_ylim()[0] > ax_phi.get_ylim()[1]  # y vertical, moving wall on top
    assert ax_phi.get_ylabel() == r"$y/d_p$ (from the moving wall)"
    assert ax_u.get_xlabel() == r"velocity $u_x/u_w$"
    assert _texts(ax_phi.get_legend())[0] == "strain 0"
    # Parameters in the title; the gap is fixed by gravity to rounding: drawn flat with
    # plain tick labels (no offset notation such as 1e-7+2.3e1).
    title = fig._suptitle.get_text()
    assert r"$W_0=23$" in title and r"$K=1.65$" in title and "gravity" in title
    formatter = ax_gap.yaxis.get_major_formatter()
    assert formatter.get_useOffset() is False
    low, high = ax_gap.get_ylim()
    assert high - low >= 1e-3 * 23


def _ok_model(y, u, phi):
    return {"y": y, "u": u, "phi": phi}


def test_comparison_names_failed_models_and_marks_coinciding_ones():
    y = np.linspace(0.5, 39.5, 20)
    data = {"y": y, "u": 1 - y / 40, "phi": np.full(20, 0.6), "u_err": np.full(20, 0.01)}
    line = _ok_model(y, 1 - y / 40, np.full(20, 0.6))
    models = {"ngf": line, "bouzid": dict(line), "dsouza-nott": None, "local": {**line, "u": y}}
    fig = plotting.plot_comparison(data, models, "cmp")
    ax_phi, ax_u = fig.axes
    assert _texts(fig.legends[0]) == ["DEM", "ngf", "bouzid", "dsouza-nott: fit failed", "local"]
    assert "bouzid = ngf" in ax_u.get_title(loc="right").replace("\n", " ")
    assert ax_phi.get_ylim()[0] > ax_phi.get_ylim()[1]
    models = {k: v and {**v, "r": y} for k, v in models.items()}
    fig = plotting.plot_comparison({**data, "r": y}, models, "cmp", coordinate="r", dimension=2)
    assert fig.axes[0].get_xlabel() == r"area fraction $\phi$"
    assert fig.axes[1].get_xlabel() == r"velocity $u_\theta/u_w$"


def test_fit_figure_puts_phi_first_and_the_wall_on_top():
    y = np.linspace(15.5, 39.5, 13)
    data = {"r": y, "u": 1 / y, "phi": np.full(13, 0.8), "u_err": np.full(13, 0.01)}
    fig = plotting.plot_fit(data, dict(data), "p.csv", "r", subtitle="$K$ = 1 ± 0.1", dimension=2)
    ax_phi, ax_u = fig.axes
    assert ax_phi.get_xlabel() == r"area fraction $\phi$"
    assert ax_u.get_xlabel() == r"velocity $u_\theta/u_w$"
    assert ax_phi.get_ylim()[0] > ax_phi.get_ylim()[1]
    assert fig._suptitle.get_text() == "p.csv\n$K$ = 1 ± 0.1"
    assert _texts(ax_u.get_legend()) == ["data", "fit"]


def test_calibration_marks_the_chosen_closure_and_draws_fits_over_the_data():
    from dilatancy.rheology.closures import NottJackson1992

    closure = NottJackson1992()
    fit = SimpleNamespace(closure=lambda: closure, chi2=1.5, dof=2)
    pressures = [0.1, 1.0, 10.0]
    cases = [
        {
            "pressure_yy": p,
            "phi": 0.59,
            "phi_err": 1e-3,
            "mu": 0.36,
            "mu_err": 0.01,
            "inertia_number": i,
            "inertia_number_measured": i,
        }
        for p in pressures
        for i in (1e-3, 1e-2)
    ]
    points = [{"pressure": p, "phi": 0.59, "phi_err": 1e-3} for p in pressures]
    friction = SimpleNamespace(intercept=0.36, slope=0.4)
    fig = plotting.plot_calibration(
        cases, points, {"power-law": fit, "threshold": fit}, friction, chosen="threshold"
    )
    ax_phi, ax_mu = fig.axes
    labels = _texts(ax_phi.get_legend())
    assert r"threshold (chosen): $\chi^2$/dof = 1.5/2" in labels
    assert r"power-law: $\chi^2$/dof = 1.5/2" in labels
    assert "p_w" in ax_phi.get_xlabel() and "$" in ax_phi.get_xlabel()
    for line in ax_phi.get_lines():
        x = np.asarray(line.get_xdata(), float)
        if x.size > 10:  # a fitted closure: over the measured pressures only
            assert x.min() == pytest.approx(0.1) and x.max() == pytest.approx(10.0)
    ticks = [t for t in ax_phi.get_xticks() if 0.1 <= t <= 10]
    assert len(ticks) >= 5  # 0.1, 0.2, 0.5, 1, 2, 5, 10: readable, not one label
    law = np.asarray(ax_mu.get_lines()[0].get_xdata(), float)  # over the measured I only
    assert law.min() == pytest.approx(1e-3) and law.max() == pytest.approx(1e-2)


# dilatancy plot -----------------------------------------------------------------------


def test_plot_draws_a_model_profile_and_a_dem_profile_of_discs(tmp_path, capsys):
    profile = tmp_path / "p.csv"
    assert main(["plane-shear", *CASE, "--slip", "1", "--output", str(profile)]) == 0
    assert main(["plot", str(profile)]) == 0, capsys.readouterr().err
    assert (tmp_path / "p.png").read_bytes()[:8] == MAGIC[".png"]
    assert "(profile)" in capsys.readouterr().out
    fig = plot_file(read_plot_file(profile))
    assert [ax.get_xlabel() for ax in fig.axes][:2] == [
        r"solid fraction $\phi$",
        r"velocity $u_x/u_w$",
    ]
    assert fig.axes[0].get_ylim()[0] > fig.axes[0].get_ylim()[1]
    netcdf = tmp_path / "p.nc"
    assert main(["plane-shear", *CASE, "--slip", "1", "--output", str(netcdf)]) == 0
    assert main(["plot", str(netcdf), "--output", str(tmp_path / "n.svg")]) == 0
    assert (tmp_path / "n.svg").read_bytes()[:5] == MAGIC[".svg"]
    # A DEM annulus of discs: its summary.json says so.
    run = tmp_path / "run"
    run.mkdir()
    r = np.arange(15.5, 40.0, 1.0)
    rows = "".join(f"{a},{15 / a},0.82,0.01,0.002\n" for a in r)
    (run / "profile.csv").write_text("r,u,phi,u_err,phi_err\n" + rows)
    (run / "summary.json").write_text(json.dumps({"dimension": 2}))
    fig = plot_file(read_plot_file(run / "profile.csv"))
    assert fig.axes[0].get_xlabel() == r"area fraction $\phi$"
    assert fig.axes[1].get_xlabel() == r"velocity $u_\theta/u_w$"
    # The profile.nc of a DEM run has the dimension in its attributes.
    from dilatancy.dem.collect import _write_profile

    ones = np.ones_like(r)
    summary = {"dimension": 2, "inputs": {}}
    _write_profile(tmp_path / "nc", r, 15 / r, 0.82 * ones, 0.01 * ones, 2e-3 * ones, ones, summary,
                   coordinate="r")  # fmt: skip
    item = read_plot_file(tmp_path / "nc" / "profile.nc")
    assert (item.kind, item.coordinate, item.dimension) == ("profile", "r", 2)
    assert plot_file(item).axes[0].get_xlabel() == r"area fraction $\phi$"


def test_plot_draws_sweeps_of_one_and_two_parameters(tmp_path, capsys):
    two, one = tmp_path / "two.nc", tmp_path / "one.csv"
    base = ["sweep", *CASE, "--slip", "0.5:2:3"]
    assert main([*base, "--ell", "5,10", "--output", str(two)]) == 0
    assert main([*base, "--output", str(one)]) == 0
    capsys.readouterr()
    item = read_plot_file(two)
    swept, _, status = item.data
    assert sorted(swept) == ["ell", "slip"]
    assert status.shape == tuple(len(v) for v in swept.values())
    labels = {"slip": "slip $K$", "ell": r"ell $\ell/d_p$"}
    fig = plot_file(item)
    first, second = swept  # the rows and the columns of each map
    assert (fig.axes[0].get_ylabel(), fig.axes[0].get_xlabel()) == (
        labels[first],
        labels[second],
    )
    item = read_plot_file(one)
    assert list(item.data[0]) == ["slip"] and item.data[2].shape == (3,)
    assert main(["plot", str(one), "--output", str(tmp_path / "one.pdf")]) == 0
    assert (tmp_path / "one.pdf").read_bytes()[:5] == MAGIC[".pdf"]
    # The CSV (long format) comes back on the grid of the NetCDF.
    again = tmp_path / "two.csv"
    assert main([*base, "--ell", "5,10", "--output", str(again)]) == 0
    back = read_plot_file(again).data[1]
    for name, values in read_plot_file(two).data[1].items():
        np.testing.assert_array_equal(back[name], values)


def test_plot_draws_a_start_up(tmp_path, capsys):
    out = tmp_path / "s.nc"
    assert main([*START_UP, "--output", str(out)]) == 0
    assert main(["plot", str(out)]) == 0, capsys.readouterr().err
    assert "(start-up)" in capsys.readouterr().out
    assert (tmp_path / "s.png").read_bytes()[:8] == MAGIC[".png"]


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("x.txt", "y,u\n1,2\n", "unknown format '.txt'; dilatancy plot reads .nc or .csv"),
        ("x.csv", "a,b\n1,2\n", "its columns (a, b) are none of these"),
        ("x.csv", "", "not a CSV file dilatancy writes (the file is empty)"),
        ("x.nc", "not netcdf", "not a NetCDF file that can be read"),
        ("missing.csv", None, "no such file"),
    ],
)
def test_plot_refuses_other_files_in_one_line(tmp_path, capsys, name, content, message):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    assert main(["plot", str(path), "--output", str(tmp_path / "f.png")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "f.png").exists()


def test_plot_refuses_an_unknown_figure_suffix_before_reading(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "missing.nc"), "--output", "f.gif"]) == 1
    assert "--output f.gif: unknown format '.gif'" in capsys.readouterr().err


def test_plot_refuses_a_sweep_of_three_parameters(tmp_path, capsys):
    out = tmp_path / "three.nc"
    args = ["sweep", *CASE, "--slip", "1,2", "--ell", "5,10", "--friction-ratio", "0.3,0.4"]
    assert main([*args, "--output", str(out)]) == 0
    assert main(["plot", str(out)]) == 1
    err = capsys.readouterr().err
    assert "a sweep of one or two parameters can be drawn, this one sweeps 3" in err


def test_a_sweep_map_tells_a_failed_case_from_a_value_that_does_not_apply():
    """Grey is a failed case; a NaN of a case that solved (the decay length where the rate
    never falls to 1/e in the gap) stays blank and the panel's title says so."""
    from dilatancy.plotting import plot_sweep

    swept = {"slip": np.array([0.5, 1.0]), "friction_ratio": np.array([0.1, 0.9])}
    decay = np.array([[2.5, np.nan], [2.6, np.nan]])
    status = np.array([[0, 0], [1, 0]])
    decay[1, 0] = np.nan  # the failed case has no value either
    fig = plot_sweep(swept, {"shear_decay_length": decay}, status, "s")
    ax = fig.axes[0]
    assert ax.get_title().endswith("(blank: not defined)")
    grey = ax.collections[1].get_array()  # the overlay of failed cases
    assert np.ma.count(grey) == 1
    assert fig.get_suptitle() == "s; 1 failed case(s) (grey)"
    fig = plot_sweep(swept, {"shear_decay_length": decay}, np.zeros((2, 2), int), "s")
    assert len(fig.axes[0].collections) == 1  # no failed case: no overlay


def test_a_sweep_map_of_a_constant_quantity_is_one_colour_that_states_its_value():
    """phi at the wall when it is an input: the same in every case to rounding, drawn as
    one colour with the value written on it, not as a colour bar of rounding noise."""
    from dilatancy.plotting import plot_sweep

    swept = {"slip": np.array([0.5, 1.0, 2.0]), "friction_ratio": np.array([0.1, 0.3])}
    rounding = 1e-13 * np.arange(6.0).reshape(3, 2)
    quantities = {
        "phi_wall": 0.56 * (1 + rounding),
        "phi_centre": 0.5912 * (1 + 1e-6 * np.arange(6.0).reshape(3, 2)),  # varies, a little
        "slip_moving_wall": np.array([[0.06, 0.05], [0.1, 0.08], [0.17, 0.14]]),
    }
    fig = plot_sweep(swept, quantities, np.zeros((3, 2), int), "s")
    constant, small, varying = fig.axes[: len(quantities)]
    assert constant.collections[0].colorbar is None
    assert [t.get_text() for t in constant.texts] == ["0.56 in every case"]
    assert len(set(constant.collections[0].get_cmap().colors)) == 1
    for ax in (small, varying):
        assert ax.collections[0].colorbar is not None and not ax.texts
    # A failed case: grey, and the value is that of the cases that solved.
    status = np.zeros((3, 2), int)
    status[0, 1] = 1
    values = quantities["phi_wall"].copy()
    values[0, 1] = np.nan
    ax = plot_sweep(swept, {"phi_wall": values}, status, "s").axes[0]
    assert [t.get_text() for t in ax.texts] == ["0.56 in every case solved"]
    assert np.ma.count(ax.collections[1].get_array()) == 1  # the grey overlay
    # One swept parameter: the flat line's value is written on its panel; a varying one
    # has no such text.
    line = {"slip": swept["slip"]}
    fig = plot_sweep(line, {"phi_wall": quantities["phi_wall"][:, 0],
                            "slip_moving_wall": quantities["slip_moving_wall"][:, 0]},
                     np.zeros(3, int), "s")  # fmt: skip
    assert [t.get_text() for t in fig.axes[0].texts] == ["0.56 in every case"]
    assert not fig.axes[1].texts


def test_a_sweep_map_has_its_ticks_at_the_swept_values():
    from dilatancy.plotting import plot_sweep

    slip = np.linspace(0.1, 3.0, 13)  # more values than ticks: every second one
    swept = {"slip": slip, "friction_ratio": np.array([0.1, 0.3, 0.5])}
    values = np.add.outer(slip, swept["friction_ratio"])
    ax = plot_sweep(swept, {"slip_moving_wall": values}, np.zeros(values.shape, int), "s").axes[0]
    np.testing.assert_array_equal(ax.get_xticks(), [0.1, 0.3, 0.5])  # the cells' centres
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.1", "0.3", "0.5"]
    np.testing.assert_array_equal(ax.get_yticks(), slip[::2])
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels[:3] == ["0.1", "0.5833", "1.067"] and labels[-1] == "3"
