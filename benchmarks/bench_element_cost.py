"""The spectral elements' runs against what ``check`` predicts for them (``core/cost.py``).

For each case it builds the scenario (as ``check`` and ``run`` do: the prediction is
``built.work``), runs it, and prints in CPU seconds of this process (one BLAS thread) the set-up
and the simulation beside the predicted seconds and steps, and the work the run counted: solver
steps, right-hand sides, Jacobians, factorisations, the layouts assembled for moving boundaries
and the profile evaluations that followed their edges. The load average is printed with each
line: on a shared machine a timing is an upper side.

Usage: python benchmarks/bench_element_cost.py [CASE.toml ...]
"""
from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = [ROOT / "scenarios" / "moving-ring.toml", ROOT / "scenarios" / "beaded.toml",
         ROOT / "tests" / "stability" / "cases" / "narrow-ring.toml", ROOT / "tests" / "stability" / "cases" / "neck.toml"]


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def measure(path: Path) -> dict:
    from tipcli.running.loop import simulate
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    start = time.process_time()
    built = build(load_scenario(path, trust_plugins=True))
    setup = time.process_time() - start
    start = time.process_time()
    result = simulate(built)
    run = time.process_time() - start
    stepper = built.stepper
    c = stepper.counters()
    motion = getattr(stepper.eq, "motion", None)
    return {"case": path.stem, "nodes": c.get("collocation_points"), "setup": setup, "run": run,
            "predicted": built.work.seconds, "predicted steps": built.work.steps, "t": result.state.time,
            "steps": c.get("solver_steps"), "rhs": c.get("rhs_evaluations"), "jac": c.get("jacobian_evaluations"),
            "lu": c.get("lu_decompositions"), "restarts": c.get("restarts"),
            "placements": getattr(stepper.eq, "placements", 0), "edge calls": getattr(motion, "calls", 0)}


def main(argv: list) -> None:
    paths = [Path(a) for a in argv] or CASES
    for path in paths:
        before = load()
        m = measure(path)
        print(f"{m['case']}: {m['nodes']} nodes, set-up {m['setup']:.2f} s + run {m['run']:.2f} s CPU to t = {m['t']:.3g}"
              f" (predicted {m['predicted']:.3g} s, {m['predicted steps']:.0f} steps); steps {m['steps']}, rhs "
              f"{m['rhs']}, jacobians {m['jac']}, LU {m['lu']}, restarts {m['restarts']}, placements "
              f"{m['placements']}, edge evaluations {m['edge calls']}  [load {before} -> {load()}]", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
