"""One yield front ahead of a resting end (tests/stability/cases/yield-front.toml and variants):
each scheme's error and CPU against the spectral scheme that follows the front, at many points and
a fine tolerance, for docs/model.md section 14 and docs/performance.md.

For each case it runs, to the case's t_end: the reference (the followed front at --ref points,
tolerance 1e-10); the spectral scheme as ``auto`` gives it (the followed front) at --spectral
points with the default tolerance; the paper scheme at --paper points; and, with --global, the
spectral scheme's global basis without the front's boundary (how the spectral scheme did before).
It prints, per run, the rms kappa_s error relative to the pole's on the run's own output points
(the reference's interpolant is piecewise: exact on either side of the jump), the largest error
and where it is, the relative tip speed error, the run's own error estimate where the run made
one (``--estimate``: the CLI's, with its coarser run), and the CPU seconds of the stepping loop
(``time.process_time``) with the load average beside it (the machine may be shared).

Usage: python benchmarks/bench_yield_front.py [--case PATH] [--set KEY=VALUE ...] [--ref 81]
       [--spectral 21 31 41] [--paper 41 81 161] [--global 41] [--t-end T]
"""
from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from _machine import stepped  # noqa: E402  (benchmarks/ is on sys.path when run)

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "tests" / "stability" / "cases" / "yield-front.toml"


def run(case, sets, scheme: str, points: int, tolerance=None, follow: bool = True) -> dict:
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    over = [*sets, f'numerics.scheme="{scheme}"', f"numerics.points={points}"]
    if tolerance is not None:
        over.append(f"numerics.tolerance={tolerance}")
    built = build(load_scenario(case, over))
    stepper = built.stepper
    if scheme == "spectral" and not follow:  # the global basis, as before the front was followed
        import copy

        from tipcli.core.spectral import SpectralStepper
        from tipcli.scenario.build import initial_outline

        stepper = SpectralStepper(built.model, copy.deepcopy(built.state), breaks=[], tolerance=tolerance,
                                  initial=initial_outline(built.scenario, points=max(1001, points)))
    t_end = built.scenario.stop.t_end
    cpu = stepped(stepper, t_end)
    ev = stepper.evaluate()
    follows = getattr(stepper, "follows_front", False)
    fronts = list(stepper.eq.fronts() * stepper.state.growth_length) if follows else []
    return dict(scheme=scheme, points=points, follow=follow and getattr(stepper, "follows_front", False), cpu=cpu,
                load=os.getloadavg()[0], stepper=stepper, tip_speed=float(ev.velocity.normal[0]),
                s=np.array(stepper.state.s), kappa=np.asarray(ev.geom.kappa_s, dtype=float), fronts=fronts)


def error(res: dict, ref: dict) -> tuple:
    k_ref = ref["stepper"].curvature_at(res["s"] / res["s"][-1] * ref["s"][-1])
    d = res["kappa"] - k_ref
    i = int(np.argmax(np.abs(d)))
    scale = abs(k_ref[0])
    return (float(np.sqrt(np.mean(d * d)) / scale), float(abs(d[i]) / scale), float(res["s"][i] / res["s"][-1]),
            res["tip_speed"] / ref["tip_speed"] - 1.0)


def estimate(case, sets, scheme: str, points: int) -> str:
    """The CLI run's own error estimate (with its coarser run)."""
    import json
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "tipcli", "run", str(case), "--out", f"{tmp}/r", "--no-plots", "--progress",
               "none", "--set", f'numerics.scheme="{scheme}"', "--set", f"numerics.points={points}"]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, capture_output=True, text=True)
        try:
            est = json.loads(Path(f"{tmp}/r/summary.json").read_text())["error_estimate"]
        except (OSError, KeyError, ValueError):
            return "-"
    return "-" if est.get("value") is None else f"{est['value']:.2g} ({'met' if est['met'] else 'not met'})"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(CASE))
    ap.add_argument("--set", dest="sets", action="append", default=[], help="a scenario override, KEY=VALUE")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--ref", type=int, default=81)
    ap.add_argument("--spectral", type=int, nargs="*", default=[21, 31, 41])
    ap.add_argument("--paper", type=int, nargs="*", default=[41, 81, 161])
    ap.add_argument("--global", dest="global_", type=int, nargs="*", default=[])
    ap.add_argument("--estimate", action="store_true", help="also run each through the CLI for its own estimate")
    args = ap.parse_args(argv)
    sets = list(args.sets) + ([f"stop.t_end={args.t_end}"] if args.t_end is not None else [])
    print(f"load average {os.getloadavg()} on {os.cpu_count()} cores (the machine may be shared)")
    ref = run(args.case, sets, "spectral", args.ref, 1e-10)
    assert ref["follow"], "the reference does not follow a front: not a case of one front ahead of a resting end"
    print(f"{Path(args.case).name} {' '.join(sets)}: reference, the followed front at {args.ref} points, tolerance "
          f"1e-10: tip speed {ref['tip_speed']:.8g}, front at s = {ref['fronts'][0]:.6f}, CPU {ref['cpu']:.1f} s")
    runs = ([run(args.case, sets, "spectral", n) for n in args.spectral]
            + [run(args.case, sets, "spectral", n, follow=False) for n in args.global_]
            + [run(args.case, sets, "paper", n) for n in args.paper])
    print("| scheme | points | rms kappa_s | largest (x) | tip speed | estimate | CPU s (load) |")
    print("|---|---|---|---|---|---|---|")
    for res in runs:
        rms, top, where, dv = error(res, ref)
        name = ("spectral, followed front" if res["follow"] else "spectral, global basis") if res[
            "scheme"] == "spectral" else "paper"
        est = estimate(args.case, sets, res["scheme"], res["points"]) if args.estimate and (
            res["scheme"] == "paper" or res["follow"]) else "-"
        print(f"| {name} | {res['points']} | {rms:.2e} | {top:.1e} ({where:.3f}) | {dv:+.1e} | {est} | "
              f"{res['cpu']:.1f} ({res['load']:.1f}) |")


if __name__ == "__main__":
    sys.exit(main())
