"""A run that misses its stated accuracy says what would meet it (``accuracy.ladder.points_suggestion``):
the points at the order its own estimate took, checked by running them, or that they are out of
reach, or that its coarser runs were too coarse to show an order."""
import math
import re

import pytest

import tipcli
from tipcli.accuracy.ladder import SUGGEST_AT_MOST, miss_line

PAPER = {"numerics.scheme": "paper"}


def _run(name, **over):
    return tipcli.simulate(name, overrides={**PAPER, **over})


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
    assert needed > SUGGEST_AT_MOST
    assert f"would need about N = {needed:.2g} points" in est["suggestion"]
    assert "out of practical reach" in est["suggestion"]
    line = miss_line(est)
    assert f"its tip speed differs from the coarser run's by {100 * est['tip_speed_difference']:.2g}%" in line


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
