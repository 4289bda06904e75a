"""Profile-likelihood intervals, where the linearised interval is not the honest one.

The linearised interval (estimate +- 2 standard errors) assumes a misfit that is quadratic
over it and an optimum inside the bounds. Where a parameter is strongly correlated with
another (|correlation| above PROFILE_CORRELATION) the misfit's valley is long and may bend, and
where the optimum lies on a bound half of that interval is not allowed. For those parameters
the fit also gives the profile-likelihood interval: the values of the parameter at which the
misfit, minimised over the other free parameters, has risen by PROFILE_LEVEL times the
residual variance (chi2 up by 4: what +- 2 standard errors are for a linear model), found on
each side by a few constrained fits, or the bound where it has not risen that far there.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from scipy.optimize import least_squares

from .optimiser import Objective
from .problem import Problem
from .runs import FitRuns

PROFILE_CORRELATION = 0.9    # |correlation| above this: the interval is profiled
PROFILE_LEVEL = 4.0          # rise of chi2 (in residual-variance units) at the interval's ends
PROFILE_STEPS = 8            # constrained fits per side, at most
PROFILE_MATCH = 0.05         # an end is found when the rise is within 5% of the level
PROFILE_DIFFERS = 0.1        # an end 10% of the linearised half-width away: the intervals differ


def profiled(unc: dict, active, keys: list) -> dict:
    """The parameters whose interval is profiled, by index, each with the reason: those with a
    standard error (a parameter the data do not determine has none, and its profile would be
    flat to the bounds) correlated with another beyond PROFILE_CORRELATION or ended at a bound."""
    corr = np.asarray(unc["correlation"], dtype=float)
    reasons = {}
    for i, key in enumerate(keys):
        if unc["standard_errors"][i] is None:
            continue
        said = []
        others = [(abs(corr[i, j]), j) for j in range(len(keys)) if j != i and np.isfinite(corr[i, j])]
        if others and max(others)[0] > PROFILE_CORRELATION:
            j = max(others)[1]
            said.append(f"correlated with {keys[j]} ({corr[i, j]:+.3f})")
        if active is not None and active[i]:
            said.append(f"ended at its {'low' if active[i] < 0 else 'high'} bound")
        if said:
            reasons[i] = " and ".join(said)
    return reasons


def _constrained(problem: Problem, k: int, theta: float, y0: np.ndarray, runs: FitRuns, step: float) -> tuple:
    """chi2 minimised over the free parameters other than ``k`` (fixed at ``theta``), and where."""
    n = len(problem.free)
    rest = [i for i in range(n) if i != k]

    def embed(y):
        full = np.empty(n)
        full[k] = theta
        full[rest] = y
        return full

    if not rest:
        r = runs.weighted(problem, [embed(np.zeros(0))])[0]
        return float(r @ r), y0
    lo = np.array([problem.free[i].low for i in rest])
    hi = np.array([problem.free[i].high for i in rest])
    objective = Objective(problem, runs, step, (lo, hi), embed=embed)
    stop = max(1e-8, 10.0 * step * step)
    options = dict(jac="2-point", bounds=(lo, hi), method="trf", diff_step=step, x_scale="jac", ftol=stop,
                   xtol=stop, max_nfev=50 * (len(rest) + 1))
    if runs.parallel:
        options["workers"] = objective.map
    res = least_squares(objective, np.clip(y0, lo, hi), **options)
    runs.drop_queued()
    return 2.0 * float(res.cost), res.x


def _next_distance(tried: list, target: float) -> float:
    """The next distance from the optimum to try, from the (distance, rise) pairs tried: between
    the nearest pair that brackets the level (linear in sqrt(rise), exact for a quadratic misfit),
    else from the quadratic through the optimum and the last point (at most four times as far)."""
    below = [t for t in tried if t[1] < target]
    above = [t for t in tried if t[1] >= target]
    if below and above:
        (d0, r0), (d1, r1) = max(below), min(above)
        s0, s1, s = math.sqrt(max(r0, 0.0)), math.sqrt(r1), math.sqrt(target)
        return d0 + (d1 - d0) * (s - s0) / (s1 - s0) if s1 > s0 else 0.5 * (d0 + d1)
    d, rise = tried[-1]
    return min(d * math.sqrt(target / max(rise, 1e-9 * target)), 4.0 * d)


def _side(problem: Problem, x: np.ndarray, k: int, sign: float, target: float, chi2_min: float, first: float,
          runs: FitRuns, step: float) -> dict:
    """One end of the profile interval of parameter ``k``, on the side ``sign``."""
    p = problem.free[k]
    bound = p.low if sign < 0 else p.high
    y = np.delete(x, k)
    d, tried = first, []
    theta, rise = float(x[k]), 0.0
    for _ in range(PROFILE_STEPS):
        theta = float(x[k] + sign * d)
        at_bound = theta <= p.low if sign < 0 else theta >= p.high
        theta = bound if at_bound else theta
        chi2, y = _constrained(problem, k, theta, y, runs, step)
        rise = chi2 - chi2_min
        if at_bound and rise < target:
            return {"end": bound, "at_bound": True, "chi2_rise": rise}
        if abs(rise - target) <= PROFILE_MATCH * target:
            break
        tried.append((abs(theta - x[k]), rise))
        d = _next_distance(tried, target)
    return {"end": theta, "at_bound": False, "chi2_rise": rise}


def profile_intervals(problem: Problem, best: dict, unc: dict, runs: Optional[FitRuns], step: float) -> dict:
    """The profile-likelihood intervals of the parameters ``profiled`` picks, by key: low and
    high ends, whether each is a bound, the chi2 rise reached there, the linearised interval
    beside it, whether the two differ, the reason and the runs it took. Empty where no parameter
    needs one."""
    runs = runs or FitRuns()
    x = np.asarray(best["x"], dtype=float)
    fun = np.asarray(best["fun"], dtype=float)
    chi2_min = float(fun @ fun)
    target = PROFILE_LEVEL * unc["residual_variance_factor"]
    errors = unc["independent_standard_errors"]
    out = {}
    for k, reason in profiled(unc, best.get("active_mask"), problem.keys).items():
        p = problem.free[k]
        se = errors[k] if errors[k] else 0.05 * (p.high - p.low)
        runs0 = problem.runs
        low = _side(problem, x, k, -1.0, target, chi2_min, 2.0 * se, runs, step)
        high = _side(problem, x, k, +1.0, target, chi2_min, 2.0 * se, runs, step)
        linear = unc["standard_errors"][k]
        out[p.key] = {"low": low["end"], "high": high["end"], "low_at_bound": low["at_bound"],
                      "high_at_bound": high["at_bound"], "chi2_rise": [low["chi2_rise"], high["chi2_rise"]],
                      "chi2_rise_wanted": target, "reason": reason,
                      "linearised": None if linear is None else [float(x[k] - 2 * linear), float(x[k] + 2 * linear)],
                      "runs": problem.runs - runs0}
        out[p.key]["differs"] = differs(out[p.key])
    return out


def differs(pr: dict) -> bool:
    """Whether a profile interval differs from the linearised one: an end at a bound, or an end
    more than PROFILE_DIFFERS of the linearised half-width from the linearised end."""
    if pr["low_at_bound"] or pr["high_at_bound"] or pr["linearised"] is None:
        return True
    low, high = pr["linearised"]
    half = 0.5 * (high - low)
    return abs(pr["low"] - low) > PROFILE_DIFFERS * half or abs(pr["high"] - high) > PROFILE_DIFFERS * half


def profile_statements(profiles: dict) -> list:
    """A sentence for each profiled parameter whose two intervals differ (``differs``): both."""
    out = []
    for key, pr in profiles.items():
        if not differs(pr):
            continue
        ends = [f"{pr['low']:.6g}" + (" (its bound)" if pr["low_at_bound"] else ""),
                f"{pr['high']:.6g}" + (" (its bound)" if pr["high_at_bound"] else "")]
        linear = (f"the linearised interval is {pr['linearised'][0]:.6g} .. {pr['linearised'][1]:.6g}"
                  if pr["linearised"] else "it has no linearised interval")
        out.append(f"{key} {pr['reason']}: its profile-likelihood interval is {ends[0]} .. {ends[1]}; {linear}")
    return out
