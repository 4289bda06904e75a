"""Kinks in a profile's slope where the wall flows on both sides (tests/stability/cases/tent.toml,
the tent of plugins/tent.py: kinks at x = 0.1 and 0.6): the spectral scheme on kinked element
boundaries converges spectrally, and the paper scheme converges to the same answer (at first
order there). Slow validation runs (half a minute in all)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tipcli.core.spectral import SpectralStepper
from tipcli.core.stepper import CellState
from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build, initial_outline

CASE = Path(__file__).resolve().parent / "cases" / "tent.toml"
X = np.linspace(0.0, 1.0, 201)


def _elements(nodes: int):
    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', "numerics.tolerance=1e-10"]))
    sc = built.scenario
    state = CellState.from_outline(initial_outline(sc))
    built.stepper = SpectralStepper(built.model, state, points=nodes, tolerance=1e-10,
                                    initial=initial_outline(sc, 1001))
    built.state = state
    assert simulate(built).status == "completed"
    return float(built.stepper.evaluate().velocity.normal[0]), built.stepper.curvature_at(X * state.growth_length)


def _paper(points: int):
    built = build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}"]))
    res = simulate(built)
    assert res.status == "completed"
    return float(built.stepper.evaluate().velocity.normal[0]), built.stepper.curvature_at(X * res.state.growth_length)


def _rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / abs(b[0]))


@pytest.mark.slow
def test_kinked_elements_converge_spectrally_and_the_paper_scheme_towards_them():
    """Against 61 nodes at tolerance 1e-10 (measured: 1.4e-4, 2.9e-5, 3.6e-7 rms at 21, 31, 41
    nodes against 121): the error falls at least 40 times from 21 to 41 nodes. The paper scheme
    at 41 and 81 points is 1.5e-3 and 6.5e-4 rms from them, tip speed -1.2e-3 and -6.1e-4 (first
    order); its first-order extrapolation lands within 1e-5 of the elements' tip speed."""
    ref = _elements(61)
    errors = {n: _rms(_elements(n)[1], ref[1]) for n in (21, 41)}
    assert errors[41] < errors[21] / 40 and errors[41] < 2e-6, errors
    (v41, k41), (v81, k81) = _paper(41), _paper(81)
    assert _rms(k81, ref[1]) < 0.6 * _rms(k41, ref[1]) and _rms(k81, ref[1]) < 1e-3
    assert abs(v81 / ref[0] - 1) < 1e-3 and abs((2 * v81 - v41) / ref[0] - 1) < 1e-5
