"""A run's result as a notebook shows it: a short repr and an HTML table, its tables as pandas
DataFrames, and a run folder read back (``tipcli.open``); the xarray Dataset and fields.nc are
``tipcli.output.fields``.

pandas is optional (``pip install "tipcli[xarray]"``): it is imported only inside
``to_dataframe``, so ``import tipcli`` and ``tipcli --help`` stay light.
"""
from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Optional

import numpy as np


class ResultsError(ValueError):
    """A folder cannot be read back as a tipcli result; the message names the folder and why."""


def _number(value) -> Optional[str]:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    return f"{v:.4g}" if math.isfinite(v) else str(v)


def _with_unit(value, unit: str) -> str:
    text = _number(value)
    if text is None:
        return "none"
    return text if unit in ("1", "") else f"{text} {unit}"


def key_numbers(result) -> list[tuple[str, str]]:
    """(label, value with its unit) of what a result shows first: the scenario, how it ended, the
    key numbers and where it was written."""
    s = result.summary
    u = result.units
    rows = [("scenario", str(s.get("scenario", {}).get("name") or Path(str(s.get("scenario_file", "?"))).stem)),
            ("status", f"{result.status}: {result.stop_reason}" if result.stop_reason else result.status),
            ("scheme", f"{result.scheme}, {s.get('points')} points"),
            ("t_end", f"{_with_unit(s.get('t_end'), u.get('time', '1'))} "
                      f"(asked {_with_unit(s.get('t_end_requested'), u.get('time', '1'))})"),
            ("steps", str(s.get("steps"))),
            ("tip speed", _with_unit(s.get("tip_speed"), u.get("speed", "1"))),
            ("tip advance", _with_unit(s.get("tip_advance"), u.get("length", "1")))]
    est = s.get("error_estimate")
    if isinstance(est, dict) and est.get("value") is not None:
        rows.append(("error estimate", _number(est["value"]) + (" (met)" if est.get("met") else
                                                                 " (missed)" if est.get("met") is False else "")))
    c = s.get("compression")
    if isinstance(c, dict):  # outside the membrane model (docs/model.md, "A wall in compression")
        rows.append(("wall in compression", f"from t = {_with_unit(c.get('first_time'), u.get('time', '1'))} at s = "
                                            f"{_with_unit(c.get('first_s'), u.get('length', '1'))} (outside the "
                                            "membrane model)"))
    if s.get("wall_seconds") is not None:
        rows.append(("wall time", f"{_number(s['wall_seconds'])} s"))
    rows.append(("written", str(result.written) if result.written is not None else "not written"))
    return rows


def result_repr(result) -> str:
    """A few lines: what ran, how it ended, the key numbers with units, where it was written."""
    rows = key_numbers(result)
    head = f"<tipcli.Result {rows[0][1]}: {rows[1][1]}>"
    body = "\n".join(f"  {label}: {value}" for label, value in rows[2:])
    text = head + "\n" + body
    return text if len(text) < 990 else text[:985] + " ...>"


def result_html(result) -> str:
    """The key numbers as a small HTML table (a notebook's rich display)."""
    rows = "".join(f"<tr><th style='text-align:left'>{html.escape(label)}</th>"
                   f"<td style='text-align:left'>{html.escape(value)}</td></tr>"
                   for label, value in key_numbers(result))
    return f"<table><caption>tipcli.Result</caption>{rows}</table>"


# ----------------------------------------------------------------------------- tables


def _columns(result, table: str) -> dict:
    return (result.summary.get("columns") or {}).get(f"{table}.csv") or {}


def _outline_table(outlines) -> dict:
    """The recorded outlines as the columns of outline.csv (an outline recorded twice at one time
    once, as outline.csv has it)."""
    kept, last = [], None
    for t, r, z in outlines:
        if last is None or t > last:
            kept.append((t, r, z))
            last = t
    if not kept:
        return {"t": np.zeros(0), "index": np.zeros(0, dtype=int), "r": np.zeros(0), "z": np.zeros(0)}
    return {"t": np.concatenate([np.full(len(r), t, dtype=float) for t, r, _ in kept]),
            "index": np.concatenate([np.arange(len(r)) for _, r, _ in kept]),
            "r": np.concatenate([np.asarray(r, dtype=float) for _, r, _ in kept]),
            "z": np.concatenate([np.asarray(z, dtype=float) for _, _, z in kept])}


def _fields_long(fields: dict) -> dict:
    """The fields over time as the columns of fields.csv (t, index, s, each field)."""
    if not fields:
        return {"t": np.zeros(0), "index": np.zeros(0, dtype=int), "s": np.zeros(0)}
    ok = np.isfinite(fields["arc_length"])
    n = fields["arc_length"].shape[1]
    out = {"t": np.repeat(fields["t"], n)[ok.ravel()], "index": np.tile(np.arange(n), len(fields["t"]))[ok.ravel()],
           "s": fields["arc_length"][ok]}
    out.update((k, v[ok]) for k, v in fields.items() if k not in ("t", "arc_length"))
    return out


def to_dataframe(result, table: str = "history"):
    """``table`` ("history", "profile", "outline": t, index, r, z of every recorded outline, as
    outline.csv, or "fields": t, index, s and the fields over time, as fields.csv) as a pandas
    DataFrame, one column per CSV column; the units are in ``df.attrs["units"]``."""
    from .fields import require

    pd = require("pandas")
    data = {"history": result.history, "profile": result.profile}
    if table == "outline":
        data["outline"] = _outline_table(result.outlines)
    if table == "fields":
        data["fields"] = _fields_long(result.fields)
    if table not in data:
        raise ValueError(f"unknown table {table!r} (known: history, profile, outline, fields)")
    df = pd.DataFrame({k: np.asarray(v) for k, v in data[table].items()})
    units = _columns(result, table)
    df.attrs["units"] = {k: units.get(k, "") for k in df.columns}
    return df


# ----------------------------------------------------------------------------- reading back


def _csv_rows(path: Path) -> tuple[list, list]:
    """The column names (their units left off: ``t [min]`` -> ``t``, docs/outputs.md) and rows of
    a CSV file tipcli wrote."""
    import csv

    from ..common.tables import column_name

    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        rows = list(reader)
    return ([column_name(h) for h in header] if header is not None else []), rows


def _read_csv_table(path: Path) -> dict:
    header, rows = _csv_rows(path)
    return {name: np.array([float(row[i]) if i < len(row) and row[i] != "" else np.nan for row in rows], dtype=float)
            for i, name in enumerate(header)}


def _read_outlines(path: Path) -> list:
    tables: dict = {}
    header, rows = _csv_rows(path)
    it, ir, iz = (header.index(c) for c in ("t", "r", "z"))
    for row in rows:
        t = float(row[it])
        tables.setdefault(t, ([], []))
        tables[t][0].append(float(row[ir]))
        tables[t][1].append(float(row[iz]))
    return [(t, np.array(r), np.array(z)) for t, (r, z) in tables.items()]


def _read_fields_csv(path: Path) -> dict:
    """fields.csv (one row per time and point) as the fields over time: t (T,), arc_length and
    each field (T, N), a time with fewer points padded with NaN (as the run's own table)."""
    from .recording import stack

    table = _read_csv_table(path)
    names = [k for k in table if k not in ("t", "index", "s")]
    times, grids, values = [], [], {n: [] for n in names}
    t = table.get("t", np.zeros(0))
    for time in dict.fromkeys(t.tolist()):
        keep = t == time
        times.append(time)
        grids.append(table["s"][keep])
        for n in names:
            values[n].append(table[n][keep])
    return stack(times, grids, values)


def _growth_points(path: Path) -> dict:
    """Time -> the number of growth-zone points of each outline of outline.csv."""
    counts: dict = {}
    header, rows = _csv_rows(path)
    it, ig = header.index("t"), header.index("region")
    for row in rows:
        t = float(row[it])
        counts[t] = counts.get(t, 0) + (row[ig] == "growth")
    return counts


def figure_data(result):
    """What the run's figures show (tipcli.output.plots.RunFigures): from the run itself, or for a
    result read back from its folder, from the folder's tables and outlines."""
    from .plots import RunFigures, recorded_curvatures, run_figures

    if result.built is not None and result.run is not None:
        return run_figures(result.built, result.run)
    if not result.outlines or result.written is None or not (Path(result.written) / "outline.csv").is_file():
        raise ResultsError(f"{result.written}: no recorded outline to draw")
    counts = _growth_points(Path(result.written) / "outline.csv")
    snaps = [(float(t), r, z, int(counts.get(t, len(r))) or len(r)) for t, r, z in result.outlines]
    last_t, last_r, _, last_n = snaps[-1]
    # a closed meridian (a whole cell) ends on the axis at its second pole, with no shank
    closed = last_n == len(last_r) and abs(last_r[-1]) <= 1e-9 * max(float(np.max(np.abs(last_r))), 1e-300)
    h = result.history
    history = {k: np.asarray(h[k], dtype=float) for k in ("t", "shape_change", "tip_speed") if k in h}
    if "error_vs_analytic" in h:
        history["error"] = np.asarray(h["error_vs_analytic"], dtype=float)
    u = result.units
    prof = result.profile
    return RunFigures(name=str((result.summary.get("scenario") or {}).get("name", "run")),
                      physical=u.get("length", "1") != "1",
                      units={k: u.get(k, "1") for k in ("length", "time", "speed")}, closed=bool(closed),
                      snapshots=snaps, history=history, final_s=prof.get("s"),
                      final_kappa_theta=prof.get("kappa_theta"), curvatures=recorded_curvatures(result.fields))


def _ordered(values: dict, columns: dict) -> dict:
    """``values`` in the order of the CSV columns (the order a run's Result has)."""
    order = list(columns) + [k for k in values if k not in columns]
    return {k: values[k] for k in order if k in values}


# whole: a validator of a folder, one check per file it may hold, in the order the messages name them
def read_run(path) -> dict:
    """The pieces of a ``tipcli.Result`` read from a run folder tipcli wrote (``tipcli run``,
    ``tipcli.simulate(out=...)``): status, tables, summary, units and outlines. The arrays come
    from ``fields.nc`` where it was written and xarray is installed (the run's own numbers),
    otherwise from the CSV files (10 significant digits). Raises ResultsError for a folder that
    is not a complete run folder of tipcli."""
    from . import fields
    from .folders import MARKER, read_marker
    from ..common.units import Units

    folder = Path(path)
    if not folder.is_dir():
        raise ResultsError(f"{folder}: no such folder (tipcli.open reads a run folder tipcli wrote)")
    mark = read_marker(folder)
    if mark is None:
        raise ResultsError(f"{folder}: not a folder tipcli wrote (it has no {MARKER} mark); "
                           "tipcli.open reads the folders of tipcli run and tipcli.simulate(out=...)")
    if mark.get("kind") != "run":
        raise ResultsError(f"{folder}: a '{mark.get('kind')}' folder; tipcli.open reads run folders "
                           "(tipcli run, tipcli.simulate(out=...)) only")
    if mark.get("status") != "written":
        raise ResultsError(f"{folder}: its results were not completely written (mark: {mark.get('status')})")
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ResultsError(f"{folder}: summary.json cannot be read ({exc})") from None
    if not isinstance(summary, dict):
        raise ResultsError(f"{folder}: summary.json does not hold a table")
    columns = summary.get("columns") or {}
    if (folder / fields.FIELDS_FILE).is_file() and fields.available():
        profile, history, over_time = fields.read_fields(folder / fields.FIELDS_FILE)
    else:
        profile = _read_csv_table(folder / "profile.csv") if (folder / "profile.csv").is_file() else {}
        history = _read_csv_table(folder / "history.csv") if (folder / "history.csv").is_file() else {}
        over_time = _read_fields_csv(folder / "fields.csv") if (folder / "fields.csv").is_file() else {}
    outlines = _read_outlines(folder / "outline.csv") if (folder / "outline.csv").is_file() else []
    return dict(status=summary.get("status", mark.get("result", "")), stop_reason=summary.get("stop_reason", ""),
                scheme=summary.get("scheme", ""), units=Units.of(summary.get("units") or {}),
                profile=_ordered(profile, columns.get("profile.csv") or {}),
                history=_ordered(history, columns.get("history.csv") or {}), outlines=outlines,
                fields=over_time, summary=summary, written=folder)


def make_movie(source, out=None) -> Path:
    """growth.gif of a run (tipcli.output.movie): ``source`` a run folder tipcli wrote (``tipcli
    movie RUN_DIR``) or a Result; written into ``out`` (default: the run's folder). Returns the
    movie's path. Raises ResultsError for a folder that is not a run folder or a run with no
    recorded outline."""
    from types import SimpleNamespace

    from .movie import MOVIE_FILE, movie_data, movie_data_of, write_movie

    if isinstance(source, (str, Path)):
        result = SimpleNamespace(**read_run(source), built=None, run=None)
    else:
        result = source
    if result.built is not None and result.run is not None:
        data = movie_data(result.built, result.run)
    else:
        if not result.outlines or result.written is None:
            raise ResultsError(f"{result.written}: no recorded outline to make a movie of")
        data = movie_data_of(result, _growth_points(Path(result.written) / "outline.csv"))
    if not data.frames:
        raise ResultsError("the run recorded no outline to make a movie of")
    target = Path(out) if out is not None else (Path(result.written) if result.written is not None else None)
    if target is None:
        raise ValueError("this result was not written: give the folder for the movie (out=...)")
    target.mkdir(parents=True, exist_ok=True)
    return write_movie(data, target / MOVIE_FILE)
