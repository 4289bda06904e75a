"""The model run's own cost, this checkout against another source tree, interleaved.

For each round, first the tree ``--before`` and then this checkout (each in a fresh process, with
``PYTHONPATH`` set to its tree):

- the main job's simulation (``scenarios/fucus.toml`` by default): ``--runs`` builds and runs in
  one process after one warm-up, the best and the median seconds of the run (``simulate``) and of
  the build; then the Python calls per solver step and per right-hand side, counted by cProfile
  over one run (a count: it does not depend on the machine's load);
- the fit's runs in one process, in the pattern of a Jacobian (a new point, then its three
  columns: the radius changed in the first, the wall's keys in the others), ``--fit-points``
  points: the CPU and wall milliseconds per run (build and run), best and median;
- the shipped fit (docs/fitting.md's first command) with ``--workers 1``: the whole command's wall
  time and the CPU seconds of its process, and the fit's own seconds from ``fit.json``.

The load average is printed beside every figure: on a shared machine the rounds' spread says how
far the figures can be read. Usage::

    git archive COMMIT | tar -x -C SRC
    python benchmarks/bench_lean_runs.py --before SRC --rounds 3 [--runs 20] [--no-fit]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import run_timed  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FIT = ["fit", "scenarios/fit/cell.toml", "--data", "scenarios/fit/obs.csv", "--tip-speed",
       "scenarios/fit/speeds.csv", "--align", "none", "--free", "cell.radius=0.8:1.3",
       "--free", "wall.extensibility.width=0.2:1", "--free", "wall.flow_coupling=0.1:0.9", "--workers", "1",
       "--progress", "none"]

# Runs in the child process (the tree under test first on its path).
CHILD = r"""
import cProfile, json, pstats, statistics, sys, time
from tipcli.running.loop import simulate
from tipcli.scenario.build import build
from tipcli.scenario.load import load_scenario
scenario, runs = sys.argv[1], int(sys.argv[2])
simulate(build(load_scenario(scenario)))
builds, sims = [], []
for _ in range(runs):
    t0 = time.perf_counter()
    built = build(load_scenario(scenario))
    t1 = time.perf_counter()
    result = simulate(built)
    sims.append(time.perf_counter() - t1)
    builds.append(t1 - t0)
built = build(load_scenario(scenario))
profile = cProfile.Profile()
profile.enable()
result = simulate(built)
profile.disable()
calls = pstats.Stats(profile).total_calls
counters = built.stepper.counters()
print(json.dumps({"sim": [min(sims), statistics.median(sims)], "build": [min(builds), statistics.median(builds)],
                  "steps": result.state.steps, "rhs": counters.get("rhs_evaluations"), "calls": calls}))
"""


CHILD_FIT = r"""
import json, statistics, sys, time
from pathlib import Path
from tipcli import fitting
here, points = Path("scenarios/fit"), int(sys.argv[1])
problem = fitting.prepare(here / "cell.toml", here / "obs.csv", ["cell.radius=0.8:1.3",
                          "wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"],
                          speeds=here / "speeds.csv", align="none")
problem.residuals([1.1, 0.6, 0.4])
cpu, wall = [], []
for k in range(points):
    base = [1.05 + 1e-3 * k, 0.55 + 1e-3 * k, 0.45]
    xs = [base] + [[v + (3e-4 if i == j else 0.0) for i, v in enumerate(base)] for j in range(3)]
    c0, w0 = time.process_time(), time.perf_counter()
    for x in xs:
        problem.residuals(x)
    cpu.append((time.process_time() - c0) / len(xs))
    wall.append((time.perf_counter() - w0) / len(xs))
print(json.dumps({"cpu": [min(cpu), statistics.median(cpu)], "wall": [min(wall), statistics.median(wall)]}))
"""


def fit_runs(tree: Path, points: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", CHILD_FIT, str(points)], check=True, capture_output=True,
                         text=True, cwd=tree, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def load() -> str:
    return "%.1f" % os.getloadavg()[0]


def simulation(tree: Path, scenario: str, runs: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", CHILD, scenario, str(runs)], check=True, capture_output=True,
                         text=True, cwd=tree, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit(tree: Path) -> tuple[float, float, float]:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu, _ = run_timed([sys.executable, "-m", "tipcli", *FIT, "--out", str(Path(tmp) / "fit")],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tree, env=env)
        own = json.loads((Path(tmp) / "fit" / "fit.json").read_text())["seconds"]
    return wall, cpu, own


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, metavar="SRC")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--scenario", default="scenarios/fucus.toml")
    ap.add_argument("--fit-points", type=int, default=8)
    ap.add_argument("--no-fit", action="store_true")
    args = ap.parse_args()
    trees = (("before", args.before.resolve()), ("after", ROOT))
    print(f"# {args.scenario}: {args.runs} runs per process; the shipped fit, --workers 1; "
          "the machine may be shared: the load average is beside each figure")
    for k in range(args.rounds):
        for name, tree in trees:
            before = load()
            s = simulation(tree, args.scenario, args.runs)
            print(f"round {k + 1} {name:6s} run {s['sim'][0]:.4f} / {s['sim'][1]:.4f} s, build {s['build'][0]:.4f} / "
                  f"{s['build'][1]:.4f} s (best / median), {s['steps']} steps, {s['rhs']} rhs, "
                  f"{s['calls'] / s['steps']:.0f} calls per step, {s['calls'] / s['rhs']:.0f} per rhs "
                  f"(load {before}-{load()})", flush=True)
        for name, tree in trees:
            before = load()
            f = fit_runs(tree, args.fit_points)
            print(f"round {k + 1} {name:6s} fit's run: CPU {1e3 * f['cpu'][0]:.1f} / {1e3 * f['cpu'][1]:.1f} ms, wall "
                  f"{1e3 * f['wall'][0]:.1f} / {1e3 * f['wall'][1]:.1f} ms (best / median; load {before}-{load()})",
                  flush=True)
        if args.no_fit:
            continue
        for name, tree in trees:
            before = load()
            wall, cpu, own = fit(tree)
            print(f"round {k + 1} {name:6s} fit --workers 1: {wall:.2f} s wall, {cpu:.2f} s CPU, the fit {own:.2f} s "
                  f"(load {before}-{load()})", flush=True)


if __name__ == "__main__":
    main()
