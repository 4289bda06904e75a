"""Fuzzing the shipped scenarios: no mutation of a scenario may crash, hang or write a NaN.

Each example takes one shipped scenario, mutates it (a key removed, a value of the wrong type,
an extreme or tiny number, a number scaled by 1e9, deep nesting, an unknown key), and runs
``tipcli check`` and, when that accepts it, ``tipcli run`` with a wall-clock budget of one
second, in process. Every command must exit with 0, 2 or 3, print no traceback, name the file
in its error, and write no NaN. ``tests/data/fuzz_regressions.json`` keeps the mutations that
once failed (crashed, hung, ran out of memory or gave a wrong answer with exit 0).
"""
from __future__ import annotations

import json
import math
import re
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from tipcli.cli import app

from tests.helpers import dump_toml as dump_helper, toml_value

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "scenarios" / "sweeps").glob("*.toml"))
REGRESSIONS = json.loads((Path(__file__).parent / "data" / "fuzz_regressions.json").read_text())
BUDGET = ["--set", "numerics.max_seconds=1.0"]
NAN = re.compile(r"\bnan\b", re.IGNORECASE)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class Deep:
    """An array nested ``depth`` levels deep (written without recursion)."""

    def __init__(self, depth: int):
        self.depth = depth

    def __repr__(self) -> str:
        return f"Deep({self.depth})"


def _deep(v: Any):
    return "[" * v.depth + "1" + "]" * v.depth if isinstance(v, Deep) else None


def _value(v: Any) -> str:
    return toml_value(v, _deep)


def dump_toml(data: dict) -> str:
    return dump_helper(data, _deep)


def leaves(node: Any, path: tuple = ()) -> list[tuple]:
    """Paths (tuples of keys and indices) of every value in the tree, tables included."""
    out = [path] if path else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += leaves(v, path + (i,))
    return out


def _parent(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    return node


def mutate(data: dict, path: tuple, kind: str, value: Any) -> dict:
    parent = _parent(data, path)
    last = path[-1]
    if kind == "remove":
        del parent[last]
    elif kind == "scale":
        old = parent[last]
        if isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[last] = float(old) * value
    elif kind == "unknown":  # a key beside it (a list's item has no neighbouring key: left as it is)
        if isinstance(parent, dict):
            parent[f"{last}_x"] = 1.0
    else:
        parent[last] = value
    return data


WRONG_TYPES = ["text", "", True, [1, 2], {"a": 1}, {"profile": "nope"}]
EXTREMES = [1e308, -1e308, 5e-324, -5e-324, 0, 0.0, -1.0, 1e-300, 9.2e18, 2**63 - 1, 1e100, 1e-100,
            math.inf, -math.inf, math.nan, 0.999, 1.0, 100.0]
MUTATIONS = st.one_of(
    st.tuples(st.just("remove"), st.none()),
    st.tuples(st.just("type"), st.sampled_from(WRONG_TYPES)),
    st.tuples(st.just("number"), st.sampled_from(EXTREMES)),
    st.tuples(st.just("scale"), st.sampled_from([1e9, 1e-9, 1e300, -1.0])),
    st.tuples(st.just("nest"), st.sampled_from([Deep(40), Deep(3000)])),
    st.tuples(st.just("unknown"), st.none()),
)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """The shipped scenarios copied to a scratch folder (mutations are written next to them)."""
    d = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(ROOT / "scenarios", d / "scenarios")
    return d


def _check_outcome(result, path: Path, what: str) -> None:
    assert result.exit_code in (0, 2, 3), f"{what}: exit {result.exit_code}\n{result.output}"
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        f"{what}: {type(result.exception).__name__}: {result.exception}\n{result.output}"
    assert "Traceback" not in result.output, f"{what}: {result.output}"
    if result.exit_code == 2:
        errors = [line for line in result.output.splitlines() if line.startswith("error:")]
        assert len(errors) == 1, f"{what}: {result.output}"
        assert path.name in errors[0] or "--" in errors[0], f"{what}: {errors[0]}"


def _no_nan(out: Path, what: str) -> None:
    if not out.exists():
        return
    for f in out.rglob("*"):
        if f.suffix in (".csv", ".json"):
            text = f.read_text()
            assert not NAN.search(text), f"{what}: NaN in {f.name}"


def exercise(workdir: Path, scenario: Path, data: dict, tag: str, extra=()) -> tuple[int, int]:
    """check, then (when accepted) run with a one-second budget; returns both exit codes."""
    path = workdir / "scenarios" / (scenario.parent.name if scenario.parent.name == "sweeps" else "") / f"fuzz-{tag}.toml"
    path.write_text(dump_toml(data))
    runner = CliRunner()
    what = f"{scenario.name} {tag}"
    checked = runner.invoke(app, ["check", str(path), *extra])
    _check_outcome(checked, path, what + " check")
    ran = -1
    if checked.exit_code == 0:
        out = workdir / "out" / tag
        shutil.rmtree(out, ignore_errors=True)
        result = runner.invoke(app, ["run", str(path), "--out", str(out), "--progress", "none", "--no-plots",
                                     *BUDGET, *extra])
        _check_outcome(result, path, what + " run")
        _no_nan(out, what)
        ran = result.exit_code
    return checked.exit_code, ran


def _mutated(workdir, data):
    scenario = data.draw(st.sampled_from(SHIPPED), label="scenario")
    tree = tomllib.loads(scenario.read_text())
    path = data.draw(st.sampled_from(leaves(tree)), label="path")
    kind, value = data.draw(MUTATIONS, label="mutation")
    mutate(tree, path, kind, value)
    exercise(workdir, scenario, tree, "hyp")


FUZZ_SETTINGS = dict(deadline=None, database=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@settings(max_examples=15, derandomize=True, **FUZZ_SETTINGS)
@given(data=st.data())
def test_mutated_shipped_scenarios_exit_cleanly(workdir, data):
    _mutated(workdir, data)


@pytest.mark.slow
@settings(max_examples=150, derandomize=True, **FUZZ_SETTINGS)  # other draws than the test above
@given(data=st.data())
def test_many_more_mutated_shipped_scenarios_exit_cleanly(workdir, data):
    _mutated(workdir, data)


@pytest.mark.parametrize("case", REGRESSIONS, ids=[c["id"] for c in REGRESSIONS])
def test_fuzz_regressions(workdir, case):
    """Mutations that once crashed, hung, exhausted memory or answered wrongly with exit 0; each
    now gets the outcome it should (``expect``: the exit codes allowed for check, then run)."""
    scenario = ROOT / "scenarios" / case["scenario"]
    tree = tomllib.loads(scenario.read_text())
    for key, value in case.get("set", {}).items():
        node = tree
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = Deep(value["deep"]) if isinstance(value, dict) and "deep" in value else value
    for key in case.get("remove", []):
        *parents, last = key.split(".")
        node = tree
        for p in parents:
            node = node[p]
        node.pop(last, None)
    args = list(case.get("args", []))  # after the one-second budget: a case may give itself more
    if "set_arg_deep" in case:
        deep = case["set_arg_deep"]
        args = ["--set", f"{deep['key']}=" + _value(Deep(deep["deep"]))]
    checked, ran = exercise(workdir, scenario, tree, case["id"], args)
    assert checked in case["check"], f"check exited {checked}"
    if "run" in case:
        assert ran in case["run"], f"run exited {ran}"


# ----------------------------------------------------------------------------- families

HUGE_INTEGERS = [2**63 - 1, 2**63, 2**64 + 1, -(2**63), 10**40, -(10**40)]
NUMERIC_PATHS = {s: [p for p in leaves(tomllib.loads(s.read_text()))
                     if isinstance(_parent(tomllib.loads(s.read_text()), p)[p[-1]], (int, float))
                     and not isinstance(_parent(tomllib.loads(s.read_text()), p)[p[-1]], bool)]
                 for s in SHIPPED}


@settings(max_examples=12, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_huge_integers_exit_cleanly(workdir, data):
    """An integer of 64 bits or more anywhere a number goes (H = 2^63 - 1 once ran for ever)."""
    scenario = data.draw(st.sampled_from([s for s in SHIPPED if NUMERIC_PATHS[s]]), label="scenario")
    tree = tomllib.loads(scenario.read_text())
    path = data.draw(st.sampled_from(NUMERIC_PATHS[scenario]), label="path")
    mutate(tree, path, "number", data.draw(st.sampled_from(HUGE_INTEGERS), label="value"))
    exercise(workdir, scenario, tree, "huge")


@pytest.mark.parametrize("length", [255, 300, 5000])
def test_long_names_exit_cleanly(workdir, length):
    """File names too long for the file system: for the scenario itself and for the tables it names."""
    runner = CliRunner()
    res = runner.invoke(app, ["check", str(workdir / ("n" * length + ".toml"))])
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert res.exit_code == 2 and len(errors) == 1 and "Traceback" not in res.output, res.output
    base = ROOT / "scenarios" / "fig9.toml"
    for key in ("cell", "extensibility"):
        tree = tomllib.loads(base.read_text())
        long_file = "t" * length + ".csv"
        if key == "cell":
            tree["cell"] = {"shape": "table", "file": long_file, "turgor": 1.0, "wall_thickness": 0.5}
            tree.setdefault("growth_zone", {})["arc_length"] = 1.5
        else:
            tree["wall"]["extensibility"] = {"profile": "table", "file": long_file}
        checked, _ = exercise(workdir, base, tree, f"long-{key}-{length}")
        assert checked == 2


def _outline_csv(kind: str, scale: float, aspect: float) -> str:
    t = np.linspace(0.0, np.pi / 2, 30)
    r = np.concatenate((np.sin(t), np.ones(12))) * scale
    z = np.concatenate((aspect * np.cos(t), -np.linspace(0.1, 3.0, 12))) * scale
    if kind == "negative-r":
        r[10] = -0.3 * scale
    elif kind == "rising-z":
        z = -z
    elif kind == "few":
        r, z = r[:3], z[:3]
    elif kind == "closed":  # a whole sphere's meridian
        t = np.linspace(0.0, np.pi, 40)
        r, z = np.sin(t) * scale, np.cos(t) * scale
        r[-1] = 0.0
    return "r,z\n" + "\n".join(f"{a:.12g},{b:.12g}" for a, b in zip(r, z)) + "\n"


GEOMETRIES = st.one_of(
    st.tuples(st.just("ellipse"), st.sampled_from([0.05, 0.3, 0.5, 1.0, 1.5, 3.0, 20.0]),
              st.sampled_from([0.01, 0.6, 1.5, 3.0, 4.0, 100.0, 1e6])),
    st.tuples(st.just("table"), st.sampled_from(["plain", "negative-r", "rising-z", "few", "closed"]),
              st.sampled_from([1e-6, 1.0, 1e6])),
)


@settings(max_examples=16, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_ellipse_and_table_geometries_exit_cleanly(workdir, data):
    """Ellipses of every aspect and growth-zone length, and table outlines (plain, one point
    with r < 0, z rising from the pole, too few points, a closed meridian) at every scale."""
    shape, a, b = data.draw(GEOMETRIES, label="geometry")
    base = ROOT / "scenarios" / "fig9.toml"
    tree = tomllib.loads(base.read_text())
    if shape == "ellipse":
        tree["cell"].update(shape="ellipse", aspect=a)
        tree.setdefault("growth_zone", {})["arc_length"] = b
        tag = f"ellipse-{a}-{b}"
    else:
        name = f"outline-{a}-{b}.csv"
        (workdir / "scenarios" / name).write_text(_outline_csv(a, b, 1.0))
        tree["cell"] = {"shape": "table", "file": name, "turgor": 1.0, "wall_thickness": 0.05 * b}
        tree.setdefault("growth_zone", {})["arc_length"] = 1.5 * b
        tag = f"table-{a}-{b}"
    checked, _ = exercise(workdir, base, tree, tag)
    if (shape == "ellipse" and b >= 100) or (shape == "table" and a in ("negative-r", "rising-z", "few")):
        assert checked == 2  # beyond the tip the model describes, or not an outline


FIT_KEYS = ["wall.flow_coupling", "wall.extensibility.scale", "cell.turgor", "numerics.points"]
BOUNDS = [-1e308, -5.0, -1.0, -1e-300, 0.0, 0.05, 0.3, 0.9, 0.999, 1.0, 5.0, 2**63 - 1, 1e308]


@settings(max_examples=20, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(key=st.sampled_from(FIT_KEYS), low=st.sampled_from(BOUNDS), high=st.sampled_from(BOUNDS))
def test_fit_bounds_are_refused_or_valid(key, low, high):
    """Every bound of a fit is a value ``check`` accepts, or the fit is refused before any run,
    with one message naming the key."""
    from tipcli import fitting
    from tipcli.common.errors import ScenarioError
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    fit_dir = ROOT / "scenarios" / "fit"
    try:
        problem = fitting.prepare(fit_dir / "cell.toml", fit_dir / "obs.csv", [f"{key}={low!r}:{high!r}"])
    except ScenarioError as exc:
        assert exc.key == key or key in str(exc), str(exc)
        return
    for bound in (low, high):  # accepted: each bound passes check
        build(load_scenario(fit_dir / "cell.toml", [f"{key}={bound!r}"]))
    assert problem.keys == [key]


# Initial shapes and growth-zone lengths: an accepted scenario's answer (tip speed, pole
# curvature) may change between 41 and 81 points by no more than its stated accuracy (the
# scheme's own error estimate, never below ACCURACY_FLOOR), unless the run carries a note.
ACCURACY_FLOOR = 1e-3
SHAPES = st.one_of(
    st.tuples(st.just("hemisphere"), st.just(1.0), st.floats(0.3, 4.2)),
    st.tuples(st.just("ellipse"), st.floats(0.3, 3.0), st.floats(0.2, 1.3)),   # zone: that fraction of the dome, onto the cylinder
    st.tuples(st.just("sphere"), st.just(1.0), st.floats(0.3, 3.1)),
    st.tuples(st.just("table"), st.floats(0.5, 2.0), st.floats(0.5, 3.0)),     # an elliptical outline of that aspect
)


def _shape_scenario(workdir: Path, shape: str, aspect: float, length: float) -> dict:
    from tipcli.scenario.limits import quarter_ellipse_length

    cell = {"shape": shape, "radius": 1.0, "turgor": 1.0, "wall_thickness": 0.1}
    arc = length
    if shape == "ellipse":
        cell["aspect"] = aspect
        arc = length * quarter_ellipse_length(1.0, aspect)
    if shape == "table":
        name = f"shape-{aspect:.6g}.csv"
        (workdir / "scenarios" / name).write_text(_outline_csv("plain", 1.0, aspect))
        cell = {"shape": "table", "file": name, "turgor": 1.0, "wall_thickness": 0.1}
    return {"name": "shapes", "units": "nondimensional", "cell": cell,
            "growth_zone": {"arc_length": arc, "boundary": "material" if shape == "sphere" else "follows-tip"},
            "wall": {"extensibility": {"profile": "cos2", "scale": 1.0, "width": 1.0}, "flow_coupling": 0.5},
            "numerics": {"points": 41}, "stop": {"t_end": 0.05}, "output": {"every": 0.05}}


def _answers_agree(workdir: Path, shape: str, aspect: float, length: float) -> None:
    import tipcli
    from tipcli.common.errors import ScenarioError

    data = _shape_scenario(workdir, shape, aspect, length)
    path = workdir / "scenarios" / "shapes.toml"
    path.write_text(dump_toml(data))
    runs = {}
    for n in (41, 81):
        try:
            runs[n] = tipcli.simulate(path, set={"numerics.points": n})
        except ScenarioError:
            return  # refused: a clear answer
    coarse, fine = runs[41], runs[81]
    if coarse.status != "completed" or fine.status != "completed":
        return  # failed with a diagnosis (exit 3)
    if coarse.built.cautions or fine.built.cautions:
        return  # the answer carries a note
    stated = max(coarse.built.stepper.error_estimate() or 0.0, ACCURACY_FLOOR)
    for what, a, b in (("tip speed", coarse.tip_speed, fine.tip_speed),
                       ("pole curvature", coarse.profile["kappa_s"][0], fine.profile["kappa_s"][0])):
        scale = max(abs(b), 1e-12)
        assert abs(a - b) <= stated * scale, (f"{shape} aspect {aspect:.3g} length {length:.3g}: {what} "
                                              f"{a:.6g} at 41 points, {b:.6g} at 81 (stated accuracy {stated:.2g})")


@settings(max_examples=4, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(geometry=SHAPES)
def test_accepted_shapes_agree_between_41_and_81_points(workdir, geometry):
    _answers_agree(workdir, *geometry)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(geometry=SHAPES)
def test_accepted_shapes_agree_between_41_and_81_points_sweep(workdir, geometry):
    _answers_agree(workdir, *geometry)
