"""A tip speed that falls towards nought, and the time integration's tolerance that tipcli chose.

An error-controlled integration at tolerance tol leaves the final tip speed uncertain by about
100 tol times the run's largest speed over the final one (``ladder.tip_speed_uncertainty``): where
growth comes to a halt that grows without bound. A run whose tolerance the scenario leaves to
tipcli, and whose tip speed that leaves more than 1% uncertain, is made again at the tolerance
that brings it within 1% (``ladder.tolerance_next``, ``usecases.run._next_run``).

The case: one yield front ahead of a resting end (tests/stability/cases/yield-front.toml) on a
flatter tip (aspect 0.614) with a yield stress of 2.286, whose tip speed falls from 0.146 to
3.7e-5 by t = 0.3 (benchmarks/audit_yield_front.py 31, its second case; docs/performance.md, "A
tip speed that falls to nought").
"""
from pathlib import Path

import pytest

import tipcli
from tipcli.accuracy.ladder import TOLERANCE_STEPS_EXPONENT, tolerance_next
from tipcli.running.loop import simulate as step_loop
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASE = Path(__file__).parent / "stability" / "cases" / "yield-front.toml"


def _stalling(tmp_path) -> Path:
    text = CASE.read_text()
    for old in ("aspect = 0.8", "width = 0.7", "flow_coupling = 0.5", "yield_stress = 1.15", "points = 41"):
        assert old in text
    path = tmp_path / "stalling.toml"
    path.write_text(text.replace("aspect = 0.8", "aspect = 0.614").replace("width = 0.7", "width = 0.624")
                    .replace("flow_coupling = 0.5", "flow_coupling = 0.233")
                    .replace("yield_stress = 1.15", "yield_stress = 2.286").replace("points = 41", "points = 21"))
    return path


@pytest.mark.parametrize("uncertainty, tolerance, finer", [
    (0.39, 1e-6, 1e-8),      # 0.39 x 1e-8 / 1e-6 = 0.0039, within 1%; 1e-7 leaves 3.9%
    (0.011, 1e-6, 1e-7),
    (0.1, 1e-6, 1e-7),       # exactly 1% at 1e-7
    (0.5, 1e-9, 1e-11),
])
def test_the_finer_tolerance_is_the_power_of_ten_that_brings_the_tip_speed_within_one_percent(
        uncertainty, tolerance, finer):
    step = tolerance_next(2.0, {"tip_speed_uncertainty": uncertainty}, tolerance)
    assert step["tolerance"] == pytest.approx(finer, rel=1e-12)
    assert uncertainty * step["tolerance"] / tolerance <= 0.01 < uncertainty * 10 * step["tolerance"] / tolerance
    assert step["seconds"] == pytest.approx(2.0 * (tolerance / finer) ** TOLERANCE_STEPS_EXPONENT)


@pytest.mark.parametrize("estimate, tolerance", [
    ({"tip_speed_uncertainty": 0.009}, 1e-6),   # within 1% already
    ({"tip_speed_uncertainty": None}, 1e-6),
    ({}, 1e-6),
    ({"tip_speed_uncertainty": 0.5}, None),      # a scheme without a tolerance
    ({"tip_speed_uncertainty": 2e4}, 1e-6),      # would need 1e-13, below TIP_SPEED_FINEST_TOLERANCE
])
def test_no_finer_tolerance_where_none_helps(estimate, tolerance):
    assert tolerance_next(1.0, estimate, tolerance) is None


def _tip_speed(path: Path, sets=()) -> float:
    built = build(load_scenario(path, list(sets)))
    return step_loop(built).tip_speed


@pytest.mark.slow
def test_a_tip_that_stalls_at_the_default_tolerance_is_made_again_finer(tmp_path):
    """The audit's case (about 25 s of CPU; the default suite's case is
    test_followed_front.py's tip near a halt)."""
    path = _stalling(tmp_path)
    res = tipcli.simulate(path)
    first = res.run.refined_from["runs"][0]
    assert first["tolerance"] == 1e-6 and first["tip_speed_uncertainty"] > 0.3
    assert first["made_again"]["tolerance"] == pytest.approx(1e-8) and "points" not in first["made_again"]
    assert res.built.stepper.tolerance == pytest.approx(1e-8) and res.built.scenario.numerics.points == 21
    assert res.run.error_estimate["tip_speed_uncertainty"] < 0.01
    assert any("left it uncertain by about 39%" in n and "numerics.tolerance = 1e-08" in n for n in res.notes)
    assert not any("brings that below" in n for n in res.notes)  # the final run's tip speed needs no note
    reference = _tip_speed(path, ["numerics.tolerance=1e-10"])
    assert abs(first["tip_speed"] / reference - 1) > 0.01  # the first run was more than 1% off
    assert abs(res.tip_speed / reference - 1) < 1e-3
