"""fit.png: the observed outlines over the fitted ones, and the residuals per time.

``fit_figure`` takes what the figure shows from a FitResult as plain data (``FitFigure``,
picklable), and ``draw_fit`` draws it, in this process or in a figure process
(``FitFigureProcess``: forked before the fit, it imports matplotlib while the fit runs).
"""
from __future__ import annotations

import os
import pickle
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..output import figure_process
from ..output.plots import TITLE, literal
from ..common.processes import die_with_parent

FIGURE = "fit.png"


@dataclass
class FitFigure:
    """What fit.png shows, in the scenario's units: per observed time the fitted outline and the
    aligned observed points, the residual rows, the tip speeds and the estimates' line."""

    name: str
    units: dict                # length, time, speed -> unit string ("1": nondimensional)
    outlines: list             # (t, r_sim, z_sim, r_obs, z_obs aligned) per outline time
    per_time: list             # rows of FitResult.per_time
    speed_t: np.ndarray
    speed: np.ndarray
    speed_fitted: np.ndarray
    estimates: str             # "key = value +- error; ..."

    def suffix(self, kind: str) -> str:
        u = self.units[kind]
        return "" if u == "1" else f" ({u})"


def fit_figure(result) -> FitFigure:
    """The data of fit.png from a FitResult."""
    o = result.problem.obs
    sc = result.scenario
    outlines = []
    for tk in o.times:
        r_sim, z_sim, _ = result.simulated.outlines[float(tk)]
        sel = o.t == tk
        outlines.append((float(tk), np.asarray(r_sim), np.asarray(z_sim), o.r[sel],
                         o.z[sel] + result.shifts.get(float(tk), 0.0)))
    text = "; ".join(result.estimate_texts(digits=4, plus_minus="±").values())
    return FitFigure(name=str(sc.name), units={k: sc.unit(k) for k in ("length", "time", "speed")},
                     outlines=outlines, per_time=list(result.per_time), speed_t=np.asarray(o.speed_t),
                     speed=np.asarray(o.speed), speed_fitted=np.asarray(o.speed + result.speed_residuals),
                     estimates=text)


def _outline_panel(ax, data: FitFigure, cmap) -> None:
    lu = data.suffix("length")
    for k, (tk, r_sim, z_sim, r_obs, z_obs) in enumerate(data.outlines):
        c = cmap(k / max(len(data.outlines) - 1, 1))
        ax.plot(r_sim, z_sim, "-", color=c, lw=1.2, label=f"t = {tk:g}")
        ax.plot(-r_sim, z_sim, "-", color=c, lw=0.6, alpha=0.4)
        ax.plot(r_obs, z_obs, "o", ms=3, mfc="none", color=c)
    ax.set_aspect("equal")
    ax.set_xlabel(f"r{lu}")
    ax.set_ylabel(f"z{lu}")
    ax.set_title(literal(f"{data.name}: observed (points) and fitted (lines)"), **TITLE)
    ax.legend(fontsize=7, loc="lower left")


def _residual_panel(ax, data: FitFigure) -> None:
    rows = [row for row in data.per_time if row["rms_distance"] is not None]
    ax.plot([row["t"] for row in rows], [row["rms_distance"] for row in rows], "o-", label="rms distance")
    ax.plot([row["t"] for row in rows], [row["max_distance"] for row in rows], "s--", ms=3, label="largest distance")
    ax.set_xlabel(f"t{data.suffix('time')}")
    ax.set_ylabel(f"distance to the fitted outline{data.suffix('length')}")
    ax.set_title("residual per time", **TITLE)
    ax.legend(fontsize=8)


def _speed_panel(ax, data: FitFigure) -> None:
    ax.plot(data.speed_t, data.speed, "o", label="observed")
    ax.plot(data.speed_t, data.speed_fitted, "-", label="fitted")
    ax.set_xlabel("t")
    ax.set_ylabel("tip speed" + data.suffix("speed"))
    ax.set_title("tip speed", **TITLE)
    ax.legend(fontsize=8)


# Margins of fit.png in inches (its labels and ticks), laid out once: a tight layout measures
# every label in a draw of its own, and a figure saved with one is drawn twice more.
MARGINS = {"left": 0.8, "right": 0.25, "bottom": 0.6, "top": 0.7}
PANEL_SPACE = 0.3  # between the panels, a fraction of a panel's width (room for a y label)
PNG = {"dpi": 110, "pil_kwargs": {"compress_level": 1}}  # fast zlib: the pixels are the same


def draw_fit(data: FitFigure, path: Path) -> None:
    """Draw fit.png from ``data`` into ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    has_speed = len(data.speed) > 0
    width, height = (13 if has_speed else 10), 5
    fig, axes = plt.subplots(1, 3 if has_speed else 2, figsize=(width, height))
    m = MARGINS
    fig.subplots_adjust(left=m["left"] / width, right=1 - m["right"] / width, bottom=m["bottom"] / height,
                        top=1 - m["top"] / height, wspace=PANEL_SPACE)
    _outline_panel(axes[0], data, plt.get_cmap("viridis"))
    _residual_panel(axes[1], data)
    if has_speed:
        _speed_panel(axes[2], data)
    fig.suptitle(literal(data.estimates), fontsize=9)
    fig.savefig(path, **PNG)
    plt.close(fig)


def draw_problems(data: FitFigure, out: Path) -> list[str]:
    """Draw fit.png into the folder ``out``; the problems (none, or why it was not written)."""
    try:
        draw_fit(data, Path(out) / FIGURE)
    except Exception as exc:  # a figure that fails loses nothing else
        return [f"{FIGURE}: {type(exc).__name__}: {exc}"]
    return []


def _import_pyplot() -> None:  # pragma: no cover - runs in a figure process
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401 - what draw_fit draws with
    except Exception:  # noqa: BLE001 - a missing or broken matplotlib is said when the figure is drawn
        pass


class FitFigureProcess(figure_process.FigureProcess):
    """A figure process (``output.figure_process.FigureProcess``) that draws fit.png: forked
    before the fit, it imports matplotlib while the fit runs; ``draw(data, folder)`` (a
    FitFigure) draws the figure there and returns its problems; ``close`` dismisses it."""

    def __init__(self):
        super().__init__(names=(FIGURE,))

    @staticmethod
    def _child(inbox: int, outbox: int, names: Optional[tuple]) -> None:  # pragma: no cover - the child
        problems = None
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            die_with_parent()
            _import_pyplot()  # the import that overlaps the fit
            request = figure_process._read_all(inbox)
            if request:
                data, out, _ = pickle.loads(request)
                problems = draw_problems(data, Path(out))
        except BaseException as exc:  # noqa: BLE001 - the parent is told, whatever happened
            problems = [f"{FIGURE}: {type(exc).__name__}: {exc}"]
        finally:
            try:
                if problems is not None:
                    figure_process._write_all(outbox, pickle.dumps(problems))
            finally:
                os._exit(0)


def fit_figure_process() -> Optional[FitFigureProcess]:
    """A FitFigureProcess where one helps and is safe (``figure_process.available``), else None."""
    return FitFigureProcess() if figure_process.available() else None
