"""The free parameters of a fit: ``--free KEY=LOW:HIGH`` and the scenario's own value of each key."""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any, Optional

from ..common.errors import ScenarioError
from ..common.units import UnitError, convert


@dataclass
class FreeParameter:
    """A free scenario key: its bounds and the start (the scenario's own value)."""

    key: str
    low: float
    high: float
    start: float


def parse_free(item: str, file) -> tuple[str, float, float]:
    """``KEY=LOW:HIGH`` as (key, low, high); raises ScenarioError naming the key."""
    if "=" not in item:
        raise ScenarioError(file, item, f"--free needs KEY=LOW:HIGH, got '{item}'")
    key, text = (p.strip() for p in item.split("=", 1))
    parts = [p.strip() for p in text.split(":")]
    if not key or len(parts) != 2:
        raise ScenarioError(file, key, f"--free needs KEY=LOW:HIGH, got '{item}'")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise ScenarioError(file, key, f"--free {item}: the bounds must be numbers (in the scenario's units)") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ScenarioError(file, key, f"--free {item}: the bounds must be finite")
    if not low < high:
        raise ScenarioError(file, key, f"--free {item}: the low bound must be below the high bound")
    return key, low, high


def _number_of(value: Any) -> Optional[float]:
    """A number from a scenario value: a number, or a quantity string in base units."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        for kind in ("length", "stress", "time", "speed"):
            try:
                return convert(value, kind)
            except UnitError:
                continue
    return None


_ABSENT = object()


def _lookup(source: dict, parts: list) -> Any:
    """The value at the dotted path ``parts`` of ``source`` (``_ABSENT`` where there is none)."""
    node: Any = source
    for part in parts:
        if not (isinstance(node, dict) and part in node):
            return _ABSENT
        node = node[part]
    return node


def _number_at(node: Any, key: str, file) -> float:
    """The number a found scenario value stands for; ScenarioError for a table or a non-number."""
    if isinstance(node, dict):
        inner = ", ".join(f"{key}.{k}" for k, v in node.items() if _number_of(v) is not None)
        raise ScenarioError(file, key, f"--free {key}: that key is a table, not a number"
                            + (f"; free one of its numbers: {inner}" if inner else ""))
    number = _number_of(node)
    if number is None:
        raise ScenarioError(file, key, f"--free {key}: the scenario's value {node!r} is not a number")
    return number


def _missing(data: dict, parts: list, key: str, file) -> ScenarioError:
    """The error for a key the scenario has no value for: where the path stops matching."""
    node, done = data, []
    for part in parts:
        if isinstance(node, dict) and part in node:
            node, done = node[part], done + [part]
            continue
        where = ".".join(done)
        close = difflib.get_close_matches(part, [str(k) for k in node], n=1) if isinstance(node, dict) else []
        if close:
            return ScenarioError(file, key, f"--free {key}: no key '{part}'"
                                 + (f" in [{where}]" if where else "") + f"; did you mean '{close[0]}'?")
        break
    return ScenarioError(file, key, f"--free {key}: the scenario has no value for this key; give its start with "
                                    f"--set {key}=VALUE (or check the spelling)")


def scenario_value(data: dict, resolved: dict, key: str, file) -> float:
    """The value of dotted ``key`` in the scenario (its file with --set applied, else its
    defaults); raises ScenarioError when there is none or it is not a number."""
    parts = key.split(".")
    for source in (data, resolved):
        node = _lookup(source, parts)
        if node is not _ABSENT and node is not None:
            return _number_at(node, key, file)
    raise _missing(data, parts, key, file)
