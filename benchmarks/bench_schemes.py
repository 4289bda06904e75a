"""Before/after benchmark of both schemes on the Fig. 7 case (``validation.steady_case()``).

Usage::

    python benchmarks/bench_schemes.py            # prints one table

Measures, each as the best of ``--repeats`` timings:

(a) paper scheme: wall time of one ``PaperStepper.step`` (N = 41 and 81), the mean over 200
    steps after 20 warm-up steps from the hemisphere;
(b) spectral scheme: the cost of one right-hand-side call (``ShapeEquations.rhs``) on 17 and
    41 points, for one state and for a block of as many states as there are unknowns (the
    finite-difference Jacobian's call);
(c) spectral scheme: wall time from the hemisphere until the rms curvature error against the
    analytic steady state falls below 1e-5 for good (17 points, tolerance 1e-7);
(d) spectral scheme where the growth-zone end condition acts (the extensibility
    exp(-x^2 / (2 0.7^2)), x = s / s_N, 0.36 of its peak at s_N; flow coupling 0.3): wall time of
    the transient from an oblate tip (aspect 0.8) to t = 1 at a scenario's default resolution
    (41 points, tolerance 1e-6), with its solver steps and right-hand-side calls. The Fig. 7
    case has Phi(s_N) = 0, where the condition is empty and the scheme keeps the angle unknowns.

Only public names used since before the scheme contract, so the same file times an older
checkout too (run it with that checkout first on ``sys.path``). Wall-clock: use an idle machine.
"""
from __future__ import annotations

import argparse
import time

CLOCK = time.perf_counter  # --cpu: time.process_time (for a shared, loaded machine)
SPECTRAL_OPTIONS: dict = {}  # --end-condition (left out, so that an older checkout runs too)

import numpy as np

from tipcli.core.spectral import ShapeEquations, SpectralStepper
from tipcli.core.model import GrowthModel, constant
from tipcli.core.shapes import ellipse_tip
from tipcli.core.stepper import CellState, PaperStepper
from tipcli.core.validation import steady_case


def paper_step(case, points: int, steps: int = 200, warmup: int = 20) -> float:
    state = CellState.from_outline(case.initial("hemisphere", points))
    stepper = PaperStepper(case.model, state)
    for _ in range(warmup):
        stepper.step()
    t0 = CLOCK()
    for _ in range(steps):
        stepper.step()
    return (CLOCK() - t0) / steps


def rhs_cost(case, points: int, columns: int, calls: int = 200) -> float:
    eq = ShapeEquations(case.model, points, **SPECTRAL_OPTIONS)
    x = eq.x
    phi = 0.5 * np.pi * x  # the hemisphere of arc length pi/2
    y = eq.pack(phi, 1.0)
    block = np.repeat(y[:, None], columns, axis=1) + 1e-8 * np.arange(columns)[None, :]
    arg = y if columns == 1 else block
    s_n = case.analytic.growth_length
    eq.rhs(0.0, arg, False, s_n)
    t0 = CLOCK()
    for _ in range(calls):
        eq.rhs(0.0, arg, False, s_n)
    return (CLOCK() - t0) / calls


def time_to(case, target: float, points: int = 17, tol: float = 1e-7, t_end: float = 12.0) -> float:
    """Solver time until the error falls below ``target`` and stays below it to t_end (a first
    crossing can be spurious: the error of a transient can dip under a target and rise again)."""
    init = case.initial("hemisphere", 2001)
    state = CellState.from_outline(case.initial("hemisphere", 41))
    stepper = SpectralStepper(case.model, state, tolerance=tol, points=points, initial=init, **SPECTRAL_OPTIONS)
    s = np.linspace(0.0, case.analytic.growth_length, 201)
    wall, reached = 0.0, float("nan")
    while state.time < t_end:
        t0 = CLOCK()
        stepper.step(t_end)
        wall += CLOCK() - t0
        below = case.curvature_error(s, stepper.curvature_at(s)) < target
        if below and reached != reached:  # nan: not below until now
            reached = wall
        elif not below:
            reached = float("nan")
    return reached


def open_end_model() -> GrowthModel:
    """The case of (d): the extensibility does not vanish at s_N."""
    return GrowthModel(extensibility=lambda s, t, s_n: np.exp(-0.5 * (np.asarray(s) / (0.7 * s_n)) ** 2),
                       flow_coupling=constant(0.3), turgor=lambda t: 1.0, thickness=0.5)


def open_end_transient(points: int = 41, tol: float = 1e-6, t_end: float = 1.0) -> tuple[float, int, int]:
    """(solver time, solver steps, rhs calls) of (d)."""
    length = 0.5 * np.pi
    state = CellState.from_outline(ellipse_tip(length, 0.8, 41))
    stepper = SpectralStepper(open_end_model(), state, tolerance=tol, points=points,
                              initial=ellipse_tip(length, 0.8, 1001), **SPECTRAL_OPTIONS)
    t0 = CLOCK()
    while state.time < t_end:
        stepper.step(t_end)
    wall = CLOCK() - t0
    counts = stepper.counters()
    return wall, counts["solver_steps"], counts["rhs_evaluations"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cpu", action="store_true", help="CPU time of this process instead of wall time "
                        "(set OPENBLAS_NUM_THREADS=1 so that it is one thread's)")
    parser.add_argument("--end-condition", default=None, help="the spectral scheme's end condition (outflow, "
                        "extrapolated; default: the scheme's own)")
    args = parser.parse_args(argv)
    if args.end_condition is not None:
        SPECTRAL_OPTIONS["end_condition"] = args.end_condition
    global CLOCK
    if args.cpu:
        CLOCK = time.process_time
    case = steady_case()
    rows = []
    for n in (41, 81):
        rows.append((f"paper: time per step, N = {n}", min(paper_step(case, n) for _ in range(args.repeats)), "ms"))
    for n in (17, 41):
        m = n + (0 if args.end_condition == "outflow" else 1)  # unknowns: n - 1 angles (and q_N) and z_tip
        rows.append((f"spectral: rhs, 1 state, {n} points", min(rhs_cost(case, n, 1) for _ in range(args.repeats)), "us"))
        rows.append((f"spectral: rhs, {m} states, {n} points",
                     min(rhs_cost(case, n, m) for _ in range(args.repeats)), "us"))
    rows.append(("spectral: time to 1e-5 (17 points, tol 1e-7)", min(time_to(case, 1e-5) for _ in range(args.repeats)),
                 "ms"))
    runs = [open_end_transient() for _ in range(args.repeats)]
    best = min(runs)
    rows.append((f"spectral, end condition acting: transient to t = 1 (41 points, tol 1e-6; {best[1]} steps, "
                 f"{best[2]} rhs calls)", best[0], "ms"))
    for name, value, unit in rows:
        scale = 1e3 if unit == "ms" else 1e6
        print(f"| {name} | {value * scale:.3g} {unit} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
