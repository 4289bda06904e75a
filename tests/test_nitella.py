"""scenarios/nitella.toml: a fully anisotropic (Hill) wall that yields more easily along the meridian."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "nitella.toml"
ISOTROPIC_G = 'wall.full.G={ profile = "linear", at_pole = 0.5, at_end = 0.5 }'  # F = G = H = 1/2


def run(*overrides):
    built = build(load_scenario(SCENARIO, ["numerics.points=21", "stop.t_end=1.5", *overrides]))
    result = simulate(built)
    assert result.status == "completed", result.stop_reason
    return built, result


def test_hill_wall_extends_along_the_meridian_and_the_tip_elongates():
    _, hill = run()
    _, iso = run(ISOTROPIC_G)
    ev = hill.final
    # Isotropic in its plane at the pole (F = G there), so the two strain rates agree at the pole ...
    assert ev.rates.s[0] == pytest.approx(ev.rates.theta[0], rel=1e-9)
    # ... and on the flank the wall extends faster along the meridian although it carries more
    # circumferential stress: the Nitella signature (A < 0 where S > 0).
    flank = slice(1, None)
    assert np.all(ev.sigma_theta[flank] > ev.sigma_s[flank])
    assert np.all(ev.rates.s[flank] > ev.rates.theta[flank])
    # The isotropic wall of the same cell grows circumferentially faster on the flank (A = 3S > 0).
    assert np.all(iso.final.rates.theta[flank] > iso.final.rates.s[flank])
    # So the Hill cell elongates: its tip runs ahead, narrows and sharpens, while the isotropic
    # one swells.
    assert hill.state.tip_position - 1.0 > 1.5 * (iso.state.tip_position - 1.0)
    assert hill.state.r.max() < 1.0 < iso.state.r.max()
    assert ev.geom.kappa_s[0] > 1.3 * iso.final.geom.kappa_s[0]
