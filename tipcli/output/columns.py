"""The one convention for the header of every CSV file tipcli writes: ``name [unit]``.

A numeric column's header is its name, a space and its unit in square brackets: ``t [min]``,
``tip_speed [um/min]``, ``kappa_s [1/um]``; a pure number (a count, a ratio, any column of a
nondimensional scenario) has the unit ``[1]``. A text column (``region``, ``status``) has its
name alone. Units are UDUNITS strings, as summary.json's ``columns`` and fields.nc have them.
Readers take the name before the bracket (``tipcli.tables.column_name``), so a file with plain
headers reads the same.
"""
from __future__ import annotations

from typing import Iterable, Mapping, Optional

from ..tables import column_name, split_header  # noqa: F401 - the reading side, for the writers' callers


def header(name: str, unit: Optional[str]) -> str:
    """The header of one column: ``name [unit]``, or ``name`` for a text column (unit None)."""
    return name if unit is None else f"{name} [{unit}]"


def headers(columns: Iterable[str], units: Mapping[str, Optional[str]]) -> list[str]:
    """The header row of ``columns``, each with its unit from ``units`` (a column not there is
    text: its name alone)."""
    return [header(c, units.get(c)) for c in columns]
