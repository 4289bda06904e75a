"""The process that draws fit.png (``FitFigureProcess``), light enough to fork before anything
heavy is imported: the console entry point forks it first of all for ``tipcli fit`` (``launch``),
so that it imports matplotlib while the command line is imported and the fit runs; in the child,
``draw_problems`` draws the figure with ``figure.draw_fit``.
"""
from __future__ import annotations

import os
import pickle
import signal
from pathlib import Path
from typing import Optional

from ..common.processes import die_with_parent
from ..output import figure_process

FIGURE = "fit.png"
FIT_FIGURE_PROCESS = "fit"  # its name in the console entry point's figure sink (``FigureSink.keep``)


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


def draw_problems(data, out: Path) -> list[str]:
    """Draw fit.png (from ``data``, a ``figure.FitFigure``) into the folder ``out``; the problems
    (none, or why it was not written)."""
    try:
        from .figure import draw_fit

        draw_fit(data, Path(out) / FIGURE)
    except Exception as exc:  # a figure that fails loses nothing else
        return [f"{FIGURE}: {type(exc).__name__}: {exc}"]
    return []


def _import_pyplot() -> None:  # pragma: no cover - runs in a figure process
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401 - what figure.draw_fit draws with
    except Exception:  # noqa: BLE001 - a missing or broken matplotlib is said when the figure is drawn
        pass


def fit_figure_process() -> Optional[FitFigureProcess]:
    """A FitFigureProcess where one helps and is safe (``figure_process.available``), else None."""
    return FitFigureProcess() if figure_process.available() else None
