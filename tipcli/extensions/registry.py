"""Name-to-class tables for profiles and stopping rules, and typed parameters.

Built-ins and plugins register through the same ``Registry.register`` decorator; each entry
remembers where it came from (built-in, an installed package, a file).
"""
from __future__ import annotations

import contextlib
import difflib
import inspect
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Optional

from ..core.scheme import ValueSpec
_REQUIRED = object()
KINDS = ("number", "integer", "string")
UNIT_KINDS = ("length", "time", "stress", "speed")


class ParameterError(ValueError):
    """A parameter is wrong; ``key`` names it."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class PluginError(RuntimeError):
    """A plugin could not be loaded or registered; the message names the plugin."""


@dataclass(frozen=True)
class Parameter(ValueSpec):
    """A typed, validated parameter of a profile or stopping rule.

    kind: "number", "integer" or "string"; unit: a unit kind ("length", "time", "stress",
    "speed") whose quantity strings are accepted in physical scenarios; choices for strings.
    """

    default: Any = _REQUIRED
    unit: Optional[str] = None
    choices: Optional[tuple] = None
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED

    def problem(self) -> Optional[str]:
        """What is wrong with this declaration, in words, or None when it is usable."""
        if self.kind not in KINDS:
            return f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}"
        found = self._string_problem() if self.kind == "string" else self._number_problem()
        if found:
            return found
        if not isinstance(self.positive, bool):
            return f"positive must be True or False, got {self.positive!r}"
        return None if self.required else self._default_problem()

    def _string_problem(self) -> Optional[str]:
        for attr in ("minimum", "maximum", "unit"):
            if getattr(self, attr) is not None:
                return f"a string parameter cannot have {attr} (set kind=\"number\" for numbers)"
        if self.positive:
            return "a string parameter cannot be positive (set kind=\"number\" for numbers)"
        if self.choices is not None and (not isinstance(self.choices, (tuple, list)) or not self.choices
                                         or not all(isinstance(c, str) for c in self.choices)):
            return f"choices must be a non-empty tuple of strings, got {self.choices!r}"
        return None

    def _number_problem(self) -> Optional[str]:
        if self.choices is not None:
            return "choices are for string parameters (kind=\"string\")"
        if self.unit is not None and self.unit not in UNIT_KINDS:
            return f"unit must be one of {', '.join(UNIT_KINDS)}, got {self.unit!r}"
        for attr in ("minimum", "maximum"):
            bound = getattr(self, attr)
            if bound is not None and (isinstance(bound, bool) or not isinstance(bound, (int, float))
                                      or not math.isfinite(bound)):
                return f"{attr} must be a finite number, got {bound!r}"
        if self.minimum is not None and self.maximum is not None and self.minimum > self.maximum:
            return f"minimum {self.minimum:g} is above maximum {self.maximum:g}"
        return None

    def _default_problem(self) -> Optional[str]:
        if self.kind != "string" and isinstance(self.default, str):
            return (f"the default {self.default!r} is not a number; a {self.kind} parameter needs a "
                    f"numeric default (in the scenario's units) or kind=\"string\"")
        try:
            self.read("default", self.default, physical=False)
        except ParameterError as exc:
            return f"the default does not satisfy the declaration: {exc}"
        return None

    def describe(self) -> str:
        parts = [self.kind]
        if self.unit:
            parts.append(self.unit)
        if self.positive:
            parts.append("> 0")
        if self.minimum is not None:
            parts.append(f">= {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        if self.choices:
            parts.append("one of " + "/".join(map(str, self.choices)))
        parts.append("required" if self.required else f"default {self.default!r}")
        return ", ".join(parts)

    def read(self, key: str, value: Any, physical: bool = True) -> Any:
        """``value`` checked against the declaration (a quantity string converted to the unit's
        base in a ``physical`` scenario); ParameterError naming ``key`` when it does not fit."""
        if self.kind == "string":
            if not isinstance(value, str):
                raise ParameterError(key, f"'{key}' must be a string, got {value!r}")
            if self.choices and value not in self.choices:
                raise ParameterError(key, f"'{key}' must be one of {', '.join(map(str, self.choices))}, got {value!r}")
            return value
        if isinstance(value, str) and self.unit is not None and physical:
            from ..common.units import UnitError, convert

            try:
                value = convert(value, self.unit)
            except UnitError as exc:
                raise ParameterError(key, str(exc)) from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(key, f"'{key}' must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(key, f"'{key}' must be finite")
        if self.kind == "integer":
            if not value.is_integer():
                raise ParameterError(key, f"'{key}' must be a whole number, got {value:g}")
            value = int(value)
        self._check_range(key, value)
        return value

    def _check_range(self, key: str, value: float) -> None:
        if self.positive and value <= 0:
            raise ParameterError(key, f"'{key}' must be positive, got {value:g}")
        if self.minimum is not None and value < self.minimum:
            raise ParameterError(key, f"'{key}' must be at least {self.minimum:g}, got {value:g}")
        if self.maximum is not None and value > self.maximum:
            raise ParameterError(key, f"'{key}' must be at most {self.maximum:g}, got {value:g}")


def read_parameters(declared: dict, given: dict, owner: str, physical: bool = True) -> dict:
    """Validate ``given`` against ``declared`` (name -> Parameter); pops what it reads."""
    out = {}
    for key, par in declared.items():
        if key in given:
            out[key] = par.read(key, given.pop(key), physical)
        elif par.required:
            typo = difflib.get_close_matches(key, [k for k in given if k not in declared], n=1)
            if typo:
                raise ParameterError(typo[0], f"unknown parameter '{typo[0]}'; did you mean '{key}'? "
                                              f"(the required parameter '{key}' is missing)")
            raise ParameterError(key, f"{owner} needs '{key}' (missing parameter '{key}')")
        else:
            out[key] = par.default
    return out


def unknown_parameter(given: dict, declared, owner: str) -> ParameterError:
    key = sorted(given)[0]
    close = difflib.get_close_matches(key, list(declared), n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return ParameterError(key, f"unknown parameter '{key}' for {owner}{hint}")


def check_declarations(cls: type, what: str, name: str) -> None:
    """Refuse a class whose ``parameters`` are not a dict of names to valid ``Parameter``s."""
    params = getattr(cls, "parameters", {})
    owner = f"{what} '{name}' ({getattr(cls, '__qualname__', cls)})"
    if not isinstance(params, dict):
        raise PluginError(f"{owner}: 'parameters' must be a dict of name -> Parameter(...), "
                          f"got {type(params).__name__}")
    for key, par in params.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise PluginError(f"{owner}: parameter names must be Python identifiers, got {key!r}")
        if not isinstance(par, Parameter):
            raise PluginError(f"{owner}: parameter '{key}' must be declared as Parameter(...), e.g. "
                              f"Parameter({par!r}), got a {type(par).__name__}")
        problem = par.problem()
        if problem:
            raise PluginError(f"{owner}: parameter '{key}': {problem}")


class Registered:
    """What a registered class (a profile, a stopping rule) says of itself: the kind of entry
    (``entry_kind``), the name it is registered under (its attribute ``name_attribute``) and
    where it came from (``source``, set by ``Registry.add``)."""

    entry_kind = "entry"
    name_attribute = ""
    source = "built-in"

    @classmethod
    def display_name(cls) -> str:
        """"KIND 'NAME'" and, for a plugin, where it comes from."""
        name = getattr(cls, cls.name_attribute)
        return f"{cls.entry_kind} '{name}'" + ("" if cls.source == "built-in" else f" ({cls.source})")

    @classmethod
    def info(cls) -> dict:
        return {"kind": cls.entry_kind, "name": getattr(cls, cls.name_attribute), "source": cls.source}

    @classmethod
    def summary(cls) -> str:
        """First line of the docstring."""
        doc = inspect.getdoc(cls) or ""
        return doc.strip().splitlines()[0] if doc else ""


class Registry:
    """A name -> class table that records each entry's source.

    ``base`` (set once the base class exists) is the class every entry must derive from;
    ``method`` the method it must implement.
    """

    def __init__(self, what: str):
        self.what = what
        self._items: dict[str, type] = {}
        self.sources: dict[str, str] = {}
        self.broken: dict[str, str] = {}
        self._source = "built-in"
        self.base: Optional[type] = None
        self.method = ""
        self.validate: Optional[Callable[[type], Optional[str]]] = None  # more checks: a problem or None
        self.unknown_hint = ""  # appended to the message for unknown names (e.g. plugins not loaded)

    def __contains__(self, name) -> bool:
        return name in self._items

    def __getitem__(self, name: str) -> type:
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def items(self):
        return self._items.items()

    @contextlib.contextmanager
    def source(self, source: str):
        """Registrations inside this block are recorded as coming from ``source``."""
        old, self._source = self._source, source
        try:
            yield
        finally:
            self._source = old

    def add(self, name: str, cls: type) -> type:
        if not isinstance(name, str) or not name:
            raise PluginError(f"{self.what} names must be non-empty strings, got {name!r}")
        if name in self._items and self._items[name] is not cls:
            raise PluginError(f"duplicate {self.what} name '{name}' from {self._source} "
                              f"(already registered by {self.sources[name]})")
        if self.base is not None:
            if not (isinstance(cls, type) and issubclass(cls, self.base)):
                raise PluginError(f"{self.what} '{name}' must be a subclass of tipcli.plugins."
                                  f"{self.base.__name__}, got {cls!r}")
            if self.method and getattr(cls, self.method) is getattr(self.base, self.method):
                raise PluginError(f"{self.what} '{name}' ({cls.__qualname__}) does not define {self.method}()")
            problem = self.validate(cls) if self.validate is not None else None
            if problem:
                raise PluginError(f"{self.what} '{name}' ({cls.__qualname__}): {problem}")
        check_declarations(cls, self.what, name)
        self._items[name] = cls
        self.sources.setdefault(name, self._source)
        cls.source = self.sources[name]
        return cls

    def remove(self, name: str) -> None:
        """Forget ``name`` (used for the stand-ins of plugins that were not loaded)."""
        self._items.pop(name, None)
        self.sources.pop(name, None)

    def register(self, name: str, attribute: str) -> Callable[[type], type]:
        def deco(cls: type) -> type:
            setattr(cls, attribute, name)
            return self.add(name, cls)

        return deco

    def unknown(self, name: str) -> str:
        """Message for a name that is not registered: the nearest match and the known names."""
        if name in self.broken:
            return f"{self.what} '{name}' comes from a plugin that failed to load: {self.broken[name]}"
        close = difflib.get_close_matches(str(name), list(self._items), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"unknown {self.what} '{name}'{hint} (known: {', '.join(sorted(self._items))}){self.unknown_hint}"
