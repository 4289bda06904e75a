"""The studies made of many runs: the work-precision study (``tipcli accuracy``), a parameter
sweep and a fit to observed outlines (the paper's figures: ``tipcli.paper.command``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Optional, Sequence, Union

from ..accuracy import ladder as acc
from .. import fitting
from ..common.errors import EXIT_NUMERICAL, CommandError, Interrupted
from ..sweep import SweepError
from ..sweep.command import SweepOptions, run_sweep
from ..sweep.design import toml_value
from .common import (Messages, given_overrides, Overrides, PathLike, claimed, load_checked, load_plugins,
                     messages_or_quiet, override_list, quantity, scenario_file, shared_docs, write_into)

Ladder = Union[str, Sequence[float], None]


def _ladder(value: Ladder, default: tuple, cast) -> tuple:
    """A ladder given as numbers or as comma-separated text ("11,21,41")."""
    if value is None:
        return default
    try:
        items = value.split(",") if isinstance(value, str) else value
        return tuple(cast(v) for v in items if str(v).strip())
    except ValueError:
        raise CommandError(f"cannot read the ladder {value!r}: give comma-separated numbers") from None


@shared_docs
# long for its numpydoc docstring (40 lines); its code is 27 lines
def work_precision(scenario, overrides: Overrides = None, *, quick: bool = False, paper_points: Ladder = None,
                   spectral_points: Ladder = None, tolerances: Ladder = None, t_end=None, target: float = 1e-4,
                   out=None, overwrite: bool = False, plugins=(), messages: Optional[Messages] = None, log=None,
                   **old):
    """A work-precision study of both schemes (``tipcli accuracy``).

    Parameters
    ----------
    {scenario}
    {overrides_or_set}
    quick : bool, optional
        The short ladders (a few runs each).
    paper_points : str or sequence of int, optional
        The paper scheme's ladder of points ("11,21,41").
    spectral_points : str or sequence of int, optional
        The spectral scheme's ladder of points.
    tolerances : str or sequence of float, optional
        The spectral scheme's ladder of tolerances (dimensionless).
    t_end : float or str, optional
        The end time: a number in the scenario's unit of time or a quantity ("5 min").
    target : float, optional
        The relative rms curvature error the report asks what it costs to reach.
    out : str or Path, optional
        Also write accuracy.csv and accuracy.png there ("default": runs/<name>-accuracy/).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    {plugins}
    messages : Messages, optional
        Where notes, warnings and the report's lines go.
    log : callable, optional
        Where the study's progress goes (default: ``messages.out``).

    Returns
    -------
    tipcli.accuracy.ladder.Study
        Its rows, reference and report; ``written``: its folder (or None).

    Raises
    ------
    ScenarioError
        For an invalid scenario.
    CommandError
        For a ladder or end time it cannot read, or a study that fails.
    """
    messages = messages_or_quiet(messages)
    load_plugins(plugins, messages)
    wanted = override_list(given_overrides(overrides, old, "work_precision"))
    sc, _ = load_checked(scenario, wanted, messages)
    with (claimed(None if out == "default" else out, Path("runs") / f"{sc.name}-accuracy", "accuracy", overwrite)
          if out is not None else _no_folder()) as folder:
        stop = quantity(t_end, "time", sc.physical, "--t-end")
        if stop is not None and not (0 < stop < float("inf")):
            raise CommandError("--t-end: must be a positive, finite time")
        pp = _ladder(paper_points, acc.QUICK_PAPER if quick else acc.DEFAULT_PAPER, int)
        spp = _ladder(spectral_points, acc.QUICK_SPECTRAL if quick else acc.DEFAULT_SPECTRAL, int)
        tols = _ladder(tolerances, acc.QUICK_TOLERANCES if quick else acc.DEFAULT_TOLERANCES, float)
        messages.out(f"work-precision study of {sc.name}: paper N = {', '.join(map(str, pp))}; spectral N = "
                     f"{', '.join(map(str, spp))} x tolerance {', '.join(f'{t:g}' for t in tols)}")
        try:
            st = acc.study(sc.file, list(sc.overrides), pp, spp, tols, t_end=stop, target=target,
                           log=log or messages.out)
        except acc.AccuracyError as exc:
            raise CommandError(str(exc)) from None
        messages.out(f"error against: {st.reference['description']}")
        for line in acc.report_lines(st):
            messages.out(line)
        st.written, st.problems = None, []
        if folder is not None:
            st.written = write_into(folder, lambda f: acc.write_study(st, f, sc.name), messages)
            st.problems = list(folder.problems)
    return st


class _no_folder:
    """The context of a study that writes nothing: its folder is None."""

    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def _axes(table) -> list[str]:
    """Sweep axes given as {key: values} or as "K=v1,v2" strings."""
    if table is None:
        return []
    if isinstance(table, Mapping):
        return [f"{k}={','.join(toml_value(v) for v in values)}" for k, values in table.items()]
    return [table] if isinstance(table, str) else [str(v) for v in table]


# long for its numpydoc docstring (67 lines); its code is 16 lines
def parameter_sweep(scenario, *, grid=None, zipped=None, ranges=None, samples: Optional[int] = None,
                    seed: Optional[int] = None, overrides: Overrides = None, out: Optional[PathLike] = None,
                    workers: Optional[int] = None, executor: Optional[str] = None, scheduler: Optional[str] = None,
                    resume: bool = False, fail_fast: bool = False, overwrite: bool = False,
                    plots: Optional[bool] = None, gallery: bool = True, progress: str = "none", plugins=(),
                    messages: Optional[Messages] = None, **old):
    """Run a parameter sweep (``tipcli sweep``).

    Without ``grid``, ``zipped`` or ``ranges`` the scenario's own ``[sweep]`` table is swept.
    Values are in the scenario's units.

    Parameters
    ----------
    scenario : str or Path
        A scenario file, or a shipped scenario's name.
    grid : Mapping or sequence of str, optional
        Dotted key -> values (or "K=v1,v2" strings), every combination, as ``--grid``.
    zipped : Mapping or sequence of str, optional
        Dotted key -> values taken together, as ``--zip``.
    ranges : Mapping or sequence of str, optional
        "K=lo:hi" ranges sampled at random.
    samples : int, optional
        How many random members ``ranges`` makes.
    seed : int, optional
        The random seed of ``ranges``.
    overrides : Mapping or sequence of str, optional
        Dotted keys changed in every member; ``set=`` is the old spelling, still taken.
    out : str or Path, optional
        The sweep's folder (default: runs/<name>-sweep/).
    workers : int, optional
        How many members run at once.
    executor : {"local", "dask"}, optional
        Where the members run (default: "dask" with a ``scheduler``, else "local").
    scheduler : str, optional
        A dask scheduler's address.
    resume : bool, optional
        Skip the members whose results in ``out`` are complete.
    fail_fast : bool, optional
        Cancel the members not started once one fails.
    overwrite : bool, optional
        Replace an earlier sweep in ``out``.
    plots : bool, optional
        Each member's PNGs (None: the ``[sweep]`` table's ``member_figures``, false by default).
    gallery : bool, optional
        The sweep's gallery.png.
    progress : {"none", "auto", "rich", "plain"}, optional
        How the sweep's progress is shown.
    plugins : sequence of str or Path, optional
        Plugin files every member loads (they run Python code).
    messages : Messages, optional
        Where warnings go.

    Returns
    -------
    tipcli.sweep.command.SweepOutcome
        Its folder, members, records and ``exit_code``.

    Raises
    ------
    ScenarioError
        For a scenario that cannot be found.
    CommandError
        For a sweep refused (axes, folder, executor).
    Interrupted
        For Ctrl-C.

    Examples
    --------
    >>> import tipcli
    >>> outcome = tipcli.parameter_sweep("fucus", grid={"wall.flow_coupling": [0.3, 0.5]},
    ...                                  overrides={"stop.t_end": 0.5}, out="runs/fucus-sweep")
    >>> outcome.exit_code
    """
    messages = messages_or_quiet(messages)
    load_plugins((), messages)  # installed plugins: the scenario is read here before the workers read it
    kind = executor if executor is not None else ("dask" if scheduler else "local")
    opts = SweepOptions(scenario=scenario_file(scenario), out=Path(out) if out is not None else None,
                        grid=_axes(grid), zipped=_axes(zipped), ranges=_axes(ranges), samples=samples, seed=seed,
                        sets=override_list(given_overrides(overrides, old, "parameter_sweep")), workers=workers,
                        executor=kind, scheduler=scheduler, resume=resume, fail_fast=fail_fast, progress=progress,
                        overwrite=overwrite, plots=plots, gallery=gallery, plugins=list(plugins or []))
    try:
        return run_sweep(opts)
    except SweepError as exc:
        raise CommandError(str(exc)) from None
    except KeyboardInterrupt as exc:  # before or after the members ran
        if isinstance(exc, Interrupted):
            raise
        raise Interrupted("interrupted") from None


def _free_items(free) -> list[str]:
    if isinstance(free, Mapping):
        return [f"{k}={float(lo)!r}:{float(hi)!r}" for k, (lo, hi) in free.items()]
    return [free] if isinstance(free, str) else [str(v) for v in free]


def _stage(info: dict) -> str:
    """The prefix "stage 1/2, " of an iteration of a two-stage fit; nothing for one stage."""
    return f"stage {info['stage']}/{info['stages']}, " if info.get("stages", 1) > 1 else ""


def _fit_progress(messages: Messages, starts: int, quiet: bool, last: Optional[dict] = None):
    """The fit's callbacks: one line per iteration and per start on ``messages.err``; ``last``
    is given the latest iteration's record (its parameters ``x``, misfit, stage)."""
    def on_iteration(info):
        if last is not None:
            last.clear()
            last.update(info)
        if not quiet:
            messages.err(f"  {_stage(info)}iteration {info['iteration']}: misfit {info['cost']:.6g}, "
                         f"runs {info['runs']}, {info['seconds']:.1f} s")

    def on_start_done(i, record):
        if not quiet and starts > 1:
            state = ("failed: " + record.get("message", "") if record.get("x") is None
                     else f"misfit {record['cost']:.6g}")
            messages.err(f"  start {i + 1}/{starts}: {state} ({record.get('runs', 0)} runs)")

    return on_iteration, on_start_done


@dataclass
class _FitRequest:
    starts: int
    seed: int
    workers: Optional[int]
    executor: str
    scheduler: Optional[str]
    quiet: bool


def _where_it_was(problem, last: dict) -> str:
    """Where an interrupted fit had got to (its latest iteration), for the line that ends it."""
    if not last.get("x"):
        return ""
    values = ", ".join(f"{k} = {v:.6g}" for k, v in zip(problem.keys, last["x"]))
    return (f"; where it was ({_stage(last)}iteration {last['iteration']}, misfit {last['cost']:.6g}): {values} "
            "(not converged, no standard errors)")


def _run_fit(problem, sc, req: _FitRequest, messages: Messages):
    last: dict = {}
    on_iteration, on_start_done = _fit_progress(messages, req.starts, req.quiet, last)
    if not req.quiet:
        obs = problem.obs
        messages.err(f"tipcli: fitting {', '.join(problem.keys)} of {sc.name} to {len(obs.t)} points at "
                     f"{len(obs.times)} times" + (f" and {len(obs.speed)} tip speeds" if len(obs.speed) else ""))
    try:
        return fitting.run_fit(problem, starts=req.starts, seed=req.seed, workers=req.workers, executor=req.executor,
                               scheduler=req.scheduler, on_iteration=on_iteration, on_start_done=on_start_done)
    except fitting.RunFailed as exc:
        raise CommandError(f"{sc.file}: {exc}", EXIT_NUMERICAL) from None
    except SweepError as exc:  # an executor that cannot start (a missing dask, a scheduler away)
        raise CommandError(str(exc)) from None
    except KeyboardInterrupt:
        raise Interrupted("interrupted; nothing was written" + _where_it_was(problem, last), plain=True) from None


@shared_docs
# long for its numpydoc docstring (64 lines); its code is 30 lines
def fit(scenario, data: PathLike, free, *, overrides: Overrides = None, tip_speeds: Optional[PathLike] = None,
        align: str = "shift", starts: int = 1, seed: int = 0, workers: Optional[int] = None,
        executor: Optional[str] = None, scheduler: Optional[str] = None, sigma=None, speed_sigma=None,
        out: Optional[PathLike] = None, overwrite: bool = False, plots: bool = True, progress: str = "none",
        plugins=(), messages: Optional[Messages] = None, figures=None, **old):
    """Fit scenario keys to observed outlines at several times (``tipcli fit``).

    Parameters
    ----------
    {scenario}
    data : str or Path
        The observed outlines: a CSV of t,r,z[,sigma] (the scenario's units).
    free : Mapping or sequence of str
        The keys fitted and their bounds, in the scenario's units: {"wall.flow_coupling": (0.1,
        0.9)} or ["wall.flow_coupling=0.1:0.9"]; the start is the scenario's value.
    {overrides_or_set}
    tip_speeds : str or Path, optional
        Observed tip speeds: a CSV of t,speed[,sigma].
    align : {"shift", "none"}, optional
        How the runs' outlines are aligned with the observed ones.
    starts : int, optional
        How many starts (the first is the scenario's values).
    seed : int, optional
        The random seed of the other starts.
    workers : int, optional
        How many runs at once (at least 1).
    executor : {"local", "dask"}, optional
        Where the runs go (default: "dask" with a ``scheduler``, else "local").
    scheduler : str, optional
        A dask scheduler's address.
    sigma : float or str, optional
        The outline points' standard error: a length (a number, or a quantity "0.1 um").
    speed_sigma : float or str, optional
        The tip speeds' standard error: a speed.
    out : str or Path, optional
        Also write fit.json, fit.csv, residuals.csv, scenario.toml and fit.png there
        ("default": runs/<name>-fit/; see docs/fitting.md).
    overwrite : bool, optional
        Replace an earlier result in ``out``.
    plots : bool, optional
        With ``out``, also fit.png.
    progress : str, optional
        "none", or a line per iteration on ``messages.err``.
    {plugins}
    messages : Messages, optional
        Where notes and progress go.
    figures : FigureSink, optional
        A figure sink; where it is enabled, fit.png is drawn by a process forked before the fit
        (it imports matplotlib meanwhile).

    Returns
    -------
    tipcli.fitting.FitResult
        The fitted values, their intervals and misfit; ``written``: its folder (or None).

    Raises
    ------
    ScenarioError
        For an invalid scenario.
    CommandError
        For input refused, an executor that cannot start, or a run that fails (exit code 3).
    Interrupted
        For Ctrl-C (nothing is written).

    Examples
    --------
    >>> import tipcli
    >>> fitted = tipcli.fit("fucus", "obs.csv", {"wall.flow_coupling": (0.1, 0.9)})
    """
    messages = messages_or_quiet(messages)
    wanted = override_list(given_overrides(overrides, old, "fit"))
    load_plugins(plugins, messages)
    sc, _ = load_checked(scenario, wanted, messages, build=False)
    point_sigma = quantity(sigma, "length", sc.physical, "--sigma")
    v_sigma = quantity(speed_sigma, "speed", sc.physical, "--speed-sigma")
    if workers is not None and workers < 1:
        raise CommandError(f"--workers {workers}: give at least 1")
    problem = fitting.prepare(sc.file, Path(data), _free_items(free), set=wanted, speeds=tip_speeds, align=align,
                              plugins=[str(p) for p in plugins or []], sigma=point_sigma, speed_sigma=v_sigma,
                              starts=starts, seed=seed)
    for note in problem.notes:
        messages.note(note)
    kind = executor if executor is not None else ("dask" if scheduler else "local")
    req = _FitRequest(starts, seed, workers, kind, scheduler, progress == "none")
    if out is None:
        result = _run_fit(problem, sc, req, messages)
        result.written = None
        return result
    with claimed(None if out == "default" else out, Path("runs") / f"{sc.name}-fit", "fit", overwrite) as folder:
        process = fitting.fit_figure_process() if plots and figures is not None and figures.enabled else None
        try:
            result = _run_fit(problem, sc, req, messages)
            result.written = write_into(folder, lambda f: fitting.write_fit(result, f, plots=plots, figures=process),
                                        messages)
        finally:
            if process is not None:
                process.close()
        result.problems = list(folder.problems)
    return result
