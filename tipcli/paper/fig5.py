"""Fig. 5: the yield locus of an anisotropic (Hill) wall and of transversely isotropic walls, and
the flow direction the runs use on it (normal to the locus).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import pyplot, save, write_table
from .record import Figure
from .runs import Context

TITLE = "Yield locus and flow rule"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Yield locus for a viscoplastic material. [...] The wall flows irreversibly for stress "
         "combinations that fall on or outside the yield locus. Arrows indicate the direction of flow. "
         "[...] Graphically, the gradient of the flow potential defines vectors perpendicular to the yield "
         "locus.")


def yield_locus(wall, yield_stress: float = 1.0, points: int = 721) -> dict:
    """The yield locus sigma_e(sigma_s, sigma_theta) = sigma_y of ``wall`` (a core wall model) and
    the flow direction (d eps_s, d eps_theta) at each of its points, from the wall's own
    ``effective_stress`` and ``flow_direction``. Also ``normal_deviation_deg``: the largest angle
    between the flow direction and the locus's normal (its tangent taken numerically)."""
    a = np.linspace(0.0, 2.0 * np.pi, points, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    scale = yield_stress / wall.effective_stress(c, s)
    sig_s, sig_t = scale * c, scale * s
    fs, ft, _ = wall.flow_direction(sig_s, sig_t)
    fs, ft = np.broadcast_to(fs, sig_s.shape), np.broadcast_to(ft, sig_s.shape)
    ts = np.roll(sig_s, -1) - np.roll(sig_s, 1)
    tt = np.roll(sig_t, -1) - np.roll(sig_t, 1)
    cosang = np.abs(fs * ts + ft * tt) / (np.hypot(fs, ft) * np.hypot(ts, tt))
    deviation = np.degrees(np.arcsin(np.clip(cosang, 0.0, 1.0)))
    return {"sigma_s": sig_s, "sigma_theta": sig_t,
            "flow_s": fs / np.hypot(fs, ft), "flow_theta": ft / np.hypot(fs, ft),
            "normal_deviation_deg": float(deviation.max())}


def flow_rule_checks(walls) -> dict:
    """Fig. 5's claims for wall models (each with effective_stress, flow_direction and
    strain_rates): name -> (measured text, holds, number). ``normal``: the flow direction the
    runs use against the normal of the locus traced from the effective stress (a flow rule that
    is not the potential's gradient fails); ``inside``: no strain rate inside the locus;
    ``volume``: the run's three strain rates sum to zero (a thinning rate that does not balance
    the in-plane rates fails)."""
    worst = max(yield_locus(w)["normal_deviation_deg"] for w in walls)
    g = np.linspace(-2.0, 2.0, 81)
    S, T = np.meshgrid(g, g)
    inside_max, volume_max = 0.0, 0.0
    for w in walls:
        rates = w.strain_rates(S, T, 1.0, 1.0)
        inside = rates.effective_stress < 1.0
        inside_max = max(inside_max, float(np.max(rates.magnitude()[inside])))
        flowing = ~inside & (rates.magnitude() > 0)
        volume_max = max(volume_max, float(np.max(np.abs(rates.s + rates.theta + rates.n)[flowing]
                                                  / rates.magnitude()[flowing])))
    return {"normal": (f"largest deviation from the normal {worst:.2g} deg", worst < 0.1, worst),
            "inside": (f"largest |eps| inside {inside_max:.2g}", inside_max == 0.0, inside_max),
            "volume": (f"largest |sum| / |eps| {volume_max:.2g}", volume_max < 1e-12, volume_max)}


def figure_5(ctx: Context) -> Figure:
    """Yield loci of an anisotropic (Hill) wall and of transversely isotropic walls (nu = 0, 0.5,
    0.9), with the flow directions the simulation's constitutive code gives on them."""
    from ..core.constitutive import HillWall, TransverseWall

    fig = Figure("5", TITLE, QUOTE)
    hill = HillWall(F=0.3, G=0.8, H=0.4)
    walls = [("Hill F=0.3 G=0.8 H=0.4", hill)] + [(f"nu = {nu:g}", TransverseWall(nu)) for nu in (0.0, 0.5, 0.9)]
    loci = {name: yield_locus(w) for name, w in walls}
    rows = []
    for name, loc in loci.items():
        rows += [(name, a, b, c, d) for a, b, c, d in zip(loc["sigma_s"], loc["sigma_theta"], loc["flow_s"],
                                                          loc["flow_theta"])]
    # the stresses over the yield stress, the flow direction a unit vector: pure numbers
    write_table(ctx.work / "fig5-loci.csv", ("wall", "sigma_s", "sigma_theta", "flow_s", "flow_theta"), rows,
                {"sigma_s": "1", "sigma_theta": "1", "flow_s": "1", "flow_theta": "1"})
    checks = flow_rule_checks([w for _, w in walls])
    worst, inside_max, volume_max = checks["normal"][2], checks["inside"][2], checks["volume"][2]
    fig.numbers["largest angle between flow and locus normal (deg)"] = worst
    fig.numbers["largest strain rate inside a locus"] = inside_max
    fig.numbers["largest |eps_s + eps_theta + eps_n| / |eps| outside"] = volume_max
    fig.check("the flow direction (the wall model's flow_direction, used by every run) is perpendicular to the "
              "yield locus drawn from its effective_stress (every wall, every point)", *checks["normal"][:2])
    fig.check("the wall flows only for stresses on or outside the yield locus", *checks["inside"][:2])
    fig.check("the strain rates sum to zero (constant volume, the text after Eq. 4)", *checks["volume"][:2])
    # Equibiaxial yield stress grows with nu: the nu = 0 and nu -> 1 loci are the two extremes.
    equi = {nu: float(1.0 / TransverseWall(nu).effective_stress(1.0, 1.0)) for nu in (0.0, 0.5, 0.9)}
    fig.numbers.update({f"equibiaxial yield stress, nu = {nu:g}": v for nu, v in equi.items()})
    fig.check("the loci widen along sigma_s = sigma_theta as nu rises (nu = 0 and nu -> 1 the extremes)",
              ", ".join(f"nu {nu:g}: {v:.3g}" for nu, v in equi.items()), equi[0.0] < equi[0.5] < equi[0.9])

    _draw(ctx.work / "fig5.png", walls, loci)
    fig.files += ["fig5.png", "fig5-loci.csv"]
    fig.notes.append("nu = 1 is degenerate (two parallel lines); nu = 0.9 stands for the upper extreme.")
    return fig


def _draw(path: Path, walls: list, loci: dict) -> None:
    """fig5.png: (A) the Hill wall's locus, (B) the transversely isotropic walls', with their flow
    directions (B: over the stresses of a tip-growing cell)."""
    plt = pyplot()
    f, axes = plt.subplots(1, 2, figsize=(10, 5))
    for ax, names, title in ((axes[0], [walls[0][0]], "(A) anisotropic wall"),
                             (axes[1], [n for n, _ in walls[1:]], "(B) transversely isotropic walls")):
        if ax is axes[1]:
            t = np.linspace(0, 3.2, 2)
            ax.fill_between(t, t, 2 * t, color="0.85", label="tip-growing cell: sigma_s <= sigma_theta <= 2 sigma_s")
        for name in names:
            loc = loci[name]
            line, = ax.plot(np.append(loc["sigma_s"], loc["sigma_s"][0]),
                            np.append(loc["sigma_theta"], loc["sigma_theta"][0]), label=name)
            sel = slice(0, None, 24)
            if ax is axes[1]:
                keep = (loc["sigma_s"] > 0) & (loc["sigma_theta"] >= loc["sigma_s"]) \
                    & (loc["sigma_theta"] <= 2 * loc["sigma_s"])
                idx = np.flatnonzero(keep)[::6]
            else:
                idx = np.arange(len(loc["sigma_s"]))[sel]
            ax.quiver(loc["sigma_s"][idx], loc["sigma_theta"][idx], loc["flow_s"][idx], loc["flow_theta"][idx],
                      color=line.get_color(), angles="xy", scale=12, width=0.004)
        ax.axhline(0, color="0.6", lw=0.5)
        ax.axvline(0, color="0.6", lw=0.5)
        ax.set_aspect("equal")
        ax.set_xlim(-3.3, 3.3)
        ax.set_ylim(-3.3, 3.3)
        ax.set_xlabel("sigma_s / sigma_y")
        ax.set_ylabel("sigma_theta / sigma_y")
        ax.set_title(title)
        ax.legend(fontsize=7, loc="lower right")
    save(f, path)
