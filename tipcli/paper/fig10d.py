"""Fig. 10D: the extensibility rescaled in time: growth in bursts, the shape unchanged.
"""
from __future__ import annotations

from .drawing import outline_panel
from .measures import pole_curvatures
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Pulsatile growth"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Pulsatile growth in a tip-growing cell. [...] the tip geometry remains unchanged but shows "
         "periodic bursts of growth [...] simulated by rescaling a given wall extensibility profile over "
         "time.")


def figure_10d(ctx: Context) -> Figure:
    fig = Figure("10D", TITLE, QUOTE)
    res = ctx.run(SCENARIOS / "pulsatile.toml")
    h = res.history
    late = h["t"] >= 0.5 * h["t"][-1]
    speed = h["tip_speed"][late]
    t, kpole, r_end = pole_curvatures(res)
    latek = t >= 0.5 * t[-1]
    k_var = float((kpole[latek].max() - kpole[latek].min()) / kpole[latek].mean())
    swing = float(speed.max() / max(speed.min(), 1e-300))
    fig.numbers.update({"tip speed, min and max (second half)": f"{speed.min():.3g}, {speed.max():.3g}",
                        "pole curvature variation (second half, (max - min) / mean)": k_var})
    fig.check("growth comes in bursts: the tip speed swings at least 5-fold", f"{swing:.1f}x", swing >= 5.0)
    fig.check("while the tip geometry stays the same (pole curvature within 10%)", f"{k_var:.3f}", k_var < 0.10)

    def extra(ax):
        ax.plot(h["t"], h["tip_speed"])
        ax.set_xlabel("t")
        ax.set_ylabel("tip speed")
        ax.set_title("tip speed")

    outline_panel(ctx, fig, res, "fig10d", "Fig. 10D: the extensibility rescaled in time (pulsatile.toml)", extra)
    return fig

