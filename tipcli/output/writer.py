"""Write a run's results into a directory, atomically.

Everything is written into a hidden staging directory next to the target, which then
replaces the target in one rename: a reader never sees a half-written result set.
"""
from __future__ import annotations

import csv
import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from .. import __version__

PROFILE_COLUMNS = ("s", "r", "z", "phi", "kappa_s", "kappa_theta", "sigma_s", "sigma_theta", "sigma_e",
                   "eps_s", "eps_theta", "v_s", "v_n", "extensibility", "flow_coupling", "yield_stress")


@contextmanager
def staged_directory(target: Path) -> Iterator[Path]:
    """Yield a staging directory; on success it replaces ``target``, on error it vanishes."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".partial", dir=target.parent))
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    old = None
    if target.exists():
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        os.replace(target, old)
    os.replace(stage, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _clean(value):
    """JSON-safe value: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(_clean(data), indent=2) + "\n", encoding="utf-8")


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    if not math.isfinite(v):
        return "inf" if v == math.inf else ""
    return f"{v:.10g}"


def write_csv(path: Path, columns, rows) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_fmt(x) for x in row])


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


def summary_dict(built, result) -> dict:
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
        "points": sc.numerics.points,
        "effects": built.effects,
        "notes": built.notes,
        "units": {k: sc.unit(k) for k in ("length", "stress", "time", "speed")},
        "error_vs_analytic": result.error_vs_analytic,
        "diagnosis": result.diagnosis,
        "field_evaluations": result.field_evaluations,
        "tipcli_version": __version__,
        "scenario_file": str(sc.file),
        "scenario": sc.resolved,
    }
    if getattr(sc.output, "reference_outline", None):
        from ..analysis.outlines import run_reference_summary

        ref = run_reference_summary(built, result)
        summary["shape_distance"] = ref["distance"] if ref else None
        summary["reference_outline"] = ref
    if built.stepper.error_controlled:  # an error-controlled scheme reports its solver's work
        summary["solver"] = built.stepper.counters()
    if getattr(result, "accuracy", None) is not None:  # a run asked for an accuracy
        summary["accuracy"] = result.accuracy
    return summary


def write_run(built, result, out_dir: Path, plots: bool = True) -> Path:
    """Write summary.json, profile.csv, history.csv, outline.csv and the PNGs into out_dir."""
    out_dir = Path(out_dir)
    with staged_directory(out_dir) as stage:
        write_json(stage / "summary.json", summary_dict(built, result))
        write_json(stage / "scenario.json", built.scenario.resolved)
        if result.final is not None:
            write_csv(stage / "profile.csv", PROFILE_COLUMNS, profile_rows(built, result.final, result.final_s))
        hist_cols = ["step", "t", "dt", "tip_z", "tip_speed", "shape_change", "growth_length"]
        if built.reference is not None:
            hist_cols.append("error_vs_analytic")
        write_csv(stage / "history.csv", hist_cols, ([row.get(c) for c in hist_cols] for row in result.history))
        rows = []
        for snap in result.snapshots:
            for i, (r, z) in enumerate(zip(snap.r, snap.z)):
                rows.append((snap.time, i, r, z, "growth" if i < snap.growth_points else "shank"))
        with (stage / "outline.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(("t", "index", "r", "z", "region"))
            for t, i, r, z, region in rows:
                w.writerow((_fmt(t), i, _fmt(r), _fmt(z), region))
        if plots:
            from .plots import plot_run

            plot_run(built, result, stage)
    return out_dir


def write_steady(scenario, shape, extensibility: Optional[np.ndarray], tip_speed: float, out_dir: Path,
                 extra: Optional[dict] = None) -> Path:
    """Results of ``tipcli steady``: profile.csv, summary.json, shape.png."""
    from ..core.geometry import geometry

    out_dir = Path(out_dir)
    with staged_directory(out_dir) as stage:
        cols = ("s", "r", "z", "phi", "kappa_s", "kappa_theta", "flow_coupling", "extensibility")
        ext = extensibility if extensibility is not None else [None] * len(shape.s)
        write_csv(stage / "profile.csv", cols, zip(shape.s, shape.r, shape.z, shape.phi, shape.kappa_s,
                                                   shape.kappa_theta, shape.flow_coupling, ext))
        write_json(stage / "summary.json", {
            "status": "completed", "iterations": shape.iterations, "residual": shape.residual,
            "growth_length": shape.growth_length, "radius": float(shape.r[-1]), "pole_curvature": float(shape.kappa_s[0]),
            "tip_speed": tip_speed, "points": len(shape.s), "tipcli_version": __version__,
            "scenario_file": str(scenario.file), "scenario": scenario.resolved, **(extra or {}),
        })
        from .plots import plot_steady

        plot_steady(scenario, shape, extensibility, stage)
    del geometry
    return out_dir
