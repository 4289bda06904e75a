"""Fig. 10C: the extensibility maximum moves to the flank and the apex flattens (Acetabularia).
"""
from __future__ import annotations

import math

import numpy as np

from .drawing import outline_panel, pyplot
from .measures import pole_curvatures
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Tip flattening (Acetabularia)"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Tip flattening as in the first phase of whorl initiation in Acetabularia. [...] modeled by "
         "shifting the pattern of wall extensibility from one with a maximum at the pole to one with a "
         "maximum on the flank of the cell.")


HEMISPHERE_SAG = 1.0 - math.sqrt(0.75)  # a hemisphere's dome height over r = R/2, in R


def flattening(profile: dict) -> dict:
    """How flat a tip's apex is, from its final meridian (s, r, z, kappa_s): ``pole_radius`` (the
    pole's radius of curvature in units of the radius at the end of the growth zone; 1 for a
    hemisphere), ``sag_ratio`` (the dome's drop from the pole to r = R/2 over a hemisphere's, 0.134
    R), ``pole_over_flank`` (kappa_s at the pole over its largest value) and ``flank_x`` (where
    that maximum lies, x = s / s_N)."""
    s, r, z, k = (np.asarray(profile[n], dtype=float) for n in ("s", "r", "z", "kappa_s"))
    radius = float(r[-1])
    rising = np.flatnonzero(np.diff(r) <= 0)
    end = int(rising[0]) + 1 if len(rising) else len(r)  # the first stretch along which r grows
    z_half = float(np.interp(0.5 * radius, r[:end], z[:end]))
    return {"pole_radius": float(1.0 / k[0] / radius) if k[0] > 0 else math.inf,
            "sag_ratio": float((z[0] - z_half) / (HEMISPHERE_SAG * radius)),
            "pole_over_flank": float(k[0] / np.max(k)), "flank_x": float(s[int(np.argmax(k))] / s[-1])}


def flattening_check(m: dict) -> tuple[str, bool]:
    """The claim 'the tip flattens' as a number a round tip fails: the pole's radius of
    curvature at least twice the cell's, the dome sagging at r = R/2 at most 70% of a
    hemisphere's, and the pole curvature under a third of the flank maximum."""
    text = (f"pole radius of curvature {m['pole_radius']:.2f} R; drop to r = R/2 {m['sag_ratio']:.2f} of a "
            f"hemisphere's; pole / flank kappa_s {m['pole_over_flank']:.3f}")
    return text, m["pole_radius"] >= 2.0 and m["sag_ratio"] <= 0.7 and m["pole_over_flank"] < 1.0 / 3.0



def figure_10c(ctx: Context) -> Figure:
    fig = Figure("10C", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "acetabularia.toml", allow_failed=True)
    p = res.profile
    t, kpole, _ = pole_curvatures(res)
    flank = float(np.max(p["kappa_s"]))
    x_flank = float(p["s"][int(np.argmax(p["kappa_s"]))] / p["s"][-1])
    ratio = float(p["kappa_s"][0] / flank)
    fig.numbers.update({"pole curvature, start and end": f"{kpole[0]:.3f}, {p['kappa_s'][0]:.3f}",
                        "flank maximum of kappa_s (at x)": f"{flank:.3f} (x = {x_flank:.2f})",
                        "pole / flank maximum": ratio, "run": f"{res.status}: {res.stop_reason}"})
    flat = flattening(p)
    fig.numbers["pole radius of curvature (cell radii); dome drop at r = R/2 over a hemisphere's"] = \
        f"{flat['pole_radius']:.2f}; {flat['sag_ratio']:.2f}"
    fig.check("the tip flattens: the apex is flat between shoulders (pole radius of curvature at least 2 cell "
              "radii, the dome at r = R/2 dropping at most 70% of a hemisphere's, pole curvature under a third of "
              "the flank maximum)", *flattening_check(flat))
    fig.check("the curvature maximum moves from the pole to the flank", f"at x = {x_flank:.2f}", x_flank > 0.2)
    if res.status == "failed":
        fig.notes.append(f"The run stops where the membrane model breaks down: {res.stop_reason}.")

    def extra(ax):
        from ..core.geometry import three_point_curvature

        plt = pyplot()
        cmap = plt.get_cmap("viridis")
        snaps = res.run.snapshots
        for snap in snaps:
            n = snap.growth_points
            s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(snap.r[:n]), np.diff(snap.z[:n])))))
            ax.plot(s, three_point_curvature(snap.r[:n], snap.z[:n]),
                    color=cmap(snap.time / max(snaps[-1].time, 1e-12)), lw=0.9)
        ax.axhline(flank / 3.0, color="k", ls=":", lw=0.8, label="a third of the final flank maximum")
        ax.set_xlabel("s")
        ax.set_ylabel("kappa_s")
        ax.set_title("kappa_s along the meridian in time (colour: t)")
        ax.legend(fontsize=7)

    outline_panel(ctx, fig, res, "fig10c", "Fig. 10C: the extensibility maximum moves to the flank "
                   "(acetabularia.toml)", extra)
    return fig

