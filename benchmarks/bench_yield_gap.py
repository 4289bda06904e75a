"""The yield band read as a Stefan problem (docs/model.md section 14, "The band as a Stefan
problem"): for the paper scheme at each number of points and each time, where the wall's resting
gap of curvatures opens (the fold, where sigma_e's least value over kappa_s is sigma_y: a
condition on kappa_theta and the flow coupling alone), which nodes lie below the gap (the pole's
side of the fold's two branches: eps_theta > 0), in it (resting), above it (eps_theta < 0) or where
there is no gap, and each yield jump ``nonsmooth.state_places`` finds, with the jump of kappa_s
(each side carried to it along its own slope) against the gap's width there.

Usage: python benchmarks/bench_yield_gap.py [--points 41 81 161] [--times 0.04 0.1 0.2 0.3]
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "scenarios" / "yield-band.toml"


def _runs(points: int, times: list[float]):
    """(t, s, kappa_s, g, lower, upper, least, jumps) of the paper scheme at ``points``, at each time."""
    from tipcli.core import nonsmooth
    from tipcli.core.constitutive import yield_curvatures
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    stepper = build(load_scenario(CASE, ['numerics.scheme="paper"', f"numerics.points={points}"])).stepper
    for t in times:
        while stepper.state.time < t * (1 - 1e-12):
            stepper.step(t)
        ev = stepper.evaluate()
        s = np.asarray(stepper.state.s, dtype=float)
        ys = np.broadcast_to(np.asarray(ev.yield_stress, dtype=float), s.shape)
        lower, upper = yield_curvatures(ev.wall, ev.geom.kappa_theta, ev.turgor, ev.thickness, ys)
        hill = ev.wall.as_hill()
        sigma_s = ev.turgor / (2.0 * ev.thickness * np.asarray(ev.geom.kappa_theta))
        least = np.sqrt(hill.G + hill.H - hill.H**2 / (hill.F + hill.H)) * sigma_s - ys  # sigma_e's least - sigma_y
        g = np.asarray(ev.rates.effective_stress) - ys
        jumps = [p for p in nonsmooth.state_places(ev, s, stepper.state.time) if p.cause == nonsmooth.YIELD_JUMP]
        yield (stepper.state.time, s, np.asarray(ev.geom.kappa_s), g, lower, upper, least, jumps)


def _runs_of(mask: np.ndarray, s: np.ndarray) -> str:
    """The stretches of s where ``mask`` holds, as 'a-b' (node values)."""
    out, i = [], 0
    while i < len(mask):
        if mask[i]:
            j = i
            while j + 1 < len(mask) and mask[j + 1]:
                j += 1
            out.append(f"{s[i]:.3f}" if i == j else f"{s[i]:.3f}-{s[j]:.3f}")
            i = j + 1
        else:
            i += 1
    return ", ".join(out) or "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, nargs="+", default=[41, 81, 161])
    ap.add_argument("--times", type=float, nargs="+", default=[0.04, 0.1, 0.2, 0.3])
    args = ap.parse_args()
    for points in args.points:
        start = time.process_time()
        for t, s, k, g, lower, upper, least, jumps in _runs(points, sorted(args.times)):
            folds = [float(s[i] - least[i] * (s[i + 1] - s[i]) / (least[i + 1] - least[i]))
                     for i in np.flatnonzero(np.sign(least[:-1]) != np.sign(least[1:]))]
            print(f"N = {points}, t = {t:.3g}: the gap opens at s = {', '.join(f'{f:.4f}' for f in folds) or '-'}")
            with np.errstate(invalid="ignore"):
                print(f"  below the gap: {_runs_of(k < lower, s)}; in it: {_runs_of((k >= lower) & (k <= upper), s)}; "
                      f"above it: {_runs_of(k > upper, s)}")
            for p in jumps:
                below = np.flatnonzero((k < lower) & (s < p.s))[-1]
                above = np.flatnonzero((k > upper) & (s > p.s))[0]
                pole = k[below] + (k[below] - k[below - 1]) / (s[below] - s[below - 1]) * (p.s - s[below])
                end = k[above] - (k[above + 1] - k[above]) / (s[above + 1] - s[above]) * (s[above] - p.s)
                gap = np.interp(p.s, s, upper) - np.interp(p.s, s, lower)
                print(f"  yield jump at s = {p.s:.4f}: kappa_s {pole:.4f} to {end:.4f} (carried to it), "
                      f"{end - pole:.4f} against the gap {gap:.4f} ({100 * ((end - pole) / gap - 1):+.1f}%); "
                      f"g = {g[below]:+.1e} and {g[above]:+.1e} on its nodes {s[below]:.4f}, {s[above]:.4f}")
        print(f"  ({time.process_time() - start:.1f} s CPU, load {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
