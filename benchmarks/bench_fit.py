"""On-demand benchmark of ``tipcli fit``: three free parameters on the shipped example data.

Usage::

    python benchmarks/bench_fit.py            # one start
    python benchmarks/bench_fit.py --starts 3 --workers 2
    python benchmarks/bench_fit.py --align shift  # outlines without their axial position

Fits ``cell.radius``, ``wall.extensibility.width`` and ``wall.flow_coupling`` of
``scenarios/fit/cell.toml`` (start 1.1, 0.6, 0.4) to ``scenarios/fit/obs.csv`` (outlines at
three times) and ``speeds.csv`` (six tip speeds), made from ``truth.toml`` (1.0, 0.5, 0.5) by
``scenarios/fit/make_data.py``. Prints the runs, the wall time, the estimates with their
standard errors and how far each lies from the truth in standard errors. Timings are
wall-clock: the load average is printed with them.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model  # noqa: E402

import tipcli  # noqa: E402

HERE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
TRUTH = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}
BOUNDS = {"cell.radius": (0.8, 1.3), "wall.extensibility.width": (0.2, 1.0), "wall.flow_coupling": (0.1, 0.9)}
# With --scale the third key is wall.extensibility.scale instead of the radius: the data do not
# separate it from the flow coupling and the width (correlations above 0.99), and the fit says so.
SCALE = {"wall.extensibility.scale": (0.3, 3.0), "wall.extensibility.width": (0.2, 1.0),
         "wall.flow_coupling": (0.1, 0.9)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--align", default="none", choices=("none", "shift"))
    ap.add_argument("--scale", action="store_true", help="free the extensibility scale instead of the radius")
    args = ap.parse_args()
    bounds = SCALE if args.scale else BOUNDS
    truth = {**TRUTH, "wall.extensibility.scale": 1.0}
    t0 = time.perf_counter()
    sets = {"wall.extensibility.scale": 0.8} if args.scale else {}
    result = tipcli.fit(HERE / "cell.toml", HERE / "obs.csv", bounds, set=sets, tip_speeds=HERE / "speeds.csv",
                        starts=args.starts, workers=args.workers, align=args.align)
    seconds = time.perf_counter() - t0
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"fit of {len(bounds)} parameters ({', '.join(bounds)}), {args.starts} start(s), alignment {args.align}: {result.runs} runs, {seconds:.1f} s "
          f"({seconds / max(result.runs, 1):.2f} s per run)")
    for key in bounds:
        est, se, true = result.estimates[key], result.errors[key], truth[key]
        away = f"{(est - true) / se:+.2f} se from the truth" if se else "no standard error"
        print(f"  {key} = {est:.5f} +- {se if se is None else f'{se:.5f}'} (truth {true}; {away})")
    for text in result.statements:
        print(f"  note: {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
