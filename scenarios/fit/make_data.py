"""Write the example data of docs/fitting.md from truth.toml, run by the current code at a
resolution finer than the fit's (41 points, tolerance 1e-9; the fit runs 13 points):

- obs.csv: outlines at t = 0.1, 0.2, 0.3 in the scenario's frame (as a fixed camera gives
  them), 20 points each along the true outline, moved along its normal by noise of 0.005 radii
  (seed 0);
- speeds.csv: the tip speed (the pole's normal velocity) every 0.05 with 1% noise (seed 0);
- micrographs/frame-1.png ... frame-6.png (t = 0.05 ... 0.3): the cell as a fixed, tilted
  camera sees it, its wall a bright line blurred by 1.5 px with noise 0.05 per pixel (seed 1;
  needs the images extra: pip install "tipcli[images]");
- provenance.json: the commit, the resolution, the seeds and the noise.

The true outline is the one the fit measures distances to (``tipcli.fitting``): a spline
through the growth zone's points, mirrored at the pole, and a second one along the shank from
the zone's end. ``tests/test_fit.py`` runs ``truth`` and ``observations`` again at the stated
resolution and compares them with the files.

    python scenarios/fit/make_data.py
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
POINTS = 41          # the truth's resolution (the fit's runs use cell.toml's 13)
TOLERANCE = 1e-9     # the spectral scheme's error tolerance for the truth
OUTLINE_TIMES = (0.1, 0.2, 0.3)
SPEED_TIMES = tuple(round(0.05 * k, 10) for k in range(1, 7))
FRAME_TIMES = SPEED_TIMES
NOISE = 0.005        # radii, along the normal of each outline point
SPEED_NOISE = 0.01   # relative, on each tip speed
PIXEL = 0.04         # length units per pixel of the micrographs
ANGLE = 20.0         # the camera's tilt (degrees)
IMAGE_NOISE = 0.05   # per pixel (the wall's brightness is 1)


def truth(points: int = POINTS, tolerance: float = TOLERANCE, times=None, scenario=None):
    """The true run of ``scenario`` (default truth.toml), stopped exactly at each time: (outlines
    {t: (r, z, zone points)}, speeds {t: tip speed}), from the fit's own run loop
    (``fitting.Problem.simulate``)."""
    from tipcli import fitting

    times = np.array(sorted(set(OUTLINE_TIMES) | set(FRAME_TIMES)) if times is None else times, dtype=float)
    obs = fitting.Observations(t=times, r=np.zeros(len(times)), z=np.zeros(len(times)), sigma=None,
                               speed_t=np.array(SPEED_TIMES), speed=np.ones(len(SPEED_TIMES)))
    problem = fitting.Problem(scenario or HERE / "truth.toml", [f"numerics.points={points}", f"numerics.tolerance={tolerance!r}"],
                              [], obs, align="none")
    sim = problem.simulate([])
    return sim.outlines, sim.speeds


def true_curve(r: np.ndarray, z: np.ndarray, zone: int):
    """The true outline as a function of a parameter u (chord length, from the pole): the zone's
    spline (mirrored at the pole) up to the zone's end, then the shank's. Returns (curve, u_end);
    curve(u) gives (points, unit outward normals)."""
    from tipcli.fitting.distances import outline_spline

    zone_spline, u_zone, *_ = outline_spline(r[:zone], z[:zone])
    sr, sz = r[zone - 1:], z[zone - 1:]
    seg = np.hypot(np.diff(sr), np.diff(sz))
    if len(sr) > 3 and seg[0] < 0.5 * float(np.median(seg[1:])):  # as the fit does: no near-double point
        sr, sz = np.delete(sr, 1), np.delete(sz, 1)
    shank_spline, u_shank, *_ = outline_spline(sr, sz, mirror=False)

    def curve(u):
        u = np.asarray(u, dtype=float)
        inside = u <= u_zone
        c = np.where(inside[:, None], zone_spline(np.minimum(u, u_zone)), shank_spline(np.maximum(u - u_zone, 0.0)))
        d = np.where(inside[:, None], zone_spline(np.minimum(u, u_zone), 1),
                     shank_spline(np.maximum(u - u_zone, 0.0), 1))
        normal = np.column_stack((-d[:, 1], d[:, 0])) / np.hypot(d[:, 0], d[:, 1])[:, None]
        return c, normal

    return curve, u_zone + u_shank


def observations(outlines: dict, speeds: dict, seed: int = 0, noise: float = NOISE,
                 speed_noise: float = SPEED_NOISE):
    """The rows of obs.csv (t, r, z) and speeds.csv (t, speed): 20 points per outline on the true
    outline, moved along its normal by ``noise``; each speed times (1 + ``speed_noise`` N(0, 1))."""
    rng = np.random.default_rng(seed)
    rows = []
    for t in OUTLINE_TIMES:
        r, z, zone = outlines[t]
        curve, u_end = true_curve(r, z, zone)
        c, normal = curve(np.linspace(0.0, min(2.2, 0.95 * u_end), 20))
        p = c + noise * rng.standard_normal(len(c))[:, None] * normal
        p[0, 0] = 0.0
        rows += [(t, a, b) for a, b in p]
    v = np.array([speeds[t] for t in SPEED_TIMES])
    v = v * (1 + speed_noise * rng.standard_normal(len(v)))
    return rows, list(zip(SPEED_TIMES, v))


def micrographs(outlines: dict, folder: Path, seed: int = 1, noise: float = IMAGE_NOISE) -> None:
    """8-bit PNG frames of the true cell at FRAME_TIMES, as a fixed camera tilted by ANGLE sees it."""
    from skimage import io

    from tipcli.analysis.micrographs import render_micrograph

    folder.mkdir(exist_ok=True)
    rng = np.random.default_rng(seed)
    u = np.array([np.cos(np.radians(ANGLE)), -np.sin(np.radians(ANGLE))])
    origin = np.array([26.0, 86.0])  # where the scenario's z = 0 lies on the axis, in px
    for k, t in enumerate(FRAME_TIMES, start=1):
        r, z, zone = outlines[t]
        curve, u_end = true_curve(r, z, zone)
        dense, _ = curve(np.linspace(0.0, u_end, 600))
        dense[0, 0] = 0.0
        img = render_micrograph(dense[:, 0], dense[:, 1], pixel_size=PIXEL, shape=(128, 144),
                                pole=tuple(origin + z[0] / PIXEL * u), angle=ANGLE, blur=1.5, background=0.15,
                                noise=noise, rng=rng)
        io.imsave(folder / f"frame-{k}.png", np.clip(img * 200, 0, 255).astype(np.uint8), check_contrast=False)


def main() -> None:
    from tipcli.extensions.provenance import git_commit

    commit = git_commit() or {}
    outlines, speeds = truth()
    rows, speed_rows = observations(outlines, speeds)
    head = (f"truth.toml run at {POINTS} points, tolerance {TOLERANCE:g} (commit {commit.get('commit', 'unknown')}; "
            "make_data.py)")
    lines = [f"# outlines of {head}, noise {NOISE:g} along the normal (seed 0), in the scenario's frame", "t,r,z"]
    lines += [f"{t:.6g},{a:.6f},{b:.6f}" for t, a, b in rows]
    (HERE / "obs.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    lines = [f"# tip speeds of {head}, noise {SPEED_NOISE:.0%} (seed 0)", "t,speed"]
    lines += [f"{t:.6g},{v:.6f}" for t, v in speed_rows]
    (HERE / "speeds.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    micrographs(outlines, HERE / "micrographs")
    record = {"scenario": "truth.toml", "commit": commit.get("commit"), "branch": commit.get("branch"),
              "points": POINTS, "tolerance": TOLERANCE, "scheme": "spectral",
              "outlines": {"file": "obs.csv", "times": list(OUTLINE_TIMES), "points_per_time": 20, "noise": NOISE,
                           "seed": 0},
              "tip_speeds": {"file": "speeds.csv", "times": list(SPEED_TIMES), "relative_noise": SPEED_NOISE,
                             "seed": 0},
              "micrographs": {"folder": "micrographs", "times": list(FRAME_TIMES), "pixel_size": PIXEL,
                              "angle_degrees": ANGLE, "blur_px": 1.5, "noise": IMAGE_NOISE, "seed": 1},
              "made_by": "make_data.py"}
    (HERE / "provenance.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
