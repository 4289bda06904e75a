"""How well a spectral run's error estimate covers its error where the scheme converges
algebraically (docs/model.md section 13, "A spectral scheme that converges algebraically"): for
a scenario at each number of points, the error against a fine reference (the spectral scheme at
``--reference`` points, tolerance 1e-10, on the estimate's own grid), the difference from the
run at N - 4 (what the estimate was before the check), the run's estimate (``run_error_estimate``)
with its observed order, and their shares of the error.

Usage: python benchmarks/bench_algebraic_estimate.py [scenario] [--points 41 81 161 321] [--reference 481]
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    from tipcli.accuracy.ladder import Config, _coarser, rerun_from, run_config, run_error_estimate, run_places
    from tipcli.running.shipped import scenario_path

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="phycomyces")
    ap.add_argument("--points", type=int, nargs="+", default=[41, 81, 161, 321])
    ap.add_argument("--reference", type=int, default=481)
    args = ap.parse_args()
    path = scenario_path(args.scenario)
    start = time.process_time()
    ref = run_config(path, [], Config("spectral", args.reference, 1e-10), rules=False)
    t_end = ref.result.state.time
    print(f"{args.scenario}: reference spectral N = {args.reference}, tolerance 1e-10, to t = {t_end:g} "
          f"({time.process_time() - start:.1f} s CPU)")
    print("points | error | difference from N - 4 (share) | estimate (share) | observed order | basis")
    for n in args.points:
        main_run = run_config(path, [], Config("spectral", n, 1e-6), rules=False, t_end=t_end)
        error = main_run.error_against(ref)
        near = run_config(path, [], _coarser(main_run.config), rules=False, t_end=t_end)
        diff = main_run.error_against(near)
        est = run_error_estimate(main_run.built, main_run.result, rerun_from(path), run_places(main_run.built))
        order = est.get("observed_order")
        value = est["value"]
        print(f"{n} | {error:.3g} | {diff:.3g} ({diff / error:.2f}) | {value:.3g} ({value / error:.2f}) | "
              f"{'-' if order is None else f'{order:.2f}'} | {est['basis'][:60]}")
    print(f"({time.process_time() - start:.1f} s CPU in all, load {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
