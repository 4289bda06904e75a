"""The yield band (tests/stability/cases/yield-band.toml): its fronts over time, kappa_s across
them, and each scheme's convergence, for docs/model.md section 14 and docs/performance.md.

For each scheme and number of points it runs the case to t_end and records, every 0.005 in time,
the yield fronts (``nonsmooth.state_places``: sign changes of sigma_e - sigma_y where the wall can
flow), the tip speed and the smallest sigma_e - sigma_y inside the zone. Then it prints, against
the finest paper-scheme run, the rms error in kappa_s (relative to the pole's) on the whole zone
and away from where the fronts meet (|s - s_meet| > 0.05, 0.1, 0.2), the largest error and where
it is, the tip speed and the CPU seconds of the stepping (``time.process_time``), with the load
average beside each run (the machine may be shared). ``--figure PATH`` draws the fronts, the
smallest excess stress and kappa_s at t_end.

``--fronts 21 31 41 61`` runs the spectral scheme on three elements whose inner boundaries move
with the band's two fronts (``elements.FRONT``, ``fronts.FrontShapeEquations``: kappa_s
continuous there, the fronts unknowns of the system) to ``--t-end`` (they cannot follow the
fronts' merge), each against the finest of them and against the paper scheme at the same time.

Usage: python benchmarks/bench_yield_band.py [--paper 41 81 161 321] [--spectral 41 81 161]
       [--fronts 21 31 41 61] [--jump] [--switch auto] [--t-end 0.05] [--figure docs/images/yield-band.png]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "tests" / "stability" / "cases" / "yield-band.toml"
SAMPLES = np.linspace(0.0, 1.0, 2001)


def _front_stepper(points: int, side: str = "band", inset: float = 1e-3, switch=None):
    """The spectral scheme with its element boundaries on the band's fronts, started from the
    global basis' fronts at the same points and the ellipse sampled on 1001 points. ``side``
    "jump": boundaries of the jump kind (``fronts.JumpFrontShapeEquations``), each started
    ``inset`` (in x) inside the band, where kappa_s then jumps a little, so that its first speed
    is finite. ``switch`` (jump only): "auto" changes a front's kind (the wall leaving the band,
    or entering it) when the wall's speed relative to it changes sign, "sticky" and "detach" as
    ``SpectralStepper``'s rules; a list, a time for each front (None: never; or (time, kind) or
    (time, kind, rule)), changes it then."""
    import copy

    from tipcli.core import elements, fronts  # noqa: F401 - fronts: the boundaries' equations
    from tipcli.core.spectral import SpectralStepper
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build, initial_outline

    built = build(load_scenario(CASE, ['numerics.scheme="spectral"', f"numerics.points={points}"]))
    s_n = built.stepper.state.growth_length
    shift = inset if side == "jump" else 0.0
    breaks = [elements.Break(x=f / s_n + (shift if k % 2 == 0 else -shift), kind=elements.FRONT, what="yield front")
              for k, f in enumerate(built.stepper.yield_fronts())]
    return SpectralStepper(built.model, copy.deepcopy(built.stepper.state), breaks=breaks,
                           points=elements.default_points(points, 3), tolerance=1e-8, front_side=side,
                           initial=initial_outline(built.scenario, points=1001), front_switch=switch)


def run(scheme: str, points: int, t_end: float = None, side: str = "band", inset: float = 1e-3,
        switch=None) -> dict:
    from tipcli.core import nonsmooth
    from tipcli.scenario import load_scenario
    from tipcli.scenario.build import build

    if scheme == "fronts":
        stepper = _front_stepper(points, side, inset, switch)
    else:
        built = build(load_scenario(CASE, [f'numerics.scheme="{scheme}"', f"numerics.points={points}"]))
        stepper = built.stepper
        t_end = built.scenario.stop.t_end if t_end is None else t_end
    st = stepper.state
    marks = sorted(set(np.arange(0.0, t_end - 1e-9, 0.005).tolist()) | {t_end})  # and t_end itself
    history, inner = [], []
    start = time.process_time()
    while st.time < t_end * (1 - 1e-12):
        stepper.step(t_end)
        if not marks or st.time < marks[0] - 1e-12:
            continue
        while marks and st.time >= marks[0] - 1e-12:
            marks.pop(0)
        ev = stepper.evaluate()
        g = np.asarray(ev.rates.effective_stress) - np.asarray(ev.yield_stress)
        flows = np.asarray(ev.extensibility) > 0
        if scheme == "fronts":
            fronts = list(stepper.eq.fronts() * st.growth_length)
            inner.append((float(st.time), stepper.eq.kinds[0]) + _flowing_side(stepper))
        else:
            fronts = [p.s for p in nonsmooth.state_places(ev, st.s, st.time) if p.cause == nonsmooth.YIELD_FRONT]
        history.append((float(st.time), fronts, float(ev.velocity.normal[0]), float(np.min(g[flows]))))
    cpu = time.process_time() - start
    ev = stepper.evaluate()
    return dict(scheme=scheme, points=points, cpu=cpu, switches=list(getattr(stepper, "front_switches", [])),
                inner=inner, nodes=getattr(stepper, "collocation", points), load=os.getloadavg()[0], history=history,
                s_n=float(st.growth_length), tip_speed=float(ev.velocity.normal[0]),
                kappa=stepper.curvature_at(SAMPLES * st.growth_length), s=np.array(st.s),
                kappa_nodes=np.asarray(ev.geom.kappa_s, dtype=float))


def _flowing_side(stepper, reach: float = 0.06) -> tuple:
    """The innermost front's flowing side (the pole's): (g', g'' there in x, the width of g's dip
    below zero next to it, ``JumpFrontShapeEquations.dip``; and the least g on the interpolant
    over ``reach`` in x towards the pole and its s), NaN where the front is not a jump front."""
    eq = stepper.eq
    if not hasattr(eq, "dip") or eq.kinds[0] == "carried":
        return (np.nan,) * 5
    q, s_n, t = stepper._q, stepper.state.growth_length, stepper.state.time
    phi = eq.ops.int_even @ q
    gx, gxx = eq.flux_terms(0, q, phi, s_n, t)
    xs = eq.fronts()[0] - np.linspace(1e-6, reach, 1201)
    g = eq.excess_near(q, phi, s_n, t, xs)
    i = int(np.argmin(g))
    return gx, gxx, eq.dip(0, q, phi, s_n, t), float(g[i]), float(xs[i] * s_n)


def meeting_point(res: dict) -> float:
    """Where the band's fronts are at the last recorded time that has two: the middle of the
    innermost and the outermost (the band is then one or two spacings wide)."""
    both = [f for _, f, _, _ in res["history"] if len(f) >= 2]
    if not both:  # a run too short for the band (or without one): the last front seen, if any
        seen = [f for _, f, _, _ in res["history"] if f]
        return float(seen[-1][0]) if seen else float("nan")
    return 0.5 * (both[-1][0] + both[-1][-1])


def report(runs: list, ref: dict) -> None:
    s = SAMPLES * ref["s_n"]
    meet = meeting_point(ref)
    scale = abs(ref["kappa"][0])
    print(f"reference: {ref['scheme']} at {ref['points']} points; the fronts meet near s = {meet:.3f}")
    for res in runs:
        e = res["kappa"] - ref["kappa"]
        away = [np.sqrt(np.mean(e[np.abs(s - meet) > w] ** 2)) / scale for w in (0.05, 0.1, 0.2)]
        i = int(np.argmax(np.abs(e)))
        own = " (reference)" if res is ref else ""
        print(f"{res['scheme']:8s} {res['points']:4d}{own}: tip speed {res['tip_speed']:.5f}, rms kappa_s "
              f"{np.sqrt(np.mean(e ** 2)) / scale:.2e}, away from s_meet (0.05, 0.1, 0.2) "
              + ", ".join(f"{v:.2e}" for v in away)
              + f"; largest {abs(e[i]):.2e} at s = {s[i]:.3f}; CPU {res['cpu']:.1f} s at load {res['load']:.1f}")


def figure(runs: list, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for res in runs:
        label = f"{res['scheme']} {res['points']}"
        t = [h[0] for h in res["history"]]
        line, = ax[1].plot(t, [h[3] for h in res["history"]], lw=1, label=label)
        for h in res["history"]:
            ax[0].plot(h[1], [h[0]] * len(h[1]), ".", ms=2, color=line.get_color())
        ax[2].plot(SAMPLES * res["s_n"], res["kappa"], lw=1, color=line.get_color(), label=label)
    ax[0].set(xlabel="s of a yield front", ylabel="t", title="the band's fronts")
    ax[1].axhline(0.0, color="k", lw=0.5)
    ax[1].set(xlabel="t", ylabel="min sigma_e - sigma_y", title="the band's least excess stress")
    ax[2].set(xlabel="s", ylabel="kappa_s at t_end", xlim=(0.9, runs[0]["s_n"]), ylim=(0.6, 2.2),
              title="kappa_s across the band")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paper", type=int, nargs="*", default=[41, 81, 161])
    ap.add_argument("--spectral", type=int, nargs="*", default=[41, 81, 161])
    ap.add_argument("--fronts", type=int, nargs="*", default=[])
    ap.add_argument("--t-end", type=float, default=None, help="the end of every run (default the case's)")
    ap.add_argument("--jump", action="store_true", help="--fronts: boundaries of the jump kind")
    ap.add_argument("--inset", type=float, default=1e-3, help="--jump: each front's start inside the band (x)")
    ap.add_argument("--switch", nargs="*", default=None,
                    help="--jump: 'auto', 'sticky', 'detach', or for each front a time at which it changes kind, "
                         "TIME:KIND or TIME:KIND:RULE (KIND leaving, entering or sticking; RULE the one it follows "
                         "from then on, auto, sticky or detach) or 'none'")
    ap.add_argument("--flowing-side", action="store_true",
                    help="--jump: print the innermost front's flowing side every 0.01 (g' and g'' at the front, "
                         "the least g towards the pole)")
    ap.add_argument("--figure", default=None)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()} on {os.cpu_count()} cores (the machine may be shared)")
    if args.fronts:
        t_end = 0.05 if args.t_end is None else args.t_end
        side = "jump" if args.jump else "band"
        switch = None
        if args.switch is not None:
            switch = args.switch[0] if args.switch in (["auto"], ["sticky"], ["detach"]) else [
                None if v == "none" else (float(v.split(":")[0]), *v.split(":")[1:]) if ":" in v else float(v)
                for v in args.switch]
        tracked = [run("fronts", n, t_end, side, args.inset, switch) for n in args.fronts]
        paper = [run("paper", n, t_end) for n in args.paper]
        finest = max(tracked, key=lambda r: r["points"])
        print(f"the fronts as element boundaries ({side}) to t = {t_end}, against their finest run and the finest "
              "paper run")
        for res in tracked:
            print(f"fronts {res['points']:4d} points ({res['nodes']} nodes): places "
                  + ", ".join(f"{v:.4f}" for v in res["history"][-1][1])
                  + "".join(f"; front {k} {kind} from t = {t:.4f}" for t, k, kind in res["switches"]))
        report(tracked, finest)
        if args.flowing_side:
            print("the innermost front's flowing side: t, its kind, g' and g'' there (x), the dip's width (x), "
                  "the least g within 0.06 (x) towards the pole and its s")
            for res in tracked:
                for t, kind, gx, gxx, dip, g_min, s_min in res["inner"][1::2]:
                    print(f"  {res['points']:3d} points t = {t:.3f} {kind:9s} g' {gx:+.3e} g'' {gxx:+.2e} "
                          f"dip {dip:.1e} least g {g_min:+.2e} at s = {s_min:.4f}")
        if paper:
            report(tracked + paper, max(paper, key=lambda r: r["points"]))
        return
    runs = [run("paper", n, args.t_end) for n in args.paper] + [run("spectral", n, args.t_end) for n in args.spectral]
    paper = [r for r in runs if r["scheme"] == "paper"]
    ref = max(paper, key=lambda r: r["points"]) if paper else runs[-1]
    report(runs, ref)
    if args.figure:
        figure([r for r in runs if r["scheme"] == "paper"] or runs, args.figure)


if __name__ == "__main__":
    sys.exit(main())
