"""A run that misses its stated accuracy says what would meet it (``accuracy.ladder.points_suggestion``):
the points at the order its own estimate took, checked by running them, or that they are out of
reach, or that its coarser runs were too coarse to show an order."""
import math
import re
from types import SimpleNamespace

import pytest

import tipcli
from tipcli.accuracy.ladder import miss_line
from tipcli.scenario.load import MAX_POINTS

PAPER = {"numerics.scheme": "paper"}


def _run(name, **over):
    """The run at the points given (41 where none are: the shipped yield band leaves them to tipcli)."""
    return tipcli.simulate(name, overrides={**PAPER, "numerics.points": 41, **over})


def test_the_points_it_suggests_meet_the_accuracy():
    """Fig. 7 at N = 11 misses 1e-3 (its floor is 0.5/(N - 1)^2); at second order the estimate asks
    for N - 1 scaled by the square root of the miss, and a run there meets it against the analytic
    steady state."""
    coarse = _run("steady-convergence", **{"numerics.points": 11})
    est = coarse.run.error_estimate
    assert est["met"] is False and est["order"] == pytest.approx(2.0)
    match = re.search(r"numerics\.points = (\d+) should meet it at the order 2 the estimate took", est["suggestion"])
    assert match, est["suggestion"]
    needed = int(match.group(1))
    assert needed == 1 + math.ceil(10 * math.sqrt(est["value"] / 1e-3))
    assert est["suggestion"] in miss_line(est)
    assert any(est["suggestion"] in w for w in coarse.warnings)
    fine = _run("steady-convergence", **{"numerics.points": needed})
    assert fine.run.error_vs_analytic <= 1e-3 < coarse.run.error_vs_analytic
    assert fine.run.error_estimate["met"] is True and "suggestion" not in fine.run.error_estimate


def test_at_a_yield_front_it_says_the_points_are_out_of_reach():
    res = _run("yield-band")
    est = res.run.error_estimate
    assert est["met"] is False and est["order"] == 0.5
    needed = 1 + math.ceil(40 * (est["value"] / 1e-3) ** 2)
    assert needed > MAX_POINTS
    assert f"would need about N = {needed:.2g} points" in est["suggestion"]
    assert "out of practical reach" in est["suggestion"]
    line = miss_line(est)
    assert f"its tip speed differs from the coarser run's by {100 * est['tip_speed_difference']:.2g}%" in line
    assert any(p.startswith("yield jump of the wall (kappa_s ") for p in est["non_smooth"])


def _tip_speed_points(est) -> int:
    match = re.search(r"numerics\.points = (\d+) should bring it below 1%", est["tip_speed_suggestion"])
    assert match, est.get("tip_speed_suggestion")
    return int(match.group(1))


def test_a_suggestion_costs_the_run_own_time_scaled_by_its_scheme_cost_model():
    """The paper scheme's steps grow like (N - 1)^2 (its stable step goes as the spacing squared),
    so a suggestion's time is the run's own, times that and its cost per step at either
    resolution (``seconds_at``); a suggestion within the points a scenario takes and the time a run
    may take is offered as a run to make, whatever its points (827 here, beyond the 641 that were
    once the most a suggestion offered)."""
    from tipcli.accuracy.ladder import Config, seconds_at
    from tipcli.core.cost import paper_cost

    short = {"stop.t_end": 0.004}
    coarse, fine = (_run("yield-band", **short, **{"numerics.points": n}) for n in (41, 161))
    assert fine.run.state.steps / coarse.run.state.steps == pytest.approx((160 / 40) ** 2, rel=0.05)
    run = SimpleNamespace(config=Config("paper", 161, None), wall_seconds=2.0)
    seconds, how = seconds_at(run, 641)
    per = paper_cost(641, None).seconds / paper_cost(161, None).seconds
    assert seconds == pytest.approx(2.0 * 16.0 * per) and how == "with steps growing like (N - 1)^2"
    est = fine.run.error_estimate
    match = re.search(r"numerics\.points = (\d+) should meet it at the order 0\.5 the estimate took \(about ([\d.]+) s at "
                      r"this run's cost, with steps growing like \(N - 1\)\^2\)", est["suggestion"])
    assert match, est["suggestion"]
    needed = int(match.group(1))
    assert 641 < needed <= MAX_POINTS and needed == 1 + math.ceil(160 * (est["value"] / 1e-3) ** 2)
    assert float(match.group(2)) == pytest.approx(seconds_at(SimpleNamespace(
        config=Config("paper", 161, None), wall_seconds=fine.run.wall_seconds), needed)[0], rel=0.01)


def test_across_a_yield_jump_it_says_what_the_tip_speed_needs():
    """The yield band at 41 points: kappa_s's rms is out of reach, but the tip speed converges at
    first order, so the warning adds the points that bring the tip speed's error (its difference
    from the 21-point run, at first order) to half of 1%; a run where the tip speed's difference
    is below 1% (the 1-percent note's own threshold) adds nothing; without a yield jump (the Fig. 7
    case) there is no such line."""
    from tipcli.accuracy.ladder import TIP_SPEED_NOTE, Config, tip_speed_suggestion

    res = _run("yield-band")
    est = res.run.error_estimate
    assert any(est["tip_speed_suggestion"] in w for w in res.warnings)  # what the run prints
    error = est["tip_speed_difference"]  # (N - 1) / (N_coarse - 1) = 2: the error at first order
    assert error > TIP_SPEED_NOTE
    assert _tip_speed_points(est) == 1 + math.ceil(40 * error / (TIP_SPEED_NOTE / 2))
    assert est["tip_speed_suggestion"] in miss_line(est)
    run = SimpleNamespace(config=Config("paper", 41, None), wall_seconds=1.0)
    assert tip_speed_suggestion(run, 0.9 * TIP_SPEED_NOTE) is None
    assert tip_speed_suggestion(SimpleNamespace(config=Config("spectral", 41, 1e-6), wall_seconds=1.0), 0.1) is None
    far = tip_speed_suggestion(run, 1.0)
    assert "would need about N = 8001 points" in far and 'numerics.elements = "uniform"' in far
    assert "tip_speed_suggestion" not in _run("steady-convergence", **{"numerics.points": 11}).run.error_estimate


@pytest.mark.slow
@pytest.mark.parametrize("t_end", [0.3, 0.15])
def test_the_points_it_suggests_bring_the_tip_speed_within_one_percent(t_end):
    """Run what the yield band's warning suggests for its tip speed against the first-order
    extrapolation of the paper scheme at 161 and 321 points (three minutes in all at t = 0.3, one
    at 0.15): within 1%, where the default 41 points are 2.7% off at t = 0.3 (after the fronts
    merged: about 210 points suggested, the converged tip speed about 0.2337) and 1.5% at 0.15
    (two fronts: about 120 points, 0.2881)."""
    end = {"stop.t_end": t_end}
    default = _run("yield-band", **end)
    needed = _tip_speed_points(default.run.error_estimate)
    fine = _run("yield-band", **end, **{"numerics.points": needed})
    v161 = _run("yield-band", **end, **{"numerics.points": 161}).tip_speed
    v321 = _run("yield-band", **end, **{"numerics.points": 321}).tip_speed
    converged = v321 - (v161 - v321)
    assert abs(fine.tip_speed / converged - 1.0) < 0.01 < abs(default.tip_speed / converged - 1.0)


def test_before_the_band_closes_its_fronts_say_what_the_tip_speed_needs_and_the_default_runs_it():
    """The yield band at t = 0.15 (two fronts, no jump across the gap yet): the tip speed converges
    at about first order at a yield front too, so the 41-point run's warning names the points that
    bring it within 1%, and the default (its points left to tipcli) runs towards them in steps of
    at most twice the intervals: a note says so, the first run is kept in ``refined_from`` and the
    last run's own estimate finds its tip speed within half of 1%, the margin the suggestion takes
    (41, 81, then about 120 points)."""
    end = {"stop.t_end": 0.15}
    est = _run("yield-band", **end).run.error_estimate
    assert est["tip_speed_suggestion"].startswith("where kappa_s jumps at a yield front no fixed grid resolves it")
    assert est["tip_speed_place"] == "yield front" and est["tip_speed_error"] > 0.01
    assert est["tip_speed_next"]["points"] == min(_tip_speed_points(est), 81)  # at most twice the intervals
    auto = tipcli.simulate("yield-band", overrides=end)
    assert auto.run.refined_from["points"] == 41
    assert auto.run.refined_from["runs"][0]["made_again"]["points"] == est["tip_speed_next"]["points"]
    assert any(n.startswith("at the yield fronts the default 41 points left the tip speed about") for n in auto.notes)
    again = auto.run.error_estimate
    assert again["tip_speed_difference"] < 0.005 and "tip_speed_next" not in again


def test_coarser_runs_too_coarse_to_show_an_order_ask_for_twice_the_intervals():
    res = _run("fucus", **{"numerics.points": 21, "stop.t_end": 0.5})
    est = res.run.error_estimate
    observed = float(re.search(r"observed (-?[\d.]+)", est["basis"]).group(1))
    assert observed < 0.5 and est["order"] == 0.5  # raised to the least order the estimate takes
    assert est["suggestion"] == (f"the runs it compares are too coarse to show the paper scheme's order (observed "
                                 f"{observed:.2f}): numerics.points = 41 gives an estimate to go by")


def test_durations_read_as_the_accuracy_verdict_prints_them_and_beyond():
    from tipcli.accuracy.ladder import _duration

    assert [_duration(x) for x in (0.25, 5.0, 600.0, 10800.0, 5 * 86400.0, 6.2e4 * 3.15e7)] == [
        "250 ms", "5.0 s", "10 min", "3.0 h", "5 days", "6.2e+04 years"]
