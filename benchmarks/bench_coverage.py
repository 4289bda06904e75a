"""On-demand coverage study of ``tipcli fit``'s error bars: do estimate +- 2 standard errors
cover the truth as often as they claim (about 95%)?

Usage::

    python benchmarks/bench_coverage.py                 # 20 noise seeds per case (about 40 min, busy machine)
    python benchmarks/bench_coverage.py --seeds 2       # a quick look
    python benchmarks/bench_coverage.py --cases yield --speeds without
    python benchmarks/bench_coverage.py --linearised    # each fit one Gauss-Newton step from the truth
    python benchmarks/bench_coverage.py --linearised --tracing-correction   # and the tracer's bias

For each case the true scenario is run at 41 points (``scenarios/fit/make_data.py``), drawn as
six micrographs per noise seed (as the shipped example: a fixed camera tilted by 20 degrees,
0.04 length units per pixel, the wall blurred by 1.5 px, noise 0.05 per pixel), traced by
``tipcli outline`` (``measure_series``) and fitted by ``tipcli fit`` (``cell.radius``,
``wall.extensibility.width``, ``wall.flow_coupling`` of ``scenarios/fit/cell.toml``, default
alignment ``shift``; started at the truth and without the Jacobian check to save runs: the
optimum is studied, not the optimiser's path), once with the traced tip speeds and once
without. Cases:

- ``example``: ``scenarios/fit/truth.toml`` (radius 1, width 0.5, flow coupling 0.5);
- ``yield``: the same with a yield stress of half the initial shape's smallest effective stress.

The full fits carry the tracer's bias on the fitted outlines in their error bars as ``tipcli
fit`` does for outlines traced by ``tipcli outline`` (``fitting.tracing``); with
``--linearised --tracing-correction`` each seed is also fitted with that bias (of the run at the
truth, each frame drawn as the series' was) taken off, and with its move carried in quadrature.

Prints every fit (estimate, standard error, distance from the truth in standard errors), then
per case and variant the share of 2-standard-error intervals that cover the truth, with the
full standard errors and with the independent-noise part alone (``error_budget``).
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "scenarios" / "fit"
TRUTH = {"cell.radius": 1.0, "wall.extensibility.width": 0.5, "wall.flow_coupling": 0.5}
FREE = ["cell.radius=0.8:1.3", "wall.extensibility.width=0.2:1", "wall.flow_coupling=0.1:0.9"]
YIELD = 'yield_stress = { profile = "fraction-of-min-effective", fraction = 0.5, on = "initial" }'


def _make_data():
    spec = importlib.util.spec_from_file_location("make_data", EXAMPLE / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def case_files(case: str, folder: Path) -> tuple[Path, Path]:
    """(truth, start) scenario files of a case."""
    if case == "example":
        return EXAMPLE / "truth.toml", EXAMPLE / "cell.toml"
    out = []
    for name in ("truth.toml", "cell.toml"):
        text = (EXAMPLE / name).read_text(encoding="utf-8")
        line = next(x for x in text.splitlines() if x.startswith("flow_coupling"))
        (folder / name).write_text(text.replace(line, line + "\n" + YIELD), encoding="utf-8")
        out.append(folder / name)
    return out[0], out[1]


class Linearised:
    """The fit linearised at the truth, for many seeds at the cost of a few runs: the runs at the
    truth, at the truth moved by a relative step along each key, and at twice the points are
    made once per case (the simulated outlines do not depend on the data); each seed's estimate
    is then one Gauss-Newton step from the truth, its error bars those ``tipcli fit`` computes
    (``fitting.uncertainty`` with the same groups, sigmas and discretisation term)."""

    def __init__(self, fitting, start_file: Path, obs_file: Path, speeds_file: Path, step: float = 3e-4):
        x0 = np.array(list(TRUTH.values()))
        problem = self._problem(fitting, start_file, obs_file, speeds_file)  # runs stopped at every time
        self.x0, self.h = x0, step * np.maximum(np.abs(x0), 1.0)
        self.sims = [problem.simulate(x0)] + [problem.simulate(x0 + self.h[i] * np.eye(len(x0))[i])
                                              for i in range(len(x0))]
        sc = problem.scenario(x0)
        fine = fitting.Problem.from_spec(problem.spec())
        fine.run_overrides = [f"numerics.points={2 * sc.numerics.points - 1}",
                              f"numerics.tolerance={0.1 * (sc.numerics.tolerance or fitting.FIT_TOLERANCE)!r}"]
        self.fine = fine.simulate(x0)
        self.fitting, self.start_file = fitting, start_file

    @staticmethod
    def _problem(fitting, start_file, obs_file, speeds):
        return fitting.prepare(start_file, obs_file, FREE, set=[f"{k}={v!r}" for k, v in TRUTH.items()], speeds=speeds)

    def tracing_bias(self, obs_file: Path) -> dict:
        """The tracer's bias on the model's own outlines, as a simulation-based correction would
        estimate it (``fitting.tracing.model_bias``): the fit's run at the truth drawn as each
        frame of the series was (its pole, axis and ridge width in ``summary.json``) without
        noise, traced the same way: {t: (depth below the pole, bias)}."""
        from tipcli.fitting import tracing

        pr = self._problem(self.fitting, self.start_file, obs_file, None)
        return tracing.model_bias(self.sims[0].outlines, tracing.imaging(obs_file),
                                  lambda r, z, ro, zo, zone: pr.distances(r, z, ro, zo, None, zone))

    def fit(self, obs_file: Path, speeds, bias: dict = None) -> list:
        f = self.fitting
        pr = self._problem(f, self.start_file, obs_file, speeds)
        raw = [np.concatenate(pr.raw_residuals(sim)) for sim in self.sims]
        r0, fine = raw[0], np.concatenate(pr.raw_residuals(self.fine))
        if bias is not None:  # each traced point moved back by the tracer's bias on the model's outline
            from tipcli.fitting.tracing import bias_at

            shift = np.concatenate((bias_at(pr.obs, bias), np.zeros(len(r0) - len(pr.obs.t))))
            r0, fine = r0 - shift, fine - shift
        jac = np.column_stack([(raw[i + 1] - r0) / self.h[i] for i in range(len(self.x0))])
        n_l, n_v = len(pr.obs.t), len(pr.obs.speed)
        w = np.concatenate(pr.weights())
        for _ in range(2 if n_v else 1):  # stage 1, then (with speeds) stage 2's sigmas, as the fit does
            dx = -np.linalg.lstsq(jac * w[:, None], r0 * w, rcond=None)[0]
            res = r0 + jac @ dx
            if n_v:
                share = len(self.x0) * np.array([n_l, n_v]) / (n_l + n_v)
                w = np.concatenate((np.full(n_l, 1 / math.sqrt(res[:n_l] @ res[:n_l] / (n_l - share[0]))),
                                    np.full(n_v, 1 / math.sqrt(res[n_l:] @ res[n_l:] / (n_v - share[1])))))
        dx = -np.linalg.lstsq(jac * w[:, None], r0 * w, rcond=None)[0]
        jw, fw = jac * w[:, None], (r0 + jac @ dx) * w
        groups = [np.flatnonzero(pr.obs.t == tk) for tk in pr.obs.times]
        if n_v:
            groups.append(n_l + np.argsort(pr.obs.speed_t))
        unc = f.uncertainty(jw, fw, pr.keys, self.x0 + dx, scaled=True, nuisance=pr.nuisance, groups=groups)
        disc = -np.linalg.lstsq(jw, (fine - r0) * w, rcond=None)[0]
        return [(k, float(self.x0[i] + dx[i]), math.hypot(unc["standard_errors"][i], disc[i]),
                 unc["independent_standard_errors"][i]) for i, k in enumerate(pr.keys)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--cases", nargs="+", default=["example", "yield"], choices=["example", "yield"])
    ap.add_argument("--speeds", nargs="+", default=["with", "without"], choices=["with", "without"])
    ap.add_argument("--linearised", action="store_true",
                    help="each fit as one Gauss-Newton step from the truth (a few runs per case, not per seed)")
    ap.add_argument("--tracing-correction", action="store_true",
                    help="with --linearised: also each fit with the tracer's bias on the model's outlines taken off, "
                         "and with the move that would make carried in quadrature (as tipcli fit does)")
    args = ap.parse_args()

    from tipcli import fitting
    from tipcli.analysis.micrographs import Settings, measure_series, write_outlines

    md = _make_data()
    print(f"load average {os.getloadavg()[0]:.2f}; {args.seeds} seeds ({args.first_seed}...), cases {args.cases}, "
          f"tip speeds {args.speeds}", flush=True)
    table: dict = {}
    t_all = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for case in args.cases:
            folder = tmp / case
            folder.mkdir()
            truth_file, start_file = case_files(case, folder)
            outlines, _ = md.truth(times=md.FRAME_TIMES, scenario=truth_file)
            linear = bias = None
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                run = folder / f"seed-{seed}"
                run.mkdir()
                md.micrographs(outlines, run / "micrographs", seed=seed)
                series = measure_series([run / "micrographs"], Settings(pixel_size=md.PIXEL), interval=0.05,
                                        start=0.05, units="nondimensional")
                write_outlines(series, run / "outline", overlays=False)
                for variant in args.speeds:
                    t0 = time.perf_counter()
                    speeds = run / "outline" / "speeds.csv" if variant == "with" else None
                    # Started at the truth (the optimum, not the optimiser's path, is studied) and
                    # without the Jacobian check, to halve the runs; the discretisation check stays.
                    if args.linearised:
                        if linear is None:
                            linear = Linearised(fitting, start_file, run / "outline" / "obs.csv",
                                                run / "outline" / "speeds.csv")
                        row, runs = linear.fit(run / "outline" / "obs.csv", speeds), 0
                        if args.tracing_correction:
                            if bias is None:
                                bias = linear.tracing_bias(run / "outline" / "obs.csv")
                            fixed = linear.fit(run / "outline" / "obs.csv", speeds, bias)
                            table.setdefault((case, variant + ", corrected"), []).append(fixed)
                            # as `tipcli fit` carries it: the estimate's move were the bias taken off, in quadrature
                            table.setdefault((case, variant + ", in quadrature"), []).append(
                                [(k, e, math.hypot(s, ec - e), n) for (k, e, s, n), (_, ec, _, _) in zip(row, fixed)])
                            print(f"{case:8s} {variant:7s} seed {seed}, the tracing's bias taken off: " + "; ".join(
                                f"{k.split('.')[-1]} {(e - TRUTH[k]) / s:+.2f} se" for k, e, s, _ in fixed), flush=True)
                    else:
                        res = fitting.fit(start_file, run / "outline" / "obs.csv", FREE, speeds=speeds,
                                          set=[f"{k}={v!r}" for k, v in TRUTH.items()], check_jacobian=False)
                        row, runs = [], res.runs
                        for key, true in TRUTH.items():
                            est, se = res.estimates[key], res.errors[key]
                            noise = res.uncertainty["independent_standard_errors"][res.problem.keys.index(key)]
                            row.append((key, est, se, noise))
                    table.setdefault((case, variant), []).append(row)
                    text = "; ".join(f"{k.split('.')[-1]} {e:.5f} +- {s:.2g} ({(e - TRUTH[k]) / s:+.2f} se)"
                                     if s else f"{k.split('.')[-1]} {e:.5f} (no se)" for k, e, s, _ in row)
                    print(f"{case:8s} {variant:7s} seed {seed}: {text}  [{runs} runs, "
                          f"{time.perf_counter() - t0:.0f} s]", flush=True)
    print(f"\ncoverage of the truth by estimate +- 2 standard errors (load average {os.getloadavg()[0]:.2f}, "
          f"{(time.perf_counter() - t_all) / 60:.0f} min in all):")
    for (case, variant), rows in table.items():
        intervals = [(e, s, n, TRUTH[k]) for row in rows for k, e, s, n in row]
        full = sum(s is not None and abs(e - t) <= 2 * s for e, s, n, t in intervals)
        noise = sum(n is not None and abs(e - t) <= 2 * n for e, s, n, t in intervals)
        z = np.array([(e - t) / s for e, s, n, t in intervals if s])
        per_key = ", ".join(
            f"{k.split('.')[-1]} {sum(s is not None and abs(e - TRUTH[k]) <= 2 * s for kk, e, s, _ in (r[i] for r in rows) if kk == k)}/{len(rows)}"
            for i, k in enumerate(TRUTH))
        label = f"{variant.split(',')[0]:7s} tip speeds" + (
            ", the tracing's bias taken off" if "corrected" in variant else
            ", the tracing's bias in quadrature" if "quadrature" in variant else "")
        print(f"  {case:8s} {label}: {full}/{len(intervals)} = {100 * full / len(intervals):.0f}% "
              f"(independent noise alone: {100 * noise / len(intervals):.0f}%); {per_key}; "
              f"rms z {math.sqrt(np.mean(z ** 2)):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
