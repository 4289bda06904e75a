"""The forkserver's imports for a sweep whose members draw their figures: those of ``_preload``
and matplotlib (Agg)."""
from ..common.processes import die_with_parent
from .worker import preload

die_with_parent()
preload(figures=True)
