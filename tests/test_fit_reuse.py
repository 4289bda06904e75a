"""A fit's runs reuse what their free keys leave as it is (the initial outlines, the fine initial
shape and its samples, the scheme's initial angles), and never what they change: a run made after
runs of other values has the numbers of the same run made from nothing kept."""
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tipcli import fitting
from tipcli.core import shapes, spectral
from tipcli.scenario import build as build_module
from tipcli.scenario import load_scenario

EXAMPLE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
FREE = ["cell.radius=0.8:1.3", "wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"]


def _forget_everything():
    build_module._SHAPES.clear()
    spectral._INITIAL_PHI.clear()
    shapes._TABLES.clear()


def _run(sets, t_end=0.05):
    built = build_module.build(load_scenario(EXAMPLE / "cell.toml", sets))
    st = built.stepper
    while st.state.time < t_end:
        st.step(t_end)
    r, z = st.state.outline()
    return r, z, float(built.stepper.evaluate().velocity.normal[0])


def _same(a, b):
    for u, v in zip(a, b):
        np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("key, values", [("cell.radius", (1.1, 1.25)), ("growth_zone.arc_length", (1.2, 1.5))])
def test_a_run_after_runs_of_another_shape_is_the_run_made_from_nothing_kept(key, values):
    first, other = values
    _forget_everything()
    fresh_first = _run([f"{key}={first!r}"])
    _forget_everything()
    fresh_other = _run([f"{key}={other!r}"])
    assert not np.array_equal(fresh_first[0], fresh_other[0])  # the key changes the outline
    # now one after another, each shape kept from the runs before
    _forget_everything()
    _same(_run([f"{key}={first!r}"]), fresh_first)
    _same(_run([f"{key}={other!r}"]), fresh_other)       # not the first shape's kept pieces
    assert len(build_module._SHAPES) == 2
    _same(_run([f"{key}={first!r}"]), fresh_first)       # its kept shape again


def test_the_kept_shape_pieces_are_read_only():
    _forget_everything()
    sc = load_scenario(EXAMPLE / "cell.toml")
    outline = build_module.initial_outline(sc)
    assert build_module.initial_outline(sc) is outline
    with pytest.raises(ValueError):
        outline.r[1] = 0.5
    fine = build_module._InitialShape.of(sc)
    assert build_module._InitialShape.of(sc) is fine
    with pytest.raises(ValueError):
        fine.at().kappa_s[0] = 0.0
    # a table outline is read from its file at every build, not kept
    table = SimpleNamespace(cell=SimpleNamespace(shape="table", radius=1.0, aspect=1.0, file="outline.csv"),
                            growth_zone=SimpleNamespace(arc_length=1.0))
    assert build_module.shape_key(table) is None and build_module.shape_key(sc) is not None


def test_a_fit_whose_free_key_is_the_shape_has_the_estimates_of_one_made_from_nothing_kept():
    # the radius free alone: every Jacobian column but none of the optimiser's moves keeps the shape
    free = ["cell.radius=0.8:1.3"]
    _forget_everything()
    problem = fitting.prepare(EXAMPLE / "cell.toml", EXAMPLE / "obs.csv", free, speeds=EXAMPLE / "speeds.csv",
                              align="none")
    x = [1.05]
    kept_before = problem.residuals([1.1])  # fills the kept pieces with another radius
    at_x = problem.residuals(x)
    _forget_everything()
    fresh = fitting.prepare(EXAMPLE / "cell.toml", EXAMPLE / "obs.csv", free, speeds=EXAMPLE / "speeds.csv",
                            align="none")
    np.testing.assert_array_equal(fresh.residuals(x), at_x)
    assert not np.array_equal(kept_before, at_x)
