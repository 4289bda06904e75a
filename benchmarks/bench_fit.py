"""On-demand benchmark of ``tipcli fit``: three free parameters on the shipped example data.

Usage::

    python benchmarks/bench_fit.py            # one start
    python benchmarks/bench_fit.py --starts 3 --workers 2

Fits ``wall.extensibility.scale``, ``wall.extensibility.width`` and ``wall.flow_coupling`` of
``scenarios/fit/cell.toml`` to ``scenarios/fit/obs.csv`` (outlines at three times) and
``speeds.csv`` (six tip speeds), made from ``truth.toml`` (1.0, 0.5, 0.5) by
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
TRUTH = {"wall.extensibility.scale": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}
BOUNDS = {"wall.extensibility.scale": (0.3, 3.0), "wall.extensibility.width": (0.2, 1.0),
          "wall.flow_coupling": (0.1, 0.9)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=1)
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    t0 = time.perf_counter()
    result = tipcli.fit(HERE / "cell.toml", HERE / "obs.csv", BOUNDS, tip_speeds=HERE / "speeds.csv",
                        starts=args.starts, workers=args.workers)
    seconds = time.perf_counter() - t0
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"fit of {len(BOUNDS)} parameters, {args.starts} start(s): {result.runs} runs, {seconds:.1f} s "
          f"({seconds / max(result.runs, 1):.2f} s per run)")
    for key, truth in TRUTH.items():
        est, se = result.estimates[key], result.errors[key]
        away = f"{(est - truth) / se:+.2f} se from the truth" if se else "no standard error"
        print(f"  {key} = {est:.5f} +- {se if se is None else f'{se:.5f}'} (truth {truth}; {away})")
    for text in result.statements:
        print(f"  note: {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
