"""Imported by the forkserver of the local process pool: workers forked from it start with the
model, the writers and matplotlib (Agg) already imported."""
from .worker import preload

preload()
