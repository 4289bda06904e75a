"""Every CSV file tipcli writes names the unit of each column in its header (``name [unit]``,
docs/outputs.md), the true unit of the scenario or series, and reading it back by name gives the
numbers the command computed. The stopping rules' and commands' messages carry units too.

Each command that writes tables runs once, on a small case, through its function of the Python
API (tests/test_faces.py shows the command line writes the same files)."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli import api
from tipcli.cli import app
from tipcli.output.columns import read_columns, read_rows
from tipcli.common.tables import split_header

from helpers import cell_toml
from test_faces import _contour

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
runner = CliRunner()
pytestmark = pytest.mark.xdist_group("csv_units")  # one worker builds ``made`` (every command once)
SHORT = {"stop.t_end": 0.05, "numerics.points": 21}
PHYSICAL = {"stop.t_end": 2.0, "numerics.points": 21}  # root-hair: um, MPa, min
# every unit a table of these cases may name: the um-MPa-min scenarios' and series', pixels, degrees,
# radians, seconds of computer time and pure numbers
KNOWN_UNITS = {"1", "rad", "deg", "px", "s", "um", "min", "um/min", "MPa", "1/um", "1/min", "1/(MPa min)"}
# the text columns (a name alone, no unit)
TEXT = {"region", "status", "stop_reason", "member", "scheme", "error_basis", "file", "reason", "tip_rule",
        "contrast", "contrast_reason", "curve", "kind", "wall", "accuracy_met"}


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> dict:
    """name -> (the folder written, what the function returned)."""
    base = tmp_path_factory.mktemp("units")
    out = {}
    out["run"] = (base / "run", api.simulate(SCEN / "root-hair.toml", PHYSICAL, out=base / "run", plots=False))
    out["run-nd"] = (base / "run-nd", api.simulate(SCEN / "fucus.toml", SHORT, out=base / "run-nd", plots=False))
    out["steady"] = (base / "steady", api.steady(SCEN / "root-hair.toml", points=201, out=base / "steady"))
    out["accuracy"] = (base / "accuracy", api.work_precision(
        SCEN / "root-hair.toml", paper_points=[11], spectral_points="9", tolerances=[1e-4], t_end="0.5 min",
        out=base / "accuracy"))
    grid = {"cell.turgor": ["0.2 MPa", "0.3 MPa"]}
    out["sweep"] = (base / "sweep", api.parameter_sweep(SCEN / "root-hair.toml", grid=grid, overrides=PHYSICAL,
                                                         workers=1, gallery=False, out=base / "sweep"))
    (base / "truth.toml").write_text(cell_toml(width=0.5))
    truth = api.simulate(base / "truth.toml", plots=False)
    rows = [(float(t), float(r[i]), float(z[i])) for t, r, z in truth.outlines if t > 0.05 for i in range(0, len(r), 2)]
    (base / "obs.csv").write_text("t,r,z\n" + "".join(f"{t!r},{a!r},{b!r}\n" for t, a, b in rows))
    (base / "start.toml").write_text(cell_toml(width=0.56))
    out["fit"] = (base / "fit", api.fit(base / "start.toml", base / "obs.csv", {"wall.extensibility.width": (0.2, 1.0)},
                                        out=base / "fit", plots=False))
    out["outline"] = (base / "outline", api.outline(contour=_contour(base), pixel_size="0.1um", interval="1 min",
                                                    out=base / "outline"))
    out["anisotropy"] = (base / "anisotropy", api.anisotropy([base / "run"], out=base / "anisotropy"))
    out["anisotropy-mixed"] = (base / "mixed", api.anisotropy([base / "run", base / "run-nd"], out=base / "mixed"))
    out["infer"] = (base / "infer", api.infer(base / "run" / "outline.csv", "1 um/min", time="2 min",
                                              out=base / "infer"))
    out["paper"] = (base / "paper", api.paper(["5", "10D"], quick=True, out=base / "paper"))
    for name, (folder, _) in out.items():
        assert folder.is_dir(), name
    return out


def tables(made) -> list:
    return sorted(p for folder, _ in made.values() for p in folder.rglob("*.csv"))


def test_every_header_cell_is_a_name_and_a_known_unit_or_a_text_column(made):
    axes = {"cell.turgor"}  # the sweep's axis: its values as they were given ("0.2 MPa")
    found = tables(made)
    assert len(found) >= 25  # every command's tables, the sweep's members' too
    for path in found:
        with path.open(newline="", encoding="utf-8") as fh:
            header, *rows = list(csv.reader(fh))
        assert len(set(header)) == len(header), path
        for cell in header:
            name, unit = split_header(cell)
            assert name and "[" not in name and "]" not in name, (path, cell)
            if unit is None:
                assert name in TEXT or name in axes, f"{path}: column '{cell}' has no unit"
            else:
                assert unit in KNOWN_UNITS, f"{path}: column '{cell}': unknown unit"
                cells = [row[header.index(cell)] for row in rows]
                assert all(c == "" or math.isfinite(float(c)) or c == "inf" for c in cells), (path, cell)


def test_reading_by_name_gives_each_column_where_it_stands(made):
    """read_columns / read_rows (the documented convention) against the plain CSV, by position."""
    for path in tables(made):
        with path.open(newline="", encoding="utf-8") as fh:
            header, *rows = list(csv.reader(fh))
        cols = read_columns(path)
        by_row, units = read_rows(path)
        assert list(cols) == [split_header(h)[0] for h in header] == list(units), path
        assert len(by_row) == len(rows), path
        for i, cell in enumerate(header):
            name, unit = split_header(cell)
            assert units[name] == unit
            raw = [row[i] for row in rows]
            if isinstance(cols[name], list):
                assert cols[name] == raw, (path, name)
            else:
                expect = np.array([float(c) if c != "" else np.nan for c in raw])
                np.testing.assert_array_equal(cols[name], expect, err_msg=f"{path}: {name}")


def units_of(path: Path) -> dict:
    return read_rows(path)[1]


def test_the_units_are_the_scenarios_and_agree_with_the_json_records(made):
    run = made["run"][0]
    columns = json.loads((run / "summary.json").read_text())["columns"]
    for name in ("profile.csv", "history.csv", "outline.csv", "fields.csv"):
        stated = {k: u for k, u in columns[name].items() if k != "region"}
        assert {k: u for k, u in units_of(run / name).items() if u is not None} == stated, name
    assert units_of(run / "history.csv")["t"] == "min" and units_of(run / "history.csv")["tip_speed"] == "um/min"
    profile = units_of(run / "profile.csv")
    assert (profile["s"], profile["kappa_s"], profile["sigma_s"], profile["eps_s"], profile["extensibility"],
            profile["phi"], profile["flow_coupling"]) == ("um", "1/um", "MPa", "1/min", "1/(MPa min)", "rad", "1")
    assert set(units_of(made["run-nd"][0] / "profile.csv").values()) == {"1", "rad"}  # nondimensional
    acc = made["accuracy"][0]
    stated = json.loads((acc / "accuracy.json").read_text())["columns"]["accuracy.csv"]
    assert {k: u for k, u in units_of(acc / "accuracy.csv").items() if u is not None} == stated
    assert (stated["t_end"], stated["tip_speed"], stated["wall_seconds"], stated["error"]) == \
        ("min", "um/min", "s", "1")
    frames = units_of(made["outline"][0] / "frames.csv")
    stated = json.loads((made["outline"][0] / "summary.json").read_text())["columns"]["frames.csv"]
    assert {k: u for k, u in frames.items() if u is not None} == stated
    assert (frames["t"], frames["radius"], frames["pole_x"], frames["axis_angle"], frames["points"]) == \
        ("min", "um", "px", "deg", "1")
    sweep = units_of(made["sweep"][0] / "summary.csv")
    assert (sweep["tip_speed"], sweep["dome_length"], sweep["pole_curvature"], sweep["cell.turgor"]) == \
        ("um/min", "um", "1/um", None)
    infer = made["infer"][0]
    assert units_of(infer / "extensibility.csv") == {"s": "um", "value": "1/(MPa min)"}
    assert units_of(infer / "measured.csv") == units_of(run / "outline.csv")  # the input, as it was given
    assert units_of(made["anisotropy"][0] / "anisotropy.csv") == {"curve": None, "kind": None, "s": "um", "S": "1",
                                                                   "A": "1", "nu_implied": "1", "region": None}
    paper = made["paper"][0]
    assert units_of(paper / "fig5-loci.csv")["sigma_s"] == "1"  # over the yield stress
    for name in ("fig10d-history.csv", "fig10d-outlines.csv"):  # a nondimensional scenario's run
        assert set(units_of(paper / name).values()) == {"1"}, name


def close(a, b, rtol=1e-9):
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=rtol, atol=1e-300,
                               equal_nan=True)


def test_the_numbers_read_back_are_the_ones_computed(made):
    folder, result = made["run"]
    profile, history = read_columns(folder / "profile.csv"), read_columns(folder / "history.csv")
    for k, v in result.profile.items():
        close(profile[k], v)
    for k, v in result.history.items():
        close(history[k], v)
    folder, steady = made["steady"]
    written = read_columns(folder / "profile.csv")
    for k, v in steady.profile.items():
        close(written[k], v)
    folder, study = made["accuracy"]
    acc = read_columns(folder / "accuracy.csv")
    assert acc["scheme"] == [r["scheme"] for r in study.rows]
    for k in ("points", "error", "t_end", "tip_speed", "steps"):
        close(acc[k], [r[k] for r in study.rows], rtol=1e-5)  # 6 significant digits
    folder, _ = made["sweep"]
    for row in read_rows(folder / "summary.csv")[0]:
        member = json.loads((folder / "members" / row["member"] / "summary.json").read_text())
        close(float(row["tip_speed"]), member["tip_speed"])
    folder, fitted = made["fit"]
    per_time = read_columns(folder / "fit.csv")
    for k in ("t", "rms_distance", "max_distance"):
        close(per_time[k], [r[k] for r in fitted.per_time])
    folder, _ = made["outline"]
    frames = read_columns(folder / "frames.csv")
    recorded = json.loads((folder / "summary.json").read_text())["frames"]
    for k in ("t", "radius", "pole_x", "axis_angle"):
        close(frames[k], [f[k] for f in recorded])
    folder, inferred = made["infer"]
    ext = read_columns(folder / "extensibility.csv")
    close(ext["s"], inferred.s)
    close(ext["value"], inferred.extensibility)
    p = result.profile
    rows = [r for r in read_rows(made["anisotropy"][0] / "anisotropy.csv")[0] if r["kind"] == "run"]
    S = (p["sigma_theta"] - p["sigma_s"]) / (p["sigma_theta"] + p["sigma_s"])
    assert rows
    for r in rows:  # each growing point at its arc length (um): S of the run's own stresses
        i = int(np.argmin(np.abs(p["s"] - float(r["s"]))))
        assert abs(p["s"][i] - float(r["s"])) < 1e-8 and abs(S[i] - float(r["S"])) < 1e-8
    from tipcli.core.constitutive import TransverseWall
    from tipcli.paper.fig5 import yield_locus

    loci = [r for r in read_rows(made["paper"][0] / "fig5-loci.csv")[0] if r["wall"] == "nu = 0.5"]
    close([float(r["sigma_theta"]) for r in loci], yield_locus(TransverseWall(0.5))["sigma_theta"])


def test_runs_in_other_units_leave_the_arc_length_empty_and_say_so(made):
    folder, report = made["anisotropy-mixed"]
    rows = [r for r in read_rows(folder / "anisotropy.csv")[0] if r["kind"] == "run"]
    physical = [r for r in rows if r["curve"] == "root-hair"]
    other = [r for r in rows if r["curve"] != "root-hair"]
    assert physical and other and units_of(folder / "anisotropy.csv")["s"] == "um"
    assert all(r["s"] != "" for r in physical) and all(r["s"] == "" and r["S"] != "" for r in other)
    assert any("left empty" in n and "um" in n for n in report["notes"])


def test_older_tables_without_units_still_read(made, tmp_path):
    """A run folder written before the headers named units: anisotropy and fit's readers take it."""
    import shutil

    old = tmp_path / "old"
    shutil.copytree(made["run"][0], old)
    for path in old.glob("*.csv"):
        lines = path.read_text().splitlines()
        path.write_text("\n".join([",".join(split_header(c)[0] for c in lines[0].split(","))] + lines[1:]) + "\n")
    report = api.anisotropy([old], out=tmp_path / "a")
    assert units_of(tmp_path / "a" / "anisotropy.csv")["s"] == "um"  # from summary.json's units
    new = [r["S"] for r in read_rows(made["anisotropy"][0] / "anisotropy.csv")[0] if r["kind"] == "run"]
    assert [r["S"] for r in read_rows(tmp_path / "a" / "anisotropy.csv")[0] if r["kind"] == "run"] == new
    assert report["runs"][0]["points"] == len(new)


# ----------------------------------------------------------------------------- messages


def test_stopping_rules_say_the_units_of_their_numbers():
    from tipcli.extensions.stopping import Monitor, SteadyShape, TipLength
    from tipcli.common.units import Units

    def monitor(units):
        return Monitor(time=3.0, steps=10, wall_seconds=0.1, tip_advance=2.5, shape_change=4e-5, units=units)

    steady, tip = SteadyShape(tolerance=1e-4, after=0.0), TipLength(length=2.0)
    assert steady.check(monitor(Units())) == "steady: shape change 4e-05 1/min below 0.0001 1/min"
    assert tip.check(monitor(Units())) == "tip advanced 2.5 um (limit 2 um)"
    assert steady.check(monitor(Units("nondimensional"))) == "steady: shape change 4e-05 below 0.0001 (nondimensional)"
    assert tip.check(monitor(None)) == "tip advanced 2.5 (limit 2)"  # a Monitor made without units


def test_a_physical_runs_stop_reason_and_infers_lines_carry_units(made, tmp_path):
    res = runner.invoke(app, ["run", str(SCEN / "root-hair.toml"), "--set", "numerics.points=21", "--set",
                              'stop.rules=[{rule="tip-length", length="0.2 um"}]', "--no-plots", "--progress",
                              "none", "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert "stopped: tip advanced" in res.output and "um (limit 0.2 um)" in res.output
    res = runner.invoke(app, ["infer", str(made["run"][0] / "outline.csv"), "--time", "2", "--tip-speed", "1 um/min",
                              "--out", str(tmp_path / "i")])
    assert res.exit_code == 0, res.output
    assert "steady translation at tip speed 1 um/min, turgor 0.3 MPa, wall thickness 0.2 um" in res.output
    assert "extensibility max " in res.output and " 1/(MPa min); yield stress " in res.output
    assert " 1/um" in res.output and "rms residual " in res.output


def test_the_paper_tables_of_a_sweeps_members_name_their_runs_units(tmp_path):
    """fig8's tables (a sweep of the paper's, minutes to run in full) from members in um-MPa-min."""
    from types import SimpleNamespace

    from tipcli.paper import fig8
    from tipcli.common.units import Units

    s = np.linspace(0.0, 2.0, 5)
    res = SimpleNamespace(units=Units("um-MPa-min"), profile={"s": s, "r": np.sin(s), "z": np.cos(s),
                                                               "kappa_s": 1.0 + s, "extensibility": 2.0 - s})
    member = {"center": 0.2, "aspect": 1.1, "peak_x": 0.0, "pole_curvature": 1.0, "curvature_cv": 0.1,
              "curvature_range": 1.5, "t": 3.0, "tip_speed": 1.25, "steady_tip_speed": 1.2}
    fig8._write_tables(SimpleNamespace(work=tmp_path), [(0.2, res)], [member])
    assert units_of(tmp_path / "fig8-profiles.csv") == {"center": "1", "s": "um", "r": "um", "z": "um",
                                                        "kappa_s": "1/um", "extensibility": "1/(MPa min)"}
    assert units_of(tmp_path / "fig8-members.csv") == {
        "center": "1", "aspect": "1", "peak_x": "1", "pole_curvature": "1/um", "curvature_cv": "1",
        "curvature_range": "1", "t_steady": "min", "tip_speed": "um/min", "steady_full_tip_speed": "um/min"}
    members = read_columns(tmp_path / "fig8-members.csv")
    close(members["tip_speed"], [1.25])
    close(members["steady_full_tip_speed"], [1.2])
    close(read_columns(tmp_path / "fig8-profiles.csv")["extensibility"], 2.0 - s)


def test_the_sweep_table_names_the_units_of_its_metrics(made):
    """The table a sweep prints at its end: each metric's header with its unit, as summary.csv's."""
    import io
    from types import SimpleNamespace

    from rich.console import Console

    from tipcli.scenario import load_scenario
    from tipcli.output.columns import sweep_units
    from tipcli.sweep.report import print_table

    member = SimpleNamespace(id="76ec72533f44", parameters={"cell.turgor": "0.2 MPa"})
    record = {"status": "completed", "stop_reason": "reached t_end = 2 min", "steps": 82, "wall_seconds": 1.5,
              "tip_speed": 1.333, "pole_curvature": 0.39, "dome_length": 6.11, "dome_width": 8.6}
    console = Console(file=io.StringIO(), width=200, record=True)
    print_table([member], {member.id: record}, ["cell.turgor"], console=console,
                units=sweep_units(load_scenario(SCEN / "root-hair.toml")))
    text = console.export_text()
    for header in ("tip speed [um/min]", "pole curv. [1/um]", "dome length [um]", "dome width [um]", "wall s"):
        assert header in text, text
    assert units_of(made["sweep"][0] / "summary.csv")["dome_width"] == "um"  # the same units as the table's
