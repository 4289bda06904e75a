"""The data of a fit: observed outlines at several times and, optionally, a tip-speed series."""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..common.errors import ScenarioError
from ..common.tables import column_name, file_problem

OBSERVED_ARRAYS = ("t", "r", "z", "sigma", "speed_t", "speed", "speed_sigma")


@dataclass
class Observations:
    """Observed outlines (points at several times) and, optionally, tip speeds.

    ``t, r, z, sigma``: one entry per outline point (length units; sigma None: not given);
    ``speed_t, speed, speed_sigma``: the tip-speed series (speed units), possibly empty.
    """

    t: np.ndarray
    r: np.ndarray
    z: np.ndarray
    sigma: Optional[np.ndarray]
    speed_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    speed_sigma: Optional[np.ndarray] = None
    file: str = ""
    speed_file: str = ""

    @property
    def times(self) -> np.ndarray:
        return np.unique(self.t)

    @property
    def all_times(self) -> np.ndarray:
        return np.unique(np.concatenate((self.t, self.speed_t)))

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in OBSERVED_ARRAYS}
        out = {k: (None if v is None else np.asarray(v).tolist()) for k, v in out.items()}
        out.update(file=self.file, speed_file=self.speed_file)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Observations":
        arr = {k: (None if d[k] is None else np.asarray(d[k], dtype=float)) for k in OBSERVED_ARRAYS}
        return cls(**arr, file=d.get("file", ""), speed_file=d.get("speed_file", ""))


# A header cell shown back in an error: a plain column name (anything else may be a file's contents).
_HEADER_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_ .()-]{0,31}$")


def _data_lines(path: Path, required: Sequence[str]) -> list:
    """(line number, text) of the lines of a CSV file that are neither blank nor ``#`` comments."""
    problem = file_problem(path)
    if problem is not None:
        raise ScenarioError(path, "", f"data file {problem}")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            lines = [(i + 1, line) for i, line in enumerate(fh) if line.strip() and not line.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(path, "", f"cannot be read as UTF-8 text: {exc}") from None
    if not lines:
        raise ScenarioError(path, "", "the file is empty: it needs a header line with columns "
                                      f"{', '.join(required)}")
    return lines


def _header(path: Path, text: str, required: Sequence[str], optional: Sequence[str]) -> list:
    """The column names of the header line; ScenarioError when a required one is missing."""
    header = [column_name(h) for h in next(csv.reader([text]))]  # "t [min]" -> "t"
    missing = [c for c in required if c not in header]
    if missing:
        named = all(_HEADER_NAME.match(h) for h in header) and len(header) <= 20
        has = f"the header has {', '.join(header)}" if named and header else \
            "its first line is not a header of column names"
        raise ScenarioError(path, "", f"needs the columns {', '.join(required)} (optional: {', '.join(optional)}) "
                                      f"named in its first line; {has}")
    return header


def _number(path: Path, lineno: int, column: str, text: str) -> float:
    """One cell of a data row as a finite number; ScenarioError naming the line and column."""
    text = text.strip()
    try:
        value = float(text)
    except ValueError:
        shown = f"{text!r} " if len(text) <= 24 and text.isprintable() else ""
        raise ScenarioError(path, "", f"line {lineno}: column {column}: {shown}is not a number") from None
    if not math.isfinite(value):
        raise ScenarioError(path, "", f"line {lineno}: column {column}: {text!r} is not a finite number")
    return value


def _read_columns(path: Path, required: Sequence[str], optional: Sequence[str]) -> dict:
    """The numeric columns of a CSV file (``#`` comment lines allowed); ScenarioError otherwise."""
    lines = _data_lines(path, required)
    header = _header(path, lines[0][1], required, optional)
    wanted = [c for c in list(required) + list(optional) if c in header]
    index = {c: header.index(c) for c in wanted}
    out: dict = {c: [] for c in wanted}
    for lineno, line in lines[1:]:
        row = next(csv.reader([line]))
        if len(row) < len(header):
            raise ScenarioError(path, "", f"line {lineno}: {len(row)} values for {len(header)} columns")
        for c in wanted:
            out[c].append(_number(path, lineno, c, row[index[c]]))
    if not out[required[0]]:
        raise ScenarioError(path, "", "the file has a header but no data rows")
    arrays = {c: np.asarray(v, dtype=float) for c, v in out.items()}
    if "sigma" in arrays and np.any(arrays["sigma"] <= 0):
        raise ScenarioError(path, "", "column sigma: every sigma must be positive")
    return arrays


def _check_outlines(path: Path, t: np.ndarray, r: np.ndarray, z: np.ndarray) -> None:
    """Each time's outline: at least three points, from the pole (r = 0) down one flank (r >= 0)."""
    if np.any(t < 0):
        raise ScenarioError(path, "", f"column t: times must not be negative, got {t.min():g}")
    for tk in np.unique(t):
        sel = t == tk
        rk, zk = r[sel], z[sel]
        if len(rk) < 3:
            raise ScenarioError(path, "", f"the outline at t = {tk:g} has {len(rk)} point(s); each time needs "
                                          "at least 3")
        scale = max(float(np.max(np.abs(rk))), float(np.ptp(zk)), 1e-300)
        if abs(rk[0]) > 1e-6 * scale:
            raise ScenarioError(path, "", f"the outline at t = {tk:g} must start at the axis (r = 0, the pole), "
                                          f"got r = {rk[0]:g}")
        if np.any(rk < 0):
            raise ScenarioError(path, "", f"the outline at t = {tk:g} has negative r: give one flank, r >= 0")


def _read_speeds(spath: Path) -> dict:
    """The tip-speed series (CSV t,speed[,sigma]): one speed per time, none negative."""
    sc = _read_columns(spath, ("t", "speed"), ("sigma",))
    if np.any(sc["t"] < 0):
        raise ScenarioError(spath, "", "column t: times must not be negative")
    if len(np.unique(sc["t"])) != len(sc["t"]):
        raise ScenarioError(spath, "", "column t: each time may have one tip speed only")
    if np.any(sc["speed"] < 0):
        i = int(np.argmin(sc["speed"]))
        raise ScenarioError(spath, "", f"column speed: tip speeds must not be negative (the tip advances "
                                       f"along +z in every run), got {sc['speed'][i]:g} at t = {sc['t'][i]:g}")
    return sc


def read_observations(path, speeds=None) -> Observations:
    """Observed outlines (CSV t,r,z[,sigma]: per time, pole first, one flank) and an optional
    tip-speed series (CSV t,speed[,sigma]); raises ScenarioError naming the file and the problem."""
    path = Path(path)
    cols = _read_columns(path, ("t", "r", "z"), ("sigma",))
    _check_outlines(path, cols["t"], cols["r"], cols["z"])
    obs = Observations(t=cols["t"], r=cols["r"], z=cols["z"], sigma=cols.get("sigma"), file=str(path))
    if speeds is not None:
        spath = Path(speeds)
        sc = _read_speeds(spath)
        obs.speed_t, obs.speed, obs.speed_sigma, obs.speed_file = sc["t"], sc["speed"], sc.get("sigma"), str(spath)
    return obs
