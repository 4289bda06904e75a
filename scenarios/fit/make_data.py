"""Write the example data of docs/fitting.md: obs.csv (outlines at t = 0.1, 0.2, 0.3 in the
scenario's frame, as a fixed camera gives them) and speeds.csv (tip speeds every 0.05), from
truth.toml with noise: 0.005 radii along the normal of each point, 1% on each speed (seed 0);
and micrographs/frame-1.png ... frame-6.png (t = 0.05 ... 0.3): the cell as a fixed, tilted
camera sees it, its wall a bright line blurred by 1.5 px with noise, 0.04 per pixel (needs the
images extra: pip install "tipcli[images]").

    python scenarios/fit/make_data.py
"""
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

import tipcli

HERE = Path(__file__).resolve().parent


def main() -> None:
    result = tipcli.simulate(HERE / "truth.toml")
    rng = np.random.default_rng(0)
    lines = ["# outlines of truth.toml with noise 0.005 (make_data.py), in the scenario's frame", "t,r,z"]
    for t, r, z in result.outlines:
        if not any(abs(t - k) < 1e-9 for k in (0.1, 0.2, 0.3)):
            continue
        u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
        spline = CubicSpline(np.concatenate((-u[4:0:-1], u)),
                             np.column_stack((np.concatenate((-r[4:0:-1], r)), np.concatenate((z[4:0:-1], z)))),
                             axis=0)
        uu = np.linspace(0.0, min(2.2, 0.95 * u[-1]), 20)  # on the simulated outline, no extrapolation
        c, d = spline(uu), spline.derivative()(uu)
        normal = np.column_stack((-d[:, 1], d[:, 0])) / np.hypot(d[:, 0], d[:, 1])[:, None]
        p = c + 0.005 * rng.standard_normal(len(uu))[:, None] * normal
        p[0, 0] = 0.0
        lines += [f"{t:.6g},{a:.6f},{b:.6f}" for a, b in p]
    (HERE / "obs.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    h = result.history
    times = np.round(np.arange(1, 7) * 0.05, 10)
    speeds = np.interp(times, h["t"], h["tip_speed"]) * (1 + 0.01 * rng.standard_normal(len(times)))
    rows = ["# tip speeds of truth.toml with 1% noise (make_data.py)", "t,speed"]
    rows += [f"{t:.6g},{v:.6f}" for t, v in zip(times, speeds)]
    (HERE / "speeds.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    micrographs(result)


def micrographs(result, pixel: float = 0.04, angle: float = 20.0) -> None:
    """8-bit PNG frames of the true cell every 0.05 from t = 0.05 (seed 1)."""
    from skimage import io

    from tipcli.analysis.micrographs import render_micrograph

    folder = HERE / "micrographs"
    folder.mkdir(exist_ok=True)
    rng = np.random.default_rng(1)
    u = np.array([np.cos(np.radians(angle)), -np.sin(np.radians(angle))])
    origin = np.array([26.0, 86.0])  # where the scenario's z = 0 lies on the axis, in px
    k = 0
    for t, r, z in result.outlines:
        if t < 0.04:
            continue
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))
        spline = CubicSpline(np.concatenate((-s[4:0:-1], s)),
                             np.column_stack((np.concatenate((-r[4:0:-1], r)), np.concatenate((z[4:0:-1], z)))),
                             axis=0)
        dense = spline(np.linspace(0.0, s[-1], 600))
        dense[0, 0] = 0.0
        img = render_micrograph(dense[:, 0], dense[:, 1], pixel_size=pixel, shape=(128, 144),
                                pole=tuple(origin + z[0] / pixel * u), angle=angle, blur=1.5, background=0.15,
                                noise=0.05, rng=rng)
        k += 1
        io.imsave(folder / f"frame-{k}.png", np.clip(img * 200, 0, 255).astype(np.uint8), check_contrast=False)


if __name__ == "__main__":
    main()
