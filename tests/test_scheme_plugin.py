"""A third scheme registered from a plugin file (tests/data/half_step_scheme.py) runs through
``run``, ``accuracy``, ``run --cross-check`` and ``fit``: its [numerics] option, capabilities and
ladder come from its own declaration, and no other file names it."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import cell_toml

from tipcli.output.columns import read_rows

PLUGIN = Path(__file__).resolve().parent / "data" / "half_step_scheme.py"
TIPCLI = Path(__file__).resolve().parent.parent / "tipcli"
HALF_STEP = {"scheme": "half-step", "points": 21, "numerics": "fraction = 0.4\n", "t_end": 0.1, "every": 0.05}
HALF_STEP_CELL = cell_toml(**HALF_STEP)


def tipcli(*args):
    return subprocess.run([sys.executable, "-m", "tipcli", *map(str, args)], capture_output=True, text=True,
                          env=dict(os.environ))


@pytest.fixture()
def cell(tmp_path):
    path = tmp_path / "cell.toml"
    path.write_text(HALF_STEP_CELL, encoding="utf-8")
    return path


def test_no_file_of_the_package_names_the_plugin_scheme():
    assert not [p for p in TIPCLI.rglob("*.py") if "half-step" in p.read_text(encoding="utf-8")]


def test_its_own_option_is_read_and_checked_as_it_declares(tmp_path, cell):
    res = tipcli("check", cell, "--plugin", PLUGIN, "--set", "numerics.fraction=0.9")
    assert res.returncode == 2 and "numerics.fraction" in res.stderr and "at most 0.5" in res.stderr
    res = tipcli("check", cell, "--plugin", PLUGIN, "--set", "numerics.safety=0.3")
    assert res.returncode == 2 and "scheme 'half-step' does not use 'safety'" in res.stderr


def test_run_and_cross_check(tmp_path, cell):
    out = tmp_path / "run"
    res = tipcli("run", cell, "--plugin", PLUGIN, "--out", out, "--no-plots", "--progress", "none", "--cross-check")
    assert res.returncode == 0, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["scheme"] == "half-step"
    assert summary["scenario"]["numerics"]["fraction"] == 0.4 and "safety" not in summary["scenario"]["numerics"]
    assert any("stepper: half-step (the paper's move + re-mesh at 0.4" in e for e in summary["effects"])
    assert summary["steps"] > 10 and summary["tip_speed"] > 0
    check = next(n for n in summary["notes"] if n.startswith("cross-check with scheme 'spectral' at 17 points"))
    assert "apart" in check and "not possible" not in check and "disagree" not in check


def test_accuracy_study_runs_its_declared_ladder(tmp_path, cell):
    out = tmp_path / "acc"
    res = tipcli("accuracy", cell, "--plugin", PLUGIN, "--out", out, "--paper-points", "11,21",
                 "--spectral-points", "9,13", "--tolerances", "1e-5", "--t-end", "0.05")
    assert res.returncode == 0, res.stderr + res.stdout
    rows = [r for r in read_rows(out / "accuracy.csv")[0] if r["scheme"] == "half-step"]  # by name: "points [1]"
    assert [int(r["points"]) for r in rows] == [11, 21]
    assert all(r["status"] == "completed" and float(r["error"]) > 0 for r in rows)
    assert float(rows[1]["error"]) < float(rows[0]["error"])  # it converges with its points
    assert "half-step scheme, observed order p" in res.stdout


def test_fit(tmp_path, cell):
    """The fit runs the plugin scheme at its fixed resolution (the fit's numerics of a scheme without
    a tolerance): outlines of the truth at t = 0.05 and 0.1, a start off by 0.08 in the width."""
    fast = ("--set", "numerics.points=11", "--set", "numerics.fraction=0.5")
    truth = tmp_path / "truth"
    res = tipcli("run", cell, "--plugin", PLUGIN, "--out", truth, "--no-plots", "--progress", "none", *fast)
    assert res.returncode == 0, res.stderr
    rows = [r for r in read_rows(truth / "outline.csv")[0]  # the growth zone's points
            if float(r["t"]) > 0 and r["region"] == "growth"]
    data = tmp_path / "obs.csv"
    data.write_text("t,r,z\n" + "".join(f"{r['t']},{r['r']},{r['z']}\n" for r in rows), encoding="utf-8")
    start = tmp_path / "start.toml"
    start.write_text(cell_toml(width=0.58, **HALF_STEP), encoding="utf-8")
    out = tmp_path / "fitted"
    res = tipcli("fit", start, "--plugin", PLUGIN, "--data", data, "--free", "wall.extensibility.width=0.2:1",
                 "--align", "none", "--out", out, "--progress", "none", "--no-plots", *fast)  # fit.json only
    assert res.returncode == 0, res.stderr + res.stdout
    fit = json.loads((out / "fit.json").read_text())
    par = fit["parameters"]["wall.extensibility.width"]
    assert par["estimate"] == pytest.approx(0.5, abs=0.02)
