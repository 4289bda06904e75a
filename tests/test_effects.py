"""A run computes only the effects its scenario declares; neutral effects change nothing."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
QUICK = ["numerics.scheme=paper", "numerics.points=21", "stop.t_end=0.2"]  # a step per evaluation


def _built(name, *overrides, path=None):
    return build(load_scenario(path or SCEN / f"{name}.toml", [*QUICK, *overrides]))


@pytest.fixture(scope="module")
def fucus_run():
    """fucus, as the two tests below read it: its built model and its run (only read, never changed)."""
    built = _built("fucus")
    return built, simulate(built)


@pytest.mark.xdist_group("effects_fucus")  # one worker runs ``fucus_run`` for both tests
def test_disabled_yield_threshold_is_not_computed(fucus_run):
    built, result = fucus_run
    assert built.model.yield_stress is None
    assert "no yield threshold" in built.model.stages()
    assert "yield_stress" not in result.field_evaluations
    assert np.all(result.final.yield_stress == 0)


@pytest.mark.xdist_group("effects_fucus")
def test_constant_profiles_are_evaluated_once_and_time_varying_every_step(fucus_run):
    _, result = fucus_run
    assert result.state.steps > 100
    assert result.field_evaluations["extensibility"] == 1
    assert result.field_evaluations["flow_coupling"] == 1
    pulsing = _built("pulsatile")
    res = simulate(pulsing)
    assert res.field_evaluations["extensibility"] >= res.state.steps
    assert res.field_evaluations["flow_coupling"] == 1


def _neutral_pair(tmp_path, extra):
    text = (SCEN / "fucus.toml").read_text()
    base = tmp_path / "base.toml"
    base.write_text(text.replace("flow_coupling = 0.5\n", ""))
    neutral = tmp_path / "neutral.toml"
    neutral.write_text(text.replace("flow_coupling = 0.5\n", extra))
    return simulate(_built("", path=base)), simulate(_built("", path=neutral))


def test_zero_yield_and_explicit_isotropic_wall_match_leaving_them_out(tmp_path):
    plain, neutral = _neutral_pair(tmp_path, "flow_coupling = 0.5\nyield_stress = 0.0\n")
    assert plain.state.steps == neutral.state.steps
    assert np.array_equal(plain.state.r, neutral.state.r)
    assert np.array_equal(plain.state.z, neutral.state.z)
    assert neutral.field_evaluations.get("yield_stress") == 1  # it was computed, once


def test_hill_wall_with_transverse_coefficients_matches_the_transverse_wall(tmp_path):
    text = (SCEN / "fucus.toml").read_text()
    hill = tmp_path / "hill.toml"
    hill.write_text(text.replace("flow_coupling = 0.5\n", "full = { F = 0.7, G = 0.7, H = 0.3 }\n"))
    tr = tmp_path / "tr.toml"
    tr.write_text(text.replace("flow_coupling = 0.5\n", "flow_coupling = 0.3\n"))
    a, b = simulate(_built("", path=hill)), simulate(_built("", path=tr))
    assert a.state.steps == b.state.steps
    assert np.allclose(a.state.r, b.state.r, atol=1e-12) and np.allclose(a.state.z, b.state.z, atol=1e-12)
    assert "Hill" in " ".join(_built("", path=hill).effects)


def test_time_varying_turgor_and_boundary_switch_are_applied(tmp_path):
    text = (SCEN / "fucus.toml").read_text()
    p = tmp_path / "turgor.toml"
    p.write_text(text.replace("turgor = 1.0", "turgor = { phases = [ { value = 1.0 }, { at = 0.1, value = 0.0001 } ] }"))
    built = _built("", path=p)
    res = simulate(built)
    v = {round(r["t"], 6): r["tip_speed"] for r in res.history}
    early = [s for t, s in v.items() if t < 0.1]
    late = [s for t, s in v.items() if t > 0.11]
    assert min(early) > 10 * max(late)  # growth all but stops when turgor drops
    assert "varies in time" in built.effects[1]
