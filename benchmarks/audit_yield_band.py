"""Random yield bands, each run with the defaults a user gets (``tipcli run CASE --no-plots``)
against the paper scheme at twice the intervals of the default's last run (and at that run's
points again, for the tip speed's first-order extrapolation).

Each case is scenarios/yield-band.toml with an aspect drawn from 0.6 to 0.8, a Gaussian width from
0.6 to 0.9, a flow coupling rising linearly from 0.1 to 0.3 at the pole to 0.5 to 0.7 at s_N,
t_end 0.2 to 0.4, and a yield stress between the initial effective stress's least value inside
the zone and its value at s_N (20% to 80% of the way up), so that a band stops yielding while the
end flows. Prints a JSON line per case: the scheme auto chose, the points of each run the default
made, the status line, its own estimates (kappa_s and tip speed), the rms kappa_s error relative
to the pole's on the run's output points (the reference interpolated linearly in s / s_N) and the
tip speed's error against the extrapolated reference; and the tip speed of the spectral scheme on 16
uniform elements (``numerics.elements = "uniform"``, 81 points) against the same reference.

    python benchmarks/audit_yield_band.py [SEED] [COUNT]      (environment: OUT, the run folders)
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from tipcli.scenario import load_scenario
from tipcli.scenario.build import build

sys.path.insert(0, str(Path(__file__).resolve().parent))
from audit_yield_front import kappa_s as profile  # noqa: E402  (s / s_N and kappa_s of a run's profile.csv)

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = (ROOT / "scenarios" / "yield-band.toml").read_text()


def effective_stress(path: Path) -> np.ndarray:
    built = build(load_scenario(path, ['numerics.scheme="paper"', "wall.yield_stress=0.0",
                                       "numerics.points=201"]))
    return np.asarray(built.stepper.evaluate().rates.effective_stress)


def tipcli_run(path: Path, out: Path, sets=()) -> tuple:
    cmd = ["tipcli", "run", str(path), "--out", str(out), "--no-plots", "--progress", "none", "--overwrite"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    status = [line for line in (p.stdout + p.stderr).splitlines()
              if re.match(r"(completed|stopped|failed|interrupted)\b", line)]
    return p, summary, (status[-1] if status else None), wall


def main(seed: int = 1, count: int = 6) -> None:
    rng = np.random.default_rng(seed)
    out = Path(os.environ.get("OUT") or tempfile.mkdtemp(prefix="audit-yield-band-"))
    out.mkdir(parents=True, exist_ok=True)
    done = tries = 0
    while done < count and tries < 20 * count:
        tries += 1
        aspect, width = rng.uniform(0.6, 0.8), rng.uniform(0.6, 0.9)
        at_pole, at_end = rng.uniform(0.1, 0.3), rng.uniform(0.5, 0.7)
        t_end = round(float(rng.uniform(0.2, 0.4)), 2)
        text = (TEMPLATE.replace("aspect = 0.7 ", f"aspect = {aspect:.3f} ")
                .replace("width = 0.7 ", f"width = {width:.3f} ")
                .replace("at_pole = 0.2, at_end = 0.6", f"at_pole = {at_pole:.3f}, at_end = {at_end:.3f}")
                .replace("t_end = 0.3", f"t_end = {t_end}"))
        path = out / f"band{seed}-{done}.toml"
        path.write_text(text)
        se = effective_stress(path)
        inner = se[5:-5]
        least = int(np.argmin(inner)) + 5
        if not (se[-1] > 1.01 * se[least] and se[0] > se[-1]):  # no band that rests while the end flows
            continue
        sy = float(se[least] + rng.uniform(0.2, 0.8) * (se[-1] - se[least]))
        path.write_text(text.replace("yield_stress = 1.16 ", f"yield_stress = {sy:.4f} "))
        rec = dict(case=path.name, aspect=round(aspect, 3), width=round(width, 3),
                   flow_coupling=[round(at_pole, 3), round(at_end, 3)], t_end=t_end, yield_stress=round(sy, 4))
        p, summary, status, wall = tipcli_run(path, out / path.stem)
        rec.update(exit=p.returncode, traceback="Traceback" in p.stdout + p.stderr, status_line=status,
                   wall_seconds=round(wall, 1))
        if summary is None or summary["status"] != "completed":
            rec["status"] = summary and summary["status"]
            print(json.dumps(rec), flush=True)
            done += 1
            continue
        est = summary["error_estimate"]
        points = summary["points"]
        rec.update(scheme=summary["scheme"], points=points,
                   runs=[r.get("points") for r in (summary.get("refined_from") or {}).get("runs", [])],
                   estimate=est.get("value"), met=est.get("met"),
                   tip_speed_estimate=(est.get("tip_speed_error") or est.get("tip_speed_difference") or 0.0)
                   / abs(summary["tip_speed"]))
        ref_points = 2 * points - 1
        _, ref, _, ref_wall = tipcli_run(path, out / f"{path.stem}-ref",
                                         ["numerics.scheme=paper", f"numerics.points={ref_points}"])
        _, same, _, _ = tipcli_run(path, out / f"{path.stem}-same",
                                   ["numerics.scheme=paper", f"numerics.points={points}"])
        x, k = profile(out / path.stem)
        xr, kr = profile(out / f"{path.stem}-ref")
        k_ref = np.interp(x, xr, kr)
        v_ref = 2 * ref["tip_speed"] - same["tip_speed"]  # first order from N and 2N - 1 points
        rec.update(reference_points=ref_points, reference_seconds=round(ref_wall, 1),
                   error=float(np.sqrt(np.mean((k - k_ref) ** 2)) / abs(k_ref[0])),
                   tip_speed=summary["tip_speed"], tip_speed_reference=v_ref,
                   tip_speed_error=float(summary["tip_speed"] / v_ref - 1.0))
        # the spectral scheme on 16 uniform elements (docs/model.md section 14), against the same reference
        _, uniform, _, uniform_wall = tipcli_run(path, out / f"{path.stem}-uniform",
                                                 ['numerics.elements="uniform"', "numerics.points=81"])
        if uniform is not None and uniform["status"] == "completed":
            rec.update(uniform_tip_speed=uniform["tip_speed"], uniform_seconds=round(uniform_wall, 1),
                       uniform_tip_speed_error=float(uniform["tip_speed"] / v_ref - 1.0))
        rec["covered"] = rec["estimate"] is not None and rec["error"] <= 2 * rec["estimate"]
        rec["tip_speed_covered"] = abs(rec["tip_speed_error"]) <= 2 * rec["tip_speed_estimate"]
        print(json.dumps(rec), flush=True)
        done += 1


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
