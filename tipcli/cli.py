"""The command line: a thin layer over the scenario, run and output layers.

Heavy modules (numpy's users, scipy, matplotlib) are imported inside the commands so that
``tipcli --help`` starts quickly.
"""
from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, List, Optional

import typer

from .cli_coercion import PlainGroup

EXIT_OK, EXIT_INVALID, EXIT_NUMERICAL, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 2, 3, 4, 130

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
    from .shipped import ShippedError, scenario_path

    try:
        path = scenario_path(value)
    except ShippedError as exc:
        _fail(str(exc))
    own = Path(f"{value}.toml")
    if path != value and own.is_file():  # a copy here of the same name is not what runs
        typer.echo(f"note: {value} is the shipped scenario ({path}); to use {own} give its file name: {own}", err=True)
    return path


def _complete_scenario(incomplete: str):
    """Shipped scenarios' names (the shell completes file names where none matches)."""
    from .shipped import ShippedError, names

    try:
        return [name for name in names() if name.startswith(incomplete)]
    except ShippedError:
        return []


def _scenario_argument(help: str = SCENARIO_HELP):
    return typer.Argument(..., metavar="SCENARIO", help=help, callback=_scenario_file,
                          autocompletion=_complete_scenario)


def _show_version(value: bool) -> None:
    if value:
        from ._version import __version__

        typer.echo(f"tipcli {__version__}")
        raise typer.Exit()


@app.callback()
def _main_options(version: bool = typer.Option(False, "--version", "-V", callback=_show_version, is_eager=True,
                                               help="Print the tipcli version and exit.")) -> None:
    """Simulate tip growth of walled cells (anisotropic-viscoplastic thin shell, Dumais et al. 2006)."""


def _fail(message: str, code: int = EXIT_INVALID) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _interrupted(during: str, exc: Optional[BaseException] = None) -> None:
    """Ctrl-C outside a run's stepping loop: one line (naming the plugin code that was running), exit 130."""
    from .plugin_failures import running

    busy = running(exc)
    _fail(f"interrupted while {during}" + (f" ({busy} was running)" if busy else ""), 130)


def _load_plugins(plugin_files: Optional[List[Path]]) -> None:
    """Installed plugins (warn when broken) and --plugin files (error when broken)."""
    import warnings

    from .plugins import PluginError, load_file, load_installed

    try:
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
    except KeyboardInterrupt as exc:
        _interrupted("loading plugins", exc)


def _predicted_cost(sc, built, show: bool):
    """The run's predicted cost (its scheme's cost model, ``tipcli/cost.py``); printed with ``show``;
    exit 2 with the prediction when the run would take too long for no budget given."""
    from .cost import predict_cost, refusal
    from .errors import ScenarioError

    try:
        cost = predict_cost(sc, built)
    except KeyboardInterrupt as exc:
        _interrupted("predicting the run's cost", exc)
    if cost is not None and show:
        typer.echo(f"predicted cost: {cost.describe()}")
    why = refusal(sc, cost)
    if why is not None:
        _fail(str(ScenarioError(sc.file, "numerics.points", why)))
    return cost


def _load(scenario: Path, overrides: Optional[List[str]], plugin_files: Optional[List[Path]] = None,
          build: bool = True, trust_plugins: bool = True):
    """The scenario (and, with ``build``, the assembled run); exit 2 with one message when invalid."""
    from .scenario import ScenarioError, load_scenario
    from .scenario.build import build as assemble

    from .plugin_failures import SlowPluginNote

    _load_plugins(plugin_files)
    sc = None
    try:
        with SlowPluginNote(lambda text: typer.echo(text, err=True)):
            sc = load_scenario(scenario, overrides or [], trust_plugins=trust_plugins)
            built = assemble(sc) if build else None
    except ScenarioError as exc:
        if sc is not None and any(n.startswith("profile ") for n in sc.unloaded_plugins):  # a stand-in's values?
            _fail(f"{exc} (checked without the scenario's plugin files, whose profiles stand in with the value 0: "
                  "pass --trust-plugins to check with them)")
        _fail(str(exc))
    except KeyboardInterrupt as exc:
        _interrupted(f"loading {scenario}", exc)
    from .scenario.ranges import range_warnings

    warnings = range_warnings(sc)
    for text in warnings:
        typer.echo(f"warning: {sc.file}: {text}", err=True)
    if built is not None:
        built.notes.extend(f"warning: {text}" for text in warnings)
        sc = built.scenario  # what runs (build leaves the loaded scenario as it is)
    return sc, built


OVERWRITE_HELP = ("Replace an earlier tipcli result in the output folder (default: keep it and write to "
                  "the next free numbered folder beside it).")


@contextmanager
def _output(out: Optional[Path], default: Path, kind: str, overwrite: bool) -> Iterator:
    """Claim the output folder before any work is done (exit 2 when it is refused); the claim is
    undone when nothing gets written. See tipcli.output.folders for the policy."""
    from .output.folders import OutputError, claim

    try:
        folder = claim(out if out is not None else default, kind, overwrite=overwrite)
    except OutputError as exc:
        _fail(str(exc))
    try:
        yield folder
    finally:
        folder.abandon()


def _written(folder, write) -> Path:
    """Call ``write(folder)``; a failure while writing exits 4 with one message. Figures that
    failed are reported (the tables are kept) and also exit 4, after the final lines."""
    from .output.folders import OutputWriteError

    try:
        write(folder)
    except OutputWriteError as exc:
        _fail(f"{exc}; nothing was written", EXIT_OUTPUT)
    for note in folder.notes:
        typer.echo(f"note: {note}", err=True)
    return folder.path


def _report_problems(folder) -> None:
    if folder.problems:
        typer.echo(f"error: some figures could not be drawn (the tables in {folder.path} are complete): "
                   + "; ".join(folder.problems), err=True)
        raise typer.Exit(EXIT_OUTPUT)


PLUGIN_HELP = "A plugin file (.py) that registers profiles or stopping rules (repeatable). It is Python code: it runs."
TRUST_HELP = ("Import the plugin files the scenario names in 'plugins' (Python code) to check what they "
              "define. Without it they are read, not run, and what they define is not checked.")


SET_HELP = "Override a scenario value: section.key=value (repeatable)."
BUDGET_HELP = {
    "seconds": "Wall-clock budget in seconds (numerics.max_seconds): past it the run stops with exit 3.",
    "memory": "Memory budget in MiB (numerics.max_memory_mb; default 3/4 of the machine's): past it the run "
              "stops with exit 3.",
}


def _budget_sets(max_seconds: Optional[float], max_memory_mb: Optional[float]) -> List[str]:
    """The budget options as --set overrides (validated with the scenario)."""
    out = []
    if max_seconds is not None:
        out.append(f"numerics.max_seconds={max_seconds!r}")
    if max_memory_mb is not None:
        out.append(f"numerics.max_memory_mb={max_memory_mb!r}")
    return out


def _echo_notes(built) -> None:
    """The notes that qualify the answer (model limits, predicted work) go to stderr too."""
    for note in getattr(built, "cautions", []):
        typer.echo(f"note: {note}", err=True)


@app.command(epilog=_examples('tipcli run fucus', 'tipcli run fig9 --set wall.flow_coupling.at_end=0.3 --out runs/fig9-0.3', 'tipcli run root-hair --set "stop.t_end=10 min" --progress plain', 'tipcli run my-cell.toml'))
def run(scenario: Path = _scenario_argument(),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default runs/<name>/)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
        progress: str = typer.Option("auto", "--progress", metavar="auto|rich|plain|none", **_choices("auto", "rich", "plain", "none"), help="Progress display: rich on a terminal, plain lines otherwise (auto), or none."),
        no_plots: bool = typer.Option(False, "--no-plots", help="Skip the PNG figures."),
        plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP),
        accuracy: Optional[float] = typer.Option(None, "--accuracy", min=1e-12, max=0.1, metavar="ERROR",
                                                 help="Target relative rms curvature error: the run picks its "
                                                      "points (and tolerance) and reports the estimated error."),
        max_tries: int = typer.Option(4, "--max-tries", min=1, max=20, metavar="N",
                                      help="With --accuracy: at most this many resolutions are tried."),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
        max_seconds: Optional[float] = typer.Option(None, "--max-seconds", metavar="SECONDS", help=BUDGET_HELP["seconds"]),
        max_memory_mb: Optional[float] = typer.Option(None, "--max-memory-mb", metavar="MB", help=BUDGET_HELP["memory"]),
        cross_check: bool = typer.Option(False, "--cross-check", help="Also run the other scheme at a coarse "
                                         "resolution and report how far its tip speed and pole curvature are "
                                         "(a note; a warning beyond 5%).")) -> None:
    """Run a scenario and write summary.json, CSV tables and PNG figures."""
    figures = _figure_process(no_plots)
    try:
        _run_command(scenario, out, set_, progress, no_plots, plugin, accuracy, overwrite, max_seconds,
                     max_memory_mb, cross_check, max_tries, figures)
    finally:
        if figures is not None:
            figures.close()


# The console entry point (``main``) lets ``run`` draw its figures in a second process that imports
# matplotlib while the run computes (tipcli/output/figure_process.py); ``launch.main`` forks it
# before this module is imported ("early"). In-process callers (tests, the API) draw them in the
# process itself.
FIGURE_PROCESS = {"enabled": False, "early": None}


def _figure_process(no_plots: bool):
    early, FIGURE_PROCESS["early"] = FIGURE_PROCESS["early"], None
    if no_plots or not FIGURE_PROCESS["enabled"]:
        if early is not None:
            early.close()
        return None
    if early is not None:
        return early
    from .output import figure_process

    return figure_process.FigureProcesses() if figure_process.available() else None


def _run_command(scenario, out, set_, progress, no_plots, plugin, accuracy, overwrite, max_seconds, max_memory_mb,
                 cross_check, max_tries, figures) -> None:
    budget_sets = _budget_sets(max_seconds, max_memory_mb)
    set_ = [*(set_ or []), *budget_sets]
    sc, built = _load(scenario, set_, plugin)
    _predicted_cost(sc, built, show=False)
    target = accuracy if accuracy is not None else sc.numerics.accuracy
    if target is not None:  # an unreachable request is refused before anything runs or is written
        from .accuracy import reachable

        why = reachable(sc.numerics.scheme, target)
        if why is not None:
            _fail(f"accuracy {target:g} cannot be reached: {why}")
    _echo_notes(built)
    with _output(out, Path("runs") / sc.name, "run", overwrite) as folder:
        _run(scenario, set_, sc, built, folder, progress, no_plots, accuracy, cross_check, max_tries, figures)


def _run(scenario, set_, sc, built, folder, progress, no_plots, accuracy, cross_check=False, max_tries=4,
         figures=None) -> None:
    from .output.writer import write_run_folder
    from .progress import make_progress
    from .run import simulate

    cb = make_progress(progress)
    target = accuracy if accuracy is not None else sc.numerics.accuracy
    if target is not None:
        from .accuracy import AccuracyError, run_to_accuracy
        from .scenario import ScenarioError

        try:
            main = run_to_accuracy(scenario, set_ or [], target, sc.numerics.scheme, callbacks=(cb,) if cb else (),
                                   log=lambda m: typer.echo(m, err=True), max_attempts=max_tries)
        except (AccuracyError, ScenarioError) as exc:
            _fail(str(exc))
        built, result = main.built, main.result
        from .accuracy import accuracy_report

        accuracy_line, accuracy_miss = accuracy_report(result.accuracy)
        typer.echo(accuracy_line)
        if accuracy_miss is not None:
            typer.echo(f"warning: {accuracy_miss}", err=True)
    else:
        accuracy_miss = None
        result = simulate(built, callbacks=(cb,) if cb else ())
    estimate = _error_estimate(scenario, set_, built, result)
    estimate_miss = target is None and _misses(estimate)
    if estimate_miss:
        from .accuracy import miss_line

        typer.echo(f"warning: {miss_line(estimate)}", err=True)
    if cross_check:
        from .crosscheck import cross_check as run_cross_check

        check = run_cross_check(scenario, set_, sc.numerics.scheme, result, log=lambda m: typer.echo(m, err=True))
        built.notes.append(check.note())
        typer.echo(("warning: " if check.disagrees else "note: ") + check.note(), err=True)
    for note in built.stepper.notes():
        typer.echo(f"note: {note}", err=True)
    plots = not no_plots
    if plots and (result.diagnosis or {}).get("budget"):  # the budget bounds the command, writing included
        plots = False
        typer.echo("note: figures not drawn: the run used up its budget (the tables hold what it computed)", err=True)
    try:
        out_dir = _written(folder, lambda f: write_run_folder(built, result, f, plots=plots, figures=figures))
    except KeyboardInterrupt:  # an interrupt while writing waits until the results are safe
        typer.echo(f"interrupted; results in {folder.path}", err=True)
        raise typer.Exit(EXIT_INTERRUPTED)
    if target is not None:  # one final status line, with the accuracy outcome
        typer.echo(f"{result.status}: {result.stop_reason}"
                   + ("" if accuracy_miss is None else f"; accuracy target {target:g} not met"))
    elif cb is None or estimate_miss:  # a progress display has already said how the run ended, but not this
        typer.echo(f"{result.status}: {result.stop_reason}"
                   + ("" if not estimate_miss else f"; accuracy {estimate['stated_accuracy']:g} not met "
                      f"(estimated error {_estimate_text(estimate)})"))
    typer.echo(f"results in {out_dir}")
    _report_problems(folder)
    if result.status == "failed":
        d = result.diagnosis or {}
        where = "" if d.get("where_s") is None else f" at s = {d['where_s']:.4g}"
        if d.get("plugin"):
            typer.echo(f"error: plugin error, the run stopped at t = {d.get('time'):.6g}: {d.get('what')}", err=True)
            raise typer.Exit(EXIT_NUMERICAL)
        typer.echo(f"error: the simulation failed numerically: {d.get('what')}{where}, t = {d.get('time'):.6g}",
                   err=True)
        raise typer.Exit(EXIT_NUMERICAL)
    if result.status == "interrupted":
        raise typer.Exit(EXIT_INTERRUPTED)


def _error_estimate(scenario, set_, built, result) -> dict:
    """The run's own error estimate (accuracy.run_error_estimate), kept on ``result`` for summary.json;
    a run that asked for an accuracy has made it already."""
    from .accuracy import error_estimate_of_request, rerun_from, run_error_estimate

    acc = getattr(result, "accuracy", None)
    if acc is not None:
        estimate = error_estimate_of_request(acc, built)
    else:
        try:
            places = built.stepper.places() if result.status in ("completed", "stopped") else ()
            estimate = run_error_estimate(built, result, rerun_from(scenario, set_ or []), places=places)
        except Exception as exc:  # the estimate never breaks a finished run: it says it has none
            estimate = {"value": None, "basis": f"none: the estimate failed ({type(exc).__name__}: {exc})",
                        "stated_accuracy": getattr(built.scenario.numerics, "accuracy", None) or 1e-3,
                        "met": None, "non_smooth": []}
    result.error_estimate = estimate
    return estimate


def _misses(estimate) -> bool:
    from .accuracy import misses

    return misses(estimate)


def _estimate_text(estimate) -> str:
    return "unknown" if estimate.get("value") is None else f"{estimate['value']:.2g}"


@app.command(epilog=_examples('tipcli check fucus', 'tipcli check my-cell.toml --set numerics.points=81',
                             'tipcli check moving-ring --trust-plugins'))
def check(scenario: Path = _scenario_argument(),
          set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
          plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP),
          trust_plugins: bool = typer.Option(False, "--trust-plugins", help=TRUST_HELP)) -> None:
    """Validate a scenario without running it (nor the plugin files it names, unless --trust-plugins)."""
    sc, built = _load(scenario, set_, plugin, trust_plugins=trust_plugins)
    _echo_notes(built)
    work = built.work
    if work is not None:
        from .budget import _duration

        steps = f", about {work.steps:.3g} steps" if work.steps is not None else ""
        took = f" (about {_duration(work.seconds)})" if work.seconds is not None else ""
        typer.echo(f"predicted work: {work.outline_points} outline points, {work.records:.3g} recorded times"
                   f"{steps}{took}, {work.memory / 2**20:.3g} MiB held, {work.output_bytes / 2**20:.3g} MiB written")
    _predicted_cost(sc, built, show=True)
    partly = " as far as it can be checked without its plugins" if sc.unloaded_plugins else ""
    typer.echo(f"{scenario}: ok{partly} ({sc.name}: {sc.cell.shape}, {sc.numerics.points} points, "
               f"t_end {sc.stop.t_end:g}{_unit(sc, 'time')})")
    for note in sc.unloaded_plugins:
        typer.echo(f"  not checked: {note}")


@app.command(epilog=_examples('tipcli explain pulsatile'))
def explain(scenario: Path = _scenario_argument(),
            set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
            plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP),
            trust_plugins: bool = typer.Option(False, "--trust-plugins", help=TRUST_HELP)) -> None:
    """Print the per-step pipeline the scenario assembles (plugin files it names are not run unless --trust-plugins)."""
    sc, built = _load(scenario, set_, plugin, trust_plugins=trust_plugins)
    typer.echo(f"{sc.name}: {sc.description}".rstrip(": "))
    typer.echo(f"units: {sc.units}" + (f" (length {sc.unit('length')}, stress {sc.unit('stress')}, time "
                                       f"{sc.unit('time')}, speed {sc.unit('speed')})" if sc.physical else ""))
    for i, stage in enumerate(built.effects, 1):
        typer.echo(f"  {i}. {stage}")
    for note in built.notes:
        typer.echo(f"  note: {note}")
    rules = ", ".join(r["rule"] for r in sc.stop.rules) or "none"
    typer.echo(f"stop: t_end = {sc.stop.t_end:g}{_unit(sc, 'time')}; rules: {rules}")
    for note in sc.unloaded_plugins:
        typer.echo(f"  not checked: {note}")


@app.command(epilog=_examples('tipcli steady fig9', 'tipcli steady root-hair --tip-speed "5 um/min"', 'tipcli steady fig8 --mode full'))
def steady(scenario: Path = _scenario_argument(),
           out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default runs/<name>-steady/)."),
           set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
           tip_speed: Optional[str] = typer.Option(None, "--tip-speed", metavar="SPEED",
                                                   help="Tip speed for the implied extensibility, a number or a "
                                                        "quantity such as '5 um/min' (default: the scenario's, else 1)."),
           points: int = typer.Option(2001, "--points", metavar="N", help="Grid points of the steady-state iteration (analytic) or of "
                                                 "the written profile (full)."),
           mode: str = typer.Option("analytic", "--mode", metavar="analytic|full", **_choices("analytic", "full"),
                                           help="analytic: the normal-growth shape of the flow coupling (Eq. 13); "
                                                "full: the translating shape and tip speed of the whole model with "
                                                "the scenario's extensibility, flow coupling and yield stress."),
           collocation: Optional[int] = typer.Option(None, "--collocation", min=5, max=257, metavar="N",
                                           help="Chebyshev points of the full solve (default: the scenario's "
                                                "numerics.points, at most 65)."),
           tolerance: Optional[float] = typer.Option(None, "--tolerance", min=1e-12, max=0.1, metavar="REL",
                                           help="Full mode: the relative tip-speed error to refine to, estimated "
                                                "from a solve at 2N - 1 points (default 1e-5; at most 129 points)."),
           overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
           plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP)) -> None:
    """The steady tip: analytic normal-growth shape (default) or the full model's translating shape."""
    from . import api
    from .output.writer import write_steady
    from .scenario import ScenarioError

    sc, _ = _load(scenario, set_, plugin, build=False)
    speed = _quantity(tip_speed, "speed", sc.physical, "--tip-speed")
    if speed is not None and not (speed > 0 and speed < float("inf")):
        _fail(f"--tip-speed {tip_speed}: must be a positive, finite speed")
    from .plugin_failures import PluginFailure

    try:
        result = api.steady(sc, mode=mode, tip_speed=speed, points=points, collocation=collocation,
                            tolerance=tolerance)
    except ScenarioError as exc:
        _fail(str(exc))
    except PluginFailure as exc:
        _fail(f"plugin error: {exc}", EXIT_NUMERICAL)
    except KeyboardInterrupt as exc:
        _interrupted("computing the steady state", exc)
    default = Path("runs") / (f"{sc.name}-steady-full" if mode == "full" else f"{sc.name}-steady")
    with _output(out, default, "steady", overwrite) as folder:
        out_dir = _written(folder, lambda f: write_steady(sc, result.shape, result.extensibility, result.tip_speed,
                                                          f, extra=result.extra))
    shape = result.shape
    if mode == "full":
        extra = result.extra
        typer.echo(f"full steady state: tip speed {result.tip_speed:.8g}{_unit(sc, 'speed')}, "
                   f"{extra['newton_iterations']} Newton iterations on {extra['collocation_points']} points in "
                   f"{1e3 * extra['solve_seconds']:.1f} ms, radius {shape.r[-1]:.5g}{_unit(sc, 'length')}, "
                   f"pole curvature {shape.kappa_s[0]:.5g}{_unit(sc, 'curvature')}")
        est = extra["error_estimate"]
        if est["check_points"] is None:
            typer.echo(f"note: no error estimate: {est['points']} points leave no room for a check at "
                       f"{2 * est['points'] - 1} (at most 129)", err=True)
        else:
            typer.echo(f"error estimate (from {est['points']} and {est['check_points']} points): tip speed "
                       f"{est['tip_speed']:.2g} relative, curvature {est['curvature']:.2g} of the pole's; "
                       + (f"meets the tolerance {est['tolerance']:g}" if est["met"] else
                          f"does NOT meet the tolerance {est['tolerance']:g} (refinement stops at 129 points)"))
        if "error_vs_analytic" in extra:
            typer.echo(f"error vs the analytic steady state: {extra['error_vs_analytic']:.3g}")
    else:
        typer.echo(f"steady state: {shape.iterations} iterations, residual {shape.residual:.2g}, "
                   f"radius {shape.r[-1]:.5g}{_unit(sc, 'length')}, pole curvature "
                   f"{shape.kappa_s[0]:.5g}{_unit(sc, 'curvature')}, tip speed {result.tip_speed:.8g}"
                   f"{_unit(sc, 'speed')}")
    typer.echo(f"results in {out_dir}")
    _report_problems(folder)


def _unit(sc, kind: str) -> str:
    """' um' etc. after a number of a physical scenario; '' in nondimensional ones."""
    if not sc.physical:
        return ""
    if kind == "curvature":
        return f" 1/{sc.unit('length')}"
    return f" {sc.unit(kind)}"


@app.command(name="accuracy", epilog=_examples('tipcli accuracy steady-convergence --quick', 'tipcli accuracy fucus --t-end 0.5 --target 1e-5'))
def accuracy_command(
        scenario: Path = _scenario_argument(),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default runs/<name>-accuracy/)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
        quick: bool = typer.Option(False, "--quick", help="A shorter ladder (about a third of the time)."),
        paper_points: Optional[str] = typer.Option(None, "--paper-points", metavar="N,N,...", help="Ladder of the paper scheme, "
                                                                                 "e.g. 11,21,41."),
        spectral_points: Optional[str] = typer.Option(None, "--spectral-points", metavar="N,N,...", help="Ladder of the spectral "
                                                                                       "scheme, e.g. 7,9,13,17."),
        tolerances: Optional[str] = typer.Option(None, "--tolerances", metavar="TOL,TOL,...", help="Tolerances of the spectral scheme, "
                                                                             "e.g. 1e-4,1e-7."),
        t_end: Optional[str] = typer.Option(None, "--t-end", metavar="TIME", help="End time of every run, a number or "
                                            "a quantity such as '5 min' (default: the "
                                                                     "scenario's t_end)."),
        target: float = typer.Option(1e-4, "--target", metavar="ERROR", help="Error the verdict is about."),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP),
        plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP)) -> None:
    """Work-precision study: error against wall time for both schemes (accuracy.csv, accuracy.png)."""
    sc, built = _load(scenario, set_, plugin)
    with _output(out, Path("runs") / f"{sc.name}-accuracy", "accuracy", overwrite) as folder:
        _accuracy(scenario, set_, sc, folder, quick, paper_points, spectral_points, tolerances, t_end, target)


def _accuracy(scenario, set_, sc, folder, quick, paper_points, spectral_points, tolerances, t_end, target) -> None:
    t_end = _quantity(t_end, "time", sc.physical, "--t-end")
    if t_end is not None and not (0 < t_end < float("inf")):
        _fail("--t-end: must be a positive, finite time")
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
    out_dir = _written(folder, lambda f: acc.write_study(st, f, sc.name))
    typer.echo(f"results in {out_dir}")
    _report_problems(folder)


@app.command(name="plugins", epilog=_examples('tipcli plugins', 'tipcli plugins --plugin my_profiles.py'))
def plugins_command(plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP)) -> None:
    """List every registered profile and stopping rule with its source and parameters."""
    from .plugins import disabled_reason

    _load_plugins(plugin)
    if disabled_reason():
        typer.echo(f"{disabled_reason()}: only the built-ins are listed")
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


@app.command(epilog=_examples('tipcli version', 'tipcli --version'))
def version() -> None:
    """Print the tipcli version."""
    from ._version import __version__

    typer.echo(__version__)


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
    from .shipped import ShippedError, catalogue, scenarios_folder

    try:
        entries = catalogue()
    except ShippedError as exc:
        _fail(str(exc))
    width = max(len(e.name) for e in entries)
    figure = max(len(e.figure) for e in entries)
    typer.echo(f"{'name':<{width}}  {'paper':<{figure}}  what it shows")
    for e in entries:
        typer.echo(f"{e.name:<{width}}  {e.figure:<{figure}}  {e.shows}")
    typer.echo(f"\nRun one with `tipcli run NAME`; `tipcli scenarios copy NAME [DIR]` writes an editable copy "
               f"(and the files it needs). They are in {scenarios_folder()}.")


@scenarios_app.command(name="copy", epilog=_examples("tipcli scenarios copy fucus",
                                                     "tipcli scenarios copy fit-cell fit-example"))
def scenarios_copy(name: str = typer.Argument(..., metavar="NAME", help="A shipped scenario (tipcli scenarios lists them).",
                                              autocompletion=_complete_scenario),
                   folder: Path = typer.Argument(Path("."), metavar="DIR", help="Folder to write the copy into "
                                                 "(made if needed; default: the working directory).")) -> None:
    """Write an editable copy of a shipped scenario, and the files it needs, into DIR (nothing that exists is replaced)."""
    from .shipped import ShippedError, copy

    try:
        written = copy(name, folder)
    except ShippedError as exc:
        _fail(str(exc))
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


@app.command(epilog=_examples('tipcli sweep fig8-sweep --workers 2', 'tipcli sweep fig8 --grid wall.extensibility.center=0,0.2,0.35 --out runs/fig8-grid', 'tipcli sweep fig8-sweep --resume'))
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
          progress: str = typer.Option("auto", "--progress", metavar="auto|rich|plain|none", **_choices("auto", "rich", "plain", "none"), help="Progress display: rich on a terminal, plain lines otherwise (auto), or none."),
          member_figures: bool = typer.Option(False, "--member-figures", help="Draw each member's PNG figures too "
                                              "(default: members write their tables; member_figures = true "
                                              "in the scenario's sweep table asks for them as well)."),
          no_plots: bool = typer.Option(False, "--no-plots", help="No PNG figures in the members (overrides "
                                        "member_figures = true)."),
          no_gallery: bool = typer.Option(False, "--no-gallery", help="Skip DIR/gallery.png."),
          plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP)) -> None:
    """Run a parameter sweep in parallel: summary.csv, gallery.png and one run directory per member."""
    from .scenario import ScenarioError
    from .sweep import SweepError
    from .sweep.command import SweepOptions, run_sweep

    _load_plugins(None)  # installed plugins: the scenario is read here before the workers read it
    kind = executor if executor is not None else ("dask" if scheduler else "local")
    opts = SweepOptions(scenario=scenario, out=out, grid=grid or [], zipped=zip_ or [], ranges=range_ or [],
                        samples=random, seed=seed, sets=set_ or [], workers=workers, executor=kind,
                        scheduler=scheduler, resume=resume, fail_fast=fail_fast, progress=progress,
                        overwrite=overwrite,
                        plots=False if no_plots else (True if member_figures else None), gallery=not no_gallery,
                        plugins=list(plugin or []))
    try:
        outcome = run_sweep(opts)
    except (ScenarioError, SweepError) as exc:
        _fail(str(exc))
    except KeyboardInterrupt:  # before or after the members ran
        _fail("interrupted", 130)
    if outcome.exit_code:
        raise typer.Exit(outcome.exit_code)


@app.command(epilog=_examples('tipcli anisotropy runs/fig9 runs/nitella --out runs/fig11', 'tipcli anisotropy runs/root-hair --observed cells.csv'))
def anisotropy(run_dirs: List[Path] = typer.Argument(..., metavar="RUN_DIR", help="Run directories "
                                                     "(each with the profile.csv of a finished run)."),
               observed: Optional[Path] = typer.Option(None, "--observed", metavar="CELLS.csv", help="Observed cells: CSV with "
                                                       "columns name,S,A, drawn as labelled points."),
               out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output folder for anisotropy.png, "
                                                  "anisotropy.csv and summary.json (default runs/anisotropy/)."),
               overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Fig. 11: stress anisotropy S against strain-rate anisotropy A along each run's meridian."""
    from .analysis.anisotropy import AnisotropyError, anisotropy_report

    if out is not None and out.suffix.lower() == ".png":
        _fail(f"--out {out}: give a folder; anisotropy.png and anisotropy.csv are written into it")
    report = {}

    def write(folder):
        try:
            report.update(anisotropy_report(run_dirs, observed, folder))
        except AnisotropyError as exc:
            _fail(str(exc))

    with _output(out, Path("runs") / "anisotropy", "anisotropy", overwrite) as folder:
        _written(folder, write)
    for run_info in report["runs"]:
        outside = run_info["points"] - run_info["transverse"]
        typer.echo(f"{run_info['label']}: {run_info['points']} growing points ({run_info['skipped']} skipped), "
                   f"{outside} outside the transversely isotropic wedge (0 <= nu < 1)")
    for o in report["observed"]:
        typer.echo(f"observed {o['name']}: S = {o['S']:.4g}, A = {o['A']:.4g}: {o['region']}")
    typer.echo(f"figure in {report['png']}, curves in {report['csv']}")
    _report_problems(folder)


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
    """Every figure of Dumais et al. (2006) from the shipped scenarios, each beside what the paper says it shows, the numbers that check it and whether the claim holds (DIR/index.md)."""
    from .analysis.anisotropy import AnisotropyError, read_observations
    from .paper import Settings, normalize_ids, write_paper

    try:
        ids = normalize_ids(figure)
    except ValueError as exc:
        _fail(f"--figure: {exc}")
    if observed is not None:
        try:
            read_observations(observed)
        except AnisotropyError as exc:
            _fail(f"--observed: {exc}")
    settings = Settings(quick=quick)
    made = []

    def write(folder):
        made.extend(write_paper(folder, ids, settings, observed, log=lambda m: typer.echo(m, err=True))[1])

    try:
        typer.echo(f"tipcli paper: {len(ids)} figure(s), {settings.describe()}", err=True)
        with _output(out, Path("runs") / "paper", "paper", overwrite) as folder:
            out_dir = _written(folder, write)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: one line, and the figures made so far are not kept
        _fail("interrupted; nothing was written", EXIT_INTERRUPTED)
    held = [f for f in made if f.holds]
    typer.echo(f"{len(held)} of {len(made)} figures hold every claim checked"
               + ("" if len(held) == len(made) else ": not " + ", ".join(f"Fig. {f.id}" for f in made if not f.holds)))
    typer.echo(f"results in {out_dir} (read {out_dir / 'index.md'})")
    if any(f.error for f in made):
        for f in made:
            if f.error:
                typer.echo(f"error: Fig. {f.id} could not be made: {f.error}", err=True)
        raise typer.Exit(EXIT_NUMERICAL)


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
    from .units import UnitError, convert

    try:
        return convert(text, kind)
    except UnitError as exc:
        _fail(f"{option}: {exc}")


@app.command(epilog=_examples('tipcli infer my-tip.csv --tip-speed "1.5 um/min" --turgor "0.3 MPa"', 'tipcli infer outline.csv --tip-speed 1 --units nondimensional --out runs/my-tip'))
def infer(outline: Path = typer.Argument(..., metavar="OUTLINE.csv", help="Measured steady outline: CSV with columns r,z, pole first."),
          tip_speed: str = typer.Option(..., "--tip-speed", metavar="SPEED", help="Steady tip speed U (number, or e.g. '1 um/min')."),
          turgor: Optional[str] = typer.Option(None, "--turgor", metavar="STRESS", help="Turgor P (default 0.3 MPa; 1 nondimensional)."),
          wall_thickness: Optional[str] = typer.Option(None, "--wall-thickness", metavar="LENGTH", help="Wall thickness delta "
                                                       "(default 0.2 um; 0.5 nondimensional)."),
          growth_length: Optional[str] = typer.Option(None, "--growth-length", metavar="LENGTH", help="Growth zone arc length s_N "
                                                      "(default: where the fitted outline comes within 0.25 deg "
                                                      "of parallel to the axis)."),
          yield_fraction: float = typer.Option(0.5, "--yield-fraction", metavar="F", help="Yield stress as a fraction of the "
                                               "smallest effective stress on the growth zone, 0 <= F < 1."),
          smoothing: str = typer.Option("auto", "--smoothing", metavar="auto|gcv|LENGTH", help="Smoothing length of the spline fit (length "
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
          name: Optional[str] = typer.Option(None, "--name", metavar="NAME", help="Scenario name (default <outline>-inferred)."),
          time: Optional[str] = typer.Option(None, "--time", metavar="T", help="For an outline file with a t column "
                                             "(a run's outline.csv): the time of the outline to use."),
          out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default "
                                             "runs/<name>/)."),
          overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Infer the flow coupling and extensibility that a measured steady outline implies."""
    from .analysis.infer import InferenceError, write_inference
    from .analysis.infer import infer as run_inference
    from .outlines import read_outline
    from .tables import TableError

    physical = units == "um-MPa-min"
    speed = _quantity(tip_speed, "speed", physical, "--tip-speed")
    p = _quantity(turgor, "stress", physical, "--turgor")
    d = _quantity(wall_thickness, "length", physical, "--wall-thickness")
    s_n = _quantity(growth_length, "length", physical, "--growth-length")
    stop = _quantity(t_end, "time", physical, "--t-end")
    p = p if p is not None else (0.3 if physical else 1.0)
    d = d if d is not None else (0.2 if physical else 0.5)
    if physical:
        from .scenario.ranges import speed_warning, turgor_warning

        for text in turgor_warning(p) + speed_warning(speed):
            typer.echo(f"warning: {text}", err=True)
    if smoothing in ("auto", "gcv"):
        strength = smoothing
    else:
        strength = _quantity(smoothing, "length", physical, "--smoothing")
        if not strength >= 0:
            _fail(f"--smoothing {smoothing}: the smoothing length must be >= 0")
    if points < 9 or points > 2001:
        _fail(f"--points {points}: must lie between 9 and 2001")
    if stop is not None and not (stop > 0 and math.isfinite(stop)):
        _fail(f"--t-end {t_end}: must be a positive, finite time")
    if speed is not None and not (speed > 0 and math.isfinite(speed)):
        _fail(f"--tip-speed {tip_speed}: must be a positive, finite speed")
    try:
        r, z = read_outline(outline.parent, outline.name, _quantity(time, "time", physical, "--time"))
    except TableError as exc:
        _fail(f"{outline}: {exc}")
    try:
        result = run_inference(r, z, speed, p, d, growth_length=s_n, yield_fraction=yield_fraction,
                               smoothing=strength, points=table_points)
    except InferenceError as exc:
        _fail(f"{outline}: {exc}")
    scenario_name = name or f"{outline.stem}-inferred"
    from .names import check_name

    if check_name(scenario_name, "scenario name"):
        _fail(f"--name: {check_name(scenario_name, 'scenario name')}")
    with _output(out, Path("runs") / scenario_name, "infer", overwrite) as folder:
        out_dir = _written(folder, lambda f: write_inference(result, outline, f, name=scenario_name,
                                                              units=units, initial=initial,
                                                              points=points, t_end=stop))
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
    _report_problems(folder)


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


@app.command(epilog=_examples('tipcli scenarios copy fit-cell fit', 'cd fit', 'tipcli fit cell.toml --data obs.csv --free wall.extensibility.width=0.2:1 --free wall.flow_coupling=0.1:0.9',
                              'tipcli fit cell.toml --data obs.csv --tip-speed speeds.csv --free cell.turgor=0.1:1 --starts 4 --workers 2'))
def fit(scenario: Path = _scenario_argument("Scenario TOML file (the model), or the name of a shipped scenario."),
        data: Path = typer.Option(..., "--data", metavar="OBS.csv", help=FIT_HELP["data"]),
        free: List[str] = typer.Option(..., "--free", metavar="KEY=LOW:HIGH", help=FIT_HELP["free"]),
        tip_speed: Optional[Path] = typer.Option(None, "--tip-speed", metavar="SPEEDS.csv", help=FIT_HELP["tip_speed"]),
        align: str = typer.Option("shift", "--align", metavar="shift|none", **_choices("shift", "none"),
                                  help=FIT_HELP["align"]),
        sigma: Optional[str] = typer.Option(None, "--sigma", metavar="LENGTH", help=FIT_HELP["sigma"]),
        speed_sigma: Optional[str] = typer.Option(None, "--speed-sigma", metavar="SPEED", help=FIT_HELP["speed_sigma"]),
        starts: int = typer.Option(1, "--starts", metavar="N", help=FIT_HELP["starts"]),
        seed: int = typer.Option(0, "--seed", metavar="SEED", help="Seed of the extra starts."),
        workers: Optional[int] = typer.Option(None, "--workers", "-j", metavar="N", help="Runs at once: the starts "
                                              "(with --starts) or the Jacobian's columns (default: one for one start, "
                                              "the CPU cores with --starts; for --scheduler, its workers)."),
        executor: Optional[str] = typer.Option(None, "--executor", metavar="local|dask", **_choices("local", "dask"),
                                               help=SWEEP_HELP["executor"]),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", metavar="ADDRESS", help=SWEEP_HELP["scheduler"]),
        out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output directory (default runs/<name>-fit/)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", metavar="KEY=VALUE", help=SET_HELP),
        progress: str = typer.Option("auto", "--progress", metavar="auto|plain|none", **_choices("auto", "rich", "plain", "none"),
                                     help="Progress: one line per iteration on stderr (auto, plain), or none."),
        no_plots: bool = typer.Option(False, "--no-plots", help="Skip fit.png."),
        plugin: Optional[List[Path]] = typer.Option(None, "--plugin", metavar="FILE.py", help=PLUGIN_HELP),
        overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Fit scenario values to observed outlines at several times (and tip speeds), with error bars."""
    from . import fitting
    from .scenario import ScenarioError

    sc, _ = _load(scenario, set_, plugin, build=False)
    point_sigma = _quantity(sigma, "length", sc.physical, "--sigma")
    v_sigma = _quantity(speed_sigma, "speed", sc.physical, "--speed-sigma")
    if workers is not None and workers < 1:
        _fail(f"--workers {workers}: give at least 1")
    try:
        problem = fitting.prepare(scenario, data, free, set=set_ or [], speeds=tip_speed, align=align,
                                  plugins=[str(p) for p in plugin or []], sigma=point_sigma, speed_sigma=v_sigma,
                                  starts=starts, seed=seed)
    except ScenarioError as exc:
        _fail(str(exc))
    for note in problem.notes:
        typer.echo(f"note: {note}", err=True)
    quiet = progress == "none"

    def on_iteration(info):
        if not quiet:
            stage = f"stage {info['stage']}/{info['stages']}, " if info.get("stages", 1) > 1 else ""
            typer.echo(f"  {stage}iteration {info['iteration']}: misfit {info['cost']:.6g}, runs {info['runs']}, "
                       f"{info['seconds']:.1f} s", err=True)

    def on_start_done(i, record):
        if not quiet and starts > 1:
            state = "failed: " + record.get("message", "") if record.get("x") is None else f"misfit {record['cost']:.6g}"
            typer.echo(f"  start {i + 1}/{starts}: {state} ({record.get('runs', 0)} runs)", err=True)

    kind = executor if executor is not None else ("dask" if scheduler else "local")
    # fit.png: drawn by a figure process that imports matplotlib while the fit runs
    figures = fitting.fit_figure_process() if FIGURE_PROCESS["enabled"] and not no_plots else None
    try:
        with _output(out, Path("runs") / f"{sc.name}-fit", "fit", overwrite) as folder:
            if not quiet:
                typer.echo(f"tipcli: fitting {', '.join(problem.keys)} of {sc.name} to {len(problem.obs.t)} points at "
                           f"{len(problem.obs.times)} times" + (f" and {len(problem.obs.speed)} tip speeds"
                                                                 if len(problem.obs.speed) else ""), err=True)
            try:
                result = fitting.run_fit(problem, starts=starts, seed=seed, workers=workers, executor=kind,
                                         scheduler=scheduler, on_iteration=on_iteration, on_start_done=on_start_done)
            except fitting.RunFailed as exc:
                _fail(f"{scenario}: {exc}", EXIT_NUMERICAL)
            except KeyboardInterrupt:
                _fail("interrupted; nothing was written", EXIT_INTERRUPTED)
            except Exception as exc:  # an executor that cannot start (a missing dask, a scheduler away)
                from .sweep import SweepError

                if isinstance(exc, SweepError):
                    _fail(str(exc))
                raise
            out_dir = _written(folder, lambda f: fitting.write_fit(result, f, plots=not no_plots,
                                                                             figures=figures))
    finally:
        if figures is not None:
            figures.close()
    units = sc.unit
    for key in problem.keys:
        est, se = result.estimates[key], result.errors[key]
        typer.echo(f"{key} = {est:.6g}" + (f" +- {se:.2g}" if se is not None else " (not identifiable)"))
    summary = result.summary()["misfit"]
    length = "" if units("length") == "1" else f" {units('length')}"
    typer.echo(f"rms distance {summary['rms_distance']:.4g}{length}, {result.runs} runs, {result.seconds:.1f} s")
    stages = result.best.get("stages") or []
    if len(stages) > 1:
        typer.echo("stages: " + "; ".join(f"{st['stage']}. {st['weights']}: {st['iterations']} iterations, "
                                          f"{st['runs']} runs, misfit {st['cost']:.4g}" for st in stages))
    for text in result.statements:
        typer.echo(f"note: {text}")
    typer.echo(f"results in {out_dir} (run the fitted scenario with: tipcli run {out_dir / 'scenario.toml'})")
    _report_problems(folder)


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
                              'tipcli outline stack.tif --pixel-size "0.16 um" --interval "30 s" --start "2 min" --out runs/cell-1',
                              'tipcli scenarios copy fit-cell fit', 'tipcli outline fit/micrographs --units nondimensional --pixel-size 0.04 --interval 0.05 --start 0.05',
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
            contrast: str = typer.Option("auto", "--contrast", metavar="auto|bright-wall|dark-wall|bright-cell|dark-cell",
                                         **_choices("auto", "bright-wall", "dark-wall", "bright-cell", "dark-cell"),
                                         help=OUTLINE_HELP["contrast"]),
            contour: Optional[Path] = typer.Option(None, "--contour", metavar="FILE", help=OUTLINE_HELP["contour"]),
            strict: bool = typer.Option(False, "--strict", help=OUTLINE_HELP["strict"]),
            no_overlays: bool = typer.Option(False, "--no-overlays", help="Skip the overlay PNG of each frame."),
            out: Optional[Path] = typer.Option(None, "--out", "-o", metavar="DIR", help="Output folder for obs.csv, "
                                               "speeds.csv, frames.csv, summary.json and overlays/ (default "
                                               "runs/<name>-outline/)."),
            overwrite: bool = typer.Option(False, "--overwrite", help=OVERWRITE_HELP)) -> None:
    """Meridian outlines (r, z from the pole, both sides averaged) and tip speeds from a time series of micrographs (a wall line or a filled cell, found automatically) or of contours traced elsewhere, in the format fit and infer read; an overlay PNG per frame for checking by eye."""
    physical = units == "um-MPa-min"
    images = list(images or [])
    if out is not None and out.suffix.lower() == ".csv":
        _fail(f"--out {out}: give a folder; obs.csv (for tipcli fit --data) is written into it")
    if contour is not None and images:
        _fail("give images or --contour FILE, not both")
    if contour is None and not images:
        _fail("give the micrographs (IMAGES), or --contour FILE for outlines traced elsewhere")
    if contour is None and pixel_size is None:
        _fail("--pixel-size: give the length of one pixel, e.g. '0.1 um'")
    for option, text in (("--interval", interval), ("--start", start)):
        # a plain number of minutes from someone who meant seconds is 60 times off: a unit is asked for
        try:
            plain = float(text) if text is not None else None
        except ValueError:
            plain = None
        if physical and plain not in (None, 0.0):
            _fail(f"{option} {text}: give the unit, e.g. '{text} s' or '{text} min' (a plain number is taken only "
                  "with --units nondimensional)")
    px = _quantity(pixel_size, "length", physical, "--pixel-size")
    dt = _quantity(interval, "time", physical, "--interval")
    t0 = _quantity(start, "time", physical, "--start")
    max_depth = _quantity(depth, "length", physical, "--depth")
    from .analysis import micrographs as mg

    try:
        mg.require_images()
    except mg.ImagesMissing as exc:
        _fail(f"tipcli outline: {exc}")
    settings = mg.Settings(pixel_size=px if px is not None else 0.0, spacing=spacing, tip=tip, invert=invert,
                           depth=max_depth, contrast=contrast)
    folder_name = contour.stem if contour is not None else _outline_name(images)
    from .names import check_name

    if check_name(folder_name, "name"):
        folder_name = "micrographs"
    with _output(out, Path("runs") / f"{folder_name}-outline", "outline", overwrite) as folder:
        said = {"contrast": None}

        def on_frame(rec):
            if rec.refused:
                typer.echo(f"refused: {rec.label} (frame {rec.index + 1}, t = {rec.t:g}): {rec.refused}", err=True)
            elif contour is None and rec.outline.contrast != said["contrast"]:  # said once, and again when it changes
                said["contrast"] = rec.outline.contrast
                why = "" if rec.outline.contrast_reason == "given" else f": {rec.outline.contrast_reason}"
                typer.echo(f"contrast: {rec.outline.contrast} from {rec.label} (frame {rec.index + 1}){why}", err=True)

        try:
            if contour is not None:
                from .analysis import contours

                series = contours.measure_contours(contour, settings, interval=dt, start=t0 or 0.0, units=units,
                                                   pixel_size_given=px is not None, on_frame=on_frame)
            else:
                series = mg.measure_series(images, settings, interval=dt, start=t0 or 0.0, units=units,
                                           on_frame=on_frame)
        except mg.MicrographError as exc:
            _fail(str(exc))
        except KeyboardInterrupt as exc:
            _interrupted("reading the micrographs", exc)
        refused = [f for f in series.frames if f.refused]
        if not series.measured:
            _fail(f"no frame could be measured ({len(refused)} refused); nothing was written")
        if strict and refused:
            _fail(f"--strict: {len(refused)} of {len(series.frames)} frames refused; nothing was written")
        for note in series.notes + mg.asymmetry_notes(series):
            typer.echo(f"note: {note}", err=True)
        out_dir = _written(folder, lambda f: mg.write_outlines(series, f, overlays=not no_overlays))
    L = "" if series.unit("length") == "1" else f" {series.unit('length')}"
    radii = [f.outline.radius * series.settings.pixel_size for f in series.measured]
    typer.echo(f"{len(series.measured)} of {len(series.frames)} frames measured"
               + (f" ({len(refused)} refused)" if refused else "")
               + (f"; radius {min(radii):.4g}..{max(radii):.4g}{L}" if len(radii) > 1
                  else f"; radius {radii[0]:.4g}{L}")
               + (f"; {len(series.speeds)} tip speeds" if series.speeds else ""))
    speeds = f" --tip-speed {out_dir / 'speeds.csv'}" if series.speeds else ""
    typer.echo(f"outlines in {out_dir / 'obs.csv'} (fit them with: tipcli fit SCENARIO --data {out_dir / 'obs.csv'}"
               f"{speeds} --free KEY=LOW:HIGH)")
    _report_problems(folder)


def _outline_name(images: List[Path]) -> str:
    """The default name of an outline folder: one file's stem, else the images' folder's name."""
    if len(images) == 1 and not images[0].is_dir():
        return images[0].stem
    if len(images) == 1:
        return images[0].resolve().name
    return images[0].resolve().parent.name


def _terminate(signum, frame) -> None:
    """SIGTERM is handled like Ctrl-C: the run stops and writes its last valid state."""
    raise KeyboardInterrupt


from .processes import one_blas_thread_unless_set  # noqa: E402


def main(figures=None) -> None:
    """The command line (``launch.main`` is the console entry point).

    A run's linear algebra is small dense systems, which a multi-threaded BLAS only slows down
    (3 to 17 times the CPU at 161 points); parallelism comes from sweeps. So the command line
    runs NumPy with one BLAS thread unless the environment already says otherwise. ``figures``:
    a figure process forked for the ``run`` command before this module was imported.
    """
    import os
    import signal

    one_blas_thread_unless_set()
    signal.signal(signal.SIGTERM, _terminate)
    FIGURE_PROCESS["enabled"] = os.environ.get("TIPCLI_FIGURE_PROCESS", "1") != "0"
    FIGURE_PROCESS["early"] = figures
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":  # pragma: no cover
    main()
