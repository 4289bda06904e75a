"""The files of a fit: fit.json, fit.csv, residuals.csv, the fitted scenario.toml and fit.png."""
from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Optional

from ..output.columns import fit_units
from ..output.writer import write_csv, write_folder, write_json
from ..extensions.provenance import provenance as current_provenance
from ..scenario.load import apply_overrides
from ..sweep.design import toml_value
from .figure import draw_problems, fit_figure
from .result import FitResult


def _bare(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else '"' + key.replace('"', '\\"') + '"'


def _absolute_files(data: dict, base: Path) -> dict:
    """The scenario with its relative file references (tables, plugins, a reference outline)
    made absolute, so that the fitted scenario runs from its own folder."""
    data = copy.deepcopy(data)

    def fix(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k == "file" and isinstance(v, str) and not Path(v).is_absolute():
                    node[k] = str((base / v).resolve())
                else:
                    fix(v)
        elif isinstance(node, list):
            for v in node:
                fix(v)

    fix(data)
    if isinstance(data.get("plugins"), list):
        data["plugins"] = [p if Path(p).is_absolute() else str((base / p).resolve()) for p in data["plugins"]]
    out = data.get("output")
    if (isinstance(out, dict) and isinstance(out.get("reference_outline"), str)
            and not Path(out["reference_outline"]).is_absolute()):
        out["reference_outline"] = str((base / out["reference_outline"]).resolve())
    return data


def toml_text(data: dict, header: str = "") -> str:
    """A scenario dict as TOML: top-level values, then one [table] per section (inner tables inline)."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for k, v in data.items():
        if not isinstance(v, dict):
            lines.append(f"{_bare(k)} = {toml_value(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_bare(k)}]"]
            lines += [f"{_bare(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


def fitted_scenario_text(result: FitResult) -> str:
    """The fitted scenario as a ready-to-run TOML file."""
    pr = result.problem
    data = apply_overrides(pr.data, pr.overrides(result.best["x"]), pr.file)
    data = _absolute_files(data, pr.file.parent.resolve())
    values = ", ".join(result.estimate_texts().values())
    header = (f"Fitted by tipcli fit from {pr.file} to {pr.obs.file}\n{values}\n"
              "Run it with: tipcli run scenario.toml")
    return toml_text(data, header)


def _tables(result: FitResult, stage: Path, summary: dict) -> None:
    """fit.json, scenario.toml, residuals.csv and fit.csv into ``stage``."""
    o = result.problem.obs
    write_json(stage / "fit.json", summary)
    (stage / "scenario.toml").write_text(fitted_scenario_text(result), encoding="utf-8")
    rows = [(o.t[i], o.r[i], o.z[i], o.z[i] + result.shifts.get(float(o.t[i]), 0.0), result.point_residuals[i])
            for i in range(len(o.t))]
    units = fit_units(result.scenario)  # headers name [unit] (output/columns.py)
    write_csv(stage / "residuals.csv", ("t", "r", "z", "z_aligned", "distance"), rows, units)
    cols = ["t", "points", "rms_distance", "max_distance", "shift", "observed_speed", "simulated_speed",
            "speed_residual"]
    write_csv(stage / "fit.csv", cols, ([row.get(c) for c in cols] for row in result.per_time), units)


def write_fit(result: FitResult, out, provenance: Optional[dict] = None, plots: bool = True, figures=None):
    """Write fit.json, fit.csv, residuals.csv, scenario.toml and fit.png (tables first);
    ``out``: a claimed OutputFolder or a path. ``figures``: a FitFigureProcess that draws
    fit.png (while the tables are written), else it is drawn here. Returns the OutputFolder."""
    if provenance is None:
        provenance = current_provenance()
    summary = {**result.summary(), "provenance": provenance}

    def fill(stage: Path) -> list:
        if plots and figures is not None:
            figures.start(fit_figure(result), stage)
        _tables(result, stage, summary)
        if not plots:
            return []
        problems = figures.finish() if figures is not None else draw_problems(fit_figure(result), stage)
        if problems:
            write_json(stage / "fit.json", {**summary, "output_problems": problems})
        return problems

    return write_folder(out, "fit", fill, summary["status"])
