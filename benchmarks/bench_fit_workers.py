"""On-demand benchmark: the shipped fit (docs/fitting.md's first command) with ``--workers 1``
and ``--workers 2``, in interleaved rounds.

Usage::

    python benchmarks/bench_fit_workers.py              # 3 rounds
    python benchmarks/bench_fit_workers.py --rounds 5 --workers 1 2 3

Each round runs the whole command (``tipcli fit ... --workers N --out DIR``) once per worker
count, in alternating order, as a fresh process, and times it (wall clock, from the process's
start to its end: imports, the fit, the files and fit.png). It prints each time with the load
average (1 min) before it, each round's ratio of the first worker count's time to each other's,
their median, and whether every fit gave the same estimates (to 1e-6 relative).

On a machine shared with other work the ratios vary from round to round: read them with the
load beside them, and with the parallel capacity measured before each round: the wall time of
one CPU-bound process alone against two at once, as 2 t_one / t_two (2.0: a second core was
free for this command; 1.0: the processes of this login session shared one core's worth of CPU,
as the kernel's per-session fair share, autogroup, gives when other sessions keep the cores busy;
then no number of workers can make the command faster). Beside each time: the CPU seconds of
the command's processes, its runs and the fit's own seconds (fit.json): the same runs in more
CPU seconds say the machine was slower (other work on the cores), not that the fit did more.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import adopt_orphans, cpu_model, parallel_capacity, run_timed  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
COMMAND = ["fit", "scenarios/fit/cell.toml", "--data", "scenarios/fit/obs.csv", "--tip-speed",
           "scenarios/fit/speeds.csv", "--align", "none", "--free", "cell.radius=0.8:1.3", "--free",
           "wall.extensibility.width=0.2:1", "--free", "wall.flow_coupling=0.1:0.9"]


def tipcli_command() -> list[str]:
    """The console entry point next to this Python (an installed tipcli), else ``python -c``."""
    script = Path(sys.executable).with_name("tipcli")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "from tipcli.launch import main; main()"]


def one_fit(workers: int, out: Path) -> tuple[float, dict, dict]:
    """The wall time of the whole command, its estimates, and what it did: the CPU seconds of
    its processes (the command, its figure process, the pool's forkserver and workers), its
    runs and the fit's own seconds (fit.json)."""
    args = COMMAND + ["--workers", str(workers), "--out", str(out), "--overwrite", "--progress", "none"]
    seconds, cpu, _ = run_timed(tipcli_command() + args, cwd=ROOT, stdout=subprocess.DEVNULL)
    summary = json.loads((out / "fit.json").read_text(encoding="utf-8"))
    work = {"cpu": cpu, "runs": summary.get("runs"), "fit_seconds": summary.get("seconds")}
    return seconds, {k: v["estimate"] for k, v in summary["parameters"].items()}, work




def same(a: dict, b: dict) -> bool:
    return all(abs(a[k] - b[k]) <= 1e-6 * abs(b[k]) for k in b)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    adopt_orphans()  # the CPU time of the pool's processes is counted too
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print("tipcli " + " ".join(COMMAND) + " --workers N")
    ratios: dict = {w: [] for w in args.workers[1:]}
    reference = None
    agree = True
    capacities: list = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            order = args.workers if k % 2 == 0 else list(reversed(args.workers))
            times = {}
            capacity = parallel_capacity()
            capacities.append(capacity)
            print(f"round {k + 1}: parallel capacity {capacity:.2f} (2.0: a second core free)")
            for w in order:
                load = os.getloadavg()[0]
                times[w], estimates, work = one_fit(w, Path(tmp) / f"w{w}")
                reference = reference or estimates
                agree = agree and same(estimates, reference)
                print(f"round {k + 1}: --workers {w}: {times[w]:.2f} s (load average {load:.2f} before); "
                      f"CPU {work['cpu']:.2f} s, {work['runs']} runs, the fit itself {work['fit_seconds']:.2f} s")
            first = args.workers[0]
            for w in args.workers[1:]:
                ratios[w].append(times[first] / times[w])
                print(f"round {k + 1}: --workers {first} / --workers {w} = {ratios[w][-1]:.2f}x")
    for w, values in ratios.items():
        print(f"--workers {args.workers[0]} / --workers {w}: median {statistics.median(values):.2f}x, "
              f"rounds {', '.join(f'{v:.2f}' for v in values)}")
    print(f"parallel capacity: median {statistics.median(capacities):.2f}, rounds "
          f"{', '.join(f'{c:.2f}' for c in capacities)}")
    print(f"the same estimates in every fit (1e-6 relative): {'yes' if agree else 'NO'}")
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
