"""Regenerate the README's pictures: run the Fig. 7 and Fig. 10 scenarios, copy their figures;
and the pictures of docs/fitting.md's walk from micrographs to wall properties (tipcli outline
on scenarios/fit/micrographs, then tipcli fit; needs the images extra).

Usage: python docs/make_images.py            (takes a few minutes)
       python docs/make_images.py outline    (only the micrograph pictures)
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


def main() -> int:
    IMAGES.mkdir(parents=True, exist_ok=True)
    if sys.argv[1:] == ["outline"]:
        outline_images()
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
