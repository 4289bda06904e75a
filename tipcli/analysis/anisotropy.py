"""The anisotropy space of the paper's Fig. 11: strain-rate anisotropy A against stress anisotropy S.

    S = (sigma_theta - sigma_s) / (sigma_theta + sigma_s),   A = (eps_theta - eps_s) / (eps_theta + eps_s)

A transversely isotropic wall with flow coupling nu lies on the line A = S (1 + nu) / (1 - nu)
(Eq. 17), so a point (S, A) implies nu = (A - S) / (A + S) (Eq. 11). Which wall can reach a point:

- ``transverse``: 0 <= nu < 1, i.e. A / S >= 1. For S > 0 the wedge between the line A = S
  (nu = 0) and the A axis (nu -> 1); for S < 0 its mirror image, between A = S and A -> -inf.
  The isotropic wall (nu = 1/2) is the line A = 3 S inside it. At S = 0 (the pole) a
  transversely isotropic wall can only have A = 0.
- ``negative-nu``: 0 < A / S < 1, i.e. -1 < nu < 0: reachable by a transversely isotropic wall
  whose flow coupling is negative, which is admissible (the effective stress stays positive
  definite) but not what walls of tip-growing cells show.
- ``full``: A / S <= 0 (A and S of opposite signs, or A != 0 where S = 0): no transversely
  isotropic wall reaches it (|nu| >= 1); only a fully anisotropic (Hill F, G, H) wall does.
"""
from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..core.constitutive import strain_rate_anisotropy
from ..common.tables import column_name, split_header
from ..common.units import Units
from ..core.equilibrium import stress_anisotropy

REGIONS = ("transverse", "negative-nu", "full")
REGION_LABELS = {
    "transverse": "transversely isotropic wall, 0 <= nu < 1",
    "negative-nu": "transversely isotropic only with nu < 0",
    "full": "fully anisotropic wall only (Hill F, G, H)",
}


class AnisotropyError(ValueError):
    """A run directory or an observations file cannot be read."""


def implied_flow_coupling(S, A) -> np.ndarray:
    """Eq. 11: nu = (A - S) / (A + S); nan where A + S = 0."""
    S = np.asarray(S, dtype=float)
    A = np.asarray(A, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(A + S != 0, (A - S) / (A + S), np.nan)


def region(S, A, tol: float = 1e-9) -> np.ndarray:
    """Classify points (S, A): 'transverse', 'negative-nu' or 'full' (see the module docstring).

    ``tol`` is an absolute tolerance: |S|, |A| <= tol is the apex (the pole of any wall, where
    S = A = 0) and counts as transverse; the boundary A = S is widened by tol.
    """
    S = np.atleast_1d(np.asarray(S, dtype=float))
    A = np.atleast_1d(np.asarray(A, dtype=float))
    out = np.full(S.shape, "full", dtype=object)
    apex = (np.abs(S) <= tol) & (np.abs(A) <= tol)
    pos = S > tol
    neg = S < -tol
    # S > 0: transverse for A >= S, negative-nu for 0 < A < S; S < 0 mirrored.
    out[pos & (A >= S - tol)] = "transverse"
    out[pos & (A > tol) & (A < S - tol)] = "negative-nu"
    out[neg & (A <= S + tol)] = "transverse"
    out[neg & (A < -tol) & (A > S + tol)] = "negative-nu"
    out[apex] = "transverse"
    return out


def in_transverse_wedge(S, A, tol: float = 1e-9) -> np.ndarray:
    """True where a transversely isotropic wall with 0 <= nu < 1 reaches (S, A)."""
    return region(S, A, tol) == "transverse"


@dataclass
class RunCurve:
    """(S, A) along one run's final meridian, growing points only."""

    label: str
    directory: Path
    s: np.ndarray
    S: np.ndarray
    A: np.ndarray
    skipped: int
    wall: str = "transverse"
    units: dict = field(default_factory=dict)
    s_unit: Optional[str] = None  # the unit of s (profile.csv's header, else summary.json's); None: not known

    @property
    def nu(self) -> np.ndarray:
        return implied_flow_coupling(self.S, self.A)

    @property
    def regions(self) -> np.ndarray:
        return region(self.S, self.A, tol=1e-9)


def _read_profile(path: Path) -> tuple[dict, dict]:
    """profile.csv's columns by name and each column's unit in its header (None: a bare name)."""
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise AnisotropyError(f"{path}: empty file")
    parts = [split_header(h) for h in rows[0]]  # "s [um]" -> ("s", "um") (docs/outputs.md)
    header = [name for name, _ in parts]
    need = ("s", "sigma_s", "sigma_theta", "eps_s", "eps_theta")
    missing = [c for c in need if c not in header]
    if missing:
        raise AnisotropyError(f"{path}: missing column(s) {', '.join(missing)}")
    cols = {h: [] for h in header}
    for row in rows[1:]:
        if not row:
            continue
        for h, v in zip(header, row):
            try:
                cols[h].append(float(v) if v.strip() else math.nan)
            except ValueError:
                cols[h].append(math.nan)
    return {h: np.array(v, dtype=float) for h, v in cols.items()}, dict(parts)


def run_curve(run_dir, label: Optional[str] = None, growth_tol: float = 1e-9) -> RunCurve:
    """Read RUN_DIR/profile.csv and compute S and A at every growing point.

    Points where the wall does not grow (both strain rates zero: no extensibility, or the
    effective stress below the yield stress) have no defined A and are skipped, as are points
    with eps_s + eps_theta = 0 (A infinite) or non-positive sigma_s + sigma_theta.
    ``growth_tol`` is relative to the largest |eps_s| + |eps_theta| of the run.
    """
    d = Path(run_dir)
    from ..common.tables import file_problem

    prof = d / "profile.csv"
    if file_problem(prof) is not None:
        raise AnisotropyError(f"{d}: no profile.csv (is it a tipcli run directory of a run that finished?)")
    p, header_units = _read_profile(prof)
    s, ss, st, es, et = (p[k] for k in ("s", "sigma_s", "sigma_theta", "eps_s", "eps_theta"))
    mag = np.abs(es) + np.abs(et)
    ok = np.isfinite(mag) & np.isfinite(ss) & np.isfinite(st)
    top = float(np.max(mag[ok])) if ok.any() else 0.0
    grow = ok & (mag > growth_tol * top) & (top > 0) & (np.abs(es + et) > growth_tol * max(top, 1e-300)) \
        & ((ss + st) > 0)
    S = stress_anisotropy(ss[grow], st[grow])
    A = strain_rate_anisotropy(es[grow], et[grow])
    name = label
    wall = "transverse"
    units = {}
    summary = d / "summary.json"
    if summary.is_file():
        try:
            info = json.loads(summary.read_text(encoding="utf-8"))
            scen = info.get("scenario") or {}
            if name is None:
                name = scen.get("name")
            if isinstance(scen.get("wall"), dict) and "full" in scen["wall"]:
                wall = "full"
            units = info.get("units") or {}
        except (OSError, ValueError):
            pass
    s_unit = header_units.get("s") or _length_unit(units)
    return RunCurve(label=name or d.name, directory=d, s=s[grow], S=S, A=A, skipped=int((~grow).sum()),
                    wall=wall, units=units if isinstance(units, dict) else {}, s_unit=s_unit)


def _length_unit(units) -> Optional[str]:
    """The unit of length of summary.json's ``units``: a table (a run, a steady state) or a unit
    system's name (an inferred folder); None when it says none."""
    if isinstance(units, dict):
        return units.get("length")
    if isinstance(units, str) and units in ("um-MPa-min", "nondimensional"):
        return Units(units)["length"]
    return None


@dataclass
class Observation:
    name: str
    S: float
    A: float

    @property
    def region(self) -> str:
        return str(region([self.S], [self.A], tol=1e-12)[0])


# whole: a validator of one CSV file, one check per column and row problem
def read_observations(path) -> list[Observation]:
    """Observed cells from a CSV with columns name,S,A (lines starting with # are skipped)."""
    from ..common.tables import file_problem

    path = Path(path)
    problem = file_problem(path)
    if problem is not None:
        raise AnisotropyError(f"{path}: observations file {problem}")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of the header
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise AnisotropyError(f"{path}: cannot read: {exc}") from None
    reader = csv.DictReader(lines)
    header = [column_name(h) for h in (reader.fieldnames or [])]
    missing = [c for c in ("name", "S", "A") if c not in header]
    if missing:
        named = len(header) <= 20 and all(re.match(r"^[A-Za-z_][A-Za-z0-9_ .()-]{0,31}$", h) for h in header)
        has = f"header is {','.join(header)}" if named and header else "its first line is not a header of column names"
        raise AnisotropyError(f"{path}: needs columns name,S,A named in its first line; {has}")
    reader.fieldnames = header
    out = []
    for i, row in enumerate(reader, start=2):
        try:
            S, A = float(row["S"]), float(row["A"])
        except (TypeError, ValueError):
            raise AnisotropyError(f"{path}: row {i}: S and A must be numbers") from None
        if not (math.isfinite(S) and math.isfinite(A)):
            raise AnisotropyError(f"{path}: row {i}: S and A must be finite")
        out.append(Observation(name=(row["name"] or "").strip() or f"row {i}", S=S, A=A))
    return out


# ----------------------------------------------------------------------------- outputs


def view_limits(curves, observations) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits that show the reference lines and every point (A capped at |A| <= 5)."""
    S = [c.S for c in curves] + [np.array([o.S for o in observations])]
    A = [c.A for c in curves] + [np.array([o.A for o in observations])]
    S = np.concatenate([np.asarray(x, dtype=float) for x in S]) if S else np.empty(0)
    A = np.concatenate([np.asarray(x, dtype=float) for x in A]) if A else np.empty(0)
    s_lo, s_hi = min(-0.1, *(S.tolist() or [0.0])), max(0.4, *(S.tolist() or [0.0]))
    a_lo, a_hi = min(-1.0, *(A.tolist() or [0.0])), max(1.5, *(A.tolist() or [0.0]))
    pad_s, pad_a = 0.05 * (s_hi - s_lo), 0.05 * (a_hi - a_lo)
    return (s_lo - pad_s, s_hi + pad_s), (max(a_lo - pad_a, -5.0), min(a_hi + pad_a, 5.0))


LINES = {"isotropic wall (nu = 1/2): A = 3S": 3.0, "nu = 0: A = S": 1.0}


def arc_length_unit(curves) -> str:
    """The unit of anisotropy.csv's ``s``: the runs' unit of length (the first run's that is known
    where they differ; "1" where none is known)."""
    return next((c.s_unit for c in curves if c.s_unit is not None), "1")


def curve_rows(curves, observations, s_range, s_unit: Optional[str] = None) -> list[tuple]:
    """Rows of the CSV: curve, kind, s, S, A, nu_implied, region. With ``s_unit``, s is left empty
    for a run whose arc length is in another unit (or an unknown one): one column, one unit."""
    rows = []
    for c in curves:
        keep_s = s_unit is None or c.s_unit == s_unit
        for s, S, A, nu, reg in zip(c.s, c.S, c.A, c.nu, c.regions):
            rows.append((c.label, "run", s if keep_s else None, S, A, nu, reg))
    for o in observations:
        rows.append((o.name, "observed", None, o.S, o.A, float(implied_flow_coupling(o.S, o.A)), o.region))
    for name, slope in LINES.items():
        for S in np.linspace(s_range[0], s_range[1], 21):
            rows.append((name, "line", None, S, slope * S, (slope - 1.0) / (slope + 1.0), "transverse"))
    return rows


CURVE_COLUMNS = ("curve", "kind", "s", "S", "A", "nu_implied", "region")


def curve_units(s_unit: str) -> dict:
    """The units of anisotropy.csv's numeric columns: s in the runs' unit of length, the
    anisotropies and the implied flow coupling pure numbers (curve, kind, region: text)."""
    return {"s": s_unit, "S": "1", "A": "1", "nu_implied": "1"}


def write_curves_csv(path: Path, rows, s_unit: str = "1") -> None:
    """anisotropy.csv (``curve_rows``), its header ``name [unit]`` (docs/outputs.md); ``s_unit``:
    the unit of its s column (``arc_length_unit``)."""
    from ..output.columns import headers

    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, str):
            return v
        v = float(v)
        return f"{v:.10g}" if math.isfinite(v) else ""

    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(headers(CURVE_COLUMNS, curve_units(s_unit)))
        for row in rows:
            w.writerow([fmt(x) for x in row])


# whole: one figure drawn layer by layer (regions, curves, points, labels)
def plot_anisotropy(curves, observations, path: Path, title: Optional[str] = None) -> None:
    from ..output.plots import literal

    """The Fig. 11 plane with the regions shaded, the runs as curves and the observations as points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    (s_lo, s_hi), (a_lo, a_hi) = view_limits(curves, observations)
    big = 1e3
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    ax.add_patch(plt.Rectangle((s_lo, a_lo), s_hi - s_lo, a_hi - a_lo, color="#fbe3d6", zorder=0, lw=0))
    wedge = dict(color="#cfe3f5", zorder=1, lw=0)
    ax.fill([0, big, 0], [0, big, big], **wedge)       # S > 0: between A = S and the A axis
    ax.fill([0, -big, 0], [0, -big, -big], **wedge)    # S < 0: the mirror image
    band = dict(facecolor="none", edgecolor="#9aa5b1", hatch="///", lw=0, zorder=1)
    ax.fill([0, big, big], [0, 0, big], **band)         # 0 < A < S: nu < 0
    ax.fill([0, -big, -big], [0, 0, -big], **band)
    S_line = np.array([-big, big])
    ax.plot(S_line, 3.0 * S_line, color="k", lw=1.6, zorder=3)
    ax.plot(S_line, S_line, color="#2b5c8a", lw=1.2, ls="--", zorder=3)
    for nu in (0.25, 0.75, 0.9):
        k = (1 + nu) / (1 - nu)
        ax.plot(S_line, k * S_line, color="#2b5c8a", lw=0.5, ls=":", zorder=2)
        x = min(s_hi * 0.92, a_hi * 0.92 / k)
        ax.text(x, k * x, f"nu={nu:g}", fontsize=7, color="#2b5c8a", ha="right", va="bottom")
    ax.axhline(0, color="0.5", lw=0.6, zorder=2)
    ax.axvline(0, color="0.5", lw=0.6, zorder=2)
    ax.axvline(1.0 / 3.0, color="0.6", lw=0.6, ls=(0, (1, 3)), zorder=2)
    ax.axhline(1.0, color="0.6", lw=0.6, ls=(0, (1, 3)), zorder=2)
    ax.text(s_lo + 0.01 * (s_hi - s_lo), 1.0, "A > 1: the meridian contracts (eps_s < 0)", fontsize=7,
            color="0.4", va="bottom")
    ax.text(1.0 / 3.0, a_hi - 0.02 * (a_hi - a_lo), "cylinder S = 1/3 ", fontsize=7, color="0.4", rotation=90,
            va="top", ha="right")

    colors = plt.get_cmap("tab10")
    for k, c in enumerate(curves):
        outside = int(np.sum(c.regions != "transverse"))
        ax.plot(c.S, c.A, "-o", ms=3, lw=1.3, color=colors(k % 10), zorder=5,
                label=f"{literal(c.label)} ({len(c.S)} growing points, {outside} outside the wedge)")
        if len(c.S):
            ax.plot(c.S[0], c.A[0], marker="s", ms=5, color=colors(k % 10), zorder=6)
    for o in observations:
        ax.plot(o.S, o.A, marker="D", ms=6, color="k", mfc="gold", zorder=7, ls="none")
        ax.annotate(literal(o.name), (o.S, o.A), textcoords="offset points", xytext=(5, 4), fontsize=8, zorder=7)

    ax.text(0.02, 0.97, "full anisotropy only", transform=ax.transAxes, fontsize=8, color="#a4512a",
            va="top")
    ax.text(0.98, 0.03, "full anisotropy only", transform=ax.transAxes, fontsize=8, color="#a4512a",
            ha="right")
    ax.set_xlim(s_lo, s_hi)
    ax.set_ylim(a_lo, a_hi)
    ax.set_xlabel("stress anisotropy S = (sigma_theta - sigma_s) / (sigma_theta + sigma_s)")
    ax.set_ylabel("strain-rate anisotropy A = (eps_theta - eps_s) / (eps_theta + eps_s)")
    ax.set_title(literal(title) if title else "anisotropy space (Dumais et al. 2006, Fig. 11)")
    handles, labels = ax.get_legend_handles_labels()
    extra = [
        plt.Line2D([], [], color="k", lw=1.6, label="isotropic wall, nu = 1/2: A = 3S"),
        plt.Line2D([], [], color="#2b5c8a", lw=1.2, ls="--", label="nu = 0: A = S"),
        Patch(facecolor="#cfe3f5", label=REGION_LABELS["transverse"]),
        Patch(facecolor="white", edgecolor="#9aa5b1", hatch="///", label=REGION_LABELS["negative-nu"]),
        Patch(facecolor="#fbe3d6", label=REGION_LABELS["full"]),
    ]
    if observations:
        extra.append(plt.Line2D([], [], marker="D", color="k", mfc="gold", ls="none", label="observed cells"))
    if curves:
        extra.append(plt.Line2D([], [], marker="s", color="0.3", ls="none", ms=5, label="pole end of a run's curve"))
    ax.legend(handles=extra + handles, frameon=True, framealpha=0.9, fontsize=7, loc="upper left",
              bbox_to_anchor=(1.02, 1.0))
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def anisotropy_report(run_dirs, observed=None, out=Path("runs") / "anisotropy") -> dict:
    """Read the runs (and observations), write anisotropy.png, anisotropy.csv and summary.json
    into the folder ``out`` (a claimed OutputFolder or a path); return what was found."""
    from ..output.plots import draw_figures
    from ..output.writer import write_folder, write_json
    from ..extensions.provenance import provenance

    if not run_dirs:
        raise AnisotropyError("give at least one run folder (each with the profile.csv of a finished run)")
    curves = [run_curve(d) for d in run_dirs]
    labels = [c.label for c in curves]
    for c in curves:  # two runs of the same scenario: tell them apart by their directories
        if labels.count(c.label) > 1:
            c.label = f"{c.label} ({c.directory})"
    observations = read_observations(observed) if observed is not None else []
    s_range, _ = view_limits(curves, observations)
    s_unit = arc_length_unit(curves)
    other = [c.label for c in curves if c.s_unit != s_unit]
    notes = [f"s is in {s_unit}; left empty in anisotropy.csv for runs in other units: {', '.join(other)}"] \
        if other else []

    def fill(stage: Path) -> list:
        write_curves_csv(stage / "anisotropy.csv", curve_rows(curves, observations, s_range, s_unit), s_unit)
        write_json(stage / "summary.json", {"runs": [str(d) for d in run_dirs],
                                            "observed": str(observed) if observed is not None else None,
                                            "columns": {"anisotropy.csv": curve_units(s_unit)}, "notes": notes,
                                            "provenance": provenance()})
        return draw_figures((("anisotropy.png", lambda path: plot_anisotropy(curves, observations, path)),), stage)

    folder = write_folder(out, "anisotropy", fill)
    out_png, out_csv = folder.path / "anisotropy.png", folder.path / "anisotropy.csv"
    runs = []
    for c in curves:
        reg = c.regions
        runs.append({"label": c.label, "points": int(len(c.S)), "skipped": c.skipped,
                     **{r: int(np.sum(reg == r)) for r in REGIONS},
                     "S_range": [float(c.S.min()), float(c.S.max())] if len(c.S) else None,
                     "A_range": [float(c.A.min()), float(c.A.max())] if len(c.A) else None})
    return {"png": out_png, "csv": out_csv, "folder": folder, "runs": runs, "notes": notes,
            "observed": [{"name": o.name, "S": o.S, "A": o.A, "region": o.region} for o in observations]}
