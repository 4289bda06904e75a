"""Parameter sweeps: many runs of one scenario, each with some values changed, in parallel.

``design`` turns axes (grid, zip, random) into members; ``worker`` runs one member in a worker
process; ``execute`` drives a ``concurrent.futures`` executor (a local process pool or a Dask
cluster); ``report`` writes summary.csv, the final table and gallery.png; ``command`` ties them
together for ``tipcli sweep``.

Importing this package is cheap: numpy, rich, matplotlib and distributed are imported where
they are used.
"""
from .design import Member, SweepDesign, SweepError

__all__ = ["Member", "SweepDesign", "SweepError"]
