"""Random cases of one yield front ahead of a resting end, each run with the defaults a user gets
(``tipcli run CASE --no-plots``) against the followed front at 61 points and tolerance 1e-10.

Each case is tests/stability/cases/yield-front.toml with an aspect drawn from 0.6 to 0.95, a
flow coupling from 0.2 to 0.85, a Gaussian width from 0.5 to 1.2, t_end 0.1, 0.3 or 1, and a
yield stress between sigma_e at s_N and at the pole (15% to 80% of the way up), so that the wall
yields from the pole to one front. Prints a JSON line per case: the scheme auto chose, the run's
status and its own estimate, the rms kappa_s error relative to the pole's on its output points,
and the relative tip speed error.

    python benchmarks/audit_yield_front.py [SEED] [COUNT]      (environment: OUT, the run folders)
"""
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from tipcli.running.loop import simulate
from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = (ROOT / "tests" / "stability" / "cases" / "yield-front.toml").read_text()


def effective_stress(path: Path) -> np.ndarray:
    built = build(load_scenario(path, ['numerics.scheme="paper"', "wall.yield_stress=0.0"]))
    return np.asarray(built.stepper.evaluate().rates.effective_stress)


def kappa_s(folder: Path) -> tuple:
    rows = list(csv.reader(open(folder / "profile.csv")))
    names = [h.split(" [")[0] for h in rows[0]]
    a = np.array([[float(v) for v in r] for r in rows[1:]])
    s, k = a[:, names.index("s")], a[:, names.index("kappa_s")]
    return s / s[-1], k


def main(seed: int = 1, count: int = 10) -> None:
    rng = np.random.default_rng(seed)
    out = Path(os.environ.get("OUT") or tempfile.mkdtemp(prefix="audit-yield-front-"))
    out.mkdir(parents=True, exist_ok=True)
    done = 0
    while done < count:
        aspect, nu, width = rng.uniform(0.6, 0.95), rng.uniform(0.2, 0.85), rng.uniform(0.5, 1.2)
        t_end = float(rng.choice([0.1, 0.3, 1.0]))
        text = (TEMPLATE.replace("aspect = 0.8", f"aspect = {aspect:.3f}")
                .replace("width = 0.7", f"width = {width:.3f}").replace("t_end = 0.3", f"t_end = {t_end}")
                .replace("flow_coupling = 0.5", f"flow_coupling = {nu:.3f}"))
        path = out / f"case{done}.toml"
        path.write_text(text)
        se = effective_stress(path)
        if not se[0] > 1.05 * se[-1]:  # no front between the pole and s_N
            continue
        sy = float(se[-1] + rng.uniform(0.15, 0.8) * (se[0] - se[-1]))
        path.write_text(text.replace("yield_stress = 1.15", f"yield_stress = {sy:.4f}"))
        run = out / f"case{done}"
        p = subprocess.run(["tipcli", "run", str(path), "--out", str(run), "--no-plots", "--progress", "none",
                            "--overwrite"], capture_output=True, text=True)
        rec = dict(case=path.name, aspect=round(aspect, 3), flow_coupling=round(nu, 3), width=round(width, 3),
                   t_end=t_end, yield_stress=round(sy, 4), exit=p.returncode, traceback="Traceback" in p.stderr)
        summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").exists() else None
        if summary:
            est = summary["error_estimate"]
            rec.update(scheme=summary["scheme"], status=summary["status"], estimate=est.get("value"),
                       met=est.get("met"))
        if summary and summary["notes"] and "stopped at t = " in summary["scheme_reason"]:
            rec["fell_back"] = summary["scheme_reason"]  # made again on the paper scheme: no spectral reference
        elif summary and summary["status"] == "completed":
            ref = build(load_scenario(path, ["numerics.points=61", "numerics.tolerance=1e-10"]))
            res = simulate(ref)
            x, k = kappa_s(run)
            k_ref = ref.stepper.curvature_at(x * ref.stepper.state.growth_length)
            rec["error"] = float(np.sqrt(np.mean((k - k_ref) ** 2)) / abs(k_ref[0]))
            rec["tip_speed_error"] = float(summary["tip_speed"] / res.tip_speed - 1.0)
        print(json.dumps(rec), flush=True)
        done += 1


if __name__ == "__main__":
    main(*(int(v) for v in sys.argv[1:3]))
