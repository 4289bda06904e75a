"""The console entry point (``tipcli``): what has to happen before the command line is imported.

Importing the command line (typer, its parameter coercion, NumPy) takes a few tenths of a second,
and a run's figures need matplotlib, whose import takes longer than a short run. So the figure
sink (``output.figure_process.FigureSink``) is made here, first of all, and when the command is
``tipcli run`` with figures it forks the figure process, which imports matplotlib while this
process imports the rest and runs; the sink is handed to the command line, whose ``run`` sends
its figures there. ``tipcli sweep`` on the process pool starts the pool's forkserver here instead
(``sweep_workers_early``), which imports what the members need meanwhile. Any other command, or a
run without figures, starts nothing here. Before the
fork only standard-library modules and tipcli's light process helpers are imported; each process
imports NumPy itself (imported before the fork, to be shared, it made the main job no faster:
docs/performance.md).
"""
from __future__ import annotations

import sys

from .output.figure_process import FigureSink, available
from .processes import one_blas_thread_unless_set

HELP_FLAGS = ("-h", "--help")


def draws_figures(args: list) -> bool:
    """Whether the command line ``args`` (without the program name) is a run that draws figures:
    its first word is ``run`` and neither ``--no-plots`` nor a help flag follows."""
    return bool(args) and args[0] == "run" and not any(a == "--no-plots" or a in HELP_FLAGS for a in args[1:])


def figure_sink(args: list) -> FigureSink:
    """The figure sink of the command ``args``, its figure process forked now where the command
    is a run that draws figures (and a figure process helps and is safe)."""
    sink = FigureSink.from_environment()
    if sink.enabled and draws_figures(args) and available():
        sink.fork_early()
    return sink


def early_figure_process(args: list):
    """The early figure process of ``args`` (None where none is forked): ``figure_sink``'s."""
    return figure_sink(args)._early


def sweeps_on_the_pool(args: list) -> bool:
    """Whether the command line ``args`` is a sweep on the local process pool (not Dask, not help)."""
    if not args or args[0] != "sweep" or any(a in HELP_FLAGS for a in args[1:]):
        return False
    rest = args[1:]
    dask = any(a == "--executor=dask" or (a == "--executor" and rest[i + 1:i + 2] == ["dask"])
               for i, a in enumerate(rest))
    return not dask


def sweep_workers_early(args: list) -> None:
    """For a sweep on the process pool: start the pool's forkserver now, so that it imports NumPy,
    SciPy and the model while this process imports the command line (``sweep.execute``)."""
    if sweeps_on_the_pool(args):
        from .sweep.execute import start_local_workers_early

        start_local_workers_early(figures="--member-figures" in args)


def main() -> None:
    """Console entry point: one BLAS thread (see cli.main), the figure sink or a sweep's workers,
    the command line."""
    one_blas_thread_unless_set()  # before the figure process imports NumPy too
    sink = figure_sink(sys.argv[1:])
    sweep_workers_early(sys.argv[1:])
    try:
        from . import cli

        cli.main(figures=sink)
    finally:
        sink.close()  # unused (the command failed before it ran): dismissed
