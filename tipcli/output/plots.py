"""The run's figures: shape.png, curvature.png, convergence.png (matplotlib, no display).

The run's figures are matplotlib ``Figure`` objects made directly, not through pyplot: no
pyplot import (a tenth of a second in a figure process), no figure left in a user's pyplot
session, no change of its backend. The other figures of tipcli (steady states, sweeps, studies)
are made through ``_plt()``, pyplot with the Agg backend.
"""
from __future__ import annotations

import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def load_matplotlib() -> None:
    """Import what the run's figures are drawn with (a figure process does it first of all)."""
    import matplotlib.backends.backend_agg  # noqa: F401 - savefig's PNG canvas
    import matplotlib.colorbar  # noqa: F401
    import matplotlib.figure  # noqa: F401


def _figure(**kwargs):
    """A matplotlib Figure of its own (not through pyplot)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def _close(fig) -> None:
    """Release ``fig``: a figure made through pyplot is closed there; one made directly
    (``_figure``) is only dropped."""
    if getattr(fig.canvas, "manager", None) is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)


def _units(sc, kind):
    """`` (um)`` after an axis label; `` (1)`` in a nondimensional scenario."""
    return f" ({sc.unit(kind)})"


def literal(text) -> str:
    """User text (a scenario name, a description, a label) for a figure, shown as written:
    a dollar sign is escaped so that matplotlib never parses it as mathtext."""
    return str(text).replace("$", r"\$")


PNG = {"dpi": 130, "pil_kwargs": {"compress_level": 1}}  # fast zlib: the pixels are the same
# A title at a fixed height above its axes: matplotlib otherwise measures every tick label of
# the axes to place it (a third of a figure's drawing time).
TITLE = {"y": 1.0, "pad": 6.0}
SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _save(fig, path: Path, tight: bool = True) -> None:
    """Write ``fig`` as PNG and close it. ``tight=False`` for a figure laid out by ``_margins``:
    the tight bounding box costs a second full draw. ``path`` None: kept as it is (``figures``)."""
    if path is None:
        return
    try:
        if tight:
            fig.savefig(path, dpi=PNG["dpi"], bbox_inches="tight")
        else:
            fig.savefig(path, **PNG)
    finally:
        _close(fig)


def _margins(fig, left: float, right: float, bottom: float, top: float, **space) -> None:
    """Fixed margins in inches (the layout of the run's figures, drawn once)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, bottom=bottom / h, top=1.0 - top / h, **space)


def _colorbar(fig, sm, label: str, right: float, height: float = 0.8):
    """A colour bar in the right margin (``right`` inches wide), ``height`` of the axes' span."""
    w, h = fig.get_size_inches()
    box = fig.subplotpars
    span = box.top - box.bottom
    cax = fig.add_axes((1.0 - (right - 0.12) / w, box.bottom + 0.5 * (1 - height) * span, 0.16 / w, height * span))
    fig.colorbar(sm, cax=cax, label=label)


def power_of_ten(value, pos=None) -> str:
    """Log-axis labels as 10 with a Unicode superscript (10\u207b\u00b3): no mathtext to parse."""
    if not value > 0:
        return ""
    e = np.log10(value)
    if abs(e - round(e)) > 1e-6:
        return ""
    return "10" + str(int(round(e))).translate(SUPERSCRIPT)


def _log_labels(ax) -> None:
    from matplotlib.ticker import FuncFormatter

    ax.yaxis.set_major_formatter(FuncFormatter(power_of_ten))


def _pyplot_figures() -> set:
    """The numbers of the figures open in pyplot (none where pyplot is not imported)."""
    plt = sys.modules.get("matplotlib.pyplot")
    return set(plt.get_fignums()) if plt is not None else set()


def draw_figures(figures, out: Path) -> list[str]:
    """Draw each ``(file name, function(path))`` into ``out``; a figure that fails is skipped and
    named in the returned list of problems, so that one broken figure loses nothing else."""
    problems = []
    for name, draw in figures:
        before = _pyplot_figures()
        try:
            draw(out / name)
        except Exception as exc:  # matplotlib, fonts, a full disk: the tables are already safe
            for number in _pyplot_figures() - before:  # what the failed figure opened through pyplot
                sys.modules["matplotlib.pyplot"].close(number)
            (out / name).unlink(missing_ok=True)
            problems.append(f"{name} not written: {type(exc).__name__}: {exc}")
    return problems


@dataclass
class RunFigures:
    """What the run's figures show, as plain data (picklable: a figure process draws it).

    Lengths and times in the scenario's units; ``units`` maps length, time and speed to their
    unit strings ("1" for a nondimensional scenario)."""

    name: str
    physical: bool
    units: dict
    closed: bool
    snapshots: list          # (time, r, z, growth points) per recorded outline
    history: dict            # arrays t, shape_change, tip_speed and (optionally) error
    final_s: Optional[np.ndarray] = None
    final_kappa_theta: Optional[np.ndarray] = None
    reference: Optional[tuple] = None          # (s, kappa_s) of the analytic steady state
    reference_outline: Optional[tuple] = None  # (r, z) of the scenario's reference outline
    imposed: tuple = ()  # (label, unit, t, values) of each property the scenario varies in time
    curvatures: tuple = ()  # (t, s, kappa_s) of each record of kappa_s over time ([output] fields)

    def unit(self, kind: str) -> str:
        return self.units[kind]

    def suffix(self, kind: str) -> str:
        """`` (um)`` after an axis label; `` (1)`` in a nondimensional scenario."""
        return f" ({self.units[kind]})"


def run_figures(built, result) -> RunFigures:
    """The figures' data of a finished run."""
    sc = built.scenario
    h = result.history
    history = {"t": np.array([row["t"] for row in h], dtype=float),
               "shape_change": np.array([row["shape_change"] for row in h], dtype=float),
               "tip_speed": np.array([row["tip_speed"] for row in h], dtype=float)}
    if h and "error_vs_analytic" in h[0]:
        history["error"] = np.array([row["error_vs_analytic"] for row in h], dtype=float)
    final_s = final_kt = None
    if result.final is not None:
        final_s = np.asarray(result.final_s if result.final_s is not None else built.state.s, dtype=float)
        final_kt = np.asarray(result.final.geom.kappa_theta, dtype=float)
    ref = built.reference
    return RunFigures(
        name=str(sc.name), physical=bool(sc.physical),
        units={k: sc.unit(k) for k in ("length", "time", "speed")}, closed=bool(built.state.closed),
        snapshots=[(float(x.time), np.asarray(x.r), np.asarray(x.z), int(x.growth_points)) for x in result.snapshots],
        history=history, final_s=final_s, final_kappa_theta=final_kt,
        reference=None if ref is None else (np.asarray(ref.s), np.asarray(ref.kappa_s)),
        reference_outline=_reference_outline(sc), imposed=imposed_properties(built, result, history["t"]),
        curvatures=recorded_curvatures(getattr(result, "fields", None)))


def recorded_curvatures(fields: Optional[dict]) -> tuple:
    """(t, s, kappa_s) of each record of the meridional curvature over time, the model's own
    values (``[output] fields`` with kappa_s); () where it was not recorded."""
    if not fields or "kappa_s" not in fields:
        return ()
    out = []
    for t, s, k in zip(fields["t"], fields["arc_length"], fields["kappa_s"]):
        keep = np.isfinite(s)
        out.append((float(t), np.asarray(s[keep]), np.asarray(k[keep])))
    return tuple(out)


IMPOSED_POINTS = 400  # times at which a time-varying property is evaluated for the figure


# whole: one pass over the properties; each is skipped, evaluated, or read from the recorded fields
def imposed_properties(built, result, times) -> tuple:
    """(label, unit, t, values) of each property the scenario varies in time, for the figure
    beside the tip speed: turgor as it is; a wall property along the meridian by its largest
    value (the recorded extensibility where ``[output] fields`` has it)."""
    sc = built.scenario
    times = np.asarray(times, dtype=float)
    if len(times) > IMPOSED_POINTS:
        times = np.linspace(times[0], times[-1], IMPOSED_POINTS)
    S, T = sc.unit("stress"), sc.unit("time")
    ext_unit = "1" if S == "1" else f"1/({S} {T})"
    w = sc.wall
    props = (("turgor", S, sc.cell.turgor, False), ("extensibility, largest along the meridian", ext_unit,
                                                     w.extensibility, True),
             ("flow coupling, largest along the meridian", "1", w.flow_coupling, True),
             ("yield stress, largest along the meridian", S, w.yield_stress, True))
    x = np.linspace(0.0, 1.0, 41)
    out = []
    for label, unit, prop, along in props:
        if prop is None or getattr(prop, "time_constant", True) or not callable(prop):
            continue
        fields = getattr(result, "fields", None) or {}
        try:
            values = np.array([float(np.max(prop(x if along else np.zeros(1), float(t)))) for t in times])
        except Exception:  # noqa: BLE001 - a profile that needs the cell's shape: as recorded, if it was
            if along and label.startswith("extensibility") and "extensibility" in fields:
                out.append((label, unit, np.asarray(fields["t"]), np.nanmax(fields["extensibility"], axis=1)))
            continue
        if np.all(values == values[0]):  # time-varying in form only
            continue
        out.append((label, unit, times, values))
    return tuple(out)


def _reference_outline(sc) -> Optional[tuple]:
    from ..common.outlines import scenario_reference
    from ..common.tables import TableError

    try:
        ref = scenario_reference(sc)
    except TableError:
        return None
    return None if ref is None else (np.asarray(ref[0]), np.asarray(ref[1]))


def plot_run(built, result, out: Path) -> list[str]:
    """shape.png, curvature.png and convergence.png in ``out``; returns the figures that failed."""
    return draw_run_figures(run_figures(built, result), out)


RUN_FIGURES = ("shape.png", "curvature.png", "convergence.png")


def draw_run_figures(data: RunFigures, out: Path, names=RUN_FIGURES, frames: Optional[dict] = None) -> list[str]:
    """Draw the run's figures (those of ``RUN_FIGURES`` named in ``names``) from ``data``;
    returns the figures that failed. ``frames``: frames made before the data (``make_frames``),
    by figure name; a figure without one makes its own, the same way."""
    frames = frames if frames is not None else {}

    def frame(name):
        made = frames.pop(name, None)
        return made if made is not None else FRAMES[name]()

    return draw_figures(tuple(d for d in _drawers(data, frame) if d[0] in names), out)


def _drawers(data: RunFigures, frame) -> tuple:
    """(file name, draw(path)) of each run figure; ``frame(name)`` gives its (figure, axes)."""
    import matplotlib
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    snaps = data.snapshots
    cmap = matplotlib.colormaps["viridis"]
    tmax = max(snaps[-1][0], 1e-300)
    sm = ScalarMappable(cmap=cmap, norm=Normalize(0, tmax))
    return (("shape.png", lambda path: _shape_figure(data, cmap, tmax, sm, path, frame("shape.png"))),
            ("curvature.png", lambda path: _curvature_figure(data, cmap, tmax, sm, path, frame("curvature.png"))),
            ("convergence.png", lambda path: _convergence_figure(data, path, frame("convergence.png"))))


def figures(data: RunFigures, names=RUN_FIGURES) -> dict:
    """The run's figures as matplotlib Figures (made directly, not through pyplot, and not saved),
    by the file name a run folder gives them."""
    made = {}

    def frame(name):
        made[name] = FRAMES[name]()
        return made[name]

    for name, draw in _drawers(data, frame):
        if name in names:
            draw(None)
    return {name: made[name][0] for name in names if name in made}


# Ticks made with a frame, before the data: about as many as a run's figure draws (an axis makes
# more where its data need them and leaves the others undrawn); a log axis has minor ticks too.
FRAME_TICKS = {"major": 9, "minor": 48}


def _ticks(axis, minor: bool = False) -> None:
    axis.get_major_ticks(FRAME_TICKS["major"])
    if minor:
        axis.get_minor_ticks(FRAME_TICKS["minor"])


def _shape_frame():
    """The shape figure before its data: figure, equal-aspect axes and their ticks (the figure is
    sized to the cell when the data are there)."""
    from matplotlib.ticker import MaxNLocator

    fig = _figure(figsize=(7.0, 6.25))
    ax = fig.add_subplot()
    ax.set_aspect("equal", adjustable="box")
    ax.xaxis.set_major_locator(MaxNLocator(3, symmetric=True))
    ax.tick_params(axis="x", labelsize=8)
    _ticks(ax.xaxis)
    _ticks(ax.yaxis)
    return fig, ax


def _curvature_frame():
    """The curvature figure before its data: figure, axes, margins, zero line, title, ticks."""
    fig = _figure(figsize=(6.8, 4.2))
    ax = fig.subplots()
    _margins(fig, 0.8, 1.15, 0.6, 0.4)
    ax.axhline(0, color="0.8", lw=0.6)
    ax.set_title("meridional curvature over time", **TITLE)
    _ticks(ax.xaxis)
    _ticks(ax.yaxis)
    return fig, ax


def _convergence_frame():
    """The convergence figure before its data: two axes sharing time, the upper one logarithmic
    with its labels, the title, the ticks."""
    fig = _figure(figsize=(6.5, 5.5))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    _margins(fig, 0.9, 0.25, 0.6, 0.4, hspace=0.1)
    a1.set_yscale("log")
    _log_labels(a1)
    a1.set_title("convergence", **TITLE)
    for ax in (a1, a2):
        _ticks(ax.xaxis)
    _ticks(a1.yaxis, minor=True)
    _ticks(a2.yaxis)
    return fig, (a1, a2)


FRAMES = {"shape.png": _shape_frame, "curvature.png": _curvature_frame, "convergence.png": _convergence_frame}


def make_frames(names=RUN_FIGURES, ready=lambda: False) -> dict:
    """The frames of the figures ``names`` (what does not depend on a run's data: figures, axes,
    scales, ticks), made while a figure process waits for the data; the costliest first, and no
    more once ``ready()`` says the data have arrived. A frame that fails is left out (the figure
    makes its own, and says what failed)."""
    frames = {}
    for name in ("convergence.png", "curvature.png", "shape.png"):
        if name not in names or ready():
            continue
        try:
            frames[name] = FRAMES[name]()
        except Exception:  # noqa: BLE001 - made again, and named, when the figure is drawn
            pass
    return frames


def import_for_drawing() -> None:
    """Import now what drawing the run's figures imports (the curvature's geometry, the outline
    overlay, Pillow's image formats): a figure process does it while it waits for the data, once
    for itself and the helpers it forks."""
    from PIL import Image

    from ..core import geometry  # noqa: F401
    from ..common import outlines  # noqa: F401

    Image.preinit()


def _shape_figure(data: RunFigures, cmap, tmax, sm, path: Path, frame) -> None:
    """shape.png: outlines over time on both flanks, equal axes; the figure is sized to the cell."""
    snaps = data.snapshots
    L, T = data.suffix("length"), data.suffix("time")
    r_max = max(float(np.max(np.abs(r))) for _, r, _, _ in snaps)
    z_lo = min(float(np.min(z)) for _, _, z, _ in snaps)
    z_hi = max(float(np.max(z)) for _, _, z, _ in snaps)
    pad = 0.04 * max(2 * r_max, z_hi - z_lo, 1e-300)
    xlim, ylim = (-r_max - pad, r_max + pad), (z_lo - pad, z_hi + pad)
    height = 5.2
    width = float(np.clip(height * (xlim[1] - xlim[0]) / (ylim[1] - ylim[0]), 1.8, 7.0))
    left, right, bottom, top = 0.8, 1.15, 0.6, 0.45
    fig, ax = frame
    fig.set_size_inches(width + left + right, height + bottom + top)
    _margins(fig, left, right, bottom, top)
    for k, (time, r, z, n) in enumerate(snaps):
        color = cmap(time / tmax)
        lw = 1.8 if k in (0, len(snaps) - 1) else 0.9
        for sign in (1, -1):
            ax.plot(sign * r, z, color=color, lw=lw)
        ax.plot([r[n - 1], -r[n - 1]], [z[n - 1]] * 2, ls=":", color=color, lw=0.6)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls=":", color="0.35", lw=0.8, label="end of the growth zone (each time)")]
    handles += _overlay_reference(ax, data.reference_outline, float(snaps[-1][2][0]))
    ax.legend(handles=handles, frameon=True, framealpha=0.85, fontsize=7, loc="best")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel(f"r{L}")
    ax.set_ylabel(f"z{L}")
    ax.set_title(textwrap.fill(f"{literal(data.name)}: outlines at equal time steps", int(9 * (width + 1.0))),
                 fontsize=10, **TITLE)
    _colorbar(fig, sm, f"time{T}", right, height=0.7)
    _save(fig, path, tight=False)


def _curvature_figure(data: RunFigures, cmap, tmax, sm, path: Path, frame) -> None:
    """curvature.png: meridional curvature along the growth zone at each output time: the
    model's own values where kappa_s was recorded over time, else measured on the outlines."""
    from ..core.geometry import geometry

    L, T = data.suffix("length"), data.suffix("time")
    fig, ax = frame
    curves = list(data.curvatures)
    if not curves:
        for time, r, z, n in data.snapshots:
            g = geometry(r[:n], z[:n], data.closed)
            curves.append((time, np.linspace(0, g.s[-1], n), g.kappa_s))
    for k, (time, s, kappa) in enumerate(curves):
        last = k == len(curves) - 1
        ax.plot(s, kappa, color=cmap(time / tmax), lw=2.0 if last else 0.8,
                label="kappa_s (final)" if last else None)
    if data.final_kappa_theta is not None:
        ax.plot(data.final_s, data.final_kappa_theta, color="0.3", ls="--", lw=1.2, label="kappa_theta (final)")
    if data.reference is not None:
        ax.plot(*data.reference, color="crimson", ls="-.", lw=1.5, label="analytic steady state")
    ax.set_xlabel(f"arc length from the pole s{L}")
    ax.set_ylabel(f"curvature (1/{data.unit('length')})" if data.physical else "curvature (1)")
    ax.legend(frameon=False, fontsize=8)
    _colorbar(fig, sm, f"time{T}", 1.15)
    _save(fig, path, tight=False)


def _convergence_figure(data: RunFigures, path: Path, frame) -> None:
    """convergence.png: shape change (and the error against the analytic steady state) and the
    tip speed against time, and beside the tip speed the properties the scenario varies in time.

    The shape change is a rate over the interval between two records, drawn at the interval's
    middle: drawn at its end it would lag by half an interval, and the short interval after each
    output time (a step cut to land on it) would show as a kink."""
    h = data.history
    t, change, speed = h["t"], h["shape_change"], h["tip_speed"]
    fig, (a1, a2) = frame
    if "error" in h or data.imposed:  # room for the second axis on the right
        _margins(fig, 0.9, 0.9, 0.6, 0.4, hspace=0.1)
    mid = np.concatenate(([np.nan], 0.5 * (t[1:] + t[:-1]))) if len(t) else t
    ok = np.isfinite(change) & (change > 0) & np.isfinite(mid)
    per_time = "1" if data.unit("time") == "1" else f"1/{data.unit('time')}"
    a1.plot(mid[ok], change[ok], color="tab:blue", label="shape change, rms |d kappa_s/dt| / kappa_s(0)")
    a1.set_ylabel(f"shape change ({per_time})")
    handles, labels = a1.get_legend_handles_labels()
    if "error" in h:
        a3 = a1.twinx()
        a3.set_yscale("log")
        _log_labels(a3)
        a3.plot(t, h["error"], color="crimson", label="error vs analytic steady state")
        a3.set_ylabel("relative error (1)", color="crimson")
        more = a3.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    a1.legend(handles, labels, frameon=False, fontsize=8)
    a2.plot(t, speed, color="tab:green", label="tip speed")
    a2.set_ylabel(f"tip speed ({data.unit('speed')})", color="tab:green")
    a2.set_xlabel(f"time ({data.unit('time')})")
    _imposed_axis(a2, data.imposed)
    _save(fig, path, tight=False)


IMPOSED_COLOURS = ("tab:purple", "tab:brown", "tab:olive", "tab:gray")


def _imposed_axis(ax, imposed) -> None:
    """The properties the scenario varies in time on a second axis beside the tip speed: one
    property in its unit; several relative to their first value."""
    if not imposed:
        return
    twin = ax.twinx()
    relative = len(imposed) > 1
    for (label, unit, t, values), colour in zip(imposed, IMPOSED_COLOURS):
        v = np.asarray(values, dtype=float)
        if relative:
            v = v / v[0] if v[0] != 0 else v
        twin.plot(t, v, color=colour, ls="--", lw=1.2, label=label if relative else f"{label} (imposed)")
    if relative:
        twin.set_ylabel("imposed, relative to t = 0 (1)")
    else:
        label, unit = imposed[0][0], imposed[0][1]
        twin.set_ylabel(f"{label.split(',')[0]} ({unit})", color=IMPOSED_COLOURS[0])
    lines = ax.get_legend_handles_labels()
    more = twin.get_legend_handles_labels()
    twin.legend(lines[0] + more[0], lines[1] + more[1], frameon=True, framealpha=0.85, fontsize=7, loc="best")


def _overlay_reference(ax, outline, pole_z: float) -> None:
    """The scenario's reference outline, dashed, shifted so its pole is on the final pole;
    returns its legend handle (none without a reference)."""
    from ..common.outlines import align_at_pole

    if outline is None:
        return []
    rr, rz = align_at_pole(outline[0], outline[1], pole_z)
    lines = [ax.plot(sign * rr, rz, ls="--", color="crimson", lw=1.4,
                     label="reference outline (aligned at the final pole)" if sign == 1 else None)[0]
             for sign in (1, -1)]
    return lines[:1]


def plot_steady(sc, shape, extensibility, out: Path, mode: str = "analytic", tip_speed=None) -> list[str]:
    """shape.png of a steady state in ``out``; returns the figures that failed."""
    return draw_figures((("shape.png", lambda path: _steady_figure(sc, shape, extensibility, path, mode,
                                                                   tip_speed)),), out)


def _steady_figure(sc, shape, extensibility, path: Path, mode: str, tip_speed) -> None:
    """The steady outline, its curvatures, and the wall properties along the meridian."""
    plt = _plt()
    L = _units(sc, "length")
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 4.3), gridspec_kw={"width_ratios": [1, 1.2, 1.2]})
    for sign in (1, -1):
        a1.plot(sign * shape.r, shape.z, color="k")
    a1.set_aspect("equal")
    a1.set_xlabel(f"r{L}")
    a1.set_ylabel(f"z{L}")
    speed_unit = "" if sc.unit("speed") == "1" else f" {sc.unit('speed')}"
    speed = "" if tip_speed is None else f", tip speed {tip_speed:.4g}{speed_unit}"
    a1.set_title("analytic steady shape (Eq. 13)" if mode == "analytic" else f"translating steady tip{speed}",
                 fontsize=10)
    a2.plot(shape.s, shape.kappa_s, label="kappa_s")
    a2.plot(shape.s, shape.kappa_theta, ls="--", label="kappa_theta")
    a2.set_xlabel(f"arc length from the pole s{L}")
    a2.set_ylabel(f"curvature (1/{sc.unit('length')})" if sc.physical else "curvature (1)")
    a2.set_title("curvatures", fontsize=10)
    a2.legend(frameon=False, fontsize=8)
    nu = np.asarray(shape.flow_coupling, dtype=float) if shape.flow_coupling is not None else None
    if nu is not None and nu.shape == np.shape(shape.s):
        a3.plot(shape.s, nu, color="tab:green", label="flow coupling nu")
    a3.set_ylabel("flow coupling nu (1)", color="tab:green")
    a3.set_xlabel(f"arc length from the pole s{L}")
    if extensibility is not None:
        ax = a3.twinx()
        ax.plot(shape.s, np.asarray(extensibility, dtype=float), color="tab:purple", ls="-.")
        unit = f" (1/({sc.unit('stress')} {sc.unit('time')}))" if sc.physical else " (1)"
        ax.set_ylabel(f"extensibility Phi{unit}", color="tab:purple")
    a3.set_title("wall properties", fontsize=10)
    fig.suptitle(literal(sc.name), fontsize=11)
    fig.tight_layout()
    _save(fig, path)
