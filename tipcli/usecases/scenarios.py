"""Scenarios read and checked (``load``, ``check``, ``explain``), the shipped ones listed and
copied, the registered profiles and stopping rules listed, and the version."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

from .._version import __version__
from ..scenario.budget import _duration
from ..common.errors import CommandError, ScenarioError
from ..extensions.loader import catalogue as plugin_rows
from ..extensions.loader import PluginError, disabled_reason, load_file
from ..running.shipped import ShippedError
from ..running.shipped import catalogue as shipped_catalogue
from ..running.shipped import copy as copy_shipped
from ..running.shipped import names as shipped_names
from ..running.shipped import scenarios_folder
from .common import (Messages, given_overrides, Overrides, PathLike, checked_cost, load_checked, load_plugins,
                     load_source, messages_or_quiet, override_list, shared_docs)


def load(source, overrides: Overrides = None, *, plugins: Sequence[PathLike] = (),
         base_dir: Optional[PathLike] = None, **old):
    """A validated scenario from a TOML file, a shipped scenario's name, a dict or another scenario.

    Parameters
    ----------
    source : str, Path, Mapping or Scenario
        A TOML file, a shipped scenario's name ("fucus"), a dict of the same tables, or another
        scenario (loaded again with its own overrides and these).
    overrides : Mapping or sequence of str, optional
        Values changed by their dotted keys, as ``--set`` takes them: a dict
        (``{"stop.t_end": 2.0}``) or strings (``["stop.t_end=2"]``), in the scenario's units.
        ``set=`` is the old spelling, still taken.
    plugins : sequence of str or Path, optional
        Plugin files to load first (they run Python code).
    base_dir : str or Path, optional
        Where a dict scenario's relative files (tables, plugins) are looked up (default: the
        working directory).

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        For a file, key or value the scenario reader refuses, or a plugin file that fails to load.
    TypeError
        For an unknown keyword, or both ``overrides=`` and ``set=``.

    Examples
    --------
    >>> import tipcli
    >>> sc = tipcli.load("fucus", overrides={"stop.t_end": 1.0})
    >>> stiffer = tipcli.load(sc, overrides={"wall.extensibility.scale": 0.5})
    """
    for f in plugins:
        try:
            load_file(f)
        except PluginError as exc:
            raise ScenarioError(Path(f), "plugins", str(exc)) from None
    return load_source(source, override_list(given_overrides(overrides, old, "load")), base_dir=base_dir)


@dataclass
class Check:
    """What ``tipcli check`` found: the scenario is valid (else ScenarioError), its predicted
    work and cost, and what could not be checked without running its plugin files."""

    name: str
    file: Path
    shape: str
    points: int
    t_end: float
    time_unit: str
    work: Optional[dict]
    cost: Optional[str]
    not_checked: list
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)


STAND_IN_COST = ("its steps and time not predicted: the profiles of plugin files not run stand in with the value 0; "
                 "--trust-plugins predicts them")


def _work(work, stand_ins: bool = False) -> Optional[dict]:
    """The predicted work as ``check`` says it; ``stand_ins``: a profile of a plugin file not run
    stands in with the value 0, so the steps and the time predicted from it are not the run's."""
    if work is None:
        return None
    known = work.seconds is not None and not stand_ins
    return {"outline_points": work.outline_points, "records": work.records,
            "steps": work.steps if not stand_ins else None,
            "duration": _duration(work.seconds) if known else None,
            "duration_beyond": work.seconds_beyond, "duration_unknown": STAND_IN_COST if stand_ins else None,
            "memory_mib": work.memory / 2**20, "output_mib": work.output_bytes / 2**20}


@shared_docs
def check(scenario, overrides: Overrides = None, *, plugins: Sequence[PathLike] = (), trust_plugins: bool = False,
          messages: Optional[Messages] = None) -> Check:
    """Validate a scenario without running it (``tipcli check``).

    Parameters
    ----------
    {scenario_and_plugins}
    messages : Messages, optional
        Where the check's notes and warnings go (default: kept on the result only).

    Returns
    -------
    Check
        The scenario's size, its predicted work and cost, and what was not checked.

    Raises
    ------
    ScenarioError
        When the scenario is invalid, or would take too long for no budget given.
    CommandError
        For a plugin file that fails to load, or a value refused with stand-in plugins.
    """
    messages = messages_or_quiet(messages)
    load_plugins(plugins, messages)
    sc, built = load_checked(scenario, override_list(overrides), messages, trust_plugins=trust_plugins)
    for note in getattr(built, "cautions", []):
        messages.note(note)
    from ..running.loop import compression_of, compression_warning

    compressed = compression_of(built.stepper.evaluate(), built.stepper.state.time)
    if compressed is not None:  # at the start (a run also says when it is later)
        messages.warning(compression_warning(compressed, sc))
    cost = checked_cost(sc, built)
    from .run import may_run_again

    again = may_run_again(sc, built)
    if again is not None:
        messages.note(again)
    return Check(name=sc.name, file=sc.file, shape=sc.cell.shape, points=sc.numerics.points, t_end=sc.stop.t_end,
                 time_unit=sc.unit("time") if sc.physical else "",
                 work=_work(built.work, any(n.startswith("profile ") for n in sc.unloaded_plugins)),
                 cost=cost.describe() if cost is not None else None, not_checked=list(sc.unloaded_plugins),
                 notes=messages.notes, warnings=messages.warnings)


@dataclass
class Explanation:
    """What ``tipcli explain`` prints: the per-step pipeline the scenario assembles."""

    name: str
    description: str
    units: str
    unit_names: Optional[dict]
    stages: list
    notes: list
    stop_rules: list
    t_end: float
    time_unit: str
    not_checked: list


@shared_docs
def explain(scenario, overrides: Overrides = None, *, plugins: Sequence[PathLike] = (), trust_plugins: bool = False,
            messages: Optional[Messages] = None) -> Explanation:
    """The per-step pipeline a scenario assembles (``tipcli explain``).

    Nothing is run: the stages are what each time step does, in order, with the scenario's
    profiles, schedules and scheme.

    Parameters
    ----------
    {scenario_and_plugins}
    messages : Messages, optional
        Where the notes and warnings go (default: kept only).

    Returns
    -------
    Explanation
        Its stages, notes and stopping rules, its end time (in ``time_unit``) and units.

    Raises
    ------
    ScenarioError
        When the scenario is invalid.
    CommandError
        For a plugin file that fails to load.
    """
    messages = messages_or_quiet(messages)
    load_plugins(plugins, messages)
    sc, built = load_checked(scenario, override_list(overrides), messages, trust_plugins=trust_plugins)
    names = {k: sc.unit(k) for k in ("length", "stress", "time", "speed")} if sc.physical else None
    return Explanation(name=sc.name, description=sc.description, units=sc.units, unit_names=names,
                       stages=[str(stage) for stage in built.effects], notes=list(built.notes),
                       stop_rules=[r["rule"] for r in sc.stop.rules], t_end=sc.stop.t_end,
                       time_unit=sc.unit("time") if sc.physical else "", not_checked=list(sc.unloaded_plugins))


@dataclass
class Shipped:
    """The shipped scenarios: ``entries`` (name, file, figure, shows) and the ``folder`` they are in."""

    entries: list
    folder: Path


def shipped_scenarios() -> Shipped:
    """The shipped scenarios (``tipcli scenarios``).

    Returns
    -------
    Shipped
        Each scenario's name, file, figure and what it shows, and the folder they are in.

    Raises
    ------
    CommandError
        When the shipped scenarios cannot be read.
    """
    try:
        return Shipped(entries=list(shipped_catalogue()), folder=scenarios_folder())
    except ShippedError as exc:
        raise CommandError(str(exc)) from None


def copy_scenario(name: str, folder: PathLike = ".") -> list[Path]:
    """Write an editable copy of a shipped scenario, and the files it needs, into ``folder``.

    Nothing that exists is replaced: if any of the copy's files exists, nothing is written.

    Parameters
    ----------
    name : str
        The shipped scenario's name ("fucus").
    folder : str or Path, optional
        Where the copy goes (default: the working directory).

    Returns
    -------
    list of Path
        The files written, the scenario first.

    Raises
    ------
    CommandError
        For an unknown name, a destination that is not a folder, or a file that exists already.
    """
    try:
        return copy_shipped(name, folder)
    except ShippedError as exc:
        raise CommandError(str(exc)) from None


@dataclass
class Catalogue:
    """The registered profiles and stopping rules (``rows``: kind, name, source, parameters,
    summary); ``disabled``: why plugins are not loaded, if they are not."""

    rows: list
    disabled: Optional[str]
    warnings: list = field(default_factory=list)


def plugin_catalogue(plugins: Sequence[PathLike] = (), messages: Optional[Messages] = None) -> Catalogue:
    """Every registered profile and stopping rule with its source and parameters.

    Parameters
    ----------
    plugins : sequence of str or Path, optional
        Plugin files to load (after the installed plugins) before listing.
    messages : Messages, optional
        Where warnings about broken installed plugins go (default: kept only).

    Returns
    -------
    Catalogue
        The rows (kind, name, source, parameters, summary) and why plugins are off, if they are.

    Raises
    ------
    CommandError
        For a plugin file that fails to load.
    """
    messages = messages_or_quiet(messages)
    load_plugins(plugins, messages)
    return Catalogue(rows=plugin_rows(), disabled=disabled_reason(), warnings=messages.warnings)


def version() -> str:
    """tipcli's version.

    Returns
    -------
    str
        The version string, as ``tipcli --version`` prints it.
    """
    return __version__


def scenario_names() -> list[str]:
    """The shipped scenarios' names.

    Returns
    -------
    list of str
        The names ``load`` takes; empty where the shipped folder cannot be read.
    """
    try:
        return list(shipped_names())
    except ShippedError:
        return []
