"""A run's result in a notebook: its short repr, pandas tables, the xarray Dataset with units,
fields.nc, and a run folder read back by tipcli.open (tipcli.output.results, tipcli.output.fields)."""
from __future__ import annotations

import builtins
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import tipcli
from tipcli.output.results import ResultsError

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
QUICK = {"stop.t_end": 0.05, "numerics.points": 21}


@pytest.fixture(scope="module")
def fucus():
    return tipcli.simulate(SCEN / "fucus.toml", set=QUICK)


@pytest.fixture(scope="module")
def physical():
    """A scenario in physical units (um, MPa, min): the units the Dataset must carry."""
    return tipcli.simulate(SCEN / "root-hair.toml", set={"stop.t_end": 0.02, "numerics.points": 21})


def test_the_repr_is_short_and_says_what_ran_how_it_ended_and_where_it_went(fucus, tmp_path):
    text = repr(fucus)
    assert len(text) < 1000
    assert "fucus" in text and fucus.status in text and fucus.stop_reason in text
    assert "not written" in text
    assert f"tip speed: {fucus.tip_speed:.4g}" in text
    html = fucus._repr_html_()
    assert html.startswith("<table>") and "<th" in html and fucus.status in html and len(html) < 3000
    written = fucus.write(tmp_path / "run", plots=False)
    assert str(written) in repr(fucus)


def test_the_repr_carries_the_units_of_a_physical_run(physical):
    text = repr(physical)
    assert len(text) < 1000 and "um/min" in text and " min" in text


def test_a_scenario_repr_is_one_short_line():
    sc = tipcli.load(SCEN / "fucus.toml", set={"stop.t_end": 0.5})
    text = repr(sc)
    assert len(text) < 1000 and "\n" not in text
    assert "'fucus'" in text and "stop.t_end=0.5" in text and str(sc.numerics.points) in text


def test_to_dataframe_gives_the_tables_with_their_units(fucus):
    pd = pytest.importorskip("pandas")
    hist = fucus.to_dataframe()
    assert isinstance(hist, pd.DataFrame) and list(hist.columns) == list(fucus.history)
    assert np.array_equal(hist["t"].to_numpy(), fucus.history["t"])
    prof = fucus.to_dataframe("profile")
    assert len(prof) == 21 and np.array_equal(prof["kappa_s"].to_numpy(), fucus.profile["kappa_s"])
    assert prof.attrs["units"]["kappa_s"] == fucus.summary["columns"]["profile.csv"]["kappa_s"]
    outline = fucus.to_dataframe("outline")
    assert list(outline.columns) == ["t", "index", "r", "z"] and outline.attrs["units"]["r"] == "1"
    last = fucus.outlines[-1]
    final = outline[outline["t"] == last[0]]
    assert np.array_equal(final["r"].to_numpy(), last[1]) and final["index"].tolist() == list(range(len(last[1])))
    with pytest.raises(ValueError, match="known: history, profile, outline"):
        fucus.to_dataframe("outlines")


def test_without_pandas_or_xarray_the_error_names_the_extra(fucus, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match=r'pip install "tipcli\[xarray\]"'):
        fucus.to_dataframe()
    with pytest.raises(ImportError, match=r"xarray is not installed"):
        fucus.to_xarray()


def test_to_xarray_has_the_fields_over_time_on_t_s_the_profile_on_s_the_history_on_step(physical):
    pytest.importorskip("xarray")
    ds = physical.to_xarray()
    cols = physical.summary["columns"]
    fields = physical.fields
    assert physical.built.scenario.output.fields == ("kappa_s", "extensibility")  # the default
    assert ds["kappa_s"].dims == ("t", "s") and ds["extensibility"].dims == ("t", "s")
    assert ds["sigma_s"].dims == ("s",) and ds["tip_speed"].dims == ("step",)
    assert np.array_equal(ds["s"].values, physical.profile["s"])
    assert np.array_equal(ds["sigma_s"].values, physical.profile["sigma_s"])
    assert np.array_equal(ds["kappa_s"].values, fields["kappa_s"])
    assert np.array_equal(ds["kappa_s"].values[-1], physical.profile["kappa_s"])  # the last record: the final state
    assert np.array_equal(ds["t"].values, fields["t"]) and ds["t"].values[-1] == physical.history["t"][-1]
    assert np.array_equal(ds["tip_z"].values, physical.history["tip_z"])
    assert np.array_equal(ds["t_step"].values, physical.history["t"])
    for name in list(ds.data_vars) + list(ds.coords):
        if name in ("t", "arc_length"):
            table, column = "fields.csv", {"t": "t", "arc_length": "s"}[name]
        elif name == "t_step":
            table, column = "history.csv", "t"
        else:
            table = "history.csv" if ds[name].dims == ("step",) else "profile.csv"
            column = name
        assert ds[name].attrs["units"] == cols[table][column], name
        assert ds[name].attrs["long_name"] and ds[name].attrs["long_name"] != name, name
    assert ds["kappa_s"].attrs["units"] == "1/um" and ds["sigma_s"].attrs["units"] == "MPa"
    assert ds["extensibility"].attrs["units"] == "1/(MPa min)"
    assert ds["t"].attrs["units"] == "min" and ds["tip_speed"].attrs["units"] == "um/min"
    assert ds.attrs["status"] == physical.status and ds.attrs["Conventions"].startswith("CF")
    assert json.loads(ds.attrs["scenario"])["name"] == physical.summary["scenario"]["name"]
    assert json.loads(ds.attrs["provenance"]) == json.loads(json.dumps(physical.summary["provenance"]))


def test_write_adds_fields_nc_that_xarray_opens_with_units_and_scenario(physical, tmp_path, monkeypatch):
    xr = pytest.importorskip("xarray")
    for lib in ("netCDF4", "h5netcdf"):  # as after a plain pip install xarray: SciPy's NetCDF 3 only
        monkeypatch.setitem(sys.modules, lib, None)
    folder = physical.write(tmp_path / "root", plots=False)
    path = folder / "fields.nc"
    assert path.read_bytes()[:3] == b"CDF"  # NetCDF 3 (SciPy's writer)
    with xr.open_dataset(path) as ds:  # the engine xarray picks itself
        assert np.array_equal(ds["kappa_s"].values, physical.fields["kappa_s"])
        assert np.array_equal(ds["sigma_s"].values, physical.profile["sigma_s"])
        assert np.array_equal(ds["t_step"].values, physical.history["t"])
        assert ds["sigma_theta"].attrs["units"] == "MPa"
        assert ds["sigma_theta"].attrs["long_name"] == "circumferential wall stress"
        assert json.loads(ds.attrs["scenario"]) == json.loads((folder / "scenario.json").read_text())
    with xr.open_dataset(path, engine="scipy") as ds:
        xr.testing.assert_identical(ds.load(), physical.to_xarray())


def test_open_reads_a_run_folder_back_into_the_same_result(physical, tmp_path):
    xr = pytest.importorskip("xarray")
    folder = tipcli.simulate(SCEN / "root-hair.toml", set={"stop.t_end": 0.02, "numerics.points": 21},
                             out=tmp_path / "api", plots=False).written
    again = tipcli.open(folder)
    assert isinstance(again, tipcli.Result)
    assert (again.status, again.stop_reason, again.scheme) == (physical.status, physical.stop_reason, physical.scheme)
    assert again.units == physical.units and list(again.history) == list(physical.history)
    assert again.tip_speed == pytest.approx(physical.tip_speed, rel=1e-12)
    assert len(again.outlines) == len({t for t, _, _ in physical.outlines})
    assert np.allclose(again.outlines[-1][1], physical.outlines[-1][1], rtol=1e-9)
    from tipcli.output.columns import read_rows  # the outline table is outline.csv's rows (xarray brings pandas)

    rows = read_rows(folder / "outline.csv")[0]
    table = physical.to_dataframe("outline")
    assert len(table) == len(rows) and np.allclose(table["z"], [float(r["z"]) for r in rows], rtol=1e-9)
    assert len(repr(again)) < 1000 and str(folder) in repr(again)
    written = physical.write(tmp_path / "written", plots=False)
    xr.testing.assert_identical(tipcli.open(written).to_xarray(), physical.to_xarray())


def test_open_without_fields_nc_reads_the_csv_files_to_their_ten_digits(physical, tmp_path):
    xr = pytest.importorskip("xarray")
    folder = physical.write(tmp_path / "run", plots=False)
    (folder / "fields.nc").unlink()
    again = tipcli.open(folder)
    xr.testing.assert_allclose(again.to_xarray(), physical.to_xarray(), rtol=1e-9)
    assert again.to_xarray().attrs == physical.to_xarray().attrs
    with pytest.raises(ValueError, match="written there already"):
        again.write(tmp_path / "copy")


def test_open_refuses_a_folder_tipcli_did_not_write(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "history.csv").write_text("t\n0\n")
    with pytest.raises(ResultsError, match=r"mine: not a folder tipcli wrote"):
        tipcli.open(tmp_path / "mine")
    with pytest.raises(ResultsError, match="no such folder"):
        tipcli.open(tmp_path / "missing")
    steady = tipcli.steady(SCEN / "fig9.toml", points=101).write(tmp_path / "steady")
    with pytest.raises(ResultsError, match="a 'steady' folder; tipcli.open reads run folders"):
        tipcli.open(steady)


def test_tipcli_open_leaves_the_builtin_open_alone():
    assert "open" in tipcli.__all__ and tipcli.open is not builtins.open
    assert tipcli.open.__module__ == "tipcli.api"
    import importlib

    api = importlib.import_module("tipcli.api")
    assert "open" not in vars(api) and "open" not in vars(tipcli)


def test_help_imports_neither_xarray_pandas_matplotlib_nor_scipy():
    code = ("import sys\nfrom tipcli.launch import main\nsys.argv = ['tipcli', '--help']\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('HEAVY', sorted({m.split('.')[0] for m in sys.modules} & "
            "{'xarray', 'pandas', 'matplotlib', 'scipy'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "Usage" in out and out.strip().splitlines()[-1] == "HEAVY []"


def test_without_xarray_a_run_is_written_without_fields_nc_and_read_back_from_its_csv(physical, tmp_path,
                                                                                        monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)
    folder = physical.write(tmp_path / "plain", plots=False)
    assert not (folder / "fields.nc").exists() and (folder / "profile.csv").is_file()
    again = tipcli.open(folder)
    assert list(again.profile) == list(physical.profile)
    for name, values in physical.profile.items():
        assert np.allclose(again.profile[name], values, rtol=1e-9, equal_nan=True), name
    assert np.allclose(again.history["tip_z"], physical.history["tip_z"], rtol=1e-9)


def test_plot_gives_the_figures_of_the_run_folder_as_matplotlib_figures(tmp_path):
    import io

    from matplotlib.figure import Figure
    from matplotlib.image import imread

    from tipcli.output.plots import PNG, RUN_FIGURES

    result = tipcli.simulate(SCEN / "fucus.toml", set={"stop.t_end": 0.3, "numerics.points": 21},
                             out=tmp_path / "run")
    figs = result.plot()
    assert list(figs) == list(RUN_FIGURES) and all(isinstance(f, Figure) for f in figs.values())
    assert "matplotlib.pyplot" not in sys.modules or all(f.canvas.manager is None for f in figs.values())
    again = tipcli.open(result.written).plot()

    def pixels(fig):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", **PNG)
        buf.seek(0)
        return imread(buf)

    for name in RUN_FIGURES:  # the same pixels as the PNG the run wrote, also from the folder read back
        written = imread(result.written / name)
        assert np.array_equal(pixels(figs[name]), written), name
        # read back, the outlines have outline.csv's ten digits: a few edge pixels may differ
        differ = np.any(pixels(again[name]) != written, axis=2)
        assert differ.shape == written.shape[:2] and differ.mean() < 1e-4, (name, int(differ.sum()))


def test_a_failed_run_shows_its_diagnosis_and_reads_back_the_same(tmp_path):
    xr = pytest.importorskip("xarray")
    result = tipcli.simulate(SCEN / "phycomyces.toml", set={"numerics.points": 21, "stop.t_end": 3},
                             out=tmp_path / "blow", plots=False)
    assert result.status == "failed"
    text = repr(result)
    assert len(text) < 1000 and "failed: the pole flattened" in text and str(result.written) in text
    again = tipcli.open(result.written)
    assert again.status == "failed" and again.summary["diagnosis"] == result.summary["diagnosis"]
    xr.testing.assert_identical(again.to_xarray(), result.to_xarray())
