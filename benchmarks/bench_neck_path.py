"""The neck's outgoing kink with and without the spectral scheme's boundary on its material path
(tests/stability/cases/neck.toml, ``wall.extensibility.width`` W; docs/model.md section 14 and
docs/performance.md have what it measured).

For each W it runs the scheme with the boundary (the default) at ``--fine`` points and tolerance
1e-9 as the reference, then, at each of ``--points`` and the default tolerance, the runs with the
boundary ("after") and without it (``material_path=False``, "before"), and prints the rms
kappa_s error over |kappa_s(0)| on 2001 points of the zone at t_end, the tip speed, the nodes,
where the path's boundary was born, and the stepper's CPU seconds (``time.process_time``, from
its construction to t_end) with the load average: the machine may be shared.

Usage: python benchmarks/bench_neck_path.py [--quick] [--widths 0.8 0.6 0.5 0.4]
       [--points 21 31 41 61] [--fine 121] [--tolerance 1e-6]
"""
from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

CASE = Path(__file__).resolve().parent.parent / "tests" / "stability" / "cases" / "neck.toml"
SAMPLES = np.linspace(0.0, 1.0, 2001)


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def run(width: float, points: int, tolerance: float, t_end: float, path: bool) -> dict:
    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build, initial_outline

    sc = load_scenario(CASE, [f"wall.extensibility.width={width}", 'numerics.scheme="spectral"',
                              f"numerics.points={points}", f"stop.t_end={t_end}"])
    built = build(sc)
    state = copy.deepcopy(built.state)
    began = time.process_time()
    stepper = SpectralStepper(built.model, state, boundary=built.stepper.boundary, tolerance=tolerance,
                              initial=initial_outline(built.scenario, points=1001), horizon=t_end,
                              material_path=path)
    while state.time < t_end * (1 - 1e-13):
        stepper.step(t_end)
    cpu = time.process_time() - began
    return {"points": points, "nodes": stepper.collocation, "cpu": cpu, "load": load(),
            "tip_speed": float(stepper.evaluate().velocity.normal[0]),
            "changes": list(getattr(stepper, "path_changes", [])), "steps": stepper.solver_steps,
            "kappa": np.asarray(stepper.curvature_at(SAMPLES * state.growth_length), dtype=float)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="W = 0.6 only, 21 and 31 points against 41, t_end 0.4")
    ap.add_argument("--widths", type=float, nargs="+", default=[0.8, 0.6, 0.5, 0.4])
    ap.add_argument("--points", type=int, nargs="+", default=[21, 31, 41, 61])
    ap.add_argument("--fine", type=int, default=121)
    ap.add_argument("--tolerance", type=float, default=1e-6)
    ap.add_argument("--t-end", type=float, default=1.0)
    args = ap.parse_args()
    if args.quick:
        args.widths, args.points, args.fine, args.t_end = [0.6], [21, 31], 41, 0.4
    print(f"neck.toml to t = {args.t_end}, tolerance {args.tolerance:g} against the path's scheme at {args.fine} "
          f"points and tolerance 1e-9; shared machine, load {load()}")
    for width in args.widths:
        ref = run(width, args.fine, 1e-9, args.t_end, True)
        scale = abs(ref["kappa"][0])
        born = [(round(t, 3), round(x, 4)) for t, x, _ in ref["changes"][:1]]
        print(f"W = {width}: reference {ref['nodes']} nodes, tip speed {ref['tip_speed']:.8f}, born {born}, "
              f"{ref['cpu']:.1f} s, load {ref['load']}")
        for points in args.points:
            for name, path in (("before", False), ("after", True)):
                r = run(width, points, args.tolerance, args.t_end, path)
                e = r["kappa"] - ref["kappa"]
                err = np.sqrt(np.mean(e ** 2)) / scale
                print(f"  {points:4d} points {name:6s} {r['nodes']:4d} nodes  rms {err:.2e}  "
                      f"largest at x {SAMPLES[int(np.argmax(np.abs(e)))]:.3f}  tip speed {r['tip_speed']:.8f}  "
                      f"{r['steps']:4d} steps  cpu {r['cpu']:5.2f} s  load {r['load']}")


if __name__ == "__main__":
    main()
