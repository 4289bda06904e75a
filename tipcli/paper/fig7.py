"""Fig. 7: three initial tips of the same wall converge to one steady shape, the analytic one.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import pyplot, run_units, save, write_table
from .record import Figure
from .runs import Context, SCENARIOS

TITLE = "Convergence to the steady-state geometry"
# the paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222)
QUOTE = ("Convergence to steady-state geometry. (A) Three tips with the same mechanical properties but "
         "different initial shapes. [...] (C) After a sufficient number of iterations, all tips converge "
         "to the predicted steady-state geometry.")


def convergence_runs(ctx: Context) -> list:
    path = SCENARIOS / "steady-convergence.toml"
    return [(name, aspect, ctx.run(path, {"cell.aspect": aspect}))
            for name, aspect in (("tip 1 (prolate, aspect 1.5)", 1.5), ("tip 2 (hemisphere)", 1.0),
                                 ("tip 3 (oblate, aspect 0.7)", 0.7))]


def _meridian_curvature(snap) -> tuple:
    """(s, kappa_s) of a recorded outline's growth zone (three-point curvature)."""
    from ..core.geometry import three_point_curvature

    n = snap.growth_points
    k = three_point_curvature(snap.r[:n], snap.z[:n])
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(snap.r[:n]), np.diff(snap.z[:n])))))
    return s, k


def convergence_checks(tips: list, limit: float) -> list:
    """Fig. 7's claims, (claim, measured text, holds) each, from ``tips``: (name, the rms curvature
    error against the analytic steady shape over time, the final tip speed) per tip. The tips
    start apart (their initial errors differ at least 2-fold: different initial shapes), each ends
    within ``limit`` of the analytic shape after its error fell at least 100-fold, and all
    translate at the prescribed tip speed 1 (within 0.5%). Tips that start alike, stall on
    another shape or translate at another speed fail (tests/test_paper_checks.py)."""
    firsts = [float(err[0]) for _, err, _ in tips]
    finals = [float(err[-1]) for _, err, _ in tips]
    ratios = [a / b if b > 0 else float("inf") for a, b in zip(firsts, finals)]
    speeds = [float(v) for _, _, v in tips]
    return [
        ("three tips of different initial shapes (their initial errors differ at least 2-fold)",
         ", ".join(f"{e:.3g}" for e in firsts), len(tips) >= 3 and max(firsts) >= 2.0 * min(firsts)),
        (f"all three tips converge to the analytic steady shape (final rms curvature error < {limit:g})",
         ", ".join(f"{e:.3g}" for e in finals), max(finals) < limit),
        ("the error falls at least 100-fold from each initial shape", ", ".join(f"{r:.0f}x" for r in ratios),
         min(ratios) >= 100),
        ("the converged tips translate at the prescribed tip speed 1 (within 0.5%)",
         ", ".join(f"{v:.4f}" for v in speeds), max(abs(v - 1.0) for v in speeds) < 5e-3),
    ]


CONVERGED = {True: 2e-3, False: 5e-4}  # the final error each tip must reach: quick (21 points), full (41)


def figure_7(ctx: Context) -> Figure:
    """Three initial tips of the same arc length and wall properties (steady-convergence.toml with
    cell.aspect 1.5, 1.0, 0.7) converge to the analytic steady shape."""
    fig = Figure("7", TITLE, QUOTE)
    runs = convergence_runs(ctx)
    hist_rows, rows = [], []
    for name, aspect, res in runs:
        err, t = res.history["error_vs_analytic"], res.history["t"]
        hist_rows += [(aspect, a, b) for a, b in zip(t, err)]
        fig.numbers[f"{name}: error at t = 0, final"] = f"{err[0]:.3g}, {err[-1]:.3g} (t = {t[-1]:.3g})"
        fig.numbers[f"{name}: tip speed"] = float(res.tip_speed)
    for snap in runs[0][2].run.snapshots:
        s, k = _meridian_curvature(snap)
        rows += [(snap.time, a, b) for a, b in zip(s, k)]
    units = {**run_units(runs[0][2]), "aspect": "1", "error_vs_analytic": "1"}  # the three tips share a scenario
    write_table(ctx.work / "fig7-error.csv", ("aspect", "t", "error_vs_analytic"), hist_rows, units)
    write_table(ctx.work / "fig7-tip1-curvature.csv", ("t", "s", "kappa_s"), rows, units)
    write_table(ctx.work / "fig7-outlines.csv", ("aspect", "t", "r", "z"),
                [(a, o[0], r, z) for _, a, res in runs for o in (res.outlines[0], res.outlines[-1])
                 for r, z in zip(o[1], o[2])], units)
    tips = [(name, res.history["error_vs_analytic"], res.tip_speed) for name, _, res in runs]
    for claim, measured, holds in convergence_checks(tips, CONVERGED[ctx.settings.quick]):
        fig.check(claim, measured, holds)
    _draw(ctx.work / "fig7.png", runs)
    fig.files += ["fig7.png", "fig7-error.csv", "fig7-tip1-curvature.csv", "fig7-outlines.csv"]
    fig.notes.append("The error is the rms curvature difference relative to the analytic pole curvature (the "
                     "paper plots the sum of squared differences; both vanish together).")
    return fig


def _draw(path: Path, runs: list) -> None:
    """fig7.png: (A) the initial tips and the analytic shape, (B) tip 1's kappa_s in time, (C) the
    error of each tip against time."""
    ref = runs[0][2].built.reference
    plt = pyplot()
    f, axes = plt.subplots(1, 3, figsize=(14, 4.5))
    ax = axes[0]
    for name, aspect, res in runs:
        t0, r0, z0 = res.outlines[0]
        ax.plot(r0, z0 - z0[0], label=f"{name}, initial")
    ax.plot(ref.r, ref.z - ref.z[0], "k--", label="analytic steady shape")
    ax.set_aspect("equal")
    ax.set_xlabel("r")
    ax.set_ylabel("z - z_pole")
    ax.set_title("(A) three initial tips")
    ax.legend(fontsize=7)
    ax = axes[1]
    snaps = runs[0][2].run.snapshots
    cmap = plt.get_cmap("viridis")
    for i, snap in enumerate(snaps):
        s, k = _meridian_curvature(snap)
        ax.plot(s, k, "--" if i == 0 else "-", color=cmap(i / max(1, len(snaps) - 1)), lw=1.2 if i == 0 else 0.8)
    ax.plot(ref.s, ref.kappa_s, "k:", lw=2, label="analytic")
    ax.set_xlabel("s")
    ax.set_ylabel("kappa_s")
    ax.set_title("(B) tip 1: kappa_s in time (dashed: initial)")
    ax.legend(fontsize=7)
    ax = axes[2]
    for name, aspect, res in runs:
        ax.semilogy(res.history["t"], res.history["error_vs_analytic"], label=name)
    ax.set_xlabel("t")
    ax.set_ylabel("rms(kappa_s - analytic) / analytic kappa_s(0)")
    ax.set_title("(C) error against time")
    ax.legend(fontsize=7)
    save(f, path)
