"""Write a run's results into a folder, atomically and under the output policy of
``tipcli.output.folders`` (nothing tipcli did not write is ever replaced).

Tables and summary.json are written first, the figures last: a figure that fails is named
in summary.json (``output_problems``) and loses nothing else.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from .._version import __version__
from .columns import headers, quantity_units
from .fields import clean as _clean
from .folders import OutputFolder, as_folder

PROFILE_COLUMNS = ("s", "r", "z", "phi", "kappa_s", "kappa_theta", "sigma_s", "sigma_theta", "sigma_e",
                   "eps_s", "eps_theta", "v_s", "v_n", "extensibility", "flow_coupling", "yield_stress")


def write_folder(out, kind: str, fill: Callable[[Path], Optional[list]], status: str = "completed") -> OutputFolder:
    """Write a result folder under the output policy of ``tipcli.output.folders``.

    ``out``: a claimed OutputFolder, or a path (claimed here, replacing only an earlier tipcli
    result of the same kind). ``fill(stage)`` writes the files and returns the figures that
    failed, if any (recorded in ``folder.problems``). Returns the folder, whose ``path`` says
    where the results went.
    """
    claimed_here = not isinstance(out, OutputFolder)
    folder = as_folder(out, kind)
    try:
        folder.write(lambda stage: folder.problems.extend(fill(stage) or []), status)
    finally:
        if claimed_here:  # a caller's claim is the caller's to undo (OutputFolder.abandon)
            folder.abandon()
    return folder


OUTLINE_COLUMNS = ("t", "index", "r", "z", "region")
HISTORY_COLUMNS = ("step", "t", "dt", "tip_z", "tip_speed", "shape_change", "growth_length", "error_vs_analytic")


def history_columns(built) -> list:
    """The columns of a run's history.csv: error_vs_analytic only where the run has an analytic reference."""
    return [c for c in HISTORY_COLUMNS if c != "error_vs_analytic" or built.reference is not None]


def column_units(sc, history_cols: Optional[Sequence[str]] = None, fields: Sequence[str] = ()) -> dict:
    """The unit of every column of profile.csv, history.csv, outline.csv and fields.csv, in the
    scenario's units ("1": a pure number), as summary.json's ``columns`` and the CSV headers
    (``name [unit]``, tipcli.output.columns) give them. ``history_cols``: the columns history.csv
    has (default: all that it can have); ``fields``: the fields fields.csv has."""
    L, T, V = (sc.unit(k) for k in ("length", "time", "speed"))
    one = "1"
    quantities = quantity_units({k: sc.unit(k) for k in ("length", "stress", "time", "speed")})
    profile = {k: quantities[k] for k in PROFILE_COLUMNS}
    history = {"step": one, "t": T, "dt": T, "tip_z": L, "tip_speed": V, "shape_change": quantities["eps_s"],
               "growth_length": L, "error_vs_analytic": one}
    if history_cols is not None:
        history = {k: u for k, u in history.items() if k in history_cols}
    outline = {"t": T, "index": one, "r": L, "z": L, "region": "growth|shank"}
    units = {"profile.csv": profile, "history.csv": history, "outline.csv": outline}
    if fields:
        units["fields.csv"] = {"t": T, "index": one, "s": L, **{name: profile[name] for name in fields}}
    return units


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(_clean(data), indent=2) + "\n", encoding="utf-8")


def _fmt(v) -> str:
    """A table cell: integers as they are, other numbers to 10 significant digits, text as it is."""
    if type(v) is float or type(v) is np.float64:  # most cells (a float64 formats as a float)
        return f"{v:.10g}" if math.isfinite(v) else _not_finite(v)
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if not math.isfinite(v):
        return _not_finite(v)
    return f"{v:.10g}"


def _not_finite(v: float) -> str:
    """The cell of a non-finite number: "inf" for +inf (a bound that is open), empty otherwise."""
    return "inf" if v == math.inf else ""


def _floats(values) -> list[str]:
    """The cells of a column of numbers (as ``_fmt``, for a whole array at once)."""
    return [_fmt(v) for v in np.asarray(values, dtype=float).tolist()]  # Python floats: the fast path


def write_csv(path: Path, columns, rows, units: Optional[dict] = None) -> None:
    """A CSV table: ``columns`` as its header, each ``name [unit]`` with its unit from ``units``
    (tipcli.output.columns; a column without one is text and keeps its plain name)."""
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(headers(columns, units) if units is not None else columns)
        w.writerows([_fmt(x) for x in row] for row in rows)


def profile_rows(built, ev, s=None):
    """Rows of profile.csv for an evaluation; ``s`` is its nominal grid (default: the current one)."""
    g = ev.geom
    s = built.stepper.state.s if s is None else s
    nu = getattr(ev.wall, "flow_coupling", None)
    nu = np.broadcast_to(np.asarray(nu, dtype=float), s.shape) if nu is not None else [None] * len(s)
    cols = (s, g.r, g.z, g.phi, g.kappa_s, g.kappa_theta, ev.sigma_s, ev.sigma_theta, ev.rates.effective_stress,
            ev.rates.s, ev.rates.theta, ev.velocity.tangential, ev.velocity.normal, ev.extensibility, nu,
            ev.yield_stress)
    return list(zip(*cols))


def run_tables(built, result) -> tuple[dict, dict]:
    """The run's profile (name -> array along the final meridian, the columns of profile.csv) and
    history (name -> array over the recorded rows, the columns of history.csv), as floats."""
    profile = {}
    if result.final is not None:
        rows = profile_rows(built, result.final, result.final_s)
        for i, name in enumerate(PROFILE_COLUMNS):
            profile[name] = np.array([np.nan if row[i] is None else row[i] for row in rows], dtype=float)
    keys = list(result.history[0]) if result.history else []
    history = {k: np.array([row.get(k, np.nan) for row in result.history], dtype=float) for k in keys}
    return profile, history


def summary_dict(built, result, provenance: Optional[dict] = None) -> dict:
    """summary.json of a run; ``provenance`` defaults to this process's (tipcli.extensions.provenance)."""
    if provenance is None:
        from ..extensions.provenance import provenance as current

        provenance = current()
    sc = built.scenario
    summary = {
        "status": result.status,
        "stop_reason": result.stop_reason,
        "steps": result.state.steps,
        "t_end": result.state.time,
        "t_end_requested": sc.stop.t_end,
        "wall_seconds": result.wall_seconds,
        "tip_speed": result.tip_speed,
        "tip_advance": (result.state.tip_position - result.snapshots[0].z[0]) if result.snapshots else None,
        "scheme": sc.numerics.scheme,
        "scheme_reason": sc.numerics.scheme_reason,
        "points": sc.numerics.points,
        "effects": built.effects,
        "notes": built.notes,
        "units": {k: sc.unit(k) for k in ("length", "stress", "time", "speed")},
        "columns": column_units(sc, history_columns(built), [k for k in result.fields if k not in ("t", "arc_length")]),
        "error_vs_analytic": result.error_vs_analytic,
        "diagnosis": result.diagnosis,
        "field_evaluations": result.field_evaluations,
        "tipcli_version": __version__,
        "scenario_file": str(sc.file),
        "scenario": sc.resolved,
        "provenance": provenance,
    }
    if getattr(sc.output, "reference_outline", None):
        from ..common.outlines import run_reference_summary

        ref = run_reference_summary(built, result)
        summary["shape_distance"] = ref["distance"] if ref else None
        summary["reference_outline"] = ref
    if built.stepper.error_controlled:  # an error-controlled scheme reports its solver's work
        summary["solver"] = built.stepper.counters()
    if getattr(result, "error_estimate", None) is not None:  # the run's own error (accuracy.run_error_estimate)
        summary["error_estimate"] = result.error_estimate
    if getattr(result, "refined_from", None) is not None:  # the default's run before it was made again
        summary["refined_from"] = result.refined_from
    if getattr(result, "compression", None) is not None:  # the wall in compression: outside the membrane model
        summary["compression"] = result.compression
    if getattr(result, "accuracy", None) is not None:  # a run asked for an accuracy
        summary["accuracy"] = result.accuracy
    return summary


def write_run(built, result, out, plots: bool = True, provenance: Optional[dict] = None) -> Path:
    """Write summary.json, scenario.json, profile.csv, history.csv, outline.csv, fields.csv and
    the PNGs (the files of ``RUN_WRITERS``).

    ``out``: a claimed OutputFolder or a path. Returns the folder the results went to (an
    interrupted or failed run never replaces a complete earlier result: see folders.py).
    """
    return write_run_folder(built, result, out, plots, provenance).path


@dataclass
class RunOutput:
    """What a run's writers write from: the built scenario, the run, its summary (summary.json)
    and what was asked (figures, fields.nc, the movie)."""

    built: object
    result: object
    summary: dict
    plots: bool = True
    fields_nc: bool = False
    movie: bool = False
    figures: object = None  # a figure_process.FigureProcess drawing the PNGs, or None (drawn here)

    @property
    def units(self) -> dict:
        return self.summary["columns"]


@dataclass(frozen=True)
class Writer:
    """One output of a run: the file(s) it writes, ``write(run, stage)`` (returns the problems of
    a figure that failed, or None), and ``wanted(run)``: whether this run writes it."""

    name: str
    write: Callable[[RunOutput, Path], Optional[list]]
    wanted: Callable[[RunOutput], bool] = lambda run: True


def _scenario_json(run: RunOutput, stage: Path) -> None:
    write_json(stage / "scenario.json", run.built.scenario.resolved)


def _profile_csv(run: RunOutput, stage: Path) -> None:
    res = run.result
    write_csv(stage / "profile.csv", PROFILE_COLUMNS, profile_rows(run.built, res.final, res.final_s),
              run.units["profile.csv"])


def _history_csv(run: RunOutput, stage: Path) -> None:
    cols = list(run.units["history.csv"])
    write_csv(stage / "history.csv", cols, ([row.get(c) for c in cols] for row in run.result.history),
              run.units["history.csv"])


def _outline_csv(run: RunOutput, stage: Path) -> None:
    units = {k: u for k, u in run.units["outline.csv"].items() if k != "region"}  # region: text
    with (stage / "outline.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(headers(OUTLINE_COLUMNS, units))
        last = None
        for snap in run.result.snapshots:
            if last is not None and snap.time <= last:  # a record is written once
                continue
            last = snap.time
            n = len(snap.r)
            regions = ["growth" if i < snap.growth_points else "shank" for i in range(n)]
            w.writerows(zip([_fmt(snap.time)] * n, range(n), _floats(snap.r), _floats(snap.z), regions))


def _fields_csv(run: RunOutput, stage: Path) -> None:
    """fields.csv: the fields of ``[output] fields`` at every output time, one row per point."""
    table = run.result.fields
    names = [k for k in table if k not in ("t", "arc_length")]
    units = run.units["fields.csv"]
    with (stage / "fields.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(headers(["t", "index", "s", *names], units))
        for i, t in enumerate(table["t"].tolist()):
            s = table["arc_length"][i]
            n = int(np.count_nonzero(np.isfinite(s)))  # a record with fewer points is padded
            cols = [_floats(table[name][i, :n]) for name in names]
            w.writerows(zip([_fmt(t)] * n, range(n), _floats(s[:n]), *cols))


def _fields_nc(run: RunOutput, stage: Path) -> None:
    from .fields import write_fields

    write_fields(stage, *run_tables(run.built, run.result), _clean(run.summary), run.result.fields)


def _fields_nc_wanted(run: RunOutput) -> bool:
    if not run.fields_nc:
        return False
    from .fields import available

    return available()


def _summary_json(run: RunOutput, stage: Path) -> None:
    write_json(stage / "summary.json", run.summary)  # complete before any figure is tried


def _run_figures(run: RunOutput, stage: Path) -> list:
    if run.figures is not None:
        return run.figures.finish()
    from .plots import plot_run

    return plot_run(run.built, run.result, stage)


def _growth_movie(run: RunOutput, stage: Path) -> list:
    from .movie import MOVIE_FILE, movie_data, write_movie
    from .plots import draw_figures

    data = movie_data(run.built, run.result)
    return draw_figures(((MOVIE_FILE, lambda path: write_movie(data, path)),), stage)


# A run's outputs, in the order they are written: the tables and summary.json first, the
# pictures last (a picture that fails is named in summary.json and loses nothing else).
# A new format is one function and one entry here.
RUN_WRITERS = (
    Writer("scenario.json", _scenario_json),
    Writer("profile.csv", _profile_csv, lambda run: run.result.final is not None),
    Writer("history.csv", _history_csv),
    Writer("outline.csv", _outline_csv),
    Writer("fields.csv", _fields_csv, lambda run: bool(run.result.fields)),
    Writer("fields.nc", _fields_nc, _fields_nc_wanted),
    Writer("summary.json", _summary_json),
    Writer("shape.png curvature.png convergence.png", _run_figures, lambda run: run.plots),
    Writer("growth.gif", _growth_movie, lambda run: run.movie),
)


def write_run_folder(built, result, out, plots: bool = True, provenance: Optional[dict] = None,
                     figures=None, fields: bool = False, movie: bool = False) -> OutputFolder:
    """``write_run``, returning the OutputFolder (its ``problems`` name figures that failed).

    ``figures``: a ``figure_process.FigureProcess`` that draws the figures while the tables are
    written (None: drawn here, after the tables). ``fields``: also write fields.nc where xarray
    is installed (tipcli.output.fields). ``movie``: also write growth.gif (tipcli.output.movie)."""

    def fill(stage: Path) -> list:
        if plots and figures is not None:  # first: the figures are the longest part of the writing
            from .plots import run_figures

            figures.start(run_figures(built, result), stage)
        run = RunOutput(built, result, summary_dict(built, result, provenance), plots=plots, fields_nc=fields,
                        movie=movie, figures=figures)
        problems = []
        for writer in RUN_WRITERS:
            if writer.wanted(run):
                problems += writer.write(run, stage) or []
        if problems:
            write_json(stage / "summary.json", {**run.summary, "output_problems": problems})
        return problems

    return write_folder(out, "run", fill, result.status)


def write_steady(scenario, shape, extensibility: Optional[np.ndarray], tip_speed: float, out,
                 extra: Optional[dict] = None) -> OutputFolder:
    """Results of ``tipcli steady``: profile.csv, summary.json, shape.png (``out``: a claimed
    OutputFolder or a path)."""
    from ..extensions.provenance import provenance

    def fill(stage: Path) -> list:
        cols = ("s", "r", "z", "phi", "kappa_s", "kappa_theta", "flow_coupling", "extensibility")
        ext = extensibility if extensibility is not None else [None] * len(shape.s)
        units = column_units(scenario)["profile.csv"]
        write_csv(stage / "profile.csv", cols, zip(shape.s, shape.r, shape.z, shape.phi, shape.kappa_s,
                                                   shape.kappa_theta, shape.flow_coupling, ext), units)
        write_json(stage / "summary.json", {
            "status": "completed", "iterations": shape.iterations, "residual": shape.residual,
            "growth_length": shape.growth_length, "radius": float(shape.r[-1]),
            "pole_curvature": float(shape.kappa_s[0]), "tip_speed": tip_speed, "points": len(shape.s),
            "tipcli_version": __version__,
            "units": {k: scenario.unit(k) for k in ("length", "stress", "time", "speed")},
            "columns": {"profile.csv": {k: units[k] for k in cols}},
            "scenario_file": str(scenario.file), "scenario": scenario.resolved, **(extra or {}),
            "provenance": provenance(),
        })
        from .plots import plot_steady

        return plot_steady(scenario, shape, extensibility, stage, mode=(extra or {}).get("mode", "analytic"),
                           tip_speed=tip_speed)

    return write_folder(out, "steady", fill)
