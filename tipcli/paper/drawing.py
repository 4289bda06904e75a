"""The figures' files: CSV tables, matplotlib (Agg) and the panels several figures share."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .record import Figure
from .runs import Context


def write_table(path: Path, columns, rows, units: dict) -> None:
    """A CSV table: numbers as tipcli's other tables write them, labels as text; each header
    ``name [unit]`` with its unit from ``units`` (a column not there is text: docs/outputs.md)."""
    from ..output.writer import write_csv

    write_csv(path, columns, rows, units)


def run_units(res) -> dict:
    """The unit of each quantity of a run's tables (s, r, z, the curvatures, stresses, strain rates,
    velocities, wall properties, and t), in its scenario's units (``res.units``)."""
    from ..output.columns import quantity_units

    return {**quantity_units(res.units), "t": res.units["time"]}


def pyplot():
    """matplotlib.pyplot on the Agg backend (imported on first use: ``tipcli --help`` does not)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> None:
    """Write a matplotlib figure as PNG and close it."""
    plt = pyplot()
    try:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)


def draw_members(path: Path, members, label, title, profile_key: str = "extensibility") -> None:
    """A sweep's steady tips: outlines, kappa_s and ``profile_key`` against x = s / s_N, one
    colour per member (``members``: (key, result) pairs; ``label(key)``: its legend)."""
    plt = pyplot()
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
    save(f, path)


def outline_panel(ctx: Context, fig: Figure, res, stem: str, title: str, extra_plot=None) -> None:
    """A run's outlines in time (colour: t), its tables ``stem``-outlines.csv and
    ``stem``-history.csv, and beside them the panel ``extra_plot(ax)`` draws, if given."""
    rows = []
    for t, r, z in res.outlines:
        rows += [(t, a, b) for a, b in zip(r, z)]
    write_table(ctx.work / f"{stem}-outlines.csv", ("t", "r", "z"), rows, run_units(res))
    write_table(ctx.work / f"{stem}-history.csv", tuple(res.history), list(zip(*res.history.values())),
                res.summary["columns"]["history.csv"])  # the run's history.csv units (summary.json)
    plt = pyplot()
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
    save(f, ctx.work / f"{stem}.png")
    fig.files += [f"{stem}.png", f"{stem}-outlines.csv", f"{stem}-history.csv"]
