"""The scheme seam: schemes declare their options and capabilities (checked when registered), the
layers above ask the registry for them, and building a scenario leaves it as it was."""
import copy
from pathlib import Path

import pytest

from tipcli.accuracy import ladder as accuracy
from tipcli.core.model import Field
from tipcli.core.scheme import Option
from tipcli.core.stepper import PaperStepper
from tipcli.extensions.registry import PluginError
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build
from tipcli.extensions.schemes import SCHEMES, foreign_options, preferred_scheme, register_scheme, tolerance_controlled

SCEN = Path(__file__).resolve().parent.parent / "scenarios"


def test_a_malformed_declaration_is_refused_and_not_registered():
    class Bad(PaperStepper):
        numerics = {"fraction": Option(0.5)}  # a [numerics] key its constructor does not take

    with pytest.raises(PluginError, match="constructor does not take \\(fraction\\)"):
        register_scheme("bad-declaration")(Bad)
    with pytest.raises(PluginError, match="'ladder' must be"):
        register_scheme("bad-ladder", ladder=(11, 21))(type("BadLadder", (PaperStepper,), {}))
    with pytest.raises(TypeError, match="unknown capabilities colour"):
        register_scheme("bad-capability", colour="red")
    assert "bad-declaration" not in SCHEMES and "bad-ladder" not in SCHEMES


def test_the_capabilities_the_studies_ask_for():
    assert preferred_scheme() == "spectral" and tolerance_controlled("spectral") and not tolerance_controlled("paper")
    assert SCHEMES["paper"].cross_check_with == "spectral" and SCHEMES["spectral"].cross_check_with == "paper"
    # the spectral end condition defines the problem: kept; its tolerance and element layout are its resolution
    assert foreign_options("paper") == ["tolerance", "elements"]
    assert set(foreign_options("spectral")) == {"safety"}
    assert accuracy.reference_scheme() == "spectral"
    # The ladders callers pass explicitly are the declared ones.
    assert SCHEMES["paper"].ladder.points == accuracy.DEFAULT_PAPER
    assert SCHEMES["paper"].ladder.quick_points == accuracy.QUICK_PAPER
    lad = SCHEMES["spectral"].ladder
    assert (lad.points, lad.quick_points) == (accuracy.DEFAULT_SPECTRAL, accuracy.QUICK_SPECTRAL)
    assert (lad.tolerances, lad.quick_tolerances) == (accuracy.DEFAULT_TOLERANCES, accuracy.QUICK_TOLERANCES)
    configs = accuracy.study_configs(quick=True)
    assert [(c.scheme, c.points, c.tolerance) for c in configs[:3]] == [("paper", 11, None), ("paper", 21, None),
                                                                       ("spectral", 9, 1e-4)]
    assert len(configs) == 2 + 4 * 2


@pytest.mark.parametrize("name", ["yield-band.toml", "root-hair.toml", "acetabularia.toml"])
def test_build_leaves_the_scenario_it_is_given_as_it_was(name):
    """yield-band: auto leaves the spectral scheme once built; root-hair: an extensibility computed
    for the steady shape; acetabularia: phases."""
    sc = load_scenario(SCEN / name)
    numerics, resolved, extensibility = copy.deepcopy(vars(sc.numerics)), copy.deepcopy(sc.resolved), sc.wall.extensibility
    built = build(sc)
    assert vars(sc.numerics) == numerics and sc.resolved == resolved and sc.wall.extensibility is extensibility
    if name == "yield-band.toml":
        assert sc.numerics.scheme == "spectral" and built.scenario.numerics.scheme == "paper"
        assert built.scenario.resolved["numerics"]["safety"] == 0.5 and "safety" not in resolved["numerics"]
    if name == "root-hair.toml":
        assert built.scenario.wall.extensibility is not extensibility


def test_time_varying_properties_declare_their_breakpoints_to_the_core():
    phased = build(load_scenario(SCEN / "acetabularia.toml")).model.extensibility
    alternating = build(load_scenario(SCEN / "beaded.toml", ["numerics.scheme=spectral"])).model.extensibility
    steady = build(load_scenario(SCEN / "fucus.toml")).model.extensibility
    assert isinstance(phased, Field) and phased.breakpoints == (0.0, 0.5, 1.0)
    assert alternating.breakpoints == (("every", 0.6, 0.1),)
    assert steady.breakpoints == () and not steady.uses_shape
    assert not any(hasattr(f, "schedule") for f in (phased, alternating, steady))
