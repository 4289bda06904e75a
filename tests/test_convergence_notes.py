"""The spectral scheme says when its own coefficient tail shows the shape is not resolved to its
tolerance (a kink when mirrored at the pole), with the resolution it suggests."""
from pathlib import Path

import numpy as np

from tipcli.run import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCEN = Path(__file__).resolve().parent.parent / "scenarios"
SHORT = ["numerics.scheme=spectral", "numerics.points=17", "stop.t_end=0.5", "stop.rules=[]"]


def test_a_kink_at_the_pole_is_noted_with_a_suggested_resolution():
    # nu linear in s: a nonzero slope at the pole is a kink in the mirrored profile.
    built = build(load_scenario(SCEN / "fig9.toml", SHORT))
    simulate(built)
    notes = [n for n in built.notes if n.startswith("slow convergence")]
    assert len(notes) == 1 and "numerics.points = " in notes[0]
    suggested = int(notes[0].rsplit("numerics.points = ", 1)[1].split()[0])
    assert suggested > 17
    assert built.stepper.notes() == notes


def test_a_smooth_profile_gives_no_note():
    built = build(load_scenario(SCEN / "fig9.toml", SHORT + ["wall.flow_coupling.at_pole=0.25",
                                                             "wall.flow_coupling.at_end=0.25"]))
    simulate(built)
    assert not [n for n in built.notes if n.startswith("slow convergence")]


def test_the_curvature_error_estimate_follows_the_resolution():
    """``SpectralStepper.curvature_error_estimate``: small on a resolved shape, falling fast with
    the points, and of the size of the actual kappa_s error against a finer run."""
    from tipcli.core.model import GrowthModel, constant
    from tipcli.core.shapes import ellipse_tip
    from tipcli.core.spectral import SpectralStepper
    from tipcli.core.stepper import CellState

    s_n = 0.5 * np.pi
    model = GrowthModel(extensibility=lambda s, t, sn: np.exp(-0.5 * (np.asarray(s) / (0.4 * sn)) ** 2),
                        flow_coupling=constant(0.3), turgor=lambda t: 1.0, thickness=0.5)
    s = np.linspace(0.0, s_n, 101)
    out = {}
    for n in (9, 13, 33):
        st = CellState.from_outline(ellipse_tip(s_n, 0.8, 41))
        stepper = SpectralStepper(model, st, points=n, tolerance=1e-10, initial=ellipse_tip(s_n, 0.8, 1001))
        while st.time < 0.2:
            stepper.step(0.2)
        out[n] = (stepper.curvature_error_estimate(), stepper.curvature_at(s))
    ref = out[33][1]
    for n in (9, 13):
        actual = np.max(np.abs(out[n][1] - ref)) / np.max(np.abs(ref))
        assert actual < 10 * out[n][0], (n, actual, out[n][0])
        assert out[n][0] < 100 * max(actual, 1e-12), (n, actual, out[n][0])
    assert out[13][0] < 0.3 * out[9][0]
