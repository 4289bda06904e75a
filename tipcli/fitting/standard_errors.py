"""The uncertainty of a fit: standard errors and correlations from the Jacobian at the optimum,
the identifiability statements, and the checks of the runs' discretisation and of the
finite-difference Jacobian."""
from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from ..common.errors import ScenarioError
from ..extensions.schemes import SCHEMES, tolerance_controlled
from .problem import FIT_TOLERANCE, Problem, RunFailed
from .runs import FitRuns

CORRELATION_LIMIT = 0.99     # |correlation| above this: the two parameters are not told apart
SINGULAR_LIMIT = 1e-3        # smallest / largest singular value of the column-scaled Jacobian


def newey_west_lags(n: int) -> int:
    """The Newey-West rule for the number of lags of a series of n residuals: floor(4 (n/100)^(2/9))."""
    return int(math.floor(4.0 * (max(n, 1) / 100.0) ** (2.0 / 9.0)))


def correlated_covariance(jac: np.ndarray, fun: np.ndarray, groups: Sequence[np.ndarray], dof: int) -> np.ndarray:
    """The sandwich covariance (J^T J)^-1 M (J^T J)^-1 of residuals that may be correlated with
    their neighbours inside each group (the points of one outline, in order): M sums the products
    of the score terms J_i e_i at lags up to the Newey-West number, with Bartlett weights (a
    positive semi-definite estimate); times m / dof."""
    jac = np.asarray(jac, dtype=float)
    m, n = jac.shape
    score = jac * np.asarray(fun, dtype=float)[:, None]
    meat = np.zeros((n, n))
    for g in groups:
        g = np.asarray(g, dtype=int)
        sg = score[g]
        meat += sg.T @ sg
        for lag in range(1, min(newey_west_lags(len(g)), len(g) - 1) + 1):
            w = 1.0 - lag / (newey_west_lags(len(g)) + 1.0)
            c = sg[lag:].T @ sg[:-lag]
            meat += w * (c + c.T)
    bread = np.linalg.pinv(jac.T @ jac)
    return bread @ meat @ bread * (m / max(dof, 1))



def _near_singular(jac: np.ndarray, norms: np.ndarray, live: np.ndarray, keys: Sequence[str]) -> tuple:
    """The SVD of the column-scaled Jacobian (live columns): singular values, their ratios to the
    largest, V^T, the parameters in a near-zero direction and a statement for each direction."""
    js = jac[:, live] / norms[live]  # each column scaled to unit length: the test is scale-free
    _, sv, vt = np.linalg.svd(js, full_matrices=False)
    ratio = sv / sv[0] if sv[0] > 0 else np.zeros_like(sv)
    weak, statements = set(), []
    for k in np.flatnonzero(ratio < SINGULAR_LIMIT):
        v = vt[k]
        # largest first, equal weights in the keys' order; a singular vector's sign is arbitrary:
        # the first one listed is positive
        order = sorted((i for i in range(len(v)) if abs(v[i]) > 0.1), key=lambda i: (-round(abs(v[i]), 6), i))
        if order and v[order[0]] < 0:
            v = -v
        involved = [int(live[i]) for i in order]
        weak.update(involved)
        combo = " ".join(f"{'+' if v[i] >= 0 else '-'} {abs(v[i]):.2f} {keys[live[i]]}" for i in order).lstrip("+ ")
        statements.append(f"not identifiable: a near-zero singular value ({ratio[k]:.1e} of the largest); the data "
                          f"do not determine the combination {combo} (each key scaled by its effect on the "
                          f"misfit), so {', '.join(keys[i] for i in involved)} cannot be told apart")
    return sv, ratio, vt, weak, statements


def _correlated_pairs(corr: np.ndarray, keys: Sequence[str]) -> tuple[set, list]:
    """The parameters of pairs correlated beyond CORRELATION_LIMIT, and a statement for each pair."""
    weak, statements = set(), []
    n = len(keys)
    for i in range(n):
        for j in range(i + 1, n):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_LIMIT:
                statements.append(f"{keys[i]} and {keys[j]} are correlated ({corr[i, j]:+.4f}): the data "
                                  "constrain a combination of them, not each one")
                weak.update((i, j))
    return weak, statements


def _bound_statements(active: Optional[Sequence[int]], keys: Sequence[str]) -> list:
    """A statement for each parameter that ended at one of its bounds."""
    return [f"{keys[i]} ended at its {'low' if a < 0 else 'high'} bound: the optimum may lie outside the bounds "
            "and its standard error assumes an interior optimum" for i, a in enumerate(active or ()) if a]


def uncertainty(jac: np.ndarray, fun: np.ndarray, keys: Sequence[str], x: np.ndarray, scaled: bool,
                active: Optional[Sequence[int]] = None, nuisance: int = 0,
                groups: Optional[Sequence[np.ndarray]] = None) -> dict:
    """Standard errors, correlations, singular values and plain statements from the Jacobian.

    ``scaled``: multiply the covariance by chi2/(m - n) (sigmas estimated from the residuals);
    otherwise the sigmas are taken as given (absolute). ``nuisance``: parameters solved inside
    the misfit (they use up degrees of freedom). ``groups`` (with ``scaled``): the rows of each
    series of neighbouring residuals (one outline, pole first); each standard error is then the
    larger of the independent-noise one and the one that allows each residual to correlate with
    its neighbours (``correlated_covariance``), as the points of a traced outline do.
    """
    jac = np.asarray(jac, dtype=float)
    fun = np.asarray(fun, dtype=float)
    m, n = jac.shape
    dof = m - n - nuisance
    chi2 = float(fun @ fun)
    factor = chi2 / dof if (scaled and dof > 0) else 1.0
    norms = np.linalg.norm(jac, axis=0)
    dead = norms <= 1e-12 * max(float(norms.max()) if n else 0.0, 1e-300)
    statements = [f"{keys[i]} is not identifiable: changing it does not change the misfit"
                  for i in np.flatnonzero(dead)]
    live = np.flatnonzero(~dead)
    weak: set = set()
    corr = np.full((n, n), np.nan)
    se_all = np.full(n, np.nan)
    sv = ratio = np.zeros(0)
    se_independent = se_all.copy()
    if len(live):
        sv, ratio, vt, weak, said = _near_singular(jac, norms, live, keys)
        statements += said
        cov_s = (vt.T * (1.0 / np.maximum(sv, 1e-300) ** 2)) @ vt  # (js^T js)^-1
        d = np.sqrt(np.diag(cov_s))
        corr[np.ix_(live, live)] = cov_s / np.outer(d, d)
        se_all[live] = d / norms[live] * math.sqrt(factor)
        se_independent = se_all.copy()
        if groups is not None and scaled and dof > 0:
            hac = correlated_covariance(jac[:, live], fun, groups, dof)
            se_all[live] = np.maximum(se_all[live], np.sqrt(np.maximum(np.diag(hac), 0.0)))
    paired, said = _correlated_pairs(corr, keys)
    weak |= paired
    statements += said
    # not identifiable: no meaningful standard error
    errors = [None if (dead[i] or i in weak) else float(se_all[i]) for i in range(n)]
    statements += _bound_statements(active, keys)
    return {"standard_errors": errors, "independent_standard_errors": [
                None if e is None else float(v) for e, v in zip(errors, se_independent)],
            "correlation": corr.tolist(), "singular_values": sv.tolist(),
            "relative_singular_values": ratio.tolist(), "chi2": chi2, "degrees_of_freedom": dof,
            "residual_variance_factor": factor, "statements": statements,
            "identifiable": not weak and not bool(dead.any())}


def fine_problem(problem, x) -> Optional[tuple]:
    """The problem whose runs are made at about twice the points (and, for the spectral scheme,
    a tenth of the tolerance), its points and the fit's; None when the scheme takes no more."""
    sc = problem.scenario(x)
    points = 2 * sc.numerics.points - 1
    limit = SCHEMES[sc.numerics.scheme].max_points
    if limit is not None:
        points = min(points, limit)
    if points <= sc.numerics.points:
        return None
    fine = Problem.from_spec(problem.spec())
    fine.run_overrides = [o for o in problem.run_overrides if not o.startswith("numerics.tolerance=")]
    fine.run_overrides.append(f"numerics.points={points}")
    if tolerance_controlled(sc.numerics.scheme):
        fine.run_overrides.append(f"numerics.tolerance={0.1 * (sc.numerics.tolerance or FIT_TOLERANCE)!r}")
    return fine, points, int(sc.numerics.points)


def discretisation(problem, x: np.ndarray, jac: np.ndarray, fun: np.ndarray, runs=None,
                   fine: Optional[tuple] = None) -> Optional[dict]:
    """How far the estimate moves when the runs are made at about twice the points (and a tenth
    of the spectral scheme's tolerance): one Gauss-Newton step from the optimum with the fine
    residuals, dx = -J^+ (r_fine - r). None when the finer run fails or cannot be made.
    ``runs``: where the run is made (a FitRuns; default here); ``fine``: ``fine_problem``'s."""
    fine = fine if fine is not None else fine_problem(problem, x)
    if fine is None:
        return None
    fine_pr, points, coarse = fine
    try:
        r_fine = (runs or FitRuns()).raw(fine_pr, [x])[0]
    except (RunFailed, ScenarioError):
        return None
    if r_fine is None:
        return None
    wl, wv = problem.weights()
    delta = np.concatenate((r_fine[0] * wl, r_fine[1] * wv)) - fun
    dx = -np.linalg.lstsq(jac, delta, rcond=None)[0]
    problem.runs += fine_pr.runs
    return {"points": coarse, "fine_points": int(points), "shift": dx.tolist(),
            "residual_change_rms": float(np.sqrt(np.mean(delta ** 2))), "seconds": fine_pr.run_seconds}


def jacobian_points(problem, x: np.ndarray, step: float) -> list[tuple]:
    """The points of the Jacobian check at ``x``: each parameter moved by twice the fit's step
    (backwards where that would pass its high bound), with the signed step."""
    out = []
    for i, p in enumerate(problem.free):
        h = 2.0 * step * max(1.0, abs(x[i]))
        sign = 1.0 if x[i] + h <= p.high else -1.0
        xp = np.array(x, dtype=float)
        xp[i] += sign * h
        out.append((xp, sign * h))
    return out


def check_jacobian(problem, x: np.ndarray, jac: np.ndarray, fun: np.ndarray, step: float, runs=None) -> dict:
    """Compare the Jacobian's columns with ones from twice the step (n more runs, made by
    ``runs``, default here): a smooth misfit gives nearly the same columns."""
    points = jacobian_points(problem, x, step)
    values = (runs or FitRuns()).weighted(problem, [xp for xp, _ in points])
    diffs = []
    for i, ((_, h), r) in enumerate(zip(points, values)):
        col = (r - fun) / h
        ref = np.linalg.norm(jac[:, i])
        diffs.append(float(np.linalg.norm(col - jac[:, i]) / ref) if ref > 0 else 0.0)
    return {"step": step, "doubled_step": 2 * step, "relative_difference": max(diffs) if diffs else 0.0,
            "per_parameter": dict(zip(problem.keys, diffs))}
