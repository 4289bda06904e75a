"""A run's error estimate looks back over its states (``Scheme.largest_error_estimate``), and a
default that misses its stated accuracy is made again at more points (``usecases.run``,
``ladder.points_next``; docs/model.md section 13).

The case: the stability suite's zone-shrink tip made more prolate (aspect 2.5) and more anisotropic
(flow coupling 0.95). At 41 points the spectral series' tail reaches 4.8e-3 at t = 0.23 and falls to
5e-5 by t = 1, while the zone's end, whose slope has no curvature diffusion, keeps an error of
1.7e-3 made on the way: 2.6e-4 rms, five times the tail."""
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

import tipcli

CASE = Path(__file__).parent / "stability" / "cases" / "zone-shrink.toml"
HARDER = {"cell.aspect": 2.5, "wall.flow_coupling": 0.95}


def _error(run, reference) -> float:
    """rms kappa_s of ``run`` against ``reference`` on the run's own points, over |kappa_s(0)|."""
    x = run.profile["s"] / run.profile["s"][-1]
    xr = reference.profile["s"] / reference.profile["s"][-1]
    exact = CubicSpline(xr, reference.profile["kappa_s"])(x)
    return float(np.sqrt(np.mean((run.profile["kappa_s"] - exact) ** 2)) / abs(exact[0]))


def _reference():
    return tipcli.simulate(CASE, overrides={**HARDER, "numerics.points": 121, "numerics.tolerance": 1e-10})


def test_an_error_made_while_the_state_was_poorly_resolved_is_in_the_estimate():
    res = tipcli.simulate(CASE, overrides=HARDER)  # the file sets 41 points: exactly that many run
    error = _error(res, _reference())
    final_tail = res.built.stepper.error_estimate()
    largest, when = res.built.stepper.largest_error_estimate()
    assert res.scheme == "spectral" and res.built.scenario.numerics.points == 41
    assert final_tail < error / 3 < largest / 10  # the final state's tail alone would not cover it
    assert 0.1 < when < 0.5
    estimate = res.run.error_estimate
    assert "resolved only to" in estimate["basis"] and f"t = {when:.4g}" in estimate["basis"]
    assert estimate["value"] >= error  # covered
    assert any("misses the stated accuracy" in w and "numerics.points = 81" in w for w in res.warnings)


def test_a_default_that_misses_is_made_again_at_more_points_until_it_meets(tmp_path):
    text = CASE.read_text()
    assert "points = 41" in text
    left = tmp_path / "shrink.toml"
    left.write_text(text.replace("points = 41", "").replace("aspect = 1.5", "aspect = 2.5")
                    .replace("flow_coupling = 0.9", "flow_coupling = 0.95"))
    res = tipcli.simulate(left)
    first = res.run.refined_from["runs"][0]
    assert first["points"] == 41 and first["made_again"]["points"] == 81
    assert first["tip_speed_error"] is None  # no yield place: made again for kappa_s
    assert any("the default 41 points left kappa_s about" in n and "numerics.points = 81" in n for n in res.notes)
    estimate = res.run.error_estimate
    assert res.built.scenario.numerics.points == 81 and estimate["met"] and "points_next" not in estimate
    error = _error(res, _reference())
    assert error < 1e-4 and estimate["value"] >= error
    assert not any("misses the stated accuracy" in w for w in res.warnings)


def test_a_default_that_meets_is_not_made_again(tmp_path):
    left = tmp_path / "shrink.toml"
    left.write_text(CASE.read_text().replace("points = 41", ""))
    res = tipcli.simulate(left)
    assert res.run.refined_from is None and res.run.error_estimate["met"]
    assert res.built.scenario.numerics.points == 41


def test_check_says_a_default_without_points_may_be_made_again(tmp_path):
    from typer.testing import CliRunner

    from tipcli.cli import app

    left = tmp_path / "shrink.toml"
    left.write_text(CASE.read_text().replace("points = 41", ""))
    said = "numerics.points is left to tipcli: where the run's estimate misses the stated accuracy"
    res = CliRunner().invoke(app, ["check", str(left)])
    assert res.exit_code == 0 and said in res.output and "after the 41 points predicted here" in res.output
    res = CliRunner().invoke(app, ["check", str(CASE)])  # the file sets its points
    assert res.exit_code == 0 and "left to tipcli" not in res.output


def test_across_a_yield_place_kappa_s_asks_for_no_more_points(monkeypatch):
    """Across a yield front kappa_s's rms converges at order 1/2 on any fixed grid: a default is
    made again there for its tip speed only, never for kappa_s, even where the coarse runs were too
    coarse to show an order (then the suggestion alone would be twice the intervals)."""
    from tipcli.accuracy import ladder

    monkeypatch.setattr(ladder, "_unseen_order", lambda *a, **k: "observed 0.10")
    res = tipcli.simulate("yield-band", overrides={"stop.t_end": 0.02, "numerics.points": 21})
    estimate = res.run.error_estimate
    assert not estimate["met"] and any(p.startswith("yield front") for p in estimate["non_smooth"])
    assert "numerics.points = 41 gives an estimate to go by" in estimate["suggestion"]
    assert "points_next" not in estimate
