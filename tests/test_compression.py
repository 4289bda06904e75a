"""A wall in compression: the membrane equilibrium assumes tension (the paper's assumption iii).

sigma_s = P / (2 delta kappa_theta) is tensile wherever kappa_theta > 0, and sigma_theta /
sigma_s = 2 - kappa_s / kappa_theta, so the wall is in compression exactly where kappa_s > 2
kappa_theta: at the equator of an oblate spheroid of aspect b / a below 1 / sqrt(2), where
kappa_s = a / b^2 and kappa_theta = 1 / a give 2 - (a / b)^2. A run says when its wall was (a
warning, its final status line, summary.json's ``compression``), and a failed run's error too.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tipcli.cli import app
from tipcli.core.equilibrium import hoop_stress_ratio, membrane_stresses
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

ROOT = Path(__file__).resolve().parents[1]
BAND = ROOT / "scenarios" / "yield-band.toml"  # an oblate ellipse whose zone ends on its equator
runner = CliRunner()


def test_hoop_stress_ratio_is_sigma_theta_over_sigma_s():
    kappa_s = np.array([1.0, 0.0, 0.5, 2.0, 3.0])
    kappa_theta = np.array([1.0, 1.0, 1.0, 1.0, 1.0])
    sigma_s, sigma_theta = membrane_stresses(kappa_s, kappa_theta, 1.0, 0.5)
    ratio = hoop_stress_ratio(kappa_s, kappa_theta)
    assert np.allclose(ratio, sigma_theta / sigma_s)
    assert ratio[0] == 1.0 and ratio[1] == 2.0  # sphere, cylinder
    assert ratio[3] == 0.0 and ratio[4] < 0.0  # kappa_s = 2 kappa_theta: no hoop stress; beyond: compression


@pytest.mark.parametrize("aspect", [0.6, 0.7, 0.75, 0.9])
def test_an_oblate_equator_is_in_compression_below_aspect_one_over_root_two(aspect):
    built = build(load_scenario(BAND, ['numerics.scheme="paper"', "numerics.points=401", f"cell.aspect={aspect}"]))
    ev = built.stepper.evaluate()
    assert ev.geom.phi[-1] == pytest.approx(math.pi / 2, abs=1e-3)  # the zone ends on the equator
    ratio = hoop_stress_ratio(ev.geom.kappa_s, ev.geom.kappa_theta)
    assert ratio[-1] == pytest.approx(2.0 - aspect ** -2, abs=2e-3)
    assert (ratio[-1] < 0) == (aspect < 1 / math.sqrt(2))


def _run(tmp_path, *sets, name="out"):
    out = tmp_path / name
    res = runner.invoke(app, ["run", str(BAND), "--out", str(out), "--no-plots", "--progress", "none",
                              "--set", "numerics.scheme=paper", "--set", "numerics.points=21", *
                              [a for s in sets for a in ("--set", s)]])
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    return res, summary


def test_a_run_whose_wall_is_in_compression_says_so(tmp_path):
    res, summary = _run(tmp_path, "cell.aspect=0.6", "stop.t_end=0.01")
    assert res.exit_code == 0, res.output
    c = summary["compression"]
    assert c["first_time"] == 0.0 and c["first_s"] == pytest.approx(1.5707963, abs=1e-3)  # its equator, at once
    assert c["ratio"] <= 2.0 - 0.6 ** -2 + 0.05 and c["extent"][0] < c["extent"][1] <= 1.5707964
    assert "warning: the wall is in compression" in res.stderr and "assumption iii" in res.stderr
    assert any(n.startswith("warning: the wall is in compression") for n in summary["notes"])
    status = [line for line in res.stdout.splitlines() if line.startswith("completed:")]
    assert status and "wall in compression from t = 0 (nondimensional) at s = 1.57" in status[0]


def test_a_run_in_tension_says_nothing_of_it(tmp_path):
    res, summary = _run(tmp_path, "cell.aspect=0.8", "stop.t_end=0.01")
    assert res.exit_code == 0, res.output
    assert "compression" not in summary and "compression" not in res.output


def test_a_failed_run_whose_wall_was_in_compression_names_it(tmp_path):
    """The wall at the equator folds inwards (phi beyond pi/2 and rising), then the run fails."""
    res, summary = _run(tmp_path, "cell.aspect=0.632", "wall.extensibility.width=0.891", "wall.yield_stress=1.0",
                        "wall.flow_coupling.at_pole=0.203", "wall.flow_coupling.at_end=0.523",
                        'numerics.scheme="spectral"', "stop.t_end=0.3")
    assert res.exit_code == 3, res.output
    assert summary["status"] == "failed" and summary["diagnosis"]["compression"]["first_time"] == 0.0
    error = [line for line in res.stderr.splitlines() if line.startswith("error: the simulation failed")]
    assert error and error[0].endswith("wall in compression from t = 0 (nondimensional) at s = 1.571 "
                                       "(outside the membrane model)")
    for table in ("profile.csv", "history.csv", "outline.csv"):  # the last valid state, never a NaN
        assert "nan" not in (tmp_path / "out" / table).read_text().lower()


def test_the_python_result_and_the_folder_read_back_carry_it(tmp_path):
    import tipcli

    result = tipcli.simulate(BAND, overrides={"cell.aspect": 0.6, "stop.t_end": 0.01, "numerics.scheme": "paper",
                                              "numerics.points": 21}, out=tmp_path / "run", plots=False)
    assert result.compression["first_time"] == 0.0 and result.compression["ratio"] < -0.7
    assert any("wall is in compression" in w for w in result.warnings)
    again = tipcli.open(tmp_path / "run")
    assert again.compression == json.loads(json.dumps(result.compression))  # as summary.json keeps it
    assert "wall in compression: from t = 0 at s = 1.57" in repr(again)  # a notebook's first look says so
    assert "wall in compression" in again._repr_html_()
    fine = tipcli.simulate(BAND, overrides={"cell.aspect": 0.8, "stop.t_end": 0.01, "numerics.scheme": "paper",
                                            "numerics.points": 21})
    assert fine.compression is None and "compression" not in repr(fine)


def test_a_sweep_names_its_members_in_compression(tmp_path):
    out = tmp_path / "sweep"
    res = runner.invoke(app, ["sweep", str(BAND), "--grid", "cell.aspect=0.6,0.8", "--set", "numerics.points=21",
                              "--set", "numerics.scheme=paper", "--set", "stop.t_end=0.01", "--workers", "2",
                              "--progress", "none", "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "warning: the wall of 1 of 2 members is in compression at some time" in res.output
    found = {}
    for member in (out / "members").iterdir():
        summary = json.loads((member / "summary.json").read_text())
        found[summary["scenario"]["cell"]["aspect"]] = summary.get("compression")
    assert found[0.8] is None and found[0.6]["first_time"] == 0.0


def test_check_says_so_of_the_start():
    res = runner.invoke(app, ["check", str(BAND)])
    assert res.exit_code == 0, res.output
    line = [x for x in res.stderr.splitlines() if x.startswith("warning: the wall is in compression")]
    assert line and "at t = 0 (nondimensional): sigma_theta down to -0.0" in line[0]
    res = runner.invoke(app, ["check", str(ROOT / "scenarios" / "fucus.toml")])
    assert res.exit_code == 0 and "compression" not in res.output
