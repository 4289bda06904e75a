"""The spectral scheme says when its own coefficient tail shows the shape is not resolved to its
tolerance (a kink when mirrored at the pole), with the resolution it suggests."""
from pathlib import Path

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
