"""Loading plugins: the code that registers profiles, stopping rules and schemes of its own.

A plugin uses the decorators and base classes of the registries beside this module; plugin
authors import them (and ``load_file``, ``provenance`` ...) from the face ``tipcli.plugins``.

Plugins are loaded from three places: installed packages (entry point groups
``tipcli.profiles`` and ``tipcli.stopping_rules``), files given with ``--plugin path.py``, and
files a scenario lists in ``plugins = [...]`` (resolved relative to the scenario file). A plugin
is Python code: loading it runs it. ``TIPCLI_DISABLE_PLUGINS`` set to anything but "" or "0"
turns every route off (``disabled_reason``).

Each plugin is loaded once per process, however it is reached: a file is known by its device
and inode (so a symlink or a second path to it is the same file), and a file that is the module
of an installed plugin package is that package. ``provenance()`` lists what was loaded.
"""
from __future__ import annotations

import ast
import contextlib
import copy
import hashlib
import importlib.util
import os
import sys
import warnings
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from ..common.plugin_failures import PLUGIN_PATHS, Running, display_path, location, what_happened
from ..core.scheme import Scheme
from .profiles import PROFILES, Profile
from .schemes import SCHEMES
from .registry import PluginError
from .stopping import STOP_RULES, StopRule

__all__ = ["load_installed", "load_file", "catalogue", "provenance", "disabled_reason", "unloaded", "declared_names"]

DISABLE_VARIABLE = "TIPCLI_DISABLE_PLUGINS"
ENTRY_POINT_GROUPS = {"tipcli.profiles": PROFILES, "tipcli.stopping_rules": STOP_RULES, "tipcli.schemes": SCHEMES}
_BASES = {"tipcli.profiles": Profile, "tipcli.stopping_rules": StopRule, "tipcli.schemes": Scheme}
_NAME_ATTRIBUTES = {"tipcli.profiles": "profile_name", "tipcli.stopping_rules": "rule_name", "tipcli.schemes": "name"}
_files: dict[tuple[int, int], str] = {}        # (device, inode) of a loaded plugin file -> its source
_package_modules: dict[str, str] = {}          # top-level module of a plugin package -> its source
_provenance: list[dict] = []                   # one entry per plugin file or package, in load order
_installed_done = False


def disabled_reason() -> Optional[str]:
    """Why plugins are off, or None when they are on.

    TIPCLI_DISABLE_PLUGINS unset, empty or "0" (spaces aside): on. Any other value, "false" and
    "no" included, turns them off: setting the variable at all means "no plugin code".

    Returns
    -------
    str or None
        The reason, naming the variable and its value; None when plugins are on.
    """
    value = os.environ.get(DISABLE_VARIABLE, "")
    if value.strip() in ("", "0"):
        return None
    return f"plugins are disabled ({DISABLE_VARIABLE}={value!r})"


def _names() -> set[tuple[str, str]]:
    return {("profile", n) for n in PROFILES} | {("stopping rule", n) for n in STOP_RULES}


def _forget(added: set[tuple[str, str]]) -> None:
    for kind, name in added:
        (PROFILES if kind == "profile" else STOP_RULES).remove(name)


def _identity(path: Path) -> tuple[int, int]:
    st = os.stat(path)
    return (st.st_dev, st.st_ino)


def _module_from(path: Path, ident: tuple[int, int]):
    """An imported module whose file is ``path`` (under any name), or None."""
    for module in list(sys.modules.values()):
        f = getattr(module, "__file__", None)
        if isinstance(f, str) and os.path.basename(f) == path.name:
            try:
                if _identity(Path(f)) == ident:
                    return module
            except OSError:
                continue
    return None


# whole: one pass over the entry points; each branch is a distinct failure (import, duplicate, type) warned once
def load_installed(force: bool = False) -> list[str]:
    """Load the plugins of installed packages, once per process.

    A plugin that fails to import only warns: the failure is remembered, and a scenario that
    names it gets an error that says why it is missing. An entry point whose name is already
    taken (by a built-in or another package) is not used, with a warning.

    Parameters
    ----------
    force : bool, optional
        Read the entry points again, even when they were read already.

    Returns
    -------
    list of str
        The problems found (broken plugins, names taken); empty when plugins are disabled or
        were loaded already.
    """
    global _installed_done
    if (_installed_done and not force) or disabled_reason():
        return []
    _installed_done = True
    from importlib.metadata import entry_points

    problems = []
    installed = entry_points()  # read once for every group: each reading scans every installed package
    for group, registry in ENTRY_POINT_GROUPS.items():
        for ep in installed.select(group=group):
            dist = getattr(ep, "dist", None)
            source = f"package {dist.name}" if dist is not None else f"package entry point {ep.value}"
            before = _names()
            try:
                _reuse_loaded_file(ep)
                with PROFILES.source(source), STOP_RULES.source(source), Running(f"{source} ({ep.value})"):
                    obj = ep.load()
                    _note_package(ep, dist, source)
                    if ep.name in registry and registry[ep.name] is not obj:
                        problem = (f"entry point {ep.name!r} of {source} ({ep.value}) is not used: the "
                                   f"{registry.what} name {ep.name!r} is taken by {registry.sources[ep.name]}")
                        problems.append(problem)
                        warnings.warn(f"tipcli: {problem}", stacklevel=2)
                    elif ep.name not in registry:
                        base = _BASES[group]
                        if not (isinstance(obj, type) and issubclass(obj, base)):
                            raise PluginError(f"entry point {ep.name!r} must name a subclass of "
                                              f"tipcli.plugins.{base.__name__}, got {obj!r}")
                        registry.add(ep.name, obj)
                        setattr(obj, _NAME_ATTRIBUTES[group], ep.name)
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # a broken installed plugin must not break unrelated runs
                _forget(_names() - before)
                where = location(exc)
                at = f" at {display_path(where[0])}, line {where[1]}" if where else ""
                text = str(exc) if isinstance(exc, PluginError) else what_happened(exc)
                message = f"{source} ({ep.value}): {text}{at}"
                registry.broken.setdefault(ep.name, message)
                problems.append(f"plugin {ep.name!r} from {message}")
                warnings.warn(f"tipcli: could not load plugin {ep.name!r} from {message}", stacklevel=2)
                continue
            _record_package(dist, source, sorted(n for _, n in _names() - before))
    return problems


def _reuse_loaded_file(ep) -> None:
    """When the entry point's module was already loaded as a plugin file, import that one again
    under the module's name (not a second copy, whose classes would be duplicates)."""
    module_name = getattr(ep, "module", ep.value.split(":")[0])
    if "." in module_name or module_name in sys.modules or not _files:
        return
    spec = importlib.util.find_spec(module_name)
    if spec is None or not spec.origin or not os.path.isfile(spec.origin):
        return
    loaded = _module_from(Path(spec.origin), _identity(Path(spec.origin)))
    if loaded is not None and _identity(Path(spec.origin)) in _files:
        sys.modules[module_name] = loaded


def _note_package(ep, dist, source: str) -> None:
    """Remember the package's top-level module: its files are plugin code, and a plugin file
    that is one of them is this package."""
    top = getattr(ep, "module", ep.value.split(":")[0]).split(".")[0]
    module = sys.modules.get(top)
    f = getattr(module, "__file__", None)
    if isinstance(f, str):
        p = os.path.realpath(f)
        PLUGIN_PATHS.add(os.path.dirname(p) if os.path.basename(p) == "__init__.py" else p)
    _package_modules.setdefault(top, source)


def _record_package(dist, source: str, provides: list[str]) -> None:
    name = dist.name if dist is not None else source
    for entry in _provenance:
        if entry["kind"] == "package" and entry["package"] == name:
            entry["provides"] = sorted(set(entry["provides"]) | set(provides))
            return
    _provenance.append({"kind": "package", "package": name,
                        "version": dist.version if dist is not None else None, "provides": provides})


# whole: one guard per way a plugin file can fail (missing, refused, not .py, a bad import), each with its own message
def load_file(path, relative_to=None) -> str:
    """Import a plugin file, once per file; its decorators register what it defines.

    Parameters
    ----------
    path : str or Path
        The plugin file (a ``.py`` file).
    relative_to : str or Path, optional
        The folder a relative ``path`` is taken from (a scenario's folder; default: the working
        directory).

    Returns
    -------
    str
        Its source label: "file PATH", or "package NAME" when the file is a plugin package's
        module.

    Raises
    ------
    PluginError
        Naming the file, when plugins are disabled, the file is missing or not a ``.py`` file,
        fails to import (with the line of the file where it failed) or registers a name already
        taken.
    """
    reason = disabled_reason()
    if reason:
        raise PluginError(f"{reason}: plugin file {path} not loaded")
    p = Path(path)
    if relative_to is not None and not p.is_absolute():
        p = Path(relative_to) / p
    p = p.resolve()
    if not p.is_file():
        raise PluginError(f"plugin file {path} not found" + (f" (looked in {p.parent})" if relative_to else ""))
    ident = _identity(p)
    if ident in _files:
        return _files[ident]
    known = _module_from(p, ident)
    if known is not None:  # imported already: by a plugin package, or by another plugin file
        top = known.__name__.split(".")[0]
        source = _package_modules.get(top) or f"file {path}"
        _files[ident] = source
        if top not in _package_modules:
            _record_file(p, p.read_bytes(), [])
        return source
    if p.suffix != ".py":
        raise PluginError(f"plugin file {path} cannot be imported: plugin files are Python files ending in .py")
    try:
        code_bytes = p.read_bytes()
    except OSError as exc:
        raise PluginError(f"plugin file {path} cannot be read: {exc.strerror}") from None
    name = "tipcli_plugin_" + hashlib.sha1(str(p).encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(name, p)
    module = importlib.util.module_from_spec(spec)
    source = f"file {path}"
    before = _names()
    sys.modules[name] = module
    PLUGIN_PATHS.add(str(p))
    try:
        with PROFILES.source(source), STOP_RULES.source(source), Running(f"plugin file {path}"):
            # Compiled from the bytes that are hashed (and no __pycache__ is written next to it).
            exec(compile(code_bytes, str(p), "exec"), module.__dict__)
    except BaseException as exc:
        sys.modules.pop(name, None)
        _forget(_names() - before)
        if isinstance(exc, KeyboardInterrupt):
            raise
        where = location(exc)
        at = f" (at {display_path(where[0])}, line {where[1]})" if where else ""
        if isinstance(exc, SyntaxError):
            raise PluginError(f"plugin file {path} is not valid Python: {exc.msg} (line {exc.lineno})") from None
        if isinstance(exc, PluginError):
            raise PluginError(f"plugin file {path}: {exc}{at}") from None
        raise PluginError(f"plugin file {path} failed to import: {what_happened(exc)}{at}") from None
    _files[ident] = source
    _record_file(p, code_bytes, sorted(n for _, n in _names() - before))
    return source


def _record_file(path: Path, data: bytes, provides: list[str]) -> None:
    _provenance.append({"kind": "file", "path": str(path), "sha256": hashlib.sha256(data).hexdigest(),
                        "provides": provides})


def provenance() -> list[dict]:
    """Every plugin loaded in this process, in load order.

    Returns
    -------
    list of dict
        A copy, one entry per file or package. Files: {"kind": "file", "path": resolved absolute
        path, "sha256": hex digest of the bytes that were run, "provides": [names]}; packages:
        {"kind": "package", "package": distribution name, "version": its version, "provides":
        [names]}.
    """
    return copy.deepcopy(_provenance)


def catalogue() -> list[dict]:
    """Every registered profile and stopping rule, and the plugins that failed to load.

    Returns
    -------
    list of dict
        One row each: ``kind``, ``name``, ``source`` ("built-in", "file ...", "package ..." or
        "failed to load"), ``parameters`` (name -> description) and ``summary``.
    """
    rows = []
    for kind, registry in (("profile", PROFILES), ("stopping rule", STOP_RULES)):
        for name, cls in sorted(registry.items()):
            params = {k: v.describe() for k, v in getattr(cls, "parameters", {}).items()}
            rows.append({"kind": kind, "name": name, "source": registry.sources.get(name, "built-in"),
                         "parameters": params, "summary": cls.summary()})
        for name, why in sorted(registry.broken.items()):
            if name not in registry:
                rows.append({"kind": kind, "name": name, "source": "failed to load", "parameters": {},
                             "summary": why})
    return rows


# ----------------------------------------------------------------------------- not loading


def declared_names(path) -> list[tuple[str, str]]:
    """What a plugin file registers with a literal name, found by reading its source, not running it.

    Parameters
    ----------
    path : str or Path
        The plugin file.

    Returns
    -------
    list of tuple of (str, str)
        (kind, name): kind is "profile" or "stopping rule".

    Raises
    ------
    PluginError
        When the file cannot be read or is not valid Python.
    """
    p = Path(path)
    try:
        tree = ast.parse(p.read_bytes(), filename=str(p))
    except SyntaxError as exc:
        raise PluginError(f"plugin file {path} is not valid Python: {exc.msg} (line {exc.lineno})") from None
    except (OSError, ValueError) as exc:
        raise PluginError(f"plugin file {path} cannot be read: {type(exc).__name__}") from None
    kinds = {"register_profile": "profile", "register_stop_rule": "stopping rule"}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and node.args:
            fn = node.func
            fname = fn.id if isinstance(fn, ast.Name) else fn.attr if isinstance(fn, ast.Attribute) else None
            arg = node.args[0]
            if fname in kinds and isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                found.append((kinds[fname], arg.value))
    return found


def _stand_in(kind: str, name: str, label: str, notes: list) -> type:
    """A class that takes the place of a plugin's profile or rule that was not loaded."""
    note = f"{kind} '{name}' comes from plugin file {label}, not loaded: its parameters and values are not checked"

    def init(self, **params):
        self.given = params
        if note not in notes:
            notes.append(note)

    if kind == "profile":
        return type("NotLoadedProfile", (Profile,), {
            "__doc__": f"Stands for profile '{name}' of {label} (not loaded).", "__init__": init, "unloaded": True,
            "profile_name": name,
            "values": lambda self, x: np.zeros_like(x)})
    return type("NotLoadedRule", (StopRule,), {
        "__doc__": f"Stands for stopping rule '{name}' of {label} (not loaded).", "__init__": init,
        "unloaded": True, "rule_name": name, "check": lambda self, m: None})


@contextlib.contextmanager
# whole: a context manager whose set-up and tear-down must stay side by side (stand-ins added, then removed)
def unloaded(files: list[tuple[str, Path]], option: str = "--trust-plugins") -> Iterator[list[str]]:
    """Read a scenario's plugin files without running them, for the length of a ``with`` block.

    While the block runs, what each file registers (with a literal name) is known by name only,
    through a stand-in; other unknown names say the files were not loaded.

    Parameters
    ----------
    files : list of tuple of (str, Path)
        Each file as the scenario writes it, and resolved.
    option : str, optional
        The option that would load them, named in the notes and errors.

    Yields
    ------
    list of str
        The notes to show ("... not checked"), filled while and after the block runs.

    Raises
    ------
    PluginError
        For a missing or invalid file.
    """
    notes: list[str] = []
    added: list[tuple[object, str]] = []
    for label, path in files:
        if not path.is_file():
            raise PluginError(f"plugin file {label} not found (looked in {path.parent})")
    files = [(label, path) for label, path in files if _identity(path) not in _files]  # loaded already: known
    shown = ", ".join(label for label, _ in files)
    try:
        for label, path in files:
            if path.suffix != ".py":
                raise PluginError(f"plugin file {label} cannot be imported: plugin files are Python files "
                                  "ending in .py")
            for kind, name in declared_names(path):
                registry = PROFILES if kind == "profile" else STOP_RULES
                if name in registry:
                    continue
                with registry.source(f"file {label}, not loaded"):
                    registry.add(name, _stand_in(kind, name, label, notes))
                added.append((registry, name))
        for registry in (PROFILES, STOP_RULES):
            registry.unknown_hint = (f"; the scenario's plugin files ({shown}) were not loaded, pass {option} "
                                     "to load them") if files else ""
        yield notes
    finally:
        for registry, name in added:
            registry.remove(name)
        for registry in (PROFILES, STOP_RULES):
            registry.unknown_hint = ""
    if files:
        notes.append(f"plugin files not loaded (they are Python code; pass {option} to run them): {shown}")
