"""The figures of Dumais et al. (2006), each regenerated from the shipped scenarios and checked
against what the paper says it shows (``tipcli paper``).

Every figure runs through the same API, sweep planning and analysis code as the other commands
(``tipcli.simulate``, ``tipcli.steady``, ``tipcli.sweep.design``, ``tipcli.analysis.anisotropy``,
``tipcli.core.constitutive``), writes its PNG and the CSV behind every panel into a work folder,
and returns a ``Figure``: the paper's words, the measured numbers and one ``Check`` per claim
(``holds`` true or false). The numbers are those ``index.md`` prints and tests/test_paper.py
asserts. Nondimensional units throughout (the shipped scenarios': radius 1, P / (2 delta) given
by the scenario, time in units of its extensibility).

The runs pass their scheme explicitly (``numerics.scheme = "spectral"`` with its points and
tolerance), so they do not depend on the default scheme.
"""
from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from .shipped import scenarios_folder

SCENARIOS = scenarios_folder()  # the shipped scenarios: in the installed package, or the checkout's
ROOT = SCENARIOS.parent
OBSERVED_EXAMPLE = SCENARIOS / "observed" / "fig11-illustrative.csv"
FIGURE_IDS = ("5", "6", "7", "8", "9", "10A", "10B", "10C", "10D", "10E", "11")

# The paper's words (Dumais, Shaw, Steele, Long and Ray 2006, Int. J. Dev. Biol. 50: 209-222).
QUOTES = {
    "5": "Yield locus for a viscoplastic material. [...] The wall flows irreversibly for stress combinations "
         "that fall on or outside the yield locus. Arrows indicate the direction of flow. [...] Graphically, the "
         "gradient of the flow potential defines vectors perpendicular to the yield locus.",
    "6": "Material point trajectories during steady-state growth. [...] As the cell elongates, the material "
         "point will be displaced along a curved trajectory until it becomes part of the non-growing region of "
         "the cell.",
    "7": "Convergence to steady-state geometry. (A) Three tips with the same mechanical properties but different "
         "initial shapes. [...] (C) After a sufficient number of iterations, all tips converge to the predicted "
         "steady-state geometry.",
    "8": "Prolate tips show high curvature near the pole while oblate tips show relatively more curvature away "
         "from the pole. The hemispherical tip geometry is an intermediate shape where curvature is constant "
         "along the meridian (Fig. 8C). [...] a gradual shift of the extensibility away from the pole leads to a "
         "similar shift of the meridional curvature.",
    "9": "Raising the value of nu when it is constant along the meridian tends to make the distribution of "
         "curvature more uniform although the tip geometry is not very sensitive to such changes (Fig. 9A-C). "
         "[...] A gradual increase of nu from the pole to the equator favors a high curvature at the pole while "
         "a gradual decrease of nu favors a shift of curvature toward the equator (Fig. 9D and E).",
    "10A": "Initiation of tip growth as in the Fucus egg. [...] modeled by initiating tip growth on a sphere "
           "without requiring any other change to the protocol.",
    "10B": "Sporangium formation in Phycomyces. [...] simulated by stopping the advance of the tip boundary but "
           "leaving the mechanical properties unchanged. As a result, the tip starts to increase in size and "
           "adopts a spherical shape.",
    "10C": "Tip flattening as in the first phase of whorl initiation in Acetabularia. [...] modeled by shifting "
           "the pattern of wall extensibility from one with a maximum at the pole to one with a maximum on the "
           "flank of the cell.",
    "10D": "Pulsatile growth in a tip-growing cell. [...] the tip geometry remains unchanged but shows periodic "
           "bursts of growth [...] simulated by rescaling a given wall extensibility profile over time.",
    "10E": "Beaded shape in a tip-growing cell resulting from temporal fluctuations in the pattern of wall "
           "expansion [...] simulated by alternating between two distinct extensibility profiles.",
    "11": "Models with isotropic mechanical properties are limited to a line passing through the origin [...] "
          "Models with transversely isotropic mechanical properties cover the shaded area [...] Nitella and "
          "Hydrodictyon lie clearly outside the range of strain and stress patterns accessible to an isotropic "
          "or transversely isotropic model.",
}
TITLES = {"5": "Yield locus and flow rule", "6": "Material-point trajectories at steady state",
          "7": "Convergence to the steady-state geometry", "8": "Extensibility and tip shape",
          "9": "Flow coupling and tip shape", "10A": "Tip initiation on a sphere (Fucus)",
          "10B": "Sporangium formation (Phycomyces)", "10C": "Tip flattening (Acetabularia)",
          "10D": "Pulsatile growth", "10E": "Beaded growth", "11": "Anisotropy space"}

DOME = 0.75  # the curvature of "the dome" is judged over x = s / s_N <= DOME (beyond, it falls to the shank)


class PaperError(RuntimeError):
    """A figure could not be made (a run failed, a file is missing)."""


@dataclass
class Check:
    """One claim of the paper, the numbers measured for it and whether it holds."""

    claim: str
    measured: str
    holds: bool


@dataclass
class Figure:
    """One figure: its id, the paper's words, the files written and the checks of its claims."""

    id: str
    title: str
    quote: str
    files: list = field(default_factory=list)
    checks: list = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    seconds: float = 0.0
    error: Optional[str] = None  # why the figure could not be made (a run failed)

    @property
    def holds(self) -> bool:
        return bool(self.checks) and all(c.holds for c in self.checks)

    def check(self, claim: str, measured: str, holds) -> bool:
        self.checks.append(Check(claim, measured, bool(holds)))
        return bool(holds)


@dataclass(frozen=True)
class Settings:
    """How hard to work: ``quick`` (a minute for the whole paper) or the paper's resolution."""

    quick: bool = False

    @property
    def points(self) -> int:
        return 21 if self.quick else 41

    @property
    def tolerance(self) -> float:
        return 1e-4 if self.quick else 1e-6

    def overrides(self, extra: Optional[dict] = None) -> dict:
        """The scheme, given explicitly, and ``extra``."""
        out = {"numerics.scheme": "spectral", "numerics.points": self.points, "numerics.tolerance": self.tolerance}
        out.update(extra or {})
        return out

    def describe(self) -> str:
        return (f"{'quick' if self.quick else 'full'}: spectral scheme, {self.points} points, "
                f"tolerance {self.tolerance:g}")


class Context:
    """What the figures share: the settings, the work folder and the runs already made."""

    def __init__(self, work: Path, settings: Settings, observed: Optional[Path] = None,
                 log: Callable[[str], None] = lambda m: None):
        self.work = Path(work)
        self.settings = settings
        self.observed = observed
        self.log = log
        self._runs: dict = {}

    def run(self, scenario: Path, extra: Optional[dict] = None, allow_failed: bool = False):
        """``tipcli.simulate`` of ``scenario`` with the settings' scheme and ``extra`` overrides (cached)."""
        from . import api

        over = self.settings.overrides(extra)
        key = (str(scenario), tuple(sorted((k, repr(v)) for k, v in over.items())))
        if key not in self._runs:
            result = _checked(api.simulate(scenario, set=over), scenario.name, allow_failed)
            self._runs[key] = result
        return self._runs[key]


def _checked(result, what: str, allow_failed: bool = False):
    """The result of a finished run; an interrupted run stops the paper (Ctrl-C, SIGTERM), a failed
    one raises PaperError (unless ``allow_failed``)."""
    if result.status == "interrupted":
        raise KeyboardInterrupt
    if not result.ok and not (allow_failed and result.status == "failed"):
        raise PaperError(f"{what}: the run {result.status}: {result.stop_reason}")
    return result


# ----------------------------------------------------------------------------- measures


def dome_measures(profile: dict) -> dict:
    """Shape numbers of a final meridian: ``aspect`` (dome height / radius at the end of the
    growth zone; 1 for a hemisphere), ``peak_x`` (where kappa_s peaks, x = s / s_N),
    ``curvature_centroid`` (the mean x weighted by kappa_s: where the turning of the outline
    lies), ``pole_curvature``, ``curvature_cv`` (std / mean of kappa_s over x <= DOME) and
    ``curvature_range`` (max / min there)."""
    s, r, z, k = (np.asarray(profile[n], dtype=float) for n in ("s", "r", "z", "kappa_s"))
    x = s / s[-1]
    dome = x <= DOME + 1e-9
    def integral(y):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(s)))

    weight = integral(k)
    return {"aspect": float((z[0] - z[-1]) / r[-1]), "peak_x": float(x[int(np.argmax(k))]),
            "curvature_centroid": integral(x * k) / weight,
            "pole_curvature": float(k[0]), "curvature_cv": float(np.std(k[dome]) / np.mean(k[dome])),
            "curvature_range": float(np.max(k[dome]) / np.min(k[dome]))}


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


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    v = float(value)
    if not math.isfinite(v):
        return str(v)
    return f"{v:.{digits}g}"


def _csv(path: Path, columns, rows) -> None:
    """A CSV table: numbers as tipcli's other tables write them, labels as text."""
    from .output.writer import write_csv

    write_csv(path, columns, rows)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    plt = _plt()
    try:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)


def _mirror(ax, r, z, **kw):
    """A meridian drawn with its mirror image (the whole outline)."""
    line, = ax.plot(r, z, **kw)
    kw.pop("label", None)
    kw["color"] = line.get_color()
    ax.plot(-np.asarray(r), z, **kw)


def _sweep_members(sweep_file: Path, sets: dict) -> list:
    """The members of a shipped sweep, planned by the sweep's own code: (parameters, overrides)."""
    from . import api
    from .api import _override_list
    from .sweep.design import design_from_table, plan_members

    sc = api.load(sweep_file)
    design = design_from_table(sc.sweep, sc.file)
    members, _ = plan_members(sweep_file, design, _override_list(sets))
    return [(m.parameters, m.overrides) for m in members]


def _member_run(ctx: Context, sweep_file: Path, overrides: list):
    """Run one sweep member (its overrides are ``--set`` strings after the settings)."""
    from . import api

    key = (str(sweep_file), tuple(overrides))
    if key not in ctx._runs:
        axes = [o for o in overrides if not o.startswith("numerics.")]
        ctx._runs[key] = _checked(api.simulate(sweep_file, set=overrides), f"{sweep_file.name} member {axes}")
    return ctx._runs[key]


def _set_strings(values: dict) -> list:
    from .api import _override_list

    return _override_list(values)


# ----------------------------------------------------------------------------- Fig. 5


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
    return {"sigma_s": sig_s, "sigma_theta": sig_t, "flow_s": fs / np.hypot(fs, ft), "flow_theta": ft / np.hypot(fs, ft),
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
    from .core.constitutive import HillWall, TransverseWall

    fig = Figure("5", TITLES["5"], QUOTES["5"])
    hill = HillWall(F=0.3, G=0.8, H=0.4)
    walls = [("Hill F=0.3 G=0.8 H=0.4", hill)] + [(f"nu = {nu:g}", TransverseWall(nu)) for nu in (0.0, 0.5, 0.9)]
    loci = {name: yield_locus(w) for name, w in walls}
    rows = []
    for name, loc in loci.items():
        rows += [(name, a, b, c, d) for a, b, c, d in zip(loc["sigma_s"], loc["sigma_theta"], loc["flow_s"],
                                                          loc["flow_theta"])]
    _csv(ctx.work / "fig5-loci.csv", ("wall", "sigma_s", "sigma_theta", "flow_s", "flow_theta"), rows)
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

    def draw(path: Path) -> None:
        plt = _plt()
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
        _save(f, path)

    draw(ctx.work / "fig5.png")
    fig.files += ["fig5.png", "fig5-loci.csv"]
    fig.notes.append("nu = 1 is degenerate (two parallel lines); nu = 0.9 stands for the upper extreme.")
    return fig


# ----------------------------------------------------------------------------- Fig. 7 and 6


def _fig7_runs(ctx: Context) -> list:
    path = SCENARIOS / "steady-convergence.toml"
    return [(name, aspect, ctx.run(path, {"cell.aspect": aspect}))
            for name, aspect in (("tip 1 (prolate, aspect 1.5)", 1.5), ("tip 2 (hemisphere)", 1.0),
                                 ("tip 3 (oblate, aspect 0.7)", 0.7))]


def figure_7(ctx: Context) -> Figure:
    """Three initial tips of the same arc length and wall properties (steady-convergence.toml with
    cell.aspect 1.5, 1.0, 0.7) converge to the analytic steady shape."""
    from .core.geometry import three_point_curvature

    fig = Figure("7", TITLES["7"], QUOTES["7"])
    runs = _fig7_runs(ctx)
    ref = runs[0][2].built.reference
    rows, hist_rows = [], []
    finals, ratios, speeds = [], [], []
    for name, aspect, res in runs:
        err = res.history["error_vs_analytic"]
        t = res.history["t"]
        hist_rows += [(aspect, a, b) for a, b in zip(t, err)]
        finals.append(float(err[-1]))
        ratios.append(float(err[0] / err[-1]))
        speeds.append(float(res.tip_speed))
        fig.numbers[f"{name}: error at t = 0, final"] = f"{err[0]:.3g}, {err[-1]:.3g} (t = {t[-1]:.3g})"
        fig.numbers[f"{name}: tip speed"] = speeds[-1]
    for snap in runs[0][2].run.snapshots:
        n = snap.growth_points
        k = three_point_curvature(snap.r[:n], snap.z[:n])
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(snap.r[:n]), np.diff(snap.z[:n])))))
        rows += [(snap.time, a, b) for a, b in zip(s, k)]
    _csv(ctx.work / "fig7-error.csv", ("aspect", "t", "error_vs_analytic"), hist_rows)
    _csv(ctx.work / "fig7-tip1-curvature.csv", ("t", "s", "kappa_s"), rows)
    _csv(ctx.work / "fig7-outlines.csv", ("aspect", "t", "r", "z"),
         [(a, o[0], r, z) for _, a, res in runs for o in (res.outlines[0], res.outlines[-1]) for r, z in zip(o[1], o[2])])
    limit = 2e-3 if ctx.settings.quick else 5e-4
    fig.check(f"all three tips converge to the analytic steady shape (final rms curvature error < {limit:g})",
              ", ".join(f"{e:.3g}" for e in finals), max(finals) < limit)
    fig.check("the error falls at least 100-fold from each initial shape", ", ".join(f"{r:.0f}x" for r in ratios),
              min(ratios) >= 100)
    fig.check("the converged tips translate at the prescribed tip speed 1 (within 0.5%)",
              ", ".join(f"{v:.4f}" for v in speeds), max(abs(v - 1.0) for v in speeds) < 5e-3)

    def draw(path: Path) -> None:
        plt = _plt()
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
            n = snap.growth_points
            k = three_point_curvature(snap.r[:n], snap.z[:n])
            s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(snap.r[:n]), np.diff(snap.z[:n])))))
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
        _save(f, path)

    draw(ctx.work / "fig7.png")
    fig.files += ["fig7.png", "fig7-error.csv", "fig7-tip1-curvature.csv", "fig7-outlines.csv"]
    fig.notes.append("The error is the rms curvature difference relative to the analytic pole curvature (the "
                     "paper plots the sum of squared differences; both vanish together).")
    return fig


def material_tracks(profile: dict, tip_speed: float, starts, dt: float = 0.005, t_max: float = 30.0) -> list:
    """Paths of material points of a steadily translating tip, in the frame of the base.

    In the tip's frame a material point at arc length s moves along the meridian at
    ds/dt = V_s(s) + U sin(phi(s)) (V_s, phi from ``profile``, U = ``tip_speed``), and in the
    base's frame its position is (r(s), z(s) + U t). Each track runs (RK4) from s0 in ``starts``
    until it leaves the growth zone; returns (t, s, r, z) arrays per track.
    """
    s_grid = np.asarray(profile["s"], dtype=float)
    r_g, z_g, phi_g, vs_g = (np.asarray(profile[k], dtype=float) for k in ("r", "z", "phi", "v_s"))
    s_end = s_grid[-1]

    def rate(s):
        return np.interp(s, s_grid, vs_g) + tip_speed * np.sin(np.interp(s, s_grid, phi_g))

    tracks = []
    for s0 in starts:
        t, s = 0.0, float(s0)
        ts, ss = [t], [s]
        while s < s_end and t < t_max:
            k1 = rate(s)
            k2 = rate(s + 0.5 * dt * k1)
            k3 = rate(s + 0.5 * dt * k2)
            k4 = rate(s + dt * k3)
            s += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
            t += dt
            ts.append(t)
            ss.append(min(s, s_end))
        ts, ss = np.array(ts), np.array(ss)
        tracks.append((ts, ss, np.interp(ss, s_grid, r_g), np.interp(ss, s_grid, z_g) + tip_speed * ts))
    return tracks


class MaterialPoints:
    """A run callback (``tipcli.run.simulate(built, callbacks=...)``) that follows chosen wall
    points as the run moves them, in the frame of the base.

    Once ``start(monitor)`` is true, points are placed at x = s / s_N in ``start_x`` on the current
    meridian; at each later record they move with the wall's velocity V_s t + V_n n (the stepper's
    own evaluation), by Heun's rule between records, and stop where they leave the growth zone
    (the shank is at rest). ``tracks``: per point, arrays (t, r, z).
    """

    def __init__(self, start_x, start=lambda monitor: True):
        self.start_x = np.asarray(start_x, dtype=float)
        self.start = start
        self.built = None
        self.t = None
        self.x = self.v = None
        self.rows: list = []

    def on_start(self, built) -> None:
        self.built = built

    def _velocity(self, X, ev):
        """Wall velocity (v_r, v_z) at lab points X (n x 2), from the nearest point of the meridian."""
        g = ev.geom
        vr = ev.velocity.tangential * np.cos(g.phi) + ev.velocity.normal * np.sin(g.phi)
        vz = -ev.velocity.tangential * np.sin(g.phi) + ev.velocity.normal * np.cos(g.phi)
        ar, az = g.r[:-1], g.z[:-1]
        dr, dz = np.diff(g.r), np.diff(g.z)
        out = np.zeros_like(X)
        for i, (r, z) in enumerate(X):
            u = np.clip(((r - ar) * dr + (z - az) * dz) / (dr**2 + dz**2), 0.0, 1.0)
            j = int(np.argmin(np.hypot(ar + u * dr - r, az + u * dz - z)))
            if j == len(dr) - 1 and u[j] >= 1.0 and z < g.z[-1]:
                continue  # beyond the end of the growth zone: the shank does not move
            out[i] = (vr[j] + u[j] * (vr[j + 1] - vr[j]), vz[j] + u[j] * (vz[j + 1] - vz[j]))
        return out

    def on_record(self, monitor, row) -> None:
        if self.built is None:
            return
        if self.x is None and not self.start(monitor):
            return
        ev = self.built.stepper.evaluate()
        if self.x is None:
            g = ev.geom
            s = g.s / g.s[-1]
            self.x = np.column_stack((np.interp(self.start_x, s, g.r), np.interp(self.start_x, s, g.z)))
        else:
            dt = monitor.time - self.t
            predicted = self.x + dt * self.v
            self.x = self.x + 0.5 * dt * (self.v + self._velocity(predicted, ev))
        self.t = monitor.time
        self.v = self._velocity(self.x, ev)
        self.rows += [(monitor.time, i, r, z) for i, (r, z) in enumerate(self.x)]

    def on_end(self, result) -> None:
        pass

    @property
    def tracks(self) -> list:
        rows = np.array(self.rows, dtype=float).reshape(-1, 4)
        return [(rows[rows[:, 1] == i, 0], rows[rows[:, 1] == i, 2], rows[rows[:, 1] == i, 3])
                for i in range(len(self.start_x))]


def figure_6(ctx: Context) -> Figure:
    """Material points of the wall followed from near the pole to the shank, on Fig. 7's tip 1
    once it is steady (its own final velocities V_s, V_n)."""
    fig = Figure("6", TITLES["6"], QUOTES["6"])
    res = _fig7_runs(ctx)[0][2]
    p = res.profile
    U = float(res.tip_speed)
    s_n = float(p["s"][-1])
    starts = s_n * np.array([0.02, 0.05, 0.1, 0.2, 0.3, 0.45, 0.6])
    tracks = material_tracks(p, U, starts)
    rows = [(i, t, s, r, z) for i, tr in enumerate(tracks) for t, s, r, z in zip(*tr)]
    _csv(ctx.work / "fig6-tracks.csv", ("point", "t", "s", "r", "z"), rows)
    reached = [bool(tr[1][-1] >= s_n * (1 - 1e-9)) for tr in tracks]
    shank_r = float(p["r"][-1])
    end_r = [float(tr[2][-1]) for tr in tracks]
    tangential = float(np.max(np.abs(p["v_s"])) / U)
    translating = float(np.max(np.abs(p["v_n"] - U * np.cos(p["phi"]))) / U)
    fig.numbers["tracked points"] = len(tracks)
    fig.numbers["time from s = 0.02 s_N to the shank"] = float(tracks[0][0][-1])
    fig.numbers["max |V_s| / U"] = tangential
    fig.numbers["max |V_n - U cos(phi)| / U"] = translating
    fig.check("every tracked point moves from the dome to the non-growing shank (reaches s_N, at r = shank radius)",
              f"{sum(reached)} of {len(tracks)} reach s_N; end radius {min(end_r):.4f}..{max(end_r):.4f} "
              f"(shank {shank_r:.4f})", all(reached) and max(abs(r - shank_r) for r in end_r) < 1e-6 + 1e-3 * shank_r)
    fig.check("the tip is steady: the wall moves as the outline translating at the tip speed (|V_n - U cos phi| < 1% U)",
              f"{translating:.2g} U", translating < 0.01)
    fig.check("the trajectories are normal to the outline (normal displacement, |V_s| < 2% U)", f"{tangential:.2g} U",
              tangential < 0.02)
    # The same points followed by the run loop itself (a run callback), from the time tip 1 is
    # within 1e-3 of the analytic shape, must retrace the steady-field paths.
    recorded = _recorded_tracks(ctx, starts / s_n)
    deviation = 0.0
    for (t, r, z), (ts, _, rs, zs) in zip(recorded, tracks):
        elapsed = t - t[0]
        keep = elapsed <= ts[-1]
        d = np.hypot(r[keep] - np.interp(elapsed[keep], ts, rs), (z[keep] - z[0]) - np.interp(elapsed[keep], ts, zs - zs[0]))
        deviation = max(deviation, float(d.max()) / s_n)
    rows2 = [(i, t, r, z) for i, tr in enumerate(recorded) for t, r, z in zip(*tr)]
    _csv(ctx.work / "fig6-recorded.csv", ("point", "t", "r", "z"), rows2)
    fig.numbers["largest distance between the run-recorded and steady-field paths / s_N"] = deviation
    fig.check("the points the run loop itself moves retrace these paths (within 1% of s_N)", f"{deviation:.2g} s_N",
              deviation < 0.01)

    def draw(path: Path) -> None:
        plt = _plt()
        f, ax = plt.subplots(figsize=(5, 7))
        t_last = max(float(tr[0][-1]) for tr in tracks)
        for tk in np.linspace(0.0, t_last, 6):
            ax.plot(p["r"], p["z"] + U * tk, color="0.6", lw=0.8)
            ax.plot(-p["r"], p["z"] + U * tk, color="0.6", lw=0.8)
        for tr, rec in zip(tracks, recorded):
            line, = ax.plot(tr[2], tr[3], "-", lw=1.4)
            ax.plot(tr[2][0], tr[3][0], "o", ms=3, color="k")
            ax.plot(rec[1][::4], rec[2][::4] - rec[2][0] + tr[3][0], ".", ms=3, color=line.get_color())
        ax.set_aspect("equal")
        ax.set_xlabel("r")
        ax.set_ylabel("z (frame of the base)")
        ax.set_title("material points at steady state\n(lines: steady field; dots: moved by the run;\n"
                     "grey: the outline at equal time steps)")
        _save(f, path)

    draw(ctx.work / "fig6.png")
    fig.files += ["fig6.png", "fig6-tracks.csv", "fig6-recorded.csv"]
    fig.notes.append("fig6-tracks.csv: the points followed in the steady velocity field of the converged run "
                     "(Fig. 7, tip 1). fig6-recorded.csv: the same points moved by the run loop (a run callback, "
                     "tipcli.paper.MaterialPoints) from the time the tip is within 1e-3 of the analytic shape.")
    return fig


def _recorded_tracks(ctx: Context, start_x) -> list:
    """Fig. 7's tip 1 run on past its steady state with ``MaterialPoints`` following the wall."""
    from . import api
    from .run import simulate
    from .scenario.build import build

    over = ctx.settings.overrides({"cell.aspect": 1.5, "stop.t_end": 7.0, "stop.rules": [], "output.every": 0.05})
    built = build(api.load(SCENARIOS / "steady-convergence.toml", set=over))
    points = MaterialPoints(start_x, start=lambda m: m.error is not None and m.error < 1e-3)
    _checked(api._result(built, simulate(built, callbacks=(points,))), "steady-convergence.toml (tracked)")
    return points.tracks


# ----------------------------------------------------------------------------- Fig. 8


FIG8_SWEEP = SCENARIOS / "sweeps" / "fig8-sweep.toml"
FIG9_SWEEP = SCENARIOS / "sweeps" / "fig9-sweep.toml"


def constant_curvature_center(ctx: Context, bracket=(0.3, 0.5)) -> tuple:
    """The extensibility centre x* whose steady Fig. 8 tip has the most nearly constant curvature
    (the least CV of kappa_s over the dome), as the paper describes its middle member, by
    bounded Brent minimisation on the sweep's scenario; returns (x*, its run, evaluations)."""
    from scipy.optimize import minimize_scalar

    runs = {}

    def cv(c):
        c = float(round(c, 6))
        if c not in runs:
            runs[c] = _member_run(ctx, FIG8_SWEEP, _set_strings(ctx.settings.overrides({"wall.extensibility.center": c})))
        return dome_measures(runs[c].profile)["curvature_cv"]

    xatol = 5e-3 if ctx.settings.quick else 1e-3
    c = float(round(minimize_scalar(cv, bounds=bracket, method="bounded", options={"xatol": xatol}).x, 6))
    cv(c)
    return c, runs[c], len(runs)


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


def figure_8(ctx: Context) -> Figure:
    """The sweep fig8-sweep.toml (extensibility maximum at x = 0, 0.2, 0.35, 0.5) and a fifth
    member, the hemispherical tip, found by a root find; every member runs to its steady state."""
    from . import api

    fig = Figure("8", TITLES["8"], QUOTES["8"])
    members = []
    for params, overrides in _sweep_members(FIG8_SWEEP, ctx.settings.overrides()):
        members.append((float(params["wall.extensibility.center"]), _member_run(ctx, FIG8_SWEEP, overrides)))
    c_star, res_star, evals = constant_curvature_center(ctx)
    members.append((c_star, res_star))
    members.sort(key=lambda m: m[0])
    rows, table = [], []
    for c, res in members:
        m = dome_measures(res.profile)
        full = api.steady(FIG8_SWEEP, set={"wall.extensibility.center": c}, mode="full")
        m.update(center=c, tip_speed=float(res.tip_speed), steady_tip_speed=float(full.tip_speed),
                 stopped=res.status == "stopped" and res.stop_reason.startswith("steady"),
                 t=float(res.history["t"][-1]))
        table.append(m)
        p = res.profile
        rows += [(c, *vals) for vals in zip(p["s"], p["r"], p["z"], p["kappa_s"], p["extensibility"])]
    _csv(ctx.work / "fig8-profiles.csv", ("center", "s", "r", "z", "kappa_s", "extensibility"), rows)
    _csv(ctx.work / "fig8-members.csv", ("center", "aspect", "peak_x", "pole_curvature", "curvature_cv",
                                         "curvature_range", "t_steady", "tip_speed", "steady_full_tip_speed"),
         [(m["center"], m["aspect"], m["peak_x"], m["pole_curvature"], m["curvature_cv"], m["curvature_range"], m["t"],
           m["tip_speed"], m["steady_tip_speed"]) for m in table])
    for m in table:
        tag = " (least curvature CV, minimised)" if m["center"] == c_star else ""
        fig.numbers[f"x_max = {m['center']:.4g}{tag}"] = (f"aspect {m['aspect']:.3f}, curvature peak at x = "
                                                          f"{m['peak_x']:.2f}, kappa_s CV over the dome "
                                                          f"{m['curvature_cv']:.3f}, steady at t = {m['t']:.3g}")
    fig.numbers["constant-curvature member: extensibility centre x*"] = f"{c_star:.4f} ({evals} runs of the minimisation)"
    speed_err = max(abs(m["tip_speed"] / m["steady_tip_speed"] - 1.0) for m in table)
    fig.check("every member runs to its steady state (the steady rule stops it; tip speed within 1% of "
              "`tipcli steady --mode full`)",
              f"{sum(m['stopped'] for m in table)} of {len(table)} stopped by the steady rule; largest tip-speed "
              f"difference {speed_err:.2%}", all(m["stopped"] for m in table) and speed_err < 0.01)
    aspects = [m["aspect"] for m in table]
    fig.check("moving the extensibility maximum from the pole to the flank turns a prolate tip oblate",
              " > ".join(f"{a:.3f}" for a in aspects),
              all(a > b for a, b in zip(aspects, aspects[1:])) and aspects[0] > 1.2 and aspects[-1] < 0.9)
    peaks = [m["peak_x"] for m in table]
    fig.check("the curvature maximum follows the extensibility maximum away from the pole",
              "peak x: " + ", ".join(f"{x:.2f}" for x in peaks),
              all(a <= b + 1e-9 for a, b in zip(peaks, peaks[1:])) and peaks[0] == 0.0 and peaks[-1] > 0.3)
    star = next(m for m in table if m["center"] == c_star)
    fig.check(f"the middle tip (x* = {c_star:.3f}, found as the least curvature CV over x <= {DOME:g}) is a "
              "hemisphere of nearly constant curvature (CV under 0.1 and under every other member's, aspect "
              "within 10% of 1), between prolate and oblate members", *constant_curvature_check(table, c_star))
    peak_x = {c: float(res.profile["s"][int(np.argmax(res.profile["extensibility"]))] / res.profile["s"][-1])
              for c, res in members}
    _draw_members(ctx.work / "fig8.png", members,
                  lambda c: (f"extensibility peak at x = {peak_x[c]:.2f}" + (f" (Gaussian centre {c:.3g})"
                                                                          if abs(peak_x[c] - c) > 0.01 else "")
                             + (" (x*)" if c == c_star else "")),
                  "Fig. 8: a Gaussian extensibility (width 0.25) centred at x_max, nu = 0.3; the labels say where "
                  "its maximum lies (the pole, for a centre closer to it than about its width)")
    fig.files += ["fig8.png", "fig8-profiles.csv", "fig8-members.csv"]
    fig.notes.append(f"The fifth member is the tip of least curvature CV: x* = {c_star:.4f}, aspect "
                     f"{star['aspect']:.3f}. Its "
                     f"curvature is constant to {star['curvature_cv']:.1%} (CV) over x <= {DOME:g} and falls to "
                     f"{star['curvature_range']:.2f}x less beyond, where the growth zone meets the shank.")
    return fig


def _draw_members(path: Path, members, label, title, profile_key: str = "extensibility") -> None:
    plt = _plt()
    f, axes = plt.subplots(1, 3, figsize=(14, 4.5))
    for c, res in members:
        p = res.profile
        x = p["s"] / p["s"][-1]
        line, = axes[0].plot(p["r"], p["z"] - p["z"][0], label=label(c))
        axes[0].plot(-p["r"], p["z"] - p["z"][0], color=line.get_color())
        axes[1].plot(x, p["kappa_s"], color=line.get_color(), label=label(c))
        axes[2].plot(x, p[profile_key], color=line.get_color(), label=label(c))
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("r")
    axes[0].set_ylabel("z - z_pole")
    axes[0].set_title("steady tips")
    axes[1].set_xlabel("x = s / s_N")
    axes[1].set_ylabel("kappa_s")
    axes[1].set_title("meridional curvature")
    axes[2].set_xlabel("x = s / s_N")
    axes[2].set_ylabel(profile_key)
    axes[2].set_title(profile_key)
    axes[1].legend(fontsize=7)
    f.suptitle(title)
    _save(f, path)


# ----------------------------------------------------------------------------- Fig. 9


def figure_9(ctx: Context) -> Figure:
    """The sweep fig9-sweep.toml: three constant flow couplings and two graded ones."""
    fig = Figure("9", TITLES["9"], QUOTES["9"])
    members = []
    for params, overrides in _sweep_members(FIG9_SWEEP, ctx.settings.overrides()):
        pole, end = float(params["wall.flow_coupling.at_pole"]), float(params["wall.flow_coupling.at_end"])
        members.append(((pole, end), _member_run(ctx, FIG9_SWEEP, overrides)))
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
    _csv(ctx.work / "fig9-profiles.csv", ("nu_pole", "nu_end", "s", "r", "z", "kappa_s", "flow_coupling"), rows)
    const = sorted((k for k in table if k[0] == k[1]), key=lambda k: k[0])
    rising = [k for k in table if k[1] > k[0]]
    falling = [k for k in table if k[1] < k[0]]
    if len(const) < 3 or not rising or not falling:
        raise PaperError(f"{FIG9_SWEEP}: needs three constant, one rising and one falling member")
    cvs = [table[k]["curvature_cv"] for k in const]
    fig.check("raising a constant nu makes the curvature more uniform",
              "CV " + " > ".join(f"{v:.3f}" for v in cvs) + " for nu = " + ", ".join(f"{k[0]:g}" for k in const),
              all(a > b for a, b in zip(cvs, cvs[1:])))
    const_span = max(table[k]["aspect"] for k in const) - min(table[k]["aspect"] for k in const)
    graded_span = abs(table[rising[0]]["aspect"] - table[falling[0]]["aspect"])
    fig.check("the tip geometry is not very sensitive to a constant nu; grading nu matters more",
              f"aspect span {const_span:.3f} (constants) against {graded_span:.3f} (rising vs falling)",
              const_span < graded_span)
    r, fl = table[rising[0]], table[falling[0]]
    pole_max = max(table[k]["pole_curvature"] for k in const)
    pole_min = min(table[k]["pole_curvature"] for k in const)
    cen = [table[k]["curvature_centroid"] for k in const]
    fig.check("nu rising from the pole favours a high curvature at the pole (pole curvature above, curvature "
              "centroid below every constant nu's)",
              f"pole kappa_s {r['pole_curvature']:.3f} (constants {pole_min:.3f}..{pole_max:.3f}), centroid x = "
              f"{r['curvature_centroid']:.3f} (constants {min(cen):.3f}..{max(cen):.3f})",
              r["pole_curvature"] > pole_max and r["curvature_centroid"] < min(cen))
    const_peaks = [table[k]["peak_x"] for k in const]
    fig.check("nu falling from the pole shifts the curvature toward the equator (pole curvature below every "
              "constant nu's; the curvature peak leaves the pole)",
              f"pole kappa_s {fl['pole_curvature']:.3f}, peak at x = {fl['peak_x']:.2f} (constants: "
              + ", ".join(f"{v:.2f}" for v in const_peaks) + f"); centroid x = {fl['curvature_centroid']:.3f}",
              fl["pole_curvature"] < pole_min and fl["peak_x"] > max(const_peaks))
    _draw_members(ctx.work / "fig9.png", members, lambda k: f"nu {k[0]:g} -> {k[1]:g}",
                  "Fig. 9: flow coupling nu from the pole to the end of the growth zone", "flow_coupling")
    fig.files += ["fig9.png", "fig9-profiles.csv"]
    return fig


# ----------------------------------------------------------------------------- Fig. 10


def _pole_curvatures(res) -> tuple:
    """(times, pole curvature, growth-zone end radius) of each recorded outline."""
    from .core.geometry import three_point_curvature

    t, k, r_end = [], [], []
    for snap in res.run.snapshots:
        n = snap.growth_points
        t.append(snap.time)
        k.append(float(three_point_curvature(snap.r[:n], snap.z[:n])[0]))
        r_end.append(float(snap.r[n - 1]))
    return np.array(t), np.array(k), np.array(r_end)


def _outline_panel(ctx: Context, fig: Figure, res, stem: str, title: str, extra_plot=None) -> None:
    rows = []
    for t, r, z in res.outlines:
        rows += [(t, a, b) for a, b in zip(r, z)]
    _csv(ctx.work / f"{stem}-outlines.csv", ("t", "r", "z"), rows)
    _csv(ctx.work / f"{stem}-history.csv", tuple(res.history), list(zip(*res.history.values())))
    plt = _plt()
    ncols = 2 if extra_plot else 1
    f, axes = plt.subplots(1, ncols, figsize=(5 * ncols, 5.5))
    axes = np.atleast_1d(axes)
    cmap = plt.get_cmap("viridis")
    tmax = max(res.outlines[-1][0], 1e-12)
    for t, r, z in res.outlines:
        axes[0].plot(r, z, color=cmap(t / tmax), lw=0.9)
        axes[0].plot(-r, z, color=cmap(t / tmax), lw=0.9)
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("r")
    axes[0].set_ylabel("z")
    axes[0].set_title(f"outlines, t = 0 .. {tmax:.3g}")
    if extra_plot:
        extra_plot(axes[1])
    f.suptitle(title)
    _save(f, ctx.work / f"{stem}.png")
    fig.files += [f"{stem}.png", f"{stem}-outlines.csv", f"{stem}-history.csv"]


def figure_10a(ctx: Context) -> Figure:
    fig = Figure("10A", TITLES["10A"], QUOTES["10A"])
    res = ctx.run(SCENARIOS / "fucus.toml")
    _, kpole, r_end = _pole_curvatures(res)
    advance = float(res.history["tip_z"][-1] - res.history["tip_z"][0])
    radius = float(np.max(res.outlines[0][1]))
    fig.numbers.update({"tip advance": advance, "sphere radius": radius, "pole curvature, start and end":
                        f"{kpole[0]:.3f}, {kpole[-1]:.3f}", "radius at the end of the growth zone, end": r_end[-1]})
    fig.check("a tip grows out of the sphere: the pole advances by more than the sphere's radius",
              f"advance {advance:.3f} (radius {radius:.3f})", advance > radius)
    fig.check("the new tip is narrower than the sphere (pole curvature at least 1.5x the sphere's)",
              f"{kpole[-1]:.3f} against {kpole[0]:.3f}", kpole[-1] > 1.5 * kpole[0])
    _outline_panel(ctx, fig, res, "fig10a", "Fig. 10A: tip growth initiated on a sphere (fucus.toml)")
    return fig


def figure_10b(ctx: Context) -> Figure:
    fig = Figure("10B", TITLES["10B"], QUOTES["10B"])
    res = ctx.run(SCENARIOS / "phycomyces.toml")
    p = res.profile
    radius0 = float(np.max(res.outlines[0][1]))
    swollen = float(np.max(p["r"]))
    inner = p["s"] / p["s"][-1] <= 0.5
    k_in = p["kappa_s"][inner]
    evenness = float(np.ptp(k_in) / np.mean(k_in))
    ratio = float(np.max(np.abs(k_in / p["kappa_theta"][inner] - 1.0)))
    fig.numbers.update({"radius of the swollen tip (largest r of the growth zone)": swollen,
                        "radius before": radius0,
                        "(max - min) / mean of kappa_s over the inner half of the growth zone": evenness,
                        "max |kappa_s / kappa_theta - 1| there": ratio,
                        "sphere radius implied by the pole curvature": 1.0 / float(p["kappa_s"][0])})
    fig.check("once the boundary stops, the tip increases in size (radius at least 1.3x)",
              f"{swollen:.3f} against {radius0:.3f}", swollen > 1.3 * radius0)
    fig.check("and adopts a spherical shape (kappa_s even to 15% over the inner half of the growth zone)",
              f"{evenness:.3f}", evenness < 0.15)
    neck = float(p["kappa_s"][-1])
    fig.numbers["kappa_s at the end of the growth zone (the neck at the stalk)"] = neck
    fig.notes.append(f"The neck where the swollen tip meets the stalk is NOT resolved and not claimed: kappa_s at the "
                     f"zone's end is {neck:.3g} at {len(p['s'])} points and sharpens with the points (-10.9 at 21, "
                     "-15.3 at 41, -18.5 at 81 points, measured): the neck tends to a corner. The checks above use the "
                     "inner half of the zone, which has converged.")

    def extra(ax):
        ax.plot(p["s"], p["kappa_s"], label="kappa_s")
        ax.plot(p["s"], p["kappa_theta"], label="kappa_theta")
        ax.set_xlabel("s")
        ax.set_title("final curvatures")
        ax.legend()

    _outline_panel(ctx, fig, res, "fig10b", "Fig. 10B: the growth-zone boundary stops at t = 1 (phycomyces.toml)",
                   extra)
    return fig


def figure_10c(ctx: Context) -> Figure:
    fig = Figure("10C", TITLES["10C"], QUOTES["10C"])
    res = ctx.run(SCENARIOS / "acetabularia.toml", allow_failed=True)
    p = res.profile
    t, kpole, _ = _pole_curvatures(res)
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
        from .core.geometry import three_point_curvature

        plt = _plt()
        cmap = plt.get_cmap("viridis")
        snaps = res.run.snapshots
        for snap in snaps:
            n = snap.growth_points
            s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(snap.r[:n]), np.diff(snap.z[:n])))))
            ax.plot(s, three_point_curvature(snap.r[:n], snap.z[:n]), color=cmap(snap.time / max(snaps[-1].time, 1e-12)),
                    lw=0.9)
        ax.axhline(flank / 3.0, color="k", ls=":", lw=0.8, label="a third of the final flank maximum")
        ax.set_xlabel("s")
        ax.set_ylabel("kappa_s")
        ax.set_title("kappa_s along the meridian in time (colour: t)")
        ax.legend(fontsize=7)

    _outline_panel(ctx, fig, res, "fig10c", "Fig. 10C: the extensibility maximum moves to the flank "
                   "(acetabularia.toml)", extra)
    return fig


def figure_10d(ctx: Context) -> Figure:
    fig = Figure("10D", TITLES["10D"], QUOTES["10D"])
    res = ctx.run(SCENARIOS / "pulsatile.toml")
    h = res.history
    late = h["t"] >= 0.5 * h["t"][-1]
    speed = h["tip_speed"][late]
    t, kpole, r_end = _pole_curvatures(res)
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

    _outline_panel(ctx, fig, res, "fig10d", "Fig. 10D: the extensibility rescaled in time (pulsatile.toml)", extra)
    return fig


BEAD_POINTS = 41  # the points from which the bead count of Fig. 10E has converged


def _shank_radius(res) -> np.ndarray:
    """r along the shank of a run's last outline (grown during the run from the base up)."""
    _, r, _ = res.outlines[-1]
    return np.asarray(r[res.run.snapshots[-1].growth_points:], dtype=float)


def bead_count(r_shank) -> int:
    """Beads: the interior local maxima of the shank radius."""
    rr = np.asarray(r_shank, dtype=float)
    return int(np.sum((rr[1:-1] > rr[:-2]) & (rr[1:-1] > rr[2:])))


def figure_10e(ctx: Context) -> Figure:
    fig = Figure("10E", TITLES["10E"], QUOTES["10E"])
    res = ctx.run(SCENARIOS / "beaded.toml")
    rr = _shank_radius(res)
    amp = float((rr.max() - rr.min()) / rr.mean()) if len(rr) else 0.0
    # The count has converged at 41 points (3 beads at 41 and at 81, 4 at 21: measured), so it is
    # taken at 41 points or more whatever the settings.
    counted = res if ctx.settings.points >= BEAD_POINTS else ctx.run(
        SCENARIOS / "beaded.toml", {"numerics.points": BEAD_POINTS, "numerics.tolerance": 1e-6})
    beads = bead_count(_shank_radius(counted))
    fig.numbers.update({"shank radius, min and max": f"{rr.min():.3f}, {rr.max():.3f}" if len(rr) else "-",
                        f"local maxima of the shank radius (beads), at {max(ctx.settings.points, BEAD_POINTS)} "
                        "points": beads,
                        "beads at this figure's points": bead_count(rr)})
    fig.check("the shank is beaded: its radius varies by more than 10%", f"(max - min) / mean = {amp:.3f}", amp > 0.10)
    fig.check(f"with at least two beads (counted at {max(ctx.settings.points, BEAD_POINTS)} points, where the count "
              "has converged: 3 at 41 and 81 points)", f"{beads} local maxima", beads >= 2)
    _outline_panel(ctx, fig, res, "fig10e", "Fig. 10E: two extensibility profiles alternate (beaded.toml)")
    return fig


# ----------------------------------------------------------------------------- Fig. 11


def flow_coupling_check(S, A, nu_expected, tol: float = 2e-3) -> tuple[str, bool]:
    """Fig. 11, a transversely isotropic wall: Eq. 11 gives back its flow coupling from the run's
    own stress and strain-rate anisotropies, nu = (A - S) / (A + S) = the scenario's nu(s) at every
    growing point (the apex, S = A = 0, excluded), and the points lie in the wedge 0 <= nu < 1.
    A run whose strain rates came from another wall (an isotropic one, nu = 1/2) fails."""
    from .analysis.anisotropy import implied_flow_coupling, in_transverse_wedge

    S, A, nu_expected = (np.asarray(v, dtype=float) for v in (S, A, nu_expected))
    nu = implied_flow_coupling(S, A)
    ok = np.isfinite(nu) & (np.abs(S) + np.abs(A) > 1e-6)
    worst = float(np.max(np.abs(nu[ok] - nu_expected[ok]))) if ok.any() else math.inf
    inside = int(np.sum(in_transverse_wedge(S, A)))
    return (f"largest |nu(Eq. 11) - nu(s)| {worst:.2g} over {int(ok.sum())} points; {inside} of {len(S)} in the wedge",
            bool(ok.any()) and worst <= tol and inside == len(S))


def anisotropic_check(S, A) -> tuple[str, bool]:
    """Fig. 11, a fully anisotropic (Hill) wall: some of its growing points lie where no
    transversely isotropic wall can (meridional contraction, A > 1 or A < S for S > 0: region
    'full' or 'negative-nu'), at least a tenth of them. An isotropic wall (A = 3 S) fails."""
    from .analysis.anisotropy import region

    reg = region(np.asarray(S, dtype=float), np.asarray(A, dtype=float))
    out = int(np.sum(reg != "transverse"))
    return f"{out} of {len(reg)} points outside the wedge", len(reg) > 0 and out >= max(1, len(reg) // 10)


def figure_11(ctx: Context) -> Figure:
    """Anisotropy space: a transversely isotropic run (Fig. 9, nu rising), the Hill-wall run
    nitella.toml and the observed cells (an illustrative example file unless ``--observed``)."""
    from .analysis.anisotropy import (curve_rows, plot_anisotropy, read_observations, run_curve, view_limits,
                                      write_curves_csv)

    fig = Figure("11", TITLES["11"], QUOTES["11"])
    observed = ctx.observed or OBSERVED_EXAMPLE
    runs = [("fig9 (nu 0 -> 0.5)", ctx.run(SCENARIOS / "fig9.toml")), ("nitella (Hill wall)", ctx.run(SCENARIOS / "nitella.toml"))]
    with tempfile.TemporaryDirectory(prefix="tipcli-fig11-") as tmp:
        curves = []
        for label, res in runs:
            folder = Path(tmp) / label.split()[0]
            res.write(folder, plots=False)
            curves.append(run_curve(folder, label=label))
    obs = read_observations(observed)
    s_range, _ = view_limits(curves, obs)
    write_curves_csv(ctx.work / "fig11-anisotropy.csv", curve_rows(curves, obs, s_range))
    plot_anisotropy(curves, obs, ctx.work / "fig11.png")
    fig.files += ["fig11.png", "fig11-anisotropy.csv"]
    transverse, hill = curves
    t_in = int(np.sum(transverse.regions == "transverse"))
    h_out = int(np.sum(hill.regions == "full"))
    fig.numbers["fig9 points in the transversely isotropic wedge"] = f"{t_in} of {len(transverse.S)}"
    fig.numbers["nitella points outside it (fully anisotropic only)"] = f"{h_out} of {len(hill.S)}"
    fig.numbers["largest S of the tip runs (expected up to 1/3 at the equator)"] = \
        f"{max(float(transverse.S.max()), float(hill.S.max())):.3f}"
    for o in obs:
        fig.numbers[f"observed {o.name}"] = f"S = {o.S:.3g}, A = {o.A:.3g}: {o.region}"
    fig9 = runs[0][1].profile
    nu_expected = np.interp(transverse.s, np.asarray(fig9["s"], dtype=float), np.asarray(fig9["flow_coupling"], dtype=float))
    fig.check("a transversely isotropic wall lies in the wedge on the line of its own flow coupling (Eq. 11 gives "
              "back the scenario's nu(s) from the run's S and A at every growing point)",
              *flow_coupling_check(transverse.S, transverse.A, nu_expected))
    fig.check("a fully anisotropic (Hill) wall reaches the region no transversely isotropic wall can "
              "(meridional extension under S > 0, as in Nitella; at least a tenth of its growing points)",
              *anisotropic_check(hill.S, hill.A))
    fig.check("the stress anisotropy of a tip stays at or below 1/3",
              f"max S {max(float(transverse.S.max()), float(hill.S.max())):.4f}",
              max(float(transverse.S.max()), float(hill.S.max())) <= 1.0 / 3.0 + 1e-3)
    if ctx.observed is None:
        fig.notes.append(f"The observed points come from {OBSERVED_EXAMPLE.relative_to(ROOT)}, an ILLUSTRATIVE "
                         "example file (not the paper's data, which is not in its text); give your own with "
                         "--observed CELLS.csv (columns name,S,A).")
    else:
        fig.notes.append(f"Observed points from {ctx.observed}.")
    return fig


FIGURES: dict = {"5": figure_5, "6": figure_6, "7": figure_7, "8": figure_8, "9": figure_9, "10A": figure_10a,
                 "10B": figure_10b, "10C": figure_10c, "10D": figure_10d, "10E": figure_10e, "11": figure_11}


def normalize_ids(ids) -> list:
    """Figure ids in the paper's order; '10' means 10A-10E; raises ValueError for unknown ones."""
    if not ids:
        return list(FIGURE_IDS)
    wanted = set()
    for raw in ids:
        key = str(raw).strip().upper().removeprefix("FIG.").removeprefix("FIG").strip()
        if key == "10":
            wanted.update(i for i in FIGURE_IDS if i.startswith("10"))
        elif key in FIGURES:
            wanted.add(key)
        else:
            raise ValueError(f"unknown figure {raw!r} (known: {', '.join(FIGURE_IDS)}, or 10 for 10A-10E)")
    return [i for i in FIGURE_IDS if i in wanted]


def make_figures(ids, work: Path, settings: Settings, observed: Optional[Path] = None,
                 log: Callable[[str], None] = lambda m: None) -> list:
    """Make the figures ``ids`` into ``work``; returns their ``Figure`` records. A figure whose
    runs fail is returned with one failing check that says why (the others still run)."""
    import time

    ctx = Context(work, settings, observed, log)
    out = []
    for fid in normalize_ids(ids):
        start = time.perf_counter()
        try:
            fig = FIGURES[fid](ctx)
        except PaperError as exc:
            fig = Figure(fid, TITLES[fid], QUOTES[fid], error=str(exc))
            fig.check("the figure could be made", str(exc), False)
        fig.seconds = time.perf_counter() - start
        log(f"Fig. {fid}: {'holds' if fig.holds else 'DOES NOT HOLD'} ({fig.seconds:.1f} s)")
        out.append(fig)
    return out


def _cell(text: str) -> str:
    """Text for a Markdown table cell (a "|" would end the cell)."""
    return str(text).replace("|", "\\|")


def index_markdown(figures: list, settings: Settings) -> str:
    """DIR/index.md: each figure beside the paper's words, the measured numbers and a verdict."""
    held = sum(f.holds for f in figures)
    lines = ["# Dumais et al. (2006), regenerated by tipcli", "",
             f"Settings: {settings.describe()}. {held} of {len(figures)} figures hold every claim checked.", "",
             "| figure | title | verdict |", "|---|---|---|"]
    for f in figures:
        lines.append(f"| [Fig. {f.id}](#fig-{f.id.lower()}) | {f.title} | {'holds' if f.holds else 'does not hold'} |")
    for f in figures:
        lines += ["", f"## Fig. {f.id}: {f.title}", f'<a id="fig-{f.id.lower()}"></a>', "",
                  f"> {f.quote} (Dumais et al. 2006)", ""]
        for name in f.files:
            if name.endswith(".png"):
                lines += [f"![Fig. {f.id}]({name})", ""]
        if f.numbers:
            lines += ["| measured | value |", "|---|---|"]
            lines += [f"| {_cell(k)} | {_cell(_fmt(v, 6))} |" for k, v in f.numbers.items()]
            lines.append("")
        for c in f.checks:
            lines.append(f"- **{'holds' if c.holds else 'does not hold'}**: {c.claim}: {c.measured}")
        lines.append("")
        lines.append(f"**Verdict: the claim {'holds' if f.holds else 'does not hold'}.**")
        for note in f.notes:
            lines += ["", f"Note: {note}"]
        tables = [n for n in f.files if not n.endswith(".png")]
        if tables:
            lines += ["", "Data: " + ", ".join(f"[{n}]({n})" for n in tables)]
    return "\n".join(lines) + "\n"


def paper_record(figures: list, settings: Settings) -> dict:
    """paper.json: every figure's checks and numbers, with provenance."""
    from .provenance import provenance

    return {"settings": {"quick": settings.quick, "scheme": "spectral", "points": settings.points,
                         "tolerance": settings.tolerance},
            "figures": [{"id": f.id, "title": f.title, "holds": f.holds, "seconds": f.seconds, "files": f.files,
                         "numbers": {k: v if isinstance(v, (int, float, str)) else str(v) for k, v in f.numbers.items()},
                         "checks": [{"claim": c.claim, "measured": c.measured, "holds": c.holds} for c in f.checks],
                         "notes": f.notes} for f in figures],
            "provenance": provenance()}


def write_paper(folder, figures_ids, settings: Settings, observed: Optional[Path] = None,
                log: Callable[[str], None] = lambda m: None) -> tuple:
    """Make the figures in a scratch folder, then write them, index.md and paper.json into the
    claimed output ``folder`` (tipcli.output.writer.write_folder); returns (folder, figures)."""
    import shutil

    from .output.writer import write_folder, write_json

    with tempfile.TemporaryDirectory(prefix="tipcli-paper-") as tmp:
        work = Path(tmp)
        figures = make_figures(figures_ids, work, settings, observed, log)

        def fill(stage: Path) -> list:
            write_json(stage / "paper.json", paper_record(figures, settings))
            (stage / "index.md").write_text(index_markdown(figures, settings), encoding="utf-8")
            for f in figures:
                for name in f.files:
                    if (work / name).is_file():
                        shutil.copyfile(work / name, stage / name)
            return []

        written = write_folder(folder, "paper", fill)
    return written, figures
