"""A smooth shape the default points do not resolve yet: the spectral run's estimate (the
difference from a coarser run, no order to extrapolate by) misses, and a default whose points
tipcli chose is made again at twice the intervals until its own estimate meets the stated
accuracy (``ladder.unresolved_suggestion``, ``ladder.doubled_points``; docs/model.md section 13).

The case: the stability suite's narrow ring (a hemisphere, flow coupling 0.5) with a Gaussian ring
of extensibility in place of the cos2 one: standard deviation 0.02 at x = 0.3 over an offset of
0.05. It is smooth (no support edge for an element boundary), but at 41 points its series does not
resolve it: 0.048 rms off in kappa_s and 1.1% in tip speed, where the run said "not met" and
suggested nothing."""
from pathlib import Path

import numpy as np
import pytest

import tipcli
from tipcli.running.loop import simulate as step_loop
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASE = Path(__file__).parent / "stability" / "cases" / "narrow-ring.toml"
RING = '{ profile = "gaussian", scale = 1.0, center = 0.3, width = 0.02, offset = 0.05 }'


def _gaussian_ring(tmp_path, points: bool) -> Path:
    text = CASE.read_text()
    cos2 = '{ profile = "cos2", scale = 1.0, center = 0.3, width = 0.05, offset = 0.05 }'
    assert cos2 in text and "points = 41" in text
    text = text.replace(cos2, RING)
    path = tmp_path / "gaussian-ring.toml"
    path.write_text(text if points else text.replace("points = 41", ""))
    return path


def _reference(path: Path):
    built = build(load_scenario(path, ["numerics.points=401", "numerics.tolerance=1e-10"]))
    return built, step_loop(built)


def _error(res, built) -> float:
    x = res.profile["s"] / res.profile["s"][-1]
    exact = built.stepper.curvature_at(x * built.stepper.state.growth_length)
    return float(np.sqrt(np.mean((res.profile["kappa_s"] - exact) ** 2)) / abs(exact[0]))


def test_a_default_that_does_not_resolve_a_smooth_ring_is_made_again_until_it_meets(tmp_path):
    path = _gaussian_ring(tmp_path, points=False)
    res = tipcli.simulate(path)
    runs = res.run.refined_from["runs"]
    assert [r["points"] for r in runs] == [41, 81, 161]
    assert [r["made_again"]["points"] for r in runs] == [81, 161, 321]
    assert res.scheme == "spectral" and res.built.scenario.numerics.points == 321
    estimate = res.run.error_estimate
    assert estimate["met"] and "points_next" not in estimate
    assert any("the default 41 points left kappa_s about" in n and "numerics.points = 81" in n for n in res.notes)
    built, reference = _reference(path)
    error = _error(res, built)
    assert error < 1e-4 and estimate["value"] >= error
    assert res.tip_speed == pytest.approx(reference.tip_speed, rel=1e-4)
    first = runs[0]
    assert abs(first["tip_speed"] / reference.tip_speed - 1) > 0.005  # the first run was far off
    assert res.run.refined_from["error_estimate"]["suggestion"].startswith("its points do not resolve the shape yet")


def test_a_scenario_that_sets_its_points_is_told_to_double_them(tmp_path):
    path = _gaussian_ring(tmp_path, points=True)
    res = tipcli.simulate(path)
    assert res.run.refined_from is None and res.built.scenario.numerics.points == 41
    estimate = res.run.error_estimate
    assert not estimate["met"] and estimate["missed_by"] > 10
    assert "numerics.points = 81, twice the intervals" in estimate["suggestion"]
    assert any("misses the stated accuracy" in w and "numerics.points = 81, twice the intervals" in w
               for w in res.warnings)


def test_a_run_made_again_that_takes_longer_than_predicted_stops_at_what_is_left(tmp_path, monkeypatch):
    """The runs made again may take REFINE_SECONDS in all, measured as well as predicted: a
    prediction can fall short (a moving narrow ring's run at 161 points took 440 s where its
    81-point run predicted 18). Here the prediction is made to fall short on purpose (1 ms for the
    81-point run), and what is left of a shortened allowance (20 ms, at least 0.1 s) stops it: the
    41-point run stands, and the warning says why."""
    from tipcli.accuracy import ladder
    from tipcli.usecases import run as run_module

    monkeypatch.setattr(ladder, "seconds_at", lambda main, points: (1e-3, "as set by the test"))
    monkeypatch.setattr(run_module, "REFINE_SECONDS", 0.02)
    path = _gaussian_ring(tmp_path, points=False)
    res = tipcli.simulate(path)
    assert res.status == "completed" and res.built.scenario.numerics.points == 41
    assert res.run.refined_from is None
    kept = [w for w in res.warnings if w.startswith("the run made again at numerics.points = 81 failed")]
    assert kept and "the run's at 41 points" in kept[0]
    assert ("wall-clock budget of 0.1 s (the 0.000333333 min that a default's runs made again at more points or "
            "a finer tolerance may take in all)") in kept[0]
    assert not res.run.error_estimate["met"]  # the run that stands says it misses
