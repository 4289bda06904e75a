"""One sweep member, run in a worker process, and the record of its results.

``run_member`` is a top-level function of plain arguments so that any ``concurrent.futures``
executor (a process pool, a Dask cluster) can ship it. It never raises: whatever goes wrong is
returned as a failed record with its message.
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any, Optional

OK_STATUSES = ("completed", "stopped")
METRICS = ("steps", "wall_seconds", "tip_speed", "pole_curvature", "dome_length", "dome_width",
           "error_vs_analytic", "error_estimate", "accuracy_met")


def empty_record(status: str, reason: str) -> dict:
    """A record with no results: status, stop_reason and every metric None."""
    record: dict[str, Any] = {"status": status, "stop_reason": reason, "diagnosis": None}
    record.update({k: None for k in METRICS})
    return record


def _float(text: str) -> Optional[float]:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _profile_metrics(path: Path) -> dict:
    """Pole curvature kappa_s(0) (1/length), dome length z(0) - z(s_N) and width 2 max r (length)."""
    out = {"pole_curvature": None, "dome_length": None, "dome_width": None}
    if not path.is_file():
        return out
    from ..output.columns import read_rows

    rows = read_rows(path)[0]  # by column name, units left off (output/columns.py)
    if not rows:
        return out
    r = [_float(row["r"]) for row in rows]
    z = [_float(row["z"]) for row in rows]
    out["pole_curvature"] = _float(rows[0]["kappa_s"])
    if z[0] is not None and z[-1] is not None:
        out["dome_length"] = z[0] - z[-1]
    if all(v is not None for v in r):
        out["dome_width"] = 2.0 * max(r)
    return out


def read_member(directory: Path) -> Optional[dict]:
    """The record of a member directory, or None when it holds no summary.json (not run, or killed)."""
    directory = Path(directory)
    try:
        summary = json.loads((directory / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    record = empty_record(summary.get("status", "failed"), summary.get("stop_reason", ""))
    record["diagnosis"] = summary.get("diagnosis")
    for key in ("steps", "wall_seconds", "tip_speed", "error_vs_analytic"):
        record[key] = summary.get(key)
    estimate = summary.get("error_estimate") or {}
    record["error_estimate"], record["accuracy_met"] = estimate.get("value"), estimate.get("met")
    record["missed_by"] = estimate.get("missed_by")  # the estimate over the stated accuracy
    record["compressed_from"] = (summary.get("compression") or {}).get("first_time")  # outside the membrane model
    record.update(_profile_metrics(directory / "profile.csv"))
    return record


def is_complete(directory: Path) -> bool:
    """A member is complete when its summary.json exists and says it completed or stopped.

    write_run replaces the directory in one rename, so a member killed while running or while
    writing leaves no summary.json; failed and interrupted members are run again on resume.
    """
    record = read_member(directory)
    return record is not None and record["status"] in OK_STATUSES


def run_member(scenario: str, overrides: list, out_dir: str, plots: bool = True, plugins: list = (),
               provenance: Optional[dict] = None) -> dict:
    """Load ``plugins`` (plugin files; once per process) and ``scenario`` with ``overrides``, run it
    and write its results into ``out_dir`` (a member folder of the sweep that holds the lock).
    ``provenance``: the sweep's record (command line, start time), completed here with this
    worker's versions and plugins.

    Returns the member's record: status, stop_reason, the metrics (scenario units; wall_seconds
    is the simulation's computer time in s), ``elapsed``, the worker's whole wall time on it (s),
    ``cpu_seconds``, the CPU time it used (s), and ``worker``, the id of the process that ran it.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        from ..accuracy.ladder import finished_run_estimate  # the member's own error, as tipcli run makes it
        from ..output.writer import write_run
        from ..running.loop import simulate
        from ..scenario import ScenarioError, load_scenario
        from ..scenario.build import build

        import warnings

        from ..extensions.loader import PluginError, load_file, load_installed

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the sweep command already warned about broken ones
            load_installed()  # installed plugins reach every worker process
        from ..output.folders import OutputError, OutputWriteError, claim
        from ..extensions.provenance import provenance as current_provenance

        try:
            for f in plugins:
                load_file(f)
            built = build(load_scenario(scenario, list(overrides)))
            folder = claim(Path(out_dir), "run", overwrite=True, in_sweep=True)
        except PluginError as exc:
            record = empty_record("failed", f"plugin: {exc}")
        except (ScenarioError, OutputError) as exc:
            record = empty_record("failed", str(exc))
        else:
            try:
                result = simulate(built)
                result.error_estimate = finished_run_estimate(built, result, scenario, overrides)
                mine = current_provenance()
                if provenance:
                    mine = {**mine, **{k: v for k, v in provenance.items() if k in ("command", "started_utc", "seed")}}
                written = write_run(built, result, folder, plots=plots, provenance=mine)
            except OutputWriteError as exc:
                record = empty_record("failed", str(exc))
            else:  # where they went: a failed rerun beside a complete result goes to a numbered sibling
                record = read_member(written) or empty_record("failed", f"the results in {written} "
                                                                        "could not be read back")
            finally:
                folder.abandon()
    except KeyboardInterrupt:
        record = empty_record("interrupted", "interrupted before the member finished")
    except Exception as exc:  # the member fails, the sweep goes on
        record = empty_record("failed", f"{type(exc).__name__}: {exc}")
    record["elapsed"] = time.perf_counter() - start
    record["cpu_seconds"] = time.process_time() - cpu_start
    record["worker"] = os.getpid()
    return record


def preload(figures: bool = False) -> None:
    """Import what members need, once per worker process: numpy, scipy, the model and the
    writers, and with ``figures`` matplotlib and what drawing needs (members that write only
    their tables never import it)."""
    import importlib.metadata  # noqa: F401  (plugin discovery)

    import scipy.linalg  # noqa: F401  (imported lazily: the banded remesh, the integrator's LU)

    from ..output import plots, writer  # noqa: F401
    from ..running.loop import simulate  # noqa: F401
    from ..scenario.build import build  # noqa: F401

    if not figures:
        return
    try:
        plots.load_matplotlib()  # what a member's figures are drawn with
        plots.import_for_drawing()
    except ImportError:  # pragma: no cover - matplotlib is a dependency
        pass
