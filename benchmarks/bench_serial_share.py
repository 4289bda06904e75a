"""The serial share of a sweep: what of `tipcli sweep scenarios/sweeps/fig8-sweep.toml` does not
run in parallel, measured with timestamps inside the command, and the command's speed-up.

Usage::

    python benchmarks/bench_serial_share.py [--rounds 2] [--workers 1 2]

Each round first reads the parallel capacity (2 t_one / t_two of a CPU-bound loop alone and then
twice at once: 2.0 when a second core is free), then, for each worker count, runs the command
itself (``tipcli sweep SWEEP --workers N``, a fresh process, timed from its start to its end: the
figure that the speed-up target is about) and the same sweep in a fresh Python process that
starts as the command does (``launch.pool_early``, then ``tipcli.parameter_sweep``) and
prints its imports, the sweep call, the pool's start, the members phase
(``SweepOutcome.run_seconds``: from the pool up to the last result) and what comes after it (the
table and gallery.png: ``SweepOutcome.phases``). The serial share is (whole - members phase) /
whole at one worker, and Amdahl's bound for two workers 1 / (f + (1 - f) / 2). Each round ends
with the command's ratio of the first worker count's time to each other's. Timings are
wall-clock: the load average is printed beside each; on a machine shared with other work read
them with the parallel capacity beside them.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import adopt_orphans, parallel_capacity, run_timed  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SWEEP = "scenarios/sweeps/fig8-sweep.toml"
CHILD = """
import time
start = time.perf_counter()


def main():
    import json, sys
    from tipcli.launch import pool_early
    pool_early(["sweep"])  # what the command does first
    import tipcli
    sweep = tipcli.parameter_sweep
    imported = time.perf_counter()
    out = sweep(sys.argv[1], workers=int(sys.argv[2]), out=sys.argv[3], overwrite=True, progress="none")
    done = time.perf_counter()
    print(json.dumps({"imports": imported - start, "sweep": done - imported, "members": out.run_seconds,
                      "pool": out.phases.get("pool start", 0.0), "after": out.phases.get("after the members", 0.0),
                      "exit": out.exit_code}))


if __name__ == "__main__":
    main()
"""


def one_sweep(workers: int, tmp: Path) -> dict:
    """The sweep in a fresh process: its own timestamps and the whole, timed from here."""
    script = tmp / "child.py"
    script.write_text(CHILD)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    whole, _, done = run_timed([sys.executable, str(script), SWEEP, str(workers), str(tmp / f"sweep-{workers}")],
                               capture_output=True, text=True, cwd=ROOT, env=env)
    inside = json.loads(done.stdout.strip().splitlines()[-1])
    return {"whole": whole, **inside, "load": os.getloadavg()[0]}


def tipcli_command() -> list[str]:
    """The console entry point next to this Python (an installed tipcli), else ``python -c``."""
    script = Path(sys.executable).with_name("tipcli")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "from tipcli.launch import main; main()"]


def one_command(workers: int, tmp: Path) -> tuple[float, float]:
    """The wall time of the whole command ``tipcli sweep SWEEP --workers N`` and the CPU time of
    all its processes (the pool's forkserver and workers too)."""
    args = ["sweep", SWEEP, "--workers", str(workers), "--out", str(tmp / f"cmd-{workers}"), "--overwrite",
            "--progress", "none"]
    return run_timed(tipcli_command() + args, stdout=subprocess.DEVNULL, cwd=ROOT)[:2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    adopt_orphans()  # the CPU time of the pool's processes is counted too
    print(f"tipcli sweep {SWEEP}, {os.cpu_count()} cores")
    print("| round | parallel capacity | workers | command (s) | its CPU (s) | load | whole (s) | imports (s) "
          "| sweep (s) | pool start (s) | members phase (s) | after the members (s) | serial share "
          "| Amdahl bound for 2 | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            capacity = parallel_capacity()
            command = {}
            for w in args.workers:
                load = os.getloadavg()[0]
                command[w], cpu = one_command(w, Path(tmp))
                r = one_sweep(w, Path(tmp))
                share = (r["whole"] - r["members"]) / r["whole"]
                bound = 1.0 / (share + (1.0 - share) / 2.0)
                print(f"| {k + 1} | {capacity:.2f} | {w} | {command[w]:.2f} | {cpu:.2f} | {load:.1f} "
                      f"| {r['whole']:.2f} | {r['imports']:.2f} | {r['sweep']:.2f} "
                      f"| {r['pool']:.2f} | {r['members']:.2f} | {r['after']:.2f} | {share:.0%} | {bound:.2f}x "
                      f"| {r['load']:.1f} |", flush=True)
            first = args.workers[0]
            ratios.append((capacity, {w: command[first] / command[w] for w in args.workers[1:]}))
    print("serial share = (whole - members phase) / whole; read it at one worker")
    for k, (capacity, by_workers) in enumerate(ratios):
        print(f"round {k + 1} (parallel capacity {capacity:.2f}): the command, --workers {args.workers[0]} / "
              + ", ".join(f"--workers {w}: {v:.2f}x" for w, v in by_workers.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
