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
    full = api.steady(sc, mode="full")  # at the sweep's numerics.points
    assert full.extra["collocation_points"] == sc.numerics.points
    reference = long_run_tip_speed(sc)
    assert full.tip_speed == pytest.approx(reference, rel=1e-4), (overrides, full.tip_speed, reference)


def test_the_oblate_fig8_member_converges_and_matches_a_long_run():
    """The member that stalled: the extensibility maximum at x = 0.5 (Phi(s_N) = 0.14 of its peak)."""
    check(SWEEPS[0], ["wall.extensibility.center=0.5"])


@pytest.mark.slow
@pytest.mark.parametrize("path,overrides", MEMBERS, ids=[f"{p.stem}-{i}" for i, (p, _) in enumerate(MEMBERS)])
def test_every_sweep_member_matches_a_long_run(path, overrides):
    check(path, overrides)
