"""The table of figures: each figure's id, title, the paper's words and the function that makes
it, in the paper's order; and making a selection of them."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from . import fig5, fig6, fig7, fig8, fig9, fig10a, fig10b, fig10c, fig10d, fig10e, fig11
from .record import Figure
from .runs import Context, PaperError, Settings


@dataclass(frozen=True)
class FigureEntry:
    """One row of the table: ``make(ctx)`` returns the ``Figure``."""

    id: str
    title: str
    quote: str
    make: Callable[[Context], Figure]


TABLE = (
    FigureEntry("5", fig5.TITLE, fig5.QUOTE, fig5.figure_5),
    FigureEntry("6", fig6.TITLE, fig6.QUOTE, fig6.figure_6),
    FigureEntry("7", fig7.TITLE, fig7.QUOTE, fig7.figure_7),
    FigureEntry("8", fig8.TITLE, fig8.QUOTE, fig8.figure_8),
    FigureEntry("9", fig9.TITLE, fig9.QUOTE, fig9.figure_9),
    FigureEntry("10A", fig10a.TITLE, fig10a.QUOTE, fig10a.figure_10a),
    FigureEntry("10B", fig10b.TITLE, fig10b.QUOTE, fig10b.figure_10b),
    FigureEntry("10C", fig10c.TITLE, fig10c.QUOTE, fig10c.figure_10c),
    FigureEntry("10D", fig10d.TITLE, fig10d.QUOTE, fig10d.figure_10d),
    FigureEntry("10E", fig10e.TITLE, fig10e.QUOTE, fig10e.figure_10e),
    FigureEntry("11", fig11.TITLE, fig11.QUOTE, fig11.figure_11),
)
ENTRIES = {e.id: e for e in TABLE}
FIGURE_IDS = tuple(e.id for e in TABLE)
FIGURES: dict = {e.id: e.make for e in TABLE}


def normalize_ids(ids) -> list:
    """Figure ids in the paper's order; '10' means 10A-10E; raises ValueError for unknown ones."""
    if not ids:
        return list(FIGURE_IDS)
    wanted = set()
    for raw in ids:
        key = str(raw).strip().upper().removeprefix("FIG.").removeprefix("FIG").strip()
        if key == "10":
            wanted.update(i for i in FIGURE_IDS if i.startswith("10"))
        elif key in ENTRIES:
            wanted.add(key)
        else:
            raise ValueError(f"unknown figure {raw!r} (known: {', '.join(FIGURE_IDS)}, or 10 for 10A-10E)")
    return [i for i in FIGURE_IDS if i in wanted]


def make_figures(ids, work: Path, settings: Settings, observed: Optional[Path] = None,
                 log: Callable[[str], None] = lambda m: None) -> list:
    """Make the figures ``ids`` into ``work``; returns their ``Figure`` records. A figure whose
    runs fail is returned with one failing check that says why (the others still run)."""
    ctx = Context(work, settings, observed, log)
    out = []
    for fid in normalize_ids(ids):
        entry = ENTRIES[fid]
        start = time.perf_counter()
        try:
            fig = entry.make(ctx)
        except PaperError as exc:
            fig = Figure(fid, entry.title, entry.quote, error=str(exc))
            fig.check("the figure could be made", str(exc), False)
        fig.seconds = time.perf_counter() - start
        log(f"Fig. {fid}: {'holds' if fig.holds else 'DOES NOT HOLD'} ({fig.seconds:.1f} s)")
        out.append(fig)
    return out
