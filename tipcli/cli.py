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


class SteadyMode(str, Enum):
    analytic = "analytic"
    full = "full"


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
        plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP),
        accuracy: Optional[float] = typer.Option(None, "--accuracy", min=1e-12, max=0.1,
                                                 help="Target relative rms curvature error: the run picks its "
                                                      "points (and tolerance) and reports the estimated error.")) -> None:
    """Run a scenario and write summary.json, CSV tables and PNG figures."""
    sc, built = _load(scenario, set_, plugin)
    from .output.writer import write_run
    from .progress import make_progress
    from .run import simulate

    cb = make_progress(progress.value)
    target = accuracy if accuracy is not None else sc.numerics.accuracy
    if target is not None:
        from .accuracy import AccuracyError, run_to_accuracy
        from .scenario import ScenarioError

        try:
            main = run_to_accuracy(scenario, set_ or [], target, sc.numerics.scheme, callbacks=(cb,) if cb else (),
                                   log=lambda m: typer.echo(m, err=True))
        except (AccuracyError, ScenarioError) as exc:
            _fail(str(exc))
        built, result = main.built, main.result
        acc = result.accuracy
        if acc.get("estimated_error") is not None:
            typer.echo(f"accuracy: {acc['scheme']} N = {acc['points']}"
                       + (f", tolerance {acc['tolerance']:g}" if acc.get("tolerance") else "")
                       + f": estimated error {acc['estimated_error']:.3g} (requested {target:g})")
    else:
        result = simulate(built, callbacks=(cb,) if cb else ())
    for note in built.stepper.notes():
        typer.echo(f"note: {note}", err=True)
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
           points: int = typer.Option(2001, help="Grid points of the steady-state iteration (analytic) or of "
                                                 "the written profile (full)."),
           mode: SteadyMode = typer.Option(SteadyMode.analytic, "--mode",
                                           help="analytic: the normal-growth shape of the flow coupling (Eq. 13); "
                                                "full: the translating shape and tip speed of the whole model with "
                                                "the scenario's extensibility, flow coupling and yield stress."),
           collocation: int = typer.Option(17, "--collocation", min=5, max=257,
                                           help="Chebyshev points of the full solve.")) -> None:
    """The steady tip: analytic normal-growth shape (default) or the full model's translating shape."""
    from .scenario import ScenarioError, load_scenario

    if mode == SteadyMode.full:
        _steady_full(scenario, out, set_, points, collocation)
        return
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


def _steady_full(scenario: Path, out: Optional[Path], set_, points: int, collocation: int) -> None:
    """``tipcli steady --mode full``: Newton on V_n = U cos(phi) (tipcli.core.steady_full)."""
    sc, built = _load(scenario, set_)
    import numpy as np

    from .core.steady import SteadyStateError
    from .core.steady_full import translating_tip
    from .output.writer import write_steady

    w = sc.wall
    props = [("wall.extensibility", w.extensibility), ("wall.flow_coupling", w.flow_coupling),
             ("wall.yield_stress", w.yield_stress), ("cell.turgor", sc.cell.turgor)]
    props += [(f"wall.full.{k}", p) for k, p in zip("FGH", w.full or ())]
    for key, prop in props:
        if prop is not None and not prop.time_constant:
            _fail(f"{sc.file}: [{key}] a steady translating tip needs wall properties and turgor that do not "
                  f"change in time (nor depend on the shape)")
    if built.state.closed:
        _fail(f"{sc.file}: [growth_zone.arc_length] a closed meridian has no translating steady state")
    try:
        tip = translating_tip(built.model, sc.growth_zone.arc_length, points=collocation)
    except SteadyStateError as exc:
        _fail(f"{sc.file}: [wall] {exc}")
    s = np.linspace(0.0, sc.growth_zone.arc_length, points)
    model = built.model
    nu = None
    if model.hill is None and model.flow_coupling is not None:
        nu = np.asarray(model.flow_coupling.fn(s, 0.0, s[-1], None), dtype=float)
    shape = tip.on_grid(points, nu)
    ext = np.asarray(model.extensibility.fn(s, 0.0, s[-1], None), dtype=float)
    extra = {"mode": "full", "collocation_points": tip.points, "newton_iterations": tip.iterations,
             "solve_seconds": tip.wall_seconds}
    if built.reference is not None:
        err = float(np.sqrt(np.mean((tip.curvature_at(built.reference.s) - built.reference.kappa_s) ** 2))
                    / built.reference.kappa_s[0])
        extra["error_vs_analytic"] = err
    out_dir = out if out is not None else Path("runs") / f"{sc.name}-steady"
    write_steady(sc, shape, ext, tip.tip_speed, out_dir, extra=extra)
    typer.echo(f"full steady state: tip speed {tip.tip_speed:.8g}, {tip.iterations} Newton iterations on "
               f"{tip.points} points in {1e3 * tip.wall_seconds:.1f} ms, radius {shape.r[-1]:.5g}, "
               f"pole curvature {shape.kappa_s[0]:.5g}")
    if "error_vs_analytic" in extra:
        typer.echo(f"error vs the analytic steady state: {extra['error_vs_analytic']:.3g}")
    typer.echo(f"results in {out_dir}")


@app.command(name="accuracy")
def accuracy_command(
        scenario: Path = typer.Argument(..., help="Scenario TOML file."),
        out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output directory (default runs/<name>-accuracy/)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP),
        quick: bool = typer.Option(False, "--quick", help="A shorter ladder (about a third of the time)."),
        paper_points: Optional[str] = typer.Option(None, "--paper-points", help="Ladder of the paper scheme, "
                                                                                 "e.g. 11,21,41."),
        spectral_points: Optional[str] = typer.Option(None, "--spectral-points", help="Ladder of the spectral "
                                                                                       "scheme, e.g. 7,9,13,17."),
        tolerances: Optional[str] = typer.Option(None, "--tolerances", help="Tolerances of the spectral scheme, "
                                                                             "e.g. 1e-4,1e-7."),
        t_end: Optional[float] = typer.Option(None, "--t-end", help="End time of every run (default: the "
                                                                     "scenario's t_end)."),
        target: float = typer.Option(1e-4, "--target", help="Error the verdict is about.")) -> None:
    """Work-precision study: error against wall time for both schemes (accuracy.csv, accuracy.png)."""
    sc, built = _load(scenario, set_)
    from . import accuracy as acc

    def ladder(text, default, cast):
        if text is None:
            return default
        try:
            return tuple(cast(v) for v in text.split(",") if v.strip())
        except ValueError:
            _fail(f"cannot read the ladder {text!r}: give comma-separated numbers")

    pp = ladder(paper_points, acc.QUICK_PAPER if quick else acc.DEFAULT_PAPER, int)
    spp = ladder(spectral_points, acc.QUICK_SPECTRAL if quick else acc.DEFAULT_SPECTRAL, int)
    tols = ladder(tolerances, acc.QUICK_TOLERANCES if quick else acc.DEFAULT_TOLERANCES, float)
    typer.echo(f"work-precision study of {sc.name}: paper N = {', '.join(map(str, pp))}; spectral N = "
               f"{', '.join(map(str, spp))} x tolerance {', '.join(f'{t:g}' for t in tols)}")
    from .scenario import ScenarioError

    try:
        st = acc.study(scenario, set_ or [], pp, spp, tols, t_end=t_end, target=target, log=typer.echo)
    except (acc.AccuracyError, ScenarioError) as exc:
        _fail(str(exc))
    typer.echo(f"error against: {st.reference['description']}")
    for line in acc.report_lines(st):
        typer.echo(line)
    out_dir = out if out is not None else Path("runs") / f"{sc.name}-accuracy"
    acc.write_study(st, out_dir, sc.name)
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


SWEEP_HELP = {
    "scenario": "Scenario TOML file (its sweep table gives the axes when no axis option is given).",
    "out": "Sweep directory (default runs/<name>-sweep/).",
    "grid": "Axis K=v1,v2,...: every value, crossed with the other axes (repeatable).",
    "zip": "Axis K=v1,v2,...: moves together with the other --zip axes, value by value (repeatable).",
    "random": "N members drawn at random from the --range axes.",
    "seed": "Seed of the random members (default 0).",
    "range": "Random axis K=lo:hi (uniform), K=log:lo:hi or K=int:lo:hi (repeatable).",
    "set": "Override a value in every member: section.key=value (repeatable).",
    "workers": "Members run at once (default: the CPU cores; for --scheduler, its workers).",
    "executor": "local (process pool, default) or dask (pip install tipcli with its dask extra).",
    "scheduler": "Address of a running Dask scheduler (implies --executor dask).",
}


@app.command()
def sweep(scenario: Path = typer.Argument(..., help=SWEEP_HELP["scenario"]),
          out: Optional[Path] = typer.Option(None, "--out", "-o", help=SWEEP_HELP["out"]),
          grid: Optional[List[str]] = typer.Option(None, "--grid", help=SWEEP_HELP["grid"]),
          zip_: Optional[List[str]] = typer.Option(None, "--zip", help=SWEEP_HELP["zip"]),
          random: Optional[int] = typer.Option(None, "--random", help=SWEEP_HELP["random"]),
          seed: Optional[int] = typer.Option(None, "--seed", help=SWEEP_HELP["seed"]),
          range_: Optional[List[str]] = typer.Option(None, "--range", help=SWEEP_HELP["range"]),
          set_: Optional[List[str]] = typer.Option(None, "--set", help=SWEEP_HELP["set"]),
          workers: Optional[int] = typer.Option(None, "--workers", "-j", help=SWEEP_HELP["workers"]),
          executor: Optional[ExecutorKind] = typer.Option(None, "--executor", help=SWEEP_HELP["executor"]),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help=SWEEP_HELP["scheduler"]),
          resume: bool = typer.Option(False, "--resume", help="Skip members whose results are complete."),
          fail_fast: bool = typer.Option(False, "--fail-fast", help="Cancel the members not started once one fails."),
          progress: ProgressMode = typer.Option(ProgressMode.auto, help="Progress display."),
          no_plots: bool = typer.Option(False, "--no-plots", help="Skip the members' PNG figures."),
          no_gallery: bool = typer.Option(False, "--no-gallery", help="Skip DIR/gallery.png."),
          plugin: Optional[List[Path]] = typer.Option(None, "--plugin", help=PLUGIN_HELP)) -> None:
    """Run a parameter sweep in parallel: summary.csv, gallery.png and one run directory per member."""
    from .scenario import ScenarioError
    from .sweep import SweepError
    from .sweep.command import SweepOptions, run_sweep

    kind = executor.value if executor is not None else ("dask" if scheduler else "local")
    opts = SweepOptions(scenario=scenario, out=out, grid=grid or [], zipped=zip_ or [], ranges=range_ or [],
                        samples=random, seed=seed, sets=set_ or [], workers=workers, executor=kind,
                        scheduler=scheduler, resume=resume, fail_fast=fail_fast, progress=progress.value,
                        plots=not no_plots, gallery=not no_gallery, plugins=list(plugin or []))
    try:
        outcome = run_sweep(opts)
    except (ScenarioError, SweepError) as exc:
        _fail(str(exc))
    except KeyboardInterrupt:  # before or after the members ran
        _fail("interrupted", 130)
    if outcome.exit_code:
        raise typer.Exit(outcome.exit_code)


@app.command()
def anisotropy(run_dirs: List[Path] = typer.Argument(..., metavar="RUN_DIR...", help="Run directories "
                                                     "(each with the profile.csv of a finished run)."),
               observed: Optional[Path] = typer.Option(None, "--observed", help="Observed cells: CSV with "
                                                       "columns name,S,A, drawn as labelled points."),
               out: Path = typer.Option(Path("anisotropy.png"), "--out", "-o", help="The figure; the curves go "
                                        "to the same name with .csv.")) -> None:
    """Fig. 11: stress anisotropy S against strain-rate anisotropy A along each run's meridian."""
    from .analysis.anisotropy import AnisotropyError, anisotropy_report

    if out.suffix.lower() != ".png":
        _fail(f"--out {out}: the figure must be a .png file")
    try:
        report = anisotropy_report(run_dirs, observed, out)
    except AnisotropyError as exc:
        _fail(str(exc))
    for run_info in report["runs"]:
        outside = run_info["points"] - run_info["transverse"]
        typer.echo(f"{run_info['label']}: {run_info['points']} growing points ({run_info['skipped']} skipped), "
                   f"{outside} outside the transversely isotropic wedge (0 <= nu < 1)")
    for o in report["observed"]:
        typer.echo(f"observed {o['name']}: S = {o['S']:.4g}, A = {o['A']:.4g}: {o['region']}")
    typer.echo(f"figure in {report['png']}, curves in {report['csv']}")


class UnitSystem(str, Enum):
    physical = "um-MPa-min"
    nondimensional = "nondimensional"


class InitialShape(str, Enum):
    table = "table"
    hemisphere = "hemisphere"


def _quantity(text: Optional[str], kind: str, physical: bool, option: str) -> Optional[float]:
    """A number, or (in physical units) a number with a unit such as '0.3 MPa'."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        pass
    if not physical:
        _fail(f"{option} {text!r}: give a plain number (the units are nondimensional)")
    from .scenario.units import UnitError, convert

    try:
        return convert(text, kind)
    except UnitError as exc:
        _fail(f"{option}: {exc}")


@app.command()
def infer(outline: Path = typer.Argument(..., help="Measured steady outline: CSV with columns r,z, pole first."),
          tip_speed: str = typer.Option(..., "--tip-speed", help="Steady tip speed U (number, or e.g. '1 um/min')."),
          turgor: Optional[str] = typer.Option(None, "--turgor", help="Turgor P (default 0.3 MPa; 1 nondimensional)."),
          wall_thickness: Optional[str] = typer.Option(None, "--wall-thickness", help="Wall thickness delta "
                                                       "(default 0.2 um; 0.5 nondimensional)."),
          growth_length: Optional[str] = typer.Option(None, "--growth-length", help="Growth zone arc length s_N "
                                                      "(default: where the fitted outline comes within 0.25 deg "
                                                      "of parallel to the axis)."),
          yield_fraction: float = typer.Option(0.5, "--yield-fraction", help="Yield stress as a fraction of the "
                                               "smallest effective stress on the growth zone, 0 <= F < 1."),
          smoothing: str = typer.Option("auto", "--smoothing", help="Smoothing length of the spline fit (length "
                                        "units), 'gcv', or 'auto' (GCV, then more smoothing until the curvature "
                                        "noise is at most 1% of 1/R)."),
          units: UnitSystem = typer.Option(UnitSystem.physical, "--units", help="Units of the outline, the "
                                           "options and the scenario written."),
          initial: InitialShape = typer.Option(InitialShape.table, "--initial", help="Initial shape of the "
                                               "scenario: the smoothed outline (table) or a hemisphere."),
          points: int = typer.Option(41, "--points", help="numerics.points of the scenario written."),
          table_points: int = typer.Option(201, "--table-points", help="Rows of the profile tables."),
          t_end: Optional[str] = typer.Option(None, "--t-end", help="stop.t_end of the scenario (default: the "
                                              "time to advance 3 growth lengths)."),
          name: Optional[str] = typer.Option(None, "--name", help="Scenario name (default <outline>-inferred)."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output directory (default "
                                             "runs/<name>/).")) -> None:
    """Infer the flow coupling and extensibility that a measured steady outline implies."""
    from .analysis.infer import InferenceError, write_inference
    from .analysis.infer import infer as run_inference
    from .analysis.outlines import read_outline
    from .scenario.tables import TableError

    physical = units is UnitSystem.physical
    speed = _quantity(tip_speed, "speed", physical, "--tip-speed")
    p = _quantity(turgor, "stress", physical, "--turgor")
    d = _quantity(wall_thickness, "length", physical, "--wall-thickness")
    s_n = _quantity(growth_length, "length", physical, "--growth-length")
    stop = _quantity(t_end, "time", physical, "--t-end")
    p = p if p is not None else (0.3 if physical else 1.0)
    d = d if d is not None else (0.2 if physical else 0.5)
    if smoothing in ("auto", "gcv"):
        strength = smoothing
    else:
        strength = _quantity(smoothing, "length", physical, "--smoothing")
        if not strength >= 0:
            _fail(f"--smoothing {smoothing}: the smoothing length must be >= 0")
    if points < 9 or points > 2001:
        _fail(f"--points {points}: must lie between 9 and 2001")
    if stop is not None and not stop > 0:
        _fail(f"--t-end {t_end}: must be positive")
    try:
        r, z = read_outline(outline.parent, outline.name)
    except TableError as exc:
        _fail(f"{outline}: {exc}")
    try:
        result = run_inference(r, z, speed, p, d, growth_length=s_n, yield_fraction=yield_fraction,
                               smoothing=strength, points=table_points)
    except InferenceError as exc:
        _fail(f"{outline}: {exc}")
    scenario_name = name or f"{outline.stem}-inferred"
    out_dir = out if out is not None else Path("runs") / scenario_name
    write_inference(result, outline, out_dir, name=scenario_name, units=units.value, initial=initial.value,
                    points=points, t_end=stop)
    fit = result.fit
    typer.echo(f"smoothing length {fit.smoothing_length:.4g} ({fit.method}; lambda {fit.lam:.3g}), "
               f"rms residual {fit.rms_residual:.3g}")
    typer.echo(f"growth zone s_N = {result.growth_length:.5g} ({result.growth_length_source}), "
               f"radius {result.radius:.5g}, pole curvature {result.kappa_s[0]:.5g}")
    typer.echo(f"flow coupling {result.flow_coupling.min():.3g}..{result.flow_coupling.max():.3g}; "
               f"extensibility max {result.extensibility.max():.4g}; yield stress {result.yield_stress:.4g}")
    for key, info in result.clipped.items():
        typer.echo(f"note: {key}: {info['points']} point(s) regularised: {info['why']}")
    for note in result.notes:
        typer.echo(f"note: {note}")
    typer.echo(f"results in {out_dir} (run it with: tipcli run {out_dir / 'scenario.toml'})")


def main() -> None:
    """Console entry point."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
