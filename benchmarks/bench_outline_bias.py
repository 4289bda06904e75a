"""On-demand measurement of ``tipcli outline``'s own bias along the outline: noise-free rendered
frames traced, and each traced point's signed distance (px, positive outside) from the outline
the frame was drawn from, by its arc length from the junction of the tip and the shank.

Usage::

    python benchmarks/bench_outline_bias.py                  # both shapes
    python benchmarks/bench_outline_bias.py --shape example  # the shipped example's six frames only

Shapes:

- ``example``: the six frames of ``scenarios/fit/micrographs`` as ``scenarios/fit/make_data.py``
  draws them (0.04 per pixel, tilted by 20 degrees, blurred by 1.5 px) but without noise and
  stored in 16 bits; the junction is the end of the growth zone (``true_curve``'s ``u_zone``);
- ``cylinder``: a hemisphere of radius 25 px on a cylinder, at ``--poses`` random tilts and
  sub-pixel positions; the junction is where the cap meets the cylinder.

Prints, per shape, the mean bias and its spread over the frames in bins of 1 px of arc length
around the junction (-8 to +8 px), the mean over the cap and over the shank away from it, and
the largest mean. Needs the images extra (``pip install ".[images]"``).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BINS = np.arange(-8.0, 8.5, 1.0)  # px of arc length from the junction


def _make_data():
    spec = importlib.util.spec_from_file_location("make_data", ROOT / "scenarios" / "fit" / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _nearest(curve_pts: np.ndarray, curve_u: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point, the parameter and the index of the nearest point of a dense curve."""
    d = np.hypot(pts[:, None, 0] - curve_pts[None, :, 0], pts[:, None, 1] - curve_pts[None, :, 1])
    i = np.argmin(d, axis=1)
    return curve_u[i], i


def example_bias() -> list:
    """(arc length from the junction, bias) in px of every traced point of the six frames."""
    from skimage import io

    from tipcli.analysis.micrographs import Settings, measure_frame, render_micrograph
    from tipcli.fitting.distances import outline_spline

    md = _make_data()
    outlines, _ = md.truth(times=md.FRAME_TIMES)
    u_axis = np.array([np.cos(np.radians(md.ANGLE)), -np.sin(np.radians(md.ANGLE))])
    origin = np.array([26.0, 86.0])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, t in enumerate(md.FRAME_TIMES, start=1):
            r, z, zone = outlines[t]
            curve, u_end = md.true_curve(r, z, zone)
            _, u_zone, *_ = outline_spline(r[:zone], z[:zone])  # the growth zone's length (the curve's parameter)
            uu = np.linspace(0.0, u_end, 6000)
            dense, normal = curve(uu)
            dense[0, 0] = 0.0
            img = render_micrograph(dense[::10, 0], dense[::10, 1], pixel_size=md.PIXEL, shape=(128, 144),
                                    pole=tuple(origin + z[0] / md.PIXEL * u_axis), angle=md.ANGLE, blur=1.5,
                                    background=0.15)
            path = Path(tmp) / f"frame-{k}.png"  # as a file, the way `tipcli outline` reads it (16 bits)
            io.imsave(path, np.clip(img * 25000, 0, 65535).astype(np.uint16), check_contrast=False)
            o = measure_frame(io.imread(path).astype(float), Settings(pixel_size=md.PIXEL))
            pts = np.column_stack((o.r * md.PIXEL, o.z * md.PIXEL + z[0]))  # the pole where the truth's is
            u, i = _nearest(dense, uu, pts)
            bias = np.sum((pts - dense[i]) * normal[i], axis=1) / md.PIXEL
            rows += list(zip((u - u_zone) / md.PIXEL, bias))
    return rows


def cylinder_bias(poses: int) -> list:
    from tipcli.analysis.micrographs import Settings, measure_frame, render_micrograph

    px, radius = 0.04, 1.0
    th = np.linspace(0.0, 0.5 * np.pi, 400)
    shank = np.linspace(0.0, -3.0, 300)[1:]
    r = np.concatenate((radius * np.sin(th), np.full(len(shank), radius)))
    z = np.concatenate((radius * np.cos(th), shank))
    rng = np.random.default_rng(3)
    rows = []
    for _ in range(poses):
        angle = rng.uniform(-180.0, 180.0)
        a = np.radians(angle)
        pole = np.array([90.0, 90.0]) - 40.0 * np.array([np.cos(a), -np.sin(a)]) + rng.uniform(0.0, 1.0, 2)
        img = render_micrograph(r, z, pixel_size=px, shape=(180, 180), pole=tuple(pole), angle=angle)
        o = measure_frame(img, Settings(pixel_size=px))
        rr, zc = o.r * px, o.z * px + radius  # zc: height above the cap's centre
        bias = np.where(zc > 0, np.hypot(rr, zc) - radius, rr - radius) / px
        arc = np.where(zc > 0, radius * np.arctan2(rr, zc), 0.5 * np.pi * radius - zc) / px
        rows += list(zip(arc - 0.5 * np.pi * radius / px, bias))
    return rows


def report(name: str, rows: list, frames: int) -> None:
    s, b = np.array(rows).T
    print(f"{name} ({frames} frames, noise-free): bias of the traced points (px, + outside) by arc length "
          "from the junction (px)")
    means = []
    for lo in BINS[:-1]:
        sel = (s >= lo) & (s < lo + 1.0)
        if sel.any():
            means.append(abs(float(np.mean(b[sel]))))
            print(f"  {lo:+5.1f} to {lo + 1:+5.1f}: {np.mean(b[sel]):+.4f} "
                  f"(sd {np.std(b[sel]):.4f}, {sel.sum()} points)")
    cap, far = b[(s < -8.0) & (s > -35.0)], b[s > 8.0]
    print(f"  the cap before -8 px: {np.mean(cap):+.4f}; the shank after +8 px: {np.mean(far):+.4f}; "
          f"largest mean near the junction {max(means):.4f} px")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", nargs="+", default=["example", "cylinder"], choices=["example", "cylinder"])
    ap.add_argument("--poses", type=int, default=12)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}")
    if "example" in args.shape:
        report("the shipped example's frames", example_bias(), 6)
    if "cylinder" in args.shape:
        report("a hemisphere-capped cylinder of radius 25 px", cylinder_bias(args.poses), args.poses)
    return 0


if __name__ == "__main__":
    sys.exit(main())
