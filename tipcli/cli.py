"""The command line: a thin layer over the scenario, run and output layers.

Heavy modules (numpy's users, scipy, matplotlib) are imported inside the commands so that
``tipcli --help`` starts quickly.
"""
from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path
from typing import List, Optional

import typer

EXIT_OK, EXIT_INVALID, EXIT_NUMERICAL = 0, 2, 3

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Simulate tip growth of walled cells (anisotropic-viscoplastic thin shell, "
                       "Dumais et al. 2006).")


class ProgressMode(str, Enum):
    auto = "auto"
    rich = "rich"
    plain = "plain"
    none = "none"


def _fail(message: str, code: int = EXIT_INVALID) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _load_plugins(plugin_files: Optional[List[Path]]) -> None:
    """Installed plugins (warn when broken) and --plugin files (error when broken)."""
    import warnings

    from .plugins import PluginError, load_file, load_installed

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problems = load_installed()
    for problem in problems:
        typer.echo(f"warning: {problem}", err=True)
    for f in plugin_files or []:
        try:
            load_file(f)
        except PluginError as exc:
            _fail(f"--plugin {f}: {exc}")


def _load(scenario: Path, overrides: Optional[List[str]], plugin_files: Optional[List[Path]] = None):
    from .scenario import ScenarioError, load_scenario
    from .scenario.build import build

    _load_plugins(plugin_files)
    try:
        sc = load_scenario(scenario, overrides or [])
        return sc, build(sc)
    except ScenarioError as exc:
        _fail(str(exc))


PLUGIN_HELP = "A plugin file (.py) that registers profiles or stopping rules (repeatable)."


SET_HELP = "Override a scenario value: section.key=value (repeatable)."


@app.command()
def run(scenario: Path = typer.Argument(..., help="Scenario TOML file."),
        out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output directory (default runs/<name>/)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP),
        progress: ProgressMode = typer.Option(ProgressMode.auto, help="Progress display."),
        no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG figures."),
        plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP)) -> None:
    """Run a scenario and write summary.json, CSV tables and PNG figures."""
    sc, built = _load(scenario, set_, plugin)
    from .output.writer import write_run
    from .progress import make_progress
    from .run import simulate

    cb = make_progress(progress.value)
    result = simulate(built, callbacks=(cb,) if cb else ())
    out_dir = out if out is not None else Path("runs") / sc.name
    write_run(built, result, out_dir, plots=not no_plots)
    typer.echo(f"{result.status}: {result.stop_reason}")
    typer.echo(f"results in {out_dir}")
    if result.status == "failed":
        d = result.diagnosis or {}
        where = "" if d.get("where_s") is None else f" at s = {d['where_s']:.4g}"
        typer.echo(f"error: the simulation failed numerically: {d.get('what')}{where}, t = {d.get('time'):.6g}",
                   err=True)
        raise typer.Exit(EXIT_NUMERICAL)
    if result.status == "interrupted":
        raise typer.Exit(130)


@app.command()
def check(scenario: Path = typer.Argument(..., help="Scenario TOML file."),
          set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP),
          plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP)) -> None:
    """Validate a scenario without running it."""
    sc, built = _load(scenario, set_, plugin)
    typer.echo(f"{scenario}: ok ({sc.name}: {sc.cell.shape}, {sc.numerics.points} points, t_end {sc.stop.t_end:g})")


@app.command()
def explain(scenario: Path = typer.Argument(..., help="Scenario TOML file."),
            set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP),
            plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP)) -> None:
    """Print the per-step pipeline the scenario assembles."""
    sc, built = _load(scenario, set_, plugin)
    typer.echo(f"{sc.name}: {sc.description}".rstrip(": "))
    typer.echo(f"units: {sc.units}")
    for i, stage in enumerate(built.effects, 1):
        typer.echo(f"  {i}. {stage}")
    for note in built.notes:
        typer.echo(f"  note: {note}")
    rules = ", ".join(r["rule"] for r in sc.stop.rules) or "none"
    typer.echo(f"stop: t_end = {sc.stop.t_end:g}; rules: {rules}")


@app.command()
def steady(scenario: Path = typer.Argument(..., help="Scenario TOML file."),
           out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output directory (default runs/<name>-steady/)."),
           set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP),
           tip_speed: Optional[float] = typer.Option(None, help="Tip speed for the implied extensibility "
                                                                "(default: the scenario's, else 1)."),
           points: int = typer.Option(2001, help="Grid points of the steady-state iteration.")) -> None:
    """The analytic normal-growth steady state for the scenario's flow coupling (Eq. 13)."""
    from .scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, set_ or [])
    except ScenarioError as exc:
        _fail(str(exc))
    import numpy as np

    from .core.steady import SteadyStateError, steady_extensibility, steady_shape
    from .output.writer import write_steady
    from .profiles import SteadyExtensibility

    w = sc.wall
    if w.flow_coupling is None or not w.flow_coupling.time_constant:
        _fail(f"{sc.file}: [wall.flow_coupling] the steady state needs a flow_coupling that does not change in time")
    s_n = sc.growth_zone.arc_length
    speed = tip_speed
    ext = w.extensibility.profiles()[0]
    if speed is None:
        speed = float(ext.tip_speed) if isinstance(ext, SteadyExtensibility) and not isinstance(ext.tip_speed, str) else 1.0
    try:
        shape = steady_shape(lambda s: w.flow_coupling(s / s_n, 0.0), s_n, points=points)
        turgor = float(sc.cell.turgor(np.zeros(1), 0.0)[0])
        ys = 0.0
        yprof = w.yield_stress.profiles()[0] if w.yield_stress is not None else None
        if yprof is not None:
            if yprof.profile_name == "fraction-of-min-effective":
                from .core.steady import steady_yield_stress

                ys = steady_yield_stress(shape, turgor, sc.cell.wall_thickness, yprof.fraction)
            elif not yprof.needs_context:
                ys = w.yield_stress(shape.s / s_n, 0.0)
        implied = steady_extensibility(shape, speed, turgor, sc.cell.wall_thickness, ys)
    except SteadyStateError as exc:
        _fail(f"{sc.file}: [wall.flow_coupling] {exc}")
    out_dir = out if out is not None else Path("runs") / f"{sc.name}-steady"
    write_steady(sc, shape, implied, speed, out_dir)
    typer.echo(f"steady state: {shape.iterations} iterations, residual {shape.residual:.2g}, "
               f"radius {shape.r[-1]:.5g}, pole curvature {shape.kappa_s[0]:.5g}")
    typer.echo(f"results in {out_dir}")


@app.command(name="plugins")
def plugins_command(plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP)) -> None:
    """List every registered profile and stopping rule with its source and parameters."""
    _load_plugins(plugin)
    from rich.console import Console
    from rich.table import Table

    from .plugins import catalogue

    table = Table(title="tipcli profiles and stopping rules", show_lines=False)
    for col in ("kind", "name", "source", "parameters", "description"):
        table.add_column(col, overflow="fold")
    for row in catalogue():
        params = "\n".join(f"{k}: {v}" for k, v in row["parameters"].items()) or "-"
        table.add_row(row["kind"], row["name"], row["source"], params, row["summary"])
    Console(width=160).print(table)


@app.command()
def version() -> None:
    """Print the tipcli version."""
    from . import __version__

    typer.echo(__version__)


class ExecutorKind(str, Enum):
    local = "local"
    dask = "dask"


@app.command()
def sweep(scenario: Path = typer.Argument(..., help="Scenario TOML file (axes may come from its [sweep] table)."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", help="Sweep directory (default runs/<name>-sweep/)."),
          grid: Optional[List[str]] = typer.Option(None, "--grid", help="Axis K=v1,v2,...: every value, crossed "
                                                                         "with the other axes (repeatable)."),
          zip_: Optional[List[str]] = typer.Option(None, "--zip", help="Axis K=v1,v2,...: moves together with the "
                                                                        "other --zip axes, value by value (repeatable)."),
          random: Optional[int] = typer.Option(None, "--random", help="N members drawn at random from the --range axes."),
          seed: Optional[int] = typer.Option(None, "--seed", help="Seed of the random members (default 0)."),
          range_: Optional[List[str]] = typer.Option(None, "--range", help="Random axis K=lo:hi (uniform), "
                                                                            "K=log:lo:hi or K=int:lo:hi (repeatable)."),
          set_: Optional[List[str]] = typer.Option(None, "--set", help="Override a value in every member: "
                                                                        "section.key=value (repeatable)."),
          workers: Optional[int] = typer.Option(None, "--workers", "-j", help="Members run at once (default: the "
                                                                               "CPU cores; for --scheduler, its workers)."),
          executor: Optional[ExecutorKind] = typer.Option(None, "--executor", help="local (process pool, default) or "
                                                                                    "dask (needs tipcli[dask])."),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler "
                                                                             "(implies --executor dask)."),
          resume: bool = typer.Option(False, "--resume", help="Skip members whose results are complete."),
          fail_fast: bool = typer.Option(False, "--fail-fast", help="Cancel the members not started once one fails."),
          progress: ProgressMode = typer.Option(ProgressMode.auto, help="Progress display."),
          no_plots: bool = typer.Option(False, "--no-plots", help="Skip the members' PNG figures."),
          no_gallery: bool = typer.Option(False, "--no-gallery", help="Skip DIR/gallery.png.")) -> None:
    """Run a parameter sweep in parallel: summary.csv, gallery.png and one run directory per member."""
    from .scenario import ScenarioError
    from .sweep import SweepError
    from .sweep.command import SweepOptions, run_sweep

    kind = executor.value if executor is not None else ("dask" if scheduler else "local")
    opts = SweepOptions(scenario=scenario, out=out, grid=grid or [], zipped=zip_ or [], ranges=range_ or [],
                        samples=random, seed=seed, sets=set_ or [], workers=workers, executor=kind,
                        scheduler=scheduler, resume=resume, fail_fast=fail_fast, progress=progress.value,
                        plots=not no_plots, gallery=not no_gallery)
    try:
        outcome = run_sweep(opts)
    except (ScenarioError, SweepError) as exc:
        _fail(str(exc))
    if outcome.exit_code:
        raise typer.Exit(outcome.exit_code)


def main() -> None:
    """Console entry point."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
