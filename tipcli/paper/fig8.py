"""Fig. 8: moving the extensibility maximum from the pole to the flank turns a prolate tip oblate;
the member between them has the most nearly constant curvature.
"""
from __future__ import annotations

import numpy as np

from .drawing import draw_members, run_units, write_table
from .measures import DOME, dome_measures
from .record import Figure
from .runs import _sweep_members, Context, SCENARIOS, set_strings

TITLE = "Extensibility and tip shape"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Prolate tips show high curvature near the pole while oblate tips show relatively more curvature "
         "away from the pole. The hemispherical tip geometry is an intermediate shape where curvature is "
         "constant along the meridian (Fig. 8C). [...] a gradual shift of the extensibility away from the "
         "pole leads to a similar shift of the meridional curvature.")


FIG8_SWEEP = SCENARIOS / "sweeps" / "fig8-sweep.toml"


def constant_curvature_center(ctx: Context, bracket=(0.3, 0.5)) -> tuple:
    """The extensibility centre x* whose steady Fig. 8 tip has the most nearly constant curvature
    (the least CV of kappa_s over the dome), as the paper describes its middle member, by
    bounded Brent minimisation on the sweep's scenario; returns (x*, its run, evaluations)."""
    from scipy.optimize import minimize_scalar

    runs = {}

    def cv(c):
        c = float(round(c, 6))
        if c not in runs:
            runs[c] = ctx.member_run(FIG8_SWEEP, set_strings(ctx.settings.overrides({"wall.extensibility.center": c})))
        return dome_measures(runs[c].profile)["curvature_cv"]

    xatol = 5e-3 if ctx.settings.quick else 1e-3
    c = float(round(minimize_scalar(cv, bounds=bracket, method="bounded", options={"xatol": xatol}).x, 6))
    cv(c)
    return c, runs[c], len(runs)


# whole: one claim made of five conditions, each worded where it fails
def constant_curvature_check(table: list, star_center: float) -> tuple[str, bool]:
    """Fig. 8's middle member: the member of least curvature CV is ``star_center``'s, its CV is
    under 0.1 and under every other member's, it is nearly a hemisphere (aspect within 10% of 1)
    and the series has prolate members (aspect above 1.1) before it and oblate ones (below 0.9)
    after it. A series without a constant-curvature member fails."""
    by_center = sorted(table, key=lambda m: m["center"])
    best = min(by_center, key=lambda m: m["curvature_cv"])
    star = next(m for m in by_center if m["center"] == star_center)
    i = by_center.index(star)
    others = [m["curvature_cv"] for m in by_center if m is not star]
    text = (f"least CV {best['curvature_cv']:.3f} at x_max = {best['center']:.3g} (aspect {best['aspect']:.3f}); "
            f"the others' " + ", ".join(f"{m['curvature_cv']:.3f}" for m in by_center if m is not star))
    holds = (best is star and star["curvature_cv"] < 0.1 and all(star["curvature_cv"] < v for v in others)
             and abs(star["aspect"] - 1.0) < 0.1 and any(m["aspect"] > 1.1 for m in by_center[:i])
             and any(m["aspect"] < 0.9 for m in by_center[i + 1:]))
    return text, holds


# whole: one check per claim of the figure, each with its own measured text
def extensibility_checks(table: list) -> list:
    """Fig. 8's claims about the series, (claim, measured text, holds) each, from its members'
    numbers in order of the extensibility centre (``dome_measures`` with ``stopped``,
    ``tip_speed`` and ``steady_tip_speed``): every member steady (stopped by the steady rule, its
    tip speed within 1% of the full model's translating solution), the aspect falling from prolate
    (above 1.2) to oblate (below 0.9), and the curvature peak moving off the pole with the
    extensibility maximum."""
    speed_err = max(abs(m["tip_speed"] / m["steady_tip_speed"] - 1.0) for m in table)
    aspects = [m["aspect"] for m in table]
    peaks = [m["peak_x"] for m in table]
    return [("every member runs to its steady state (the steady rule stops it; tip speed within 1% of "
             "`tipcli steady --mode full`)",
             f"{sum(m['stopped'] for m in table)} of {len(table)} stopped by the steady rule; largest tip-speed "
             f"difference {speed_err:.2%}", all(m["stopped"] for m in table) and speed_err < 0.01),
            ("moving the extensibility maximum from the pole to the flank turns a prolate tip oblate",
             " > ".join(f"{a:.3f}" for a in aspects),
             all(a > b for a, b in zip(aspects, aspects[1:])) and aspects[0] > 1.2 and aspects[-1] < 0.9),
            ("the curvature maximum follows the extensibility maximum away from the pole",
             "peak x: " + ", ".join(f"{x:.2f}" for x in peaks),
             all(a <= b + 1e-9 for a, b in zip(peaks, peaks[1:])) and peaks[0] == 0.0 and peaks[-1] > 0.3)]


def _member_table(members: list) -> list:
    """Each member's dome measures with its centre, tip speed, the full steady model's tip speed
    (``tipcli.steady``), whether the steady rule stopped it and its final time."""
    from ..usecases.steady import steady

    table = []
    for c, res in members:
        m = dome_measures(res.profile)
        full = steady(FIG8_SWEEP, overrides={"wall.extensibility.center": c}, mode="full")
        m.update(center=c, tip_speed=float(res.tip_speed), steady_tip_speed=float(full.tip_speed),
                 stopped=res.status == "stopped" and res.stop_reason.startswith("steady"),
                 t=float(res.history["t"][-1]))
        table.append(m)
    return table


def _write_tables(ctx: Context, members: list, table: list) -> None:
    """fig8-profiles.csv (every member's final meridian) and fig8-members.csv (their numbers)."""
    rows = []
    for c, res in members:
        p = res.profile
        rows += [(c, *vals) for vals in zip(p["s"], p["r"], p["z"], p["kappa_s"], p["extensibility"])]
    u = run_units(members[0][1])  # the members share the sweep's scenario and its units
    # the centre and peak_x are positions x = s / s_N; the aspect, CV and range ratios
    units = {**u, "center": "1", "aspect": "1", "peak_x": "1", "pole_curvature": u["kappa_s"], "curvature_cv": "1",
             "curvature_range": "1", "t_steady": u["t"], "tip_speed": u["v_n"], "steady_full_tip_speed": u["v_n"]}
    write_table(ctx.work / "fig8-profiles.csv", ("center", "s", "r", "z", "kappa_s", "extensibility"), rows, units)
    write_table(ctx.work / "fig8-members.csv", ("center", "aspect", "peak_x", "pole_curvature", "curvature_cv",
                                                "curvature_range", "t_steady", "tip_speed", "steady_full_tip_speed"),
                [(m["center"], m["aspect"], m["peak_x"], m["pole_curvature"], m["curvature_cv"], m["curvature_range"],
                  m["t"], m["tip_speed"], m["steady_tip_speed"]) for m in table], units)


def figure_8(ctx: Context) -> Figure:
    """The sweep fig8-sweep.toml (extensibility maximum at x = 0, 0.2, 0.35, 0.5) and a fifth
    member, the tip of most nearly constant curvature; every member runs to its steady state."""
    fig = Figure("8", TITLE, QUOTE)
    members = [(float(params["wall.extensibility.center"]), ctx.member_run(FIG8_SWEEP, overrides))
               for params, overrides in _sweep_members(FIG8_SWEEP, ctx.settings.overrides())]
    c_star, res_star, evals = constant_curvature_center(ctx)
    members.append((c_star, res_star))
    members.sort(key=lambda m: m[0])
    table = _member_table(members)
    _write_tables(ctx, members, table)
    for m in table:
        tag = " (least curvature CV, minimised)" if m["center"] == c_star else ""
        fig.numbers[f"x_max = {m['center']:.4g}{tag}"] = (f"aspect {m['aspect']:.3f}, curvature peak at x = "
                                                          f"{m['peak_x']:.2f}, kappa_s CV over the dome "
                                                          f"{m['curvature_cv']:.3f}, steady at t = {m['t']:.3g}")
    fig.numbers["constant-curvature member: extensibility centre x*"] = (f"{c_star:.4f} "
                                                                          f"({evals} runs of the minimisation)")
    for claim, measured, holds in extensibility_checks(table):
        fig.check(claim, measured, holds)
    fig.check(f"the middle tip (x* = {c_star:.3f}, found as the least curvature CV over x <= {DOME:g}) is a "
              "hemisphere of nearly constant curvature (CV under 0.1 and under every other member's, aspect "
              "within 10% of 1), between prolate and oblate members", *constant_curvature_check(table, c_star))
    _draw(ctx.work / "fig8.png", members, c_star)
    fig.files += ["fig8.png", "fig8-profiles.csv", "fig8-members.csv"]
    star = next(m for m in table if m["center"] == c_star)
    fig.notes.append(f"The fifth member is the tip of least curvature CV: x* = {c_star:.4f}, aspect "
                     f"{star['aspect']:.3f}. Its "
                     f"curvature is constant to {star['curvature_cv']:.1%} (CV) over x <= {DOME:g} and falls to "
                     f"{star['curvature_range']:.2f}x less beyond, where the growth zone meets the shank.")
    return fig


def _draw(path, members: list, c_star: float) -> None:
    """fig8.png, each member labelled by where its extensibility maximum really lies."""
    peak_x = {c: float(res.profile["s"][int(np.argmax(res.profile["extensibility"]))] / res.profile["s"][-1])
              for c, res in members}
    draw_members(path, members,
                 lambda c: (f"extensibility peak at x = {peak_x[c]:.2f}" + (f" (Gaussian centre {c:.3g})"
                                                                         if abs(peak_x[c] - c) > 0.01 else "")
                            + (" (x*)" if c == c_star else "")),
                 "Fig. 8: a Gaussian extensibility (width 0.25) centred at x_max, nu = 0.3; the labels say where "
                 "its maximum lies (the pole, for a centre closer to it than about its width)")
