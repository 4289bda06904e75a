"""core.nonsmooth finds where the solution is not smooth: profile kinks and support edges (on the
profile itself), a kink at the pole, yield fronts and necks of a state."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tipcli.core import nonsmooth
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASES = Path(__file__).resolve().parent / "cases"
X = np.linspace(0.0, 1.0, nonsmooth.SAMPLES)


def cos2(x, center, width):
    u = np.abs(x - center)
    return np.where(u < width, np.cos(0.5 * np.pi * u / width) ** 2, 0.0)


@pytest.mark.parametrize("center, width, edges", [(0.0, 0.8, [0.8]), (0.3, 0.05, [0.25, 0.35]),
                                                  (0.5, 0.2, [0.3, 0.7])])
def test_the_support_edges_of_a_cos2_window(center, width, edges):
    found = nonsmooth.profile_breaks(0.05 + cos2(X, center, width))
    assert [c for _, c in found] == [nonsmooth.SUPPORT_EDGE] * len(edges)
    assert [x for x, _ in found] == pytest.approx(edges, abs=2e-3)


def test_a_corner_of_a_table_and_a_slope_at_the_pole():
    table = np.interp(X, [0.0, 0.4, 1.0], [1.0, 1.0, 0.2])  # flat, then a corner at 0.4
    assert [(round(x, 3), c) for x, c in nonsmooth.profile_breaks(table)] == [(0.4, nonsmooth.PROFILE_KINK)]
    linear = 0.2 + 0.4 * X
    assert nonsmooth.profile_breaks(linear) == [(0.0, nonsmooth.POLE_KINK)]


@pytest.mark.parametrize("values", [np.exp(-0.5 * (X / 0.07) ** 2), np.full_like(X, 0.5),
                                    cos2(X, 0.0, 1.0), 1.0 / (1.0 + np.exp(-(X - 0.5) / 0.05))])
def test_smooth_profiles_have_no_breaks(values):
    assert nonsmooth.profile_breaks(values) == []


def test_the_yield_fronts_of_a_band_that_stops_yielding():
    built = build(load_scenario(CASES / "yield-band.toml"))
    st = built.stepper.state
    ev = built.stepper.evaluate()
    fronts = [p for p in nonsmooth.state_places(ev, st.s, 0.0) if p.cause == nonsmooth.YIELD_FRONT]
    assert len(fronts) == 2
    g = ev.rates.effective_stress - ev.yield_stress
    for p in fronts:  # sigma_e = sigma_y there, to the grid's linear interpolation
        assert abs(np.interp(p.s, st.s, g)) < 1e-12
        assert np.min(np.abs(st.s - p.s)) < st.spacing
    inside = (st.s > fronts[0].s) & (st.s < fronts[1].s)
    assert np.all(g[inside] < 0) and np.all(g[~inside] > 0)


def test_a_neck_is_named_with_its_curvature():
    built = build(load_scenario(CASES / "neck.toml", ['numerics.scheme="spectral"', "stop.t_end=1.0"]))
    from tipcli.running.loop import simulate

    simulate(built)
    necks = [p for p in built.stepper.places() if p.cause == nonsmooth.NECK]
    assert len(necks) == 1 and 0.75 < necks[0].x < 0.95
    assert "kappa_s = -" in necks[0].describe()
