"""Imported by the forkserver of the local process pool: it ends with the sweep that started it,
and workers forked from it start with the model, the writers and matplotlib (Agg) already
imported."""
from ..processes import die_with_parent
from .worker import preload

die_with_parent()
preload()
