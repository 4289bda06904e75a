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


def read_table(base_dir, name: str, columns: tuple[str, ...], sorted_by: str | None = None):
    """Read the named numeric columns of a CSV file relative to ``base_dir``.

    ``sorted_by`` (default: the first column, for two-column tables of s,value) must be
    strictly increasing.
    """
    path = Path(base_dir) / name
    problem = file_problem(path)
    if problem is not None:
        shown = name if len(str(name)) <= 80 else str(name)[:60] + "..."
        raise TableError(f"table file '{shown}' {problem}" + (f" (looked in {path.parent})"
                                                              if problem.startswith("not found") else ""))
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of the header
            rows = list(csv.reader(row for row in fh if row.strip() and not row.lstrip().startswith("#")))
    except OSError as exc:
        raise TableError(f"cannot read table file '{name}': {exc.strerror or type(exc).__name__}") from None
    except UnicodeDecodeError:
        raise TableError(f"table file '{name}' is not UTF-8 text (a CSV file with columns "
                         f"{', '.join(columns)} is expected)") from None
    except csv.Error:
        raise TableError(f"table file '{name}' cannot be read as CSV (columns {', '.join(columns)} "
                         "are expected)") from None
    if not rows:
        raise TableError(f"table file '{name}' is empty")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise TableError(f"table file '{name}' needs columns {', '.join(columns)}, named in its first line "
                         f"(comma-separated); no column there is named {', '.join(missing)}")
    idx = [header.index(c) for c in columns]
    data = []
    for lineno, row in enumerate(rows[1:], start=2):
        for c, i in zip(columns, idx):
            try:
                float(row[i])
            except IndexError:
                raise TableError(f"table file '{name}' row {lineno} has no value in column '{c}'") from None
            except ValueError:
                raise TableError(f"table file '{name}' row {lineno} is not numeric (column '{c}')") from None
        data.append([float(row[i]) for i in idx])
    arr = np.array(data, dtype=float)
    if len(arr) < 2:
        raise TableError(f"table file '{name}' needs at least two rows")
    if not np.all(np.isfinite(arr)):
        raise TableError(f"table file '{name}' contains non-finite values")
    key = columns.index(sorted_by) if sorted_by else 0
    if sorted_by is not False and len(columns) == 2 and np.any(np.diff(arr[:, key]) <= 0):
        raise TableError(f"table file '{name}': column '{columns[key]}' must be strictly increasing")
    return tuple(arr[:, i] for i in range(len(columns)))
