"""``numerics.elements = "uniform"``: the spectral scheme on equal elements of degree 20
(``elements.uniform_breaks``), for a yield band, where the global basis' oscillations about
kappa_s's jump spread over the whole zone (docs/model.md section 14, "Both schemes converge to
the same answer on the band")."""
from pathlib import Path

import numpy as np
import pytest

import tipcli
from tipcli.common.errors import ScenarioError
from tipcli.core import elements
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

CASES = Path(__file__).resolve().parent / "stability" / "cases"
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
UNIFORM = {"numerics.elements": "uniform"}


@pytest.mark.parametrize("points, count", [(41, 8), (81, 16), (21, 4), (161, 32), (9, 2), (5, 2)])
def test_the_uniform_layout_has_an_element_for_every_five_output_spacings(points, count):
    breaks = elements.uniform_breaks(points)
    assert elements.uniform_count(points) == count and len(breaks) == count - 1
    assert [b.x for b in breaks] == pytest.approx(np.arange(1, count) / count, abs=1e-15)
    assert all(b.kind == elements.PATCHED for b in breaks)


def test_a_scenario_that_asks_for_uniform_elements_runs_the_spectral_scheme_on_them():
    built = build(load_scenario(CASES / "yield-band.toml", ['numerics.elements="uniform"']))
    stepper = built.stepper
    assert built.scenario.numerics.scheme == "spectral"  # auto: the option is the spectral scheme's
    assert "numerics.elements" in built.scenario.numerics.scheme_reason
    assert len(stepper.breaks) == 7 and stepper.collocation == 151  # 8 elements of degree 20
    assert stepper.describe()["geometry"].startswith("geometry: phi(s) at 151 nodes of 8 equal spectral elements")


@pytest.mark.parametrize("sets, says", [
    (['numerics.elements="even"'], "must be one of uniform"),
    (['numerics.elements="uniform"', 'numerics.scheme="paper"'], "does not use 'elements'"),
    (['numerics.elements="uniform"', 'growth_zone.boundary="material"'], "needs an open meridian"),
    (['numerics.elements="uniform"', 'numerics.end_condition="outflow"'], "extrapolated end condition"),
])
def test_uniform_elements_that_do_not_fit_the_scenario_are_refused_naming_the_key(sets, says):
    with pytest.raises(ScenarioError) as caught:
        build(load_scenario(CASES / "neck.toml", sets))
    assert caught.value.key == "numerics.elements" and says in str(caught.value)


def test_on_a_smooth_tip_uniform_elements_converge_to_the_global_basis_answer():
    """The main job (fucus.toml: a smooth shape) on 8 equal elements of degree 20 and on the global
    basis at 41 points: the same tip speed to 1e-6 and kappa_s to 1e-5 rms, each met."""
    own = tipcli.simulate(SCENARIOS / "fucus.toml", overrides={"output.every": 3.0})
    uniform = tipcli.simulate(SCENARIOS / "fucus.toml", overrides={**UNIFORM, "output.every": 3.0})
    assert len(uniform.built.stepper.breaks) == 7 and not own.built.stepper.breaks
    assert uniform.tip_speed == pytest.approx(own.tip_speed, rel=1e-6)
    k, k_own = uniform.profile["kappa_s"], own.profile["kappa_s"]
    assert np.sqrt(np.mean((k - k_own) ** 2)) / abs(k_own[0]) < 1e-5
    assert uniform.run.error_estimate["met"] and own.run.error_estimate["met"]


def test_across_a_yield_band_uniform_elements_say_they_miss_and_ask_for_no_more_points():
    """The yield band at 21 points (4 elements): its note names the layout and the order across the
    jump; the estimate misses 1e-3 and, at order 1/2 for kappa_s on any fixed layout, asks for no
    next run (points_next) that would not meet it either."""
    res = tipcli.simulate(CASES / "yield-band.toml", overrides={**UNIFORM, "numerics.points": 21})
    assert res.scheme == "spectral" and len(res.built.stepper.breaks) == 3
    est = res.run.error_estimate
    assert est["met"] is False and "points_next" not in est
    assert any("inside the 4 uniform elements" in n and "order 1/2" in n for n in res.notes)


def _rms_on_grid(run, other) -> float:
    """rms of the two runs' kappa_s on 201 points of x, over the first's |kappa_s(0)| (the
    estimate's measure), each on its own interpolant."""
    a, b = run.built.stepper, other.built.stepper
    x = np.linspace(0.0, 1.0, 201)
    ka = a.curvature_at(x * a.state.growth_length)
    kb = b.curvature_at(x * b.state.growth_length)
    return float(np.sqrt(np.mean((ka - kb) ** 2)) / abs(ka[0]))


@pytest.mark.slow
def test_on_the_yield_band_the_uniform_estimate_covers_the_difference_from_twice_the_elements():
    """The shipped yield band at 41 points (8 elements): its estimate of kappa_s lies above its rms
    difference from the run at 81 points (16 elements; measured 0.028 against 0.015), and its tip
    speed is within 0.3% of that run's (measured 0.16%), where the paper scheme at 41 points is
    2.7% off the paper scheme's own limit (about 20 s)."""
    coarse = tipcli.simulate(CASES / "yield-band.toml", overrides=UNIFORM)
    fine = tipcli.simulate(CASES / "yield-band.toml", overrides={**UNIFORM, "numerics.points": 81})
    assert len(fine.built.stepper.breaks) == 15
    difference = _rms_on_grid(coarse, fine)
    assert 1e-3 < difference < coarse.run.error_estimate["value"]
    assert coarse.tip_speed == pytest.approx(fine.tip_speed, rel=3e-3)
