"""A fit from start to result: check the input (``prepare``), fit (``run_fit``), or both (``fit``)."""
from __future__ import annotations

import math
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from ..common.errors import ScenarioError
from ..extensions.loader import PluginError, load_file
from ..scenario.build import build
from ..scenario.load import apply_overrides, load_scenario, read_scenario_data
from ..extensions.schemes import preferred_scheme, tolerance_controlled
from ..common.units import nondimensional_note, with_unit
from ..sweep.execute import SweepExecutor, start_local_workers_early
from .observations import Observations, read_observations
from .optimiser import Objective, fit_stages, run_starts, start_points
from .parameters import FreeParameter, parse_free, scenario_value
from .problem import Problem, RunFailed
from .profile import profile_intervals, profile_statements
from .result import FitResult
from .runs import FitRuns
from .standard_errors import check_jacobian as jacobian_check
from .standard_errors import discretisation, fine_problem, jacobian_points, uncertainty
from .tracing import tracing_check

AGREE_COST = 1e-2            # starts agree: misfit within 1 % of the best ...
AGREE_SE = 2.0               # ... and every estimate within 2 standard errors of the best
ALIGNMENTS = ("shift", "none")


def _check_seed(seed, file) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ScenarioError(file, "", f"--seed must be a non-negative integer, got {seed!r}")


def _check_bound(file: Path, sets: list) -> None:
    """A bound is checked as ``tipcli check`` checks the scenario at it: loaded, then built (the
    model's limits, ranges and predicted work), not run. Raises ScenarioError."""
    build(load_scenario(file, sets))


def _check_options(file: Path, free, align: str, starts: int, seed, sigma, speed_sigma, plugins) -> None:
    """The options of a fit, before anything is loaded; ScenarioError naming the first one wrong."""
    if align not in ALIGNMENTS:
        raise ScenarioError(file, "", f"alignment must be one of {', '.join(ALIGNMENTS)}, got {align!r}")
    if not free:
        raise ScenarioError(file, "", "give at least one free parameter: --free KEY=LOW:HIGH")
    if starts < 1:
        raise ScenarioError(file, "", f"--starts must be at least 1, got {starts}")
    _check_seed(seed, file)
    for value, name in ((sigma, "--sigma"), (speed_sigma, "--speed-sigma")):
        if value is not None and not (value > 0 and math.isfinite(value)):
            raise ScenarioError(file, "", f"{name} must be a positive number, got {value:g}")
    for f in plugins:
        try:
            load_file(f)
        except PluginError as exc:
            raise ScenarioError(Path(f), "plugins", str(exc)) from None


def _free_parameters(file: Path, free: Sequence[str], sets: list, sc) -> list[FreeParameter]:
    """The free keys with their bounds and starts (the scenario's values); each bound checked."""
    raw = apply_overrides(read_scenario_data(file), sets, file)
    params: list[FreeParameter] = []
    for item in free:
        key, low, high = parse_free(item, file)
        if key in [p.key for p in params]:
            raise ScenarioError(file, key, f"--free {key} is given twice")
        start = scenario_value(raw, sc.resolved, key, file)
        if not low <= start <= high:
            raise ScenarioError(file, key, f"--free {item}: the start, the scenario's value {start:g}, lies outside "
                                           f"the bounds; widen them or set a start with --set {key}=VALUE")
        for bound, which in ((low, "low"), (high, "high")):
            try:
                _check_bound(file, sets + [f"{key}={bound!r}"])
            except ScenarioError as exc:
                raise ScenarioError(file, key, f"--free {item}: the {which} bound {bound:g} is not a valid value: "
                                               f"{exc.message}") from None
        params.append(FreeParameter(key, low, high, start))
    return params


def _check_data(data, obs: Observations, t_end: float, free: int, align: str, units=None) -> None:
    """The data lie within the scenario's time and outnumber the unknowns."""
    for times, where in ((obs.t, Path(data)), (obs.speed_t, Path(obs.speed_file or data))):
        late = times[times > t_end * (1 + 1e-12)] if times is not None else np.empty(0)
        if len(late):
            raise ScenarioError(where, "", f"the data hold times up to t = {with_unit(late.max(), 'time', units)}, "
                                           f"after the scenario's t_end = {with_unit(t_end, 'time', units)}"
                                           f"{nondimensional_note(units)}; raise it with --set stop.t_end=...")
    m = len(obs.t) + len(obs.speed)
    shifts = len(obs.times) if align == "shift" else 0
    if m <= free + shifts:
        raise ScenarioError(Path(data), "", f"too few data: {m} observations for {free} free parameters"
                                            + (f" and {shifts} axial shift{'s' * (shifts != 1)} (one per time)"
                                               if shifts else "") + "; the fit needs more observations than unknowns")


def _notes(sc) -> list[str]:
    """What of the scenario's numerics and stopping the fit does not follow."""
    notes = []
    if not tolerance_controlled(sc.numerics.scheme):
        notes.append(f"scheme '{sc.numerics.scheme}': each run is slow and its step sizes change with the "
                     f"parameters; --set numerics.scheme={preferred_scheme()} is faster and smoother")
    if sc.numerics.accuracy is not None:
        notes.append("numerics.accuracy is ignored: the fit runs at fixed resolution (numerics.points)")
    if sc.stop.rules:
        notes.append("the stopping rules are ignored: each run goes to the last observed time")
    return notes


def prepare(scenario, data, free: Sequence[str], *, set: Sequence[str] = (), speeds=None, align: str = "shift",
            plugins: Sequence[str] = (), sigma: Optional[float] = None, speed_sigma: Optional[float] = None,
            starts: int = 1, seed: int = 0) -> Problem:
    """Check the scenario, the free keys and the data and return the fit Problem (no run yet).

    ``free``: ``KEY=LOW:HIGH`` strings; the start is the scenario's own value of each key
    (refused when outside its bounds). Raises ScenarioError naming the file, key and problem.
    """
    file = Path(scenario)
    _check_options(file, free, align, starts, seed, sigma, speed_sigma, plugins)
    sc = load_scenario(file, list(set))
    params = _free_parameters(file, free, list(set), sc)
    obs = read_observations(data, speeds)
    _check_data(data, obs, sc.stop.t_end, len(params), align, sc.units)
    problem = Problem(file, list(set), params, obs, align, plugins, sigma, speed_sigma)
    problem.notes.extend(_notes(sc))
    return problem


def fit(scenario, data, free: Sequence[str], *, set: Sequence[str] = (), speeds=None, align: str = "shift",
        starts: int = 1, seed: int = 0, workers: Optional[int] = None, executor: str = "local",
        scheduler: Optional[str] = None, plugins: Sequence[str] = (), sigma: Optional[float] = None,
        speed_sigma: Optional[float] = None, on_iteration: Optional[Callable[[dict], None]] = None,
        on_start_done: Optional[Callable[[int, dict], None]] = None, check_jacobian: bool = True,
        check_discretisation: bool = True, check_profile: bool = True) -> FitResult:
    """Fit the ``free`` keys (``KEY=LOW:HIGH`` strings) of ``scenario`` to the outlines in
    ``data`` (CSV t,r,z[,sigma]) and the tip speeds in ``speeds`` (CSV t,speed[,sigma]).

    The start is the scenario's own value of each key (refused when outside its bounds);
    ``starts`` > 1 adds starts inside the bounds. The runs go to the sweep executors
    (``executor`` "local" or "dask", ``workers``; see ``run_fit``). Raises ScenarioError for
    invalid input and RunFailed when the scenario cannot be run at the start.
    """
    problem = prepare(scenario, data, free, set=set, speeds=speeds, align=align, plugins=plugins, sigma=sigma,
                      speed_sigma=speed_sigma, starts=starts)
    return run_fit(problem, starts=starts, seed=seed, workers=workers, executor=executor, scheduler=scheduler,
                   on_iteration=on_iteration, on_start_done=on_start_done, check_jacobian=check_jacobian,
                   check_discretisation=check_discretisation, check_profile=check_profile)


def uses_executor(starts: int, workers: Optional[int], executor: str, scheduler: Optional[str]) -> bool:
    """Whether a fit runs on the sweep executors: several starts, more than one worker, or Dask.
    One start with ``workers`` None or 1 runs here, one run after another."""
    return starts > 1 or (workers is not None and workers > 1) or executor == "dask" or scheduler is not None


def _solve_all(problem: Problem, starts: int, seed: int, pool, runs: FitRuns, on_iteration,
               on_start_done) -> list[dict]:
    """The records of the fit from each start; with several starts, the polish of the best last."""
    points = start_points(problem.free, starts, seed)
    if starts == 1:
        record = fit_stages(problem, points[0], on_iteration, runs)
        if on_start_done:
            on_start_done(0, record)
        return [record]
    records = run_starts(problem, points, pool, on_start_done)
    ok = [r for r in records if r.get("x") is not None]
    if not ok:
        raise RunFailed("every start failed: " + records[0].get("message", ""))
    # Polish the best start here (its Jacobian and the group weights are this process's).
    best0 = min(ok, key=lambda r: r["cost"])
    polished = fit_stages(problem, best0["x"], on_iteration, runs)
    return records + [{**polished, "x0": best0["x"], "message": "polish of the best start: " + polished["message"]}]


def _checks(problem: Problem, best: dict, runs: FitRuns, step: float, jacobian: bool, disc: bool) -> tuple:
    """The discretisation check and the Jacobian check at the optimum, their runs at once."""
    x, jac, fun = np.asarray(best["x"], dtype=float), np.asarray(best["jac"]), np.asarray(best["fun"])
    fine = fine_problem(problem, x) if disc else None
    if runs.parallel:
        if fine is not None:
            runs.prefetch(fine[0], [x])
        if jacobian:
            runs.prefetch(problem, [xp for xp, _ in jacobian_points(problem, x, step)])
    d = discretisation(problem, x, jac, fun, runs, fine) if fine is not None else None
    j = jacobian_check(problem, x, jac, fun, step, runs) if jacobian else None
    return d, j


def _tracing(problem: Problem, best: dict, sim) -> Optional[dict]:
    """The tracer's bias on the fitted model's outlines, as the estimate's move (``tracing_check``);
    None for outlines not traced by ``tipcli outline``."""
    return tracing_check(problem, np.asarray(best["x"], dtype=float), np.asarray(best["jac"]), sim)


def _error_budget(problem: Problem, unc: dict, disc: Optional[dict], checked: bool,
                  trace: Optional[dict] = None) -> tuple[list, list, list]:
    """The standard errors (noise, discretisation and the tracing's bias in quadrature), the
    noise's alone, statements."""
    noise_se = list(unc["standard_errors"])
    se, statements = list(noise_se), []
    terms = []  # (the estimate's move per key, what a large one says)
    if trace is not None:
        terms.append((trace["shift"], lambda k, b, z: (
            f"the tracing's bias on the fitted outlines (a corner the blur rounds) moves {k} by {b:+.2g} "
            f"({z:.1f} noise standard errors): carried in its standard error")))
    if disc is not None:
        terms.append((disc["shift"], lambda k, d, z: (
            f"the runs' discretisation moves {k} by {d:+.2g} ({z:.1f} noise standard errors) from "
            f"{disc['points']} to {disc['fine_points']} points: carried in its standard error; raise "
            "numerics.points to shrink it")))
    for shifts, says in terms:
        for i, k in enumerate(problem.keys):
            if noise_se[i] is not None:
                se[i] = math.hypot(se[i], shifts[i])
                if abs(shifts[i]) > 0.5 * noise_se[i]:
                    statements.append(says(k, shifts[i], abs(shifts[i]) / noise_se[i]))
    if disc is None and checked:
        statements.append("the runs' discretisation could not be checked (the run at twice the points failed or the "
                          "scheme takes no more points): the standard errors count the noise only")
    return se, noise_se, statements


def _agreement(records: list, best: dict, se: list, params: list) -> tuple[Optional[bool], list]:
    """Whether the starts agree with the best (misfit and estimates), and what to say about it."""
    if len(records) == 1:
        return None, []
    x = best["x"]
    finals = [r for r in records[:-1] if r.get("x") is not None]
    agree = True
    for r in finals:
        if r["cost"] > best["cost"] * (1 + AGREE_COST) + 1e-300:
            agree = False
            continue
        for i, p in enumerate(params):
            tol = AGREE_SE * se[i] if se[i] else 1e-3 * max(abs(x[i]), p.high - p.low)
            if abs(r["x"][i] - x[i]) > tol:
                agree = False
    if agree:
        statements = [f"the {len(finals)} starts agree: each reached the same misfit and estimates within "
                      f"{AGREE_SE:g} standard errors"]
    else:
        worse = [r for r in finals if r["cost"] > best["cost"] * (1 + AGREE_COST)]
        statements = [f"the starts do not agree: {len(worse)} of {len(finals)} ended at a higher misfit "
                      "(local minima) or at other estimates; the best is reported"]
    failed = len(records) - 1 - len(finals)
    if failed:
        statements.append(f"{failed} start(s) failed")
    return agree, statements


def _run_statements(problem: Problem, best: dict, jcheck: Optional[dict]) -> list:
    """What to say about where the optimiser stopped, failed runs and the Jacobian's smoothness."""
    statements = []
    if best.get("status") == 0:
        statements.append(f"the fit stopped at its limit of {best.get('nfev')} evaluations before converging: the "
                          "estimates are where it stopped")
    if problem.failures:
        statements.append(f"{problem.failures} run(s) failed numerically during the fit (they counted as a large "
                          "misfit)")
    if jcheck is not None and jcheck["relative_difference"] > 0.05:
        statements.append(f"the finite-difference Jacobian changes by {100 * jcheck['relative_difference']:.0f}% "
                          "when the step is doubled: the misfit is not smooth at the scheme's tolerance "
                          "(lower numerics.tolerance); the standard errors are rough")
    return statements


def _per_time(problem: Problem, sim, dist: np.ndarray, dv: np.ndarray) -> list[dict]:
    """One row per observed time: points, shift, rms and largest distance, the speeds."""
    obs = problem.obs
    rows = []
    for tk in obs.all_times:
        sel = obs.t == tk
        row = {"t": float(tk), "points": int(sel.sum()), "shift": problem.shifts.get(float(tk)) if sel.any() else None,
               "rms_distance": float(np.sqrt(np.mean(dist[sel] ** 2))) if sel.any() else None,
               "max_distance": float(np.max(np.abs(dist[sel]))) if sel.any() else None}
        vs = obs.speed_t == tk
        if vs.any():
            row["observed_speed"] = float(obs.speed[vs][0])
            row["simulated_speed"] = float(sim.speeds[float(tk)])
            row["speed_residual"] = float(dv[vs][0])
        rows.append(row)
    return rows


def _sigma_info(problem: Problem, unc: dict) -> dict:
    """The sigmas the fit used (given, or estimated from the residuals) of a point and a speed."""
    wl, wv = problem.weights()
    info = {"source": "given" if problem.sigma_given else "estimated from the residuals",
            "outline": float(1.0 / np.median(wl)) if len(wl) else None,
            "speed": float(1.0 / np.median(wv)) if len(wv) else None}
    if not problem.sigma_given:
        s = math.sqrt(unc["residual_variance_factor"])
        info["outline"] = info["outline"] * s if info["outline"] else None
        if info["speed"]:
            info["speed"] *= s
    return info


def _groups(obs: Observations) -> list[np.ndarray]:
    """The rows of each series of neighbouring residuals: each outline, and the speeds in time."""
    groups = [np.flatnonzero(obs.t == tk) for tk in obs.times]
    if len(obs.speed):
        groups.append(len(obs.t) + np.argsort(obs.speed_t))
    return groups


def _executor(starts: int, workers: Optional[int], executor: str, scheduler: Optional[str]):
    if not uses_executor(starts, workers, executor, scheduler):
        return nullcontext(None)
    return SweepExecutor(executor, workers, scheduler)


def run_fit(problem: Problem, *, starts: int = 1, seed: int = 0, workers: Optional[int] = None,
            executor: str = "local", scheduler: Optional[str] = None,
            on_iteration: Optional[Callable[[dict], None]] = None,
            on_start_done: Optional[Callable[[int, dict], None]] = None, check_jacobian: bool = True,
            check_discretisation: bool = True, check_profile: bool = True) -> FitResult:
    """Fit a prepared Problem (see ``fit``). ``check_discretisation``: one run at twice the points
    at the optimum; the estimate's move is carried in the standard errors (``discretisation``).
    ``check_profile``: the profile-likelihood interval of each parameter strongly correlated
    with another or ended at a bound (``profile.profile_intervals``; none otherwise).

    The runs: here, one after another, for one start with ``workers`` None or 1; otherwise on a
    SweepExecutor (``executor`` "local": a process pool of ``workers``, default the CPU cores;
    "dask": a Dask cluster, ``scheduler`` or a local one): the starts one per worker, and the
    Jacobian's columns (and the checks' runs) at once.
    """
    _check_seed(seed, problem.file)
    t0 = time.perf_counter()
    pooled = uses_executor(starts, workers, executor, scheduler)
    if pooled and executor == "local":
        start_local_workers_early()  # (the console entry point has started it already)
    diff_step = problem.diff_step()
    with _executor(starts, workers, executor, scheduler) as pool:
        runs = FitRuns(pool)
        try:
            _first_run(problem, runs, starts, diff_step)
            records = _solve_all(problem, starts, seed, pool, runs, on_iteration, on_start_done)
            best = records[-1]
            disc, jcheck = _checks(problem, best, runs, diff_step, check_jacobian, check_discretisation)
            sim = runs.simulated(problem, best["x"])
            trace = _tracing(problem, best, sim)
            unc = _uncertainty(problem, best)
            profiles = profile_intervals(problem, best, unc, runs, diff_step) if check_profile else {}
        finally:
            runs.close()
    result = _result(problem, records, best, sim, unc, (disc, jcheck, profiles, trace), check_discretisation,
                     diff_step, t0)
    if starts == 1:  # several starts run their fits on the workers, each one run after another
        result.critical_path_runs = runs.critical_path if runs.parallel else float(problem.runs)
        result.unused_runs = runs.unused
    return result


def _first_run(problem: Problem, runs: FitRuns, starts: int, step: float) -> None:
    """The run at the scenario's own values, before the fit (RunFailed when it fails: there is
    nothing to fit from). On parallel runs it goes to the workers with the Jacobian's points
    there, which a fit from one start asks for next: the run and its columns take about
    (n + 1) / slots runs' time."""
    x0 = [p.start for p in problem.free]
    if runs.parallel and starts == 1:
        bounds = (np.array([p.low for p in problem.free]), np.array([p.high for p in problem.free]))
        runs.prefetch(problem, [x0] + Objective(problem, runs, step, bounds).columns(x0))
    try:
        runs.run_at(problem, x0)
    except RunFailed as exc:
        raise RunFailed(f"the scenario fails at its own values: {exc}") from None


def _uncertainty(problem: Problem, best: dict) -> dict:
    """``uncertainty`` at the best record, with the fit's groups, scaling and nuisance count."""
    return uncertainty(np.asarray(best["jac"]), np.asarray(best["fun"]), problem.keys,
                       np.asarray(best["x"], dtype=float), scaled=not problem.sigma_given,
                       active=best.get("active_mask"), nuisance=problem.nuisance, groups=_groups(problem.obs))


def _result(problem: Problem, records: list, best: dict, sim, unc: dict, checks: tuple, checked: bool,
            diff_step: float, t0: float) -> FitResult:
    """The FitResult of a finished fit: the uncertainty at the best record, statements, residuals.
    ``checks``: the discretisation check, the Jacobian check and the profile intervals."""
    x = np.asarray(best["x"], dtype=float)
    keys = problem.keys
    disc, jcheck, profiles, trace = checks
    se, noise_se, said = _error_budget(problem, unc, disc, checked, trace)
    agree, agreement = _agreement(records, best, se, problem.free)
    statements = (list(unc["statements"]) + said + agreement + _run_statements(problem, best, jcheck)
                  + profile_statements(profiles))
    dist, dv = problem.raw_residuals(sim)
    return FitResult(problem=problem, free=problem.free, estimates=dict(zip(keys, x.tolist())),
                     errors=dict(zip(keys, se)), noise_errors=dict(zip(keys, noise_se)), discretisation=disc,
                     correlation=np.asarray(unc["correlation"]), uncertainty=unc, best=best, starts=records,
                     starts_agree=agree, statements=statements, per_time=_per_time(problem, sim, dist, dv),
                     point_residuals=dist, speed_residuals=dv, simulated=sim, runs=problem.runs,
                     seconds=time.perf_counter() - t0, diff_step=diff_step, jacobian_check=jcheck,
                     sigma=_sigma_info(problem, unc), shifts=dict(problem.shifts), notes=problem.notes,
                     profiles=profiles, tracing=trace)
