"""Every registered scheme meets the same contract (tipcli.core.scheme.Scheme), checked the same way."""
import ast
from pathlib import Path

import numpy as np
import pytest

from tipcli.core.model import Evaluation
from tipcli.core.scheme import ALGEBRAIC, SPECTRAL, CellState, Scheme, StepReport
from tipcli.core.validation import steady_case
from tipcli.scenario import ScenarioError, load_scenario
from tipcli.extensions.schemes import SCHEMES, register_scheme

CORE = Path(__file__).resolve().parent.parent / "tipcli" / "core"
SCEN = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def case():
    return steady_case()


def make(case, name, points=21):
    state = CellState.from_outline(case.initial("prolate", points))
    return SCHEMES[name](case.model, state), state


@pytest.mark.parametrize("name", sorted(SCHEMES))
def test_declarations(name):
    cls = SCHEMES[name]
    assert issubclass(cls, Scheme) and cls.name == name
    assert cls.convergence in (ALGEBRAIC, SPECTRAL)
    assert (cls.order is not None and cls.order > 0) == (cls.convergence == ALGEBRAIC)
    assert isinstance(cls.error_controlled, bool)
    assert all(cls.takes(o) for o in cls.options) and not cls.takes("no-such-option")
    n = 21
    up, _ = cls.finer(n, 1e-6)
    down, _ = cls.coarser(n, 1e-6)
    assert down < n < up and down >= cls.min_points


@pytest.mark.parametrize("name", sorted(SCHEMES))
def test_an_option_the_scheme_does_not_take_is_an_error(case, name):
    state = CellState.from_outline(case.initial("prolate", 21))
    with pytest.raises(ValueError, match="takes no option 'bogus'"):
        SCHEMES[name](case.model, state, bogus=1.0)


@pytest.mark.parametrize("name", sorted(SCHEMES))
def test_stepping_evaluating_and_reporting(case, name):
    scheme, state = make(case, name)
    t_max = 0.02
    reports = []
    while state.time < t_max:
        rep = scheme.step(t_max)
        assert isinstance(rep, StepReport) and rep.dt > 0 and state.time <= t_max + 1e-12
        reports.append(rep)
    assert state.time == pytest.approx(t_max) and state.steps == len(reports)
    ev = scheme.evaluate()
    assert isinstance(ev, Evaluation) and ev.velocity.tangential[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.isfinite(ev.velocity.normal)) and ev.velocity.normal[0] > 0
    lines = scheme.describe()
    assert set(lines) == {"geometry", "stepper"} and all(isinstance(v, str) and v for v in lines.values())
    assert name in lines["stepper"]
    work = scheme.counters()
    assert work["rhs_evaluations"] >= 1
    grid = scheme.error_grid()
    assert grid[0] == 0.0 and grid[-1] == 1.0 and np.all(np.diff(grid) > 0)
    assert scheme.unseen_by_own_estimate() == ""  # a smooth run leaves nothing its estimate misses
    # Its curvature anywhere: at the state's own points it is the evaluation's.
    s = state.s
    assert np.allclose(scheme.curvature_at(s), ev.geom.kappa_s, rtol=1e-9, atol=1e-12)
    between = 0.5 * (s[1:] + s[:-1])
    k = scheme.curvature_at(between)
    assert np.all(np.isfinite(k)) and np.all(np.minimum(ev.geom.kappa_s[1:], ev.geom.kappa_s[:-1]) - 1e-3 < k)
    # It follows the same physics: from the same start, the tip speed agrees to the schemes' error.
    assert ev.velocity.normal[0] == pytest.approx(_tip_speed_reference(case), rel=2e-2)


def _tip_speed_reference(case):
    state = CellState.from_outline(case.initial("prolate", 41))
    scheme = SCHEMES["spectral"](case.model, state, tolerance=1e-9)
    while state.time < 0.02:
        scheme.step(0.02)
    return float(scheme.evaluate().velocity.normal[0])


def test_a_registered_scheme_must_be_a_scheme():
    with pytest.raises(TypeError, match="subclass"):
        register_scheme("not-a-scheme")(object)
    assert "not-a-scheme" not in SCHEMES


def test_an_option_of_another_scheme_in_a_scenario_is_an_error():
    with pytest.raises(ScenarioError, match="numerics.safety"):
        load_scenario(SCEN / "fucus.toml", ["numerics.scheme=spectral", "numerics.safety=0.3"])
    with pytest.raises(ScenarioError, match="numerics.tolerance"):
        load_scenario(SCEN / "fucus.toml", ["numerics.scheme=paper", "numerics.tolerance=1e-6"])


def _imports(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_the_core_has_no_import_cycle():
    graph = {p.stem: _imports(p) for p in CORE.glob("*.py")}

    def reach(start):
        seen, todo = set(), list(graph.get(start, ()))
        while todo:
            m = todo.pop()
            if m not in seen:
                seen.add(m)
                todo += graph.get(m, ())
        return seen

    for module in graph:
        assert module not in reach(module), module
    assert "spectral" not in reach("stepper") and "stepper" not in reach("spectral")
