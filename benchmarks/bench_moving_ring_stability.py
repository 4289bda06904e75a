"""Why the moving ring's steps stayed small after its edge stopped, and what the order choice does.

Runs ``scenarios/moving-ring.toml`` twice in this process (one BLAS thread): with the integrator
as it is, and with its order choice left to the error estimates alone (``BDF._stable_choices``
replaced by one that keeps every order, as before). For each run it prints the solver steps in
intervals of time with their median step and the orders used, and the CPU seconds with the load
average. For the run without the check it takes, at the first step after ``--at`` (1.2), the
Jacobian the solver holds and prints:

- the eigenvalues h lambda furthest from the negative real axis (angle in degrees) and the nodes
  (x) where their eigenvectors are largest: the element beyond the ring's outer edge, where the
  wall does not flow and the curvature is carried by the flow along the meridian only;
- for each order 2 to 5, whether the step h and 1.05 h amplify a mode (``unstable_modes``): at
  order 3 the step sits at the edge of stability, a step 5% longer would amplify the oscillation.

Usage: python benchmarks/bench_moving_ring_stability.py [--at T]
"""
from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "moving-ring.toml"
INTERVALS = [(0.0, 0.3), (0.3, 0.6), (0.6, 1.0), (1.0, 1.3), (1.3, 2.0)]


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def run(check: bool, at: float) -> dict:
    from tipcli.core import integrator
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    steps, seen = [], {}
    plain_step, plain_choices = integrator.BDF.step, integrator.BDF._stable_choices

    def step(solver):
        t0 = solver.t
        out = plain_step(solver)
        steps.append((solver.t, solver.t - t0, solver._dense_state[2]))
        if solver.t > at and not seen:
            seen.update(h=solver.t - t0, J=solver.J.copy(), t=solver.t)
        return out

    integrator.BDF.step = step
    if not check:
        integrator.BDF._stable_choices = lambda solver, order, factors, safety: factors
    try:
        built = build(load_scenario(SCENARIO, trust_plugins=True))
        before = load()
        start = time.process_time()
        result = simulate(built)
        cpu = time.process_time() - start
    finally:
        integrator.BDF.step, integrator.BDF._stable_choices = plain_step, plain_choices
    return {"steps": np.array(steps), "cpu": cpu, "t": result.state.time, "load": f"{before} -> {load()}",
            "seen": seen, "eq": built.stepper.eq}


def report(name: str, r: dict) -> None:
    a = r["steps"]
    print(f"{name}: {len(a)} steps to t = {r['t']:.6g}, {r['cpu']:.2f} s CPU  [load {r['load']}; a shared machine]")
    for lo, hi in INTERVALS:
        m = (a[:, 0] > lo) & (a[:, 0] <= hi)
        if m.any():
            orders = np.bincount(a[m, 2].astype(int), minlength=6)[1:]
            print(f"  t in ({lo}, {hi}]: {int(m.sum()):5d} steps, median step {np.median(a[m, 1]):.3g}, "
                  f"orders 1-5 {orders}")


def spectrum(r: dict) -> None:
    from tipcli.core.integrator import unstable_modes

    seen, eq = r["seen"], r["eq"]
    h, lam, vec = seen["h"], *np.linalg.eig(seen["J"])
    decaying = lam.real < 0.0
    angle = np.degrees(np.pi - np.abs(np.angle(lam)))
    print(f"at t = {seen['t']:.4f}, step h = {h:.4g}: element bounds {np.round(eq.ops.bounds, 6)}")
    order = np.argsort(-np.where(decaying & (np.abs(h * lam) > 1e-3), angle, -1.0))
    shown = set()
    for i in order[:8]:
        if lam[i].imag < 0 or len(shown) >= 4:
            continue
        shown.add(i)
        top = np.argsort(-np.abs(vec[:, i]))[:4]
        where = [f"{eq.x[eq.free[k]]:.3f}" if k < len(eq.free) else "end" for k in top]
        print(f"  h lambda = {h * lam[i].real:.4f} +- {h * lam[i].imag:.4f}i, {angle[i]:.1f} deg from the negative "
              f"real axis; largest at x = {', '.join(where)}")
    for q in range(2, 6):
        at_h = unstable_modes(q, h * lam[decaying])
        longer = unstable_modes(q, 1.05 * h * lam[decaying])
        print(f"  order {q}: amplifies a mode at h: {at_h}, at 1.05 h: {longer}")


def main(argv: list) -> None:
    at = float(argv[argv.index("--at") + 1]) if "--at" in argv else 1.2
    plain = run(False, at)
    report("order chosen by the error estimates alone", plain)
    spectrum(plain)
    checked = run(True, at)
    report("orders that would amplify a mode left out (the integrator as it is)", checked)


if __name__ == "__main__":
    main(sys.argv[1:])
