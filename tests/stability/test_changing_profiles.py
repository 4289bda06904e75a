"""Profiles that change in time (docs/model.md section 14): beaded.toml's support edge stays put
while its kind changes with the schedule's amplitudes; the spectral scheme on elements converges
there, at about second order while the narrow profile is alone (the wall carries a kink outward
from the edge), where its global basis does not. moving-ring.toml's edge moves, and an element
boundary with it (the nodes on a moving frame): it converges to the time integration's level."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tipcli.core.spectral import SpectralStepper
from tipcli.core.stepper import CellState
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build, initial_outline

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
X = np.linspace(0.0, 1.0, 401)


def beaded(nodes: int, t_end: float, **kw):
    """(tip speed, kappa_s on X, the stepper) of beaded.toml to t_end on ``nodes`` nodes."""
    built = build(load_scenario(SCENARIOS / "beaded.toml", ['numerics.scheme="spectral"', f"stop.t_end={t_end}"]))
    sc = built.scenario
    state = CellState.from_outline(initial_outline(sc))
    built.stepper = SpectralStepper(built.model, state, points=nodes, initial=initial_outline(sc, 1001),
                                    horizon=t_end, **kw)
    built.state = state
    res = simulate(built)
    assert res.status == "completed"
    return float(built.stepper.evaluate().velocity.normal[0]), built.stepper.curvature_at(X * state.growth_length), \
        built.stepper


def _rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / abs(b[0]))


@pytest.mark.slow
def test_beaded_converges_on_elements_whose_kind_changes():
    """At t = 1.5 (the narrow profile alone since t = 1.3): measured 5.3e-3, 2.3e-3, 1.2e-3 rms at
    61, 91, 121 nodes against 181 (about second order), the tip speed to 4e-6; the global basis
    3.1e-2 and 1.2e-2 at 41 and 81 points, the paper scheme 1.5e-2 and 5.3e-3 at 81 and 161."""
    v61, k61, s61 = beaded(61, 1.5)
    v91, k91, _ = beaded(91, 1.5)
    v121, k121, _ = beaded(121, 1.5)
    assert [b.kind for b in s61.breaks] == ["upwind"] and s61.breaks[0].x == pytest.approx(0.5, abs=1e-12)
    d61, d91 = _rms(k61, k121), _rms(k91, k121)
    assert d61 < 1e-2 and d91 < 0.6 * d61, (d61, d91)
    assert abs(v61 / v121 - 1) < 2e-5 and abs(v91 / v121 - 1) < 2e-5
    v_global, k_global, _ = beaded(81, 1.5, breaks=[])
    assert _rms(k_global, k121) > 1.5 * d61  # the global basis at 81 points is further off than elements at 61


def moving_ring(nodes: int, t_end: float):
    """(tip speed, kappa_s on X, the stepper) of moving-ring.toml to t_end (no stopping rule)."""
    built = build(load_scenario(SCENARIOS / "moving-ring.toml", ['numerics.scheme="spectral"', f"stop.t_end={t_end}",
                                                                 "stop.rules=[]"]))
    sc = built.scenario
    state = CellState.from_outline(initial_outline(sc))
    built.stepper = SpectralStepper(built.model, state, points=nodes, initial=initial_outline(sc, 1001),
                                    horizon=t_end)
    built.state = state
    res = simulate(built)
    assert res.status == "completed"
    return float(built.stepper.evaluate().velocity.normal[0]), built.stepper.curvature_at(X * state.growth_length), \
        built.stepper


@pytest.mark.slow
def test_the_moving_ring_converges_on_elements_that_move_with_its_edge():
    """The ring's outer edge moves from x = 0.6 to 0.9 by t = 0.6; an upwind boundary moves with it
    (a patched one stays put at x = 0.3). At t = 1, measured against 181 nodes: 1.5e-6 and 1.8e-6
    rms at 61 and 91 nodes (the time integration's level, tolerance 1e-6), tip speed within 7e-7;
    the paper scheme at 81 points is 2.0e-3 rms and 1.5e-4 in tip speed off."""
    v61, k61, s61 = moving_ring(61, 1.0)
    v91, k91, s91 = moving_ring(91, 1.0)
    assert s61.moving and s61.eq.ops.bounds[1:3] == pytest.approx([0.3, 0.9], abs=1e-9)
    assert _rms(k61, k91) < 2e-5 and abs(v61 / v91 - 1) < 5e-6
