"""Malformed scenarios through the real command line.

Every case starts from one valid minimal scenario, breaks one thing, and runs
``tipcli run``. The command must exit with status 2 and print one ``error:`` line that
names the scenario file and the offending key, never a traceback, and must leave no
output directory (finished or half-written) behind.
"""
from __future__ import annotations

import copy
import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

import pytest
from typer.testing import CliRunner

from tipcli.cli import app

from tests.helpers import dump_toml

SCENARIO_NAME = "broken-case.toml"

BASE: dict[str, Any] = {
    "name": "base",
    "units": "nondimensional",
    "cell": {"shape": "hemisphere", "radius": 1.0, "turgor": 1.0, "wall_thickness": 0.05},
    "wall": {"extensibility": {"profile": "cos2", "scale": 1.0, "width": 1.0}, "flow_coupling": 0.5},
    "numerics": {"points": 21},
    "stop": {"t_end": 0.01},
}

STEADY_NU = {"profile": "cos2", "scale": -0.5, "offset": 0.5, "width": 1.0}


# ----------------------------------------------------------------------------- a tiny TOML writer



# ----------------------------------------------------------------------------- edits


def S(path: str, value: Any) -> Callable[[dict], None]:
    """Set the dotted key ``path`` to ``value`` (creating tables on the way)."""

    def edit(d: dict) -> None:
        *parents, last = path.split(".")
        for p in parents:
            d = d.setdefault(p, {})
        d[last] = copy.deepcopy(value)

    return edit


def D(path: str) -> Callable[[dict], None]:
    """Delete the dotted key ``path``."""

    def edit(d: dict) -> None:
        *parents, last = path.split(".")
        for p in parents:
            d = d[p]
        del d[last]

    return edit


def R(path: str, new_name: str) -> Callable[[dict], None]:
    """Rename the dotted key ``path`` to ``new_name`` (keeping its value and place)."""

    def edit(d: dict) -> None:
        *parents, last = path.split(".")
        for p in parents:
            d = d[p]
        items = [(new_name if k == last else k, v) for k, v in d.items()]
        d.clear()
        d.update(items)

    return edit


@dataclass
class Case:
    id: str
    edits: list = field(default_factory=list)
    key: Optional[str] = None              # the offending key, must appear in the message
    expect: tuple = ()                     # further substrings the message must contain
    args: tuple = ()                       # extra command-line arguments
    files: dict = field(default_factory=dict)  # extra files next to the scenario
    text: Optional[str] = None             # raw scenario text instead of the edited base

    def scenario_text(self) -> str:
        if self.text is not None:
            return self.text
        data = copy.deepcopy(BASE)
        for edit in self.edits:
            edit(data)
        return dump_toml(data)


PHYSICAL = S("units", "um-MPa-min")
TABLE_EXT = S("wall.extensibility", {"profile": "table", "file": "ext.csv"})

CASES = [
    # --- TOML syntax and types
    Case("toml-syntax", text='name = "x"\n[cell\nshape = "hemisphere"\n', expect=("invalid TOML",)),
    Case("toml-duplicate-key", text=dump_toml(BASE).replace("[\"numerics\"]\n", "[\"numerics\"]\npoints = 31\n"),
         expect=("invalid TOML",)),
    Case("string-for-number", [S("numerics.points", "many")], "numerics.points", ("must be a number",)),
    Case("string-for-number-physical", [PHYSICAL, S("cell.radius", "big")], "cell.radius",
         ("cannot read 'big'",)),
    Case("number-for-string", [S("cell.shape", 3)], "cell.shape", ("must be a string",)),
    Case("number-for-name", [S("name", 7)], "name", ("must be a string",)),
    Case("list-for-section", [S("cell", [1, 2])], "cell", ("must be a table",)),
    Case("list-for-profile", [S("wall.extensibility", [1.0, 2.0])], "wall.extensibility",
         ("number or a profile table",)),
    Case("bool-for-number", [S("cell.turgor", True)], "cell.turgor", ("number or a profile table",)),
    Case("outlines-not-bool", [S("output.outlines", "yes")], "output.outlines", ("true or false",)),
    # --- unknown keys, with suggestions
    Case("unknown-top-level", [S("numeric", {"points": 21})], "numeric", ("did you mean 'numerics'",)),
    Case("unknown-key-cell", [S("cell.wall_thicknes", 0.05)], "cell.wall_thicknes",
         ("did you mean 'wall_thickness'",)),
    Case("misspelt-required-cell", [R("cell.wall_thickness", "wall_thicknes")], "wall_thicknes",
         ("did you mean 'wall_thickness'",)),
    Case("misspelt-required-wall", [R("wall.extensibility", "extensibilty")], "extensibilty",
         ("did you mean 'extensibility'",)),
    Case("misspelt-required-section", [R("stop", "stopp")], "stopp", ("did you mean 'stop'",)),
    Case("unknown-key-wall", [S("wall.flow_coupliing", 0.3)], "wall.flow_coupliing",
         ("did you mean 'flow_coupling'",)),
    Case("unknown-key-numerics", [S("numerics.point", 21)], "numerics.point", ("did you mean 'points'",)),
    Case("unknown-key-stop", [S("stop.tend", 1.0)], "stop.tend", ("did you mean 't_end'",)),
    # --- missing sections and required keys
    Case("missing-cell", [D("cell")], "cell", ("missing required section",)),
    Case("missing-wall", [D("wall")], "wall", ("missing required section",)),
    Case("missing-stop", [D("stop")], "stop", ("missing required section",)),
    Case("missing-turgor", [D("cell.turgor")], "cell.turgor", ("missing required key",)),
    Case("missing-wall-thickness", [D("cell.wall_thickness")], "cell.wall_thickness", ("missing required key",)),
    Case("missing-t-end", [D("stop.t_end")], "stop.t_end", ("missing required key",)),
    Case("missing-shape", [D("cell.shape")], "cell.shape", ("missing required key",)),
    Case("missing-extensibility", [D("wall.extensibility")], "wall.extensibility", ("missing required key",)),
    # --- geometry ranges
    Case("negative-radius", [S("cell.radius", -1.0)], "cell.radius", ("positive",)),
    Case("zero-radius", [S("cell.radius", 0)], "cell.radius", ("positive",)),
    Case("zero-thickness", [S("cell.wall_thickness", 0.0)], "cell.wall_thickness", ("positive",)),
    Case("negative-thickness", [S("cell.wall_thickness", -0.1)], "cell.wall_thickness", ("positive",)),
    Case("wall-thicker-than-radius", [S("cell.wall_thickness", 1.5)], "cell.wall_thickness", ("thinner",)),
    Case("negative-turgor", [S("cell.turgor", -1.0)], "cell.turgor", ("positive",)),
    Case("sphere-arc-too-long", [S("cell.shape", "sphere"), S("growth_zone.arc_length", 4.0)],
         "growth_zone.arc_length", ("pi * radius",)),
    # --- wall properties
    Case("nu-constant-too-large", [S("wall.flow_coupling", 1.0)], "wall.flow_coupling", ("(-1, 1)",)),
    Case("nu-constant-too-small", [S("wall.flow_coupling", -1.5)], "wall.flow_coupling", ("(-1, 1)",)),
    Case("nu-linear-leaves-range", [S("wall.flow_coupling", {"profile": "linear", "at_pole": 0.5, "at_end": 1.2})],
         "wall.flow_coupling", ("(-1, 1)",)),
    Case("infinite-extensibility", [S("wall.extensibility", float("inf"))], "wall.extensibility", ("finite",)),
    Case("negative-extensibility", [S("wall.extensibility", -1.0)], "wall.extensibility", ("negative",)),
    Case("extensibility-factor-goes-negative",
         [S("wall.extensibility.factor", {"period": 0.004, "amplitude": 2.0})], "wall.extensibility", ("negative",)),
    Case("factor-missing-period", [S("wall.extensibility.factor", {"amplitude": 0.5})],
         "wall.extensibility.factor.period", ("missing required key",)),
    Case("unknown-profile", [S("wall.extensibility.profile", "gausian")], "wall.extensibility.profile",
         ("did you mean 'gaussian'",)),
    Case("profile-name-not-a-string", [S("wall.extensibility.profile", ["cos2"])], "wall.extensibility.profile",
         ("must be a profile name",)),
    Case("unknown-profile-parameter", [S("wall.extensibility.widht", 0.5)], "wall.extensibility.widht",
         ("unknown parameter 'widht'",)),
    Case("misspelt-profile-parameter", [R("wall.extensibility.width", "widht")], "wall.extensibility.widht",
         ("did you mean 'width'",)),
    Case("profile-missing-parameter", [D("wall.extensibility.width")], "wall.extensibility.width",
         ("missing parameter",)),
    Case("context-profile-misused", [S("wall.flow_coupling", {"profile": "steady-extensibility"})],
         "wall.flow_coupling.profile", ("cannot be used",)),
    Case("steady-extensibility-with-factor", [S("wall.flow_coupling", STEADY_NU), S("wall.extensibility", {
        "profile": "steady-extensibility", "factor": {"period": 0.5, "amplitude": 0.5}})],
         "wall.extensibility.profile", ("cannot vary in time",)),
    Case("yield-fraction-with-factor", [S("wall.yield_stress", {
        "profile": "fraction-of-min-effective", "fraction": 0.5, "factor": {"period": 0.5, "amplitude": 0.5}})],
         "wall.yield_stress.profile", ("cannot vary in time",)),
    Case("yield-fraction-above-one",
         [S("wall.yield_stress", {"profile": "fraction-of-min-effective", "fraction": 1.5})],
         "wall.yield_stress.fraction", ("at most 1",)),
    Case("full-and-flow-coupling", [S("wall.full", {"F": 0.5, "G": 0.5, "H": 0.5})], "wall.full", ("either",)),
    Case("full-missing-H", [D("wall.flow_coupling"), S("wall.full", {"F": 0.5, "G": 0.5})], "wall.full.H",
         ("missing required key",)),
    # --- table files
    Case("table-file-missing", [TABLE_EXT], "wall.extensibility.file", ("ext.csv", "not found")),
    Case("table-unsorted", [TABLE_EXT], "wall.extensibility.file", ("strictly increasing",),
         files={"ext.csv": "s,value\n0.0,1.0\n1.0,0.5\n0.5,0.2\n"}),
    Case("table-missing-column", [TABLE_EXT], "wall.extensibility.file", ("needs columns",),
         files={"ext.csv": "s,val\n0.0,1.0\n1.0,0.5\n"}),
    Case("table-not-numeric", [TABLE_EXT], "wall.extensibility.file", ("not numeric",),
         files={"ext.csv": "s,value\n0.0,1.0\n1.0,lots\n"}),
    Case("table-nu-out-of-range", [S("wall.flow_coupling", {"profile": "table", "file": "nu.csv"})],
         "wall.flow_coupling", ("(-1, 1)",), files={"nu.csv": "s,value\n0.0,0.5\n1.6,1.5\n"}),
    Case("outline-table-missing", [S("cell", {"shape": "table", "file": "outline.csv", "turgor": 1.0,
                                              "wall_thickness": 0.05}), S("growth_zone.arc_length", 1.0)],
         "cell.file", ("outline.csv", "not found")),
    # --- shape, boundary, numerics
    Case("unknown-shape", [S("cell.shape", "hemisphre")], "cell.shape", ("did you mean 'hemisphere'",)),
    Case("ellipse-without-aspect", [S("cell.shape", "ellipse")], "cell.aspect", ("aspect",)),
    Case("unknown-boundary", [S("growth_zone.boundary", "fixed")], "growth_zone.boundary", ("must be one of",)),
    Case("unknown-end-condition", [S("numerics.end_condition", "fixed")], "numerics.end_condition",
         ("extrapolated", "outflow")),
    Case("switch-bad-boundary", [S("growth_zone.switch", [{"at": 0.005, "boundary": "materal"}])],
         "growth_zone.switch[0].boundary", ("did you mean 'material'",)),
    Case("switch-times-decrease", [S("growth_zone.switch", [{"at": 0.005, "boundary": "material"},
                                                            {"at": 0.001, "boundary": "follows-tip"}])],
         "growth_zone.switch[1].at", ("increase",)),
    Case("unknown-scheme", [S("numerics.scheme", "papr")], "numerics.scheme", ("did you mean 'paper'",)),
    Case("points-too-few", [S("numerics.points", 5)], "numerics.points", ("at least 9",)),
    Case("points-too-many", [S("numerics.points", 100000)], "numerics.points", ("at most",)),
    Case("points-not-integer", [S("numerics.points", 21.5)], "numerics.points", ("whole number",)),
    Case("dt-negative", [S("numerics.dt", -0.001)], "numerics.dt", ("positive",)),
    Case("dt-bad-string", [S("numerics.dt", "fast")], "numerics.dt", ("auto",)),
    Case("dt-bad-string-physical", [PHYSICAL, S("numerics.dt", "fast")], "numerics.dt", ("cannot read",)),
    Case("safety-too-large", [S("numerics.safety", 5.0)], "numerics.safety", ("at most 1",)),
    # --- stopping rules and output
    Case("unknown-stop-rule", [S("stop.rules", [{"rule": "stedy", "tolerance": 1e-3}])], "stop.rules[0].rule",
         ("did you mean 'steady'",)),
    Case("stop-rule-name-not-a-string", [S("stop.rules", [{"rule": ["steady"]}])], "stop.rules[0].rule",
         ("must be a rule name",)),
    Case("stop-rule-missing-parameter", [S("stop.rules", [{"rule": "steady"}])], "stop.rules[0].tolerance",
         ("needs 'tolerance'",)),
    Case("stop-rule-unknown-parameter", [S("stop.rules", [{"rule": "max-steps", "step": 10}])],
         "stop.rules[0].step", ("did you mean 'steps'",)),
    Case("stop-rules-not-a-list", [S("stop.rules", {"rule": "steady", "tolerance": 1e-3})], "stop.rules",
         ("must be a list",)),
    Case("t-end-zero", [S("stop.t_end", 0.0)], "stop.t_end", ("positive",)),
    Case("history-every-zero", [S("output.history_every", 0)], "output.history_every", ("at least 1",)),
    # --- units
    Case("unit-in-nondimensional", [S("cell.radius", "5 um")], "cell.radius", ("nondimensional",)),
    Case("unknown-unit-physical", [PHYSICAL, S("cell.radius", "5 furlong")], "cell.radius",
         ("unknown length unit 'furlong'",)),
    Case("wrong-unit-kind-physical", [PHYSICAL, S("stop.t_end", "2 um")], "stop.t_end", ("unknown time unit",)),
    Case("unknown-unit-system", [S("units", "SI")], "units", ("must be one of",)),
    # --- time variation
    Case("phases-decreasing-at", [S("wall.extensibility", {"phases": [
        {"profile": "cos2", "scale": 1.0, "width": 1.0},
        {"at": 0.5, "profile": "cos2", "scale": 1.0, "width": 0.5},
        {"at": 0.2, "profile": "cos2", "scale": 1.0, "width": 0.8}]})],
         "wall.extensibility.phases[2].at", ("increase",)),
    Case("phases-first-not-at-zero", [S("wall.extensibility", {"phases": [
        {"at": 0.1, "profile": "cos2", "scale": 1.0, "width": 1.0}]})],
         "wall.extensibility.phases[0].at", ("t = 0",)),
    Case("phases-and-alternate", [S("wall.extensibility", {"phases": [{"value": 1.0}], "alternate": [
        {"value": 1.0}, {"value": 2.0}], "every": 0.1})], "wall.extensibility.phases", ("either",)),
    Case("alternate-single-profile", [S("wall.extensibility", {"alternate": [
        {"profile": "cos2", "scale": 1.0, "width": 1.0}], "every": 0.1})],
         "wall.extensibility.alternate", ("at least two",)),
    Case("alternate-missing-every", [S("wall.extensibility", {"alternate": [{"value": 1.0}, {"value": 2.0}]})],
         "wall.extensibility.every", ("missing required key",)),
    Case("turgor-not-constant-profile", [S("cell.turgor", {"profile": "linear", "at_pole": 1.0, "at_end": 2.0})],
         "cell.turgor", ("one value at a time",)),
    # --- steady state
    Case("steady-ext-nu-pole-not-zero", [S("wall.extensibility", {"profile": "steady-extensibility"})],
         "wall.flow_coupling", ("flow_coupling = 0 at the pole",)),
    Case("steady-ext-unit-in-nondimensional", [S("wall.flow_coupling", STEADY_NU),
                                               S("wall.extensibility", {"profile": "steady-extensibility",
                                                                        "tip_speed": "1 um/min"})],
         "wall.extensibility.tip_speed", ("nondimensional",)),
    # --- command-line overrides
    Case("set-without-equals", args=("--set", "numerics.points"), key="numerics.points", expect=("--set",)),
    Case("set-over-a-table", args=("--set", "cell=2"), key="cell", expect=("is a table",)),
    Case("set-through-a-number", args=("--set", "cell.radius.x=2"), key="cell.radius.x", expect=("not a table",)),
    Case("set-bad-value", args=("--set", "numerics.points=3"), key="numerics.points", expect=("at least 9",)),
]


def _write_case(case: Case, tmp_path: Path) -> Path:
    path = tmp_path / SCENARIO_NAME
    path.write_text(case.scenario_text(), encoding="utf-8")
    for name, content in case.files.items():
        (tmp_path / name).write_text(content, encoding="utf-8")
    return path


def _assert_no_output(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert not out.exists(), "an output directory was written for an invalid scenario"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".out.")]
    assert not leftovers, f"staging directories left behind: {leftovers}"


def test_base_scenario_is_valid(tmp_path):
    """The cases below are only meaningful if the unbroken base scenario runs."""
    path = _write_case(Case("base"), tmp_path)
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "out"), "--progress", "none",
                                      "--no-plots"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "summary.json").is_file()


def test_extreme_but_valid_profile_is_accepted(tmp_path):
    """A Gaussian centred far beyond the growth zone is just zero there (no overflow)."""
    case = Case("far-gaussian", [S("wall.extensibility", {"profile": "gaussian", "scale": 1.0, "center": 1e300,
                                                          "width": 0.2, "offset": 0.1})])
    path = _write_case(case, tmp_path)
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 0, result.output


def test_cases_have_unique_ids():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 30


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_malformed_scenario_is_rejected(case: Case, tmp_path: Path):
    path = _write_case(case, tmp_path)
    args = ["run", str(path), "--out", str(tmp_path / "out"), "--progress", "none", *case.args]
    result = CliRunner().invoke(app, args)
    output = result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"unexpected {type(result.exception).__name__}: {result.exception}\n{output}")
    assert "Traceback" not in output
    assert result.exit_code == 2, output
    errors = [line for line in output.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, output
    message = errors[0]
    assert SCENARIO_NAME in message, message
    if case.key is not None:
        assert case.key in message, message
    for text in case.expect:
        assert text in message, message
    _assert_no_output(tmp_path)


SUBPROCESS_CASES = [c for c in CASES if c.id in ("misspelt-required-wall", "nu-linear-leaves-range",
                                                   "table-unsorted", "set-without-equals")]


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=[c.id for c in SUBPROCESS_CASES])
def test_malformed_scenario_subprocess(case: Case, tmp_path: Path):
    path = _write_case(case, tmp_path)
    proc = subprocess.run([sys.executable, "-m", "tipcli", "run", str(path), "--out", str(tmp_path / "out"),
                           "--progress", "none", *case.args],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert SCENARIO_NAME in lines[0] and case.key in lines[0], lines[0]
    _assert_no_output(tmp_path)
