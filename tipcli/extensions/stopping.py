"""Stopping rules. Built-ins register with ``@register_stop_rule``, as plugins do.

A rule is built from its scenario table (``{ rule = "steady", tolerance = 1e-3 }``), its
typed ``parameters`` validated on load, and asked after every recorded step whether the run
should stop; it answers with a reason (which becomes ``stop_reason``) or None.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from ..common.plugin_failures import PluginFailure, Running, failure
from .registry import Parameter, ParameterError, Registered, Registry, read_parameters, unknown_parameter
from ..common.errors import ScenarioError
from ..common.units import nondimensional_note, with_unit


@dataclass
class Monitor:
    """What the run loop knows when it asks the rules (scenario units).

    time, steps, wall_seconds (s of computer time), tip_advance (length along the axis since
    the start), shape_change (rms d kappa_s/dt / kappa_s(0), 1/time), error (vs the analytic
    steady state, when there is one), pole_curvature (1/length), tip_speed (length/time), and
    ``state``: the current CellState (read it, do not change it), ``scheme_metrics``: the
    scheme's own work and error figures (Scheme.metrics), and ``units``: the scenario's units (a
    ``tipcli.plugins.Units``, for a rule's message: ``tipcli.plugins.with_unit``; None when not known).
    """

    time: float
    steps: int
    wall_seconds: float
    tip_advance: float
    shape_change: float
    error: Optional[float] = None
    pole_curvature: Optional[float] = None
    tip_speed: Optional[float] = None
    state: Any = None
    scheme_metrics: dict = field(default_factory=dict)  # the scheme's own (Scheme.metrics)
    units: Any = None  # the scenario's tipcli.common.units.Units


STOP_RULES = Registry("stopping rule")


def register_stop_rule(name: str):
    """Class decorator: make a stopping rule available under ``name``.

    Parameters
    ----------
    name : str
        How ``[stop] rules`` names it: ``{ rule = "name", ... }``.

    Returns
    -------
    Callable[[type], type]
        Registers the ``StopRule`` subclass it decorates (its ``rule_name`` set to ``name``).
    """
    return STOP_RULES.register(name, "rule_name")


class StopRule(Registered):
    """Base class. Subclasses declare ``parameters`` (name -> Parameter) and ``check``."""

    rule_name = "abstract"
    entry_kind, name_attribute = "stopping rule", "rule_name"
    parameters: dict = {}

    def __init__(self, **params):
        for key, value in params.items():
            setattr(self, key, value)
        self.setup()

    def setup(self) -> None:
        """Prepare state after the parameters are set (e.g. a history buffer)."""

    def check(self, monitor: Monitor) -> Optional[str]:  # pragma: no cover - overridden
        raise NotImplementedError


STOP_RULES.base, STOP_RULES.method = StopRule, "check"


def reason_to_stop(rule: StopRule, monitor: Monitor) -> Optional[str]:
    """Ask ``rule``; its answer as a reason to stop, or None to go on.

    The contract: a non-empty string is the reason; None or False means go on; True means stop,
    with the reason "stopping rule 'NAME' said stop". Anything else, and anything the rule
    raises (sys.exit included), is a PluginFailure naming the rule.
    """
    label = rule.display_name()
    try:
        with Running(label):
            answer = rule.check(monitor)
    except (KeyboardInterrupt, PluginFailure):
        raise
    except BaseException as exc:
        raise failure(label, exc, rule.info()) from None
    if answer is None or answer is False:
        return None
    if answer is True or (type(answer).__module__ == "numpy" and type(answer).__name__ in ("bool", "bool_")):
        return f"stopping rule '{rule.rule_name}' said stop" if bool(answer) else None
    if isinstance(answer, str) and answer.strip():
        return answer
    what = "an empty string" if isinstance(answer, str) else f"{answer!r} ({type(answer).__name__})"
    raise PluginFailure(f"{label} returned {what}; check() must return a reason to stop (a non-empty string), "
                        f"True, or None/False to go on", rule.info())


@register_stop_rule("steady")
class SteadyShape(StopRule):
    """Stop when the shape change rate (rms d kappa_s/dt over the pole curvature) falls below tolerance."""

    parameters = {"tolerance": Parameter(positive=True, doc="1/time"),
                  "after": Parameter(0.0, minimum=0.0, unit="time", doc="earliest time to stop")}

    def check(self, m):
        if m.time >= self.after and m.shape_change < self.tolerance:
            return (f"steady: shape change {with_unit(m.shape_change, 'rate', m.units, '.3g')} below "
                    f"{with_unit(self.tolerance, 'rate', m.units)}{nondimensional_note(m.units)}")
        return None


@register_stop_rule("tip-length")
class TipLength(StopRule):
    """Stop when the tip has advanced length along the axis."""

    parameters = {"length": Parameter(positive=True, unit="length")}

    def check(self, m):
        if m.tip_advance >= self.length:
            return (f"tip advanced {with_unit(m.tip_advance, 'length', m.units, '.4g')} (limit "
                    f"{with_unit(self.length, 'length', m.units)}){nondimensional_note(m.units)}")
        return None


@register_stop_rule("wall-clock")
class WallClock(StopRule):
    """Stop after seconds of computer time."""

    parameters = {"seconds": Parameter(positive=True)}

    def check(self, m):
        if m.wall_seconds >= self.seconds:
            return f"wall-clock limit of {self.seconds:g} s reached"
        return None


@register_stop_rule("max-steps")
class MaxSteps(StopRule):
    """Stop after steps time steps."""

    parameters = {"steps": Parameter(kind="integer", minimum=1)}

    def check(self, m):
        if m.steps >= self.steps:
            return f"step limit of {int(self.steps)} reached"
        return None


def make_rule_spec(item, key: str, file, physical: bool) -> dict:
    """Validate one rule table; returns its resolved parameters (with 'rule')."""
    if not isinstance(item, dict):
        raise ScenarioError(file, key,
                            "a stopping rule must be a table such as { rule = \"steady\", tolerance = 1e-3 }")
    item = dict(item)
    name = item.pop("rule", None)
    if name is None:
        raise ScenarioError(file, f"{key}.rule", "missing 'rule' (the rule's name)")
    if not isinstance(name, str):
        raise ScenarioError(file, f"{key}.rule", f"'rule' must be a rule name (a string), got {name!r}")
    if name not in STOP_RULES:
        raise ScenarioError(file, f"{key}.rule", STOP_RULES.unknown(name))
    cls = STOP_RULES[name]
    if getattr(cls, "unloaded", False):  # from a plugin file that was not loaded: nothing to check
        cls(**item)
        return {"rule": name, **item}
    owner = f"rule '{name}'"
    try:
        out = {"rule": name, **read_parameters(cls.parameters, item, owner, physical)}
    except ParameterError as exc:
        raise ScenarioError(file, f"{key}.{exc.key}", str(exc)) from None
    if item:
        exc = unknown_parameter(item, cls.parameters, owner)
        raise ScenarioError(file, f"{key}.{exc.key}", str(exc))
    try:  # run the rule's setup now, so that check finds what run would
        _make_rule(cls, out)
    except PluginFailure as exc:
        raise ScenarioError(file, key, f"plugin error: {exc}") from None
    return out


def _make_rule(cls: type, spec: dict) -> StopRule:
    params = {k: v for k, v in spec.items() if k != "rule"}
    if cls.source == "built-in":
        return cls(**params)
    try:
        with Running(cls.display_name()):
            return cls(**params)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:
        raise failure(f"{cls.display_name()}, setting up,", exc, cls.info()) from None


class _FailedRule(StopRule):
    """Stands for a rule whose setup failed when the run started: the first question fails the run."""

    def __init__(self, rule: type, problem: PluginFailure):
        self.rule_name, self.source, self.problem = rule.rule_name, rule.source, problem

    def check(self, monitor):
        raise self.problem


def build_rules(specs: list[dict]) -> list[StopRule]:
    """The rules of a run; one whose setup fails fails the run at its first recorded step."""
    rules = []
    for spec in specs:
        cls = STOP_RULES[spec["rule"]]
        try:
            rules.append(_make_rule(cls, spec))
        except PluginFailure as exc:
            rules.append(_FailedRule(cls, exc))
    return rules
