"""Where in time the yield band's error is made (docs/model.md section 14, "Where the error is
made"): the paper scheme runs at N1 points to a switch time, its zone is re-meshed to N2 points
(the scheme's own cubic-spline re-mesh) and the run goes on to t = 0.3. For each pair it prints the
final tip speed, the rms kappa_s difference from the run at 321 points throughout (over |kappa_s(0)|,
both interpolated linearly onto 4001 points of x = s / s_N), that rms away from the jump (|x - x_jump|
> 0.05) and the jump's place (where kappa_s crosses the middle of the gap, 1.17).

Usage: python benchmarks/bench_yield_phases.py [--pairs 41:161:0.1 161:41:0.1 ...]
"""
from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

CASE = Path(__file__).resolve().parent.parent / "scenarios" / "yield-band.toml"
T_END = 0.3
MIDDLE = 1.17  # between the two sides of the jump at t = 0.3 (0.90 and 1.45)
PAIRS = ("41:41:0", "161:161:0", "41:161:0.1", "41:161:0.21", "161:41:0.005", "161:41:0.02", "161:41:0.05",
         "161:41:0.1", "161:41:0.21")


def _stepper(points: int):
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    return build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}"])).stepper


def _advance(stepper, t: float) -> None:
    while stepper.state.time < t * (1 - 1e-12):
        stepper.step(t)


def run(first: int, then: int, switch: float):
    """(x, kappa_s, tip speed) at T_END of the run at ``first`` points to ``switch``, then ``then``."""
    from tipcli.core.stepper import remesh

    a = _stepper(first)
    _advance(a, switch)
    b = _stepper(then)
    if switch > 0.0:
        r, z, _, _ = remesh(a.state.r, a.state.z, a.state.growth_length, then, False)
        st = b.state
        st.r, st.z, st.time, st.growth_length = r, z, a.state.time, a.state.growth_length
        st.shank_r, st.shank_z = a.state.shank_r.copy(), a.state.shank_z.copy()
    _advance(b, T_END)
    ev = b.evaluate()
    return b.state.s / b.state.s[-1], np.asarray(ev.geom.kappa_s, dtype=float), float(ev.velocity.normal[0])


def _crossing(x, k) -> float:
    inside = np.where((x > 0.7) & (x < 0.9))[0][:-1]
    for m in inside:
        if (k[m] - MIDDLE) * (k[m + 1] - MIDDLE) < 0:
            return float(x[m] + (MIDDLE - k[m]) * (x[m + 1] - x[m]) / (k[m + 1] - k[m]))
    return float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", nargs="+", default=list(PAIRS), help="FIRST:THEN:SWITCH")
    args = ap.parse_args()
    xr, kr, vr = run(321, 321, 0.0)
    grid = np.linspace(0.0, 1.0, 4001)
    ref = np.interp(grid, xr, kr)
    jump = _crossing(xr, kr)
    away = np.abs(grid - jump) > 0.05
    print(f"reference 321 points: tip speed {vr:.5f}, jump at x = {jump:.4f}")
    print(f"{'first':>5s} {'then':>5s} {'switch':>6s} {'tip speed':>9s} {'rms':>9s} {'away':>9s} {'jump x':>7s}")
    for pair in args.pairs:
        first, then, switch = pair.split(":")
        x, k, v = run(int(first), int(then), float(switch))
        diff = np.interp(grid, x, k) - ref
        rms = np.sqrt(np.mean(diff ** 2)) / abs(ref[0])
        rms_away = np.sqrt(np.mean(diff[away] ** 2)) / abs(ref[0])
        print(f"{first:>5s} {then:>5s} {float(switch):6.3f} {v:9.5f} {rms:9.2e} {rms_away:9.2e} {_crossing(x, k):7.4f}")


if __name__ == "__main__":
    main()
