"""``tipcli run`` and ``tipcli.simulate``: load, check the cost, run (to an accuracy, with a
cross-check), estimate the run's own error, write the folder; and the Result it returns.

Three imports are made where they are used, for the start-up of ``tipcli run`` (each is a few
hundredths of a second, a tenth on a busy machine, that the main job does not need): the
cross-check (``--cross-check`` only) and the result's repr and tables (``tipcli.results``: a
Python caller's).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from contextlib import nullcontext
from typing import Any, Optional

from ..accuracy import (AccuracyError, accuracy_report, error_estimate_of_request, miss_line, misses, reachable,
                        rerun_from, run_error_estimate, run_to_accuracy)
from ..errors import EXIT_INTERRUPTED, EXIT_NUMERICAL, CommandError, Interrupted
from ..output.writer import run_tables, summary_dict, write_run_folder
from ..progress import make_progress
from ..provenance import provenance as current_provenance
from ..run import simulate as step_loop
from ..scenario.build import build
from ..scenario.load import Scenario
from .common import (Messages, given_overrides, Overrides, PathLike, checked_cost, claimed, load_checked, load_plugins,
                     messages_or_quiet, override_list, write_into)

DEFAULT = "default"  # ``out=DEFAULT``: the command line's folder, runs/<name>/


class Result:
    """A finished run: its status, the arrays of its last state and its history.

    ``profile``: name -> array along the final meridian (the columns of profile.csv);
    ``history``: name -> array over the recorded steps (history.csv); ``outlines``: the
    recorded outlines as ``(t, r, z)``; ``units``: unit of length, stress, time and speed;
    ``summary``: what summary.json holds (``summary["columns"]``: the unit of every column).
    ``notes``/``warnings``: what the run said; ``problems``: figures that could not be drawn.
    A result read back from a folder (``tipcli.open``) has no ``built``/``run``.
    """

    def __init__(self, status: str, stop_reason: str, scheme: str, units: dict, profile: dict, history: dict,
                 outlines: list, summary: Optional[dict] = None, built: Any = None, run: Any = None,
                 written: Optional[Path] = None, provenance: Optional[dict] = None):
        self.status, self.stop_reason, self.scheme, self.units = status, stop_reason, scheme, units
        self.profile, self.history, self.outlines = profile, history, outlines
        self.built, self.run, self.written = built, run, written
        self._summary, self._provenance = summary, provenance
        self.notes: list = []
        self.warnings: list = []
        self.problems: list = []
        self.accuracy_target: Optional[float] = None  # the accuracy the run was asked for
        self.accuracy_miss: Optional[str] = None  # why that accuracy was not met
        self.estimate_miss: Optional[dict] = None  # the run's own error estimate, where it misses the stated one
        self.progress_shown = False  # a progress display has said how the run ended

    @property
    def summary(self) -> dict:
        """What summary.json holds (made on first use: its provenance is the one written)."""
        if self._summary is None and self.built is not None and self.run is not None:
            self._summary = summary_dict(self.built, self.run, self._provenance)
        return self._summary if self._summary is not None else {}

    def __repr__(self) -> str:
        from ..results import result_repr

        return result_repr(self)

    def _repr_html_(self) -> str:
        from ..results import result_html

        return result_html(self)

    @property
    def ok(self) -> bool:
        return self.status in ("completed", "stopped")

    @property
    def exit_code(self) -> int:
        """The command line's exit code for this run: 0, 3 (failed), 4 (figures missing), 130."""
        if self.status == "failed":
            return EXIT_NUMERICAL
        if self.status == "interrupted":
            return EXIT_INTERRUPTED
        return 4 if self.problems else 0

    @property
    def diagnosis(self) -> dict:
        """Why and where a failed run failed (``what``, ``time``, ``where_s``, ``plugin``); {} otherwise."""
        if self.run is not None:
            return dict(self.run.diagnosis or {})
        return dict(self.summary.get("diagnosis") or {})

    @property
    def tip_speed(self) -> Optional[float]:
        """The tip speed of the last state (``units["speed"]``)."""
        if self.run is not None:
            return self.run.tip_speed
        return self.summary.get("tip_speed")

    def to_dataframe(self, table: str = "history"):
        """``table`` ("history" or "profile") as a pandas DataFrame (units in ``df.attrs["units"]``);
        needs pandas (``pip install "tipcli[xarray]"``)."""
        from ..results import to_dataframe

        return to_dataframe(self, table)

    def to_xarray(self):
        """An xarray Dataset: the final profile along ``s``, the history along ``t``, every
        variable's ``units`` and ``long_name`` in its attrs, the scenario and provenance in the
        Dataset's attrs; needs xarray (``pip install "tipcli[xarray]"``)."""
        from ..output.fields import dataset

        return dataset(self.profile, self.history, self.summary)

    def plot(self) -> dict:
        """The run's figures (shape, curvature, convergence) as matplotlib Figures, made directly
        (not through pyplot), by the file name a run folder gives them: ``r.plot()["shape.png"]``.
        A result read back (``tipcli.open``) draws them from its folder's tables and outlines
        (without the analytic reference curve, which needs the scenario built)."""
        from ..output.plots import figures
        from ..results import figure_data

        return figures(figure_data(self))

    def write(self, out: PathLike, overwrite: bool = False, plots: bool = True) -> Path:
        """Write the files of ``tipcli run`` into ``out`` (see docs/outputs.md: an earlier result
        is kept unless ``overwrite``), and fields.nc where xarray is installed; returns the folder
        written."""
        if self.built is None or self.run is None:
            raise ValueError(f"this result was read from {self.written}: it is written there already "
                             "(tipcli writes a run folder from the run itself)")
        with claimed(out, Path(out), "run", overwrite) as folder:
            self.written = write_run_folder(self.built, self.run, folder, plots=plots, fields=True,
                                            provenance=self.summary.get("provenance")).path
        return self.written


def result_of(built, run, provenance: Optional[dict] = None) -> Result:
    """The Result of a finished ``run`` of ``built`` (its summary made on first use, with
    ``provenance``: default this process's)."""
    sc = built.scenario
    profile, history = run_tables(built, run)
    outlines = [(snap.time, snap.r.copy(), snap.z.copy()) for snap in run.snapshots]
    return Result(status=run.status, stop_reason=run.stop_reason, scheme=sc.numerics.scheme,
                  units={k: sc.unit(k) for k in ("length", "stress", "time", "speed")}, profile=profile,
                  history=history, outlines=outlines, built=built, run=run,
                  provenance=provenance if provenance is not None else current_provenance())


def open_run(path: PathLike) -> Result:
    """A run folder tipcli wrote (``tipcli run``, ``simulate(out=...)``, ``Result.write``) read
    back as a Result: its tables, summary, units and outlines (``tipcli.open``). Raises
    ``tipcli.results.ResultsError`` (a ValueError) for a folder that is not one."""
    from ..results import read_run

    return Result(**read_run(path))


def budget_overrides(max_seconds: Optional[float], max_memory_mb: Optional[float]) -> list[str]:
    """The budget options as overrides (validated with the scenario)."""
    out = []
    if max_seconds is not None:
        out.append(f"numerics.max_seconds={max_seconds!r}")
    if max_memory_mb is not None:
        out.append(f"numerics.max_memory_mb={max_memory_mb!r}")
    return out


def error_estimate(sc, built, run) -> dict:
    """The run's own error estimate (accuracy.run_error_estimate), kept on ``run`` for
    summary.json: with coarser runs of the same file where the scheme needs them (a dict scenario
    has only the scheme's own estimate); a run that asked for an accuracy has made it already."""
    acc = getattr(run, "accuracy", None)
    if acc is not None:
        estimate = error_estimate_of_request(acc, built)
    else:
        try:
            places = built.stepper.places() if run.status in ("completed", "stopped") else ()
            rerun = rerun_from(sc.file, list(sc.overrides)) if sc.file.is_file() else None
            estimate = run_error_estimate(built, run, rerun, places=places)
        except Exception as exc:  # the estimate never breaks a finished run: it says it has none
            estimate = {"value": None, "basis": f"none: the estimate failed ({type(exc).__name__}: {exc})",
                        "stated_accuracy": getattr(built.scenario.numerics, "accuracy", None) or 1e-3,
                        "met": None, "non_smooth": []}
    run.error_estimate = estimate
    return estimate


@dataclass
class _Request:
    """What a run is asked for besides its scenario."""

    accuracy: Optional[float]
    max_tries: int
    cross_check: bool
    plots: bool
    callbacks: tuple


def _stepped(sc, built, req: _Request, messages: Messages):
    """Run ``built`` (to the accuracy asked for: then rebuilt at the points that meet it)."""
    if req.accuracy is None:
        return built, step_loop(built, callbacks=req.callbacks), None
    try:
        main = run_to_accuracy(sc.file, list(sc.overrides), req.accuracy, sc.numerics.scheme,
                               callbacks=req.callbacks, log=messages.err, max_attempts=req.max_tries)
    except AccuracyError as exc:
        raise CommandError(str(exc)) from None
    line, miss = accuracy_report(main.result.accuracy)
    messages.out(line)
    if miss is not None:
        messages.warning(miss)
    return main.built, main.result, miss


def _said_after_the_run(sc, built, run, req: _Request, messages: Messages) -> Optional[dict]:
    """The run's error estimate (a warning where it misses), its cross-check and its scheme's
    notes; returns the estimate where it misses the stated accuracy."""
    estimate = error_estimate(sc, built, run)
    missed = estimate if req.accuracy is None and misses(estimate) else None
    if missed is not None:
        messages.warning(miss_line(estimate))
    if req.cross_check:
        from ..crosscheck import cross_check as run_cross_check

        check = run_cross_check(sc.file, list(sc.overrides), sc.numerics.scheme, run, log=messages.err)
        built.notes.append(check.note())
        (messages.warning if check.disagrees else messages.note)(check.note())
    for note in built.stepper.notes():
        messages.note(note)
    return missed


def _write(result: Result, folder, plots: bool, fields: bool, figures, messages: Messages) -> Path:
    """Write the run's folder (its figures to the figure sink's process, if it has one)."""
    built, run = result.built, result.run
    if plots and (run.diagnosis or {}).get("budget"):  # the budget bounds the command, writing included
        plots = False
        messages.note("figures not drawn: the run used up its budget (the tables hold what it computed)")
    process = figures.for_run(plots) if figures is not None else None
    written = {}

    def write(f):
        written["folder"] = write_run_folder(built, run, f, plots=plots, figures=process, fields=fields,
                                             provenance=result._provenance)

    try:
        path = write_into(folder, write, messages)
    except KeyboardInterrupt:  # an interrupt while writing waits until the results are safe
        raise Interrupted(f"interrupted; results in {folder.path}", plain=True) from None
    finally:
        if process is not None:
            process.close()
    result.problems = list(folder.problems)
    return path


def simulate(scenario, overrides: Overrides = None, *, progress: Optional[str] = None, out=None,
             overwrite: bool = False, plots: bool = True, fields: bool = True, accuracy: Optional[float] = None,
             max_tries: int = 4, cross_check: bool = False, max_seconds: Optional[float] = None,
             max_memory_mb: Optional[float] = None, plugins=(), figures=None,
             messages: Optional[Messages] = None, **old) -> Result:
    """Run a scenario (a path, a shipped scenario's name, a dict or a loaded Scenario); returns its
    Result (a failed run too: ``status``, ``exit_code``).

    ``overrides``: dotted keys changed, as ``--set`` takes them (a dict or ``key=value`` strings;
    ``set=`` is the old spelling). ``progress``: None (quiet), "auto", "rich" or "plain".
    ``out``: also write the files of ``tipcli run`` there (``DEFAULT``: runs/<name>/; the folder
    is claimed before the run starts); ``fields``: with them fields.nc where xarray is installed.
    ``accuracy``: a target relative rms curvature error (the run picks its points); ``cross_check``:
    also run the other scheme coarsely and compare. ``figures``: a figure sink
    (``tipcli.output.figure_process.FigureSink``; None: figures drawn in this process).
    Raises ScenarioError or CommandError (``exit_code``) for input refused before the run."""
    messages = messages_or_quiet(messages)
    wanted = override_list(given_overrides(overrides, old, "simulate")) + budget_overrides(max_seconds, max_memory_mb)
    if isinstance(scenario, Scenario) and not wanted and not plugins:
        built = build(scenario)
        sc = built.scenario  # what runs (build leaves the loaded scenario as it is)
    else:
        load_plugins(plugins, messages)
        sc, built = load_checked(scenario, wanted, messages)
    checked_cost(sc, built)
    target = accuracy if accuracy is not None else sc.numerics.accuracy
    if target is not None:  # an unreachable request is refused before anything runs or is written
        why = reachable(sc.numerics.scheme, target)
        if why is not None:
            raise CommandError(f"accuracy {target:g} cannot be reached: {why}")
    for note in getattr(built, "cautions", []):
        messages.note(note)
    folder_of = (lambda: claimed(None, Path("runs") / sc.name, "run", overwrite)) if out == DEFAULT else (
        (lambda: claimed(out, Path(str(out)), "run", overwrite)) if out is not None else nullcontext)
    with folder_of() as folder:
        cb = make_progress(progress or "none")
        req = _Request(target, max_tries, cross_check, plots, (cb,) if cb else ())
        built, run, accuracy_miss = _stepped(sc, built, req, messages)
        estimate_miss = _said_after_the_run(sc, built, run, req, messages)
        result = result_of(built, run)
        result.notes, result.warnings = messages.notes, messages.warnings
        result.accuracy_target, result.accuracy_miss, result.estimate_miss = target, accuracy_miss, estimate_miss
        result.progress_shown = cb is not None
        if folder is not None:
            result.written = _write(result, folder, plots, fields, figures, messages)
    return result
