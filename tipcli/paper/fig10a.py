"""Fig. 10A: a tip grows out of a sphere (Fucus).
"""
from __future__ import annotations

import numpy as np

from .drawing import outline_panel
from .measures import pole_curvatures
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Tip initiation on a sphere (Fucus)"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Initiation of tip growth as in the Fucus egg. [...] modeled by initiating tip growth on a sphere "
         "without requiring any other change to the protocol.")


def figure_10a(ctx: Context) -> Figure:
    fig = Figure("10A", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "fucus.toml")
    _, kpole, r_end = pole_curvatures(res)
    advance = float(res.history["tip_z"][-1] - res.history["tip_z"][0])
    radius = float(np.max(res.outlines[0][1]))
    fig.numbers.update({"tip advance": advance, "sphere radius": radius, "pole curvature, start and end":
                        f"{kpole[0]:.3f}, {kpole[-1]:.3f}", "radius at the end of the growth zone, end": r_end[-1]})
    fig.check("a tip grows out of the sphere: the pole advances by more than the sphere's radius",
              f"advance {advance:.3f} (radius {radius:.3f})", advance > radius)
    fig.check("the new tip is narrower than the sphere (pole curvature at least 1.5x the sphere's)",
              f"{kpole[-1]:.3f} against {kpole[0]:.3f}", kpole[-1] > 1.5 * kpole[0])
    outline_panel(ctx, fig, res, "fig10a", "Fig. 10A: tip growth initiated on a sphere (fucus.toml)")
    return fig

