"""The console entry point (``tipcli``): what has to happen before the command line is imported.

Importing the command line (typer, its parameter coercion, NumPy) takes a few tenths of a second,
and a run's figures need matplotlib, whose import takes longer than a short run. So the figure
sink (``output.figure_process.FigureSink``) is made here, first of all, and when the command is
``tipcli run`` with figures it forks the figure process, which imports matplotlib while this
process imports the rest and runs; the sink is handed to the command line, whose ``run`` sends
its figures there. A sweep, or a fit with several workers or starts, on the process pool starts the pool's
forkserver here instead (``pool_early``), which imports what the workers need meanwhile. Any other command, or a
run without figures, starts nothing here. Before the
fork only standard-library modules and tipcli's light process helpers are imported; each process
imports NumPy itself (imported before the fork, to be shared, it made the main job no faster:
docs/performance.md).
"""
from __future__ import annotations

import sys
from typing import Optional

from .common.errors import EXIT_INTERRUPTED
from .common.processes import handle_interrupts, ignore_further_interrupts, one_blas_thread_unless_set
from .common.streams import reader_proof_outputs
from .output.figure_process import FigureSink, available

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


def _option(args: list, names: tuple) -> Optional[str]:
    """The value given to the option ``names`` in ``args`` ("--workers 2", "--workers=2"; the last
    one given), or None."""
    value = None
    for i, a in enumerate(args):
        for name in names:
            if a == name and i + 1 < len(args):
                value = args[i + 1]
            elif a.startswith(name + "="):
                value = a[len(name) + 1:]
    return value


def _more_than_one(text: Optional[str]) -> bool:
    try:
        return text is not None and int(text) > 1
    except ValueError:  # the command line says what is wrong with it
        return False


def uses_the_pool(args: list) -> bool:
    """Whether the command line ``args`` runs on the local process pool: a sweep, or a fit with
    several workers or starts (not on Dask, not a help page)."""
    if not args or args[0] not in ("sweep", "fit") or any(a in HELP_FLAGS for a in args[1:]):
        return False
    rest = args[1:]
    if _option(rest, ("--executor",)) == "dask" or _option(rest, ("--scheduler",)) is not None:
        return False
    if args[0] == "sweep":
        return True
    return _more_than_one(_option(rest, ("--workers", "-j"))) or _more_than_one(_option(rest, ("--starts",)))


def pool_early(args: list) -> None:
    """For a command on the process pool (``uses_the_pool``): start the pool's forkserver now, so
    that it imports NumPy, SciPy and the model while this process imports the command line
    (``sweep.execute``)."""
    if uses_the_pool(args):
        from .sweep.execute import start_local_workers_early

        start_local_workers_early(figures=args[0] == "sweep" and "--member-figures" in args)


def main() -> None:
    """Console entry point: one BLAS thread (see cli.main), the figure sink, the process pool's
    forkserver, the command line.

    Ctrl-C or SIGTERM from here on is one line and exit 130 wherever it lands: also while the
    command line is still being imported, or while the figure process is dismissed, outside the
    command's own handling (without this, Python printed a traceback and died by the signal).
    A reader of stdout or stderr that goes away (``tipcli run x | head -1``) leaves the command
    to finish and write its results (``common.streams``).
    """
    handle_interrupts()
    reader_proof_outputs()
    try:
        one_blas_thread_unless_set()  # before the figure process imports NumPy too
        sink = figure_sink(sys.argv[1:])
        pool_early(sys.argv[1:])
        try:
            from . import cli

            cli.main(figures=sink)
        finally:
            sink.close()  # unused (the command failed before it ran): dismissed
    except KeyboardInterrupt:
        ignore_further_interrupts()
        sys.stderr.write("interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
