"""The main job, `tipcli run scenarios/fucus.toml`, with each scheme side by side.

For each scheme it measures, over several repeats (best and median):

- the run's own time (``wall_seconds`` of summary.json: the simulation alone),
- the whole process, from the shell to the last file written (figures included),
- the error against a converged reference: the final meridional curvature, rms over the growth
  zone relative to the pole curvature, and the tip advance, against the spectral scheme at
  161 points and tolerance 1e-10 run to the same time (its output points contain the runs' 41).

It also times a fixed piece of work (``SPEED_REFERENCE``) between the spectral runs, as a
reading of the machine's speed at the time.

Usage: python benchmarks/bench_main_job.py [--repeats 5] [--scenario scenarios/fucus.toml]
Run it on an otherwise idle machine: the timings are wall-clock.

``--before SRC`` instead compares this checkout with another source tree (an export of an
earlier commit: ``git archive COMMIT | tar -x -C SRC``), the default scheme only, in interleaved
repeats (before, after, after with ``output.fields=[]``, ...), so that a busy machine slows each
alike; it prints the best and median whole process and run time of each, and the load average.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Optional

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model  # noqa: E402

SCHEMES = {"paper": ["numerics.scheme=paper"], "spectral": ["numerics.scheme=spectral"]}
# 161 points: its uniform output points contain the 41 of the runs (160 = 4 x 40), so the
# curvatures are compared at the same arc lengths, with no interpolation error.
REFERENCE = ["numerics.scheme=spectral", "numerics.points=161", "numerics.tolerance=1e-10"]


def run(scenario: Path, sets: list[str], out: Path, plots: bool = True, source: Optional[Path] = None
        ) -> tuple[float, dict, dict]:
    """Run the command in a fresh process (of the tipcli in ``source``, default this checkout);
    return (whole-process seconds, summary, profile)."""
    cmd = [sys.executable, "-m", "tipcli", "run", str(scenario), "--out", str(out), "--progress", "none",
           "--overwrite"]
    for item in sets:
        cmd += ["--set", item]
    if not plots:
        cmd.append("--no-plots")
    env = {**os.environ, "PYTHONPATH": str(source if source is not None else ROOT)}
    start = time.perf_counter()
    # in the source tree: ``python -m`` puts the working folder first on the path
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=source or ROOT, env=env)
    whole = time.perf_counter() - start
    summary = json.loads((out / "summary.json").read_text())
    from tipcli.output.columns import read_rows

    rows = read_rows(out / "profile.csv")[0]
    profile = {k: np.array([float(r[k]) for r in rows]) for k in ("s", "kappa_s")}
    return whole, summary, profile


# A fixed piece of work to read the machine's speed by, beside the timings: a fresh process that
# imports what the main job's processes import. This host's speed varies by up to two times from
# hour to hour; the whole process against this reference is what stays comparable.
SPEED_REFERENCE = "import typer, numpy, matplotlib.pyplot"


def reference_seconds() -> float:
    """Seconds of a fresh ``python -c SPEED_REFERENCE``."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", SPEED_REFERENCE], check=True, cwd=ROOT)
    return time.perf_counter() - start


def curvature_error(profile: dict, ref: dict) -> float:
    """rms(kappa_s - reference) / reference pole curvature, on the run's own points."""
    s_ref = ref["s"] / ref["s"][-1]
    kappa = np.interp(profile["s"] / profile["s"][-1], s_ref, ref["kappa_s"])
    return float(np.sqrt(np.mean((profile["kappa_s"] - kappa) ** 2)) / abs(ref["kappa_s"][0]))


def compare(before: Path, scenario: Path, repeats: int) -> None:
    """Interleaved repeats of the default run: ``before``'s tipcli, this one, and this one with no
    fields recorded over time."""
    cases = {"before": ([], before), "after": ([], None), "after, fields = []": (["output.fields=[]"], None)}
    import resource

    whole = {k: [] for k in cases}
    own = {k: [] for k in cases}
    cpu = {k: [] for k in cases}  # CPU seconds of the process and its figure processes: less load-bound
    loads = [os.getloadavg()[0]]

    def cpu_seconds() -> float:
        use = resource.getrusage(resource.RUSAGE_CHILDREN)
        return use.ru_utime + use.ru_stime

    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            for name, (sets, source) in cases.items():
                before_cpu = cpu_seconds()
                seconds, summary, _ = run(scenario, sets, Path(tmp) / "r", source=source)
                cpu[name].append(cpu_seconds() - before_cpu)
                whole[name].append(seconds)
                own[name].append(summary["wall_seconds"])
            loads.append(os.getloadavg()[0])
    print(f"machine: {cpu_model()}; load average (1 min) {min(loads):.1f} to {max(loads):.1f} over the runs")
    print(f"\n{scenario.name}, default scheme, {repeats} interleaved repeats, best / median:\n")
    print("| case | whole process (s) | its CPU time (s) | run (s) |")
    print("|---|---|---|---|")
    for name in cases:
        print(f"| {name} | {min(whole[name]):.2f} / {statistics.median(whole[name]):.2f} | "
              f"{min(cpu[name]):.2f} / {statistics.median(cpu[name]):.2f} | "
              f"{min(own[name]):.3f} / {statistics.median(own[name]):.3f} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "fucus.toml")
    ap.add_argument("--before", type=Path, default=None, metavar="SRC",
                    help="compare with the tipcli of this source tree (interleaved)")
    args = ap.parse_args()
    if args.before is not None:
        compare(args.before.resolve(), args.scenario.resolve(), args.repeats)
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        print(f"machine: {cpu_model()}; Python {sys.version.split()[0]}, NumPy {np.__version__}")
        _, first, _ = run(args.scenario, [], tmp / "default", plots=False)
        print(f"default scheme: {first['scheme']}" + (f" ({first.get('scheme_reason')})" if first.get("scheme_reason")
                                                        else ""))
        t_stop = first["t_end"]
        _, ref_summary, ref = run(args.scenario, REFERENCE + [f"stop.t_end={t_stop!r}", "stop.rules=[]"],
                                  tmp / "ref", plots=False)
        ref_advance = ref_summary["tip_advance"]
        rows, references = {}, []
        for name, sets in SCHEMES.items():
            sets = sets + [f"stop.t_end={t_stop!r}", "stop.rules=[]"]
            wholes, runs = [], []
            for _ in range(args.repeats):
                whole, summary, profile = run(args.scenario, sets, tmp / name)
                wholes.append(whole)
                runs.append(summary["wall_seconds"])
                if name == "spectral":  # read between the runs it is compared with
                    references.append(reference_seconds())
            rows[name] = {
                "run_best": min(runs), "run_median": statistics.median(runs),
                "whole_best": min(wholes), "whole_median": statistics.median(wholes),
                "steps": summary["steps"], "points": summary["points"],
                "curvature_error": curvature_error(profile, ref),
                "advance_error": abs(summary["tip_advance"] - ref_advance) / abs(ref_advance),
            }
        print(f"\nto t = {t_stop:g} (the time the default run stops), {args.repeats} repeats, best / median:\n")
        print("| scheme | points | steps | run (s) | whole process (s) | curvature error | tip-advance error |")
        print("|---|---|---|---|---|---|---|")
        for name, r in rows.items():
            print(f"| {name} | {r['points']} | {r['steps']} | {r['run_best']:.3f} / {r['run_median']:.3f} | "
                  f"{r['whole_best']:.2f} / {r['whole_median']:.2f} | {r['curvature_error']:.2e} | "
                  f"{r['advance_error']:.2e} |")
        p, sp = rows["paper"], rows["spectral"]
        print(f"\nratios paper / spectral: run {p['run_best'] / sp['run_best']:.0f}x, whole process "
              f"{p['whole_best'] / sp['whole_best']:.1f}x, curvature error {p['curvature_error'] / sp['curvature_error']:.0f}x")
        ref_best, ref_median = min(references), statistics.median(references)
        print(f"\nthe machine's speed meanwhile: `python -c \"{SPEED_REFERENCE}\"` {ref_best:.2f} / {ref_median:.2f} s; "
              f"the spectral whole process is {sp['whole_best'] / ref_best:.2f} / {sp['whole_median'] / ref_median:.2f} "
              "times that")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
