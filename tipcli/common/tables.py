"""Reading CSV tables that scenarios point to (outlines, property profiles).

A scenario can name any file, so no error quotes what the file holds: messages name the file,
the columns expected, row numbers and counts, never the file's text.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


class TableError(ValueError):
    """A table file is missing or malformed."""


def split_header(cell: str) -> tuple[str, str | None]:
    """A CSV header cell as (name, unit): ``"t [min]"`` -> ("t", "min"); a cell without a unit in
    square brackets -> (name, None). The convention of every CSV tipcli writes (docs/outputs.md)."""
    text = cell.strip()
    if text.endswith("]") and " [" in text:
        name, _, unit = text[:-1].rpartition(" [")
        return name.strip(), unit.strip()
    return text, None


def column_name(cell: str) -> str:
    """The column name of a CSV header cell, its unit left off (``"t [min]"`` -> ``"t"``)."""
    return split_header(cell)[0]


def file_problem(path) -> str | None:
    """Why ``path`` cannot be read as an input file, in a few words (None when it is a regular
    file): missing, a directory, a device or pipe, a name too long for the file system, or not
    accessible. Never raises, never reads the file."""
    import errno
    import os
    import stat

    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "not found"
    except NotADirectoryError:
        return "not found (a folder on its path is a file)"
    except PermissionError:
        return "not accessible (permission denied)"
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            return "has a name too long for the file system"
        if exc.errno == errno.ELOOP:
            return "is a loop of symbolic links"
        return f"cannot be opened ({exc.strerror or type(exc).__name__})"
    except ValueError:  # a NUL character in the name
        return "has a name the file system cannot hold (it contains a NUL character)"
    if stat.S_ISDIR(mode):
        return "is a folder, not a file"
    if not stat.S_ISREG(mode):
        return "is not a regular file (a device, pipe or socket)"
    return None


def _fast_columns(lines: list, idx: list, width: int):
    """The columns ``idx`` of plain numeric CSV lines (NumPy's parser: 400,000 rows in well under
    a second), or None when any line is not plain numbers (quoted, short, text)."""
    if not lines:
        return np.empty((0, len(idx)))
    try:
        arr = np.loadtxt(lines, delimiter=",", usecols=idx, ndmin=2, dtype=float, comments=None)
    except (ValueError, IndexError):
        return None
    return arr if arr.shape == (len(lines), len(idx)) else None


def _slow_columns(lines: list, name: str, columns, idx) -> list:
    """Row by row, for the message of the first row that is not numbers."""
    try:
        rows = list(csv.reader(lines))
    except csv.Error:
        raise TableError(f"table file '{name}' cannot be read as CSV (columns {', '.join(columns)} "
                         "are expected)") from None
    data = []
    for lineno, row in enumerate(rows, start=2):
        for c, i in zip(columns, idx):
            try:
                float(row[i])
            except IndexError:
                raise TableError(f"table file '{name}' row {lineno} has no value in column '{c}'") from None
            except ValueError:
                raise TableError(f"table file '{name}' row {lineno} is not numeric (column '{c}')") from None
        data.append([float(row[i]) for i in idx])
    return data


_CACHE: dict = {}  # (path, columns, sorted_by, mtime, size) -> columns: a build reads one file several times
_CACHE_SIZE = 4


def read_table(base_dir, name: str, columns: tuple[str, ...], sorted_by: str | None = None):
    """Read the named numeric columns of a CSV file relative to ``base_dir``.

    ``sorted_by`` (default: the first column, for two-column tables of s,value) must be
    strictly increasing. A file read before and unchanged since (same size and modification
    time) is not parsed again.
    """
    import os

    path = Path(base_dir) / name
    problem = file_problem(path)
    if problem is not None:
        shown = name if len(str(name)) <= 80 else str(name)[:60] + "..."
        raise TableError(f"table file '{shown}' {problem}" + (f" (looked in {path.parent})"
                                                              if problem.startswith("not found") else ""))
    st = os.stat(path)
    key = (str(path.resolve()), tuple(columns), sorted_by, st.st_mtime_ns, st.st_size)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = _read_table(path, name, columns, sorted_by)
    return tuple(c.copy() for c in _CACHE[key])


def _read_table(path: Path, name: str, columns: tuple[str, ...], sorted_by):
    lines, header_row = _table_lines(path, name, columns)
    if header_row is None:
        raise TableError(f"table file '{name}' is empty")
    header = [column_name(h) for h in header_row]
    missing = [c for c in columns if c not in header]
    if missing:
        raise TableError(f"table file '{name}' needs columns {', '.join(columns)}, named in its first line "
                         f"(comma-separated); no column there is named {', '.join(missing)}")
    idx = [header.index(c) for c in columns]
    arr = _fast_columns(lines[1:], idx, len(header))
    if arr is None:  # something to report: the row-by-row reading says which row and column
        data = _slow_columns(lines[1:], name, columns, idx)
        arr = np.array(data, dtype=float)
    return _checked_rows(arr.reshape(-1, len(columns)), name, columns, sorted_by)


def _table_lines(path: Path, name: str, columns: tuple[str, ...]):
    """The file's lines that hold data or the header (no blank or # comment line), and its header row."""
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of the header
            lines = [row for row in fh if row.strip() and not row.lstrip().startswith("#")]
        header_row = next(csv.reader(lines[:1]), None)
    except OSError as exc:
        raise TableError(f"cannot read table file '{name}': {exc.strerror or type(exc).__name__}") from None
    except UnicodeDecodeError:
        raise TableError(f"table file '{name}' is not UTF-8 text (a CSV file with columns "
                         f"{', '.join(columns)} is expected)") from None
    except csv.Error:
        raise TableError(f"table file '{name}' cannot be read as CSV (columns {', '.join(columns)} "
                         "are expected)") from None
    return lines, header_row


def _checked_rows(arr: np.ndarray, name: str, columns: tuple[str, ...], sorted_by):
    """The table's columns, once it has two rows or more, all finite, and its sort column increases."""
    if len(arr) < 2:
        raise TableError(f"table file '{name}' needs at least two rows")
    if not np.all(np.isfinite(arr)):
        raise TableError(f"table file '{name}' contains non-finite values")
    key = columns.index(sorted_by) if sorted_by else 0
    if sorted_by is not False and len(columns) == 2 and np.any(np.diff(arr[:, key]) <= 0):
        raise TableError(f"table file '{name}': column '{columns[key]}' must be strictly increasing")
    return tuple(arr[:, i] for i in range(len(columns)))
