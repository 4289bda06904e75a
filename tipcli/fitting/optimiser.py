"""The optimiser of a fit: bounded least squares from a start, in one or two weighting stages,
from one start or several (on the sweep executors).

With a parallel ``FitRuns`` the Jacobian's columns run at once, and they start while the
optimiser waits for the misfit at a new point (it asks for the Jacobian there next whenever it
accepts the point): a run at the point and its n columns take about (n + 1) / slots runs'
time instead of n + 1. The columns are scipy's own finite differences (``least_squares``'s
``workers``), so the estimates are those of the runs one after another.
"""
from __future__ import annotations

import math
import time
from concurrent.futures import as_completed
from typing import Callable, Optional, Sequence

import numpy as np
from scipy.optimize import least_squares

try:  # scipy's finite-difference rule, to know the Jacobian's points before it asks for them
    from scipy.optimize._numdiff import approx_derivative
except ImportError:  # pragma: no cover - another scipy: the columns then start when asked for
    approx_derivative = None

from .parameters import FreeParameter
from .problem import Problem, RunFailed
from .runs import FitRuns


def difference_points(x, step: float, bounds: tuple, m: int) -> list[np.ndarray]:
    """The points at which ``least_squares`` (jac "2-point", relative step ``step``, ``bounds``,
    ``m`` residuals) evaluates its Jacobian at ``x``: scipy's own rule, recorded without a run."""
    points: list = []
    if approx_derivative is None:  # pragma: no cover
        return points
    zeros = np.zeros(m)

    def record(fun, xs):
        points.extend(np.array(v, dtype=float) for v in xs)
        return [zeros for _ in points]

    approx_derivative(lambda v: zeros, np.asarray(x, dtype=float), method="2-point", rel_step=step, f0=zeros,
                      bounds=bounds, workers=record)
    return points


class Objective:
    """The residual function of ``least_squares`` and the map of its Jacobian's columns, on
    ``runs``; with parallel runs a new point's columns are queued with it. ``embed``: the
    problem's parameter vector of the optimiser's (default: the same; a profile fixes one)."""

    def __init__(self, problem: Problem, runs: FitRuns, step: float, bounds: tuple,
                 embed: Optional[Callable] = None):
        self.problem, self.runs, self.step, self.bounds = problem, runs, step, bounds
        self.embed = embed or (lambda y: np.asarray(y, dtype=float))
        self._m = len(problem.obs.t) + len(problem.obs.speed)

    def columns(self, x) -> list[np.ndarray]:
        """The points of the Jacobian at ``x`` (``difference_points``), in the problem's parameters."""
        return [self.embed(p) for p in difference_points(x, self.step, self.bounds, self._m)]

    def __call__(self, x) -> np.ndarray:
        if self.runs.parallel:
            self.runs.prefetch(self.problem, [self.embed(x)] + self.columns(x), replace=True)
        return self.runs.weighted(self.problem, [self.embed(x)])[0]

    def map(self, fun, xs) -> list[np.ndarray]:
        """``workers`` of ``least_squares``: the residuals at the Jacobian's points (``fun``, the
        optimiser's wrapper of this objective, is not shipped: the runs are)."""
        return self.runs.weighted(self.problem, [self.embed(x) for x in xs])


def solve(problem: Problem, x0, on_iteration: Optional[Callable[[dict], None]] = None,
          max_nfev: Optional[int] = None, runs: Optional[FitRuns] = None) -> dict:
    """One least-squares fit from ``x0``: estimate, cost, Jacobian, status, runs, seconds.
    ``runs``: where the runs are made (default: here, one after another)."""
    lo = np.array([p.low for p in problem.free])
    hi = np.array([p.high for p in problem.free])
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    start = time.perf_counter()
    runs0 = problem.runs
    it = {"n": 0}

    def callback(intermediate_result):
        it["n"] += 1
        if on_iteration is not None:
            on_iteration({"iteration": it["n"], "cost": float(intermediate_result.cost),
                          "x": np.asarray(intermediate_result.x).tolist(), "runs": problem.runs - runs0,
                          "seconds": time.perf_counter() - start})

    step = problem.diff_step()
    stop = max(1e-8, 10.0 * step * step)  # changes below ten times the scheme's tolerance are noise
    options = dict(jac="2-point", bounds=(lo, hi), method="trf", diff_step=step, x_scale="jac", ftol=stop,
                   xtol=stop, max_nfev=max_nfev or 100 * (len(x0) + 1), callback=callback)
    if runs is not None and runs.parallel:
        objective = Objective(problem, runs, step, (lo, hi))
        res = least_squares(objective, x0, workers=objective.map, **options)
        runs.drop_queued()  # the columns of a last point it did not accept
    else:
        res = least_squares(problem.residuals, x0, **options)
    return {"x": res.x.tolist(), "x0": x0.tolist(), "cost": float(res.cost), "jac": np.asarray(res.jac).tolist(),
            "fun": res.fun.tolist(), "status": int(res.status), "message": str(res.message),
            "nfev": int(res.nfev), "njev": int(res.njev or 0), "iterations": it["n"],
            "active_mask": res.active_mask.tolist(), "runs": problem.runs - runs0,
            "failed_runs": problem.failures, "seconds": time.perf_counter() - start}


def stage_record(problem: Problem, rec: dict, stage: int, weights: str) -> dict:
    """One stage of a fit: its weights, iterations, runs and misfit (in that stage's weights)."""
    fun = np.asarray(rec["fun"], dtype=float)
    wl, wv = problem.weights()
    return {"stage": stage, "weights": weights, "sigma_outline": float(1.0 / np.median(wl)) if len(wl) else None,
            "sigma_speed": float(1.0 / np.median(wv)) if len(wv) else None, "iterations": rec.get("iterations"),
            "runs": rec.get("runs"), "function_evaluations": rec.get("nfev"), "start": rec.get("x0"),
            "estimate": rec.get("x"), "cost": rec.get("cost"), "chi2": float(fun @ fun), "status": rec.get("status")}


def _reweight(problem: Problem, x, runs: Optional[FitRuns]) -> tuple[float, float]:
    """Estimate each group's sigma (outlines, speeds) from its residuals at ``x`` and weight the
    groups whose sigmas were not given by them. Returns the two sigmas."""
    obs = problem.obs
    raw = (runs or FitRuns()).raw(problem, [x])[0]
    if raw is None:
        raise RunFailed("the run at the first stage's optimum failed")
    dist, dv = raw
    n_l, n_v = len(dist), len(dv)
    share = len(problem.free) * np.array([n_l, n_v]) / (n_l + n_v)
    s_l = math.sqrt(float(dist @ dist) / max(n_l - share[0], 1.0)) or 1e-12
    s_v = math.sqrt(float(dv @ dv) / max(n_v - share[1], 1.0)) or 1e-12
    given_l, given_v = problem.weights()
    problem._weights = (np.full(n_l, 1.0 / s_l) if obs.sigma is None and problem.point_sigma is None else given_l,
                        np.full(n_v, 1.0 / s_v) if obs.speed_sigma is None and problem.speed_sigma is None
                        else given_v)
    return s_l, s_v


def fit_stages(problem: Problem, x0, on_iteration: Optional[Callable[[dict], None]] = None,
               runs: Optional[FitRuns] = None) -> dict:
    """The fit from ``x0`` in one stage (given weights) or two (outlines and tip speeds whose
    sigmas are not given): its record, with ``stages``."""
    two = not problem.sigma_given and len(problem.obs.speed) > 0
    first = "outlines and tip speeds, each group weighted by 1% of its largest value" if two else "the given weights"

    def staged(k):
        if on_iteration is None:
            return None
        return lambda info: on_iteration({**info, "stage": k, "stages": 2 if two else 1})

    rec = solve(problem, x0, on_iteration=staged(1), runs=runs)
    rec["stages"] = [stage_record(problem, rec, 1, first)]
    if not two:
        return rec
    # Two groups of residuals in different units: estimate each group's sigma from its residuals
    # at the optimum, reweight, and go on from there (stage 2; its misfit is in the new weights,
    # so it is not comparable with stage 1's).
    s_l, s_v = _reweight(problem, rec["x"], runs)
    rec2 = solve(problem, rec["x"], on_iteration=staged(2), runs=runs)
    rec2["stages"] = rec["stages"] + [stage_record(
        problem, rec2, 2, f"reweighted by the sigmas estimated at stage 1's optimum (outline {s_l:.3g}, "
                          f"speed {s_v:.3g})")]
    for k in ("runs", "seconds", "nfev", "iterations"):
        rec2[k] = rec2.get(k, 0) + rec.get(k, 0)
    return rec2


def start_points(free: Sequence[FreeParameter], n: int, seed: int) -> list[list[float]]:
    """The scenario's own values, then n - 1 points of a Latin hypercube inside the bounds."""
    pts = [[p.start for p in free]]
    if n > 1:
        rng = np.random.default_rng(seed)
        k = n - 1
        u = (np.argsort(rng.random((len(free), k)), axis=1) + rng.random((len(free), k))) / k
        for j in range(k):
            pts.append([p.low + (p.high - p.low) * (0.05 + 0.9 * u[i, j]) for i, p in enumerate(free)])
    return pts


def _failed_start(x0, message: str) -> dict:
    return {"x": None, "x0": list(x0), "cost": math.inf, "status": -99, "message": message, "runs": 0, "seconds": 0.0}


def solve_start(spec: dict, x0: list) -> dict:
    """``solve`` in a worker process (a top-level function of plain arguments, for any
    ``concurrent.futures`` executor); never raises: a failure is returned as a record."""
    try:
        return solve(Problem.from_spec(spec), x0)
    except Exception as exc:  # the start fails, the other starts go on
        return _failed_start(x0, f"{type(exc).__name__}: {exc}")


def run_starts(problem: Problem, points: list, pool,
               on_start_done: Optional[Callable[[int, dict], None]] = None) -> list[dict]:
    """A fit from each of ``points``, each start on one worker of ``pool`` (a SweepExecutor);
    the records in the order of ``points`` (a failed start: ``x`` None)."""
    spec = problem.spec()
    futures = {pool.executor.submit(solve_start, spec, x0): i for i, x0 in enumerate(points)}
    done: dict = {}
    for fut in as_completed(futures):
        i = futures[fut]
        try:
            done[i] = fut.result()
        except Exception as exc:  # a worker died
            done[i] = _failed_start(points[i], f"worker error: {type(exc).__name__}: {exc}")
        if on_start_done:
            on_start_done(i, done[i])
    records = [done[i] for i in range(len(points))]
    problem.runs += sum(r.get("runs", 0) for r in records)
    return records
