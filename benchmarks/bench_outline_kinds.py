"""On-demand benchmark of ``tipcli outline`` on each kind of image and on a contour: the time to
measure one frame, and what ``--contrast auto`` adds to it.

Usage::

    python benchmarks/bench_outline_kinds.py

Renders one 110 x 120 px frame of each kind (a hemisphere-capped cylinder of radius 20 px,
tilted by 35 degrees: a bright wall with noise 0.02, a bright-field wall with a halo, a filled
cell with shot noise of 20 counts) and the true contour of the same cell, then times, in one
interleaved loop (five rounds, the fastest of each kept), ``measure_frame`` with the kind given
and with ``auto``, and ``measure_contour`` as it is and with every point of the dense contour
mirrored (0.05 px apart, as before). Prints the load average with the times. Needs the images
extra (``pip install ".[images]"``).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def main() -> int:
    from test_outline_images import capped_cylinder
    from test_outline_kinds import true_contour

    from tipcli.analysis import contours as ct
    from tipcli.analysis import micrographs as mg

    px, where = 0.05, dict(pixel_size=0.05, shape=(110, 120), pole=(80.2, 45.7), angle=35.0)
    r, z = capped_cylinder()
    frames = {
        "bright-wall": mg.render_micrograph(r, z, noise=0.02, **where),
        "dark-wall": mg.render_bright_field(r, z, noise=0.03, **where),
        "bright-cell": mg.render_cell(r, z, photons=20.0, **where),
    }
    contour = true_contour(r, z, where["pole"], where["angle"], where["shape"])
    resample = ct._resample

    def dense_probe(pts, step):  # the mirrored points as dense as the contour itself
        return resample(pts, min(step, 0.05))

    times: dict = {}

    def clock(key, call):
        t = time.perf_counter()
        call()
        times.setdefault(key, []).append(time.perf_counter() - t)

    for _ in range(5):
        for kind, img in frames.items():
            clock((kind, "given"), lambda: mg.measure_frame(img, mg.Settings(pixel_size=px, contrast=kind)))
            clock((kind, "auto"), lambda: mg.measure_frame(img, mg.Settings(pixel_size=px)))
        clock(("contour", "mirrored every 0.5 px"), lambda: ct.measure_contour(contour, mg.Settings(pixel_size=px)))
        ct._resample = dense_probe
        try:
            clock(("contour", "mirrored every 0.05 px"),
                  lambda: ct.measure_contour(contour, mg.Settings(pixel_size=px)))
        finally:
            ct._resample = resample
    print(f"load average {os.getloadavg()[0]:.1f} (1 min)")
    for (kind, how), t in times.items():
        print(f"{kind:12s} {how:24s} {1e3 * min(t):8.0f} ms")
    for kind in frames:
        print(f"{kind:12s} auto / given: {min(times[(kind, 'auto')]) / min(times[(kind, 'given')]):.2f}")
    dense, sparse = (min(times[("contour", f"mirrored every {d} px")]) for d in ("0.05", "0.5"))
    print(f"contour 0.05 px / 0.5 px: {dense / sparse:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
