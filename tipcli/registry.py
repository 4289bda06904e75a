"""Name-to-class tables for profiles and stopping rules, and typed parameters.

Built-ins and plugins register through the same ``Registry.register`` decorator; each entry
remembers where it came from (built-in, an installed package, a file).
"""
from __future__ import annotations

import contextlib
import difflib
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Optional

_REQUIRED = object()


class ParameterError(ValueError):
    """A parameter is wrong; ``key`` names it."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


class PluginError(RuntimeError):
    """A plugin could not be loaded or registered; the message names the plugin."""


@dataclass(frozen=True)
class Parameter:
    """A typed, validated parameter of a profile or stopping rule.

    kind: "number", "integer" or "string"; unit: a unit kind ("length", "time", "stress",
    "speed") whose quantity strings are accepted in physical scenarios; choices for strings.
    """

    default: Any = _REQUIRED
    kind: str = "number"
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    positive: bool = False
    unit: Optional[str] = None
    choices: Optional[tuple] = None
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED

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
        if self.kind == "string":
            if not isinstance(value, str):
                raise ParameterError(key, f"'{key}' must be a string, got {value!r}")
            if self.choices and value not in self.choices:
                raise ParameterError(key, f"'{key}' must be one of {', '.join(map(str, self.choices))}, got {value!r}")
            return value
        if isinstance(value, str) and self.unit is not None and physical:
            from .scenario.units import UnitError, convert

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
        if self.positive and value <= 0:
            raise ParameterError(key, f"'{key}' must be positive, got {value:g}")
        if self.minimum is not None and value < self.minimum:
            raise ParameterError(key, f"'{key}' must be at least {self.minimum:g}, got {value:g}")
        if self.maximum is not None and value > self.maximum:
            raise ParameterError(key, f"'{key}' must be at most {self.maximum:g}, got {value:g}")
        return value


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


class Registry:
    """A name -> class table that records each entry's source."""

    def __init__(self, what: str):
        self.what = what
        self._items: dict[str, type] = {}
        self.sources: dict[str, str] = {}
        self.broken: dict[str, str] = {}
        self._source = "built-in"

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
        self._items[name] = cls
        self.sources.setdefault(name, self._source)
        cls.source = self.sources[name]
        return cls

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
        return f"unknown {self.what} '{name}'{hint} (known: {', '.join(sorted(self._items))})"
