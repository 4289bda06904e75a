"""Quantities with units in scenarios, converted once on load.

Physical scenarios use um for length, MPa for stress and minutes for time; a value given as
a string such as "0.3 MPa", "300 kPa", "2 h" or "1.5 um/min" is converted to those units.
"""
from __future__ import annotations

import re

LENGTH = {"nm": 1e-3, "um": 1.0, "µm": 1.0, "mm": 1e3, "cm": 1e4, "m": 1e6}
STRESS = {"Pa": 1e-6, "kPa": 1e-3, "MPa": 1.0, "GPa": 1e3, "bar": 0.1}
TIME = {"s": 1.0 / 60.0, "min": 1.0, "h": 60.0, "d": 1440.0}
KINDS = {"length": LENGTH, "stress": STRESS, "time": TIME}
BASE = {"length": "um", "stress": "MPa", "time": "min", "speed": "um/min"}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)\s*$")


class UnitError(ValueError):
    """A quantity string could not be understood."""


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
