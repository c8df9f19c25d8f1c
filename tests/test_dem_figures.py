"""DEM profiles beside the model fitted to them (``dilatancy figures --dem-figure2/3``):
the fit is the verdict's (docs/validation.md, the committed fits.json of each run)."""

import json
from pathlib import Path

import pytest

from dilatancy.cli import main
from dilatancy.dem.figures import write_dem_figures
from dilatancy.dem.lammps import DemError
from dilatancy.dem.model_fit import fit_options, read_run

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"


def committed_fit(run: str, model: str) -> dict:
    fits = json.loads((DATA / run / "fits.json").read_text())["fits"]
    return next(f for f in fits if f["model"] == model)


def test_the_figure_fits_are_the_committed_fits_of_the_verdict(tmp_path):
    """The gravity run of figure 3: the fits with ell = 10 and ell free give the numbers
    committed in docs/data/ps_gravity/fits.json (made by docs/validation/analyse.py)."""
    lines = []
    written = write_dem_figures(tmp_path, {"figure3": [DATA / "ps_gravity"]}, 51, lines.append)
    assert [p.name for p in written] == [
        "figure3_dem_ps_gravity.png",
        "figure3_dem_ps_gravity.json",
    ]
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(lines) == 2 and "ell = 10" in lines[0]
    fits = json.loads(written[1].read_text())["fits"]
    for key, model in (("ell = 10", "calibrated, ell = 10"), ("ell free", "calibrated, ell free")):
        committed = committed_fit("ps_gravity", model)
        assert fits[key]["chi2"] == pytest.approx(committed["chi2"], rel=1e-6)
        for name, value in committed["values"].items():
            assert fits[key][name]["value"] == pytest.approx(value, rel=1e-5, abs=1e-9), name


def test_the_fit_options_are_those_of_the_verdict():
    """Without gravity: the measured gap and mean phi given, the walls and the member free;
    the starting wall phi's are the end bins moved inside the closure's domain."""
    run = read_run(DATA / "ps_dw1")
    options, free = fit_options(run)
    assert free == ["slip", "friction_ratio", "wall_phi", "base_phi", "mid_velocity"]
    assert options["mean_phi"] == run.summary["mean_phi_measured"]
    assert options["gap"] == run.summary["gap"] == 40.0
    assert options["wall_phi"] > run.profile["phi"][0]  # the first bin is below phi_min


def test_a_directory_that_is_no_run_and_a_run_of_the_other_figure_are_refused(tmp_path, capsys):
    with pytest.raises(DemError, match=r"lacks profile\.csv, summary\.json, closure\.toml"):
        read_run(tmp_path)
    out = tmp_path / "out"
    assert main(["figures", "--output", str(out), "--dem-figure2", str(DATA / "ps_gravity")]) == 1
    err = capsys.readouterr().err
    assert "figure2 is plane shear without gravity" in err and len(err.splitlines()) == 1
    assert main(["figures", "--output", str(out), "--dem-figure3", str(tmp_path)]) == 1
    assert "lacks profile.csv" in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())  # refused before any work
