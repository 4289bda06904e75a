"""What accuracy costs: work-precision studies and runs that ask for an accuracy.

The error of a run is the relative rms curvature error of its final state,

    error = rms over the run's grid of (kappa_s - kappa_s,ref) / |kappa_s,ref(0)|

against the analytic steady state where the scenario has one (``BuiltScenario.reference``), else
against a converged reference run that is computed here and reported. Curvatures are compared as
functions of x = s / s_N, so runs whose zone length differs slightly (material boundary) still
compare point by point. The grid of the paper's scheme is its own N points (three-point
curvature at the nodes); the spectral scheme is sampled at 201 uniform points (its curvature is
defined everywhere).

``study`` runs a ladder of resolutions for each scheme (points for the paper's scheme; points and
tolerance for the spectral one) to the scenario's t_end with its stopping rules off, so that every
run ends at the same time, and returns one row per run. ``run_to_accuracy`` is ``tipcli run
--accuracy``: it picks the resolution, runs, and estimates the error by comparing with a coarser
run at the same final time.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from ..core.cost import SPECTRAL_VERIFIED_POINTS
from ..core.nonsmooth import OUTLINE_JUMP, YIELD_CAUSES, YIELD_JUMP

COLUMNS = ("scheme", "points", "tolerance", "error", "wall_seconds", "cpu_seconds", "steps", "rhs_evaluations",
           "t_end", "status", "tip_speed", "error_basis")
SPECTRAL_SAMPLES = 201
# What a run costs in the study: its CPU time, which another load on the machine inflates far less
# than its wall time (the wall time is recorded beside it).
COST = "cpu_seconds"
PAPER_NOMINAL_ORDER = 2.0
# Where a yield front lies in the zone, kappa_s jumps there (docs/model.md section 14, "The yield
# band"): a jump smeared over one spacing h costs an rms error of order h^(1/2) whatever the
# scheme's order elsewhere, so an algebraic scheme's Richardson estimate takes at most this order.
JUMP_ORDER = 0.5
TIME_NOMINAL_ORDER = 1.0

# The built-in schemes' declared ladders (``Scheme.ladder``), for callers that pass a ladder to
# ``study`` rather than asking for the declared ones (``study(..., quick=...)``); a test keeps them equal.
DEFAULT_PAPER = (11, 21, 41)
DEFAULT_SPECTRAL = (9, 11, 13, 15, 17, 21)
DEFAULT_TOLERANCES = (1e-4, 1e-6, 1e-8)
QUICK_PAPER = (11, 21)
QUICK_SPECTRAL = (9, 11, 13, 17)
QUICK_TOLERANCES = (1e-4, 1e-7)


class AccuracyError(RuntimeError):
    """A study or an accuracy request could not be carried out."""


# --------------------------------------------------------------------------- one run


@dataclass
class Config:
    scheme: str
    points: int
    tolerance: Optional[float] = None

    def label(self) -> str:
        tol = "" if self.tolerance is None else f", tolerance {self.tolerance:g}"
        return f"{self.scheme} N={self.points}{tol}"


@dataclass
class Run:
    """A finished run and how to read its final curvature."""

    config: Config
    built: object
    result: object
    wall_seconds: float
    cpu_seconds: float = float("nan")  # CPU time of this process over the run (all its threads)

    @property
    def ok(self) -> bool:
        return self.result.status in ("completed", "stopped") and self.result.final is not None

    @property
    def steps(self) -> int:
        return int(self.result.state.steps)

    @property
    def rhs_evaluations(self) -> int:
        return int(self.built.stepper.counters()["rhs_evaluations"])

    def grid(self) -> np.ndarray:
        """x = s / s_N of the points its error is measured on (the scheme's ``error_grid``)."""
        return self.built.stepper.error_grid()

    def curvature(self, x: np.ndarray) -> np.ndarray:
        """Final kappa_s at x = s / s_N."""
        x = np.asarray(x, dtype=float)
        return self.built.stepper.curvature_at(x * self.result.state.growth_length)

    def error_against(self, other: "Run") -> float:
        x = self.grid()
        ref = other.curvature(x)
        return float(np.sqrt(np.mean((self.curvature(x) - ref) ** 2)) / abs(ref[0]))

    def error_vs_analytic(self) -> Optional[float]:
        ref = self.built.reference
        if ref is None:
            return None
        x = self.grid()
        s = x * ref.growth_length
        return float(np.sqrt(np.mean((self.curvature(x) - ref.curvature_at(s)) ** 2)) / ref.kappa_s[0])


def load_configured(path, overrides: Sequence[str], config: Config, t_end: Optional[float] = None,
                    rules: bool = True):
    """The scenario at ``path`` with ``overrides``, its numerics replaced by ``config``."""
    from ..common.errors import ScenarioError
    from ..scenario.load import apply_overrides, parse_scenario, read_scenario_data, tomllib

    path = Path(path)
    try:
        data = read_scenario_data(path)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(path, "", f"cannot read the scenario: {exc}") from None
    data = apply_overrides(data, list(overrides), path)
    from ..extensions.schemes import foreign_options

    num = dict(data.get("numerics", {}) or {})
    for key in ("tolerance", "accuracy", "scheme", "points", *foreign_options(config.scheme)):
        num.pop(key, None)
    num["scheme"] = config.scheme
    num["points"] = int(config.points)
    if config.tolerance is not None:
        num["tolerance"] = float(config.tolerance)
    data["numerics"] = num
    stop = dict(data.get("stop", {}) or {})
    if t_end is not None:
        stop["t_end"] = float(t_end)
    if not rules:
        stop["rules"] = []
    data["stop"] = stop
    from ..scenario.load import load_scenario_plugins

    load_scenario_plugins(data, path)
    return parse_scenario(data, path)


def run_config(path, overrides: Sequence[str], config: Config, t_end: Optional[float] = None, rules: bool = True,
               callbacks: tuple = ()) -> Run:
    """Build and run one configuration; wall_seconds and cpu_seconds are the stepping loop's."""
    from ..running.loop import simulate
    from ..scenario.build import build

    built = build(load_configured(path, overrides, config, t_end, rules))
    t0, c0 = _time.perf_counter(), _time.process_time()
    result = simulate(built, callbacks=callbacks)
    wall, cpu = _time.perf_counter() - t0, _time.process_time() - c0
    return Run(config=config, built=built, result=result, wall_seconds=wall, cpu_seconds=cpu)


# --------------------------------------------------------------------------- orders


def _scheme_rows(rows: list[dict], scheme: str) -> list[dict]:
    return [r for r in rows if r["scheme"] == scheme and _finite(r["error"])]


def paper_orders(rows: list[dict], scheme: str) -> list[tuple[int, int, float]]:
    """p = log(e1/e2) / log((N2-1)/(N1-1)) for successive points of the algebraic ``scheme``."""
    pts = sorted((r["points"], r["error"]) for r in _scheme_rows(rows, scheme))
    return [(a, b, math.log(ea / eb) / math.log((b - 1) / (a - 1))) for (a, ea), (b, eb) in zip(pts, pts[1:])
            if ea > 0 and eb > 0]


def spectral_rates(rows: list[dict], scheme: str) -> list[tuple[int, int, float]]:
    """Decay per added point, ln(e1/e2)/(N2-N1), at the tightest tolerance (exponential convergence)."""
    sp = _scheme_rows(rows, scheme)
    if not sp:
        return []
    tol = min(r["tolerance"] for r in sp)
    pts = sorted((r["points"], r["error"]) for r in sp if r["tolerance"] == tol)
    return [(a, b, math.log(ea / eb) / (b - a)) for (a, ea), (b, eb) in zip(pts, pts[1:]) if ea > 0 and eb > 0]


def tolerance_orders(rows: list[dict], scheme: str) -> list[tuple[float, float, float]]:
    """q = log(e1/e2)/log(tol1/tol2) at the largest N (the time integration's error vs tolerance)."""
    sp = [r for r in _scheme_rows(rows, scheme) if r["tolerance"] is not None]
    if not sp:
        return []
    n = max(r["points"] for r in sp)
    pts = sorted(((r["tolerance"], r["error"]) for r in sp if r["points"] == n), reverse=True)
    return [(a, b, math.log(ea / eb) / math.log(a / b)) for (a, ea), (b, eb) in zip(pts, pts[1:]) if ea > 0 and eb > 0]


def _scheme(name: str):
    from ..extensions.schemes import SCHEMES

    return SCHEMES[name]


def _preferred() -> str:
    from ..extensions.schemes import preferred_scheme

    return preferred_scheme()


def _algebraic(name: str) -> bool:
    """Whether scheme ``name`` converges algebraically (error ~ spacing^order) rather than spectrally."""
    from ..core.scheme import ALGEBRAIC

    return _scheme(name).convergence == ALGEBRAIC


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def pareto(rows: list[dict], scheme: str) -> list[dict]:
    """The runs of ``scheme`` that no other run beats in both error and CPU time."""
    pts = sorted((r for r in rows if r["scheme"] == scheme and _finite(r["error"])), key=lambda r: r[COST])
    front, best = [], np.inf
    for r in pts:
        if r["error"] < best:
            front.append(r)
            best = r["error"]
    return front


def verdict(rows: list[dict], target: float) -> str:
    """One line a user can act on: which scheme and resolution reach ``target`` fastest."""
    options = []
    for scheme in sorted({r["scheme"] for r in rows}, key=_algebraic):
        good = [r for r in rows if r["scheme"] == scheme and _finite(r["error"]) and r["error"] <= target]
        if good:
            best = min(good, key=lambda r: r[COST])
            options.append((best[COST], scheme, best, False))
    paper_line = _extrapolated(rows, target, {o[1] for o in options})
    if not options:
        return f"no run of the study reached {target:g}{paper_line}: add finer points to the ladder"
    options.sort(key=lambda o: o[0])
    wall, scheme, best, _ = options[0]
    tol = f", tolerance {best['tolerance']:g}" if best["tolerance"] is not None else ""
    text = f"for {target:g} use scheme {scheme} at N = {best['points']}{tol}, about {_duration(wall)} of CPU"
    others = [o for o in options[1:]]
    if others:
        w2, s2, b2, _ = others[0]
        text += f" ({s2} needs N = {b2['points']}, about {_duration(w2)}: {w2 / max(wall, 1e-12):.0f}x longer)"
    return text + paper_line


def _extrapolated(rows: list[dict], target: float, reached: set) -> str:
    """What the algebraic schemes that did not reach ``target`` would need, extrapolated ("" if none)."""
    text = ""
    for scheme in dict.fromkeys(r["scheme"] for r in rows):
        if not _algebraic(scheme) or scheme in reached:
            continue
        est = extrapolate_paper(sorted(_scheme_rows(rows, scheme), key=lambda r: r["points"]), target)
        if est is not None:
            n, wall = est
            text += f"; the {scheme} scheme would need N = {n} (extrapolated), about {_duration(wall)} of CPU"
    return text


def extrapolate_paper(paper: list[dict], target: float) -> Optional[tuple[int, float]]:
    """N and CPU time for the paper scheme to reach ``target``, from its ladder (error ~ (N-1)^-p,
    CPU ~ (N-1)^q fitted to the measured points)."""
    pts = [r for r in paper if r["error"] > 0 and r[COST] > 0]
    if len(pts) < 2:
        return None
    a, b = pts[-2], pts[-1]
    la, lb = math.log(a["points"] - 1), math.log(b["points"] - 1)
    p = (math.log(a["error"]) - math.log(b["error"])) / (lb - la)
    q = (math.log(b[COST]) - math.log(a[COST])) / (lb - la)
    if not p > 0.5:
        return None
    n1 = (b["points"] - 1) * (b["error"] / target) ** (1.0 / p)
    wall = b[COST] * (n1 / (b["points"] - 1)) ** max(q, 0.0)
    return int(math.ceil(n1)) + 1, float(wall)


def points_for(points: int, error: float, target: float, order: float) -> int:
    """The points at which an algebraic scheme's ``error`` at ``points`` falls to ``target`` at
    ``order``: N - 1 scaled by (error / target)^(1/order)."""
    return 1 + math.ceil((points - 1) * (error / target) ** (1.0 / order))


def _duration(seconds: float) -> str:
    """A duration for a line of text: ms, s, min, h, then days and years (a suggestion out of reach)."""
    if seconds < 1.0:
        return f"{1e3 * seconds:.0f} ms"
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    if seconds < 2 * 3.15e7:
        return f"{seconds / 86400:.0f} days"
    return f"{seconds / 3.15e7:.2g} years"


# --------------------------------------------------------------------------- the study


@dataclass
class Study:
    rows: list
    reference: dict
    target: float
    lines: list = field(default_factory=list)


def study_configs(paper_points: Optional[Sequence[int]] = None, spectral_points: Optional[Sequence[int]] = None,
                  tolerances: Optional[Sequence[float]] = None, quick: bool = False,
                  schemes: Optional[Sequence[str]] = None) -> list:
    """The runs of a study: every scheme's declared ladder (``Scheme.ladder``; the quick one with
    ``quick``), in registry order, for the registered schemes that declare one (or ``schemes``).
    ``paper_points`` replaces the points of the algebraically converging schemes' ladders,
    ``spectral_points`` and ``tolerances`` those of the spectrally converging ones."""
    from ..extensions.schemes import SCHEMES

    names = list(schemes) if schemes is not None else [n for n, cls in SCHEMES.items() if cls.ladder is not None]
    configs = []
    for name in names:
        cls = SCHEMES[name]
        if cls.ladder is None:
            raise AccuracyError(f"scheme '{name}' declares no work-precision ladder")
        given = (paper_points, None) if _algebraic(name) else (spectral_points, tolerances)
        pts, tols = (None if v is None else tuple(v) for v in given)
        configs += [Config(name, n, tol) for n, tol in cls.ladder.configs(quick, pts, tols)]
    return configs


def reference_scheme() -> str:
    """The scheme whose converged run is the reference where there is no analytic one: the first
    of ``auto``'s preference (then of the registry) that declares ``reference_runs``."""
    from ..extensions.schemes import SCHEMES, auto_preference

    for name in [*auto_preference(), *SCHEMES]:
        if SCHEMES[name].reference_runs is not None:
            return name
    raise AccuracyError("no registered scheme declares a reference run")


def _reference(path, overrides, t_end, log) -> tuple[dict, Optional[Run], float]:
    """What the study's errors are measured against: (the reference's record, its run or None for
    the analytic steady state, the end time of every run)."""
    from ..extensions.schemes import SCHEMES
    from ..scenario.build import build
    from ..common.units import nondimensional_note, with_unit

    name = reference_scheme()
    (points, tol), (check_points, check_tol) = SCHEMES[name].reference_runs
    base = load_configured(path, overrides, Config(name, check_points, check_tol), t_end, rules=False)
    t_final = base.stop.t_end
    reference: dict = {"t_end": t_final, "time_unit": base.unit("time"),
                       "units": {k: base.unit(k) for k in ("length", "stress", "time", "speed")}}
    if build(base).reference is not None:
        reference.update(kind="analytic", description="the analytic steady state of the scenario (Eq. 13)")
        return reference, None, t_final
    log(f"reference: {name} N={points}, tolerance {tol:g}, to t = {with_unit(t_final, 'time', base.units)}"
        f"{nondimensional_note(base.units)} ...")
    ref_run = run_config(path, overrides, Config(name, points, tol), t_end, rules=False)
    if not ref_run.ok:
        raise AccuracyError(f"the reference run failed: {ref_run.result.stop_reason}")
    check = run_config(path, overrides, Config(name, check_points, check_tol), t_end, rules=False)
    self_error = check.error_against(ref_run) if check.ok else None
    what = f"a converged {name} run"
    reference.update(kind="reference run", scheme=name, points=points, tolerance=tol,
                     wall_seconds=ref_run.wall_seconds, steps=ref_run.steps,
                     check=f"{name} N={check_points}, tolerance {check_tol:g}", difference_from_check=self_error,
                     description=f"{what} (N = {points}, tolerance {tol:g}); it differs from one at N = "
                                 f"{check_points}, tolerance {check_tol:g} by {self_error:.2g}"
                                 if self_error is not None else what)
    log(f"  reference took {ref_run.wall_seconds:.2f} s; check difference {self_error:.2g}"
        if self_error is not None else "  reference done")
    return reference, ref_run, t_final


def study(path, overrides: Sequence[str] = (), paper_points: Optional[Sequence[int]] = None,
          spectral_points: Optional[Sequence[int]] = None, tolerances: Optional[Sequence[float]] = None,
          t_end: Optional[float] = None, target: float = 1e-4, log: Callable[[str], None] = print,
          quick: bool = False, schemes: Optional[Sequence[str]] = None) -> Study:
    """Run the ladders (``study_configs``) and measure each run's error (see the module docstring)."""
    from ..extensions.schemes import SCHEMES

    configs = study_configs(paper_points, spectral_points, tolerances, quick, schemes)
    reference, ref_run, t_final = _reference(path, overrides, t_end, log)
    warmed = set()
    for cfg in configs:  # warm-up: the first run of a process pays for imports and caches
        if SCHEMES[cfg.scheme].error_controlled and cfg.scheme not in warmed:
            warmed.add(cfg.scheme)
            run_config(path, overrides, cfg, 0.01 * t_final, rules=False)
    rows = []
    for cfg in configs:
        run = run_config(path, overrides, cfg, t_end, rules=False)
        if run.ok:
            err = run.error_vs_analytic() if ref_run is None else run.error_against(ref_run)
        else:
            err = None
        rows.append({"scheme": cfg.scheme, "points": cfg.points, "tolerance": cfg.tolerance, "error": err,
                     "wall_seconds": run.wall_seconds, "cpu_seconds": run.cpu_seconds, "steps": run.steps,
                     "rhs_evaluations": run.rhs_evaluations, "t_end": run.result.state.time,
                     "status": run.result.status, "tip_speed": run.result.tip_speed,
                     "error_basis": reference["kind"]})
        e = "failed: " + run.result.stop_reason if err is None else f"error {err:.3e}"
        log(f"  {cfg.label():34s} {e:18s} {run.wall_seconds:8.3f} s wall {run.cpu_seconds:8.3f} s CPU  "
            f"{run.steps:7d} steps")
    return Study(rows=rows, reference=reference, target=target)


def report_lines(st: Study) -> list[str]:
    """Observed orders and the verdict, as printed by ``tipcli accuracy``."""
    lines = []
    for scheme in dict.fromkeys(r["scheme"] for r in st.rows):
        if _algebraic(scheme):
            po = paper_orders(st.rows, scheme)
            if po:
                lines.append(f"{scheme} scheme, observed order p = log(e1/e2)/log((N2-1)/(N1-1)) (nominal "
                             f"{_scheme(scheme).order:g}): " + ", ".join(f"{a}->{b}: {p:.2f}" for a, b, p in po))
            continue
        sr = spectral_rates(st.rows, scheme)
        if sr:
            lines.append(f"{scheme} scheme, error decay per added point ln(e1/e2)/(N2-N1) at its tightest tolerance "
                         "(nominal: exponential, i.e. a positive rate until the tolerance floor): "
                         + ", ".join(f"{a}->{b}: {r:.2f}" for a, b, r in sr))
        to = tolerance_orders(st.rows, scheme)
        if to:
            lines.append(f"{scheme} scheme, error vs tolerance q = log(e1/e2)/log(tol1/tol2) at its largest N "
                         "(nominal 1 while the time error dominates): "
                         + ", ".join(f"{a:g}->{b:g}: {q:.2f}" for a, b, q in to))
    lines.append("verdict: " + verdict(st.rows, st.target))
    return lines


def write_study(st: Study, out, scenario_name: str) -> list[Path]:
    """accuracy.csv, accuracy.png and accuracy.json (the reference and the report) in ``out``
    (a claimed OutputFolder or a path); returns the files written."""
    import csv

    from ..output.columns import accuracy_units, headers
    from ..output.plots import draw_figures
    from ..output.writer import write_folder, write_json
    from ..extensions.provenance import provenance
    from ..common.units import Units

    units = accuracy_units(Units.of(st.reference["units"]))  # the scenario's (``_reference``)

    def cell(v):
        if v is None:
            return ""
        if isinstance(v, str):
            return v
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            return str(int(v))
        v = float(v)
        return f"{v:.6g}" if math.isfinite(v) else ""

    def fill(stage: Path) -> list:
        with (stage / "accuracy.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(headers(COLUMNS, units))  # name [unit] (output/columns.py)
            for r in st.rows:
                w.writerow([cell(r[c]) for c in COLUMNS])
        write_json(stage / "accuracy.json", {"reference": st.reference, "target": st.target,
                                             "report": report_lines(st), "rows": st.rows,
                                             "columns": {"accuracy.csv": units}, "provenance": provenance()})
        return draw_figures((("accuracy.png", lambda path: plot_study(st, path, scenario_name)),), stage)

    folder = write_folder(out, "accuracy", fill)
    return [folder.path / name for name in ("accuracy.csv", "accuracy.png", "accuracy.json")
            if (folder.path / name).exists()]


# Colours of the schemes in the study's figure, in the order they appear (the built-in ones first).
SCHEME_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def plot_study(st: Study, path: Path, scenario_name: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for scheme, color in zip(dict.fromkeys(r["scheme"] for r in st.rows), SCHEME_COLORS * 4):
        (_plot_ladder if _algebraic(scheme) else _plot_cloud)(ax, st.rows, scheme, color)
    ax.axhline(st.target, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("CPU time of the run (s)")
    ax.set_ylabel("relative rms curvature error")
    basis = "analytic steady state" if st.reference.get("kind") == "analytic" else "converged reference run"
    from ..output.plots import literal

    unit = st.reference.get("time_unit") or ""
    ax.set_title(f"{literal(scenario_name)}: error vs cost at t = {st.reference['t_end']:g}"
                 f"{' ' + unit if unit and unit != '1' else ''} (vs {basis})", fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(frameon=False, fontsize=8, loc="best")
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def _label(scheme: str) -> str:
    what = _scheme(scheme).description
    return f"{scheme} ({what})" if what else scheme


def _plot_ladder(ax, rows: list, scheme: str, color: str) -> None:
    """An algebraic scheme's ladder: one line through its points."""
    pts = sorted(_scheme_rows(rows, scheme), key=lambda r: r["points"])
    if not pts:
        return
    ax.loglog([r[COST] for r in pts], [r["error"] for r in pts], "o-", color=color, label=f"{_label(scheme)}, N points")
    for r in pts:
        ax.annotate(f"N={r['points']}", (r[COST], r["error"]), textcoords="offset points",
                    xytext=(4, 4), fontsize=7, color=color)


def _plot_cloud(ax, rows: list, scheme: str, color: str) -> None:
    """A scheme of points and tolerances: every run, and the best ones as a line."""
    pts = _scheme_rows(rows, scheme)
    if not pts:
        return
    ax.loglog([r[COST] for r in pts], [r["error"] for r in pts], ".", color=color,
              alpha=0.35, label=f"{scheme}, every (N, tolerance)")
    front = pareto(rows, scheme)
    ax.loglog([r[COST] for r in front], [r["error"] for r in front], "s-", color=color,
              label=f"{_label(scheme)}, best (N, tolerance)")
    for r in front:
        tol = "" if r["tolerance"] is None else f", {r['tolerance']:.0e}"
        ax.annotate(f"{r['points']}{tol}", (r[COST], r["error"]), textcoords="offset points", xytext=(4, -9),
                    fontsize=7, color=color)


# --------------------------------------------------------------------------- accuracy as a request


PAPER_FLOOR_CONSTANT = 0.5  # Fig. 7: error ~ 0.4-0.5 / (N - 1)^2 (docs/performance.md)
SPECTRAL_START = 17


def plan(scheme: str, target: float) -> Config:
    """A first resolution for ``target``; the run then checks it (see run_to_accuracy)."""
    if _algebraic(scheme):
        n = int(math.ceil(1 + math.sqrt(PAPER_FLOOR_CONSTANT / target)))
        return Config(scheme, max(n, 11))
    return Config(scheme, SPECTRAL_START, _spectral_tolerance(target))


def _spectral_tolerance(target: float) -> float:
    return _round(min(max(target / 10.0, 1e-11), 1e-3))


def _round(v: float) -> float:
    return float(f"{v:.3g}")


def _coarser(cfg: Config) -> Config:
    if _algebraic(cfg.scheme):
        return Config(cfg.scheme, max(_scheme(cfg.scheme).coarser(cfg.points)[0], 9))
    return Config(cfg.scheme, max(cfg.points - 4, 9), _round(min(4.0 * cfg.tolerance, 1e-2)))


SPECTRAL_RUNG = 8  # the spectral scheme's usual step in points from one try to the next
OUTLINE_JUMP_ORDER = 1.0  # the spectral scheme's order taken where the initial curvature jumps


def _finer(cfg: Config, estimate: float, target: float, earlier: Sequence = ()) -> Config:
    """The next try after ``cfg`` missed ``target`` with ``estimate``; ``earlier``: the (points,
    estimate) of the tries before it."""
    if _algebraic(cfg.scheme):
        ratio = max(math.sqrt(max(estimate / target, 1.0)) * 1.1, 1.5)
        return Config(cfg.scheme, min(int(math.ceil(1 + (cfg.points - 1) * ratio)), 2001))
    return Config(cfg.scheme, _spectral_points(cfg.points, estimate, target, earlier),
                  _round(max(cfg.tolerance / 10.0, 1e-12)))


def _earlier(attempts: list) -> list:
    """(points, estimated error) of each try before the last of ``attempts``."""
    return [(a["points"], a["estimated_error"]) for a in attempts[:-1]]


def _spectral_points(points: int, estimate: float, target: float, earlier: Sequence) -> int:
    """The spectral scheme's next rung: 8 points more, or, where the last two tries show how the
    error falls, the points at which it would reach ``target`` (with a margin of 1.1), the larger
    of an exponential and an algebraic fall (spectral elements converge algebraically where a
    kink moves with the wall: docs/model.md section 14), at most twice the points."""
    step = points + SPECTRAL_RUNG
    seen = [(n, e) for n, e in earlier if e is not None and 0 < n < points and e > 0]
    if not seen or not 0.0 < estimate < seen[-1][1] or estimate <= target:
        return min(step, SPECTRAL_VERIFIED_POINTS)
    n0, e0 = seen[-1]
    fall = math.log(e0 / estimate)
    miss = math.log(estimate / target)
    exponential = points + miss * (points - n0) / fall
    algebraic = points * math.exp(miss * math.log(points / n0) / fall)
    want = int(math.ceil(1.1 * max(exponential, algebraic)))
    return int(min(max(step, want), 2 * points, SPECTRAL_VERIFIED_POINTS))


def paper_order(main: Run, coarse: Run, coarser: Optional[Run] = None, places: Sequence = (),
                diff: Optional[float] = None) -> tuple[float, Optional[float], str]:
    """The order an algebraic scheme's Richardson estimate takes, as (order, the order observed
    from the three runs or None, what caps it): the observed one, at least 1/2 and at most the
    nominal 2, or JUMP_ORDER where ``places`` hold a yield front. ``diff``: main's difference from
    coarse, when known."""
    diff = main.error_against(coarse) if diff is None else diff
    cap, capped_by = PAPER_NOMINAL_ORDER, "at most the nominal 2"
    yields = [p for p in places if p.cause in YIELD_CAUSES]
    front = next((p for p in yields if p.cause == YIELD_JUMP), yields[0] if yields else None)
    if front is not None:
        across = " across the wall's resting gap" if front.cause == YIELD_JUMP else f" at the {front.cause}"
        cap, capped_by = JUMP_ORDER, (f"at most {JUMP_ORDER:g}: kappa_s jumps{across} at s = "
                                      f"{front.s:.4g}, t = {front.t:.4g}, and a jump converges at order 1/2 "
                                      f"in the rms")
        if front.cause == YIELD_JUMP:  # measured: benchmarks/bench_jump_estimate.py
            capped_by += ("; across a jump it is an upper bound (on the yield band 1 to 19 times the error at "
                          "the run's points, which varies with where they fall about the jump)")
    order, observed = cap, None
    if coarser is not None and diff > 0:
        d2 = coarse.error_against(coarser)
        r2 = (coarse.config.points - 1) / (coarser.config.points - 1)
        if d2 > 0:
            observed = math.log(d2 / diff) / math.log(r2)
            order = min(max(observed, 0.5), cap)
    return order, observed, capped_by


def estimate_error(main: Run, coarse: Run, coarser: Optional[Run] = None,
                   places: Sequence = ()) -> tuple[float, str]:
    """(estimate, how) of ``estimate_with_order``."""
    est, how, _ = estimate_with_order(main, coarse, coarser, places)
    return est, how


def estimate_with_order(main: Run, coarse: Run, coarser: Optional[Run] = None,
                        places: Sequence = (), checks: Sequence = ()) -> tuple[float, str, Optional[tuple]]:
    """The main run's error from coarser runs at the same final time, as (estimate, how, the
    algebraic scheme's (order, observed order) of ``paper_order``; for a spectral one those of
    ``algebraic_bound`` where that is the estimate, else None).

    Paper scheme: Richardson extrapolation from the run at half the intervals, with the order
    observed against a run at a quarter of them (``coarser``), at most the nominal 2 (2 when
    there is no third run), and at most JUMP_ORDER where ``places`` (the main run's places where
    the solution is not smooth, ``core.nonsmooth``) hold a yield front. Spectral scheme: the
    difference from the coarser run itself, and at least the Richardson bound of ``checks`` (the
    runs of ``algebraic_configs``: ``algebraic_bound``) where they are given; where the initial
    outline's curvature jumps, Richardson at OUTLINE_JUMP_ORDER from it."""
    diff = main.error_against(coarse)
    if _algebraic(main.config.scheme):
        r = (main.config.points - 1) / (coarse.config.points - 1)
        order, observed, capped_by = paper_order(main, coarse, coarser, places, diff)
        est = diff / (r ** order - 1.0)
        seen = "nominal" if observed is None else f"observed {observed:.2f}"
        how = (f"Richardson estimate from the runs at N = {coarse.config.points}"
               + (f" and {coarser.config.points}" if coarser is not None else "")
               + f" (same final time): difference {diff:.3g} / ({r:.3g}^p - 1) with p = {order:.2f} ({seen}, "
                 f"{capped_by})")
        return float(est), how, (order, observed)
    elif any(p.cause == OUTLINE_JUMP for p in places):
        # measured (a hemisphere's zone onto its cylinder): about first order, not spectrally
        r = (main.config.points - 1) / (coarse.config.points - 1)
        jump = next(p for p in places if p.cause == OUTLINE_JUMP)
        est = diff / (r ** OUTLINE_JUMP_ORDER - 1.0)
        how = (f"Richardson estimate from the run at N = {coarse.config.points} (tolerance "
               f"{coarse.config.tolerance:g}, same final time): difference {diff:.3g} / ({r:.3g}^p - 1) with "
               f"p = {OUTLINE_JUMP_ORDER:g}, since "
               f"the {jump.describe()} makes the spectral scheme converge algebraically")
    else:
        tail = main.built.stepper.error_estimate()
        est = diff if tail is None or not math.isfinite(tail) else max(diff, tail)
        how = (f"the larger of the difference from a coarser run (N = {coarse.config.points}, tolerance "
               f"{coarse.config.tolerance:g}) at the same final time, {diff:.3g} (an upper estimate, since the "
               f"spectral scheme converges faster than geometrically in N and about linearly in the tolerance)"
               + ("" if tail is None else f", and the truncation error its own coefficient tail gives, {tail:.3g}"))
        if len(checks) == 2:
            bound, why, orders = algebraic_bound(main, *checks)
            if bound is not None and bound > est:
                return bound, f"{why}, which is larger than {how}", orders
    return float(est), how, None


# The spectral scheme's check for algebraic convergence (a neck or an edge of the flow that its
# basis resolves slowly): two runs at about N / ALGEBRAIC_STEP and N / ALGEBRAIC_STEP^2 points. The
# difference from a run at N - 4 is an upper estimate only where the scheme converges faster than
# geometrically; where it converges as N^-p, it is about 4p/N of the error (phycomyces.toml: 0.12
# of it at 41 points, 0.05 at 161; docs/model.md section 13).
ALGEBRAIC_STEP = math.sqrt(2.0)
ALGEBRAIC_LEAST_ORDER = 0.5
# Below this observed order the check's runs are taken as too coarse to show the order, and a run
# at 2N - 1 is asked for: on phycomyces.toml the order observed is 0.29, 0.88, 1.58 at 41, 81, 161
# points, where the errors fall at about 2.7 from 161 to 241 points; a suggestion at 1.58 asked
# for 2700 points where about 400 meet 1e-3.
ALGEBRAIC_SEEN = 2.0


def _same_parity(points: float, like: int) -> int:
    k = int(round(points))
    return k if k % 2 == like % 2 else k + 1


def algebraic_configs(cfg: Config) -> list:
    """The two runs of the algebraic check for a spectral ``cfg`` (at the coarser run's tolerance),
    or [] for an algebraic scheme, or where the coarser of them would have fewer than 9 points."""
    if _algebraic(cfg.scheme) or cfg.tolerance is None:
        return []
    tol = _coarser(cfg).tolerance
    mid = _same_parity(cfg.points / ALGEBRAIC_STEP, cfg.points)
    low = _same_parity(mid / ALGEBRAIC_STEP, cfg.points)
    if low < 9 or mid >= cfg.points - 4:
        return []
    return [Config(cfg.scheme, mid, tol), Config(cfg.scheme, low, tol)]


def _power_order(ratio: float, n: int, m: int, m2: int) -> Optional[float]:
    """The p at which errors C k^-p give |u_m - u_m2| / |u_n - u_m| = ``ratio`` (bisection; the
    ratio rises with p from log(m / m2) / log(n / m)), or None where ``ratio`` is at or below that."""
    def f(p: float) -> float:
        return (m2 ** -p - m ** -p) / (m ** -p - n ** -p)

    lo, hi = 1e-6, 60.0
    if not ratio > f(lo):
        return None
    if ratio >= f(hi):
        return hi
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < ratio else (lo, mid)
    return 0.5 * (lo + hi)


def algebraic_bound(main: Run, mid: Run, low: Run) -> tuple[Optional[float], str, Optional[tuple]]:
    """The main run's error were its scheme converging algebraically, as (bound, how, (order, the
    order observed or None)): Richardson from the run at ``mid`` points, at the order for which
    errors C N^-p give the two differences' ratio (``_power_order``, against ``low``; at least
    ALGEBRAIC_LEAST_ORDER). None where main and mid differ by no more than their time
    integration's share (TOLERANCE_FACTOR x mid's tolerance): the difference says nothing of the
    points then. Where the scheme converges geometrically the bound is above the error too (2.6 to
    4.6 times it for errors falling 0.9 to 0.7 times a point), and above the difference from N - 4."""
    d_mid = main.error_against(mid)
    if not d_mid > TOLERANCE_FACTOR * (mid.config.tolerance or 0.0):
        return None, "", None
    d_low = mid.error_against(low)
    n, m, m2 = main.config.points, mid.config.points, low.config.points
    observed = _power_order(d_low / d_mid, n, m, m2)
    order = ALGEBRAIC_LEAST_ORDER if observed is None else max(observed, ALGEBRAIC_LEAST_ORDER)
    bound = d_mid / ((n / m) ** order - 1.0)
    seen = "none observed" if observed is None else f"observed {observed:.2f}"
    return float(bound), (f"Richardson estimate from the runs at N = {m} and {m2}, for a spectral scheme that "
                          f"converges algebraically here: difference {d_mid:.3g} / (({n}/{m})^p - 1) with "
                          f"p = {order:.2f} ({seen}, at least {ALGEBRAIC_LEAST_ORDER:g})"), (order, observed)


# The smallest error a spectral run is asked for. The finest tolerance a request gives the time
# integrator is 1e-12 (_finer), and the estimate is the difference of two runs: below 1e-11 that
# difference is round-off of the steps rather than an error (Fig. 7: 7.6e-12 between 25 and 33
# points at 1e-11 and 1e-12; docs/performance.md).
SPECTRAL_FLOOR = 1e-11


def reachable(scheme: str, target: float) -> Optional[str]:
    """Why ``target`` is out of reach of ``scheme`` (None when it is not): the paper scheme would
    need more points than it takes, the spectral one a tolerance below its floor."""
    cls = _scheme(scheme)
    if _algebraic(scheme):
        need = plan(scheme, target).points
        limit = min(cls.max_points or 2001, 2001)
        if need > limit:
            fast = _preferred()
            return (f"the {scheme} scheme would need about N = {need} points for {target:g} (error ~ "
                    f"{PAPER_FLOOR_CONSTANT:g} / (N - 1)^2), more than the {limit} it takes; use the {fast} "
                    f"scheme (--set numerics.scheme={fast}) or ask for at least "
                    f"{PAPER_FLOOR_CONSTANT / (limit - 1) ** 2:.2g}")
        return None
    if target < SPECTRAL_FLOOR:
        return (f"{target:g} is below what the {scheme} scheme resolves ({SPECTRAL_FLOOR:g}: its finest time "
                f"tolerance is 1e-12, and runs that close differ by round-off); ask for at least "
                f"{SPECTRAL_FLOOR:g}")
    return None


def run_to_accuracy(path, overrides: Sequence[str], target: float, scheme: str, callbacks: tuple = (),
                    log: Callable[[str], None] = print, max_attempts: int = 4, fallback: str = "") -> Run:
    """Run ``scheme`` at a resolution that reaches ``target``; the returned Run's result carries
    ``accuracy`` (written to summary.json): the request, what ran, the estimate for that run and
    how it was made, every try, and whether the target was met (with a suggestion if not).
    ``fallback``: the scheme the tries go on with where one stops at a limit of ``scheme``'s own
    discretisation (``NumericalInstability.scheme_limit``; ``auto``'s choice), or "".

    An unreachable target raises AccuracyError before anything runs."""
    why = reachable(scheme, target)
    if why is not None:
        raise AccuracyError(f"accuracy {target:g} cannot be reached: {why}")
    cfg = plan(scheme, target)
    if _algebraic(cfg.scheme) and cfg.points > 81:
        fast = _preferred()
        log(f"note: the {cfg.scheme} scheme needs about N = {cfg.points} points for {target:g}, and its cost grows "
            f"like N^3: expect minutes to hours; the {fast} scheme (--set numerics.scheme={fast}) gets there in "
            f"about a second")
    coarse: Optional[Run] = None
    attempts: list = []
    order: Optional[float] = None
    for attempt in range(1, max_attempts + 1):
        log(f"accuracy {target:g}: try {attempt} with {cfg.label()}")
        main = run_config(path, overrides, cfg, callbacks=callbacks)
        if not main.ok:
            est, how = None, f"the run {main.result.status}: {main.result.stop_reason}"
            attempts.append(_attempt(attempt, main, None, how))
            limit = (main.result.diagnosis or {}).get("scheme_limit")
            if (limit and fallback and cfg.scheme != fallback and attempt < max_attempts
                    and reachable(fallback, target) is None):
                log(f"  the {cfg.scheme} scheme stopped at a limit of its own discretisation ({limit}): the "
                    f"{fallback} scheme from here")
                coarse, cfg = None, plan(fallback, target)
                continue
            break
        coarse, coarser = _check_runs(path, overrides, main, coarse)
        places = run_places(main.built)
        checks = _checks(lambda c, t: run_config(path, overrides, c, t_end=t, rules=False), main, places)
        est, how, orders = estimate_with_order(main, coarse, coarser, places, checks)
        order = None if orders is None or not _algebraic(cfg.scheme) else orders[0]
        attempts.append(_attempt(attempt, main, est, how))
        log(f"  estimated error {est:.3g} ({'meets' if est <= target else 'misses'} {target:g}), "
            f"{main.wall_seconds:.2f} s")
        if est <= target or attempt == max_attempts:
            break
        nxt = _finer(cfg, est, target, _earlier(attempts))
        if nxt == cfg:  # nothing finer to try
            break
        coarse, cfg = main, nxt
    main.result.accuracy = _request_record(target, main, est, how, attempts, order)
    return main


def _check_runs(path, overrides, main: Run, coarse: Optional[Run]) -> tuple[Run, Optional[Run]]:
    """The coarser runs that estimate ``main``'s error, to its final time: an algebraic scheme's at
    half and a quarter of the intervals (a safe Richardson ratio; the quarter None when it cannot
    be made), a spectral one's one rung down (``coarse``, the previous try, when it ended at the
    same time). AccuracyError when the coarser run fails."""
    cfg, t_final = main.config, main.result.state.time
    coarser = None
    if _algebraic(cfg.scheme):
        coarse = run_config(path, overrides, _coarser(cfg), t_end=t_final, rules=False)
        quarter = _coarser(coarse.config)
        if quarter.points < coarse.config.points and quarter.points >= 6 and coarse.ok:
            coarser = run_config(path, overrides, quarter, t_end=t_final, rules=False)
            coarser = coarser if coarser.ok else None
    elif (coarse is None or abs(coarse.result.state.time - t_final) > 1e-9 * max(1.0, t_final)
          or coarse.config.points < cfg.points - SPECTRAL_RUNG):  # after a longer jump: a run close by
        coarse = run_config(path, overrides, _coarser(cfg), t_end=t_final, rules=False)
    if not coarse.ok:
        raise AccuracyError(f"the coarser check run ({coarse.config.label()}) failed: {coarse.result.stop_reason}")
    return coarse, coarser


def _attempt(attempt: int, main: Run, est: Optional[float], how: str) -> dict:
    """One try of ``run_to_accuracy``, for its record."""
    cfg = main.config
    out = {"try": attempt, "config": cfg.label(), "scheme": cfg.scheme, "points": cfg.points,
           "tolerance": cfg.tolerance, "status": main.result.status, "estimated_error": est}
    if est is None:
        return {**out, "wall_seconds": main.wall_seconds, "cpu_seconds": main.cpu_seconds}
    return {**out, "estimated_by": how, "wall_seconds": main.wall_seconds, "cpu_seconds": main.cpu_seconds,
            "scheme_metrics": main.built.stepper.metrics(), "notes": main.built.stepper.notes()}


def _request_record(target: float, main: Run, est: Optional[float], how: str, attempts: list,
                    order: Optional[float] = None) -> dict:
    """``accuracy`` of summary.json: the request, the run whose files are written, its estimate.
    ``order``: an algebraic scheme's order its estimate took (the suggestion's points at it)."""
    ran = main.config
    acc = {"requested": target, "scheme": ran.scheme, "points": ran.points, "tolerance": ran.tolerance,
           "meaning": "relative rms curvature error of the final state against the exact solution of the "
                      "model at the same time (the numerical error; error_vs_analytic, where present, is the "
                      "distance from the steady state and includes any transient not yet decayed)",
           "estimated_error": est, "estimated_by": how, "met": bool(est is not None and est <= target),
           "attempts": attempts}
    if est is not None and est > target and order is not None:
        needed = points_for(ran.points, est, target, order)
        seconds, how = seconds_at(main, needed)
        acc["suggestion"] = (suggestion(Config(ran.scheme, needed)) if within_reach(main, needed, seconds) else
                             f"no practical number of points: about N = {needed:.2g} at the order {order:.2g} its "
                             f"estimate took (about {_duration(seconds)} at this run's cost, {how})")
    elif est is not None and est > target:
        acc["suggestion"] = suggestion(_finer(ran, est, target, _earlier(attempts)))
    if est is not None:
        analytic = main.error_vs_analytic()
        if analytic is not None:
            acc["error_vs_analytic"] = analytic
    return acc


def suggestion(cfg: Config) -> str:
    """The --set options that run ``cfg``."""
    out = f"--set numerics.points={cfg.points}"
    if cfg.tolerance is not None:
        out += f" --set numerics.tolerance={cfg.tolerance:g}"
    return out


def accuracy_report(acc: dict) -> tuple[str, Optional[str]]:
    """The line that says what ran and its estimated error, and (when the target was missed) the
    warning that says so, with what to try."""
    tol = f", tolerance {acc['tolerance']:g}" if acc.get("tolerance") is not None else ""
    ran = f"{acc['scheme']} N = {acc['points']}{tol}"
    if acc.get("estimated_error") is None:
        return (f"accuracy: {ran}: no estimate ({acc.get('estimated_by')}); requested {acc['requested']:g}",
                f"target {acc['requested']:g} not met: {acc.get('estimated_by')}")
    line = (f"accuracy: {ran} (the written files): estimated error {acc['estimated_error']:.3g}, requested "
            f"{acc['requested']:g}, {'met' if acc['met'] else 'NOT met'} after {len(acc['attempts'])} "
            f"tr{'y' if len(acc['attempts']) == 1 else 'ies'}")
    if acc["met"]:
        return line, None
    advice = acc.get("suggestion", "more points")
    advice = f"try {advice}" if not advice.startswith("no practical") else f"it needs {advice}"
    return line, (f"target {acc['requested']:g} not met: estimated error {acc['estimated_error']:.3g} at {ran} "
                  f"(the written files); {advice}")


# --------------------------------------------------------------------------- every run's own error


# The accuracy a run states when its scenario asks for none (numerics.accuracy): the relative rms
# curvature error of the final state (the measure of this module), 1e-3.
DEFAULT_ACCURACY = 1e-3
MISS_FACTOR = 2.0  # an estimate this many times the stated accuracy is reported as a miss
# A spectral run whose own resolution estimate is below this fraction of the stated accuracy is
# taken at its word; above it a coarser run is made as well and the larger estimate kept.
RESOLVED_FRACTION = 0.1

# The global error of the error-controlled integrator in this measure, per unit of its tolerance:
# measured 22 on tests/stability/cases/zone-shrink.toml (2.2e-5 at tolerance 1e-6 against a run
# at 1e-9, with the spatial error 1e-12).
TOLERANCE_FACTOR = 30.0
# The tip speed's share of an error-controlled time integration, relative to the largest tip
# speed of the run: where growth nearly halts the final speed is a small difference and its
# relative error grows as it falls. Measured on a followed front whose tip speed fell from
# 0.0142 to 2.14e-5 (benchmarks/audit_yield_front.py 7, its fifth case): 9, 21 and 27 x the
# tolerance x the largest speed at tolerances 1e-6, 1e-7 and 1e-8.
TIP_SPEED_TOLERANCE_FACTOR = 100.0
TIP_SPEED_NOTE = 0.01  # a tip speed uncertain by more than this (relative) is said

Rerun = Callable[[Config, float], Run]


def rerun_from(source, overrides: Sequence[str] = ()) -> Rerun:
    """A ``Rerun`` (config, t_end) -> Run of the scenario at ``source`` (a TOML path) with
    ``overrides``, its stopping rules off, as the estimates below need; KeyboardInterrupt where
    that run was interrupted (an interrupt is never taken for a run that merely did not finish)."""
    def rerun(cfg: Config, t_end: float) -> Run:
        run = run_config(source, list(overrides), cfg, t_end=t_end, rules=False)
        if run.result.status == "interrupted":  # Ctrl-C or SIGTERM during an estimate's run stops the command
            raise KeyboardInterrupt
        return run

    return rerun


def finished_run_estimate(built, result, source, overrides: Sequence[str] = ()) -> dict:
    """``run_error_estimate`` of a finished run of the scenario file ``source`` with ``overrides``:
    with its places and, where the scheme needs them, coarser runs of that file (the scheme's own
    estimate alone where ``source`` is not a file). An estimate that fails never breaks the run:
    it says it has none (KeyboardInterrupt is let through, for the caller to keep the run)."""
    try:
        places = run_places(built) if result.status in ("completed", "stopped") else ()
        rerun = rerun_from(source, list(overrides)) if Path(source).is_file() else None
        return run_error_estimate(built, result, rerun, places=places)
    except Exception as exc:
        return no_estimate(built, f"none: the estimate failed ({type(exc).__name__}: {exc})")


def no_estimate(built, basis: str) -> dict:
    """An ``error_estimate`` that has no value, saying why (``basis``)."""
    return {"value": None, "basis": basis, "met": None, "non_smooth": [],
            "stated_accuracy": getattr(built.scenario.numerics, "accuracy", None) or DEFAULT_ACCURACY}


def config_of(built) -> Config:
    """The Config a built scenario runs (scheme, points and, for an error-controlled scheme, its
    tolerance)."""
    num = built.scenario.numerics
    tol = getattr(built.stepper, "tolerance", None) if built.stepper.error_controlled else None
    return Config(num.scheme, int(num.points), None if tol is None else float(tol))


def run_places(built) -> list:
    """Where a built run's solution is not smooth: its initial outline's own places (a curvature
    jump) and its scheme's at its current state (``core.nonsmooth``)."""
    return list(getattr(built, "initial_places", ())) + list(built.stepper.places())


def run_error_estimate(built, result, rerun: Optional[Rerun] = None, places: Sequence = ()) -> dict:
    """The estimated error of a finished run, for summary.json (``error_estimate``).

    The relative rms curvature error of the final state (this module's measure), estimated from
    the scheme's own resolution estimate (a spectral series' tail) where it shows the state
    resolved well below the stated accuracy, else from a coarser run to the same time (Richardson
    with the observed order for an algebraic scheme; the difference itself for a spectral one, the
    larger of it and the tail). The stated accuracy is numerics.accuracy, or DEFAULT_ACCURACY.
    ``places``: where the solution is not smooth (``core.nonsmooth``), named in the result."""
    asked = built.scenario.numerics.accuracy
    stated = asked if asked is not None else DEFAULT_ACCURACY
    out = {"value": None, "measure": "relative rms kappa_s error of the final state", "stated_accuracy": stated,
           "stated_by": "the default accuracy" if asked is None else "numerics.accuracy",
           "met": None, "basis": None, "non_smooth": [p.describe() for p in places]}
    if result.final is None or result.status not in ("completed", "stopped"):
        out["basis"] = f"none: the run {result.status}"
        return out
    main = Run(config=config_of(built), built=built, result=result, wall_seconds=result.wall_seconds)
    value, basis = _own_estimate(built.stepper, main.config.tolerance)
    # a jump of the initial curvature leaves an error the final state's smoothness does not show,
    # and so does a yield front's place (a spectral run that follows it: its elements are smooth)
    jump = any(p.cause == OUTLINE_JUMP or p.cause in YIELD_CAUSES for p in places)
    unseen = built.stepper.unseen_by_own_estimate()
    # the tail is relative to the largest |kappa_s|, the measure to the pole's: where a neck is many
    # times the pole's curvature (Fig. 10B: 34 times) the tail may look resolved in the measure's
    # terms only because of that, so the check takes it at the pole's scale
    scale = _pole_scale(main)
    at_pole = None if value is None else value + (scale - 1.0) * built.stepper.error_estimate()
    unseen = unseen or _poorly_resolved_before(built.stepper, scale, stated)
    needs_run = at_pole is None or at_pole > RESOLVED_FRACTION * stated or jump or bool(unseen)
    if needs_run and _coarser(main.config).points >= main.config.points:
        basis = basis or (f"none: {main.config.points} points are the coarsest the estimate compares with "
                          f"(a coarser run would have as many)")
        needs_run = False
    if needs_run and rerun is not None:
        value, basis = _with_coarser_run(out, main, rerun, value, basis, places)
        if unseen and basis and not basis.startswith("none"):
            basis = f"{basis} (a coarser run compared: {unseen})"
    elif needs_run and value is None:
        basis = "none: the scheme has no resolution estimate and no coarser run could be made"
    out["value"], out["basis"] = value, basis
    speed = tip_speed_uncertainty(result, main.config.tolerance)
    if speed is not None:
        out["tip_speed_uncertainty"] = speed
    if value is not None:
        out["met"] = bool(value <= stated)
        out["missed_by"] = value / stated
        yields = [p for p in places if p.cause in YIELD_CAUSES]
        if not out["met"] and "order" in out and basis and basis.startswith("Richardson"):
            least = None if _algebraic(main.config.scheme) else ALGEBRAIC_SEEN
            unseen_order = _unseen_order(out.get("observed_order"), places, least)
            out["suggestion"] = points_suggestion(main, value, stated, out["order"], unseen_order)
            # across a yield place kappa_s's rms converges at order 1/2 on any fixed grid, out of
            # reach: a default is made again there for its tip speed only (``tip_speed_next``)
            across = bool(yields) and (_algebraic(main.config.scheme) or _fixed_layout(built))
            step = None if across else points_next(main, value, stated, out["order"], unseen_order)
            if step is not None:
                out["points_next"] = step
        elif not out["met"] and _unresolved_spectral(main, out, basis, places):
            out["suggestion"] = unresolved_suggestion(main)
            step = doubled_points(main)
            if step is not None:
                out["points_next"] = step
        if not out["met"] and out.get("tip_speed_difference") and yields and _algebraic(main.config.scheme):
            _tip_speed_keys(out, main, any(p.cause == YIELD_JUMP for p in yields), yields[0].cause)
    return out


def _unresolved_spectral(main: Run, out: dict, basis: Optional[str], places: Sequence) -> bool:
    """Whether a spectral run missed with the difference from a coarser run (or its own tail) and
    no order to extrapolate: a smooth shape its points do not resolve yet (a narrow ring of a
    Gaussian, a steep sigmoid), where the scheme converges faster than geometrically once they
    do. Not across a yield place or a jump of the initial curvature (algebraic there), nor on a
    layout the scenario fixed."""
    return (not _algebraic(main.config.scheme) and "order" not in out and "coarser_run" in out
            and bool(basis) and not basis.startswith("none") and not _fixed_layout(main.built)
            and not any(p.cause == OUTLINE_JUMP or p.cause in YIELD_CAUSES for p in places))


def unresolved_suggestion(main: Run) -> str:
    """What a spectral run whose points do not resolve its shape yet needs: a run at twice the
    intervals, whose own estimate says whether it meets the accuracy (no order is measured to
    extrapolate by; where the shape is resolved the error falls faster than geometrically)."""
    needed = 2 * main.config.points - 1
    step = doubled_points(main)
    if step is None:
        return (f"its points do not resolve the shape yet, and twice the intervals, N = {needed}, are beyond the "
                f"{SPECTRAL_VERIFIED_POINTS} points the spectral scheme is verified at or its time")
    return (f"its points do not resolve the shape yet (no order to extrapolate by): numerics.points = {needed}, "
            f"twice the intervals, gives a run whose own estimate says whether it meets it (about "
            f"{_duration(step['seconds'])} at this run's cost, {step['how']})")


def doubled_points(main: Run) -> Optional[dict]:
    """{"points", "seconds"}: the run at twice the intervals a default that ``unresolved_suggestion``
    describes is made again at, where within reach; else None."""
    needed = 2 * main.config.points - 1
    seconds, how = seconds_at(main, needed)
    return {"points": needed, "seconds": seconds, "how": how} if within_reach(main, needed, seconds) else None


def _fixed_layout(built) -> bool:
    """Whether the run's elements are a layout the scenario fixed (``numerics.elements``), which
    converges at a fixed grid's order across a yield place, not the scheme's."""
    return getattr(built.stepper, "elements", None) is not None


def _tip_speed_keys(out: dict, main: Run, jump: bool, cause: str) -> None:
    """The estimate's tip-speed keys at a yield place (``tip_speed_need``): ``tip_speed_error`` and
    ``tip_speed_place`` where the error is above TIP_SPEED_NOTE / TIP_SPEED_MARGIN; the warning's
    ``tip_speed_suggestion`` where it is above TIP_SPEED_NOTE, with ``tip_speed_points`` and
    ``tip_speed_seconds`` where those are within reach; and ``tip_speed_next``, the step towards
    them of at most twice the intervals that a default takes (``usecases.run``: the order is
    measured, not known, and the next run's own estimate says whether more are needed), where
    that step is within reach. The default aims at the suggestion's margin: the first-order error
    from a coarse pair can fall short (the yield band to t = 0.5: 0.9% estimated at 81 points
    from 41, 1.3% off)."""
    error, needed, seconds, _ = tip_speed_need(main, out["tip_speed_difference"])
    n = main.config.points
    if error <= TIP_SPEED_NOTE / TIP_SPEED_MARGIN:
        if n < TIP_SPEED_CHECKED_POINTS:  # a pair this coarse can agree by chance: a run at 2N - 1 checks it
            step_seconds = seconds_at(main, 2 * n - 1)[0]
            if within_reach(main, 2 * n - 1, step_seconds):
                out["tip_speed_error"], out["tip_speed_place"] = error, YIELD_JUMP if jump else cause
                out["tip_speed_next"] = {"points": 2 * n - 1, "seconds": step_seconds, "check": True}
        return
    out["tip_speed_error"] = error
    out["tip_speed_place"] = YIELD_JUMP if jump else cause
    speed = tip_speed_suggestion(main, out["tip_speed_difference"], jump)
    if speed:
        out["tip_speed_suggestion"] = speed
        if within_reach(main, needed, seconds):
            out["tip_speed_points"], out["tip_speed_seconds"] = needed, seconds
    step = min(needed, 2 * main.config.points - 1)
    step_seconds = seconds_at(main, step)[0]
    if step > main.config.points and within_reach(main, step, step_seconds):
        out["tip_speed_next"] = {"points": step, "seconds": step_seconds}


# The tip speed's order where kappa_s jumps at a yield front or across the wall's resting gap: an
# integral over the zone, it converges at about first order while the rms of kappa_s converges at
# order 1/2 (the yield band on the paper scheme: 2.7%, 1.6%, 0.74%, 0.37% off at 41, 81, 161, 321
# points at t = 0.3, after the fronts merged; at t = 0.15, before, 1.54%, 0.39%, 0.19% at 41, 161
# and 321; docs/model.md section 14). The suggestion aims at TIP_SPEED_NOTE / TIP_SPEED_MARGIN, the order
# being a measured one.
TIP_SPEED_ORDER = 1.0
TIP_SPEED_MARGIN = 2.0
# Below this many points a tip speed within the margin of its coarser run's is checked by a run at
# 2N - 1 before a default stops there: the yield band on an aspect of 0.65 is 0.22% from 21 points
# at 41 and 0.81% off (0.56% from 161 points).
TIP_SPEED_CHECKED_POINTS = 81


def tip_speed_suggestion(main: Run, difference: float, jump: bool = True) -> Optional[str]:
    """What an algebraic scheme's run across a yield jump (``jump``) or a yield front needs for its
    tip speed to be within TIP_SPEED_NOTE: its error taken at TIP_SPEED_ORDER from ``difference`` (relative, from the
    coarser run), and the points that bring it to TIP_SPEED_NOTE / TIP_SPEED_MARGIN; None where
    the error is already below TIP_SPEED_NOTE or the scheme is not algebraic."""
    if not _algebraic(main.config.scheme):
        return None
    error, needed, seconds, how = tip_speed_need(main, difference)
    if error <= TIP_SPEED_NOTE:
        return None
    where = "across the wall's resting gap" if jump else "at a yield front"
    head = (f"where kappa_s jumps {where} no fixed grid resolves it, but the tip speed, an "
            f"integral over the zone, converges at about first order: its error is then about "
            f"{100 * error:.2g}%")
    cost = f"about {_duration(seconds)} at this run's cost, {how}"
    if not within_reach(main, needed, seconds):
        return (f"{head}, and {100 * TIP_SPEED_NOTE:g}% would need about N = {needed} points ({cost}); on the "
                f"yield bands measured, the spectral scheme on uniform elements (numerics.elements = \"uniform\", "
                f"numerics.points = 81) came within 0.5% in seconds (docs/model.md section 14)")
    return f"{head}, and numerics.points = {needed} should bring it below {100 * TIP_SPEED_NOTE:g}% ({cost})"


def tip_speed_need(main: Run, difference: float) -> tuple[float, int, float, str]:
    """(the tip speed's relative error, the points that bring it to TIP_SPEED_NOTE /
    TIP_SPEED_MARGIN, their computer time and how that was scaled: ``seconds_at``), the error
    taken at TIP_SPEED_ORDER from ``difference``, relative to the coarser run's tip speed."""
    n = main.config.points
    r = (n - 1) / (_coarser(main.config).points - 1)
    error = difference / (r ** TIP_SPEED_ORDER - 1.0)
    needed = points_for(n, error, TIP_SPEED_NOTE / TIP_SPEED_MARGIN, TIP_SPEED_ORDER) if error > 0 else n
    seconds, how = seconds_at(main, needed)
    return error, needed, seconds, how


def seconds_at(main: Run, points: int) -> tuple[float, str]:
    """The computer time (s) ``main``'s run would take at ``points``, and how it was scaled: its
    own time times its scheme's cost model (``Scheme.cost_model``) at ``points`` over that at its
    own points. An explicit scheme's steps grow like (N - 1)^2 (its stable step is of order the
    spacing squared: 1,305 and 36,926 steps at 41 and 214 points on the yield band), an
    error-controlled one's are taken as the run's own. Without a cost model, the time grows like
    (N - 1)^3."""
    cls = _scheme(main.config.scheme)
    n = main.config.points
    ratio = (points - 1) / (n - 1)
    model = getattr(cls, "cost_model", None)
    if model is None:
        return main.wall_seconds * ratio ** 3, "which grows like N^3"
    stepper = getattr(getattr(main, "built", None), "stepper", None)
    counters = stepper.counters() if stepper is not None and hasattr(stepper, "counters") else None
    if cls.error_controlled:
        per = model(points, counters).seconds / model(n, counters).seconds
        return main.wall_seconds * per, "with as many solver steps as this run took"
    per = model(points, None).seconds / model(n, None).seconds  # one step at either
    return main.wall_seconds * ratio ** 2 * per, "with steps growing like (N - 1)^2"


def within_reach(main: Run, points: int, seconds: float) -> bool:
    """Whether a suggestion of ``points`` taking ``seconds`` is one to make: at most the points a
    scenario takes (and the scheme itself: beyond SPECTRAL_VERIFIED_POINTS a spectral run may
    not finish) and at most the computer time a run may take without a budget."""
    from ..scenario.budget import MAX_SECONDS
    from ..scenario.load import MAX_POINTS

    most = MAX_POINTS if _algebraic(main.config.scheme) else SPECTRAL_VERIFIED_POINTS
    return points <= most and seconds <= MAX_SECONDS


def _poorly_resolved_before(stepper, scale: float, stated: float) -> str:
    """Why the final state's own estimate does not speak for the run where an earlier state's was
    above RESOLVED_FRACTION of the stated accuracy (at the pole's ``scale``), the error made then
    possibly kept to the end (``Scheme.largest_error_estimate``); "" otherwise."""
    largest = stepper.largest_error_estimate()
    if largest is None:
        return ""
    value, time = largest
    if not value * scale > RESOLVED_FRACTION * stated:
        return ""
    return (f"the state at t = {time:.4g} was resolved only to {value:.2g} by its series' tail, and an error made "
            f"then can last where nothing smooths it away (the zone's end, a resting wall)")


def _pole_scale(main: Run) -> float:
    """max |kappa_s| over |kappa_s| at the pole on the run's error grid (at least 1; inf where the
    pole's curvature is nought)."""
    k = np.abs(main.curvature(main.grid()))
    if not np.all(np.isfinite(k)) or k[0] == 0.0:
        return float("inf")
    return max(1.0, float(k.max() / k[0]))


def _unseen_order(observed: Optional[float], places: Sequence, least: Optional[float] = None) -> Optional[str]:
    """The observed order, as text, where it is below the least the estimate takes (the coarser
    runs too coarse to show one; at a yield front, whose order is 1/2, only well below it: 0.46
    is its order), or below ``least`` where given, else None."""
    if least is None:
        least = 0.5 * JUMP_ORDER if any(p.cause in YIELD_CAUSES for p in places) else 0.5
    return None if observed is None or observed >= least else f"observed {observed:.2f}"


def points_suggestion(main: Run, value: float, target: float, order: float, unseen: Optional[str] = None) -> str:
    """What a run that misses ``target`` with a Richardson estimate ``value`` at the order
    ``order`` would need: N - 1 scaled by (value / target)^(1/order), and its time at this run's
    cost (``seconds_at``); where that is not ``within_reach``, that it is out of reach.
    ``unseen``: the order observed where it was below the least the
    estimate takes (the coarser runs too coarse to show it): then a run at twice the intervals."""
    n = main.config.points
    if unseen is not None:
        return (f"the runs it compares are too coarse to show the {main.config.scheme} scheme's order ({unseen}): "
                f"numerics.points = {2 * n - 1} gives an estimate to go by")
    needed = points_for(n, value, target, order)
    seconds, how = seconds_at(main, needed)
    cost = f"about {_duration(seconds)} at this run's cost, {how}"
    if within_reach(main, needed, seconds):
        return f"numerics.points = {needed} should meet it at the order {order:.2g} the estimate took ({cost})"
    if _algebraic(main.config.scheme):
        beyond = "out of practical reach"
    else:
        beyond = f"beyond the {SPECTRAL_VERIFIED_POINTS} points it is verified at"
    return (f"at the order {order:.2g} the estimate took the {main.config.scheme} scheme would need about "
            f"N = {needed:.2g} points ({cost}): {beyond}")


def points_next(main: Run, value: float, target: float, order: float,
                unseen: Optional[str] = None) -> Optional[dict]:
    """The next run towards ``target`` for a default that misses it (``usecases.run``): at most
    twice the intervals (the order is measured, not known: the next run's own estimate says
    whether more are needed), where the points that would meet it (``points_suggestion``'s: twice
    the intervals where the order was ``unseen``) are within reach; {"points", "seconds"} or None."""
    n = main.config.points
    needed = 2 * n - 1 if unseen is not None else points_for(n, value, target, order)
    if not within_reach(main, needed, seconds_at(main, needed)[0]):
        return None
    step = min(needed, 2 * n - 1)
    if step <= n:
        return None
    return {"points": step, "seconds": seconds_at(main, step)[0]}


def tip_speed_uncertainty(result, tolerance: Optional[float]) -> Optional[float]:
    """The relative uncertainty of the final tip speed that an error-controlled time integration
    at ``tolerance`` leaves: TIP_SPEED_TOLERANCE_FACTOR x tolerance x the run's largest tip speed
    over the final one (None without a tolerance or a speed)."""
    final = result.tip_speed
    speeds = [abs(row["tip_speed"]) for row in result.history if row.get("tip_speed") is not None]
    if tolerance is None or final is None or not speeds or final == 0.0:
        return None
    return TIP_SPEED_TOLERANCE_FACTOR * tolerance * max(max(speeds), abs(final)) / abs(final)


# The finest tolerance a run left to tipcli is made again at for its tip speed (``tolerance_next``;
# a request's finest is the same, _finer).
TIP_SPEED_FINEST_TOLERANCE = 1e-12
# The error-controlled integrator's steps grow like tolerance^(-1 / (k + 1)) at order k; a run made
# again at a finer tolerance is predicted at k = 2, an upper bound for its orders 2 to 5 (the stalling
# tip of docs/performance.md, "A tip speed that falls to nought": 137, 201, 279 steps at 1e-6, 1e-7,
# 1e-8, an exponent of 1/6.5).
TOLERANCE_STEPS_EXPONENT = 1.0 / 3.0


def tolerance_for_tip_speed(estimate: dict, tolerance: Optional[float]) -> Optional[float]:
    """The tolerance (a power of ten) at which the time integration leaves a run's tip speed
    uncertain by at most TIP_SPEED_NOTE (``tip_speed_uncertainty``, which is proportional to the
    tolerance), where it leaves more; None where it does not, or without a tolerance."""
    speed = estimate.get("tip_speed_uncertainty")
    if speed is None or tolerance is None or speed <= TIP_SPEED_NOTE:
        return None
    return 10.0 ** math.floor(math.log10(tolerance * TIP_SPEED_NOTE / speed))


def tolerance_next(main_seconds: float, estimate: dict, tolerance: Optional[float]) -> Optional[dict]:
    """{"tolerance", "seconds"}: the finer tolerance a run whose tip speed its time integration
    leaves uncertain by more than TIP_SPEED_NOTE is made again at, and that run's predicted
    computer time (``TOLERANCE_STEPS_EXPONENT``); None where none is needed or the tolerance it
    needs is below TIP_SPEED_FINEST_TOLERANCE (the tip speed has all but stopped: the note says so)."""
    better = tolerance_for_tip_speed(estimate, tolerance)
    if better is None or not TIP_SPEED_FINEST_TOLERANCE <= better < tolerance:
        return None
    return {"tolerance": better, "seconds": main_seconds * (tolerance / better) ** TOLERANCE_STEPS_EXPONENT}


def tip_speed_fall(estimate: dict, tolerance: float) -> float:
    """How many times the run's largest tip speed its final one is, from its uncertainty
    (``tip_speed_uncertainty`` = TIP_SPEED_TOLERANCE_FACTOR x tolerance x that ratio)."""
    return estimate["tip_speed_uncertainty"] / (TIP_SPEED_TOLERANCE_FACTOR * tolerance)


def tip_speed_note(estimate: dict, tolerance: Optional[float]) -> Optional[str]:
    """What a run whose tip speed is uncertain by more than TIP_SPEED_NOTE should say, with the
    tolerance that brings it below (None otherwise)."""
    better = tolerance_for_tip_speed(estimate, tolerance)
    if better is None:
        return None
    speed = estimate["tip_speed_uncertainty"]
    fallen = tip_speed_fall(estimate, tolerance)
    return (f"the tip speed has fallen to 1/{fallen:.3g} of its largest by the end, and the time integration's "
            f"tolerance {tolerance:g} leaves it uncertain by about {100 * speed:.2g}% ({TIP_SPEED_TOLERANCE_FACTOR:g} "
            f"x the tolerance x the largest speed over the final one); numerics.tolerance = {better:g} brings that "
            f"below {100 * TIP_SPEED_NOTE:g}%")


def _with_coarser_run(out: dict, main: Run, rerun: Rerun, value: Optional[float], basis: Optional[str],
                      places: Sequence = ()):
    """(value, basis) once a coarser run to the same time is compared: the larger of its estimate
    and the scheme's own; the tip speed difference goes to ``out``."""
    coarse, coarser, why = _rerun_coarser(rerun, main.config, main.result.state.time)
    if coarse is None:
        return (value, basis) if value is not None else (None, f"none: {why}")
    est, how, orders = estimate_with_order(main, coarse, coarser, places, _checks(rerun, main, places))
    out["tip_speed_difference"] = _relative_difference(main.result.tip_speed, coarse.result.tip_speed)
    if coarse.result.tip_speed is not None:
        out["coarser_run"] = {"points": coarse.config.points, "tip_speed": float(coarse.result.tip_speed)}
    if orders is not None:
        out["order"], out["observed_order"] = orders
    if value is None or est > value:
        return est, how
    return value, f"{basis}; {how}"


def _checks(rerun: Rerun, main: Run, places: Sequence) -> list:
    """The algebraic check's runs (``algebraic_configs``) to main's final time, where its estimate
    uses them (a spectral run with no jump of the initial curvature); [] where one fails."""
    if any(p.cause == OUTLINE_JUMP for p in places):
        return []
    try:
        runs = [rerun(c, main.result.state.time) for c in algebraic_configs(main.config)]
    except Exception:  # a check run the scenario refuses: the estimate goes without it
        return []
    return runs if all(r.ok for r in runs) else []


def _own_estimate(stepper, tolerance: Optional[float]) -> tuple[Optional[float], Optional[str]]:
    """The scheme's own resolution estimate of the run's error, with an error-controlled time
    integration's share (TOLERANCE_FACTOR x its tolerance): (value, how), or (None, None)."""
    tail = stepper.error_estimate()
    if tail is None or not math.isfinite(tail):
        return None, None
    value, basis = float(tail), f"the scheme's own resolution estimate ({tail:.3g})"
    if tolerance is not None:
        value += TOLERANCE_FACTOR * tolerance
        basis += f" plus {TOLERANCE_FACTOR:g} x its tolerance {tolerance:g} for the time integration"
    return value, basis


def _rerun_coarser(rerun: Rerun, cfg: Config, t_final: float) -> tuple[Optional[Run], Optional[Run], Optional[str]]:
    """The coarser run (and, for an algebraic scheme, the one a rung below it) to ``t_final``, as
    (coarse, coarser, why): coarse None, and why it could not be made, when it failed or the
    scenario refused it; coarser None when it could not be made."""
    try:
        coarse = rerun(_coarser(cfg), t_final)
        coarser = None
        if _algebraic(cfg.scheme) and coarse.ok:
            quarter = _coarser(coarse.config)
            if quarter.points < coarse.config.points:
                coarser = rerun(quarter, t_final)
                coarser = coarser if coarser.ok else None
    except Exception as exc:  # a coarser run the scenario refuses: the estimate says so
        return None, None, f"{type(exc).__name__}: {exc}"
    if not coarse.ok:
        return None, None, f"the coarser run {coarse.result.status}: {coarse.result.stop_reason}"
    return coarse, coarser, None


def _relative_difference(a, b) -> Optional[float]:
    if a is None or b is None:
        return None
    scale = max(abs(a), abs(b), 1e-300)
    return abs(a - b) / scale


def misses(estimate: Optional[dict]) -> bool:
    """Whether an ``error_estimate`` misses its stated accuracy by more than MISS_FACTOR, or has
    no value at all for a run that finished."""
    if not estimate:
        return False
    if estimate.get("value") is None:
        return not str(estimate.get("basis", "")).startswith("none: the run")
    return estimate["value"] > MISS_FACTOR * estimate["stated_accuracy"]


def miss_line(estimate: dict) -> str:
    """The warning for a run that ``misses``: the estimate, the accuracy, where the solution is not
    smooth, and what to do."""
    if estimate.get("value") is None:
        return f"this run's error could not be estimated ({estimate.get('basis')})"
    where = estimate.get("non_smooth") or []
    text = (f"estimated error {estimate['value']:.2g} misses the stated accuracy {estimate['stated_accuracy']:g} "
            f"({estimate['stated_by']}) by {estimate['missed_by']:.3g}x")
    if where:
        text += "; the solution is not smooth at: " + "; ".join(where)
    if estimate.get("suggestion"):
        text += "; " + estimate["suggestion"]
    if estimate.get("tip_speed_difference") is not None:
        text += f"; its tip speed differs from the coarser run's by {100 * estimate['tip_speed_difference']:.2g}%"
    if estimate.get("tip_speed_suggestion"):
        text += "; " + estimate["tip_speed_suggestion"]
    return text


def error_estimate_of_request(acc: dict, built) -> dict:
    """``error_estimate`` of a run that asked for an accuracy (``run_to_accuracy``'s record)."""
    est = acc.get("estimated_error")
    out = {"value": est, "measure": "relative rms kappa_s error of the final state",
           "stated_accuracy": acc["requested"], "stated_by": "the accuracy requested", "met": acc.get("met"),
           "basis": acc.get("estimated_by"), "non_smooth": []}
    if est is not None:
        out["missed_by"] = est / acc["requested"]
    try:
        out["non_smooth"] = [p.describe() for p in run_places(built)]
    except Exception:  # the last state cannot be evaluated (a failed run): no places to name
        pass
    return out
