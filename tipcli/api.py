"""The Python API: every command of tipcli as a function, the same code the command line runs.

    import tipcli

    sc = tipcli.load("fucus", overrides={"stop.t_end": 1.0})  # a shipped scenario's name, or a file
    result = tipcli.simulate(sc)
    result.profile["kappa_s"]          # a NumPy array along the final meridian
    result.write("runs/fucus-notebook")

Each function returns a result object and raises ``ScenarioError`` or ``CommandError`` for
input it refuses (``exit_code``: 2 invalid input, 3 a numerical failure, 4 results not
written), ``Interrupted`` (a KeyboardInterrupt, exit code 130) for Ctrl-C. The command line
(``tipcli/cli.py``) parses options, calls these functions and prints what they return; a
command's folder policy, notes, warnings and provenance are its function's.

This module is the one table of where each name is: a name's module is imported when the name
is first used, so that ``import tipcli`` and ``tipcli --help`` stay light.
"""
from __future__ import annotations

import importlib

from .common.errors import EXIT_INTERRUPTED, EXIT_INVALID, EXIT_NUMERICAL, EXIT_OK, EXIT_OUTPUT  # noqa: F401
from .common.errors import CommandError, Interrupted, ScenarioError, TipcliError  # noqa: F401

# name -> (module, attribute): each command's function and its result
TABLE = {
    "load": ("tipcli.usecases.scenarios", "load"),
    "check": ("tipcli.usecases.scenarios", "check"),
    "explain": ("tipcli.usecases.scenarios", "explain"),
    "shipped_scenarios": ("tipcli.usecases.scenarios", "shipped_scenarios"),
    "copy_scenario": ("tipcli.usecases.scenarios", "copy_scenario"),
    "plugin_catalogue": ("tipcli.usecases.scenarios", "plugin_catalogue"),
    "version": ("tipcli.usecases.scenarios", "version"),
    "scenario_names": ("tipcli.usecases.scenarios", "scenario_names"),
    "resolve_scenario": ("tipcli.usecases.common", "resolve_scenario"),
    "simulate": ("tipcli.usecases.run", "simulate"),
    "open_run": ("tipcli.usecases.run", "open_run"),
    "movie": ("tipcli.usecases.run", "movie"),
    "Result": ("tipcli.usecases.run", "Result"),
    "steady": ("tipcli.usecases.steady", "steady"),
    "SteadyResult": ("tipcli.usecases.steady", "SteadyResult"),
    "work_precision": ("tipcli.usecases.studies", "work_precision"),
    "parameter_sweep": ("tipcli.usecases.studies", "parameter_sweep"),
    "fit": ("tipcli.usecases.studies", "fit"),
    "paper": ("tipcli.paper.command", "paper"),
    "infer": ("tipcli.usecases.infer", "infer"),
    "outline": ("tipcli.usecases.outline", "outline"),
    "anisotropy": ("tipcli.usecases.anisotropy", "anisotropy"),
    "Messages": ("tipcli.usecases.common", "Messages"),
    "Scenario": ("tipcli.scenario.load", "Scenario"),
    "FigureSink": ("tipcli.output.figure_process", "FigureSink"),
    "one_blas_thread_unless_set": ("tipcli.common.processes", "one_blas_thread_unless_set"),
    "ignore_further_interrupts": ("tipcli.common.processes", "ignore_further_interrupts"),
    "handle_interrupts": ("tipcli.common.processes", "handle_interrupts"),
}

DEFAULT = "default"  # ``out=DEFAULT``: the command line's default folder (runs/<name>...)


def __getattr__(name: str):
    try:
        module, attribute = TABLE[name]
    except KeyError:
        raise AttributeError(f"module 'tipcli.api' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attribute)
    if module.startswith("tipcli.usecases.") and not name.startswith("_"):
        value.__module__ = __name__  # its public home (pickling and help find it here too)
    globals()[name] = value  # found once
    return value


def __dir__():
    return sorted(set(globals()) | set(TABLE))
