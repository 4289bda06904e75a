"""Quantities with units in scenarios, converted once on load.

Physical scenarios use um for length, MPa for stress and minutes for time; a value given as
a string such as "0.3 MPa", "300 kPa", "2 h" or "1.5 um/min" is converted to those units.
"""
from __future__ import annotations

import re
from collections.abc import Mapping

LENGTH = {"nm": 1e-3, "um": 1.0, "µm": 1.0, "mm": 1e3, "cm": 1e4, "m": 1e6}
STRESS = {"Pa": 1e-6, "kPa": 1e-3, "MPa": 1.0, "GPa": 1e3, "bar": 0.1}
TIME = {"s": 1.0 / 60.0, "min": 1.0, "h": 60.0, "d": 1440.0}
KINDS = {"length": LENGTH, "stress": STRESS, "time": TIME}
BASE = {"length": "um", "stress": "MPa", "time": "min", "speed": "um/min"}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)\s*$")


class UnitError(ValueError):
    """A quantity string could not be understood."""


class Units(Mapping):
    """The units of a scenario and of everything a run of it gives: the unit system's name
    (``str(units)``: "um-MPa-min" or "nondimensional") and the unit of each kind
    (``units["time"]``: "min"; "1" in a nondimensional scenario). ``Scenario.units`` and
    ``Result.units`` are both one; it equals its system's name and a mapping of the same units."""

    __slots__ = ("system", "_table")

    def __init__(self, system: str = "um-MPa-min"):
        self.system = str(system)
        physical = self.system != "nondimensional"
        self._table = {k: (u if physical else "1") for k, u in BASE.items()}

    @classmethod
    def of(cls, table: Mapping) -> "Units":
        """The Units whose table is ``table`` (summary.json's ``units``)."""
        return cls("nondimensional" if dict(table).get("length", "um") == "1" else "um-MPa-min")

    def __getitem__(self, kind: str) -> str:
        return self._table[kind]

    def __iter__(self):
        return iter(self._table)

    def __len__(self) -> int:
        return len(self._table)

    def __eq__(self, other) -> bool:
        if isinstance(other, str):
            return self.system == other
        if isinstance(other, Mapping):
            return dict(self._table) == dict(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self.system)

    def __str__(self) -> str:
        return self.system

    def __format__(self, spec: str) -> str:
        return format(self.system, spec)

    def __repr__(self) -> str:
        return f"Units({self.system!r}: " + ", ".join(f"{k} {u}" for k, u in self._table.items()) + ")"

    def __reduce__(self):
        return (Units, (self.system,))


# Units made of the base kinds, for messages: a rate of change, a curvature, an extensibility.
DERIVED = {"rate": "1/{time}", "curvature": "1/{length}", "extensibility": "1/({stress} {time})",
           "length^3": "{length}^3"}


def unit_of(kind: str, units: Mapping) -> str:
    """The unit of ``kind`` (a base kind, "speed", or one of ``DERIVED``) in ``units`` (a
    ``Units`` or summary.json's table): "um/min", "1/min", "1/(MPa min)"; "1" in a
    nondimensional scenario."""
    if dict(units).get("length", "1") == "1":
        return "1"
    if kind in units:
        return units[kind]
    return DERIVED[kind].format(**dict(units))


def with_unit(value: float, kind: str, units: Mapping | None, spec: str = "g") -> str:
    """A number for a message with its unit beside it ("7.2 um/min", "0.3 MPa").

    Parameters
    ----------
    value : float
        The number, in the scenario's units.
    kind : str
        What it measures: a base kind ("length", "stress", "time"), "speed", or one of
        ``DERIVED`` ("rate", "curvature", "extensibility", "length^3").
    units : Mapping or None
        The scenario's units (``Scenario.units``); None or a nondimensional scenario's give the
        number alone: say so once in the message (``nondimensional_note``).
    spec : str
        The format specification of the number (``format(value, spec)``).

    Returns
    -------
    str
        The number and, where it has one, its unit.
    """
    text = format(value, spec)
    unit = "1" if units is None else unit_of(kind, units)
    return text if unit == "1" else f"{text} {unit}"


def nondimensional_note(units: Mapping | None) -> str:
    """" (nondimensional)" for a message whose numbers are in a nondimensional scenario's own
    scales, "" otherwise (their units are beside them)."""
    return " (nondimensional)" if units is not None and dict(units).get("length") == "1" else ""


def convert(text: str, kind: str) -> float:
    """Value of ``text`` ("<number> <unit>") in the base unit of ``kind``."""
    m = _QUANTITY.match(text)
    if not m:
        raise UnitError(f"cannot read {text!r} as a number with a unit (e.g. '10 um')")
    value, unit = float(m.group(1)), m.group(2).replace(" ", "")
    if kind == "speed":
        if "/" not in unit:
            raise UnitError(f"{text!r} needs a speed unit such as um/min")
        num, den = unit.split("/", 1)
        if num not in LENGTH or den not in TIME:
            raise UnitError(f"unknown speed unit '{unit}' (use a length unit / a time unit, e.g. um/h)")
        return value * LENGTH[num] / TIME[den]
    table = KINDS[kind]
    if unit not in table:
        raise UnitError(f"unknown {kind} unit '{unit}' (known: {', '.join(table)})")
    return value * table[unit]
