"""Fig. 10D: the extensibility rescaled in time: growth in bursts, the shape unchanged.
"""
from __future__ import annotations

import tomllib

import numpy as np

from .drawing import outline_panel
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Pulsatile growth"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Pulsatile growth in a tip-growing cell. [...] the tip geometry remains unchanged but shows "
         "periodic bursts of growth [...] simulated by rescaling a given wall extensibility profile over "
         "time.")
# measured at more than one resolution: the index says where its counts and shapes have converged
RESOLUTION_NOTE = ("The count has converged: 5 bursts, spaced 0.499 to 0.501, at 21 and at 41 points; the "
                   "swing 19.0-fold and the pole curvature's variation 2.4e-4 at 21, 41 and 81 points (measured).")


PULSATILE = SCENARIOS / "pulsatile.toml"


def upward_crossings(t, y, level: float) -> np.ndarray:
    """The times (linearly interpolated) at which ``y(t)`` rises through ``level``."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    i = np.flatnonzero((y[:-1] < level) & (y[1:] >= level))
    return t[i] + (level - y[i]) / (y[i + 1] - y[i]) * (t[i + 1] - t[i])


def pulsation_measures(t, speed, shapes) -> dict:
    """Numbers of pulsatile growth from a run's tip-speed history (``t``, ``speed``) and its
    growth-zone meridians (``shapes``: (time, r, z) pole first). Over the second half of the run:
    ``swing`` (largest over smallest tip speed), ``pole_variation`` ((max - min) / mean of the
    pole curvature) and ``shape_change`` (the largest distance in r, at equal depth below the
    pole, of an outline from the last one, over its radius). Over the whole run: ``bursts`` (the
    times the speed rises through the geometric mean of its late extremes)."""
    from ..core.geometry import three_point_curvature

    t, speed = np.asarray(t, dtype=float), np.asarray(speed, dtype=float)
    late = speed[t >= 0.5 * t[-1]]
    level = float(np.sqrt(late.min() * late.max())) if late.min() > 0 else 0.5 * float(late.max())
    t_last = shapes[-1][0]
    late_shapes = [(np.asarray(r, dtype=float), np.asarray(z, dtype=float)) for ts, r, z in shapes
                   if ts >= 0.5 * t_last]
    kpole = np.array([float(three_point_curvature(r, z)[0]) for r, z in late_shapes])
    r_end, z_end = late_shapes[-1]
    depth_end = z_end[0] - z_end
    change = max(float(np.max(np.abs(r - np.interp(z[0] - z, depth_end, r_end)))) for r, z in late_shapes)
    return {"swing": float(late.max() / max(late.min(), 1e-300)), "bursts": upward_crossings(t, speed, level),
            "pole_variation": float((kpole.max() - kpole.min()) / kpole.mean()),
            "shape_change": change / float(r_end[-1]), "speed_range": (float(late.min()), float(late.max()))}


def pulsation_checks(m: dict, period: float) -> list:
    """Fig. 10D's claims, (claim, measured text, holds) each: growth comes in periodic bursts (the
    tip speed swings at least 5-fold, in at least three bursts whose spacing is within 5% of the
    rescaling's ``period`` on average and within 10% of it each), while the tip geometry stays the
    same (pole curvature within 10% and the growth zone's outline within 1% of its radius over the
    second half). Steady growth, a single burst, bursts at another pace or a tip that changes
    shape with the bursts fails."""
    gaps = np.diff(m["bursts"])
    mean_gap = float(np.mean(gaps)) if len(gaps) else float("nan")
    periodic = (len(m["bursts"]) >= 3 and abs(mean_gap / period - 1.0) < 0.05
                and bool(np.all(np.abs(gaps / period - 1.0) < 0.10)))
    return [(f"growth comes in periodic bursts: the tip speed swings at least 5-fold, at least three bursts "
             f"spaced by the rescaling's period ({period:g}, within 5%)",
             f"{m['swing']:.1f}x; {len(m['bursts'])} bursts, spaced " + ", ".join(f"{g:.3f}" for g in gaps),
             m["swing"] >= 5.0 and periodic),
            ("while the tip geometry stays the same (pole curvature within 10%, the outline within 1% of the "
             "radius over the second half)",
             f"pole curvature {m['pole_variation']:.2g}; outline {m['shape_change']:.2g} of the radius",
             m["pole_variation"] < 0.10 and m["shape_change"] < 0.01)]


def figure_10d(ctx: Context) -> Figure:
    fig = Figure("10D", TITLE, QUOTE)
    res = ctx.run(PULSATILE)
    h = res.history
    with PULSATILE.open("rb") as fh:
        period = float(tomllib.load(fh)["wall"]["extensibility"]["factor"]["period"])
    shapes = [(s.time, s.r[:s.growth_points], s.z[:s.growth_points]) for s in res.run.snapshots]
    m = pulsation_measures(h["t"], h["tip_speed"], shapes)
    fig.numbers.update({"tip speed, min and max (second half)": f"{m['speed_range'][0]:.3g}, {m['speed_range'][1]:.3g}",
                        "bursts (the tip speed rising through the geometric mean of its extremes), at t":
                            ", ".join(f"{b:.3f}" for b in m["bursts"]),
                        "pole curvature variation (second half, (max - min) / mean)": m["pole_variation"],
                        "largest change of the outline (second half, in radii)": m["shape_change"]})
    for claim, measured, holds in pulsation_checks(m, period):
        fig.check(claim, measured, holds)

    def extra(ax):
        ax.plot(h["t"], h["tip_speed"])
        ax.set_xlabel("t")
        ax.set_ylabel("tip speed")
        ax.set_title("tip speed")

    fig.notes.append(RESOLUTION_NOTE)
    outline_panel(ctx, fig, res, "fig10d", "Fig. 10D: the extensibility rescaled in time (pulsatile.toml)", extra)
    return fig
