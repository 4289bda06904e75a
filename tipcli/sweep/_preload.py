"""Imported by the forkserver of the local process pool: it ends with the sweep that started it,
and workers forked from it start with the model and the writers already imported (members that
draw their figures: ``_preload_figures``, with matplotlib too)."""
from ..common.processes import die_with_parent
from .worker import preload

die_with_parent()
preload(figures=False)
