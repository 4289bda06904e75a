"""The command line: typer options, printing, and one mapping from errors to exit codes.

Each command calls its function of the Python API (``tipcli.api``: the use cases, the same code
a Python caller runs) with ``Messages`` that print its notes and warnings as they come, prints
what it returns, and ends with the exit code of the error it raised (``_ending``). The API finds
each command's module on first use, so ``tipcli --help`` imports none of them.
"""
from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, List, Optional

import typer

from . import api
from .cli_coercion import PlainGroup

EXIT_OK, EXIT_INVALID, EXIT_NUMERICAL, EXIT_OUTPUT, EXIT_INTERRUPTED = (api.EXIT_OK, api.EXIT_INVALID,
                                                                         api.EXIT_NUMERICAL, api.EXIT_OUTPUT,
                                                                         api.EXIT_INTERRUPTED)
app = typer.Typer(cls=PlainGroup, add_completion=True, no_args_is_help=True, pretty_exceptions_enable=False,
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="Simulate tip growth of walled cells (anisotropic-viscoplastic thin shell, "
                       "Dumais et al. 2006).",
                  epilog="Examples:\n\n  tipcli scenarios\n\n  tipcli run fucus\n\n  tipcli check fig9\n\n"
                         "  tipcli sweep fig8-sweep --workers 2\n\n"
                         "Documentation: README.md and docs/ (docs/python.md for the Python API).")


def _examples(*lines: str) -> str:
    """A command's help epilog: a few example command lines."""
    return "Examples:\n\n" + "\n\n".join(f"  {line}" for line in lines)


def _choice(*allowed: str):
    """A callback that accepts one of ``allowed`` and says so in plain words otherwise."""
    def check(value):
        if value is not None and value not in allowed:
            raise typer.BadParameter(f"{value!r} is not one of: {', '.join(allowed)}")
        return value

    return check


def _choices(*allowed: str) -> dict:
    """An option's check of its value (one of ``allowed``, in plain words) and its shell completion."""
    def complete(incomplete: str):
        return [value for value in allowed if value.startswith(incomplete)]

    return {"callback": _choice(*allowed), "autocompletion": complete}


SCENARIO_HELP = "Scenario TOML file, or the name of a shipped scenario (tipcli scenarios lists them)."


def _scenario_file(ctx: typer.Context, value: Optional[Path]) -> Optional[Path]:
    """A SCENARIO argument: the file, or the shipped scenario a bare name (not a file) names."""
    if value is None or ctx.resilient_parsing:  # (shell completion parses a partial command line)
        return value
    with _ending():
        path, note = api.resolve_scenario(value)
    if note is not None:
        _err(f"note: {note}")
    return path


def _complete_scenario(incomplete: str):
    """Shipped scenarios' names (the shell completes file names where none matches)."""
    return [name for name in api.scenario_names() if name.startswith(incomplete)]


def _scenario_argument(help: str = SCENARIO_HELP):
    return typer.Argument(..., metavar="SCENARIO", help=help, callback=_scenario_file,
                          autocompletion=_complete_scenario)


def _set_option():
    return typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP)


def _plugin_option():
    return typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP)


def _trust_option():
    return typer.Option(False, "--trust-plugins", help=TRUST_HELP)


def _show_version(value: bool) -> None:
    if value:
        typer.echo(f"tipcli {api.version()}")
        raise typer.Exit()


@app.callback()
def _main_options(version: bool = typer.Option(False, "--version", "-V", callback=_show_version, is_eager=True,
                                               help="Print the tipcli version and exit.")) -> None:
    """Simulate tip growth of walled cells (anisotropic-viscoplastic thin shell, Dumais et al. 2006)."""


def _err(text: str) -> None:
    typer.echo(text, err=True)


def _messages() -> "api.Messages":
    """A command's notes and warnings on stderr, its running lines on stdout, as they come."""
    return api.Messages(err=_err, out=lambda text: typer.echo(text))


@contextmanager
def _ending() -> Iterator[None]:
    """The one mapping from errors to exit codes: an error of a command (it carries its
    ``exit_code``) is one line ``error: ...`` on stderr and that exit code; Ctrl-C is 130."""
    try:
        yield
    except api.Interrupted as exc:
        _err(str(exc) if exc.plain else f"error: {exc}")
        raise typer.Exit(exc.exit_code)
    except Exception as exc:
        code = getattr(exc, "exit_code", None)
        if not isinstance(exc, api.TipcliError) and not (code and type(exc).__module__.startswith("tipcli.")):
            raise
        _err(f"error: {exc}")
        raise typer.Exit(code)


def _fail(message: str, code: int = EXIT_INVALID) -> None:
    _err(f"error: {message}")
    raise typer.Exit(code)


def _problems(result) -> None:
    """Figures that could not be drawn (the tables are complete): exit 4, after the final lines."""
    if getattr(result, "problems", None):
        folder = result.written if hasattr(result, "written") else result["written"]
        _fail(f"some figures could not be drawn (the tables in {folder} are complete): " + "; ".join(result.problems),
              EXIT_OUTPUT)


def _unit(units: dict, kind: str) -> str:
    """' um' etc. after a number of a physical scenario; '' in nondimensional ones."""
    if units.get("length", "1") == "1":
        return ""
    if kind == "curvature":
        return f" 1/{units['length']}"
    if kind == "extensibility":
        return f" 1/({units['stress']} {units['time']})"
    if kind == "length^3":
        return f" {units['length']}^3"
    return f" {units[kind]}"


def _nondimensional(units: dict) -> str:
    """' (nondimensional)' after a line of numbers of a nondimensional scenario, '' otherwise."""
    return " (nondimensional)" if units.get("length", "1") == "1" else ""


OVERWRITE_HELP = ("Replace an earlier tipcli result in the output folder (default: keep it and write to "
                  "the next free numbered folder beside it).")


PLUGIN_HELP = "A plugin file (.py) that registers profiles or stopping rules (repeatable). It is Python code: it runs."
PROGRESS_HELP = "Progress display: rich on a terminal, plain lines otherwise (auto), or none."
TRUST_HELP = ("Import the plugin files the scenario names in 'plugins' (Python code) to check what they "
              "define. Without it they are read, not run, and what they define is not checked.")


SET_HELP = "Override a scenario value: section.key=value (repeatable)."
BUDGET_HELP = {
    "seconds": "Wall-clock budget in seconds (numerics.max_seconds): past it the run stops with exit 3.",
    "memory": "Memory budget in MiB (numerics.max_memory_mb; default 3/4 of the machine's): past it the run "
              "stops with exit 3.",
}


@app.command(epilog=_examples('tipcli run fucus',
                              'tipcli run fig9 --set wall.flow_coupling.at_end=0.3 --out runs/fig9-0.3',
                              'tipcli run root-hair --set "stop.t_end=10 min" --progress plain',
                              'tipcli run my-cell.toml'))
def run(ctx: typer.Context,
        scenario: Path = _scenario_argument(),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                           help="Output directory (default runs/<name>/)."),
        set_: Optional[List[str]] = _set_option(),
        progress: str = typer.Option("auto", "--progress", metavar="auto|rich|plain|none",
                                     **_choices("auto", "rich", "plain", "none"), help=PROGRESS_HELP),
        no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG figures."),
        plugin: Optional[List[Path]] = _plugin_option(),
        accuracy: Optional[float] = typer.Option(None, "--accuracy", min=1e-12, max=0.1, metavar="ERROR",
                                                 help="Target relative rms curvature error: the run picks its "
                                                      "points (and tolerance) and reports the estimated error."),
        max_tries: int = typer.Option(4, "--max-tries", min=1, max=20, metavar="N",
                                      help="With --accuracy: at most this many resolutions are tried."),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
        max_seconds: Optional[float] = typer.Option(None, "--max-seconds", metavar="SECONDS",
                                                    help=BUDGET_HELP["seconds"]),
        max_memory_mb: Optional[float] = typer.Option(None, "--max-memory-mb", metavar="MB",
                                                      help=BUDGET_HELP["memory"]),
        cross_check: bool = typer.Option(False, "--cross-check", help="Also run the other scheme at a coarse "
                                         "resolution and report how far its tip speed and pole curvature are "
                                         "(a note; a warning beyond 5%)."),
        movie: bool = typer.Option(False, "--movie", help="Also write growth.gif: the outline over time, coloured "
                                   "by the extensibility (growth.mp4 too where ffmpeg is installed)."),
        verbose: bool = typer.Option(False, "--verbose", help="Progress also shows the solver's own work (step, "
                                     "step size, evaluations).")) -> None:
    """Run a scenario and write summary.json, CSV tables and PNG figures."""
    sink = ctx.obj if isinstance(ctx.obj, api.FigureSink) else None
    with _ending():
        result = api.simulate(scenario, set_, progress=progress, out=out or api.DEFAULT, overwrite=overwrite,
                              plots=not no_plots, fields=False, accuracy=accuracy, max_tries=max_tries,
                              cross_check=cross_check, max_seconds=max_seconds, max_memory_mb=max_memory_mb,
                              plugins=plugin or (), figures=sink, messages=_messages(), movie=movie,
                              verbose=verbose)
    _print_run(result)


def _print_run(result) -> None:
    """A run's final lines, then its exit: 3 failed, 130 interrupted, 4 figures missing."""
    target, est = result.accuracy_target, result.estimate_miss
    compressed = result.compression_status()
    outside = f"; {compressed}" if compressed else ""
    if target is not None:  # one final status line, with the accuracy outcome
        typer.echo(f"{result.status}: {result.stop_reason}"
                   + ("" if result.accuracy_miss is None else f"; accuracy target {target:g} not met") + outside)
    elif not result.progress_shown or est or compressed:  # a progress display has said how the run ended, but not this
        value = "unknown" if est is None or est.get("value") is None else f"{est['value']:.2g}"
        typer.echo(f"{result.status}: {result.stop_reason}"
                   + ("" if not est else f"; accuracy {est['stated_accuracy']:g} not met (estimated error {value})")
                   + outside)
    typer.echo(f"results in {result.written}")
    _problems(result)
    if result.status == "failed":
        d, u = result.diagnosis, result.units
        where = "" if d.get("where_s") is None else f" at s = {d['where_s']:.4g}{_unit(u, 'length')}"
        t = f"t = {d.get('time'):.6g}{_unit(u, 'time')}{_nondimensional(u)}"
        if d.get("plugin"):
            _fail(f"plugin error, the run stopped at {t}: {d.get('what')}", EXIT_NUMERICAL)
        _fail(f"the simulation failed numerically: {d.get('what')}{where}, {t}{outside}", EXIT_NUMERICAL)
    if result.status == "interrupted":
        raise typer.Exit(EXIT_INTERRUPTED)


@app.command(epilog=_examples('tipcli check fucus', 'tipcli check my-cell.toml --set numerics.points=81',
                             'tipcli check moving-ring --trust-plugins'))
def check(scenario: Path = _scenario_argument(), set_: Optional[List[str]] = _set_option(),
          plugin: Optional[List[Path]] = _plugin_option(), trust_plugins: bool = _trust_option()) -> None:
    """Validate a scenario without running it (nor the plugin files it names, unless --trust-plugins)."""
    with _ending():
        found = api.check(scenario, set_, plugins=plugin or (), trust_plugins=trust_plugins, messages=_messages())
    work = found.work
    if work is not None:
        steps = f", about {work['steps']:.3g} steps" if work["steps"] is not None else ""
        took = f" (about {work['duration']})" if work["duration"] is not None else ""
        if work["duration"] is not None and work.get("duration_beyond"):
            took = f" (at least {work['duration']}: {work['duration_beyond']})"
        elif work.get("duration_unknown"):
            took = f" ({work['duration_unknown']})"
        typer.echo(f"predicted work: {work['outline_points']} outline points, {work['records']:.3g} recorded times"
                   f"{steps}{took}, {work['memory_mib']:.3g} MiB held, {work['output_mib']:.3g} MiB written")
    if found.cost is not None:
        typer.echo(f"predicted cost: {found.cost}")
    partly = " as far as it can be checked without its plugins" if found.not_checked else ""
    unit = f" {found.time_unit}" if found.time_unit else ""
    typer.echo(f"{scenario}: ok{partly} ({found.name}: {found.shape}, {found.points} points, "
               f"t_end {found.t_end:g}{unit})")
    for note in found.not_checked:
        typer.echo(f"  not checked: {note}")


@app.command(epilog=_examples('tipcli explain pulsatile'))
def explain(scenario: Path = _scenario_argument(), set_: Optional[List[str]] = _set_option(),
            plugin: Optional[List[Path]] = _plugin_option(), trust_plugins: bool = _trust_option()) -> None:
    """Print the per-step pipeline the scenario assembles (plugin files it names are not run unless --trust-plugins)."""
    with _ending():
        ex = api.explain(scenario, set_, plugins=plugin or (), trust_plugins=trust_plugins, messages=_messages())
    typer.echo(f"{ex.name}: {ex.description}".rstrip(": "))
    names = ex.unit_names
    typer.echo(f"units: {ex.units}" + (f" (length {names['length']}, stress {names['stress']}, time "
                                       f"{names['time']}, speed {names['speed']})" if names else ""))
    for i, stage in enumerate(ex.stages, 1):
        typer.echo(f"  {i}. {stage}")
    for note in ex.notes:
        typer.echo(f"  note: {note}")
    unit = f" {ex.time_unit}" if ex.time_unit else ""
    typer.echo(f"stop: t_end = {ex.t_end:g}{unit}; rules: {', '.join(ex.stop_rules) or 'none'}")
    for note in ex.not_checked:
        typer.echo(f"  not checked: {note}")


STEADY_HELP = {
    "tip_speed": "Tip speed for the implied extensibility, a number or a quantity such as '5 um/min' (default: the "
                 "scenario's, else 1).",
    "points": "Grid points of the steady-state iteration (analytic) or of the written profile (full).",
    "mode": "analytic: the normal-growth shape of the flow coupling (Eq. 13); full: the translating shape and tip "
            "speed of the whole model with the scenario's extensibility, flow coupling and yield stress.",
    "collocation": "Chebyshev points of the full solve (default: the scenario's numerics.points, at most 65).",
    "tolerance": "Full mode: the relative tip-speed error to refine to, estimated from a solve at 2N - 1 points "
                 "(default 1e-5; at most 129 points).",
}


@app.command(epilog=_examples('tipcli steady fig9', 'tipcli steady root-hair --tip-speed "5 um/min"',
                              'tipcli steady fig8 --mode full'))
def steady(scenario: Path = _scenario_argument(),
           out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                              help="Output directory (default runs/<name>-steady/)."),
           set_: Optional[List[str]] = _set_option(),
           tip_speed: Optional[str] = typer.Option(None, "--tip-speed", metavar="SPEED", help=STEADY_HELP["tip_speed"]),
           points: int = typer.Option(2001, "--points", metavar="N", help=STEADY_HELP["points"]),
           mode: str = typer.Option("analytic", "--mode", metavar="analytic|full", **_choices("analytic", "full"),
                                    help=STEADY_HELP["mode"]),
           collocation: Optional[int] = typer.Option(None, "--collocation", min=5, max=257, metavar="N",
                                                     help=STEADY_HELP["collocation"]),
           tolerance: Optional[float] = typer.Option(None, "--tolerance", min=1e-12, max=0.1, metavar="REL",
                                                     help=STEADY_HELP["tolerance"]),
           overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
           plugin: Optional[List[Path]] = _plugin_option()) -> None:
    """The steady tip: analytic normal-growth shape (default) or the full model's translating shape."""
    with _ending():
        result = api.steady(scenario, set_, mode=mode, tip_speed=tip_speed, points=points, collocation=collocation,
                            tolerance=tolerance, out=out or api.DEFAULT, overwrite=overwrite, plugins=plugin or (),
                            messages=_messages())
    units = {k: result.scenario.unit(k) for k in ("length", "speed")} if result.scenario.physical else {}
    (_print_full_steady if mode == "full" else _print_analytic_steady)(result, units)
    typer.echo(f"results in {result.written}")
    _problems(result)


def _print_full_steady(result, units: dict) -> None:
    shape, extra = result.shape, result.extra
    typer.echo(f"full steady state: tip speed {result.tip_speed:.8g}{_unit(units, 'speed')}, "
               f"{extra['newton_iterations']} Newton iterations on {extra['collocation_points']} points in "
               f"{1e3 * extra['solve_seconds']:.1f} ms, radius {shape.r[-1]:.5g}{_unit(units, 'length')}, "
               f"pole curvature {shape.kappa_s[0]:.5g}{_unit(units, 'curvature')}")
    est = extra["error_estimate"]
    if est["check_points"] is None:
        _err(f"note: no error estimate: {est['points']} points leave no room for a check at "
             f"{2 * est['points'] - 1} (at most 129)")
    else:
        typer.echo(f"error estimate (from {est['points']} and {est['check_points']} points): tip speed "
                   f"{est['tip_speed']:.2g} relative, curvature {est['curvature']:.2g} of the pole's; "
                   + (f"meets the tolerance {est['tolerance']:g}" if est["met"] else
                      f"does NOT meet the tolerance {est['tolerance']:g} (refinement stops at 129 points)"))
    if "error_vs_analytic" in extra:
        typer.echo(f"error vs the analytic steady state: {extra['error_vs_analytic']:.3g}")


def _print_analytic_steady(result, units: dict) -> None:
    shape = result.shape
    typer.echo(f"steady state: {shape.iterations} iterations, residual {shape.residual:.2g}, "
               f"radius {shape.r[-1]:.5g}{_unit(units, 'length')}, pole curvature "
               f"{shape.kappa_s[0]:.5g}{_unit(units, 'curvature')}, tip speed {result.tip_speed:.8g}"
               f"{_unit(units, 'speed')}")


@app.command(name="accuracy", epilog=_examples('tipcli accuracy steady-convergence --quick',
                                              'tipcli accuracy fucus --t-end 0.5 --target 1e-5'))
def accuracy_command(
        scenario: Path = _scenario_argument(),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                           help="Output directory (default runs/<name>-accuracy/)."),
        set_: Optional[List[str]] = _set_option(),
        quick: bool = typer.Option(False, "--quick", help="A shorter ladder (about a third of the time)."),
        paper_points: Optional[str] = typer.Option(None, "--paper-points", metavar="N,N,...",
                                                   help="Ladder of the paper scheme, e.g. 11,21,41."),
        spectral_points: Optional[str] = typer.Option(None, "--spectral-points", metavar="N,N,...",
                                                      help="Ladder of the spectral scheme, e.g. 7,9,13,17."),
        tolerances: Optional[str] = typer.Option(None, "--tolerances", metavar="TOL,TOL,...",
                                                 help="Tolerances of the spectral scheme, e.g. 1e-4,1e-7."),
        t_end: Optional[str] = typer.Option(None, "--t-end", metavar="TIME", help="End time of every run, a number or "
                                            "a quantity such as '5 min' (default: the scenario's t_end)."),
        target: float = typer.Option(1e-4, "--target", metavar="ERROR", help="Error the verdict is about."),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
        plugin: Optional[List[Path]] = _plugin_option()) -> None:
    """Work-precision study: error against wall time for both schemes (accuracy.csv, accuracy.png)."""
    with _ending():
        st = api.work_precision(scenario, set_, quick=quick, paper_points=paper_points, spectral_points=spectral_points,
                                tolerances=tolerances, t_end=t_end, target=target, out=out or api.DEFAULT,
                                overwrite=overwrite, plugins=plugin or (), messages=_messages())
    typer.echo(f"results in {st.written}")
    _problems(st)



@app.command(name="plugins", epilog=_examples('tipcli plugins', 'tipcli plugins --plugin my_profiles.py'))
def plugins_command(plugin: Optional[List[Path]] = _plugin_option()) -> None:
    """List every registered profile and stopping rule with its source and parameters."""
    from rich.console import Console  # only this command prints a table: tipcli --help imports no rich
    from rich.table import Table

    with _ending():
        found = api.plugin_catalogue(plugin or (), messages=_messages())
    if found.disabled:
        typer.echo(f"{found.disabled}: only the built-ins are listed")
    table = Table(title="tipcli profiles and stopping rules", show_lines=False)
    for col in ("kind", "name", "source", "parameters", "description"):
        table.add_column(col, overflow="fold")
    for row in found.rows:
        params = "\n".join(f"{k}: {v}" for k, v in row["parameters"].items()) or "-"
        table.add_row(row["kind"], row["name"], row["source"], params, row["summary"])
    Console(width=160).print(table)


@app.command(epilog=_examples('tipcli version', 'tipcli --version'))
def version() -> None:
    """Print the tipcli version."""
    typer.echo(api.version())


scenarios_app = typer.Typer(no_args_is_help=False, invoke_without_command=True,
                            context_settings={"help_option_names": ["-h", "--help"]},
                            epilog=_examples("tipcli scenarios", "tipcli scenarios copy fucus",
                                             "tipcli scenarios copy moving-ring my-cells",
                                             "tipcli run fucus"))
app.add_typer(scenarios_app, name="scenarios")


@scenarios_app.callback()
def scenarios(ctx: typer.Context) -> None:
    """List the shipped scenarios: name, the paper's figure, what it shows (tipcli run NAME runs one)."""
    if ctx.invoked_subcommand is not None:
        return
    with _ending():
        shipped = api.shipped_scenarios()
    entries = shipped.entries
    width = max(len(e.name) for e in entries)
    figure = max(len(e.figure) for e in entries)
    typer.echo(f"{'name':<{width}}  {'paper':<{figure}}  what it shows")
    for e in entries:
        typer.echo(f"{e.name:<{width}}  {e.figure:<{figure}}  {e.shows}")
    typer.echo(f"\nRun one with `tipcli run NAME`; `tipcli scenarios copy NAME [DIR]` writes an editable copy "
               f"(and the files it needs). They are in {shipped.folder}.")


@scenarios_app.command(name="copy", epilog=_examples("tipcli scenarios copy fucus",
                                                     "tipcli scenarios copy fit-cell fit-example"))
def scenarios_copy(name: str = typer.Argument(..., metavar="NAME",
                                              help="A shipped scenario (tipcli scenarios lists them).",
                                              autocompletion=_complete_scenario),
                   folder: Path = typer.Argument(Path("."), metavar="DIR", help="Folder to write the copy into "
                                                 "(made if needed; default: the working directory).")) -> None:
    """Write an editable copy of a shipped scenario, and the files it needs, into DIR (nothing that exists is replaced)."""  # noqa: E501 - typer shows a docstring's line breaks in the list of commands
    with _ending():
        written = api.copy_scenario(name, folder)
    typer.echo(f"{written[0]}" + (f" and {len(written) - 1} file(s) it needs" if len(written) > 1 else ""))
    typer.echo(f"run it with: tipcli run {written[0]}")


SWEEP_HELP = {
    "scenario": "Scenario TOML file, or the name of a shipped scenario (its sweep table gives the axes when no "
                "axis option is given).",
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


@app.command(epilog=_examples('tipcli sweep fig8-sweep --workers 2',
                              'tipcli sweep fig8 --grid wall.extensibility.center=0,0.2,0.35 --out runs/fig8-grid',
                              'tipcli sweep fig8-sweep --resume'))
def sweep(scenario: Path = _scenario_argument(SWEEP_HELP["scenario"]),
          out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help=SWEEP_HELP["out"]),
          grid: Optional[List[str]] = typer.Option(None, "--grid", metavar="K=v1,v2,...", help=SWEEP_HELP["grid"]),
          zip_: Optional[List[str]] = typer.Option(None, "--zip", metavar="K=v1,v2,...", help=SWEEP_HELP["zip"]),
          random: Optional[int] = typer.Option(None, "--random", metavar="N", help=SWEEP_HELP["random"]),
          seed: Optional[int] = typer.Option(None, "--seed", metavar="SEED", help=SWEEP_HELP["seed"]),
          range_: Optional[List[str]] = typer.Option(None, "--range", metavar="K=lo:hi", help=SWEEP_HELP["range"]),
          set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SWEEP_HELP["set"]),
          workers: Optional[int] = typer.Option(None, "--workers", "-j", metavar="N", help=SWEEP_HELP["workers"]),
          executor: Optional[str] = typer.Option(None, "--executor", metavar="local|dask", **_choices("local", "dask"),
                                                 help=SWEEP_HELP["executor"]),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", help=SWEEP_HELP["scheduler"]),
          resume: bool = typer.Option(False, "--resume", help="Skip members whose results are complete."),
          overwrite: bool = typer.Option(False, "--overwrite", help="Rerun every member into an existing sweep "
                                         "folder (default: a new numbered folder beside it)."),
          fail_fast: bool = typer.Option(False, "--fail-fast", help="Cancel the members not started once one fails."),
          progress: str = typer.Option("auto", "--progress", metavar="auto|rich|plain|none",
                                       **_choices("auto", "rich", "plain", "none"), help=PROGRESS_HELP),
          member_figures: bool = typer.Option(False, "--member-figures", help="Draw each member's PNG figures too "
                                              "(default: members write their tables; member_figures = true "
                                              "in the scenario's sweep table asks for them as well)."),
          no_plots: bool = typer.Option(False, "--no-plots", help="No PNG figures in the members (overrides "
                                        "member_figures = true)."),
          no_gallery: bool = typer.Option(False, "--no-gallery", help="Skip DIR/gallery.png."),
          plugin: Optional[List[Path]] = _plugin_option()) -> None:
    """Run a parameter sweep in parallel: summary.csv, gallery.png and one run directory per member."""
    with _ending():
        outcome = api.parameter_sweep(scenario, grid=grid or [], zipped=zip_ or [], ranges=range_ or [],
                                      samples=random, seed=seed, overrides=set_ or [], out=out, workers=workers,
                                      executor=executor, scheduler=scheduler, resume=resume, fail_fast=fail_fast,
                                      overwrite=overwrite,
                                      plots=False if no_plots else (True if member_figures else None),
                                      gallery=not no_gallery, progress=progress, plugins=plugin or (),
                                      messages=_messages())
    if outcome.exit_code:
        raise typer.Exit(outcome.exit_code)


@app.command(epilog=_examples('tipcli movie runs/fucus', 'tipcli movie runs/root-hair --out talks/'))
def movie(run_dir: Path = typer.Argument(..., metavar="RUN_DIR", help="A run folder tipcli wrote (tipcli run)."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                             help="Folder for growth.gif (default: RUN_DIR).")) -> None:
    """Write growth.gif of a run already written: the outline over time, coloured by the extensibility."""
    with _ending():
        path = api.movie(run_dir, out=out)
    typer.echo(f"movie in {path}")


@app.command(epilog=_examples('tipcli anisotropy runs/fig9 runs/nitella --out runs/fig11',
                              'tipcli anisotropy runs/root-hair --observed cells.csv'))
def anisotropy(run_dirs: List[Path] = typer.Argument(..., metavar="RUN_DIR", help="Run directories "
                                                     "(each with the profile.csv of a finished run)."),
               observed: Optional[Path] = typer.Option(None, "--observed", metavar="CELLS.csv",
                                                       help="Observed cells: CSV with "
                                                       "columns name,S,A, drawn as labelled points."),
               out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                                  help="Output folder for anisotropy.png, "
                                                  "anisotropy.csv and summary.json (default runs/anisotropy/)."),
               overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Fig. 11: stress anisotropy S against strain-rate anisotropy A along each run's meridian."""
    with _ending():
        report = api.anisotropy(run_dirs, observed, out=out, overwrite=overwrite, messages=_messages())
    for run_info in report["runs"]:
        outside = run_info["points"] - run_info["transverse"]
        typer.echo(f"{run_info['label']}: {run_info['points']} growing points ({run_info['skipped']} skipped), "
                   f"{outside} outside the transversely isotropic wedge (0 <= nu < 1)")
    for o in report["observed"]:
        typer.echo(f"observed {o['name']}: S = {o['S']:.4g}, A = {o['A']:.4g}: {o['region']}")
    typer.echo(f"figure in {report['png']}, curves in {report['csv']}")
    if report["problems"]:
        _fail(f"some figures could not be drawn (the tables in {report['written']} are complete): "
              + "; ".join(report["problems"]), EXIT_OUTPUT)


@app.command(epilog=_examples('tipcli paper --quick', 'tipcli paper --figure 8 --figure 10C --out runs/paper-8',
                             'tipcli paper --out runs/paper --overwrite'))
def paper(figure: Optional[List[str]] = typer.Option(None, "--figure", "-f", metavar="ID",
                                                     help="A figure to make (repeatable): 5, 6, 7, 8, 9, 10A..10E "
                                                          "(10 for all five) or 11 (default: every figure)."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output folder for index.md, "
                                             "paper.json and each figure's PNG and CSV tables (default runs/paper/)."),
          quick: bool = typer.Option(False, "--quick", help="Fewer points and a looser solver tolerance: the whole "
                                                            "paper in about a minute."),
          observed: Optional[Path] = typer.Option(None, "--observed", metavar="CELLS.csv", help="Observed cells for "
                                                  "Fig. 11: CSV with columns name,S,A (default: the illustrative "
                                                  "example shipped as scenarios/observed/fig11-illustrative.csv)."),
          overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Every figure of Dumais et al. (2006) from the shipped scenarios, each beside what the paper says it shows, the numbers that check it and whether the claim holds (DIR/index.md)."""  # noqa: E501 - typer shows a docstring's line breaks in the list of commands
    with _ending():
        made = api.paper(figure, out=out, quick=quick, observed=observed, overwrite=overwrite, messages=_messages())
    held, figures = made.held, made.figures
    typer.echo(f"{len(held)} of {len(figures)} figures hold every claim checked"
               + ("" if len(held) == len(figures) else ": not " + ", ".join(f"Fig. {f.id}" for f in figures
                                                                            if not f.holds)))
    typer.echo(f"results in {made.written} (read {made.written / 'index.md'})")
    for f in figures:
        if f.error:
            _err(f"error: Fig. {f.id} could not be made: {f.error}")
    if made.exit_code:
        raise typer.Exit(made.exit_code)


@app.command(epilog=_examples('tipcli infer my-tip.csv --tip-speed "1.5 um/min" --turgor "0.3 MPa"',
                              'tipcli infer outline.csv --tip-speed 1 --units nondimensional --out runs/my-tip'))
def infer(outline: Path = typer.Argument(..., metavar="OUTLINE.csv",
                                         help="Measured steady outline: CSV with columns r,z, pole first."),
          tip_speed: str = typer.Option(..., "--tip-speed", metavar="SPEED",
                                        help="Steady tip speed U (number, or e.g. '1 um/min')."),
          turgor: Optional[str] = typer.Option(None, "--turgor", metavar="STRESS",
                                               help="Turgor P (default 0.3 MPa; 1 nondimensional)."),
          wall_thickness: Optional[str] = typer.Option(None, "--wall-thickness", metavar="LENGTH",
                                                       help="Wall thickness delta "
                                                       "(default 0.2 um; 0.5 nondimensional)."),
          growth_length: Optional[str] = typer.Option(None, "--growth-length", metavar="LENGTH",
                                                      help="Growth zone arc length s_N "
                                                      "(default: where the fitted outline comes within 0.25 deg "
                                                      "of parallel to the axis)."),
          yield_fraction: float = typer.Option(0.5, "--yield-fraction", metavar="F",
                                               help="Yield stress as a fraction of the "
                                               "smallest effective stress on the growth zone, 0 <= F < 1."),
          smoothing: str = typer.Option("auto", "--smoothing", metavar="auto|gcv|LENGTH",
                                        help="Smoothing length of the spline fit (length "
                                        "units), 'gcv', or 'auto' (GCV, then more smoothing until the curvature "
                                        "noise is at most 1% of 1/R)."),
          units: str = typer.Option("um-MPa-min", "--units", metavar="um-MPa-min|nondimensional",
                                    **_choices("um-MPa-min", "nondimensional"), help="Units of the outline, the "
                                           "options and the scenario written."),
          initial: str = typer.Option("table", "--initial", metavar="table|hemisphere",
                                      **_choices("table", "hemisphere"), help="Initial shape of the "
                                               "scenario: the smoothed outline (table) or a hemisphere."),
          points: int = typer.Option(41, "--points", metavar="N", help="numerics.points of the scenario written."),
          table_points: int = typer.Option(201, "--table-points", metavar="N", help="Rows of the profile tables."),
          t_end: Optional[str] = typer.Option(None, "--t-end", help="stop.t_end of the scenario (default: the "
                                              "time to advance 3 growth lengths)."),
          name: Optional[str] = typer.Option(None, "--name", metavar="NAME",
                                             help="Scenario name (default <outline>-inferred)."),
          time: Optional[str] = typer.Option(None, "--time", metavar="T", help="For an outline file with a t column "
                                             "(a run's outline.csv): the time of the outline to use."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default "
                                             "runs/<name>/)."),
          overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Infer the flow coupling and extensibility that a measured steady outline implies."""
    with _ending():
        result = api.infer(outline, tip_speed, turgor=turgor, wall_thickness=wall_thickness,
                           growth_length=growth_length, yield_fraction=yield_fraction, smoothing=smoothing, units=units,
                           initial=initial, points=points, table_points=table_points, t_end=t_end, name=name,
                           time=time, out=out or api.DEFAULT, overwrite=overwrite, messages=_messages())
    fit, u = result.fit, result.units
    nd = _nondimensional(u)
    typer.echo(f"smoothing length {fit.smoothing_length:.4g}{_unit(u, 'length')} ({fit.method}; lambda "
               f"{fit.lam:.3g}{_unit(u, 'length^3')}), rms residual {fit.rms_residual:.3g}{_unit(u, 'length')}{nd}")
    typer.echo(f"growth zone s_N = {result.growth_length:.5g}{_unit(u, 'length')} ({result.growth_length_source}), "
               f"radius {result.radius:.5g}{_unit(u, 'length')}, pole curvature "
               f"{result.kappa_s[0]:.5g}{_unit(u, 'curvature')}{nd}")
    typer.echo(f"steady translation at tip speed {result.tip_speed:.5g}{_unit(u, 'speed')}, turgor "
               f"{result.turgor:.4g}{_unit(u, 'stress')}, wall thickness "
               f"{result.thickness:.4g}{_unit(u, 'length')}{nd}")
    typer.echo(f"flow coupling {result.flow_coupling.min():.3g}..{result.flow_coupling.max():.3g}; "
               f"extensibility max {result.extensibility.max():.4g}{_unit(u, 'extensibility')}; yield stress "
               f"{result.yield_stress:.4g}{_unit(u, 'stress')}{nd}")
    for key, info in result.clipped.items():
        typer.echo(f"note: {key}: {info['points']} point(s) regularised: {info['why']}")
    for note in result.notes:
        typer.echo(f"note: {note}")
    typer.echo(f"results in {result.written} (run it with: tipcli run {result.written / 'scenario.toml'})")
    _problems(result)


FIT_HELP = {
    "data": "Observed outlines: CSV with columns t,r,z (optional sigma), pole first at each time, in the "
            "scenario's units (see docs/fitting.md).",
    "free": "A free scenario key and its bounds, KEY=LOW:HIGH in the scenario's units (repeatable); the start "
            "is the scenario's own value.",
    "tip_speed": "Observed tip speeds: CSV with columns t,speed (optional sigma).",
    "align": "shift: each observed outline may slide along the axis (its best shift is fitted per time); "
             "none: the observed z is in the scenario's frame.",
    "sigma": "Uncertainty of an outline point (length; default: estimated from the residuals).",
    "speed_sigma": "Uncertainty of a tip speed (speed; default: estimated from the residuals).",
    "starts": "Fits from N starts: the scenario's values and N-1 points spread inside the bounds.",
}


@app.command(epilog=_examples('tipcli scenarios copy fit-cell fit', 'cd fit',
                              'tipcli fit cell.toml --data obs.csv --free wall.extensibility.width=0.2:1 '
                              '--free wall.flow_coupling=0.1:0.9',
                              'tipcli fit cell.toml --data obs.csv --tip-speed speeds.csv --free cell.turgor=0.1:1 '
                              '--starts 4 --workers 2'))
def fit(ctx: typer.Context,
        scenario: Path = _scenario_argument("Scenario TOML file (the model), or the name of a shipped scenario."),
        data: Path = typer.Option(..., "--data", metavar="OBS.csv", help=FIT_HELP["data"]),
        free: List[str] = typer.Option(..., "--free", metavar="KEY=LOW:HIGH", help=FIT_HELP["free"]),
        tip_speed: Optional[Path] = typer.Option(None, "--tip-speed", metavar="SPEEDS.csv", help=FIT_HELP["tip_speed"]),
        align: str = typer.Option("shift", "--align", metavar="shift|none", **_choices("shift", "none"),
                                  help=FIT_HELP["align"]),
        sigma: Optional[str] = typer.Option(None, "--sigma", metavar="LENGTH", help=FIT_HELP["sigma"]),
        speed_sigma: Optional[str] = typer.Option(None, "--speed-sigma", metavar="SPEED", help=FIT_HELP["speed_sigma"]),
        starts: int = typer.Option(1, "--starts", metavar="N", help=FIT_HELP["starts"]),
        seed: int = typer.Option(0, "--seed", metavar="SEED", help="Seed of the extra starts."),
        workers: Optional[int] = typer.Option(None, "--workers", "-j", metavar="N", help="Starts run at once, with "
                                              "--starts (default: the CPU cores; for --scheduler, its workers)."),
        executor: Optional[str] = typer.Option(None, "--executor", metavar="local|dask", **_choices("local", "dask"),
                                               help=SWEEP_HELP["executor"]),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", help=SWEEP_HELP["scheduler"]),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR",
                                           help="Output directory (default runs/<name>-fit/)."),
        set_: Optional[List[str]] = _set_option(),
        progress: str = typer.Option("auto", "--progress", metavar="auto|plain|none",
                                     **_choices("auto", "rich", "plain", "none"),
                                     help="Progress: one line per iteration on stderr (auto, plain), or none."),
        no_plots: bool = typer.Option(False, "--no-plots", help="Skip fit.png."),
        plugin: Optional[List[Path]] = _plugin_option(),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Fit scenario values to observed outlines at several times (and tip speeds), with error bars."""
    with _ending():
        result = api.fit(scenario, data, free, overrides=set_ or [], tip_speeds=tip_speed, align=align, starts=starts,
                         seed=seed, workers=workers, executor=executor, scheduler=scheduler, sigma=sigma,
                         speed_sigma=speed_sigma, out=out or api.DEFAULT, overwrite=overwrite, plots=not no_plots,
                         progress=progress, plugins=plugin or (), messages=_messages(),
                         figures=ctx.obj if isinstance(ctx.obj, api.FigureSink) else None)
    _print_fit(result)
    typer.echo(f"results in {result.written} (run the fitted scenario with: tipcli run "
               f"{result.written / 'scenario.toml'})")
    _problems(result)


def _print_fit(result) -> None:
    scenario = result.scenario
    for text in result.estimate_texts().values():
        typer.echo(text)
    summary = result.summary()["misfit"]
    length = scenario.unit("length")
    length = "" if length == "1" else f" {length}"
    typer.echo(f"rms distance {summary['rms_distance']:.4g}{length}, {result.runs} runs, {result.seconds:.1f} s")
    stages = result.best.get("stages") or []
    if len(stages) > 1:
        typer.echo("stages: " + "; ".join(f"{st['stage']}. {st['weights']}: {st['iterations']} iterations, "
                                          f"{st['runs']} runs, misfit {st['cost']:.4g}" for st in stages))
    for text in result.statements:
        typer.echo(f"note: {text}")


OUTLINE_HELP = {
    "images": "Micrographs in time order: PNG or TIFF files (a multi-page TIFF is a stack of frames), or a folder "
              "of them (taken in numeric order of their names). None with --contour.",
    "pixel_size": "Length of one pixel, e.g. '0.1 um' (a plain number: in um, or nondimensional with --units). "
                  "With --contour: needed when its x, y are in pixels.",
    "interval": "Time between frames with its unit, e.g. '10 s' (needed for more than one frame; a plain number "
                "only with --units nondimensional).",
    "start": "Time of the first frame with its unit (default 0), e.g. '2 min': the frames' times in the scenario to "
             "fit (a plain number only with --units nondimensional).",
    "contrast": "What the images show: a wall line brighter or darker than the background (bright-wall, "
                "dark-wall), or a filled cell brighter or darker than it (bright-cell, dark-cell); auto decides "
                "from each image and says which and why.",
    "contour": "Read outlines traced elsewhere instead of images: a CSV or text table with x and y columns (pixels, "
               "or a length unit in the header: 'x (um)'), optionally a frame or time column for a series; or an "
               "ImageJ/Fiji ROI file (.roi, or a .zip of them: needs the roifile package).",
    "tip": "The image direction the tip points (default auto: away from where the cell leaves the image, else "
           "the narrower end).",
    "spacing": "Pixels between the outline points written.",
    "depth": "Write the outline down to this depth below the pole (a length; default: as far as the wall is seen).",
    "invert": "The wall is darker than the background (bright field): the same as --contrast dark-wall.",
    "strict": "Refuse the whole series (exit 2, nothing written) when any frame is refused.",
}


@app.command(epilog=_examples('tipcli outline micrographs/ --pixel-size 0.1um --interval 10s',
                              'tipcli outline stack.tif --pixel-size "0.16 um" --interval "30 s" --start "2 min" '
                              '--out runs/cell-1',
                              'tipcli scenarios copy fit-cell fit',
                              'tipcli outline fit/micrographs --units nondimensional --pixel-size 0.04 --interval 0.05 '
                              '--start 0.05',
                              'tipcli outline --contour tip-xy.csv --pixel-size 0.1um --interval 10s'))
def outline(images: Optional[List[Path]] = typer.Argument(None, metavar="IMAGES", help=OUTLINE_HELP["images"]),
            pixel_size: Optional[str] = typer.Option(None, "--pixel-size", metavar="LENGTH",
                                                     help=OUTLINE_HELP["pixel_size"]),
            interval: Optional[str] = typer.Option(None, "--interval", metavar="TIME", help=OUTLINE_HELP["interval"]),
            start: Optional[str] = typer.Option(None, "--start", metavar="TIME", help=OUTLINE_HELP["start"]),
            units: str = typer.Option("um-MPa-min", "--units", metavar="um-MPa-min|nondimensional",
                                      **_choices("um-MPa-min", "nondimensional"),
                                      help="Units of the options and of the outlines written (those of the "
                                           "scenario to fit)."),
            tip: str = typer.Option("auto", "--tip", metavar="auto|up|down|left|right",
                                    **_choices("auto", "up", "down", "left", "right"), help=OUTLINE_HELP["tip"]),
            spacing: float = typer.Option(2.0, "--spacing", metavar="PIXELS", help=OUTLINE_HELP["spacing"]),
            depth: Optional[str] = typer.Option(None, "--depth", metavar="LENGTH", help=OUTLINE_HELP["depth"]),
            invert: bool = typer.Option(False, "--invert", help=OUTLINE_HELP["invert"]),
            contrast: str = typer.Option("auto", "--contrast",
                                         metavar="auto|bright-wall|dark-wall|bright-cell|dark-cell",
                                         **_choices("auto", "bright-wall", "dark-wall", "bright-cell", "dark-cell"),
                                         help=OUTLINE_HELP["contrast"]),
            contour: Optional[Path] = typer.Option(None, "--contour", metavar="FILE", help=OUTLINE_HELP["contour"]),
            strict: bool = typer.Option(False, "--strict", help=OUTLINE_HELP["strict"]),
            no_overlays: bool = typer.Option(False, "--no-overlays", help="Skip the overlay PNG of each frame."),
            out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output folder for obs.csv, "
                                               "speeds.csv, frames.csv, summary.json and overlays/ (default "
                                               "runs/<name>-outline/)."),
            overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Meridian outlines (r, z from the pole, both sides averaged) and tip speeds from a time series of micrographs (a wall line or a filled cell, found automatically) or of contours traced elsewhere, in the format fit and infer read; an overlay PNG per frame for checking by eye."""  # noqa: E501 - typer shows a docstring's line breaks in the list of commands
    with _ending():
        series = api.outline(images or [], pixel_size=pixel_size, interval=interval, start=start, units=units, tip=tip,
                             spacing=spacing, depth=depth, invert=invert, contrast=contrast, contour=contour,
                             strict=strict, overlays=not no_overlays, out=out or api.DEFAULT, overwrite=overwrite,
                             messages=_messages())
    refused = [f for f in series.frames if f.refused]
    L = "" if series.unit("length") == "1" else f" {series.unit('length')}"
    radii = [f.outline.radius * series.settings.pixel_size for f in series.measured]
    typer.echo(f"{len(series.measured)} of {len(series.frames)} frames measured"
               + (f" ({len(refused)} refused)" if refused else "")
               + (f"; radius {min(radii):.4g}..{max(radii):.4g}{L}" if len(radii) > 1
                  else f"; radius {radii[0]:.4g}{L}")
               + (f"; {len(series.speeds)} tip speeds" if series.speeds else ""))
    out_dir = series.written
    speeds = f" --tip-speed {out_dir / 'speeds.csv'}" if series.speeds else ""
    typer.echo(f"outlines in {out_dir / 'obs.csv'} (fit them with: tipcli fit SCENARIO --data {out_dir / 'obs.csv'}"
               f"{speeds} --free KEY=LOW:HIGH)")
    _problems(series)


def main(figures: Optional["api.FigureSink"] = None) -> None:
    """The command line (``launch.main`` is the console entry point; ``figures``: its figure sink,
    else one made here from the environment).

    A run's linear algebra is small dense systems, which a multi-threaded BLAS only slows down
    (3 to 17 times the CPU at 161 points); parallelism comes from sweeps. So the command line
    runs NumPy with one BLAS thread unless the environment already says otherwise.
    """
    api.one_blas_thread_unless_set()
    api.handle_interrupts()  # SIGTERM like Ctrl-C: a run stops and writes its last valid state
    sink = figures if figures is not None else api.FigureSink.from_environment()
    try:
        app(obj=sink)
    except KeyboardInterrupt:
        api.ignore_further_interrupts()
        _err("interrupted")
        sys.exit(EXIT_INTERRUPTED)
    except SystemExit as exc:  # a command that said it was interrupted: the process ends with 130
        if exc.code == EXIT_INTERRUPTED:
            api.ignore_further_interrupts()
        raise
    finally:
        if figures is None:
            sink.close()


if __name__ == "__main__":  # pragma: no cover
    main()
