"""The Python API (tipcli.api, docs/python.md) and the steady command built on it."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import tipcli
from tipcli.cli import app

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"
runner = CliRunner()


def test_the_public_names_are_exported_lazily():
    import subprocess
    import sys

    code = ("import sys, tipcli; heavy = [m for m in ('numpy', 'matplotlib', 'scipy') if m in sys.modules]; "
            "print(heavy, sorted(tipcli.__all__))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.startswith("[]")
    for name in tipcli.__all__:
        assert getattr(tipcli, name) is not None
    with pytest.raises(AttributeError):
        tipcli.no_such_name  # noqa: B018


def test_run_returns_arrays_equal_to_the_files_the_cli_writes(tmp_path):
    keys = {"stop.t_end": 0.05, "numerics.points": 21}
    result = tipcli.simulate(SCEN / "fucus.toml", set=keys)
    assert result.ok and result.status == "completed"
    assert result.profile["kappa_s"].shape == (21,)
    assert result.history["t"][-1] == pytest.approx(0.05)
    assert result.units["length"] == "1" and len(result.outlines) >= 2
    out = tmp_path / "cli"
    res = runner.invoke(app, ["run", str(SCEN / "fucus.toml"), "--out", str(out), "--set", "stop.t_end=0.05",
                              "--set", "numerics.points=21", "--no-plots", "--progress", "none"])
    assert res.exit_code == 0, res.output
    from tipcli.output.columns import read_rows

    rows = read_rows(out / "profile.csv")[0]
    assert np.allclose([float(r["kappa_s"]) for r in rows], result.profile["kappa_s"], rtol=1e-9)
    written = result.write(tmp_path / "api", plots=False)
    assert json.loads((written / "summary.json").read_text())["tip_speed"] == pytest.approx(result.tip_speed)


def test_a_scenario_can_be_a_dict_and_changed_by_dotted_keys(tmp_path):
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    data = tomllib.loads((SCEN / "fucus.toml").read_text())
    sc = tipcli.load(data, set={"stop.t_end": 0.02, "numerics.points": 21, "wall.flow_coupling": 0.3})
    assert sc.stop.t_end == 0.02 and sc.numerics.points == 21
    again = tipcli.load(sc, set=["stop.t_end=0.03"])
    assert again.stop.t_end == 0.03 and again.numerics.points == 21
    result = tipcli.simulate(again)
    assert result.ok and result.profile["flow_coupling"][0] == pytest.approx(0.3)
    with pytest.raises(tipcli.ScenarioError, match="cell.radius"):
        tipcli.load(data, set={"cell.radius": -1.0})


def test_steady_reads_a_table_flow_coupling(tmp_path):
    """The analytic steady state of a table flow coupling equals that of the same values as a profile."""
    s = np.linspace(0.0, np.pi / 2, 41)
    (tmp_path / "nu.csv").write_text("s,value\n" + "".join(f"{a:.12g},{0.5 * a / s[-1]:.12g}\n" for a in s))
    text = (SCEN / "fig9.toml").read_text().replace(
        'flow_coupling = { profile = "linear", at_pole = 0.0, at_end = 0.5 }',
        'flow_coupling = { profile = "table", file = "nu.csv" }')
    scen = tmp_path / "tab.toml"
    scen.write_text(text)
    table = tipcli.steady(scen)  # no folder: no shape.png (the same solve; tests/test_faces.py writes both ways)
    linear = tipcli.steady(SCEN / "fig9.toml")
    assert table.shape.kappa_s[0] == pytest.approx(linear.shape.kappa_s[0], rel=1e-4)


def test_steady_honours_the_yield_stress_of_the_initial_shape():
    on_initial = tipcli.steady(SCEN / "fig9.toml")
    on_steady = tipcli.steady(SCEN / "fig9.toml", set={"wall.yield_stress.on": "steady"})
    from tipcli.scenario.build import build

    built = build(tipcli.load(SCEN / "fig9.toml"))
    expect = float(built.model.yield_stress(np.zeros(1), 0.0, 1.0)[0])  # fixed on the initial hemisphere
    assert np.allclose(on_initial.yield_stress, expect)
    assert not np.allclose(on_steady.yield_stress, expect)
    assert not np.allclose(on_initial.extensibility, on_steady.extensibility)


def test_steady_takes_a_tip_speed_with_a_unit(tmp_path):
    res = runner.invoke(app, ["steady", str(SCEN / "root-hair.toml"), "--tip-speed", "0.5 um/s", "--out",
                              str(tmp_path / "a")])
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["tip_speed"] == pytest.approx(30.0)
    assert "tip speed 30 um/min" in res.output
    res = runner.invoke(app, ["steady", str(SCEN / "root-hair.toml"), "--tip-speed", "5 parsecs"])
    assert res.exit_code == 2 and "--tip-speed" in res.output


def _code_blocks(markdown: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.S)


def test_every_code_block_of_docs_python_md_runs(tmp_path, monkeypatch):
    blocks = _code_blocks((ROOT / "docs" / "python.md").read_text())
    assert len(blocks) >= 5
    monkeypatch.chdir(ROOT)
    namespace = {"OUT": tmp_path}
    for block in blocks:
        exec(compile(block.replace('"runs/', 'str(OUT) + "/'), "docs/python.md", "exec"), namespace)
