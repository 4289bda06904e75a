"""Fields over time ([output] fields), the units of every CSV column, and the growth movie
(tipcli.output.recording, tipcli.output.columns, tipcli.output.movie)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import tipcli
from tipcli.cli import app
from tipcli.output.columns import read_columns, read_rows
from tipcli.output.recording import FieldRecorder
from tipcli.scenario import ScenarioError
from tipcli.common.tables import split_header

SCEN = Path(__file__).resolve().parents[1] / "scenarios"
ROOT_HAIR = {"stop.t_end": 0.02, "numerics.points": 21, "output.every": 0.004}
runner = CliRunner()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A physical run recording three fields, written (fields.nc where xarray is installed)."""
    out = tmp_path_factory.mktemp("fields") / "run"
    return tipcli.simulate(SCEN / "root-hair.toml", set={**ROOT_HAIR, "output.fields": ["kappa_s", "sigma_s", "v_n"]},
                           out=out, plots=False)


def test_the_named_fields_are_recorded_at_every_output_time_and_the_last_state(recorded):
    f = recorded.fields
    assert set(f) == {"t", "arc_length", "kappa_s", "sigma_s", "v_n"}
    outline_times = [t for t, _, _ in recorded.outlines]
    assert np.allclose(f["t"], sorted(set(outline_times)), rtol=0, atol=1e-12)  # the outlines' times
    assert len(f["t"]) == 6 and f["t"][0] == 0.0 and f["t"][-1] == pytest.approx(0.02)
    assert f["kappa_s"].shape == (6, 21) and np.all(np.isfinite(f["kappa_s"]))
    for name in ("kappa_s", "sigma_s", "v_n"):  # the last record is the final state's profile
        assert np.array_equal(f[name][-1], recorded.profile[name]), name
    assert np.array_equal(f["arc_length"][-1], recorded.profile["s"])
    assert not np.allclose(f["kappa_s"][0], f["kappa_s"][-1])  # the curvature did change


def test_an_empty_list_records_nothing_and_writes_no_fields_table(tmp_path):
    r = tipcli.simulate(SCEN / "root-hair.toml", set={**ROOT_HAIR, "output.fields": []}, out=tmp_path / "r",
                        plots=False)
    assert FieldRecorder.for_run(r.built) is None and r.fields == {} and r.run.fields == {}
    assert not (r.written / "fields.csv").exists()
    assert "fields.csv" not in r.summary["columns"]
    pytest.importorskip("xarray")
    ds = r.to_xarray()
    assert "t" not in ds.dims and ds["kappa_s"].dims == ("s",)


def test_an_unknown_field_is_refused_with_the_known_names():
    with pytest.raises(ScenarioError, match=r"unknown field 'kappa'.*kappa_s.*sigma_s"):
        tipcli.load(SCEN / "root-hair.toml", set={"output.fields": ["kappa"]})
    with pytest.raises(ScenarioError, match="list of field names"):
        tipcli.load(SCEN / "root-hair.toml", set={"output.fields": "kappa_s"})


def test_to_xarray_has_the_fields_on_t_s_with_units_and_open_gives_the_same(recorded):
    xr = pytest.importorskip("xarray")
    ds = recorded.to_xarray()
    assert ds["sigma_s"].dims == ("t", "s") and ds["arc_length"].dims == ("t", "s")
    assert ds["sigma_s"].attrs["units"] == "MPa" and ds["v_n"].attrs["units"] == "um/min"
    assert ds["t"].attrs["units"] == "min" and ds["s"].attrs["units"] == "um"
    assert np.array_equal(ds["sigma_s"].values, recorded.fields["sigma_s"])
    assert ds["sigma_theta"].dims == ("s",)  # not recorded over time: the final profile only
    xr.testing.assert_identical(tipcli.open(recorded.written).to_xarray(), ds)
    with xr.open_dataset(recorded.written / "fields.nc") as disk:
        assert np.array_equal(disk["kappa_s"].values, recorded.fields["kappa_s"])
        assert np.array_equal(disk["t"].values, recorded.fields["t"])
        assert disk["kappa_s"].attrs["units"] == "1/um"


def test_a_folder_without_fields_nc_reads_its_fields_from_fields_csv(recorded, tmp_path, monkeypatch):
    from tipcli.output import fields

    monkeypatch.setattr(fields, "available", lambda: False)  # as without xarray
    again = tipcli.open(recorded.written)
    for name in ("t", "arc_length", "kappa_s", "sigma_s", "v_n"):
        assert np.allclose(again.fields[name], recorded.fields[name], rtol=1e-9, atol=0), name


def test_every_csv_of_a_run_names_the_unit_of_each_column_and_reads_back_by_name(recorded):
    units = recorded.summary["columns"]
    for name in ("profile.csv", "history.csv", "outline.csv", "fields.csv"):
        _, header = read_rows(recorded.written / name)
        assert list(header) == list(units[name]), name
        for column, unit in header.items():
            assert unit == (None if column == "region" else units[name][column]), (name, column)
    first = (recorded.written / "history.csv").read_text().splitlines()[0]
    assert first.startswith("step [1],t [min],dt [min],tip_z [um],tip_speed [um/min]")
    profile = read_columns(recorded.written / "profile.csv")
    assert np.allclose(profile["sigma_s"], recorded.profile["sigma_s"], rtol=1e-9)
    table = read_columns(recorded.written / "fields.csv")
    assert np.allclose(table["v_n"], recorded.fields["v_n"].ravel(), rtol=1e-9)
    assert split_header("kappa_s [1/um]") == ("kappa_s", "1/um") and split_header("region") == ("region", None)


def test_scenario_json_has_no_quantity_string_left_and_messages_carry_the_unit(recorded):
    sc = tipcli.load(SCEN / "root-hair.toml", set={
        "cell.turgor": {"phases": [{"value": 0.1}, {"at": "5 min", "ramp": "30 s", "value": 0.2}]}})
    assert sc.resolved["cell"]["turgor"]["phases"][1] == {"at": 5.0, "ramp": 0.5, "value": 0.2}
    assert sc.resolved["wall"]["extensibility"]["tip_speed"] == 1.0  # "1 um/min" in the file
    written = json.loads((recorded.written / "scenario.json").read_text())
    assert written["wall"]["extensibility"]["tip_speed"] == 1.0
    assert recorded.stop_reason == "reached t_end = 0.02 min"
    assert written["output"]["fields"] == ["kappa_s", "sigma_s", "v_n"]


# ----------------------------------------------------------------------------- the movie


def _frames(path: Path):
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]


def _top_of_cell(frame: np.ndarray) -> int:
    """The first pixel row (from the top) inside the axes that holds a coloured pixel of the
    growth zone (saturated: neither grey nor white)."""
    rgb = frame.astype(int)
    saturation = rgb.max(axis=2) - rgb.min(axis=2)
    rows = np.flatnonzero((saturation > 80).any(axis=1))
    return int(rows[0])


def test_the_movie_has_a_frame_per_outline_of_one_size_and_the_outline_moves(tmp_path):
    grown = tipcli.simulate(SCEN / "fucus.toml", set={"stop.t_end": 1.0, "output.every": 0.2, "numerics.points": 21})
    path = grown.movie(tmp_path / "m")
    assert path == tmp_path / "m" / "growth.gif"
    frames = _frames(path)
    assert len(frames) == len(grown.outlines) == 6
    assert len({f.shape for f in frames}) == 1 and frames[0].shape[0] == 480 and frames[0].shape[1] % 2 == 0
    # the colour bar is saturated too: look left of it, where the cell is
    cell = [f[:, : int(0.55 * f.shape[1])] for f in frames]
    tops = [_top_of_cell(f) for f in cell]
    assert tops[-1] < tops[0] - 20 and tops == sorted(tops, reverse=True)  # the tip rises, frame by frame
    assert not np.array_equal(frames[0], frames[-1])


def test_tipcli_movie_of_a_run_folder_and_run_with_movie(recorded, tmp_path):
    res = runner.invoke(app, ["movie", str(recorded.written), "--out", str(tmp_path / "a")])
    assert res.exit_code == 0, res.output
    assert "movie in" in res.output and len(_frames(tmp_path / "a" / "growth.gif")) == 6
    res = runner.invoke(app, ["movie", str(tmp_path / "nowhere")])
    assert res.exit_code == 2 and res.output.startswith("error: ") and "Traceback" not in res.output
    out = tmp_path / "run"
    res = runner.invoke(app, ["run", str(SCEN / "root-hair.toml"), "--movie", "--no-plots", "--progress", "none",
                              "--out", str(out), *[a for k, v in ROOT_HAIR.items() for a in ("--set", f"{k}={v}")]])
    assert res.exit_code == 0, res.output
    assert len(_frames(out / "growth.gif")) == 6


def test_one_units_type_for_scenarios_and_results(recorded):
    from tipcli.common.units import Units

    sc = recorded.built.scenario
    assert isinstance(sc.units, Units) and isinstance(recorded.units, Units)
    assert sc.units == "um-MPa-min" and str(sc.units) == "um-MPa-min" and sc.units["time"] == "min"
    assert recorded.units == sc.units and recorded.units["speed"] == "um/min"
    again = tipcli.open(recorded.written)
    assert isinstance(again.units, Units) and again.units == recorded.units
    flat = tipcli.load(SCEN / "fucus.toml").units
    assert flat == "nondimensional" and dict(flat) == {"length": "1", "stress": "1", "time": "1", "speed": "1"}


def test_to_dataframe_fields_is_fields_csv(recorded):
    pytest.importorskip("pandas")
    df = recorded.to_dataframe("fields")
    assert list(df.columns) == ["t", "index", "s", "kappa_s", "sigma_s", "v_n"]
    assert len(df) == recorded.fields["kappa_s"].size and df.attrs["units"]["sigma_s"] == "MPa"
    disk = read_columns(recorded.written / "fields.csv")
    assert np.allclose(df["sigma_s"], disk["sigma_s"], rtol=1e-9) and np.array_equal(df["index"], disk["index"])


def test_infer_tables_name_their_units_and_a_scenario_reads_them(tmp_path):
    run = tipcli.simulate(SCEN / "steady-convergence.toml", set={"numerics.points": 21, "stop.t_end": 0.5})
    t, r, z = run.outlines[-1]
    n = 21  # the growth zone and a little of the shank, with units in the header
    lines = ["r [1],z [1]"] + [f"{float(a)!r},{float(b)!r}" for a, b in zip(r[:n + 5], z[:n + 5])]
    (tmp_path / "tip.csv").write_text("\n".join(lines) + "\n")
    res = runner.invoke(app, ["infer", str(tmp_path / "tip.csv"), "--tip-speed", "1", "--units", "nondimensional",
                              "--out", str(tmp_path / "i")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "i" / "extensibility.csv").read_text().startswith("s [1],value [1]\n")
    assert (tmp_path / "i" / "profile.csv").read_text().startswith("s [1],r [1],z [1],phi [rad],")
    sc = tipcli.load(tmp_path / "i" / "scenario.toml")  # its table profiles read "s [1],value [1]"
    assert sc.wall.extensibility.profiles()[0].profile_name == "table"
