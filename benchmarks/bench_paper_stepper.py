"""On-demand benchmark of ``PaperStepper`` on the Fig. 7 steady-state case.

Usage::

    python benchmarks/bench_paper_stepper.py            # N = 41, 81, 161 (and 321 for the step timing)
    python benchmarks/bench_paper_stepper.py --quick    # N = 41, 81 only
    python benchmarks/bench_paper_stepper.py --write docs/performance.md

Two measurements, both starting from the hemisphere of the Fig. 7 case
(``validation.steady_case()``, ``case.initial("hemisphere", N)``):

(a) cost of one step: the mean wall time of PaperStepper.step over a fixed number of steps
    after a short warm-up, with the stable time step of the initial state;
(b) convergence: run until the rms curvature error (``case.curvature_error``, evaluated every
    ``--check-every`` time units) first falls below ``--target``, then on to ``--t-end``;
    reports the wall time, steps and simulated time to the target, the final error and the
    observed order p = log2(e(N) / e(2N)) between successive N;
(c) discretisation floor: start from the analytic steady shape itself and run to ``--floor-t-end``,
    so that what is left is the error of the discrete steady state alone (a run from the
    hemisphere still carries a little of the decaying start-up transient at t = 5, most visibly
    on the finest grid); reports the error there, one time unit earlier, and the observed order.

The full run (N = 161 to t = 5) takes a few minutes on a laptop-class CPU; run it on an
otherwise idle machine, the timings are wall-clock.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

try:
    import scipy
except ImportError:  # pragma: no cover - scipy is a dependency of tipcli
    scipy = None

from tipcli.core.shapes import Outline
from tipcli.core.stepper import CellState, PaperStepper, stable_time_step
from tipcli.core.validation import steady_case
from _machine import cpu_model  # noqa: E402  (benchmarks/ is on sys.path when run)

FULL_STEP_POINTS = (41, 81, 161, 321)
FULL_RUN_POINTS = (41, 81, 161)
QUICK_POINTS = (41, 81)


# --------------------------------------------------------------------------- machine

def machine() -> dict:
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return {
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": getattr(scipy, "__version__", "n/a"),
    }


# --------------------------------------------------------------------------- measurements

def new_stepper(case, points: int) -> PaperStepper:
    state = CellState.from_outline(case.initial("hemisphere", points))
    return PaperStepper(case.model, state)


def time_per_step(case, points: int, steps: int, warmup: int, repeats: int) -> dict:
    """(a): mean wall time of one step, best of ``repeats`` blocks of ``steps`` steps."""
    stepper = new_stepper(case, points)
    ev0 = stepper.evaluate()
    dt0, limit0, where0 = stable_time_step(ev0, stepper.state.spacing, stepper.safety)
    for _ in range(warmup):
        stepper.step()
    blocks = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            stepper.step()
        blocks.append((time.perf_counter() - t0) / steps)
    spacing = stepper.state.spacing
    return {
        "points": points,
        "spacing": spacing,
        "dt0": dt0,
        "dt0_over_ds2": dt0 / spacing**2,
        "limit0": limit0,
        "limit0_s": where0,
        "ms_per_step": 1e3 * min(blocks),
        "ms_per_step_median": 1e3 * float(np.median(blocks)),
        "steps_timed": steps * repeats,
    }


def convergence_run(case, points: int, target: float, t_end: float, check_every: float,
                    log=print) -> dict:
    """(b): run from the hemisphere; note the first check with error < target; go on to t_end."""
    stepper = new_stepper(case, points)
    st = stepper.state

    def error() -> float:
        ev = stepper.evaluate()
        return case.curvature_error(st.s, ev.geom.kappa_s)

    e0 = error()
    reached = None
    next_check = check_every
    check_wall = 0.0  # time spent in the error checks, excluded from the stepping time
    t_start = time.perf_counter()
    last_report = t_start
    while st.time < t_end:
        report = stepper.step(t_end)
        if st.time >= next_check - 1e-12 or st.time >= t_end:
            c0 = time.perf_counter()
            e = error()
            check_wall += time.perf_counter() - c0
            while next_check <= st.time + 1e-12:
                next_check += check_every
            if reached is None and e < target:
                reached = {"wall_s": time.perf_counter() - t_start - check_wall, "steps": st.steps,
                           "time": st.time, "error": e}
            now = time.perf_counter()
            if now - last_report > 30.0:
                log(f"    N={points}: t = {st.time:.3f}, steps = {st.steps}, error = {e:.3e}, "
                    f"dt = {report.dt:.3e} ({report.limited_by})")
                last_report = now
    wall = time.perf_counter() - t_start - check_wall
    ev = stepper.evaluate()
    e_final = case.curvature_error(st.s, ev.geom.kappa_s)
    dt_final, limit_final, _ = stable_time_step(ev, st.spacing, stepper.safety)
    return {
        "points": points,
        "initial_error": e0,
        "reached": reached,
        "steps": st.steps,
        "time": st.time,
        "wall_s": wall,
        "ms_per_step": 1e3 * wall / max(st.steps, 1),
        "final_error": e_final,
        "final_dt": dt_final,
        "final_limit": limit_final,
        "tip_speed": float(ev.velocity.normal[0]),
    }


def analytic_outline(case, points: int) -> Outline:
    """The analytic steady shape on N points, on a cylinder shank two radii long."""
    shape = case.analytic
    s_n = shape.growth_length
    r, z = shape.outline_at(np.linspace(0.0, s_n, points))
    r[0] = 0.0
    radius = float(r[-1])
    spacing = s_n / (points - 1)
    n_shank = int(np.ceil(2.0 * radius / spacing))
    shank_z = z[-1] - spacing * np.arange(1, n_shank + 1)
    return Outline(r=r, z=z, shank_r=np.full(n_shank, radius), shank_z=shank_z, growth_length=s_n)


def floor_run(case, points: int, t_end: float) -> dict:
    """(c): from the analytic shape to t_end; error at t_end - 1 and at t_end."""
    state = CellState.from_outline(analytic_outline(case, points))
    stepper = PaperStepper(case.model, state)

    def error() -> float:
        ev = stepper.evaluate()
        return case.curvature_error(state.s, ev.geom.kappa_s)

    e0 = error()
    t_mid = max(t_end - 1.0, 0.0)
    t0 = time.perf_counter()
    while state.time < t_mid:
        stepper.step(t_mid)
    e_mid = error()
    while state.time < t_end:
        stepper.step(t_end)
    wall = time.perf_counter() - t0
    return {"points": points, "initial_error": e0, "t_mid": t_mid, "mid_error": e_mid, "time": state.time,
            "final_error": error(), "steps": state.steps, "wall_s": wall}


def observed_orders(runs: list[dict]) -> list[tuple[int, int, float]]:
    out = []
    for a, b in zip(runs, runs[1:]):
        p = math.log2(a["final_error"] / b["final_error"]) if b["final_error"] > 0 else math.nan
        out.append((a["points"], b["points"], p))
    return out


# --------------------------------------------------------------------------- output

def _fmt_reached(r: dict, key: str, fmt: str) -> str:
    return "not reached" if r["reached"] is None else format(r["reached"][key], fmt)


def step_table(rows: list[dict]) -> list[list[str]]:
    head = ["N", "ds", "dt at start", "dt/ds^2", "limited by", "ms/step (best)", "ms/step (median)"]
    body = [[str(r["points"]), f"{r['spacing']:.4g}", f"{r['dt0']:.3e}", f"{r['dt0_over_ds2']:.4f}",
             f"{r['limit0']} (s = {r['limit0_s']:.3g})", f"{r['ms_per_step']:.3f}",
             f"{r['ms_per_step_median']:.3f}"] for r in rows]
    return [head] + body


def run_table(runs: list[dict], target: float, t_end: float) -> list[list[str]]:
    head = ["N", f"wall to {target:g} (s)", f"steps to {target:g}", f"t at {target:g}",
            f"steps to t={t_end:g}", f"wall to t={t_end:g} (s)", "ms/step", f"dt at t={t_end:g}",
            f"error at t={t_end:g}", "tip speed"]
    body = [[str(r["points"]), _fmt_reached(r, "wall_s", ".2f"), _fmt_reached(r, "steps", "d"),
             _fmt_reached(r, "time", ".2f"), str(r["steps"]), f"{r['wall_s']:.1f}", f"{r['ms_per_step']:.3f}",
             f"{r['final_dt']:.3e}", f"{r['final_error']:.3e}", f"{r['tip_speed']:.5f}"] for r in runs]
    return [head] + body


def floor_table(rows: list[dict]) -> list[list[str]]:
    t_end, t_mid = rows[0]["time"], rows[0]["t_mid"]
    head = ["N", "error at start", f"error at t={t_mid:g}", f"error at t={t_end:g}", "steps", "wall (s)"]
    body = [[str(r["points"]), f"{r['initial_error']:.2e}", f"{r['mid_error']:.3e}", f"{r['final_error']:.3e}",
             str(r["steps"]), f"{r['wall_s']:.1f}"] for r in rows]
    return [head] + body


def order_table(orders) -> list[list[str]]:
    return [["N -> 2N", "p = log2(e(N)/e(2N))"]] + [[f"{a} -> {b}", f"{p:.2f}"] for a, b, p in orders]


def text_table(rows: list[list[str]]) -> str:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def md_table(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "|".join("---" for _ in rows[0]) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
    return "\n".join(lines)


def machine_lines(m: dict) -> list[str]:
    return [
        f"platform: {m['platform']}",
        f"CPU: {m['cpu']}",
        f"cores: {m['cores']} (usable by this process: {m['usable_cores']})",
        f"Python {m['python']}, NumPy {m['numpy']}, SciPy {m['scipy']}",
    ]


def markdown(m: dict, args, steps: list[dict], runs: list[dict], orders, floors: list[dict], floor_orders,
             date: str) -> str:
    out = [
        "# Performance of the paper stepper",
        "",
        f"Measured on {date} with `python benchmarks/bench_paper_stepper.py"
        f"{' --quick' if args.quick else ''}` on the Fig. 7 steady-state case "
        "(`validation.steady_case()`), `PaperStepper` with its default safety 0.5 and the "
        "follow-tip boundary. The timing and convergence runs start from the hemisphere "
        "(`case.initial(\"hemisphere\", N)`), the floor runs from the analytic shape.",
        "",
        "## Machine",
        "",
    ]
    out += [f"- {line}" for line in machine_lines(m)]
    out += [
        "",
        "## Cost of one step",
        "",
        f"Mean wall time of `PaperStepper.step` over blocks of {args.steps} steps after {args.warmup} "
        f"warm-up steps (best and median of {args.repeats} blocks); `dt at start` is "
        "`stable_time_step` of the initial hemisphere.",
        "",
        md_table(step_table(steps)),
        "",
        "## Convergence to the analytic steady shape",
        "",
        f"Error = rms(kappa_s - analytic kappa_s) / analytic pole curvature, checked every "
        f"{args.check_every:g} time units (the checks are not counted in the wall times). "
        f"The first columns give the first check at which the error was below {args.target:g}.",
        "",
        md_table(run_table(runs, args.target, args.t_end)),
        "",
        "Observed order of the error at t = " + f"{args.t_end:g}:",
        "",
        md_table(order_table(orders)),
        "",
        "## Discretisation floor",
        "",
        f"Runs started from the analytic steady shape itself (sampled on N points, on a cylinder), "
        f"to t = {args.floor_t_end:g}: the error left is that of the discrete steady state.",
        "",
        md_table(floor_table(floors)),
        "",
        md_table(order_table(floor_orders)),
        "",
    ]
    return "\n".join(out)


# --------------------------------------------------------------------------- main

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="N = 41 and 81 only")
    parser.add_argument("--write", metavar="PATH", help="also write the results as markdown to PATH")
    parser.add_argument("--steps", type=int, default=200, help="steps per timing block (default 200)")
    parser.add_argument("--warmup", type=int, default=20, help="warm-up steps before timing (default 20)")
    parser.add_argument("--repeats", type=int, default=5, help="timing blocks per N (default 5)")
    parser.add_argument("--target", type=float, default=1e-3, help="error target (default 1e-3)")
    parser.add_argument("--t-end", type=float, default=5.0, help="end of the convergence runs (default 5)")
    parser.add_argument("--check-every", type=float, default=0.05,
                        help="simulated time between error checks (default 0.05)")
    parser.add_argument("--floor-t-end", type=float, default=3.0,
                        help="end of the runs from the analytic shape (default 3)")
    parser.add_argument("--date", default=_dt.date.today().isoformat(), help="date written into --write output")
    args = parser.parse_args(argv)

    step_points = QUICK_POINTS if args.quick else FULL_STEP_POINTS
    run_points = QUICK_POINTS if args.quick else FULL_RUN_POINTS

    def log(msg: str) -> None:
        print(msg, flush=True)

    m = machine()
    log("Machine")
    for line in machine_lines(m):
        log("  " + line)
    log("")

    case = steady_case()
    log(f"Fig. 7 case: s_N = {case.analytic.growth_length:.6f}, yield stress = {case.yield_stress:.6f}, "
        f"tip speed = {case.tip_speed:g}")
    log("")

    log("(a) time per step")
    steps = []
    for n in step_points:
        row = time_per_step(case, n, args.steps, args.warmup, args.repeats)
        steps.append(row)
        log(f"  N={n}: {row['ms_per_step']:.3f} ms/step, dt at start {row['dt0']:.3e}")
    log("")
    log(text_table(step_table(steps)))
    log("")

    log(f"(b) convergence from the hemisphere (target {args.target:g}, then to t = {args.t_end:g})")
    runs = []
    for n in run_points:
        t0 = time.perf_counter()
        run = convergence_run(case, n, args.target, args.t_end, args.check_every, log)
        runs.append(run)
        log(f"  N={n}: done in {time.perf_counter() - t0:.1f} s, {run['steps']} steps, "
            f"final error {run['final_error']:.3e}")
    orders = observed_orders(runs)
    log("")
    log(text_table(run_table(runs, args.target, args.t_end)))
    log("")
    log(text_table(order_table(orders)))
    log("")

    log(f"(c) discretisation floor: from the analytic shape to t = {args.floor_t_end:g}")
    floors = []
    for n in run_points:
        row = floor_run(case, n, args.floor_t_end)
        floors.append(row)
        log(f"  N={n}: done in {row['wall_s']:.1f} s, {row['steps']} steps, error {row['final_error']:.3e}")
    floor_orders = observed_orders(floors)
    log("")
    log(text_table(floor_table(floors)))
    log("")
    log(text_table(order_table(floor_orders)))

    if args.write:
        path = Path(args.write)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(markdown(m, args, steps, runs, orders, floors, floor_orders, args.date), encoding="utf-8")
        log("")
        log(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
