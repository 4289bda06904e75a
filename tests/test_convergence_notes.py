"""The spectral scheme says when its own coefficient tail shows the shape is not resolved to its
tolerance (a kink when mirrored at the pole), with the resolution it suggests."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.running.loop import simulate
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


CASES = Path(__file__).resolve().parent / "stability" / "cases"


def test_the_note_names_the_place_and_the_cause_and_what_converges_there():
    built = build(load_scenario(CASES / "yield-band.toml", ['numerics.scheme="spectral"']))
    simulate(built)
    (note,) = [n for n in built.stepper.notes() if n.startswith("slow convergence")]
    assert note.count("yield front of the wall at s = ") == 2 and ", t = 0.3" in note
    assert 'numerics.scheme = "paper"' in note and "more points barely help" in note


def test_on_elements_the_note_does_not_send_the_run_to_the_paper_scheme():
    """The narrow ring's support edges are element boundaries (core/elements.py), where the
    spectral scheme converges as on a smooth shape: its note, if any, names them and asks for
    points, not for the paper scheme."""
    built = build(load_scenario(CASES / "narrow-ring.toml", ['numerics.scheme="spectral"']))
    simulate(built)
    assert built.stepper.breaks
    for note in (n for n in built.stepper.notes() if n.startswith("slow convergence")):
        assert "on spectral elements with boundaries at x = 0.250, 0.350" in note
        assert 'numerics.scheme = "paper"' not in note and "numerics.points = " in note


def test_without_a_place_inside_the_zone_the_note_suggests_points():
    built = build(load_scenario(SCEN / "fig9.toml", SHORT))  # the flow coupling's kink at the pole only
    simulate(built)
    (note,) = [n for n in built.stepper.notes() if n.startswith("slow convergence")]
    assert "kink at the pole of the flow coupling" in note and "numerics.points = " in note
    assert 'numerics.scheme = "paper"' not in note


def _rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / abs(b[0]))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["yield-band"])
def test_what_the_note_suggests_converges_there(case):
    """The suggestion is verified: the paper scheme's curvature converges at the support edges and
    the yield fronts (successive differences at 41, 81, 161 points fall by three or more; measured
    4.0, 3.3, 3.5; at the yield band's fronts it slows beyond 161 points, 1.3 to 321, which the note
    says), faster than the spectral scheme's (2.8, 1.7, 1.4), and the spectral scheme at 161 points
    is farther from the paper scheme's 161 than that is from its own 81 (3.1e-2 against 1.8e-2 on
    the ring)."""
    x = np.linspace(0.0, 1.0, 201)
    out = {}
    for scheme in ("paper", "spectral"):
        for n in (41, 81, 161):
            built = build(load_scenario(CASES / f"{case}.toml", [f'numerics.scheme="{scheme}"', f"numerics.points={n}"]))
            res = simulate(built)
            assert res.status == "completed"
            out[scheme, n] = built.stepper.curvature_at(x * res.state.growth_length)
    paper = _rms(out["paper", 41], out["paper", 81]) / _rms(out["paper", 81], out["paper", 161])
    spectral = _rms(out["spectral", 41], out["spectral", 81]) / _rms(out["spectral", 81], out["spectral", 161])
    assert paper > 3.0 and paper > spectral, (paper, spectral)
    assert _rms(out["spectral", 161], out["paper", 161]) > _rms(out["paper", 81], out["paper", 161])
