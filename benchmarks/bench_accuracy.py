"""Work-precision benchmark on the Fig. 7 case: what each accuracy costs with each scheme.

Usage::

    python benchmarks/bench_accuracy.py                      # the full run (a few minutes)
    python benchmarks/bench_accuracy.py --quick              # paper scheme at N = 41 only
    python benchmarks/bench_accuracy.py --markdown out.md --image docs/images/work_precision.png

Everything is measured in one run, on one machine, from the hemisphere of the Fig. 7 case
(``validation.steady_case()``, ``case.initial("hemisphere", N)``), with the error
``case.curvature_error`` (relative rms curvature error against the analytic steady state):

(a) the paper's scheme (``PaperStepper``, safety 0.5) at N = 41 and 81: the wall time until the
    error, checked every 0.05 time units (checks not timed), first falls below 1e-3 and 1e-4,
    then on to t = 5. Its error cannot fall below its discretisation floor, about C / (N - 1)^2,
    so 1e-5 needs N of about 200-300; that time is *extrapolated* from the measured runs (floor
    constant C from the N = 81 run at t = 5, N chosen so that the floor is half the target, steps
    per simulated time ~ (N - 1)^q fitted to N = 41 and 81, the cost of one step of the N = 81
    run, which makes it a lower bound, and the simulated time the start-up transient needs to
    fall below half the target, measured on the spectral scheme), and labelled as such;
(b) the spectral scheme (``SpectralStepper``, BDF): for each target, the fastest configuration
    of a small grid of (points, tolerance), the error checked after every step (checks not
    timed), best of ``--repeats`` runs;
(c) the direct steady solver (``steady_full.translating_tip``): the error and the wall time of
    one solve for each N (best of ``--repeats``), and the smallest N reaching 1e-6.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_paper_stepper import machine, machine_lines, md_table, text_table  # noqa: E402

from tipcli.core.spectral import SpectralStepper  # noqa: E402
from tipcli.core.steady_full import translating_tip  # noqa: E402
from tipcli.core.stepper import CellState, PaperStepper  # noqa: E402
from tipcli.core.validation import steady_case  # noqa: E402

TARGETS = (1e-3, 1e-4, 1e-5)
SPECTRAL_GRID = [(n, tol) for n in (9, 11, 13, 15, 17) for tol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)]
SAMPLES = np.linspace(0.0, 1.0, 201)


def paper_run(case, points: int, t_end: float, check_every: float, log) -> dict:
    """Hemisphere -> t_end; wall time when each target is first met; the error trajectory."""
    state = CellState.from_outline(case.initial("hemisphere", points))
    stepper = PaperStepper(case.model, state)
    reached, curve = {}, []
    wall, next_check, last_log = 0.0, check_every, time.perf_counter()
    while state.time < t_end:
        t0 = time.perf_counter()
        stepper.step(t_end)
        wall += time.perf_counter() - t0
        if state.time >= next_check - 1e-12 or state.time >= t_end:
            ev = stepper.evaluate()
            e = case.curvature_error(state.s, ev.geom.kappa_s)
            curve.append((wall, e, state.time))
            while next_check <= state.time + 1e-12:
                next_check += check_every
            for target in TARGETS:
                if target not in reached and e < target:
                    reached[target] = {"wall_s": wall, "time": state.time, "steps": state.steps}
            if time.perf_counter() - last_log > 30:
                log(f"    paper N={points}: t = {state.time:.2f}, error {e:.3e}, {wall:.0f} s")
                last_log = time.perf_counter()
    return {"points": points, "reached": reached, "curve": curve, "final_error": curve[-1][1], "wall_s": wall,
            "steps": state.steps, "time": state.time}


def spectral_run(case, points: int, tol: float, target: float, t_end: float = 12.0) -> dict:
    """Hemisphere until the error first falls below target (checked after every step)."""
    init = case.initial("hemisphere", 2001)
    state = CellState.from_outline(case.initial("hemisphere", 41))
    stepper = SpectralStepper(case.model, state, tolerance=tol, points=points, initial=init)
    s_n = case.analytic.growth_length
    wall, curve = 0.0, []
    while state.time < t_end:
        t0 = time.perf_counter()
        stepper.step(t_end)
        wall += time.perf_counter() - t0
        e = case.curvature_error(SAMPLES * s_n, stepper.curvature_at(SAMPLES * s_n))
        curve.append((wall, e, state.time))
        if e < target:
            c = stepper.counters()
            return {"points": points, "tolerance": tol, "wall_s": wall, "time": state.time, "steps": state.steps,
                    "rhs": c["rhs_evaluations"], "error": e, "curve": curve}
    return None


def best_spectral(case, target: float, repeats: int) -> dict:
    """The fastest (points, tolerance) of SPECTRAL_GRID reaching target: best of ``repeats`` timings."""
    best = None
    for n, tol in SPECTRAL_GRID:
        if tol > target:
            continue
        run = spectral_run(case, n, tol, target)
        if run is None:
            continue
        if best is None or run["wall_s"] < 1.5 * best["wall_s"]:
            runs = [run] + [spectral_run(case, n, tol, target) for _ in range(repeats - 1)]
            run = min(runs, key=lambda r: r["wall_s"])
            if best is None or run["wall_s"] < best["wall_s"]:
                best = run
    return best


def transient_time(curve, target: float) -> float:
    """Simulated time at which a floor-free error trajectory first drops below target."""
    for wall, e, t in curve:
        if e < target:
            return t
    return math.nan


def steady_solves(case, repeats: int) -> list[dict]:
    s = SAMPLES * case.analytic.growth_length
    rows = []
    for n in (9, 11, 13, 15, 17, 21):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            tip = translating_tip(case.model, case.analytic.growth_length, points=n)
            times.append(time.perf_counter() - t0)
        rows.append({"points": n, "error": case.curvature_error(s, tip.curvature_at(s)), "wall_s": min(times),
                     "median_s": float(np.median(times)), "iterations": tip.iterations,
                     "tip_speed_error": abs(tip.tip_speed - case.tip_speed)})
    return rows


def plot(paper_runs, spectral_best, steady_rows, extrapolated, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    for run, color in zip(paper_runs, ("tab:red", "darkred")):
        w, e, _ = zip(*run["curve"])
        ax.loglog(w, e, color=color, lw=1.4, label=f"paper N={run['points']} (error along the run)")
    for k, (target, run) in enumerate(sorted(spectral_best.items(), reverse=True)):
        if run is None:
            continue
        w, e, _ = zip(*run["curve"])
        ax.loglog(w, e, color="tab:blue", lw=1.0, alpha=0.4 + 0.15 * k)
        ax.plot(run["wall_s"], run["error"], "s", color="tab:blue")
        ax.annotate(f"N={run['points']}, tol {run['tolerance']:g}", (run["wall_s"], run["error"]),
                    textcoords="offset points", xytext=(5, -3), fontsize=7, color="tab:blue")
    ax.plot([], [], color="tab:blue", label="spectral, fastest (N, tolerance) for each target")
    if extrapolated is not None:
        ax.plot(extrapolated["wall_s"], 1e-5, "o", mfc="none", color="tab:red",
                label=f"paper, extrapolated to 1e-5 (N={extrapolated['points']})")
    ws = [r["wall_s"] for r in steady_rows]
    es = [r["error"] for r in steady_rows]
    ax.loglog(ws, es, "^-", color="tab:green", label="direct steady solver (N = 9..21)")
    for target in TARGETS:
        ax.axhline(target, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("relative rms curvature error vs the analytic steady state")
    ax.set_title("Fig. 7 case from the hemisphere: error reached against wall time", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(frameon=True, framealpha=0.9, fontsize=7.5, loc="lower right")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="paper scheme at N = 41 only (no 1e-4 timing)")
    parser.add_argument("--repeats", type=int, default=3, help="timings of each spectral/steady run (best kept)")
    parser.add_argument("--markdown", metavar="PATH", help="write the results as a markdown section to PATH")
    parser.add_argument("--image", metavar="PATH", default=None, help="save the work-precision figure to PATH")
    parser.add_argument("--date", default=_dt.date.today().isoformat())
    args = parser.parse_args(argv)

    def log(msg=""):
        print(msg, flush=True)

    m = machine()
    log("Machine")
    for line in machine_lines(m):
        log("  " + line)
    case = steady_case()
    log("")
    started = time.perf_counter()

    log("(b) spectral scheme: fastest (points, tolerance) for each target")
    spectral = {}
    for target in TARGETS + (1e-6,):
        spectral[target] = best_spectral(case, target, args.repeats)
        r = spectral[target]
        log(f"  {target:g}: N={r['points']}, tolerance {r['tolerance']:g}: {1e3 * r['wall_s']:.1f} ms, "
            f"{r['steps']} steps, {r['rhs']} rhs evaluations, t = {r['time']:.2f}")

    log("(c) direct steady solver")
    steady = steady_solves(case, max(args.repeats, 5))
    for r in steady:
        log(f"  N={r['points']}: error {r['error']:.2e}, {1e3 * r['wall_s']:.2f} ms (median "
            f"{1e3 * r['median_s']:.2f}), {r['iterations']} Newton iterations")

    log("(a) paper scheme from the hemisphere to t = 5")
    paper = []
    for n in ((41,) if args.quick else (41, 81)):
        run = paper_run(case, n, 5.0, 0.05, log)
        paper.append(run)
        hits = ", ".join(f"{t:g}: {v['wall_s']:.2f} s (t = {v['time']:.2f})" for t, v in run["reached"].items())
        log(f"  N={n}: {run['steps']} steps, {run['wall_s']:.1f} s to t = 5, final error {run['final_error']:.3e}; "
            f"{hits}")

    # Extrapolation of the paper scheme to 1e-5.
    extrap = None
    if len(paper) >= 2:
        a, b = paper[-2], paper[-1]
        floor_c = b["final_error"] * (b["points"] - 1) ** 2
        # Steps per simulated time scale with (N - 1)^q (q = 2: the stable step ~ ds^2); the cost of
        # one step is taken from the N = 81 run (it grows slowly with N, so this is a lower bound).
        q = math.log((b["steps"] / b["time"]) / (a["steps"] / a["time"])) / math.log((b["points"] - 1) / (a["points"] - 1))
        n_needed = int(math.ceil(math.sqrt(2.0 * floor_c / 1e-5))) + 1  # floor at half the target
        t_needed = transient_time(spectral[1e-6]["curve"], 0.5e-5) if spectral.get(1e-6) else math.nan
        per_step = b["wall_s"] / b["steps"]
        steps = b["steps"] / b["time"] * ((n_needed - 1) / (b["points"] - 1)) ** q * t_needed
        wall = per_step * steps
        extrap = {"points": n_needed, "wall_s": wall, "floor_constant": floor_c, "q": q, "t_needed": t_needed,
                  "steps": steps, "ms_per_step": 1e3 * per_step}
        log(f"  paper to 1e-5, extrapolated: N = {n_needed} (floor {floor_c:.3f}/(N-1)^2 at half the target), "
            f"steps per simulated time ~ (N-1)^{q:.2f}, transient needs t = {t_needed:.2f}: {steps:.3g} steps "
            f"at {1e3 * per_step:.3f} ms (the N = 81 cost): at least {wall:.0f} s")

    rows = [["target", "paper", "paper N", "spectral", "spectral N, tolerance", "ratio paper/spectral"]]
    for target in TARGETS:
        sp = spectral[target]
        hit = None
        for run in paper:
            if target in run["reached"]:
                hit = (run["points"], run["reached"][target]["wall_s"])
                break
        if hit is None and target == 1e-5 and extrap is not None:
            p_text, p_n, p_wall = f"{extrap['wall_s']:.0f} s (extrapolated)", str(extrap["points"]), extrap["wall_s"]
        elif hit is None:
            p_text, p_n, p_wall = "not measured", "-", None
        else:
            p_text, p_n, p_wall = f"{hit[1]:.2f} s", str(hit[0]), hit[1]
        ratio = f"{p_wall / sp['wall_s']:.0f}x" if p_wall else "-"
        rows.append([f"{target:g}", p_text, p_n, f"{1e3 * sp['wall_s']:.1f} ms",
                     f"{sp['points']}, {sp['tolerance']:g}", ratio])
    st_rows = [["N", "error", "wall (best)", "wall (median)", "Newton iterations"]]
    st_rows += [[str(r["points"]), f"{r['error']:.2e}", f"{1e3 * r['wall_s']:.2f} ms", f"{1e3 * r['median_s']:.2f} ms",
                 str(r["iterations"])] for r in steady]
    first_ok = next((r for r in steady if r["error"] < 1e-6), None)
    log("")
    log(text_table(rows))
    log("")
    log(text_table(st_rows))
    if first_ok:
        log(f"direct steady solver reaches 1e-6 at N = {first_ok['points']} in {1e3 * first_ok['wall_s']:.2f} ms")
    log(f"benchmark took {time.perf_counter() - started:.0f} s")

    if args.image:
        plot(paper, spectral, steady, extrap, Path(args.image))
        log(f"wrote {args.image}")
    if args.markdown:
        lines = [f"Measured on {args.date} with `python benchmarks/bench_accuracy.py"
                 f"{' --quick' if args.quick else ''}`.", "", "Machine:", ""]
        lines += [f"- {line}" for line in machine_lines(m)]
        lines += ["", md_table(rows), "", md_table(st_rows), ""]
        Path(args.markdown).write_text("\n".join(lines), encoding="utf-8")
        log(f"wrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
