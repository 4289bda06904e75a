"""What a sweep writes at its top level: summary.csv, the final table and gallery.png."""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any, Optional

from ..output.columns import headers, read_rows
from .design import format_value, toml_value
from .worker import METRICS, OK_STATUSES

RESULT_COLUMNS = ("status", "stop_reason") + METRICS
GALLERY_COLUMNS = 8
GALLERY_MAX = 48


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.10g}" if math.isfinite(value) else ("inf" if value > 0 else "")
    if isinstance(value, str):
        return value
    return toml_value(value)


def _parameter_cell(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    return _cell(value)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and one rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def summary_rows(members, records: dict, keys: list[str]) -> list[list[str]]:
    rows = []
    for m in members:
        rec = records.get(m.id) or {"status": "pending", "stop_reason": ""}
        rows.append([m.id] + [_parameter_cell(m.parameters.get(k)) for k in keys]
                    + [_cell(rec.get(c)) for c in RESULT_COLUMNS])
    return rows


def write_summary_csv(path: Path, members, records: dict, keys: list[str], units: Optional[dict] = None) -> None:
    """summary.csv: member id, one column per axis, then status, stop reason and the metrics.

    Metrics in the scenario's units: steps, wall_seconds (s of computer time), tip_speed
    (length/time), pole_curvature (1/length), dome_length and dome_width (length),
    error_vs_analytic (relative, when the scenario has an analytic reference), error_estimate (the
    member's own estimate of its relative rms kappa_s error, summary.json's error_estimate) and
    accuracy_met (whether that is within the stated accuracy).
    """
    import io

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(headers(["member", *keys, *RESULT_COLUMNS], units or {}))  # name [unit]: output/columns.py
    w.writerows(summary_rows(members, records, keys))
    write_atomic(path, buf.getvalue())


# (record key, header, format); dropped from the end of DROP_ORDER first when the terminal is narrow.
TABLE_METRICS = (("steps", "steps", None), ("wall_seconds", "wall s", ".2f"), ("tip_speed", "tip speed", ".4g"),
                 ("pole_curvature", "pole curv.", ".4g"), ("dome_length", "dome length", ".4g"),
                 ("dome_width", "dome width", ".4g"), ("error_vs_analytic", "error", ".3g"),
                 ("error_estimate", "est. error", ".2g"))
DROP_ORDER = ("steps", "wall s", "length", "width", "error", "est. error")
REASON_MIN_WIDTH = 20


def print_table(members, records: dict, keys: list[str], console=None, units: Optional[dict] = None) -> None:
    """The summary as a rich table on stdout. Metrics that do not fit the terminal are left out
    and the stop reason gets the width left (wrapped); summary.csv has every column. ``units``:
    the metrics' units (``output.columns.sweep_units``), named in the headers ("tip speed [um/min]")."""
    import sys

    from rich import box
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = console or Console(width=None if sys.stdout.isatty() else 160)
    recs = [records.get(m.id) or {"status": "pending", "stop_reason": ""} for m in members]
    columns = _fitted(_table_columns(members, recs, keys, units or {}), console.width)
    room = console.width - _width(columns) - 4
    reasons = [r.get("stop_reason") or "" for r in recs]
    table = Table(title="sweep summary", box=box.SIMPLE_HEAD, header_style="bold", pad_edge=False)
    for header, cells, justify in columns:
        table.add_column(escape(header), justify=justify, no_wrap=True,  # "[um/min]" is not markup
                         min_width=max([len(header)] + [len(c) for c in cells]))
    if room >= REASON_MIN_WIDTH:
        columns.append(("stop reason", reasons, "left"))
        table.add_column("stop reason", overflow="fold", max_width=room)
    styles = {"completed": "green", "stopped": "green", "cancelled": "yellow"}
    for i, rec in enumerate(recs):
        cells = [escape(cells[i]) for _, cells, _ in columns]
        cells[0] = f"[dim]{cells[0]}[/]"
        status_at = 1 + len(keys)
        cells[status_at] = f"[{styles.get(rec['status'], 'red')}]{cells[status_at]}[/]"
        table.add_row(*cells)
    console.print(table)


def _table_columns(members, recs: list, keys: list[str], units: Optional[dict] = None) -> list:
    """(header, cells, justify) of the summary table: the member, its parameters, its status and
    the metrics (the error against the analytic shape only where some member has one)."""
    names = short_names(keys)
    columns = [("member", [m.id for m in members], "left")]
    columns += [(names[k], [format_value(m.parameters.get(k)) for m in members], "right") for k in keys]
    columns.append(("status", [r["status"] for r in recs], "left"))
    for key, label, spec in TABLE_METRICS:
        values = [r.get(key) for r in recs]
        if key in ("error_vs_analytic", "error_estimate") and all(v is None for v in values):
            continue
        unit = "1" if key == "wall_seconds" else (units or {}).get(key, "1")  # "wall s" says its unit
        columns.append((label if unit == "1" else f"{label} [{unit}]", [_metric_cell(v, spec) for v in values],
                        "right"))
    return columns


def _metric_cell(value, spec: Optional[str]) -> str:
    """A metric's cell: "-" where a member has none, else the value in its format."""
    if value is None:
        return "-"
    return str(value) if spec is None else format(value, spec)


def _width(cols) -> int:
    """The characters the columns take, two of padding each."""
    return sum(max([len(h)] + [len(c) for c in cells]) + 2 for h, cells, _ in cols)


def _fitted(columns: list, width: int) -> list:
    """The columns with metrics left out, in DROP_ORDER, until they fit ``width`` less 4."""
    for label in DROP_ORDER:
        if _width(columns) <= width - 4:
            break
        columns = [c for c in columns if c[0].split(" [")[0] != label]
    return columns


def short_names(keys: list[str]) -> dict[str, str]:
    """The shortest dotted suffix of each key that tells it apart from the others."""
    names = {}
    for k in keys:
        parts = k.split(".")
        for n in range(1, len(parts) + 1):
            cand = ".".join(parts[-n:])
            if sum(1 for other in keys if other == cand or other.endswith("." + cand)) == 1:
                names[k] = cand
                break
        else:
            names[k] = k
    return names


# ----------------------------------------------------------------------------- gallery


def _read_csv(path: Path) -> Optional[list[dict]]:
    if not path.is_file():
        return None
    return read_rows(path)[0]  # by column name, units left off (output/columns.py)


def _final_outline(path: Path):
    """(r, z, growth points) of the last outline in outline.csv, or None."""
    rows = _read_csv(path)
    if not rows:
        return None
    t_last = rows[-1]["t"]
    last = [row for row in rows if row["t"] == t_last]
    r = [float(row["r"]) for row in last]
    z = [float(row["z"]) for row in last]
    n = sum(1 for row in last if row["region"] == "growth")
    return r, z, n


def _profile(path: Path):
    rows = _read_csv(path)
    if not rows:
        return None
    try:
        return {k: [float(row[k]) for row in rows] for k in ("s", "kappa_s", "kappa_theta")}
    except (KeyError, ValueError):
        return None


def _length_unit(members_dir: Path, members) -> str:
    for m in members:
        try:
            summary = json.loads((members_dir / m.id / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        unit = (summary.get("units") or {}).get("length", "1")
        return "" if unit == "1" else unit
    return ""


def write_gallery(path: Path, members, records: dict, keys: list[str], members_dir: Path, title: str) -> Optional[Path]:
    """gallery.png: each member's final tip outline (both flanks, equal axes, tips aligned at z = 0)
    in one row and its curvature profiles kappa_s(s), kappa_theta(s) below, labelled by parameter.

    Sweeps of more than 48 members show 48 of them, evenly spaced in sweep order. The same picture
    as a ``Gallery`` drawn as the members finish.
    """
    gallery = Gallery(members, keys, members_dir, title)
    gallery.prepare()
    return gallery.finish(path, records)


class Gallery:
    """gallery.png drawn a piece at a time: ``prepare`` (the figure, its axes, ticks and titles,
    and what matplotlib loads on its first text: nothing of the members' results), ``add`` as
    each member finishes (its outline and profiles read and drawn into its axes), ``finish``
    (the members not added yet, the shared axes' scales, the layout, the file).

    A sweep prepares it and adds its members in a thread while the members run, so that after
    the last one only that member's lines, the scales and the saving are left. Whatever order the
    members are added in, the picture is the one ``write_gallery`` draws.
    """

    def __init__(self, members, keys: list[str], members_dir: Path, title: str):
        self.shown, self.note = _gallery_shown(members)
        self.keys, self.members_dir, self.title = list(keys), Path(members_dir), title
        self.fig = None
        self.axes: dict = {}    # member id -> (outline axes, curvature axes, first column)
        self.data: dict = {}    # member id -> (member, record, outline, profile) as drawn
        self.ncols = 0

    def prepare(self, warm_up: bool = False) -> None:
        """The figure and each shown member's axes, titles and ticks (sized for now: ``finish``
        lays them out for the outlines' extent); ``warm_up``: a small legend drawn too, for what
        matplotlib loads on its first text (``_warm_up_text``)."""
        from ..output.plots import TITLE, _figure, _ticks, literal

        count = len(self.shown)
        fig = self.fig = _figure()
        inner, self.ncols = _gallery_grid(fig, count, len(self.keys), 1.0, 1.0)
        names = short_names(self.keys)
        first = None
        for i, m in enumerate(self.shown):
            b, c = divmod(i, self.ncols)
            ax = fig.add_subplot(inner[b][0, c], sharex=first[0] if first else None,
                                 sharey=first[0] if first else None)
            axk = fig.add_subplot(inner[b][1, c], sharex=first[1] if first else None,
                                  sharey=first[1] if first else None)
            first = first or (ax, axk)
            ax.set_title(literal("\n".join(f"{names[k]} = {format_value(m.parameters.get(k))}" for k in self.keys)),
                         fontsize=7.5, **TITLE)
            ax.text(0.03, 0.97, m.id[:8], transform=ax.transAxes, fontsize=5.5, color="0.5", family="monospace",
                    va="top")
            ax.set_aspect("equal", adjustable="box")
            axk.axhline(0, color="0.85", lw=0.6)
            for a in (ax, axk):
                a.tick_params(labelsize=6.5)
                _ticks(a.xaxis)
                _ticks(a.yaxis)
            self.axes[m.id] = (ax, axk, c == 0)
        if warm_up:
            _warm_up_text()

    def add(self, member_id: str, record: dict) -> None:
        """Draw a finished member (one not shown is ignored; one added already is left)."""
        if member_id in self.data or member_id not in self.axes:
            return
        m = next(m for m in self.shown if m.id == member_id)
        d = self.members_dir / member_id
        outline, prof = _final_outline(d / "outline.csv"), _profile(d / "profile.csv")
        self.data[member_id] = (m, dict(record), outline, prof)
        ax, axk, _ = self.axes[member_id]
        ok = record.get("status") in OK_STATUSES
        color = "C0" if ok else "crimson"
        _draw_member_outline(ax, record, outline, color, ok)
        _draw_member_curvature(axk, prof, color)

    def finish(self, path: Path, records: dict) -> Optional[Path]:
        """Add the members not added yet and write ``path``; None (nothing written) when no member
        has an outline. A member whose record changed since it was drawn is drawn again, with the
        whole gallery."""
        if any(m.id in self.data and self.data[m.id][1].get("status") != (records.get(m.id) or {}).get("status")
               for m in self.shown):
            return write_gallery(path, self.shown, records, self.keys, self.members_dir, self.title)
        for m in self.shown:
            self.add(m.id, records.get(m.id) or {"status": "pending"})
        data = [self.data[m.id] for m in self.shown]
        extent = _gallery_extent(data)
        if extent is None:
            return None
        from ..output.plots import PNG, _close, literal

        radius, depth, profiles = extent
        fig = self.fig
        inner, _ = _gallery_grid(fig, len(self.shown), len(self.keys), radius, depth)
        unit = _length_unit(self.members_dir, self.shown)
        for i, m in enumerate(self.shown):
            ax, axk, first_column = self.axes[m.id]
            b, c = divmod(i, self.ncols)
            ax.set_subplotspec(inner[b][0, c])
            axk.set_subplotspec(inner[b][1, c])
            _label_member_axes(ax, axk, unit, first_column)
        ax0, axk0, _ = self.axes[self.shown[0].id]
        ax0.set_xlim(-1.15 * radius, 1.15 * radius)
        ax0.set_ylim(-(depth + 0.6 * radius), 0.15 * radius)
        _scale_curvature_axes(axk0, profiles)
        fig.suptitle(f"{literal(self.title)}: final tips and their curvature{self.note}", fontsize=10)
        try:
            fig.savefig(path, **PNG)
        finally:
            _close(fig)
            self.fig = None
        return path


def _warm_up_text() -> None:
    """Draw the gallery's legend once on a small canvas of its resolution: matplotlib builds its
    mathtext parser and loads the fonts on the first text it draws, which then costs no time when
    the gallery is saved."""
    from ..output.plots import PNG, _figure, _close

    fig = _figure(figsize=(1.0, 1.0), dpi=PNG["dpi"])
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1], label=r"$\kappa_s$")
    ax.plot([0, 1], [1, 0], label=r"$\kappa_\theta$")
    ax.legend(frameon=False, fontsize=6)
    ax.set_title("0.5", fontsize=7.5)
    ax.text(0, 0, "0", fontsize=5.5, family="monospace")
    ax.tick_params(labelsize=6.5)
    fig.suptitle("x", fontsize=10)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    _close(fig)


def _gallery_shown(members) -> tuple[list, str]:
    """The members the gallery shows (at most GALLERY_MAX, evenly spaced in sweep order) and the
    note for its title when not all are."""
    shown = list(members)
    if len(shown) <= GALLERY_MAX:
        return shown, ""
    step = (len(shown) - 1) / (GALLERY_MAX - 1)
    return [shown[round(i * step)] for i in range(GALLERY_MAX)], f" ({GALLERY_MAX} of {len(members)} shown)"


def _gallery_extent(data: list) -> Optional[tuple]:
    """(largest radius, largest growth-zone depth, the finished members' profiles) that scale the
    gallery's shared axes: over the members that finished (a blown-up failure would dwarf them),
    or over every outline when none did; None when no member has an outline."""
    outlines = [o for _, _, o, _ in data if o is not None]
    if not outlines:
        return None
    good = [(o, p) for _, rec, o, p in data if o is not None and rec.get("status") in OK_STATUSES]
    if good:
        outlines = [o for o, _ in good]
    profiles = [p for _, p in good if p is not None]
    radius = max(max(r[:n] or r) for r, _, n in outlines)
    depth = max((z[0] - z[max(n, 1) - 1]) for r, z, n in outlines)
    return radius, depth, profiles


def _gallery_grid(fig, count: int, label_lines: int, radius: float, depth: float) -> tuple:
    """Size ``fig`` for the gallery and return its grid: blocks of up to GALLERY_COLUMNS members,
    each block an outline row (its height from the outlines' depth over their width) above a
    curvature row; returns (the blocks' 2 x ncols grids, ncols)."""
    ncols = min(count, GALLERY_COLUMNS)
    blocks = math.ceil(count / ncols)
    label_lines = max(1, label_lines)
    col_w = 1.8  # inches per member
    h_shape = col_w * (depth + 0.75 * radius) / (2.3 * radius)
    h_curve = col_w * 0.75
    h_gap = 0.25 + 0.16 * label_lines  # room for the titles (in) above each outline row
    fig_h = blocks * (h_shape + h_curve + h_gap + 0.45) + 0.5
    fig_w = col_w * ncols + 0.8
    fig.set_size_inches(fig_w, fig_h)
    # Margins in inches (room for the axis labels and ticks): the figure is saved as laid out, not
    # measured for a tight box, which would draw it twice.
    outer = fig.add_gridspec(blocks, 1, hspace=(h_gap + 0.2) / (h_shape + h_curve),
                             top=1 - (h_gap + 0.25) / fig_h, bottom=0.45 / fig_h,
                             left=0.75 / fig_w, right=1 - 0.12 / fig_w)
    inner = [outer[b].subgridspec(2, ncols, height_ratios=[h_shape, h_curve], wspace=0.12,
                                  hspace=0.45 / ((h_shape + h_curve) / 2)) for b in range(blocks)]
    return inner, ncols


def _draw_member_outline(ax, rec: dict, outline, color: str, ok: bool) -> None:
    """One member's final outline (growth zone in ``color``, shank grey, both flanks, the tip at
    z = 0) and its status over it when it did not finish."""
    if outline is not None:
        r, z, n = outline
        z0 = z[0]
        zz = [v - z0 for v in z]
        for sign in (1, -1):
            ax.plot([sign * v for v in r[:n]], zz[:n], color=color, lw=1.6)
            ax.plot([sign * v for v in r[n - 1:]], zz[n - 1:], color="0.55", lw=1.0)
        ax.plot([r[n - 1], -r[n - 1]], [zz[n - 1]] * 2, ls=":", color="0.5", lw=0.6)
    if not ok:
        ax.text(0.5, 0.45, rec.get("status", "?"), transform=ax.transAxes, ha="center", va="center",
                color="crimson", fontsize=9, fontweight="bold")


def _draw_member_curvature(axk, prof, color: str) -> None:
    """One member's kappa_s(s) (in ``color``) and kappa_theta(s) (dashed), over a zero line."""
    if prof is not None:
        axk.plot(prof["s"], prof["kappa_s"], color=color, lw=1.4, label=r"$\kappa_s$")
        axk.plot(prof["s"], prof["kappa_theta"], color="0.35", lw=1.0, ls="--", label=r"$\kappa_\theta$")


def _label_member_axes(ax, axk, unit: str, first_column: bool) -> None:
    """Axis labels in ``unit``; the y labels and tick labels on the first column only."""
    lu = f" ({unit})" if unit else ""
    if first_column:
        ax.set_ylabel(f"z - z(tip){lu}", fontsize=7)
        axk.set_ylabel(f"curvature{' (1/' + unit + ')' if unit else ''}", fontsize=7)
    else:
        ax.tick_params(labelleft=False)
        axk.tick_params(labelleft=False)
    ax.set_xlabel(f"r{lu}", fontsize=7)
    axk.set_xlabel(f"s{lu}", fontsize=7)


def _scale_curvature_axes(axk, profiles: list) -> None:
    """The shared curvature axes over the finished members' profiles (zero always in view), and
    their legend."""
    if profiles:
        s_max = max(max(p["s"]) for p in profiles)
        k_lo = min(0.0, min(min(p["kappa_s"] + p["kappa_theta"]) for p in profiles))
        k_hi = max(max(p["kappa_s"] + p["kappa_theta"]) for p in profiles)
        pad = 0.06 * (k_hi - k_lo or 1.0)
        axk.set_xlim(0.0, s_max)
        axk.set_ylim(k_lo - pad, k_hi + pad)
    axk.legend(frameon=False, fontsize=6, loc="best")
