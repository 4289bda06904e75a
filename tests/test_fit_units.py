"""The units of a fit's free keys: taken from where the scenario's readers read each key,
printed beside the estimates and written into fit.json; none in a nondimensional scenario."""
import json
import re

import numpy as np
import pytest
from helpers import cell_toml
from typer.testing import CliRunner

import tipcli
from tipcli.cli import app
from tipcli.scenario import load_scenario

runner = CliRunner()
PHYSICAL = 'units = "um-MPa-min"'


def physical_cell(**values) -> str:
    text = cell_toml(**values)
    assert 'units = "nondimensional"' in text
    return text.replace('units = "nondimensional"', PHYSICAL)


def loaded(tmp_path, text: str):
    """The scenario ``text``, written to cell.toml in ``tmp_path`` and read back."""
    path = tmp_path / "cell.toml"
    path.write_text(text, encoding="utf-8")
    return load_scenario(path)


def test_each_key_has_the_unit_its_reader_gave_it(tmp_path):
    text = physical_cell().replace("turgor = 1.0", 'turgor = "300 kPa"')
    text = text.replace("flow_coupling = 0.5", 'flow_coupling = 0.5\nyield_stress = 0.02')
    sc = loaded(tmp_path, text)
    assert sc.unit_of_key("cell.radius") == "um"
    assert sc.unit_of_key("cell.turgor") == "MPa"
    assert sc.unit_of_key("cell.wall_thickness") == "um"
    assert sc.unit_of_key("wall.extensibility.scale") == "1/(MPa min)"
    assert sc.unit_of_key("wall.extensibility.offset") == "1/(MPa min)"
    assert sc.unit_of_key("wall.extensibility.width") == "1"  # a width along x = s / s_N
    assert sc.unit_of_key("wall.extensibility.center") == "1"
    assert sc.unit_of_key("wall.flow_coupling") == "1"
    assert sc.unit_of_key("wall.yield_stress") == "MPa"
    assert sc.unit_of_key("stop.t_end") == "min"
    assert sc.unit_of_key("output.every") == "min"
    assert sc.unit_of_key("numerics.points") == "1"
    assert sc.unit_of_key("no.such.key") == "1"


def test_a_profiles_value_parameters_take_the_unit_of_the_property_it_shapes(tmp_path):
    text = physical_cell().replace(
        "flow_coupling = 0.5", 'flow_coupling = { profile = "linear", at_pole = 0.4, at_end = 0.6 }\n'
        'yield_stress = { profile = "gaussian", scale = 0.01, width = 0.3 }')
    text = text.replace("turgor = 1.0", "turgor = 0.5")  # a plain number: in the scenario's stress unit
    sc = loaded(tmp_path, text)
    assert sc.unit_of_key("cell.turgor") == "MPa"
    assert sc.unit_of_key("wall.yield_stress.scale") == "MPa"
    assert sc.unit_of_key("wall.yield_stress.width") == "1"
    assert sc.unit_of_key("wall.flow_coupling.at_pole") == "1"


def test_a_nondimensional_scenario_gives_every_key_no_unit(tmp_path):
    sc = loaded(tmp_path, cell_toml())
    assert sc.unit_kinds["cell.radius"] == "length"  # what the key is, though it has no unit here
    for key in ("cell.radius", "cell.turgor", "wall.extensibility.scale", "wall.flow_coupling"):
        assert sc.unit_of_key(key) == "1"


def _observed(tmp_path, text: str, noise: float = 0.004) -> "Path":
    """Points of the true scenario's outlines at t = 0.1 and 0.2, moved radially by noise."""
    truth = tmp_path / "truth.toml"
    truth.write_text(text, encoding="utf-8")
    result = tipcli.simulate(truth, set={"numerics.tolerance": 1e-7})
    rng = np.random.default_rng(3)
    rows = []
    for t, r, z in result.outlines:
        if t < 0.05:
            continue
        pick = np.unique(np.linspace(0, len(r) // 2, 10).astype(int))
        for i in pick:
            rows.append((float(t), float(r[i] + (noise * rng.standard_normal() if i else 0.0)),
                         float(z[i] + noise * rng.standard_normal())))
    data = tmp_path / "obs.csv"
    data.write_text("t,r,z\n" + "".join(f"{t!r},{a!r},{b!r}\n" for t, a, b in rows), encoding="utf-8")
    return data


NUMBER = r"[-+0-9.e]+"


@pytest.mark.parametrize("physical", [True, False], ids=["um-MPa-min", "nondimensional"])
def test_the_printed_estimates_carry_their_units_and_fit_json_names_them(tmp_path, physical):
    make = physical_cell if physical else cell_toml
    data = _observed(tmp_path, make())
    start = tmp_path / "start.toml"
    start.write_text(make(scale=1.05), encoding="utf-8")
    out = tmp_path / "fitted"
    res = runner.invoke(app, ["fit", str(start), "--data", str(data), "--free", "cell.radius=0.8:1.2",
                              "--free", "wall.extensibility.scale=0.5:2", "--align", "none", "--no-plots",
                              "--out", str(out), "--progress", "none"])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    radius = [line for line in lines if line.startswith("cell.radius = ")]
    scale = [line for line in lines if line.startswith("wall.extensibility.scale = ")]
    unit_r, unit_s = (" um", r" 1/\(MPa min\)") if physical else ("", "")
    assert len(radius) == 1 and re.fullmatch(rf"cell\.radius = {NUMBER} \+- {NUMBER}{unit_r}", radius[0]), radius
    assert len(scale) == 1 and re.fullmatch(rf"wall\.extensibility\.scale = {NUMBER} \+- {NUMBER}{unit_s}",
                                            scale[0]), scale
    params = json.loads((out / "fit.json").read_text())["parameters"]
    want = {"cell.radius": "um", "wall.extensibility.scale": "1/(MPa min)"} if physical else \
        {"cell.radius": "1", "wall.extensibility.scale": "1"}
    assert {k: v["unit"] for k, v in params.items()} == want


def test_data_after_t_end_are_refused_with_both_times_in_minutes(tmp_path):
    start = tmp_path / "start.toml"
    start.write_text(physical_cell(), encoding="utf-8")
    data = tmp_path / "obs.csv"
    data.write_text("t,r,z\n" + "".join(f"0.5,{r},{1 - r * r}\n" for r in (0.0, 0.2, 0.4, 0.6)))
    res = runner.invoke(app, ["fit", str(start), "--data", str(data), "--free", "cell.radius=0.8:1.2",
                              "--progress", "none"])
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert "t = 0.5 min" in lines[0] and "t_end = 0.2 min" in lines[0], lines[0]
