"""The console entry point (``tipcli``): what has to happen before the command line is imported.

Importing the command line (typer, its parameter coercion, NumPy) takes a few tenths of a second,
and a run's figures need matplotlib, whose import takes longer than a short run. So when the
command is ``tipcli run`` with figures, the figure process (``output.figure_process``) is forked
here, first of all, and imports matplotlib while this process imports the rest and runs; the
``run`` command then sends its figures to it. Any other command, or a run without figures,
starts nothing here. Before the fork only standard-library modules, tipcli's light process
helpers and NumPy are imported: both processes need NumPy, and imported once it costs the
figure process nothing (on a busy machine, where the two processes share the CPU, that is a
tenth of a second). Where the environment asks for BLAS threads, NumPy would start them as it
loads, and a fork copies no thread: then the figure process imports NumPy itself, as before.
"""
from __future__ import annotations

import os
import sys

from .processes import blas_pools_single, one_blas_thread_unless_set

HELP_FLAGS = ("-h", "--help")


def draws_figures(args: list) -> bool:
    """Whether the command line ``args`` (without the program name) is a run that draws figures:
    its first word is ``run`` and neither ``--no-plots`` nor a help flag follows."""
    return bool(args) and args[0] == "run" and not any(a == "--no-plots" or a in HELP_FLAGS for a in args[1:])


def early_figure_process(args: list):
    """A figure process for the run that ``args`` asks for, forked now (None where it does not
    draw figures, or where a figure process does not help or is not safe)."""
    if os.environ.get("TIPCLI_FIGURE_PROCESS", "1") == "0" or not draws_figures(args):
        return None
    from .output import figure_process

    if not figure_process.available():
        return None
    if blas_pools_single():  # NumPy then loads no BLAS threads, which a fork would not copy
        import numpy  # noqa: F401 - both processes need it: imported once, before the fork

    return figure_process.FigureProcesses()


def main() -> None:
    """Console entry point: one BLAS thread (see cli.main), an early figure process, the command line."""
    one_blas_thread_unless_set()  # before the figure process imports NumPy too
    early = early_figure_process(sys.argv[1:])
    try:
        from . import cli

        cli.main(figures=early)
    finally:
        if early is not None:  # unused (the command failed before it ran): dismissed
            early.close()
