"""Regenerate the README's pictures: run the Fig. 7 and Fig. 10 scenarios, copy their figures;
and the pictures of docs/fitting.md's walk from micrographs to wall properties (tipcli outline
on scenarios/fit/micrographs, then tipcli fit; needs the images extra).

Usage: python docs/make_images.py            (takes a few minutes)
       python docs/make_images.py outline    (only the micrograph pictures)
       python docs/make_images.py kinds      (only the overlays of the other kinds of images)
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"
FIGURES = {
    "fucus": ["shape"],
    "phycomyces": ["shape"],
    "acetabularia": ["shape", "curvature"],
    "pulsatile": ["shape", "convergence"],
    "beaded": ["shape"],
    "steady-convergence": ["curvature", "convergence"],
}


OUTLINE = ["outline", "scenarios/fit/micrographs", "--units", "nondimensional", "--pixel-size", "0.04",
           "--interval", "0.05", "--start", "0.05"]
FIT_FREE = ["--free", "cell.radius=0.8:1.3", "--free", "wall.extensibility.width=0.2:1",
            "--free", "wall.flow_coupling=0.1:0.9"]


def outline_images() -> None:
    """docs/images/outline-overlay.png (the last frame's overlay) and fit-micrographs.png."""
    with tempfile.TemporaryDirectory() as tmp:
        outlines, fitted = Path(tmp) / "outline", Path(tmp) / "fit"
        print("tipcli outline scenarios/fit/micrographs", flush=True)
        subprocess.run([sys.executable, "-m", "tipcli", *OUTLINE, "--out", str(outlines)], check=True, cwd=ROOT)
        shutil.copyfile(sorted((outlines / "overlays").glob("*.png"))[-1], IMAGES / "outline-overlay.png")
        print("tipcli fit scenarios/fit/cell.toml on those outlines", flush=True)
        subprocess.run([sys.executable, "-m", "tipcli", "fit", "scenarios/fit/cell.toml", "--data",
                        str(outlines / "obs.csv"), "--tip-speed", str(outlines / "speeds.csv"), *FIT_FREE,
                        "--out", str(fitted), "--progress", "none"], check=True, cwd=ROOT)
        shutil.copyfile(fitted / "fit.png", IMAGES / "fit-micrographs.png")


def kind_images() -> None:
    """docs/images/outline-{bright-cell,dark-cell,bright-field,contour}.png: the overlays of
    rendered frames of each kind (the renderers of tipcli/analysis/micrographs.py, as in
    tests/test_outline_kinds.py), traced with no option but the pixel size."""
    import numpy as np
    from skimage import io

    from tipcli.analysis import micrographs as mg

    t = np.linspace(0.0, 0.5 * np.pi, 300)
    shank = np.linspace(0.0, 20.0, 300)[1:]
    r = np.concatenate((np.sin(t), np.ones(len(shank))))  # a half-ellipse of aspect 1.5 on a cylinder
    z = -np.concatenate((1.5 * (1 - np.cos(t)), 1.5 + shank))
    frames = {
        "bright-cell": mg.render_cell(r, z, pixel_size=0.04, shape=(100, 366), pole=(40.0, 50.3), angle=180.0,
                                      apex=0.6, vacuoles=3, speckle=0.3, illumination=0.3, photons=30.0,
                                      rng=np.random.default_rng(0)),
        "dark-cell": 30 * mg.render_cell(r, z, pixel_size=0.04, shape=(140, 160), pole=(95.0, 105.0), angle=-70.0,
                                         cell=0.35, background=1.0, vacuoles=1, photons=60.0,
                                         rng=np.random.default_rng(1)) / 60.0,
        "bright-field": 120 * mg.render_bright_field(r, z, pixel_size=0.04, shape=(140, 160), pole=(80.0, 50.0),
                                                     angle=60.0, noise=0.03, rng=np.random.default_rng(2)),
    }
    with tempfile.TemporaryDirectory() as tmp:
        for name, img in frames.items():
            png = Path(tmp) / f"{name}.png"
            io.imsave(png, np.clip(img, 0, 255).astype(np.uint8), check_contrast=False)
            out = Path(tmp) / f"{name}-outline"
            print("tipcli outline", png.name, flush=True)
            subprocess.run([sys.executable, "-m", "tipcli", "outline", str(png), "--pixel-size", "0.04um", "--out",
                            str(out)], check=True, cwd=ROOT)
            shutil.copyfile(out / "overlays" / "frame-0001.png", IMAGES / f"outline-{name}.png")
        # a contour traced elsewhere: both flanks of the bright-field cell, in pixels, as a table
        pts, _, _ = mg._cell_polygon(r, z, 0.04, (140, 160), (80.0, 50.0), 60.0)
        pts = pts[(pts[:, 0] >= 0) & (pts[:, 0] <= 159) & (pts[:, 1] >= 0) & (pts[:, 1] <= 139)]
        table = Path(tmp) / "tip-xy.csv"
        table.write_text("x,y\n" + "".join(f"{x:.3f},{y:.3f}\n" for x, y in pts[::3]))
        out = Path(tmp) / "contour-outline"
        print("tipcli outline --contour", table.name, flush=True)
        subprocess.run([sys.executable, "-m", "tipcli", "outline", "--contour", str(table), "--pixel-size", "0.04um",
                        "--out", str(out)], check=True, cwd=ROOT)
        shutil.copyfile(out / "overlays" / "frame-0001.png", IMAGES / "outline-contour.png")


def main() -> int:
    IMAGES.mkdir(parents=True, exist_ok=True)
    if sys.argv[1:] == ["outline"]:
        outline_images()
        return 0
    if sys.argv[1:] == ["kinds"]:
        kind_images()
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, figures in FIGURES.items():
            out = Path(tmp) / name
            cmd = [sys.executable, "-m", "tipcli", "run", str(ROOT / "scenarios" / f"{name}.toml"),
                   "--out", str(out), "--progress", "none"]
            print("running", name, flush=True)
            subprocess.run(cmd, check=True)
            for fig in figures:
                shutil.copyfile(out / f"{fig}.png", IMAGES / f"{name}-{fig}.png")
    outline_images()
    kind_images()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
