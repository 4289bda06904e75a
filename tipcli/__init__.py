"""tipcli: tip growth of walled cells with the anisotropic-viscoplastic thin-shell model.

The stable Python API is what ``__all__`` names (see docs/python.md)::

    import tipcli
    result = tipcli.simulate("fucus", overrides={"stop.t_end": 1.0})  # a shipped scenario, or a TOML file
    again = tipcli.open(result.write("runs/fucus"))              # a run folder read back

Use ``import tipcli`` (not ``from tipcli import *``, which would hide the built-in ``open``).

The names are imported on first use (``tipcli.api`` is the table of where each one is), so
``import tipcli`` (and ``tipcli --help``) stays light.
"""

from ._version import __version__

__all__ = ["__version__", "load", "simulate", "steady", "work_precision", "parameter_sweep", "infer", "anisotropy",
           "fit", "open", "Result", "SteadyResult", "Scenario", "ScenarioError"]

_API = {"load", "simulate", "steady", "work_precision", "parameter_sweep", "infer", "anisotropy", "fit", "Result",
        "SteadyResult", "Scenario", "ScenarioError"}


def __getattr__(name):
    if name == "open":  # a run folder read back (api.open_run); no module of tipcli binds the name
        name = "open_run"
    elif name not in _API:
        raise AttributeError(f"module 'tipcli' has no attribute {name!r}")
    from . import api

    return getattr(api, name)


def __dir__():
    return sorted(set(globals()) | set(__all__))
