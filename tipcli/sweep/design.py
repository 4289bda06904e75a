"""Sweep axes and members.

Three kinds of axis, from the command line or from a scenario's ``[sweep]`` table:

- grid: ``key = [v1, v2, ...]``; the members are the cartesian product over all grid keys;
- zip: ``key = [v1, v2, ...]`` with every zip list the same length; the zip keys move together,
  position by position, and form one more factor of the product;
- random: ``samples`` points drawn with ``seed`` from ``ranges`` (uniform in [low, high],
  log-uniform, or uniform integers); one more factor of the product.

A member is the base scenario plus one ``key=value`` override per axis, exactly as ``--set``
writes them. Its id is a stable hash of the scenario values it resolves to.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Optional

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KEY_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*(\.[A-Za-z_][A-Za-z0-9_-]*)*$")
SCALES = ("linear", "log", "integer")
ID_LENGTH = 12


class SweepError(ValueError):
    """An invalid sweep given on the command line (the message names the option)."""


# ----------------------------------------------------------------------------- values


def _bare_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def toml_value(value: Any) -> str:
    """``value`` written as a TOML value, so that ``key=<this>`` reads back the same value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        if not value:
            return "{}"
        return "{ " + ", ".join(f"{_bare_key(k)} = {toml_value(v)}" for k, v in value.items()) + " }"
    return json.dumps(str(value))


def format_value(value: Any) -> str:
    """A short label for a parameter value (4 significant digits for floats)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict):
        inner = ", ".join(f"{k}={format_value(v)}" for k, v in value.items() if k != "profile")
        return f"{value['profile']}({inner})" if "profile" in value else "{" + inner + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def parse_value(text: str) -> Any:
    """One value as ``--set`` reads it: a TOML value, else the text as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text.strip()


def parse_values(text: str) -> list:
    """A comma-separated list of TOML values (commas inside tables, arrays and strings are kept)."""
    try:
        values = tomllib.loads(f"v = [{text}]")["v"]
    except tomllib.TOMLDecodeError:
        values = [parse_value(part) for part in text.split(",")]
    return values


def _split_assignment(item: str, option: str) -> tuple[str, str]:
    if "=" not in item:
        raise SweepError(f"{option} needs section.key=values, got '{item}'")
    key, text = item.split("=", 1)
    key = key.strip()
    if not KEY_PATTERN.match(key):
        raise SweepError(f"{option} {item}: '{key}' is not a dotted scenario key such as wall.flow_coupling")
    if not text.strip():
        raise SweepError(f"{option} {key}: no values after '='")
    return key, text


# ----------------------------------------------------------------------------- axes


@dataclass(frozen=True)
class Axis:
    """A grid or zip axis: a scenario key and the values it takes."""

    key: str
    values: tuple


@dataclass(frozen=True)
class Range:
    """A random axis: ``key`` drawn from [low, high]; scale linear, log or integer (both ends included)."""

    key: str
    low: float
    high: float
    scale: str = "linear"

    def draw(self, u: Any) -> list:
        """Map uniform numbers u in [0, 1) to values of this range."""
        if self.scale == "log":
            lo, hi = math.log(self.low), math.log(self.high)
            return [math.exp(lo + float(x) * (hi - lo)) for x in u]
        if self.scale == "integer":
            n = int(self.high) - int(self.low) + 1
            return [int(self.low) + min(int(float(x) * n), n - 1) for x in u]
        return [self.low + float(x) * (self.high - self.low) for x in u]

    def spec(self) -> str:
        prefix = {"linear": "", "log": "log:", "integer": "int:"}[self.scale]
        lo, hi = (int(self.low), int(self.high)) if self.scale == "integer" else (self.low, self.high)
        return f"{prefix}{lo}:{hi}"


def parse_range(key: str, text: Any, where: str) -> Range:
    """``lo:hi``, ``log:lo:hi`` or ``int:lo:hi`` (a string), or a [low, high] pair; raises ValueError."""
    scale, (lo, hi) = _range_ends(text, where)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{where}: the ends of a range must be finite")
    if not lo < hi:
        raise ValueError(f"{where}: the low end must be below the high end, got {lo:g} and {hi:g}")
    if scale == "log" and lo <= 0:
        raise ValueError(f"{where}: a log range needs a positive low end, got {lo:g}")
    if scale == "integer" and not (lo.is_integer() and hi.is_integer()):
        raise ValueError(f"{where}: an integer range needs whole-number ends, got {lo:g} and {hi:g}")
    return Range(key, lo, hi, scale)


def _range_ends(text: Any, where: str) -> tuple[str, list[float]]:
    """A range's scale ("linear", "log" or "integer") and its two ends as written, not yet checked."""
    if isinstance(text, (list, tuple)):
        if len(text) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in text):
            raise ValueError(f"{where}: a range is [low, high] with two numbers, got {toml_value(list(text))}")
        scale, parts = "linear", [float(v) for v in text]
    elif isinstance(text, str):
        pieces = [p.strip() for p in text.split(":")]
        scale = "linear"
        if len(pieces) == 3 and pieces[0] in ("log", "int", "integer", "linear", "lin"):
            scale = {"log": "log", "int": "integer", "integer": "integer"}.get(pieces[0], "linear")
            pieces = pieces[1:]
        if len(pieces) != 2:
            raise ValueError(f"{where}: a range is lo:hi, log:lo:hi or int:lo:hi, got '{text}'")
        try:
            parts = [float(p) for p in pieces]
        except ValueError:
            raise ValueError(f"{where}: the ends of a range must be numbers, got '{text}'") from None
    else:
        raise ValueError(f"{where}: a range is [low, high] or a string \"lo:hi\", \"log:lo:hi\", \"int:lo:hi\"")
    return scale, parts


@dataclass
class SweepDesign:
    """All the axes of a sweep; ``points()`` lists the members' values, in a fixed order."""

    grid: list[Axis] = field(default_factory=list)
    zipped: list[Axis] = field(default_factory=list)
    ranges: list[Range] = field(default_factory=list)
    samples: int = 0
    seed: int = 0
    source: str = "command line"

    @property
    def keys(self) -> list[str]:
        return [a.key for a in self.grid] + [a.key for a in self.zipped] + [r.key for r in self.ranges]

    @property
    def empty(self) -> bool:
        return not self.keys

    # whole: a validator, one check per rule of a sweep's axes
    def check(self, fail) -> None:
        """Consistency checks; ``fail(kind, key, message)`` raises the caller's error."""
        seen = set()
        for kind, key in ([("grid", a.key) for a in self.grid] + [("zip", a.key) for a in self.zipped]
                          + [("random", r.key) for r in self.ranges]):
            if key in seen:
                fail(kind, key, f"'{key}' is given as an axis twice")
            seen.add(key)
        for axis in self.grid + self.zipped:
            if not axis.values:
                fail("grid" if axis in self.grid else "zip", axis.key, f"'{axis.key}' has no values")
        if self.zipped:
            lengths = {a.key: len(a.values) for a in self.zipped}
            if len(set(lengths.values())) > 1:
                listed = ", ".join(f"{k} has {n}" for k, n in lengths.items())
                fail("zip", self.zipped[0].key, f"zip axes must have the same number of values ({listed})")
        if self.ranges and self.samples < 1:
            fail("random", self.ranges[0].key, "random ranges need a number of samples (--random N)")
        if self.samples and not self.ranges:
            fail("random", "", "random samples need at least one range (--range key=lo:hi)")
        keys = sorted(seen)
        for a, b in zip(keys, keys[1:]):
            if b.startswith(a + "."):
                fail("grid", b, f"'{b}' lies inside the axis '{a}'; sweep one or the other")

    def points(self) -> list[dict[str, Any]]:
        """The members' values: {key: value} in axis order, grid axes varying slowest."""
        blocks: list[list[dict]] = [[{a.key: v} for v in a.values] for a in self.grid]
        if self.zipped:
            blocks.append([{a.key: a.values[i] for a in self.zipped} for i in range(len(self.zipped[0].values))])
        if self.ranges:
            import numpy as np

            u = np.random.default_rng(self.seed).random((self.samples, len(self.ranges)))
            columns = [r.draw(u[:, j]) for j, r in enumerate(self.ranges)]
            blocks.append([{r.key: columns[j][i] for j, r in enumerate(self.ranges)} for i in range(self.samples)])
        points = []
        for combo in itertools.product(*blocks):
            point: dict[str, Any] = {}
            for part in combo:
                point.update(part)
            points.append(point)
        return points

    def describe(self) -> dict:
        """A JSON-ready description (written to sweep.json)."""
        out: dict[str, Any] = {"source": self.source}
        if self.grid:
            out["grid"] = {a.key: list(a.values) for a in self.grid}
        if self.zipped:
            out["zip"] = {a.key: list(a.values) for a in self.zipped}
        if self.ranges:
            out["random"] = {"samples": self.samples, "seed": self.seed,
                             "ranges": {r.key: r.spec() for r in self.ranges}}
        return out


def design_from_options(grid: Iterable[str] = (), zipped: Iterable[str] = (), ranges: Iterable[str] = (),
                        samples: Optional[int] = None, seed: Optional[int] = None) -> SweepDesign:
    """The design given by --grid, --zip, --range, --random and --seed (raises SweepError)."""
    design = SweepDesign(seed=seed or 0, samples=samples or 0)
    for item in grid:
        key, text = _split_assignment(item, "--grid")
        design.grid.append(Axis(key, tuple(parse_values(text))))
    for item in zipped:
        key, text = _split_assignment(item, "--zip")
        design.zipped.append(Axis(key, tuple(parse_values(text))))
    for item in ranges:
        key, text = _split_assignment(item, "--range")
        try:
            design.ranges.append(parse_range(key, text.strip(), f"--range {key}"))
        except ValueError as exc:
            raise SweepError(str(exc)) from None
    if samples is not None and samples < 1:
        raise SweepError(f"--random needs a positive number of members, got {samples}")
    if seed is not None and seed < 0:
        raise SweepError(f"--seed must not be negative, got {seed}")

    def fail(kind, key, message):
        option = {"grid": "--grid", "zip": "--zip", "random": "--random"}[kind]
        raise SweepError(f"{option}: {message}")

    design.check(fail)
    return design


def _flatten(table: dict, prefix: str = "") -> list[tuple[str, Any]]:
    """Nested tables to dotted keys: {"wall": {"nu": [..]}} and {"wall.nu": [..]} are the same."""
    items = []
    for k, v in table.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            items.extend(_flatten(v, key))
        else:
            items.append((key, v))
    return items


def design_from_table(table: dict, file) -> SweepDesign:
    """The design of a scenario's [sweep] table (as read by the loader; raises ScenarioError)."""
    from ..common.errors import ScenarioError

    def fail(kind, key, message):
        where = f"sweep.{kind}" + (f".{key}" if key and kind != "random" else "")
        if kind == "random":
            where = "sweep.random.ranges" + (f".{key}" if key else "")
        raise ScenarioError(file, where, message)

    design = SweepDesign(source=f"[sweep] table of {Path(str(file)).name}")
    for kind, target in (("grid", design.grid), ("zip", design.zipped)):
        for key, values in _flatten(table.get(kind) or {}):
            if not KEY_PATTERN.match(key):
                fail(kind, key, f"'{key}' is not a dotted scenario key such as wall.flow_coupling")
            if not isinstance(values, list):
                fail(kind, key, f"'{key}' must be a list of values, got {toml_value(values)}")
            target.append(Axis(key, tuple(values)))
    rnd = table.get("random")
    if rnd:
        design.samples, design.seed = int(rnd["samples"]), int(rnd["seed"])
        for key, spec in _flatten(rnd["ranges"]):
            try:
                design.ranges.append(parse_range(key, spec, f"'{key}'"))
            except ValueError as exc:
                fail("random", key, str(exc))
    design.check(fail)
    return design


# ----------------------------------------------------------------------------- members


def _canonical(value: Any) -> Any:
    """Numbers as floats (so 1 and 1.0 hash alike), tables with sorted keys."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    return str(value)


def parameters_id(resolved: dict) -> str:
    """A stable id for a resolved scenario: the first 12 hex digits of the SHA-256 of its values."""
    text = json.dumps(_canonical(resolved), sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:ID_LENGTH]


@dataclass
class Member:
    """One run of a sweep: the values of its axes and the overrides that give them.

    ``error`` is set when the member's scenario does not load (it is recorded as failed and
    not run); its id then hashes the overrides instead of the resolved values.
    """

    id: str
    parameters: dict
    overrides: list
    error: Optional[str] = None


def member_overrides(point: dict, sets: Iterable[str] = ()) -> list[str]:
    """The ``--set`` style overrides of one member: the common sets, then one per axis."""
    return list(sets) + [f"{k}={toml_value(v)}" for k, v in point.items()]


def plan_members(scenario: Path, design: SweepDesign, sets: Iterable[str] = ()) -> tuple[list[Member], int]:
    """Resolve every member (scenario load only, no run); returns (members, duplicates dropped).

    Raises the first ScenarioError when no member resolves: the axes themselves are wrong.
    """
    from ..scenario import ScenarioError, load_scenario

    members: list[Member] = []
    ids: set[str] = set()
    duplicates = 0
    first_error: Optional[ScenarioError] = None
    for point in design.points():
        overrides = member_overrides(point, sets)
        error = None
        try:
            mid = parameters_id(load_scenario(scenario, overrides).resolved)
        except ScenarioError as exc:
            first_error = first_error or exc
            error = str(exc)
            mid = "x" + parameters_id({"overrides": overrides})[1:]
        if mid in ids:
            duplicates += 1
            continue
        ids.add(mid)
        members.append(Member(id=mid, parameters=point, overrides=overrides, error=error))
    if first_error is not None and all(m.error for m in members):
        raise first_error
    return members, duplicates
