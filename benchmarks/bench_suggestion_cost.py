"""What a missed accuracy's suggestion says a run will cost, against what the run takes: each case
runs at its points, reads the points its warning suggests and the seconds it predicts for them
(``ladder.seconds_at``: the run's own time scaled by its scheme's cost model), runs those points
and prints the measured wall-clock time beside the prediction.

Cases: the yield band's tip-speed suggestion at 41 points (to t = 0.3), and its kappa_s
suggestion at 161 points to t = 0.004 (where order 1/2 asks for a few hundred points).

Usage: python benchmarks/bench_suggestion_cost.py
"""
from __future__ import annotations

import os
import re

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import tipcli  # noqa: E402

CASES = (
    ("tip speed, 41 points, t = 0.3", {"numerics.points": 41}, "tip_speed_suggestion",
     r"numerics\.points = (\d+) should bring it below 1% \(about ([\d.]+) (s|min)"),
    ("kappa_s, 161 points, t = 0.004", {"numerics.points": 161, "stop.t_end": 0.004}, "suggestion",
     r"numerics\.points = (\d+) should meet it .*?\(about ([\d.]+) (s|min)"),
)


def main() -> None:
    print(f"{'case':32s} {'run s':>7s} {'suggests':>9s} {'predicted s':>12s} {'measured s':>11s} {'steps':>8s}")
    for label, over, key, pattern in CASES:
        base = {"numerics.scheme": "paper", **over}
        first = tipcli.simulate("yield-band", overrides=base)
        text = first.run.error_estimate.get(key) or ""
        found = re.search(pattern, text)
        if not found:
            print(f"{label:32s} no suggestion to run: {text!r}")
            continue
        points = int(found.group(1))
        predicted = float(found.group(2)) * (60.0 if found.group(3) == "min" else 1.0)
        second = tipcli.simulate("yield-band", overrides={**base, "numerics.points": points})
        print(f"{label:32s} {first.run.wall_seconds:7.2f} {points:9d} {predicted:12.1f} "
              f"{second.run.wall_seconds:11.1f} {second.run.state.steps:8d}")


if __name__ == "__main__":
    main()
