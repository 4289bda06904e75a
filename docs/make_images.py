"""Regenerate the README's pictures: run the Fig. 7 and Fig. 10 scenarios, copy their figures.

Usage: python docs/make_images.py   (takes a minute or two)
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


def main() -> int:
    IMAGES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, figures in FIGURES.items():
            out = Path(tmp) / name
            cmd = [sys.executable, "-m", "tipcli", "run", str(ROOT / "scenarios" / f"{name}.toml"),
                   "--out", str(out), "--progress", "none"]
            print("running", name, flush=True)
            subprocess.run(cmd, check=True)
            for fig in figures:
                shutil.copyfile(out / f"{fig}.png", IMAGES / f"{name}-{fig}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
