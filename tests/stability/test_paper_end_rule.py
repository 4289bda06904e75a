"""The paper scheme solves the paper's problem where the zone shrinks and at strong flow coupling.

MODEL.md section 10: when the moved growth zone is shorter than s_N, its end moved by V_n n like
every point and its curvature is extrapolated from inside the zone; the resting shank is not
pulled into the fit. The step counts the wall's own hoop response, so ``safety`` up to its declared
limit is stable at every flow coupling the scheme takes (docs/stability.md).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tipcli.core import stepper as paper
from tipcli.core.model import GrowthModel, constant
from tipcli.core.scheme import CellState
from tipcli.core.shapes import hemisphere_tip
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASES = Path(__file__).resolve().parent / "cases"


def _run(name, *overrides):
    built = build(load_scenario(CASES / name, list(overrides)))
    return built, simulate(built)


def test_a_shrinking_zone_is_continued_from_inside_not_from_the_shank():
    """Moved points on a circle of radius 1 whose arc falls short of s_N: the re-meshed zone runs on
    along the same circle to s_N (its end piece continued), and the shank points it now covers go."""
    s_n = 0.5 * np.pi
    st = CellState.from_outline(hemisphere_tip(1.0, s_n, 41))
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0,
                        thickness=0.5)
    stepper = paper.PaperStepper(model, st)
    shank_r, shank_z = st.shank_r.copy(), st.shank_z.copy()
    theta = np.linspace(0.0, 0.97 * s_n, 41)  # a zone 3% short of s_N on the unit circle
    stepper._advance(np.sin(theta), np.cos(theta))
    assert np.hypot(st.r, st.z)[:-2] == pytest.approx(np.ones(39), abs=1e-7)
    assert np.hypot(st.r, st.z)[-2:] == pytest.approx(np.ones(2), abs=1e-5)  # a cubic's continuation, 1.2 spacings
    assert np.arctan2(st.r[-1], st.z[-1]) == pytest.approx(s_n, abs=1e-4)  # it reaches s_N
    # the continued zone ends where the zone ended before: the resting shank is as it was
    assert np.array_equal(st.shank_r, shank_r) and np.array_equal(st.shank_z, shank_z)


def test_a_zone_end_that_moved_onto_its_shank_drops_the_points_it_covers():
    shank_r, shank_z = np.ones(6), -0.1 * np.arange(1.0, 7.0)
    r, z = paper._retreat(1.0, -0.26, shank_r, shank_z)  # past the second point, short of the third
    assert np.array_equal(z, shank_z[2:]) and np.array_equal(r, shank_r[2:])
    r, z = paper._retreat(1.0, 0.0, shank_r, shank_z)  # before the shank: nothing is covered
    assert np.array_equal(z, shank_z)


def test_the_zone_shrink_case_agrees_with_the_spectral_scheme():
    """Flow coupling 0.9 on a prolate tip: the zone shrinks in about a sixth of the steps. Pulling the
    shank into the spline gave tip speed 0.111 at 41 points; the rule of MODEL.md section 10 gives
    0.0816 (0.0810 at 81, 0.0807 at 161), the spectral scheme 0.08057 at 41 to 161 points."""
    shrunk = []
    advance = paper.PaperStepper._advance

    def counting(self, r, z):
        shrunk.append(float(np.sum(np.hypot(np.diff(r), np.diff(z)))) < self.state.growth_length)
        return advance(self, r, z)

    paper.PaperStepper._advance = counting
    try:
        _, res = _run("zone-shrink.toml", 'numerics.scheme="paper"')
    finally:
        paper.PaperStepper._advance = advance
    assert res.status == "completed"
    assert sum(shrunk) > 0.1 * len(shrunk)  # the case exercises the rule
    _, ref = _run("zone-shrink.toml", 'numerics.scheme="spectral"')
    assert res.tip_speed == pytest.approx(ref.tip_speed, rel=0.02)


@pytest.mark.slow
def test_the_zone_shrink_case_within_one_percent_at_81_points():
    _, res = _run("zone-shrink.toml", 'numerics.scheme="paper"', "numerics.points=81")
    _, ref = _run("zone-shrink.toml", 'numerics.scheme="spectral"', "numerics.points=81")
    assert res.tip_speed == pytest.approx(ref.tip_speed, rel=0.01)


def test_safety_at_its_limit_is_stable_at_flow_coupling_0_9():
    """At safety 1 and flow coupling 0.9 the step used to be unstable (tip speed -0.0007 against
    -0.150 at 0.25). Now the answer departs from the small-step limit only by the explicit step's
    first-order time error: linearly in the safety factor, and by less than 0.5%."""
    out = {}
    for safety in (0.25, 0.5, 1.0):
        _, res = _run("safety-high-coupling.toml", f"numerics.safety={safety}")
        assert res.status == "completed"
        out[safety] = np.array([res.tip_speed, float(res.final.geom.kappa_s[0])])
    half, whole = out[0.5] - out[0.25], out[1.0] - out[0.25]
    assert np.all(np.abs(whole) < 5e-3 * np.abs(out[0.25]))
    assert whole == pytest.approx(3.0 * half, rel=0.2)  # first order in dt: (1 - 0.25) / (0.5 - 0.25)


def test_the_step_counts_the_flow_coupling():
    """The wall's hoop response grows with the flow coupling: the step at nu = 0.9 is shorter than the
    excess-stress estimate alone gives, at nu = 0 it is that estimate."""
    steps = {}
    for nu in (0.0, 0.9):
        built = build(load_scenario(CASES / "safety-high-coupling.toml", [f"wall.flow_coupling={nu}"]))
        ev = built.stepper.evaluate()
        ratio = paper.hoop_diffusion(ev) / np.where(ev.rates.excess_stress > 0, ev.extensibility * np.abs(ev.sigma_s)
                                                      * (1 + ev.rates.excess_stress / ev.rates.effective_stress)
                                                      / ev.geom.kappa_theta ** 2, np.inf)
        steps[nu] = float(np.max(ratio))
    assert steps[0.0] < paper.HOOP_MARGIN < steps[0.9]


def test_a_safety_above_the_declared_limit_is_refused_by_the_scheme():
    st = CellState.from_outline(hemisphere_tip(1.0, 0.5 * np.pi, 21))
    model = GrowthModel(extensibility=constant(1.0), flow_coupling=constant(0.5), turgor=lambda t: 1.0,
                        thickness=0.5)
    limit = paper.PaperStepper.limits["safety"]
    paper.PaperStepper(model, st, safety=limit)
    with pytest.raises(ValueError, match="numerics.safety"):
        paper.PaperStepper(model, st, safety=1.01 * limit)
