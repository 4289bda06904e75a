"""Random variants of the stability suite's ring, neck and zone-shrink cases, each run with the
defaults a user gets and checked by ``audit_defaults.audit`` (against the spectral scheme at
2N - 1 points and tolerance 1e-9; the paper scheme too where PB allows).

- ring: tests/stability/cases/narrow-ring.toml with an aspect of 0.7 to 1.3, the ring's centre at
  x = 0.15 to 0.6, its width 0.03 to 0.2, offset 0.02 to 0.3, flow coupling 0.2 to 0.8, t_end 0.1
  to 0.4;
- neck: neck.toml with a zone of 1.0 to 1.4, a cos2 width of 0.45 to 0.9 of it (its support ends
  inside the zone), flow coupling 0.2 to 0.7, t_end 0.5 to 1;
- shrink: zone-shrink.toml with an aspect of 1.2 to 2.0, flow coupling 0.6 to 0.92, cos2 width
  1.2 to 2.0, t_end 0.5 to 1.

    python benchmarks/audit_variants.py [SEED] [COUNT] [KIND ...]   (environment as audit_defaults.py)
"""
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from audit_defaults import OUT, audit  # noqa: E402

CASES = Path(__file__).resolve().parent.parent / "tests" / "stability" / "cases"


def ring(rng) -> str:
    aspect = rng.uniform(0.7, 1.3)
    text = (CASES / "narrow-ring.toml").read_text()
    shape = 'shape = "hemisphere"' if abs(aspect - 1) < 0.05 else f'shape = "ellipse"\naspect = {aspect:.3f}'
    return (text.replace('shape = "hemisphere"', shape)
            .replace("center = 0.3, width = 0.05, offset = 0.05",
                     f"center = {rng.uniform(0.15, 0.6):.3f}, width = {rng.uniform(0.03, 0.2):.3f}, "
                     f"offset = {rng.uniform(0.02, 0.3):.3f}")
            .replace("flow_coupling = 0.5", f"flow_coupling = {rng.uniform(0.2, 0.8):.3f}")
            .replace("t_end = 0.3", f"t_end = {rng.uniform(0.1, 0.4):.2f}"))


def neck(rng) -> str:
    zone = rng.uniform(1.0, 1.4)
    return ((CASES / "neck.toml").read_text().replace("arc_length = 1.2", f"arc_length = {zone:.3f}")
            .replace("width = 0.8", f"width = {zone * rng.uniform(0.45, 0.9):.3f}")
            .replace("flow_coupling = 0.4", f"flow_coupling = {rng.uniform(0.2, 0.7):.3f}")
            .replace("t_end = 1.0", f"t_end = {rng.uniform(0.5, 1.0):.2f}"))


def shrink(rng) -> str:
    return ((CASES / "zone-shrink.toml").read_text().replace("aspect = 1.5", f"aspect = {rng.uniform(1.2, 2.0):.3f}")
            .replace("width = 1.4", f"width = {rng.uniform(1.2, 2.0):.3f}")
            .replace("flow_coupling = 0.9", f"flow_coupling = {rng.uniform(0.6, 0.92):.3f}")
            .replace("t_end = 1.0", f"t_end = {rng.uniform(0.5, 1.0):.2f}"))


KINDS = {"ring": ring, "neck": neck, "shrink": shrink}


def main(seed: int, count: int, kinds: list) -> None:
    rng = np.random.default_rng(seed)
    for i in range(count):
        kind = kinds[i % len(kinds)]
        path = OUT / f"{kind}-{seed}-{i}.toml"
        path.write_text(KINDS[kind](rng))
        audit(path, paper_budget=float(os.environ.get("PB", 0)))


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 1, int(args[1]) if len(args) > 1 else 6, args[2:] or list(KINDS))
