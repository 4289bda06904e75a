"""The one convention for the header of every CSV file tipcli writes: ``name [unit]``.

A numeric column's header is its name, a space and its unit in square brackets: ``t [min]``,
``tip_speed [um/min]``, ``kappa_s [1/um]``; a pure number (a count, a ratio, any column of a
nondimensional scenario) has the unit ``[1]``. A text column (``region``, ``status``) has its
name alone. Units are UDUNITS strings, as summary.json's ``columns`` and fields.nc have them.
Readers take the name before the bracket (``tipcli.common.tables.column_name``), so a file with plain
headers reads the same.
"""
from __future__ import annotations

from typing import Iterable, Mapping, Optional

from ..common.tables import column_name, split_header  # noqa: F401 - the reading side, for the writers' callers


def header(name: str, unit: Optional[str]) -> str:
    """The header of one column: ``name [unit]``, or ``name`` for a text column (unit None)."""
    return name if unit is None else f"{name} [{unit}]"


def headers(columns: Iterable[str], units: Mapping[str, Optional[str]]) -> list[str]:
    """The header row of ``columns``, each with its unit from ``units`` (a column not there is
    text: its name alone)."""
    return [header(c, units.get(c)) for c in columns]


def read_rows(path) -> tuple[list[dict], dict]:
    """A CSV file tipcli wrote, through this convention: its rows as dicts keyed by column name
    (text, as ``csv.DictReader`` gives them) and each column's unit (None for a text column)."""
    import csv
    from pathlib import Path

    with Path(path).open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        cells = next(reader, [])
        parts = [split_header(c) for c in cells]
        names = [name for name, _ in parts]
        rows = [dict(zip(names, row)) for row in reader]
    return rows, {name: unit for name, unit in parts}


def read_columns(path) -> dict:
    """The columns of a CSV file tipcli wrote, by name (units left off): numbers as float arrays
    (an empty cell is NaN), a text column as a list of strings."""
    import numpy as np

    rows, units = read_rows(path)
    out = {}
    for name, unit in units.items():
        cells = [row.get(name, "") for row in rows]
        if unit is None and any(c and not _is_number(c) for c in cells):
            out[name] = cells
        else:
            out[name] = np.array([float(c) if c != "" else np.nan for c in cells], dtype=float)
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def sweep_units(scenario) -> dict:
    """The units of a sweep's summary.csv metrics (tipcli.sweep.worker.METRICS), in the
    scenario's units; the member and axis columns are text (an axis value as it was given)."""
    L, T, V = (scenario.unit(k) for k in ("length", "time", "speed"))
    return {"steps": "1", "wall_seconds": "s", "tip_speed": V, "pole_curvature": "1" if L == "1" else f"1/{L}",
            "dome_length": L, "dome_width": L, "error_vs_analytic": "1", "error_estimate": "1"}


def fit_units(scenario) -> dict:
    """The units of the columns of a fit's residuals.csv and fit.csv, in the scenario's units."""
    L, T, V = (scenario.unit(k) for k in ("length", "time", "speed"))
    return {"t": T, "r": L, "z": L, "z_aligned": L, "distance": L, "points": "1", "rms_distance": L,
            "max_distance": L, "shift": L, "observed_speed": V, "simulated_speed": V, "speed_residual": V}


def accuracy_units(units: Mapping[str, str]) -> dict:
    """The units of the numeric columns of accuracy.csv (tipcli.accuracy.ladder.COLUMNS) from a scenario's
    ``units`` (a ``tipcli.common.units.Units``): the error and the solver's tolerance are relative, the
    wall and CPU times are seconds of computer time, t_end and tip_speed are the scenario's."""
    return {"points": "1", "tolerance": "1", "error": "1", "wall_seconds": "s", "cpu_seconds": "s", "steps": "1",
            "rhs_evaluations": "1", "t_end": units["time"], "tip_speed": units["speed"]}


def quantity_units(units: Mapping[str, str]) -> dict:
    """The unit of each quantity of a meridian's columns (s, r, z, phi, the curvatures, stresses,
    strain rates, velocities and wall properties) from a scenario's ``units`` (length, stress,
    time, speed: a ``tipcli.common.units.Units``); "1" for a pure number."""
    L, S, T, V = (units[k] for k in ("length", "stress", "time", "speed"))

    def per(u: str) -> str:
        return "1" if u == "1" else f"1/{u}"

    return {"s": L, "r": L, "z": L, "phi": "rad", "kappa_s": per(L), "kappa_theta": per(L), "sigma_s": S,
            "sigma_theta": S, "sigma_e": S, "eps_s": per(T), "eps_theta": per(T), "v_s": V, "v_n": V,
            "extensibility": "1" if S == "1" else f"1/({S} {T})", "flow_coupling": "1", "nu_raw": "1",
            "yield_stress": S}
