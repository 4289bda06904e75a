"""The serial share of a sweep: what of `tipcli sweep scenarios/sweeps/fig8-sweep.toml` does not
run in parallel, measured with timestamps inside the command.

Usage::

    python benchmarks/bench_serial_share.py [--rounds 2] [--workers 1 2]

Each round first reads the parallel capacity (2 t_one / t_two of a CPU-bound loop alone and then
twice at once: 2.0 when a second core is free), then runs the sweep in a fresh process per worker
count through ``tipcli.parameter_sweep`` (what the command calls). The child process prints its
imports, the sweep call and the members phase (``SweepOutcome.run_seconds``: from the pool up to
the last result); the whole is timed from outside. The serial share is (whole - members phase) /
whole at one worker, and Amdahl's bound for two workers 1 / (f + (1 - f) / 2). Timings are
wall-clock: the load average is printed beside each.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import parallel_capacity  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SWEEP = "scenarios/sweeps/fig8-sweep.toml"
CHILD = """
import time
start = time.perf_counter()


def main():
    import json, sys
    import tipcli
    sweep = tipcli.parameter_sweep
    imported = time.perf_counter()
    out = sweep(sys.argv[1], workers=int(sys.argv[2]), out=sys.argv[3], overwrite=True, progress="none")
    done = time.perf_counter()
    print(json.dumps({"imports": imported - start, "sweep": done - imported, "members": out.run_seconds,
                      "exit": out.exit_code}))


if __name__ == "__main__":
    main()
"""


def one_sweep(workers: int, tmp: Path) -> dict:
    """The sweep in a fresh process: its own timestamps and the whole, timed from here."""
    script = tmp / "child.py"
    script.write_text(CHILD)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, str(script), SWEEP, str(workers), str(tmp / f"sweep-{workers}")],
                          check=True, capture_output=True, text=True, cwd=ROOT, env=env)
    whole = time.perf_counter() - start
    inside = json.loads(done.stdout.strip().splitlines()[-1])
    return {"whole": whole, **inside, "load": os.getloadavg()[0]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    print(f"tipcli sweep {SWEEP}, {os.cpu_count()} cores")
    print("| round | parallel capacity | workers | whole (s) | imports (s) | sweep (s) | members phase (s) "
          "| serial share | Amdahl bound for 2 | load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            capacity = parallel_capacity()
            for w in args.workers:
                r = one_sweep(w, Path(tmp))
                share = (r["whole"] - r["members"]) / r["whole"]
                bound = 1.0 / (share + (1.0 - share) / 2.0)
                print(f"| {k + 1} | {capacity:.2f} | {w} | {r['whole']:.2f} | {r['imports']:.2f} | {r['sweep']:.2f} "
                      f"| {r['members']:.2f} | {share:.0%} | {bound:.2f}x | {r['load']:.1f} |", flush=True)
    print("serial share = (whole - members phase) / whole; read it at one worker")
    return 0


if __name__ == "__main__":
    sys.exit(main())
