"""On-demand benchmark of ``tipcli sweep``: members per second per core, and the fixed cost.

Usage::

    python benchmarks/bench_sweep.py                              # 200 random members, local and Dask, 1 and 2 workers
    python benchmarks/bench_sweep.py --quick                      # 20 members
    python benchmarks/bench_sweep.py --write docs/performance.md  # also write the figures into its "Sweeps" section

The sweep is a random one on Fig. 8 (``scenarios/fig8.toml``) at 21 points to t = 0.6: 200
members drawn with seed 1, the extensibility maximum uniform in [0, 0.35] and the flow coupling
in [0.3, 0.45], each writing its tables (no member figures, the default) and the sweep its
summary.csv and gallery.png.

(a) alone: the first ALONE members run one after the other in this process with the function a
    sweep worker runs (load, build, simulate, write its tables), after one warm-up member;
(b) sweeps: ``run_sweep`` (what ``tipcli sweep`` calls) for each executor (local process pool,
    local Dask cluster) and worker count, interleaved (local 1, local 2, dask 1, dask 2, and
    again with --repeats). Throughput is members per second of the members phase (from the first
    submission to the last result, the pool or cluster up) per worker; the fixed cost is the
    rest of the sweep (planning, starting and stopping the pool or cluster, the table,
    gallery.png), the whole sweep minus its members phase.

Timings are wall-clock: run it on an otherwise idle machine; the load average is recorded.
"""
from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import importlib.util
import io
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path
from _machine import cpu_model  # noqa: E402  (benchmarks/ is on sys.path when run)

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "fig8.toml"
SETS = ["numerics.points=21", "stop.t_end=0.6"]
RANGES = ["wall.extensibility.center=0:0.35", "wall.flow_coupling=0.3:0.45"]
SEED = 1
MEMBERS = 200
ALONE = 20
SECTION = "## Sweeps"
BEGIN = "<!-- bench_sweep.py: measured figures, replaced by --write -->"
END = "<!-- end of bench_sweep.py figures -->"


def machine() -> dict:
    import numpy

    try:
        import distributed

        dask_version = distributed.__version__
    except ImportError:
        dask_version = "not installed"
    return {"platform": platform.platform(), "cpu": cpu_model(), "cores": os.cpu_count(),
            "python": platform.python_version(), "numpy": numpy.__version__, "distributed": dask_version}


def load_average() -> float:
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return float("nan")


def members(n: int) -> list:
    """The overrides of the random sweep's first ``n`` members (as the sweep draws them)."""
    from tipcli.sweep.design import design_from_options, plan_members

    design = design_from_options([], [], list(RANGES), MEMBERS, SEED)
    planned, _ = plan_members(SCENARIO, design, list(SETS))
    return [m.overrides for m in planned[:n]]


def run_alone(tmp: Path, n: int) -> dict:
    """``n`` members in this process, one after the other (after a warm-up member)."""
    from tipcli.sweep.worker import preload, run_member

    preload()
    chosen = members(n)
    run_member(str(SCENARIO), SETS + list(chosen[0]), str(tmp / "warm-up"), False)
    start, cpu = time.perf_counter(), time.process_time()
    for i, overrides in enumerate(chosen):
        rec = run_member(str(SCENARIO), SETS + list(overrides), str(tmp / "alone" / str(i)), False)
        if rec["status"] not in ("completed", "stopped"):
            raise RuntimeError(f"member {overrides} {rec['status']}: {rec['stop_reason']}")
    total, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"members": n, "mean": total / n, "cpu": cpu / n}


def run_one_sweep(tmp: Path, executor: str, workers: int, n: int) -> dict:
    """One sweep of ``n`` random members through ``run_sweep`` (what ``tipcli sweep`` calls)."""
    from tipcli.sweep.command import SweepOptions, run_sweep

    out = tmp / f"sweep-{executor}-{workers}"
    shutil.rmtree(out, ignore_errors=True)
    opts = SweepOptions(scenario=SCENARIO, out=out, sets=list(SETS), workers=workers, executor=executor,
                        ranges=list(RANGES), samples=n, seed=SEED, progress="none")
    load_before = load_average()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        outcome = run_sweep(opts)
    total = time.perf_counter() - t0
    if outcome.exit_code != 0:
        bad = [r for r in outcome.records.values() if r["status"] not in ("completed", "stopped")]
        raise RuntimeError(f"{executor} x{workers}: {len(bad)} members failed, e.g. {bad[0]['stop_reason']}")
    done = len(outcome.records)
    worker_cpu = sum(r.get("cpu_seconds") or 0.0 for r in outcome.records.values())
    return {"executor": executor, "workers": workers, "members": done, "phase": outcome.run_seconds,
            "total": total, "fixed": total - outcome.run_seconds, "per_core": done / outcome.run_seconds / workers,
            "cpu": (worker_cpu + outcome.run_cpu_seconds) / done, "load": max(load_before, load_average())}


def measure(n: int, executors: list[str], repeats: int) -> dict:
    """The alone runs and every sweep, interleaved ``repeats`` times; keeps the fastest of each."""
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        load0 = load_average()
        alone = run_alone(tmp, min(ALONE, n))
        print(f"alone: {alone['members']} members, {alone['mean']:.3f} s each ({alone['cpu']:.3f} s CPU)", flush=True)
        best: dict = {}
        for _ in range(repeats):
            for executor in executors:
                for workers in (1, 2):
                    r = run_one_sweep(tmp, executor, workers, n)
                    print(f"{executor} x{workers}: members phase {r['phase']:.1f} s, whole sweep {r['total']:.1f} s, "
                          f"{r['per_core']:.2f} members/s per core, fixed cost {r['fixed']:.2f} s, "
                          f"load {r['load']:.2f}", flush=True)
                    key = (executor, workers)
                    if key not in best or r["phase"] < best[key]["phase"]:
                        best[key] = r
        return {"alone": alone, "sweeps": list(best.values()), "load_start": load0, "load_end": load_average(),
                "members": n, "repeats": repeats}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def tables(res: dict) -> str:
    alone, sweeps = res["alone"], res["sweeps"]
    lines = ["| executor | workers | members phase (s) | members/s per core | speed-up | fixed cost (s) | "
             "whole sweep (s) | CPU per member (s) | load average |", "|---|---|---|---|---|---|---|---|---|"]
    base = {s["executor"]: s for s in sweeps if s["workers"] == 1}
    for s in sweeps:
        b = base[s["executor"]]
        lines.append(f"| {s['executor']} | {s['workers']} | {s['phase']:.1f} | {s['per_core']:.2f} | "
                     f"{b['phase'] / s['phase']:.2f}x | {s['fixed']:.2f} | {s['total']:.1f} | {s['cpu']:.3f} | "
                     f"{s['load']:.2f} |")
    lines += ["", f"One member alone, in one process: {alone['mean']:.3f} s of wall time "
                  f"({1 / alone['mean']:.2f} members/s), {alone['cpu']:.3f} s of CPU time."]
    return "\n".join(lines)


def markdown(res: dict, m: dict, date: str) -> str:
    """The measured part of the Sweeps section (between the BEGIN and END markers)."""
    n = res["members"]
    return f"""{BEGIN}
Measured on {date} with `python benchmarks/bench_sweep.py` ({res['repeats']} interleaved repeat(s), the fastest
members phase of each kept). The sweep: {n} random members of Fig. 8 (`scenarios/fig8.toml`, 21 points,
t_end = 0.6; seed {SEED}, the extensibility maximum in [0, 0.35], the flow coupling in [0.3, 0.45]), each
writing its tables (no member figures), the sweep its `summary.csv` and `gallery.png`. Machine:
{m['cpu']}, {m['cores']} cores, Python {m['python']}, NumPy {m['numpy']}, distributed {m['distributed']}.
Load average (1 min): {res['load_start']:.2f} at the start, {res['load_end']:.2f} at the end, the highest seen
around each sweep in the last column.

"Members phase" runs from the first member submitted to the last result (the pool or cluster
already up); "fixed cost" is the rest of `run_sweep`: planning, starting and stopping the pool or
cluster, the table and `gallery.png`. CPU per member is the members' CPU time in the workers plus
the main process's in the members phase.

{tables(res)}
{END}
"""


def write_section(path: Path, text: str) -> None:
    """Replace the measured part of the "## Sweeps" section of ``path`` (between the markers),
    or append a new section at the end; the commentary around the markers is kept."""
    old = path.read_text(encoding="utf-8") if path.exists() else ""
    start, end = old.find(BEGIN), old.find(END)
    if start >= 0 and end > start:
        new = old[:start] + text.rstrip("\n") + old[end + len(END):]
    else:
        new = old.rstrip("\n") + f"\n\n{SECTION}\n\n" + text
    path.write_text(new, encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"20 members instead of {MEMBERS}")
    parser.add_argument("--no-dask", action="store_true", help="the local process pool only")
    parser.add_argument("--repeats", type=int, default=1, help="interleaved runs of each sweep; the fastest is kept")
    parser.add_argument("--write", metavar="PATH", help="write the figures into the Sweeps section of PATH (markdown)")
    parser.add_argument("--date", default=_dt.date.today().isoformat(), help="date written by --write")
    args = parser.parse_args()
    executors = ["local"]
    if not args.no_dask:
        if importlib.util.find_spec("distributed") is not None:
            executors.append("dask")
        else:
            print("distributed is not installed: the Dask rows are left out", file=sys.stderr)
    m = machine()
    res = measure(20 if args.quick else MEMBERS, executors, args.repeats)
    print()
    print(tables(res))
    if args.write:
        write_section(Path(args.write), markdown(res, m, args.date))
        print(f"\nwritten to {args.write}")


if __name__ == "__main__":
    main()
