"""Fig. 10E: two extensibility profiles alternate and the shank is beaded.
"""
from __future__ import annotations

import numpy as np

from .drawing import outline_panel
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Beaded growth"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Beaded shape in a tip-growing cell resulting from temporal fluctuations in the pattern of wall "
         "expansion [...] simulated by alternating between two distinct extensibility profiles.")


BEAD_POINTS = 41  # the points from which the bead count of Fig. 10E has converged


def _shank_radius(res) -> np.ndarray:
    """r along the shank of a run's last outline (grown during the run from the base up)."""
    _, r, _ = res.outlines[-1]
    return np.asarray(r[res.run.snapshots[-1].growth_points:], dtype=float)


def bead_count(r_shank) -> int:
    """Beads: the interior local maxima of the shank radius."""
    rr = np.asarray(r_shank, dtype=float)
    return int(np.sum((rr[1:-1] > rr[:-2]) & (rr[1:-1] > rr[2:])))


def figure_10e(ctx: Context) -> Figure:
    fig = Figure("10E", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "beaded.toml")
    rr = _shank_radius(res)
    amp = float((rr.max() - rr.min()) / rr.mean()) if len(rr) else 0.0
    # The count has converged at 41 points (3 beads at 41 and at 81, 4 at 21: measured), so it is
    # taken at 41 points or more whatever the settings.
    counted = res if ctx.settings.points >= BEAD_POINTS else ctx.run(
        SCENARIOS / "beaded.toml", {"numerics.points": BEAD_POINTS, "numerics.tolerance": 1e-6})
    beads = bead_count(_shank_radius(counted))
    fig.numbers.update({"shank radius, min and max": f"{rr.min():.3f}, {rr.max():.3f}" if len(rr) else "-",
                        f"local maxima of the shank radius (beads), at {max(ctx.settings.points, BEAD_POINTS)} "
                        "points": beads,
                        "beads at this figure's points": bead_count(rr)})
    fig.check("the shank is beaded: its radius varies by more than 10%", f"(max - min) / mean = {amp:.3f}", amp > 0.10)
    fig.check(f"with at least two beads (counted at {max(ctx.settings.points, BEAD_POINTS)} points, where the count "
              "has converged: 3 at 41 and 81 points)", f"{beads} local maxima", beads >= 2)
    outline_panel(ctx, fig, res, "fig10e", "Fig. 10E: two extensibility profiles alternate (beaded.toml)")
    return fig

