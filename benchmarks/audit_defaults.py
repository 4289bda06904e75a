"""What a user gets by default: each scenario run as given (`tipcli run X.toml --no-plots`), against
the spectral scheme at 2N - 1 points and tolerance 1e-9 and, where `tipcli check` predicts it
cheap (PB seconds, 150 by default), the paper scheme at 161 (else 81) points.

    python benchmarks/audit_defaults.py [--paper-default] CASE.toml ...

Prints per case: scheme, points, nodes, tip speed, the run's own error estimate and whether it is
met, user CPU seconds and the load average, and for each comparison the relative rms kappa_s
difference over |kappa_s(0)| on the default's points, its largest value and where, and the
relative tip speed difference. --paper-default also runs the paper scheme at the default points.
Environment: TIPCLI (the tipcli executable), OUT (the run folders), LOGF (a JSON-lines log), TAG.
"""
import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path
import numpy as np

TIP = os.environ.get("TIPCLI", "tipcli")
OUT = Path(os.environ.get("OUT", "runs/audit"))
OUT.mkdir(parents=True, exist_ok=True)
LOG = Path(os.environ.get("LOGF", str(OUT / "audit.jsonl")))

def run(case, tag, sets=(), extra=()):
    out = OUT / f"{Path(case).stem}-{tag}"
    cmd = ["nice", "-n", "10", TIP, "run", str(case), "--out", str(out), "--no-plots", "--progress", "none",
           "--overwrite"]
    for s in sets:
        cmd += ["--set", s]
    cmd += list(extra)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.time()
    la0 = os.getloadavg()[0]
    p = subprocess.run(cmd, capture_output=True, text=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rec = {"case": Path(case).stem, "tag": tag, "sets": list(sets), "rc": p.returncode,
           "user": r1.ru_utime - r0.ru_utime, "wall": time.time() - w0, "load": [la0, os.getloadavg()[0]],
           "stdout": p.stdout[-2000:], "stderr": p.stderr[-3000:], "traceback": "Traceback" in p.stderr + p.stdout}
    status = [line for line in p.stdout.splitlines() + p.stderr.splitlines()
              if re.match(r"(completed|stopped|failed|interrupted)\b", line)]
    rec["status_line"] = status[-1] if status else None
    sj = out / "summary.json"
    if sj.exists():
        d = json.loads(sj.read_text())
        rec.update(tip_speed=d.get("tip_speed"), scheme=d.get("scheme"), points=d.get("points"),
                   nodes=(d.get("solver") or {}).get("collocation_points"), status=d.get("status"),
                   scheme_reason=d.get("scheme_reason"), est=(d.get("error_estimate") or {}).get("value"),
                   met=(d.get("error_estimate") or {}).get("met"), basis=(d.get("error_estimate") or {}).get("basis"),
                   notes=d.get("notes"), steps=d.get("steps"))
        rec["dir"] = str(out)
    return rec

def profile(d):
    import csv
    rows = list(csv.reader(open(Path(d) / "profile.csv")))
    names = [h.split(" [")[0] for h in rows[0]]
    cols = [names.index("s"), names.index("kappa_s")]
    a = np.array([[float(r[i]) for i in cols] for r in rows[1:]])
    c = dict(zip(["s", "kappa_s"], a.T))
    return c["s"] / c["s"][-1], c["kappa_s"]

def compare(a, ref):
    if not (a.get("dir") and ref.get("dir")):
        return None
    from scipy.interpolate import CubicSpline
    xa, ka = profile(a["dir"])
    xr, kr = profile(ref["dir"])
    kri = CubicSpline(xr, kr)(xa)
    # exact where the grids coincide
    for i, x in enumerate(xa):
        j = np.argmin(abs(xr - x))
        if abs(xr[j] - x) < 1e-9:
            kri[i] = kr[j]
    e = float(np.sqrt(np.mean((ka - kri) ** 2)) / abs(kri[0]))
    emax = float(np.max(abs(ka - kri)) / abs(kri[0]))
    xm = float(xa[np.argmax(abs(ka - kri))])
    dv = (a["tip_speed"] - ref["tip_speed"]) / abs(ref["tip_speed"])
    return {"rms": e, "max": emax, "x_max": xm, "dv": dv}

def predicted(case, sets):
    cmd = [TIP, "check", str(case)] + sum([["--set", s] for s in sets], [])
    p = subprocess.run(cmd, capture_output=True, text=True)
    m = re.search(r"about ([\d.]+) (s|min|h)\b", p.stdout + p.stderr)
    if not m:
        return None
    return float(m.group(1)) * {"s": 1, "min": 60, "h": 3600}[m.group(2)]

def audit(case, paper_default=False, paper_budget=150, tag=""):
    recs = {}
    recs["default"] = run(case, "default" + tag)
    n = recs["default"].get("points") or 41
    recs["ref"] = run(case, "ref" + tag,
                      ["numerics.scheme=spectral", f"numerics.points={2 * n - 1}", "numerics.tolerance=1e-9"])
    for pts in (161, 81):
        sets = ["numerics.scheme=paper", f"numerics.points={pts}"]
        t = predicted(case, sets)
        if t is not None and t < paper_budget:
            recs[f"paper{pts}"] = run(case, f"paper{pts}", sets)
            break
        else:
            print(f"  skip paper {pts}: predicted {t}", flush=True)
    if paper_default:
        recs["paper41"] = run(case, "paper41", ["numerics.scheme=paper"])
    res = {"case": Path(case).stem, "runs": recs}
    for k, r in recs.items():
        if k != "ref":
            res[f"{k}_vs_ref"] = compare(r, recs["ref"])
    for k in recs:
        if k.startswith("paper") and k != "paper41" and "paper41" in recs:
            res["paper41_vs_" + k] = compare(recs["paper41"], recs[k])
    if "default" in recs:
        for k in recs:
            if k.startswith("paper") and k != "paper41":
                res["default_vs_" + k] = compare(recs["default"], recs[k])
                res["ref_vs_" + k] = compare(recs["ref"], recs[k])
    with open(LOG, "a") as f:
        f.write(json.dumps(res) + "\n")
    d = recs["default"]
    print(f"{res['case']}: {d.get('scheme')} pts={d.get('points')} nodes={d.get('nodes')} rc={d['rc']} "
          f"v={d.get('tip_speed')} "
          f"est={d.get('est')} met={d.get('met')} user={d['user']:.1f}s load={d['load'][0]:.2f} | "
          + " | ".join(f"{k}: {v}" for k, v in res.items() if k.endswith(tuple(recs)) and "_vs_" in k), flush=True)
    print("   status:", d.get("status_line"), flush=True)

if __name__ == "__main__":
    pd = "--paper-default" in sys.argv
    for c in [a for a in sys.argv[1:] if not a.startswith("--")]:
        audit(c, paper_default=pd, paper_budget=float(os.environ.get("PB", 150)), tag=os.environ.get("TAG", ""))
