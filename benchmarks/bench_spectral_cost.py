"""Unit costs of the spectral scheme against its points, for its cost model (``core/cost.py``).

For each number of collocation points N it times, in CPU seconds of this process (one BLAS
thread; the best of a few repeats, so that a loaded machine disturbs it little):

- the set-up: the scheme built on the main job (``scenarios/fucus.toml``), operators included;
- one right-hand side (one state), one finite-difference Jacobian (all N + 2 columns in one
  vectorised call), one factorisation of the iteration matrix;

then fits each as c2 m^2 + c3 m^3 (m unknowns) and prints the coefficients beside those in
``tipcli/core/cost.py``, and the model's prediction of the main job against a measured run.

Usage: python benchmarks/bench_spectral_cost.py [--points 129 257 513 1025] [--run 257]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "fucus.toml"


def cpu(fn, repeats=3):
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        fn()
        best = min(best, time.process_time() - start)
    return best


def unit_costs(n: int) -> dict:
    from tipcli.core import chebyshev
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    sc = lambda: load_scenario(SCENARIO, [f"numerics.points={n}", "numerics.scheme=spectral"])  # noqa: E731

    def setup():
        chebyshev.half_chebyshev.cache_clear()
        build(sc())

    out = {"setup": cpu(setup, 2)}
    stepper = build(sc()).stepper
    y = stepper._vector()
    eq = stepper.eq
    m = len(y)

    def rhs():
        eq.rhs(0.0, y[:, None], False, stepper._s_n)

    many = np.repeat(y[:, None], m, axis=1) + 1e-8 * np.eye(m)

    def jacobian():
        eq.rhs(0.0, many, False, stepper._s_n)

    def factor():
        if m <= 128:
            np.linalg.inv(np.eye(m) - 1e-3 * many)
        else:
            from scipy.linalg import lu_factor

            lu_factor(np.eye(m) - 1e-3 * many, check_finite=False)

    out.update(rhs=cpu(rhs, 5), jacobian=cpu(jacobian), lu=cpu(factor), unknowns=m)
    return out


def fit(ms, values):
    """Least-squares c2, c3 of c2 m^2 + c3 m^3, relative errors weighted alike."""
    ms = np.asarray(ms, float)
    values = np.asarray(values, float)
    A = np.column_stack((ms ** 2, ms ** 3)) / values[:, None]
    c, *_ = np.linalg.lstsq(A, np.ones_like(values), rcond=None)
    return np.maximum(c, 0.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, nargs="+", default=[129, 257, 385, 513, 769, 1025])
    ap.add_argument("--run", type=int, nargs="*", default=[257, 513], help="points of measured main-job runs")
    ap.add_argument("--no-units", action="store_true", help="only the measured runs")
    args = ap.parse_args(argv)
    from tipcli.core import cost

    print(f"load average {os.getloadavg()[0]:.2f}; CPU seconds, best of repeats")
    rows = []
    for n in ([] if args.no_units else args.points):
        u = unit_costs(n)
        rows.append((n, u))
        print(f"N = {n:5d} (m = {u['unknowns']}): set-up {u['setup']:.4f} s, rhs {u['rhs'] * 1e3:.3f} ms, "
              f"Jacobian {u['jacobian']:.4f} s, factorisation {u['lu']:.4f} s")
    ms = [u["unknowns"] for _, u in rows]
    for key in ("setup", "rhs", "jacobian", "lu") if rows else ():
        c2, c3 = fit(ms, [u[key] for _, u in rows])
        model = cost.SPECTRAL_UNIT_COSTS[key]
        print(f"{key:9s} fitted c2 = {c2:.3e}, c3 = {c3:.3e}   (core/cost.py: c2 = {model[0]:.3e}, c3 = {model[1]:.3e})")
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    for n in args.run:
        start = time.process_time()
        built = build(load_scenario(SCENARIO, [f"numerics.points={n}", "numerics.scheme=spectral"]))
        simulate(built)
        spent = time.process_time() - start
        c = built.stepper.counters()
        predicted = cost.spectral_cost(n, c)
        print(f"main job at N = {n}: {spent:.2f} s CPU measured, {predicted.seconds:.2f} s predicted from its "
              f"own counts ({c['solver_steps']} steps, {c['jacobian_evaluations']} Jacobians, "
              f"{c['lu_decompositions']} factorisations, {c['rhs_evaluations']} right-hand sides)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
