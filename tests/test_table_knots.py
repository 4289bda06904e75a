"""A table profile's rows are element boundaries (``Profile.knots``, ``Field.knots``,
``elements.declared_knot``): its shape-preserving cubic keeps its value and slope at a row and its
curvature jumps there, the class of a support edge, but it is not flat on either side, so the
edge's search by bisection cannot find it (docs/model.md section 14)."""
from pathlib import Path

import numpy as np
import pytest

from tipcli.accuracy.ladder import Config, run_config
from tipcli.core.elements import PATCHED, UPWIND
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

SCENARIO = """name = "{name}"
description = "a sphere whose extensibility is a table with rows inside the zone"
units = "nondimensional"
[cell]
shape = "sphere"
radius = 1.0
turgor = 1.0
wall_thickness = 0.5
[growth_zone]
arc_length = 1.4
boundary = "follows-tip"
[wall]
extensibility = {{ profile = "table", file = "ext.csv" }}
flow_coupling = 0.4
[stop]
t_end = {t_end}
"""
NECK = "s,value\n0,1\n0.4,1\n0.9,0.3\n1.2,0\n1.6,0\n"   # its support ends at s = 1.2, inside the zone
KNOTS = "s,value\n0,1\n0.4,1\n0.9,0.3\n1.6,0.2\n"       # the wall flows on the whole zone


def _case(tmp_path: Path, table: str, name: str, t_end: float = 1.0) -> Path:
    (tmp_path / "ext.csv").write_text(table)
    path = tmp_path / f"{name}.toml"
    path.write_text(SCENARIO.format(name=name, t_end=t_end))
    return path


@pytest.mark.parametrize("table, kinds", [(NECK, [PATCHED, PATCHED, UPWIND]), (KNOTS, [PATCHED, PATCHED])])
def test_the_rows_of_a_table_are_element_boundaries(tmp_path, table, kinds):
    built = build(load_scenario(_case(tmp_path, table, "t")))
    rows = [0.4 / 1.4, 0.9 / 1.4] + ([1.2 / 1.4] if table == NECK else [])
    assert built.model.extensibility.knots == pytest.approx(rows, abs=1e-15)
    assert built.scenario.numerics.scheme == "spectral" and "spectral elements" in built.scenario.numerics.scheme_reason
    fixed = [b for b in built.stepper.breaks if b.what != "path"]
    assert [b.kind for b in fixed] == kinds
    assert [b.x for b in fixed] == pytest.approx(rows, abs=1e-12)


def test_a_table_that_changes_in_time_declares_no_knots(tmp_path):
    path = _case(tmp_path, KNOTS, "t")
    path.write_text(path.read_text().replace('extensibility = { profile = "table", file = "ext.csv" }',
                                             'extensibility = { profile = "table", file = "ext.csv", '
                                             'factor = { wave = "sine", period = 1.0, amplitude = 0.2 } }'))
    built = build(load_scenario(path))
    assert built.model.extensibility.knots == ()


def test_on_the_rows_boundaries_the_spectral_scheme_converges_spectrally(tmp_path):
    path = _case(tmp_path, KNOTS, "knots", t_end=0.5)
    runs = {n: run_config(path, [], Config("spectral", n, 1e-10)) for n in (29, 41, 53)}
    assert all(r.ok for r in runs.values())
    assert runs[41].error_against(runs[53]) < 1e-7 < runs[29].error_against(runs[53]) * 1e3


@pytest.mark.slow
def test_a_neck_made_by_a_table_meets_its_accuracy_by_default_and_the_paper_scheme_converges_to_it(tmp_path):
    """Before the rows were boundaries, auto ran the paper scheme here: 81 points (made again from
    41), 1.2e-2 from its own run at 161, "not met". The spectral scheme on the rows' elements and
    the material path of the neck: 41 points, met; runs at 41 to 53 points agree to 5e-5, and the
    paper scheme approaches them (1.0e-2 off at 81 points, 1.9e-3 at 161)."""
    path = _case(tmp_path, NECK, "neck")
    default = run_config(path, [], Config("spectral", 41, 1e-6))
    finer = run_config(path, [], Config("spectral", 53, 1e-8))
    assert default.ok and finer.ok and default.error_against(finer) < 1e-4
    paper = {n: run_config(path, [], Config("paper", n)) for n in (81, 161)}
    far, near = (paper[n].error_against(finer) for n in (81, 161))
    assert near < 3e-3 and far > 3 * near
    kappa = finer.curvature(np.linspace(0.0, 1.0, 201))
    assert kappa.min() < 0.0  # a neck: kappa_s changes sign
