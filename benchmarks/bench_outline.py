"""On-demand benchmark of ``tipcli outline``: the shipped micrographs to outlines, then to a fit.

Usage::

    python benchmarks/bench_outline.py            # outlines of the six frames, then the fit
    python benchmarks/bench_outline.py --no-fit   # the outlines only

Measures the six frames of ``scenarios/fit/micrographs`` (``truth.toml`` drawn by
``scenarios/fit/make_data.py``: 0.04 per pixel, one frame every 0.05 from t = 0.05), prints
the time per frame, each frame's radius and asymmetry and the tip speeds against the true
ones; then fits ``cell.radius``, ``wall.extensibility.width`` and ``wall.flow_coupling`` of
``scenarios/fit/cell.toml`` to those outlines and tip speeds and prints the runs, the time and
how far each estimate lies from the truth in standard errors. Timings are wall-clock: the load
average is printed with them. Needs the images extra (``pip install ".[images]"``).
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model  # noqa: E402

import tipcli  # noqa: E402
from tipcli.analysis.micrographs import Settings, measure_series, write_outlines  # noqa: E402

HERE = Path(__file__).resolve().parent.parent / "scenarios" / "fit"
PIXEL = 0.04
TRUTH = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}
BOUNDS = {"cell.radius": (0.8, 1.3), "wall.extensibility.width": (0.2, 1.0), "wall.flow_coupling": (0.1, 0.9)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-fit", action="store_true", help="measure the frames only")
    args = ap.parse_args()
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.2f}")
    t0 = time.perf_counter()
    series = measure_series([HERE / "micrographs"], Settings(pixel_size=PIXEL), interval=0.05, start=0.05,
                            units="nondimensional")
    seconds = time.perf_counter() - t0
    n = len(series.frames)
    print(f"outline of {n} frames ({series.frames[0].shape[1]} x {series.frames[0].shape[0]} px): {seconds:.2f} s "
          f"({seconds / n:.2f} s per frame, reading included)")
    for f in series.frames:
        o = f.outline
        print(f"  {f.label}, t = {f.t:g}: " + (f"refused: {f.refused}" if o is None else
              f"{len(o.r)} points, radius {o.radius * PIXEL:.4f}, asymmetry rms {o.asymmetry_rms:.3f} px"))
    truth = tipcli.simulate(HERE / "truth.toml")
    for t, v in series.speeds:
        true = float(np.interp(t, truth.history["t"], truth.history["tip_speed"]))
        print(f"  tip speed at t = {t:g}: {v:.4f} (true {true:.4f}, {100 * (v / true - 1):+.1f}%)")
    if args.no_fit:
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        out = write_outlines(series, Path(tmp) / "outline", overlays=False).path
        t0 = time.perf_counter()
        result = tipcli.fit(HERE / "cell.toml", out / "obs.csv", BOUNDS, tip_speeds=out / "speeds.csv")
        seconds = time.perf_counter() - t0
    print(f"fit of {len(BOUNDS)} parameters ({', '.join(BOUNDS)}) to the outlines and tip speeds, alignment shift: "
          f"{result.runs} runs, {seconds:.1f} s")
    for key, true in TRUTH.items():
        est, se = result.estimates[key], result.errors[key]
        away = f"{(est - true) / se:+.2f} se from the truth" if se else "no standard error"
        print(f"  {key} = {est:.5f} +- {se if se is None else f'{se:.5f}'} (truth {true}; {away})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
