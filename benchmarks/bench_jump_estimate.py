"""How well a paper-scheme run's own kappa_s estimate bounds its error across the yield band's jump
(docs/model.md section 14, "The estimate across a jump").

For each N the paper scheme runs `scenarios/yield-band.toml` to t = 0.3 at N points and at the
coarser points its estimate compares (about N/2 and N/4), and once at the reference's points. It
prints the run's error against the reference on the run's own points (the measure of
summary.json's error_estimate), the run's estimate (``ladder.estimate_error``, as `tipcli run`
makes it: Richardson at order 1/2 across the jump), the ratio of the two, and what the estimate
would be with the difference measured the other way, on the coarser run's points.

Usage: python benchmarks/bench_jump_estimate.py [--points 61 81 ...] [--reference 481]
"""
from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

CASE = Path(__file__).resolve().parent.parent / "scenarios" / "yield-band.toml"


def _odd_half(n: int) -> int:
    half = (n + 1) // 2
    return half + (half % 2 == 0)


def main() -> None:
    from tipcli.accuracy.ladder import JUMP_ORDER, Config, estimate_error, run_config, run_places

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[61, 81, 101, 121, 141, 161, 181, 201, 241])
    parser.add_argument("--reference", type=int, default=481)
    args = parser.parse_args()
    runs: dict = {}

    def run(n: int):
        if n not in runs:
            runs[n] = run_config(CASE, [], Config("paper", n, None))
        return runs[n]

    ref = run(args.reference)
    print(f"yield band to t = 0.3, the paper scheme; reference {args.reference} points")
    print(f"{'N':>5} {'coarser':>9} {'error':>9} {'estimate':>9} {'err/est':>8} {'on coarser points':>18}")
    for n in args.points:
        coarse, coarser = _odd_half(n), _odd_half(_odd_half(n))
        main_run = run(n)
        est, _ = estimate_error(main_run, run(coarse), run(coarser), run_places(main_run.built))
        r = (n - 1) / (coarse - 1)
        other = run(coarse).error_against(main_run) / (r ** JUMP_ORDER - 1.0)
        error = main_run.error_against(ref)
        print(f"{n:5d} {coarse:4d},{coarser:4d} {error:9.5f} {est:9.5f} {error / est:8.2f} {other:18.5f}", flush=True)


if __name__ == "__main__":
    main()
