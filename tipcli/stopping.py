"""Stopping rules. Built-ins register with ``@register_stop_rule``, as plugins do.

A rule is built from its scenario table (``{ rule = "steady", tolerance = 1e-3 }``) and asked
after every recorded step whether the run should stop; it answers with a reason or None.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Callable, Optional

from .scenario.errors import ScenarioError
from .scenario.units import UnitError, convert


@dataclass
class Monitor:
    """What the run loop knows when it asks the rules (scenario units)."""

    time: float
    steps: int
    wall_seconds: float
    tip_advance: float
    shape_change: float
    error: Optional[float] = None


STOP_RULES: dict[str, type] = {}


def register_stop_rule(name: str) -> Callable[[type], type]:
    """Class decorator: make a stopping rule available under ``name``."""

    def deco(cls: type) -> type:
        cls.rule_name = name
        STOP_RULES[name] = cls
        return cls

    return deco


class RuleError(ValueError):
    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class StopRule:
    """Base class. ``parameters`` maps each parameter to (unit kind or None, default or None)."""

    rule_name = "abstract"
    parameters: dict[str, tuple[Optional[str], Optional[float]]] = {}

    def __init__(self, **params):
        for key, value in params.items():
            setattr(self, key, value)

    def check(self, monitor: Monitor) -> Optional[str]:  # pragma: no cover - overridden
        raise NotImplementedError


@register_stop_rule("steady")
class SteadyShape(StopRule):
    """Stop when the shape changes slower than ``tolerance``: rms change of kappa_s per unit
    time divided by the pole curvature (1/time), after at least ``after``."""

    parameters = {"tolerance": (None, None), "after": ("time", 0.0)}

    def check(self, m):
        if m.time >= self.after and m.shape_change < self.tolerance:
            return f"steady: shape change {m.shape_change:.3g} below {self.tolerance:g}"
        return None


@register_stop_rule("tip-length")
class TipLength(StopRule):
    """Stop when the tip has advanced ``length`` along the axis."""

    parameters = {"length": ("length", None)}

    def check(self, m):
        if m.tip_advance >= self.length:
            return f"tip advanced {m.tip_advance:.4g} (limit {self.length:g})"
        return None


@register_stop_rule("wall-clock")
class WallClock(StopRule):
    """Stop after ``seconds`` of computer time."""

    parameters = {"seconds": (None, None)}

    def check(self, m):
        if m.wall_seconds >= self.seconds:
            return f"wall-clock limit of {self.seconds:g} s reached"
        return None


@register_stop_rule("max-steps")
class MaxSteps(StopRule):
    """Stop after ``steps`` time steps."""

    parameters = {"steps": (None, None)}

    def check(self, m):
        if m.steps >= self.steps:
            return f"step limit of {int(self.steps)} reached"
        return None


def make_rule_spec(item, key: str, file, physical: bool) -> dict:
    """Validate one rule table; returns its resolved parameters (with 'rule')."""
    if not isinstance(item, dict):
        raise ScenarioError(file, key, "a stopping rule must be a table such as { rule = \"steady\", tolerance = 1e-3 }")
    item = dict(item)
    name = item.pop("rule", None)
    if name is None:
        raise ScenarioError(file, f"{key}.rule", "missing 'rule' (the rule's name)")
    if not isinstance(name, str):
        raise ScenarioError(file, f"{key}.rule", f"'rule' must be a rule name (a string), got {name!r}")
    if name not in STOP_RULES:
        close = difflib.get_close_matches(str(name), STOP_RULES, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ScenarioError(file, f"{key}.rule", f"unknown stopping rule '{name}'{hint} "
                                                 f"(known: {', '.join(sorted(STOP_RULES))})")
    cls = STOP_RULES[name]
    out = {"rule": name}
    for pname, (kind, default) in cls.parameters.items():
        if pname not in item:
            if default is None:
                typo = difflib.get_close_matches(pname, [k for k in item if k not in cls.parameters], n=1)
                if typo:
                    raise ScenarioError(file, f"{key}.{typo[0]}", f"unknown parameter '{typo[0]}' for rule "
                                                                  f"'{name}'; did you mean '{pname}'? (rule "
                                                                  f"'{name}' needs '{pname}')")
                raise ScenarioError(file, f"{key}.{pname}", f"rule '{name}' needs '{pname}'")
            out[pname] = default
            continue
        value = item.pop(pname)
        if isinstance(value, str) and kind is not None and physical:
            try:
                value = convert(value, kind)
            except UnitError as exc:
                raise ScenarioError(file, f"{key}.{pname}", str(exc)) from None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ScenarioError(file, f"{key}.{pname}", f"'{pname}' must be a non-negative number, got {value!r}")
        out[pname] = float(value)
    if item:
        bad = sorted(item)[0]
        close = difflib.get_close_matches(bad, cls.parameters, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ScenarioError(file, f"{key}.{bad}", f"unknown parameter '{bad}' for rule '{name}'{hint}")
    return out


def build_rules(specs: list[dict]) -> list[StopRule]:
    rules = []
    for spec in specs:
        spec = dict(spec)
        cls = STOP_RULES[spec.pop("rule")]
        rules.append(cls(**spec))
    return rules
