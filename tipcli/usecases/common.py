"""What every command does the same way: where its messages go, loading its scenario (plugins,
range warnings), claiming and writing its output folder, reading a number with a unit.

A command's notes and warnings are said once, here or in its use case, whoever calls it: the
command line passes ``Messages`` that print them, a Python caller gets them on the result.
"""
from __future__ import annotations

import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Optional, Sequence, Union

from ..running.cost import predict_cost, refusal
from ..common.errors import EXIT_INVALID, EXIT_OUTPUT, CommandError, Interrupted, ScenarioError
from ..output.folders import OutputError, OutputWriteError, claim, deferred_signals
from ..common.plugin_failures import SlowPluginNote, running
from ..extensions.loader import PluginError, load_file, load_installed
from ..scenario.load import Scenario, apply_overrides, load_scenario, load_scenario_plugins, parse_scenario
from ..scenario.ranges import range_warnings
from ..running.shipped import ShippedError, scenario_path
from ..common.units import UnitError, convert
from .values import plain_value

PathLike = Union[str, Path]
Overrides = Union[Mapping[str, Any], Sequence[str], None]


# Docstring texts several use cases share word for word (the same parameter, the same meaning).
# A docstring names one by a line that holds only "{name}"; ``shared_docs`` writes it in there.
SHARED_DOCS = {
    "scenario": "scenario : str, Path, Mapping or Scenario\n    The scenario, as ``load`` takes it.",
    "overrides_or_set": ("overrides : Mapping or sequence of str, optional\n    Dotted keys changed, as ``--set`` "
                         "takes them; ``set=`` is the old spelling, still taken."),
    "plugins": "plugins : sequence of str or Path, optional\n    Plugin files to load first (they run Python code).",
    "scenario_and_plugins": ("scenario : str, Path, Mapping or Scenario\n    The scenario, as ``load`` takes it.\n"
                             "overrides : Mapping or sequence of str, optional\n    Dotted keys changed, as ``--set`` "
                             "takes them.\nplugins : sequence of str or Path, optional\n    Plugin files to load first "
                             "(they run Python code).\ntrust_plugins : bool, optional\n    Also run the plugin files "
                             "the scenario names (default: they are read, not run)."),
    "overwrite_kept": "overwrite : bool, optional\n    Replace an earlier result there (default: it is kept).",
    "folder_written": "Returns\n-------\nPath\n    The folder written.",
    "movie_path": "Returns\n-------\nPath\n    The movie's path.",
}


def shared_docs(fn: Callable) -> Callable:
    """``fn`` with each "{name}" line of its docstring replaced by SHARED_DOCS[name], indented as that line."""
    if fn.__doc__:
        lines = []
        for line in fn.__doc__.splitlines():
            name = line.strip()
            if not (name.startswith("{") and name.endswith("}")):
                lines.append(line)
                continue
            indent = line[:len(line) - len(line.lstrip())]
            lines += [indent + part if part else "" for part in SHARED_DOCS[name[1:-1]].splitlines()]
        fn.__doc__ = "\n".join(lines)
    return fn


def _quiet(text: str) -> None:
    """A message nobody prints (it is still kept on the result)."""


@dataclass
class Messages:
    """Where a command's lines go while it works, and what it said.

    Parameters
    ----------
    err : callable, optional
        Takes each note, warning and line of a study's progress (the command line's stderr;
        default: nobody prints them).
    out : callable, optional
        Takes the lines the command prints as it goes (the command line's stdout).
    notes : list, optional
        The notes said, without the prefix.
    warnings : list, optional
        The warnings said, without the prefix.
    """

    err: Callable[[str], None] = _quiet
    out: Callable[[str], None] = _quiet
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def note(self, text: str) -> None:
        """Keep a note and say it on ``err`` as "note: ...".

        Parameters
        ----------
        text : str
            The note: something worth knowing that asks for nothing (a default taken, a copy made).
        """
        self._keep(self.notes, "note", text)

    def warning(self, text: str) -> None:
        """Keep a warning and say it on ``err`` as "warning: ...".

        Parameters
        ----------
        text : str
            The warning (a value outside the range the paper measured, say).
        """
        self._keep(self.warnings, "warning", text)

    def _keep(self, kept: list, kind: str, text: str) -> None:
        kept.append(text)
        self.err(f"{kind}: {text}")


def messages_or_quiet(messages: Optional[Messages]) -> Messages:
    return messages if messages is not None else Messages()


def interrupted(during: str, exc: Optional[BaseException] = None) -> Interrupted:
    """The Interrupted error of Ctrl-C while ``during``, naming the plugin code that was running."""
    busy = running(exc)
    return Interrupted(f"interrupted while {during}" + (f" ({busy} was running)" if busy else ""))


def override_list(values: Overrides) -> list[str]:
    """``{"wall.flow_coupling": 0.3}`` or ``["wall.flow_coupling=0.3"]`` as ``--set`` strings."""
    if values is None:
        return []
    if isinstance(values, Mapping):
        # imported here: only a Python caller's dict needs it, and the sweep package takes 0.1 s
        # of every command's start-up on this machine
        from ..sweep.design import toml_value

        return [f"{key}={toml_value(plain_value(str(key), value))}" for key, value in values.items()]
    if isinstance(values, str):
        return [values]
    return [str(v) for v in values]


def scenario_file(source: PathLike) -> Path:
    """The scenario file ``source`` names: a file, or the name of a shipped scenario
    (``tipcli scenarios`` lists them) where no such file exists."""
    try:
        return scenario_path(source)
    except ShippedError as exc:
        message = str(exc)
        raise ScenarioError(source, "", message.split(": ", 1)[1] if message.startswith(f"{source}: ")
                            else message) from None


def shipped_copy_note(source: PathLike, path: Path) -> Optional[str]:
    """The note for a bare name that runs a shipped scenario while a file of that name is here."""
    own = Path(f"{source}.toml")
    if Path(source) != path and own.is_file():  # a copy here of the same name is not what runs
        return f"{source} is the shipped scenario ({path}); to use {own} give its file name: {own}"
    return None


def load_plugins(plugin_files: Sequence[PathLike], messages: Messages, option: str = "--plugin") -> None:
    """Installed plugins (a warning when one is broken) and plugin files (an error when broken)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problems = load_installed()
        for problem in problems:
            messages.warning(problem)
        for f in plugin_files or ():
            try:
                load_file(f)
            except PluginError as exc:
                raise CommandError(f"{option} {f}: {exc}") from None
    except KeyboardInterrupt as exc:
        if isinstance(exc, Interrupted):
            raise
        raise interrupted("loading plugins", exc) from None


def load_source(source, overrides: list[str], base_dir: Optional[PathLike] = None,
                trust_plugins: bool = True) -> Scenario:
    """A validated scenario from a file, a shipped scenario's name, a dict or another scenario."""
    if isinstance(source, Scenario):
        if source.file.is_file():
            sc = load_scenario(source.file, list(source.overrides) + overrides, trust_plugins=trust_plugins)
        else:
            return load_source(source.resolved, list(source.overrides) + overrides, base_dir=source.file.parent)
    elif isinstance(source, Mapping):
        name = str(source.get("name", "scenario"))
        path = Path(base_dir if base_dir is not None else Path.cwd()) / f"{name}.toml"
        data = apply_overrides(dict(source), overrides, path)
        load_scenario_plugins(data, path)
        sc = parse_scenario(data, path)
    else:
        sc = load_scenario(scenario_file(source), overrides, trust_plugins=trust_plugins)
    sc.overrides = tuple(overrides)
    return sc


def load_checked(source, overrides: list[str], messages: Messages, build: bool = True,
                 trust_plugins: bool = True, base_dir: Optional[PathLike] = None):
    """The scenario and (with ``build``) its assembled run, with its range warnings said once
    (and kept in the run's notes); a slow plugin is noted as it runs."""
    from ..scenario.build import build as assemble

    sc = built = None
    try:
        with SlowPluginNote(messages.err):
            sc = load_source(source, overrides, base_dir=base_dir, trust_plugins=trust_plugins)
            built = assemble(sc) if build else None
    except ScenarioError as exc:
        if sc is not None and any(n.startswith("profile ") for n in sc.unloaded_plugins):  # a stand-in's values?
            raise CommandError(f"{exc} (checked without the scenario's plugin files, whose profiles stand in "
                               "with the value 0: pass --trust-plugins to check with them)") from None
        raise
    except KeyboardInterrupt as exc:
        if isinstance(exc, Interrupted):
            raise
        raise interrupted(f"loading {source if not isinstance(source, Mapping) else 'the scenario'}", exc) from None
    for text in range_warnings(sc):
        messages.warning(f"{sc.file}: {text}")
        if built is not None:
            built.notes.append(f"warning: {text}")
    return (built.scenario if built is not None else sc), built  # what runs (build leaves sc as it is)


@contextmanager
def claimed(out: Optional[PathLike], default: Path, kind: str, overwrite: bool) -> Iterator:
    """The output folder claimed before any work is done (OutputError, exit code 2, when it is refused); the
    claim is undone when nothing gets written (tipcli.output.folders has the policy)."""
    folder = None
    try:
        with deferred_signals():  # an interrupt while the folder is made lands once it is claimed
            folder = claim(Path(out) if out is not None else default, kind, overwrite=overwrite)
    except OutputError as exc:  # kept as it is (a Python caller may catch it), with its exit code
        exc.exit_code = EXIT_INVALID
        raise
    except KeyboardInterrupt:  # then the claim is undone
        if folder is not None:
            folder.abandon()
        raise
    try:
        yield folder
    finally:
        folder.abandon()


def write_into(folder, write: Callable, messages: Messages) -> Path:
    """``write(folder)``: a failure while writing is a CommandError of exit 4; the folder's notes
    (an earlier result kept) are said. Returns the folder written."""
    try:
        write(folder)
    except OutputWriteError as exc:
        raise CommandError(f"{exc}; nothing was written", EXIT_OUTPUT) from None
    for note in folder.notes:
        messages.note(note)
    return folder.path


def quantity(text: Optional[Union[str, float]], kind: str, physical: bool, option: str) -> Optional[float]:
    """A number, or (in physical units) a number with a unit such as '0.3 MPa'."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        pass
    if not physical:
        raise CommandError(f"{option} {text!r}: give a plain number (the units are nondimensional)", EXIT_INVALID)
    try:
        return convert(str(text), kind)
    except UnitError as exc:
        raise CommandError(f"{option}: {exc}") from None


def resolve_scenario(source: PathLike) -> tuple[Path, Optional[str]]:
    """The scenario file ``source`` names, and a note where a bare name hides a file of that name.

    Parameters
    ----------
    source : str or Path
        A scenario file, or a shipped scenario's name.

    Returns
    -------
    tuple of (Path, str or None)
        The file, and (where a bare name runs a shipped scenario while a file of that name is
        here) the note that says so.

    Raises
    ------
    ScenarioError
        When ``source`` is neither a file nor a shipped scenario.
    """
    path = scenario_file(source)
    return path, shipped_copy_note(source, path)


def checked_cost(sc, built, messages: Optional[Messages] = None):
    """The run's predicted cost (its scheme's cost model), said on ``messages.out`` when given;
    a ScenarioError with the prediction when the run would take too long for no budget given."""
    try:
        cost = predict_cost(sc, built)
    except KeyboardInterrupt as exc:
        raise interrupted("predicting the run's cost", exc) from None
    if cost is not None and messages is not None:
        messages.out(f"predicted cost: {cost.describe()}")
    why = refusal(sc, cost)
    if why is not None:
        raise ScenarioError(sc.file, "numerics.points", why)
    return cost


def given_overrides(overrides: Overrides, old: dict, function: str) -> Overrides:
    """``overrides``, or the same given by its old spelling ``set=`` (which shadowed a builtin;
    still taken), from a function's other keywords ``old``."""
    unknown = sorted(k for k in old if k != "set")
    if unknown:
        raise TypeError(f"{function}() got an unexpected keyword argument {unknown[0]!r}")
    if "set" not in old:
        return overrides
    if overrides is not None:
        raise TypeError(f"{function}() got both overrides= and its old spelling set=")
    return old["set"]
