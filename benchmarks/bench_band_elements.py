"""Both schemes on a yield band: the paper scheme at N points and the spectral scheme on K uniform
spectral elements of degree p (h-refinement: patched boundaries at x = k / K, each element's
polynomial of degree p, 1 + p K / 2 ... nodes in all), for docs/model.md section 14 ("Both schemes
converge to the same answer on the band").

The global spectral basis does not converge on the band (its Gibbs oscillations about kappa_s's
jump spread over the whole zone); on elements they stay inside the jump's element, and the rest of
the zone converges at the elements' order. Prints, for each run, the tip speed at t_end, the CPU
seconds of the stepping (``time.process_time``) and the rms kappa_s (relative to the pole's, on
2001 points of the zone) against the finest paper-scheme run, on the whole zone and away from the
jump (|s - s_jump| > 0.05, s_jump where kappa_s rises most steeply in that run), and the paper
scheme's tip speed extrapolated at first order from its two finest runs.

    python benchmarks/bench_band_elements.py [CASE.toml] [--paper 161 321 641] [--elements 8:20 16:20 32:20]
           [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import copy
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _machine import stepped  # noqa: E402  (benchmarks/ is on sys.path when run)

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "tests" / "stability" / "cases" / "yield-band.toml"
SAMPLES = np.linspace(0.0, 1.0, 2001)


def uniform_elements(built, count: int, degree: int):
    """The spectral scheme on ``count`` equal elements of polynomial degree ``degree`` (patched
    boundaries: kappa_s and its slope continuous), started from the scenario's outline."""
    from tipcli.core import elements
    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario.build import initial_outline

    breaks = [elements.Break(x=k / count, kind=elements.PATCHED, what="uniform element")
              for k in range(1, count)]
    nodes = elements.default_points(degree + 1, count)
    return SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks, points=nodes,
                           initial=initial_outline(built.scenario, points=1001))


def run(case: Path, sets: list, scheme: str, points: int, degree: int = 0) -> dict:
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    if scheme == "paper":
        built = build(load_scenario(case, sets + ['numerics.scheme="paper"', f"numerics.points={points}"]))
        stepper, label = built.stepper, f"paper, {points} points"
    else:
        built = build(load_scenario(case, sets + ['numerics.scheme="spectral"', "numerics.points=41"]))
        stepper = uniform_elements(built, points, degree)
        label = f"{points} elements of degree {degree} ({stepper.collocation} nodes)"
    t_end = built.scenario.stop.t_end
    cpu = stepped(stepper, t_end)
    ev = stepper.evaluate()
    s_n = float(stepper.state.growth_length)
    return dict(label=label, cpu=cpu, load=os.getloadavg()[0], tip_speed=float(ev.velocity.normal[0]),
                s=SAMPLES * s_n, kappa=stepper.curvature_at(SAMPLES * s_n))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", default=str(CASE))
    ap.add_argument("--paper", type=int, nargs="*", default=[161, 321, 641])
    ap.add_argument("--elements", nargs="*", default=["8:20", "16:20", "32:20"], help="K:p, K elements of degree p")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="a scenario override, as tipcli's --set")
    args = ap.parse_args(argv)
    case = Path(args.case)
    print(f"{case.name} {' '.join(args.sets)}; load average {os.getloadavg()} on {os.cpu_count()} cores")
    paper = [run(case, args.sets, "paper", n) for n in sorted(args.paper)]
    ref = paper[-1]
    if len(paper) >= 2:
        a, b = paper[-2]["tip_speed"], paper[-1]["tip_speed"]
        print(f"paper scheme's tip speed at first order from its two finest runs: {2 * b - a:.5f}")
    runs = paper + [run(case, args.sets, "elements", *map(int, kp.split(":"))) for kp in args.elements]
    scale = abs(ref["kappa"][0])
    slope = np.diff(ref["kappa"])
    jump = ref["s"][int(np.argmax(slope))]
    away = np.abs(ref["s"] - jump) > 0.05
    print(f"reference: {ref['label']}; kappa_s rises most steeply at s = {jump:.4f}")
    for res in runs:
        e = res["kappa"] - ref["kappa"]
        print(f"{res['label']:40s} tip speed {res['tip_speed']:.5f}  rms kappa_s {np.sqrt(np.mean(e ** 2)) / scale:.2e}"
              f"  away from the jump {np.sqrt(np.mean(e[away] ** 2)) / scale:.2e}  CPU {res['cpu']:6.1f} s"
              f" (load {res['load']:.1f})")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
