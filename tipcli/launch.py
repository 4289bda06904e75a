"""The console entry point (``tipcli``): what has to happen before the command line is imported.

Importing the command line (typer, its parameter coercion, NumPy) takes a few tenths of a second,
and a run's figures need matplotlib, whose import takes longer than a short run. So the figure
sink (``output.figure_process.FigureSink``) is made here, first of all, and when the command is
``tipcli run`` with figures it forks the figure process, which imports matplotlib while this
process imports the rest and runs; the sink is handed to the command line, whose ``run`` sends
its figures there. Any other command, or a run without figures, starts nothing here. Before the
fork only standard-library modules and tipcli's light process helpers are imported; each process
imports NumPy itself (imported before the fork, to be shared, it made the main job no faster:
docs/performance.md).
"""
from __future__ import annotations

import signal
import sys

from .common.errors import EXIT_INTERRUPTED
from .common.processes import one_blas_thread_unless_set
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


def _terminate(signum, frame) -> None:
    """SIGTERM is handled like Ctrl-C (the command line's own handler is the same)."""
    raise KeyboardInterrupt


def main() -> None:
    """Console entry point: one BLAS thread (see cli.main), the figure sink, the command line.

    Ctrl-C or SIGTERM from here on is one line and exit 130 wherever it lands: also while the
    command line is still being imported, or while the figure process is dismissed, outside the
    command's own handling (without this, Python printed a traceback and died by the signal).
    """
    signal.signal(signal.SIGTERM, _terminate)
    try:
        one_blas_thread_unless_set()  # before the figure process imports NumPy too
        sink = figure_sink(sys.argv[1:])
        try:
            from . import cli

            cli.main(figures=sink)
        finally:
            sink.close()  # unused (the command failed before it ran): dismissed
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
