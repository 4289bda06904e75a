"""Fig. 10B: the growth zone's boundary stops and the tip swells to a sphere (Phycomyces).
"""
from __future__ import annotations

import numpy as np

from .drawing import outline_panel
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Sporangium formation (Phycomyces)"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Sporangium formation in Phycomyces. [...] simulated by stopping the advance of the tip boundary "
         "but leaving the mechanical properties unchanged. As a result, the tip starts to increase in size "
         "and adopts a spherical shape.")


def figure_10b(ctx: Context) -> Figure:
    fig = Figure("10B", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "phycomyces.toml")
    p = res.profile
    radius0 = float(np.max(res.outlines[0][1]))
    swollen = float(np.max(p["r"]))
    inner = p["s"] / p["s"][-1] <= 0.5
    k_in = p["kappa_s"][inner]
    evenness = float(np.ptp(k_in) / np.mean(k_in))
    ratio = float(np.max(np.abs(k_in / p["kappa_theta"][inner] - 1.0)))
    fig.numbers.update({"radius of the swollen tip (largest r of the growth zone)": swollen,
                        "radius before": radius0,
                        "(max - min) / mean of kappa_s over the inner half of the growth zone": evenness,
                        "max |kappa_s / kappa_theta - 1| there": ratio,
                        "sphere radius implied by the pole curvature": 1.0 / float(p["kappa_s"][0])})
    fig.check("once the boundary stops, the tip increases in size (radius at least 1.3x)",
              f"{swollen:.3f} against {radius0:.3f}", swollen > 1.3 * radius0)
    fig.check("and adopts a spherical shape (kappa_s even to 15% over the inner half of the growth zone)",
              f"{evenness:.3f}", evenness < 0.15)
    neck = float(p["kappa_s"][-1])
    fig.numbers["kappa_s at the end of the growth zone (the neck at the stalk)"] = neck
    fig.notes.append(f"The neck where the swollen tip meets the stalk is NOT resolved and not claimed: kappa_s at the "
                     f"zone's end is {neck:.3g} at {len(p['s'])} points and sharpens with the points (-10.9 at 21, "
                     "-15.3 at 41, -18.5 at 81 points, measured): the neck tends to a corner. The checks above use the "
                     "inner half of the zone, which has converged.")

    def extra(ax):
        ax.plot(p["s"], p["kappa_s"], label="kappa_s")
        ax.plot(p["s"], p["kappa_theta"], label="kappa_theta")
        ax.set_xlabel("s")
        ax.set_title("final curvatures")
        ax.legend()

    outline_panel(ctx, fig, res, "fig10b", "Fig. 10B: the growth-zone boundary stops at t = 1 (phycomyces.toml)",
                   extra)
    return fig

