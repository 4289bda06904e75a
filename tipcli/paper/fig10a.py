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
# measured at more than one resolution: the index says where its counts and shapes have converged
RESOLUTION_NOTE = ("The numbers have converged: the advance 2.886 and the pole curvature 2.099 times the "
                   "sphere's at 21, 41 and 81 points (measured).")


def initiation_measures(first, last, k_first: float, k_last: float) -> dict:
    """Numbers of a tip growing out of a sphere, from the first and last outlines (r, z, pole
    first, in the frame of the base) and their pole curvatures: ``advance`` (of the pole),
    ``radius`` (the sphere's: the first outline's widest r), ``widest`` (the last outline's widest
    r: the sphere's base, where no tip swells it) and ``pole_ratio`` (the last pole curvature
    over the first)."""
    (r0, z0), (r1, z1) = ([np.asarray(v, dtype=float) for v in o] for o in (first, last))
    return {"advance": float(z1[0] - z0[0]), "radius": float(np.max(r0)), "widest": float(np.max(r1)),
            "pole_ratio": float(k_last / k_first)}


def initiation_checks(m: dict) -> list:
    """Fig. 10A's claims, (claim, measured text, holds) each: a tip grows out of the sphere (its
    pole advances more than the sphere's radius while the sphere keeps its width, to 2%), and the
    new tip is narrower than the sphere (its pole curvature at least 1.5 times the sphere's). A
    sphere that swells, stays as it is or moves without a tip fails one of them."""
    return [("a tip grows out of the sphere: the pole advances by more than the sphere's radius while the "
             "sphere keeps its width (widest radius within 2%)",
             f"advance {m['advance']:.3f} (radius {m['radius']:.3f}); widest radius at the end {m['widest']:.3f}",
             m["advance"] > m["radius"] and abs(m["widest"] / m["radius"] - 1.0) < 0.02),
            ("the new tip is narrower than the sphere (pole curvature at least 1.5x the sphere's)",
             f"{m['pole_ratio']:.3f} x the sphere's", m["pole_ratio"] >= 1.5)]


def figure_10a(ctx: Context) -> Figure:
    fig = Figure("10A", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "fucus.toml")
    _, kpole, r_end = pole_curvatures(res)
    m = initiation_measures(res.outlines[0][1:], res.outlines[-1][1:], kpole[0], kpole[-1])
    fig.numbers.update({"tip advance": m["advance"], "sphere radius": m["radius"],
                        "pole curvature, start and end": f"{kpole[0]:.3f}, {kpole[-1]:.3f}",
                        "radius at the end of the growth zone, end": r_end[-1],
                        "widest radius of the last outline": m["widest"]})
    for claim, measured, holds in initiation_checks(m):
        fig.check(claim, measured, holds)
    fig.notes.append(RESOLUTION_NOTE)
    outline_panel(ctx, fig, res, "fig10a", "Fig. 10A: tip growth initiated on a sphere (fucus.toml)")
    return fig
