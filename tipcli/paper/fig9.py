"""Fig. 9: the flow coupling nu, constant or graded along the meridian, and the tip's curvature.
"""
from __future__ import annotations

from .drawing import draw_members, run_units, write_table
from .measures import dome_measures
from .record import Figure
from .runs import _sweep_members, Context, PaperError, SCENARIOS

TITLE = "Flow coupling and tip shape"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Raising the value of nu when it is constant along the meridian tends to make the distribution of "
         "curvature more uniform although the tip geometry is not very sensitive to such changes (Fig. "
         "9A-C). [...] A gradual increase of nu from the pole to the equator favors a high curvature at "
         "the pole while a gradual decrease of nu favors a shift of curvature toward the equator (Fig. 9D "
         "and E).")
# measured at more than one resolution: the index says where its counts and shapes have converged
RESOLUTION_NOTE = ("The orders checked have converged: they are the same at 21, 41 and 81 points (measured; the "
                   "constants' CV 0.173 > 0.160 > 0.139 at 21, 0.167 > 0.154 > 0.134 at 41, 0.164 > 0.151 > 0.131 "
                   "at 81; aspects and pole curvatures agree to 0.001). The falling member's curvature peak is "
                   "taken at a grid point: x = 0.15 at 21 points, 0.20 at 41, 0.19 at 81; the check asks only "
                   "that it leave the pole.")


FIG9_SWEEP = SCENARIOS / "sweeps" / "fig9-sweep.toml"


# whole: one check per claim of the figure, each with its own measured text
def flow_coupling_checks(table: dict) -> list:
    """Fig. 9's four claims, (claim, measured text, holds) each, from the dome measures
    (``dome_measures``) of a sweep's members keyed by (nu at the pole, nu at the end of the growth
    zone): three or more constant members, one rising and one falling. A larger constant nu
    evens the curvature (its CV falls); the constants' aspects span less than the graded pair's;
    the rising member's pole curvature is above every constant's and its curvature centroid below
    theirs; the falling member's pole curvature is below every constant's and its curvature peak
    beyond theirs. A series in which nu does not act so fails (tests/test_paper_checks.py)."""
    const = sorted((k for k in table if k[0] == k[1]), key=lambda k: k[0])
    rising = [k for k in table if k[1] > k[0]]
    falling = [k for k in table if k[1] < k[0]]
    if len(const) < 3 or not rising or not falling:
        raise PaperError(f"{FIG9_SWEEP}: needs three constant, one rising and one falling member")
    constants = [table[k] for k in const]
    poles = [m["pole_curvature"] for m in constants]
    return [_uniformity_check(constants, [k[0] for k in const]),
            _sensitivity_check(constants, table[rising[0]], table[falling[0]]),
            _rising_check(table[rising[0]], poles, [m["curvature_centroid"] for m in constants]),
            _falling_check(table[falling[0]], poles, [m["peak_x"] for m in constants])]


def _uniformity_check(constants: list, nus: list) -> tuple:
    cvs = [m["curvature_cv"] for m in constants]
    return ("raising a constant nu makes the curvature more uniform",
            "CV " + " > ".join(f"{v:.3f}" for v in cvs) + " for nu = " + ", ".join(f"{nu:g}" for nu in nus),
            all(a > b for a, b in zip(cvs, cvs[1:])))


def _sensitivity_check(constants: list, rising: dict, falling: dict) -> tuple:
    aspects = [m["aspect"] for m in constants]
    const_span = max(aspects) - min(aspects)
    graded_span = abs(rising["aspect"] - falling["aspect"])
    return ("the tip geometry is not very sensitive to a constant nu; grading nu matters more",
            f"aspect span {const_span:.3f} (constants) against {graded_span:.3f} (rising vs falling)",
            const_span < graded_span)


def _rising_check(r: dict, poles: list, cen: list) -> tuple:
    """The rising member ``r`` against the constants' pole curvatures and curvature centroids."""
    text = (f"pole kappa_s {r['pole_curvature']:.3f} (constants {min(poles):.3f}..{max(poles):.3f}), centroid x = "
            f"{r['curvature_centroid']:.3f} (constants {min(cen):.3f}..{max(cen):.3f})")
    return ("nu rising from the pole favours a high curvature at the pole (pole curvature above, curvature "
            "centroid below every constant nu's)", text,
            r["pole_curvature"] > max(poles) and r["curvature_centroid"] < min(cen))


def _falling_check(fl: dict, poles: list, peaks: list) -> tuple:
    """The falling member ``fl`` against the constants' pole curvatures and curvature peaks."""
    text = (f"pole kappa_s {fl['pole_curvature']:.3f}, peak at x = {fl['peak_x']:.2f} (constants: "
            + ", ".join(f"{v:.2f}" for v in peaks) + f"); centroid x = {fl['curvature_centroid']:.3f}")
    return ("nu falling from the pole shifts the curvature toward the equator (pole curvature below every "
            "constant nu's; the curvature peak leaves the pole)", text,
            fl["pole_curvature"] < min(poles) and fl["peak_x"] > max(peaks))


def figure_9(ctx: Context) -> Figure:
    """The sweep fig9-sweep.toml: three constant flow couplings and two graded ones."""
    fig = Figure("9", TITLE, QUOTE)
    members = []
    for params, overrides in _sweep_members(FIG9_SWEEP, ctx.settings.overrides()):
        pole, end = float(params["wall.flow_coupling.at_pole"]), float(params["wall.flow_coupling.at_end"])
        members.append(((pole, end), ctx.member_run(FIG9_SWEEP, overrides)))
    rows, table = [], {}
    for (pole, end), res in members:
        m = dome_measures(res.profile)
        m["stopped"] = res.status == "stopped"
        table[(pole, end)] = m
        p = res.profile
        rows += [(pole, end, *vals) for vals in zip(p["s"], p["r"], p["z"], p["kappa_s"], p["flow_coupling"])]
        kind = "constant" if pole == end else ("rising" if end > pole else "falling")
        fig.numbers[f"nu {kind} {pole:g} -> {end:g}"] = (f"aspect {m['aspect']:.3f}, pole kappa_s "
                                                          f"{m['pole_curvature']:.3f}, peak at x = {m['peak_x']:.2f}, "
                                                          f"CV {m['curvature_cv']:.3f}")
    units = {**run_units(members[0][1]), "nu_pole": "1", "nu_end": "1"}  # one sweep's scenario, its units
    write_table(ctx.work / "fig9-profiles.csv", ("nu_pole", "nu_end", "s", "r", "z", "kappa_s", "flow_coupling"), rows,
                units)
    for claim, measured, holds in flow_coupling_checks(table):
        fig.check(claim, measured, holds)
    draw_members(ctx.work / "fig9.png", members, lambda k: f"nu {k[0]:g} -> {k[1]:g}",
                  "Fig. 9: flow coupling nu from the pole to the end of the growth zone", "flow_coupling")
    fig.files += ["fig9.png", "fig9-profiles.csv"]
    fig.notes.append(RESOLUTION_NOTE)
    return fig

