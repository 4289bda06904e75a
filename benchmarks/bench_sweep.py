"""On-demand benchmark of ``tipcli sweep``: throughput and per-member overhead.

Usage::

    python benchmarks/bench_sweep.py                              # 32 members, local and Dask, 1 and 2 workers
    python benchmarks/bench_sweep.py --quick                      # 4 members
    python benchmarks/bench_sweep.py --write docs/performance.md  # also write the figures into its "Sweeps" section

The sweep is Fig. 8 (``scenarios/fig8.toml``) at 21 points to t = 0.6: a grid of 8 positions of
the extensibility maximum x 4 flow couplings, 32 members of about a second each, with the same
files as ``tipcli run`` (PNGs included).

(a) alone: every member run one after the other in this process with the function a sweep
    worker runs (load, build, simulate, write), after one warm-up member; wall and CPU time;
(b) sweeps: ``run_sweep`` (what ``tipcli sweep`` calls) for each executor (local process pool,
    local Dask cluster) and worker count. Throughput is members per second of wall time over
    the members phase (from the first submission to the last result, the pool or cluster up)
    and over the whole sweep (planning, pool or cluster start and stop, table, gallery.png);
(c) overhead per member at 1 worker against (a): in wall time, and in CPU time (the members'
    CPU time in the workers plus the main process's CPU time in the members phase). The CPU
    figure is the one to trust on a busy machine.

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
CENTERS = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35]
COUPLINGS = [0.3, 0.35, 0.4, 0.45]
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


def grid(quick: bool) -> tuple[list[float], list[float]]:
    return (CENTERS[::4], COUPLINGS[::2]) if quick else (CENTERS, COUPLINGS)


def run_alone(tmp: Path, quick: bool) -> dict:
    """Every member in this process, one after the other (after a warm-up member)."""
    from tipcli.sweep.worker import preload, run_member

    preload()
    run_member(str(SCENARIO), SETS, str(tmp / "warm-up"), True)
    centers, couplings = grid(quick)
    sims = []
    start, cpu = time.perf_counter(), time.process_time()
    for c in centers:
        for nu in couplings:
            rec = run_member(str(SCENARIO), SETS + [f"wall.extensibility.center={c}", f"wall.flow_coupling={nu}"],
                             str(tmp / "alone" / f"{c}-{nu}"), True)
            sims.append(rec["wall_seconds"] or 0.0)
            if rec["status"] not in ("completed", "stopped"):
                raise RuntimeError(f"member center={c} nu={nu} {rec['status']}: {rec['stop_reason']}")
    total, cpu = time.perf_counter() - start, time.process_time() - cpu
    n = len(sims)
    return {"members": n, "total": total, "mean": total / n, "cpu": cpu / n, "simulate": sum(sims)}


def run_one_sweep(tmp: Path, executor: str, workers: int, quick: bool) -> dict:
    """One sweep through ``tipcli.sweep.command.run_sweep`` (what ``tipcli sweep`` calls)."""
    from tipcli.sweep.command import SweepOptions, run_sweep

    centers, couplings = grid(quick)
    out = tmp / f"sweep-{executor}-{workers}"
    shutil.rmtree(out, ignore_errors=True)
    opts = SweepOptions(scenario=SCENARIO, out=out, sets=list(SETS), workers=workers, executor=executor,
                        grid=["wall.extensibility.center=" + ",".join(map(str, centers)),
                              "wall.flow_coupling=" + ",".join(map(str, couplings))], progress="none")
    load_before = load_average()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        outcome = run_sweep(opts)
    total = time.perf_counter() - t0
    if outcome.exit_code != 0:
        bad = [r for r in outcome.records.values() if r["status"] not in ("completed", "stopped")]
        raise RuntimeError(f"{executor} x{workers}: {len(bad)} members failed, e.g. {bad[0]['stop_reason']}")
    n = len(outcome.records)
    worker_cpu = sum(r.get("cpu_seconds") or 0.0 for r in outcome.records.values())
    return {"executor": executor, "workers": workers, "members": n, "phase": outcome.run_seconds, "total": total,
            "cpu": (worker_cpu + outcome.run_cpu_seconds) / n, "parent_cpu": outcome.run_cpu_seconds / n,
            "load": max(load_before, load_average())}


def measure(quick: bool, executors: list[str], repeats: int) -> dict:
    """The alone run and every sweep, ``repeats`` times each; keeps the fastest of each."""
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        load0 = load_average()
        alone = min((run_alone(tmp, quick) for _ in range(repeats)), key=lambda r: r["total"])
        print(f"alone: {alone['members']} members in {alone['total']:.1f} s ({alone['mean']:.3f} s each, "
              f"{alone['cpu']:.3f} s CPU)", flush=True)
        sweeps = []
        for executor in executors:
            for workers in (1, 2):
                r = min((run_one_sweep(tmp, executor, workers, quick) for _ in range(repeats)),
                        key=lambda r: r["phase"])
                sweeps.append(r)
                print(f"{executor} x{workers}: members phase {r['phase']:.1f} s, whole sweep {r['total']:.1f} s, "
                      f"{r['cpu']:.3f} s CPU per member, load {r['load']:.2f}", flush=True)
        return {"alone": alone, "sweeps": sweeps, "load_start": load0, "load_end": load_average()}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def tables(res: dict) -> str:
    alone, sweeps = res["alone"], res["sweeps"]
    n = alone["members"]
    lines = ["| executor | workers | members phase (s) | members/s | speed-up | whole sweep (s) | members/s | "
             "load average |", "|---|---|---|---|---|---|---|---|"]
    base = {s["executor"]: s for s in sweeps if s["workers"] == 1}
    for s in sweeps:
        b = base[s["executor"]]
        lines.append(f"| {s['executor']} | {s['workers']} | {s['phase']:.1f} | {n / s['phase']:.3f} | "
                     f"{b['phase'] / s['phase']:.2f}x | {s['total']:.1f} | {n / s['total']:.3f} | {s['load']:.2f} |")
    lines += ["", "| executor | wall per member: alone (s) | in the sweep (s) | overhead | CPU per member: alone (s) | "
              "in the sweep (s) | of which the main process (s) | overhead |", "|---|---|---|---|---|---|---|---|"]
    for ex, b in base.items():
        per = b["phase"] / n
        wall_overhead = 100 * (per - alone["mean"]) / alone["mean"]
        lines.append(f"| {ex} | {alone['mean']:.3f} | {per:.3f} | {wall_overhead:+.1f}% | "
                     f"{alone['cpu']:.3f} | {b['cpu']:.3f} | {b['parent_cpu']:.4f} | "
                     f"{100 * (b['cpu'] - alone['cpu']) / alone['cpu']:+.1f}% |")
    return "\n".join(lines)


def markdown(res: dict, m: dict, date: str) -> str:
    """The measured part of the Sweeps section (between the BEGIN and END markers)."""
    alone = res["alone"]
    n = alone["members"]
    return f"""{BEGIN}
Measured on {date} with `python benchmarks/bench_sweep.py`. The sweep is Fig. 8
(`scenarios/fig8.toml`, 21 points, t_end = 0.6): 8 positions of the extensibility maximum x 4
flow couplings = {n} members, each writing the same files as `tipcli run` (PNGs included). One
member alone takes {alone['mean']:.2f} s of wall time on average ({alone['simulate'] / n:.2f} s of it simulating, the
rest loading, building and writing) and {alone['cpu']:.2f} s of CPU time. Machine: {m['cpu']},
{m['cores']} cores, Python {m['python']}, NumPy {m['numpy']}, distributed {m['distributed']}. Load average
(1 min): {res['load_start']:.2f} at the start, {res['load_end']:.2f} at the end, the highest seen around each sweep
in the last column.

"Members phase" runs from the first member submitted to the last result (the process pool or
Dask cluster already up); "whole sweep" is all of `run_sweep`, what `tipcli sweep` runs after
the interpreter has started: planning, starting and stopping the pool or cluster, the table and
`gallery.png`. The overheads compare the sweep at 1 worker with the same {n} members run one after
the other in one process by the function a worker runs (`tipcli.sweep.worker.run_member`); CPU
per member in the sweep is the members' CPU time in the workers plus the main process's CPU time
in the members phase.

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
    parser.add_argument("--quick", action="store_true", help="4 members instead of 32")
    parser.add_argument("--no-dask", action="store_true", help="the local process pool only")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each measurement; the fastest is kept")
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
    res = measure(args.quick, executors, args.repeats)
    print()
    print(tables(res))
    if args.write:
        write_section(Path(args.write), markdown(res, m, args.date))
        print(f"\nwritten to {args.write}")


if __name__ == "__main__":
    main()
