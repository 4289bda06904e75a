"""`tipcli steady --mode full` on every member of the Fig. 8 and Fig. 9 sweeps: the tip speed of
the direct steady solve agrees with a long time-dependent spectral run of the same member at
the same points (both at the sweep's numerics.points)."""
from pathlib import Path

import pytest

from tipcli import api
from tipcli.core.spectral import SpectralStepper
from tipcli.paper import _sweep_members
from tipcli.scenario.build import build

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = [ROOT / "scenarios" / "sweeps" / "fig8-sweep.toml", ROOT / "scenarios" / "sweeps" / "fig9-sweep.toml"]
MEMBERS = [(f, overrides) for f in SWEEPS for _, overrides in _sweep_members(f, {})]


def long_run_tip_speed(sc, t_end=30.0):
    """V_n(0) of a time-dependent spectral run of the scenario at its own points to ``t_end``."""
    built = build(sc)
    state = built.state
    stepper = SpectralStepper(built.model, state, tolerance=1e-8)
    while state.time < t_end:
        stepper.step(t_end)
    return float(stepper.evaluate().velocity.normal[0])


def check(path, overrides):
    sc = api.load(path, overrides)
    full = api.steady(sc, mode="full", tolerance=1e-4)  # met at the sweep's numerics.points
    assert full.extra["collocation_points"] == sc.numerics.points and full.extra["error_estimate"]["met"]
    reference = long_run_tip_speed(sc)
    assert full.tip_speed == pytest.approx(reference, rel=1e-4), (overrides, full.tip_speed, reference)


def test_the_oblate_fig8_member_converges_and_matches_a_long_run():
    """The member that stalled: the extensibility maximum at x = 0.5 (Phi(s_N) = 0.14 of its peak)."""
    check(SWEEPS[0], ["wall.extensibility.center=0.5"])


@pytest.mark.slow
@pytest.mark.parametrize("path,overrides", MEMBERS, ids=[f"{p.stem}-{i}" for i, (p, _) in enumerate(MEMBERS)])
def test_every_sweep_member_matches_a_long_run(path, overrides):
    check(path, overrides)


def check_estimate(path, overrides):
    """The error estimate at the sweep's points (from them and 2N - 1) bounds the tip speed's
    difference from a 65-point solve, and the refined answer meets the default tolerance."""
    from tipcli.core.steady_full import FULL_TOLERANCE

    sc = api.load(path, overrides)
    full = api.steady(sc, mode="full")
    est = full.extra["error_estimate"]
    first_points, first_speed, first_estimate = est["steps"][0]
    assert first_points == sc.numerics.points
    reference = api.steady(sc, mode="full", collocation=65, tolerance=1.0).tip_speed
    assert abs(first_speed - reference) / reference <= first_estimate, (overrides, first_speed, reference)
    assert est["met"] and est["tip_speed"] <= FULL_TOLERANCE
    assert full.extra["collocation_points"] == est["points"]
    assert abs(full.tip_speed - reference) / reference <= est["tip_speed"] + first_estimate
    return est


def test_the_full_steady_estimate_bounds_the_error_of_a_graded_member_and_refines_it():
    est = check_estimate(SWEEPS[1], ["wall.flow_coupling.at_pole=0.0", "wall.flow_coupling.at_end=0.5"])
    from tipcli.core.steady_full import FULL_TOLERANCE

    assert est["steps"][0][2] > FULL_TOLERANCE  # at 31 points its estimate is above the default: it refined
    assert est["points"] > 31


def test_a_tolerance_that_cannot_be_met_is_reported_not_met():
    sc = api.load(SWEEPS[1], ["wall.flow_coupling.at_pole=0.0", "wall.flow_coupling.at_end=0.5"])
    full = api.steady(sc, mode="full", collocation=33, tolerance=1e-12)
    est = full.extra["error_estimate"]
    assert not est["met"] and est["tip_speed"] > 1e-12 and est["points"] <= 129


@pytest.mark.slow
@pytest.mark.parametrize("path,overrides", MEMBERS, ids=[f"{p.stem}-{i}" for i, (p, _) in enumerate(MEMBERS)])
def test_every_sweep_members_error_estimate_bounds_its_difference_from_65_points(path, overrides):
    check_estimate(path, overrides)
