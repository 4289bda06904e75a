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
    elif kind == "unknown" and isinstance(parent, dict):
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


@settings(max_examples=50, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_shipped_scenarios_exit_cleanly(workdir, data):
    scenario = data.draw(st.sampled_from(SHIPPED), label="scenario")
    tree = tomllib.loads(scenario.read_text())
    path = data.draw(st.sampled_from(leaves(tree)), label="path")
    kind, value = data.draw(MUTATIONS, label="mutation")
    mutate(tree, path, kind, value)
    exercise(workdir, scenario, tree, "hyp")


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
