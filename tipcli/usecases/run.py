"""``tipcli run`` and ``tipcli.simulate``: load, check the cost, run (to an accuracy, with a
cross-check), estimate the run's own error, write the folder; and the Result it returns.

Three imports are made where they are used, for the start-up of ``tipcli run`` (each is a few
hundredths of a second, a tenth on a busy machine, that the main job does not need): the
cross-check (``--cross-check`` only) and the result's repr and tables (``tipcli.output.results``: a
Python caller's).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from contextlib import nullcontext
from typing import Any, Optional

from ..accuracy.ladder import (AccuracyError, accuracy_report, error_estimate_of_request, finished_run_estimate,
                               miss_line, misses, no_estimate, reachable, run_to_accuracy, tip_speed_note)
from ..common.errors import EXIT_INTERRUPTED, EXIT_NUMERICAL, CommandError, Interrupted
from ..output.writer import run_tables, summary_dict, write_run_folder
from ..running.progress import make_progress
from ..extensions.provenance import provenance as current_provenance
from ..extensions.schemes import scheme_after_limit
from ..running.loop import compression_status, compression_warning, simulate as step_loop
from ..scenario.build import build
from ..scenario.load import Scenario
from .common import (Messages, given_overrides, Overrides, PathLike, checked_cost, claimed, load_checked, load_plugins,
                     messages_or_quiet, override_list, shared_docs, write_into)

DEFAULT = "default"  # ``out=DEFAULT``: the command line's folder, runs/<name>/


class Result:
    """A finished run: its status, the arrays of its last state and its history.

    Made by ``simulate`` and ``open`` (not by hand). Every quantity is in the scenario's units
    (``units``). ``notes``/``warnings``: what the run said; ``problems``: figures that could not
    be drawn. A result read back from a folder (``tipcli.open``) has no ``built``/``run``.

    Parameters
    ----------
    status : str
        How the run ended: "completed", "stopped", "failed" or "interrupted".
    stop_reason : str
        Why it stopped, in words.
    scheme : str
        The scheme that ran.
    units : tipcli.common.units.Units
        The scenario's units: its system, and the unit of length, stress, time and speed
        (``units["time"]``).
    profile : dict
        Name -> array along the final meridian (the columns of profile.csv).
    history : dict
        Name -> array over the recorded steps (history.csv).
    outlines : list
        The recorded outlines as ``(t, r, z)`` (time and lengths in ``units``).
    summary : dict, optional
        What summary.json holds (``summary["columns"]``: the unit of every column); made from
        ``built`` and ``run`` on first use when not given.
    built : object, optional
        The assembled run (None for a result read back).
    run : object, optional
        The run loop's own result (None for a result read back).
    written : Path, optional
        The folder the run was written to.
    provenance : dict, optional
        The provenance written into summary.json.
    fields : dict, optional
        The fields of ``[output] fields`` over time (``t``; ``arc_length`` and each field on
        ``(t, s)``).
    """

    def __init__(self, status: str, stop_reason: str, scheme: str, units: Any, profile: dict, history: dict,
                 outlines: list, summary: Optional[dict] = None, built: Any = None, run: Any = None,
                 written: Optional[Path] = None, provenance: Optional[dict] = None, fields: Optional[dict] = None):
        self.status, self.stop_reason, self.scheme, self.units = status, stop_reason, scheme, units
        self.profile, self.history, self.outlines = profile, history, outlines
        self.fields = fields if fields is not None else {}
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
        from ..output.results import result_repr

        return result_repr(self)

    def _repr_html_(self) -> str:
        from ..output.results import result_html

        return result_html(self)

    @property
    def ok(self) -> bool:
        """True when the run completed or was stopped by a stopping rule."""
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
    def compression(self) -> Optional[dict]:
        """Where and when the wall was in compression (sigma_theta < 0: outside the membrane model;
        ``first_time``, ``first_s``, and at its most ``time``, ``s``, ``ratio`` = sigma_theta /
        sigma_s, ``extent``); None where it never was."""
        if self.run is not None:
            return getattr(self.run, "compression", None)
        return self.summary.get("compression")

    def compression_status(self) -> str:
        """The final status line's words on a wall in compression.

        Returns
        -------
        str
            "wall in compression from t = ... at s = ... (outside the membrane model)", or ""
            where the wall was never in compression (or the run was read back from its folder).
        """
        c = self.compression
        return "" if c is None or self.built is None else compression_status(c, self.built.scenario)

    @property
    def tip_speed(self) -> Optional[float]:
        """The tip speed of the last state (``units["speed"]``)."""
        if self.run is not None:
            return self.run.tip_speed
        return self.summary.get("tip_speed")

    def to_dataframe(self, table: str = "history"):
        """A table of the run as a pandas DataFrame.

        Needs pandas (``pip install "tipcli[xarray]"``).

        Parameters
        ----------
        table : {"history", "profile"}, optional
            The table: over the recorded steps, or along the final meridian.

        Returns
        -------
        pandas.DataFrame
            Its columns, with their units in ``df.attrs["units"]``.
        """
        from ..output.results import to_dataframe

        return to_dataframe(self, table)

    def to_xarray(self):
        """The run as an xarray Dataset.

        Needs xarray (``pip install "tipcli[xarray]"``).

        Returns
        -------
        xarray.Dataset
            The fields of ``[output] fields`` over time on ``(t, s)``, the rest of the final
            profile along ``s``, the history along ``step`` (times in ``t_step``); every variable's
            ``units`` and ``long_name`` in its attrs, the scenario and provenance in the Dataset's.
        """
        from ..output.fields import dataset

        return dataset(self.profile, self.history, self.summary, self.fields)

    def plot(self) -> dict:
        """The run's figures (shape, curvature, convergence) as matplotlib Figures.

        They are made directly (not through pyplot). A result read back (``tipcli.open``) draws
        them from its folder's tables and outlines (without the analytic reference curve, which
        needs the scenario built).

        Returns
        -------
        dict
            File name a run folder gives the figure -> Figure: ``r.plot()["shape.png"]``.
        """
        from ..output.plots import figures
        from ..output.results import figure_data

        return figures(figure_data(self))

    @shared_docs
    def movie(self, out: Optional[PathLike] = None) -> Path:
        """Write growth.gif of this run (see ``tipcli.movie``).

        Parameters
        ----------
        out : str or Path, optional
            The folder for the movie (default: where the run was written).

        {movie_path}

        Raises
        ------
        CommandError
            When the movie cannot be written.
        """
        return movie(self, out)

    @shared_docs
    def write(self, out: PathLike, overwrite: bool = False, plots: bool = True) -> Path:
        """Write the files of ``tipcli run`` into a folder, and fields.nc where xarray is installed.

        Parameters
        ----------
        out : str or Path
            The folder (see docs/outputs.md).
        {overwrite_kept}
        plots : bool, optional
            Also draw the figures (PNG).

        {folder_written}

        Raises
        ------
        ValueError
            For a result read back from a folder (it is written there already).
        OutputError
            When the folder is refused (exit code 2).
        """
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
                  units=sc.units, profile=profile, history=history, outlines=outlines, built=built, run=run,
                  provenance=provenance if provenance is not None else current_provenance(), fields=run.fields)


def open_run(path: PathLike) -> Result:
    """A run folder tipcli wrote, read back as a Result (``tipcli.open``).

    Parameters
    ----------
    path : str or Path
        A folder written by ``tipcli run``, ``simulate(out=...)`` or ``Result.write``.

    Returns
    -------
    Result
        Its tables, summary, units and outlines (no ``built``/``run``).

    Raises
    ------
    tipcli.output.results.ResultsError
        (a ValueError) for a folder that is not a run folder.

    Examples
    --------
    >>> import tipcli
    >>> again = tipcli.open("runs/fucus")
    >>> again.status, again.units["speed"]
    """
    from ..output.results import read_run

    return Result(**read_run(path))


@shared_docs
def movie(run, out: Optional[PathLike] = None) -> Path:
    """growth.gif of a run (``tipcli movie RUN_DIR``).

    The outline over time, the growth zone coloured by its extensibility (growth.mp4 too where
    ffmpeg is installed).

    Parameters
    ----------
    run : str, Path or Result
        A run folder tipcli wrote, or a Result.
    out : str or Path, optional
        The folder for the movie (default: the run's).

    {movie_path}

    Raises
    ------
    CommandError
        For a folder that is not a run folder, or a movie that cannot be written.

    Examples
    --------
    >>> import tipcli
    >>> gif = tipcli.movie("runs/fucus")  # runs/fucus/growth.gif
    """
    from ..output.results import make_movie

    try:
        return make_movie(run, None if out is None else Path(out))
    except (ValueError, OSError) as exc:
        raise CommandError(str(exc)) from None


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
            estimate = finished_run_estimate(built, run, sc.file, sc.overrides)
        except KeyboardInterrupt:  # the run's state is whole: it is kept, as an interrupted run's is
            estimate = no_estimate(built, "none: interrupted while the error was estimated")
            run.status = "interrupted"
            run.stop_reason = f"interrupted by the user while its error was estimated ({run.stop_reason})"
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
    movie: bool = False


def _stepped(sc, built, req: _Request, messages: Messages):
    """Run ``built`` (to the accuracy asked for: then rebuilt at the points that meet it)."""
    if req.accuracy is None:
        run = step_loop(built, callbacks=req.callbacks)
        if built.fell_back:
            messages.note(built.fell_back)
        return built, run, None
    try:
        main = run_to_accuracy(sc.file, list(sc.overrides), req.accuracy, sc.numerics.scheme,
                               callbacks=req.callbacks, log=messages.err, max_attempts=req.max_tries,
                               fallback=scheme_after_limit(sc))
    except AccuracyError as exc:
        raise CommandError(str(exc)) from None
    line, miss = accuracy_report(main.result.accuracy)
    messages.out(line)
    if miss is not None:
        messages.warning(miss)
    return main.built, main.result, miss


# A run whose points tipcli chose (the scenario does not set numerics.points, and asks for no
# accuracy) is made again at more points where its own estimate says it misses, while the runs are
# predicted to take at most REFINE_SECONDS in all; otherwise its warning says what they would be.
# Across a yield jump or front (docs/model.md section 14) the rms of kappa_s converges at order 1/2,
# out of reach of any fixed grid, and the tip speed at about first order: there a run whose tip
# speed its estimate finds more than 1% off is made again, each time at the points its estimate says
# bring the tip speed within 1% but at most twice the intervals (``tip_speed_next``), until the
# estimate finds it within 1%. Elsewhere a run whose kappa_s misses the stated accuracy, where the
# points that would meet it are within reach, is made again at them but at most twice the
# intervals (``points_next``), until its estimate meets it. A run whose tip speed falls towards
# nought (growth coming to a halt) and whose time integration's tolerance tipcli chose leaves its
# final tip speed uncertain in proportion to the tolerance (``ladder.tip_speed_uncertainty``): where
# that is more than 1%, it is made again at the tolerance that brings it within 1%
# (``ladder.tolerance_next``).
REFINE_SECONDS = 300.0


def may_run_again(sc, built) -> Optional[str]:
    """What ``check`` says of a scenario whose run may be made again at more points
    (``_made_again_finer``): its points left to tipcli and no accuracy asked for (across a
    yield place, with a scheme that converges algebraically and a yield front in its initial
    state, for its tip speed); None otherwise."""
    from ..accuracy.ladder import _algebraic
    from ..core.nonsmooth import YIELD_CAUSES

    if sc.numerics.points_given or sc.numerics.accuracy is not None:
        return None
    generic = (f"numerics.points is left to tipcli: where the run's estimate misses the stated accuracy and the "
               f"points that would meet it are within reach, the run is made again at more points (when predicted "
               f"to take at most {REFINE_SECONDS / 60:g} min in all), after the {sc.numerics.points} points "
               f"predicted here")
    if not _algebraic(sc.numerics.scheme):
        return generic
    try:
        yields = [p for p in built.stepper.places() if p.cause in YIELD_CAUSES]
    except Exception:  # a prediction never stops a check
        return generic
    if not yields:
        return generic
    return (f"numerics.points is left to tipcli and the wall has a {yields[0].cause} at s = {yields[0].s:.4g}: "
            f"where the run's estimate finds its tip speed more than 1% off there, the run is made again at more "
            f"points until it finds it within 1% (when predicted to take at most {REFINE_SECONDS / 60:g} min in "
            f"all), after the {sc.numerics.points} points predicted here")


def _next_run(sc, ran_sc, ran_built, ran_run, est: dict) -> Optional[dict]:
    """The run that ``ran_run`` (the last of ``sc``'s runs so far) is made again as, where its own
    estimate says so: {"set" (the override), "seconds" (predicted), and "points" or "tolerance"}.
    More points where the scenario leaves numerics.points to tipcli (``tip_speed_next`` across a
    yield place, else ``points_next``); else, where it leaves numerics.tolerance to tipcli, the
    finer tolerance at which the time integration leaves the tip speed within 1% (a tip speed that
    falls towards nought: ``ladder.tolerance_next``). None where the run stands."""
    from ..accuracy.ladder import tolerance_next

    if not sc.numerics.points_given:
        step = est.get("tip_speed_next") or est.get("points_next") or {}
        points, seconds = step.get("points"), step.get("seconds")
        if points is not None and seconds is not None and points > ran_sc.numerics.points:
            return {**step, "set": f"numerics.points={points}"}
    if "tolerance" not in sc.numerics.given:
        tolerance = getattr(ran_built.stepper, "tolerance", None)
        finer = tolerance_next(ran_run.wall_seconds, est, tolerance)
        if finer is not None:
            return {"set": f"numerics.tolerance={finer['tolerance']:g}", **finer}
    return None


def _made_again_finer(sc, built, run, req: _Request, messages: Messages):
    """(scenario, built, run) of the last run made again at more points or a finer tolerance
    (``_next_run``; ``REFINE_SECONDS``), the runs before it kept in its summary (``refined_from``);
    None where the first run stands (its estimate made)."""
    if req.accuracy is not None or not sc.file.is_file():
        return None
    est = error_estimate(sc, built, run)
    earlier, spent, sets = [], 0.0, []
    ran_sc, ran_built, ran_run = built.scenario, built, run
    while True:
        step = _next_run(sc, ran_sc, ran_built, ran_run, est)
        if step is None or spent + step["seconds"] > REFINE_SECONDS:
            break
        if sc.numerics.max_seconds is not None and step["seconds"] > sc.numerics.max_seconds:
            break  # the budget given would stop it: the warning says what it would need
        n = ran_sc.numerics.points
        tolerance = getattr(ran_built.stepper, "tolerance", None)
        again, note = _made_again(sc, ran_sc, ran_built, est, step, sets, req, messages, first=not earlier,
                                  allowed=REFINE_SECONDS - spent)
        if again[2].status not in ("completed", "stopped"):  # the run before it stands, said so
            finer = "tolerance" in step
            at = f"numerics.tolerance = {step['tolerance']:g}" if finer else f"numerics.points = {step['points']}"
            kept = (f"the run made again at {at} {again[2].status} ({again[2].stop_reason}); "
                    f"the results are the run's at {n} points" + (f", tolerance {tolerance:g}" if finer else ""))
            (messages.note if again[2].status == "interrupted" else messages.warning)(kept)
            ran_built.notes.extend((note, kept))
            if again[2].status == "interrupted":  # as an interrupted estimate: the whole run, said so
                what = f"tolerance {step['tolerance']:g}" if finer else f"{step['points']} points"
                ran_run.status = "interrupted"
                ran_run.stop_reason = (f"interrupted by the user while it was made again at {what} "
                                       f"({ran_run.stop_reason})")
            break
        earlier.append({"points": n, "tolerance": tolerance, "tip_speed": ran_run.tip_speed,
                        "wall_seconds": ran_run.wall_seconds, "error_estimate": est,
                        "made_again": {k: v for k, v in step.items() if k != "set"}})
        spent += max(step["seconds"], again[2].wall_seconds)  # what it was predicted to take, or took
        sets.append(step["set"])
        ran_sc, ran_built, ran_run = again
        est = error_estimate(ran_sc, ran_built, ran_run)
    if not earlier:
        return None
    first = {k: v for k, v in earlier[0].items() if k != "made_again"}
    ran_run.refined_from = {**first, "runs": [
        {"points": e["points"], "tolerance": e["tolerance"], "tip_speed": e["tip_speed"],
         "wall_seconds": e["wall_seconds"], "tip_speed_error": e["error_estimate"].get("tip_speed_error"),
         "tip_speed_uncertainty": e["error_estimate"].get("tip_speed_uncertainty"), "made_again": e["made_again"]}
        for e in earlier]}
    return ran_sc, ran_built, ran_run


def _made_again(sc, ran_sc, ran_built, est: dict, step: dict, sets: list, req: _Request, messages: Messages,
                first: bool, allowed: float) -> tuple:
    """((scenario, built, run) of ``ran_sc`` made again as ``step`` says (``_next_run``) on top of
    the earlier steps' ``sets``, the note that says so). The run may take ``allowed`` seconds of
    wall clock, what is left of REFINE_SECONDS: a prediction can fall short (the steps of an
    error-controlled run need not scale with its coarser run's), and one that goes over stops
    there, the run before it standing."""
    from ..accuracy.ladder import _duration, tip_speed_fall
    from ..extensions.schemes import run_as
    from ..scenario import load_scenario

    n = ran_sc.numerics.points
    seconds = _duration(step["seconds"])
    where = "across the yield jump" if est.get("tip_speed_place") == "yield jump" else "at the yield fronts"
    which = f"the default {n} points" if first else f"{n} points"
    if "tolerance" in step:
        tolerance, speed = ran_built.stepper.tolerance, est["tip_speed_uncertainty"]
        note = (f"the tip speed had fallen to 1/{tip_speed_fall(est, tolerance):.3g} of its largest "
                f"by the end, and the time integration's {'default ' if first else ''}tolerance {tolerance:g} left it "
                f"uncertain by about {100 * speed:.2g}%: the run was made again at numerics.tolerance = "
                f"{step['tolerance']:g} (predicted {seconds})")
    elif "tip_speed_next" not in est:
        note = (f"{which} left kappa_s about {est['value']:.2g} off by the run's estimate, above the stated "
                f"{est['stated_accuracy']:g}: the run was made again at numerics.points = {step['points']} "
                f"(predicted {seconds})")
    elif (est.get("tip_speed_next") or {}).get("check"):
        note = (f"{where} {which} left the tip speed about {100 * est['tip_speed_error']:.2g}% off by its estimate, "
                f"from a pair of runs so coarse that they can agree by chance: the run was made again at "
                f"numerics.points = {step['points']} to check it (predicted {seconds})")
    else:
        note = (f"{where} {which} left the tip speed about {100 * est['tip_speed_error']:.2g}% off (kappa_s's rms "
                f"converges there only at order 1/2, the tip speed at about first order): the run was made again "
                f"at numerics.points = {step['points']} (predicted {seconds})")
    messages.note(note)
    finer = load_scenario(sc.file, list(sc.overrides) + sets + [step["set"]], trust_plugins=not sc.unloaded_plugins)
    run_as(finer, ran_sc)  # the scheme the run before ended with (auto may have left its first choice)
    built = build(finer)
    if built.budget is not None:
        built.budget.limit_seconds(max(round(allowed, 1), 0.1), f"the {REFINE_SECONDS / 60:g} min that a default's "
                                                                 "runs made again at more points or a finer tolerance "
                                                                 "may take in all")
    again_built, again_run, _ = _stepped(finer, built, req, messages)
    again_built.notes.insert(0, note)
    return (again_built.scenario, again_built, again_run), note


def _said_after_the_run(sc, built, run, req: _Request, messages: Messages) -> Optional[dict]:
    """The run's error estimate (a warning where it misses), its cross-check and its scheme's
    notes; returns the estimate where it misses the stated accuracy."""
    if getattr(run, "compression", None) is not None:
        text = compression_warning(run.compression, sc)
        messages.warning(text)
        built.notes.append(f"warning: {text}")
    estimate = run.error_estimate if getattr(run, "error_estimate", None) is not None else error_estimate(
        sc, built, run)
    missed = estimate if req.accuracy is None and misses(estimate) else None
    if missed is not None:
        messages.warning(miss_line(estimate))
    speed = tip_speed_note(estimate, getattr(built.stepper, "tolerance", None))
    if speed is not None:
        built.notes.append(speed)  # (summary.json's notes too)
        messages.note(speed)
    if req.cross_check:
        from ..running.crosscheck import cross_check as run_cross_check

        try:
            check = run_cross_check(sc.file, list(sc.overrides), sc.numerics.scheme, run, log=messages.err)
        except KeyboardInterrupt:  # as for the estimate: the run is kept, as interrupted
            run.status = "interrupted"
            run.stop_reason = f"interrupted by the user during its cross-check ({run.stop_reason})"
            return missed
        built.notes.append(check.note())
        (messages.warning if check.disagrees else messages.note)(check.note())
    for note in built.stepper.notes():
        messages.note(note)
    return missed


def _write(result: Result, folder, plots: bool, fields: bool, figures, messages: Messages, movie: bool = False) -> Path:
    """Write the run's folder (its figures to the figure sink's process, if it has one)."""
    built, run = result.built, result.run
    if plots and (run.diagnosis or {}).get("budget"):  # the budget bounds the command, writing included
        plots = False
        messages.note("figures not drawn: the run used up its budget (the tables hold what it computed)")
    process = figures.for_run(plots) if figures is not None else None
    written = {}

    def write(f):
        written["folder"] = write_run_folder(built, run, f, plots=plots, figures=process, fields=fields,
                                             provenance=result._provenance, movie=movie)

    try:
        path = write_into(folder, write, messages)
    except KeyboardInterrupt:  # an interrupt while writing waits until the results are safe
        raise Interrupted(f"interrupted; results in {folder.path}", plain=True) from None
    finally:
        if process is not None:
            process.close()
    result.problems = list(folder.problems)
    return path


# long for its numpydoc docstring (68 lines); its code is 30 lines
def simulate(scenario, overrides: Overrides = None, *, progress: Optional[str] = None, out=None,
             overwrite: bool = False, plots: bool = True, fields: bool = True, accuracy: Optional[float] = None,
             max_tries: int = 4, cross_check: bool = False, max_seconds: Optional[float] = None,
             max_memory_mb: Optional[float] = None, plugins=(), figures=None,
             messages: Optional[Messages] = None, movie: bool = False, verbose: bool = False, **old) -> Result:
    """Run a scenario and return its Result (``tipcli run``).

    A failed run returns its Result too (``status``, ``exit_code``, ``diagnosis``).

    Parameters
    ----------
    scenario : str, Path, Mapping or Scenario
        A path, a shipped scenario's name, a dict of the TOML tables or a loaded Scenario.
    overrides : Mapping or sequence of str, optional
        Dotted keys changed, as ``--set`` takes them (a dict or ``key=value`` strings), in the
        scenario's units; ``set=`` is the old spelling, still taken.
    progress : {None, "auto", "rich", "plain"}, optional
        How progress is shown (None: quiet).
    out : str or Path, optional
        Also write the files of ``tipcli run`` there (``DEFAULT``: runs/<name>/); the folder is
        claimed before the run starts.
    overwrite : bool, optional
        Replace an earlier result in ``out`` (default: it is kept).
    plots : bool, optional
        With ``out``, also draw the figures.
    fields : bool, optional
        With ``out``, also fields.nc where xarray is installed.
    accuracy : float, optional
        A target relative rms curvature error (dimensionless); the run picks its points.
    max_tries : int, optional
        How many runs ``accuracy`` may take.
    cross_check : bool, optional
        Also run the other scheme coarsely and compare.
    max_seconds : float, optional
        The run's budget of wall time (s).
    max_memory_mb : float, optional
        The run's budget of memory (MiB; default: 3/4 of the machine's).
    plugins : sequence of str or Path, optional
        Plugin files to load first (they run Python code).
    figures : FigureSink, optional
        A figure sink (``tipcli.output.figure_process.FigureSink``; None: figures drawn in this
        process).
    messages : Messages, optional
        Where notes, warnings and lines go while it runs (default: kept on the result only).
    movie : bool, optional
        With ``out``, also growth.gif.
    verbose : bool, optional
        Progress shows the solver's own work.

    Returns
    -------
    Result
        The finished run.

    Raises
    ------
    ScenarioError
        For a scenario refused before the run (``exit_code`` 2).
    CommandError
        For other input refused before the run, or an accuracy that cannot be reached
        (``exit_code``).
    OutputError
        When ``out`` is refused.
    Interrupted
        For Ctrl-C (exit code 130).

    Examples
    --------
    >>> import tipcli
    >>> result = tipcli.simulate("fucus", overrides={"stop.t_end": 1.0, "numerics.points": 21})
    >>> result.status, result.tip_speed, result.units["speed"]
    >>> result.write("runs/fucus")
    """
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
        cb = make_progress(progress or "none", verbose)
        req = _Request(target, max_tries, cross_check, plots, (cb,) if cb else ())
        built, run, accuracy_miss = _stepped(sc, built, req, messages)
        again = _made_again_finer(sc, built, run, req, messages)
        if again is not None:
            sc, built, run = again
        estimate_miss = _said_after_the_run(sc, built, run, req, messages)
        result = result_of(built, run)
        result.notes, result.warnings = messages.notes, messages.warnings
        result.accuracy_target, result.accuracy_miss, result.estimate_miss = target, accuracy_miss, estimate_miss
        result.progress_shown = cb is not None
        if folder is not None:
            result.written = _write(result, folder, plots, fields, figures, messages, movie)
    return result
