"""The plugin API: register your own wall-property profiles and stopping rules.

A plugin is ordinary Python that uses the same decorators as tipcli's built-ins::

    from tipcli.plugins import Parameter, Profile, register_profile

    @register_profile("moving-ring")
    class MovingRing(Profile):
        \"\"\"A ring of high extensibility that moves from the pole to the flank.\"\"\"
        parameters = {"scale": Parameter(1.0, positive=True), "speed": Parameter(0.1)}
        def values(self, x, t):
            ...

Plugins are loaded from three places: installed packages (entry point groups
``tipcli.profiles`` and ``tipcli.stopping_rules``; skipped when TIPCLI_DISABLE_PLUGINS=1),
files given with ``--plugin path.py``, and files a scenario lists in ``plugins = [...]``
(resolved relative to the scenario file).
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import warnings
from pathlib import Path

from .core.scheme import Scheme
from .profiles import PROFILES, Profile, Shape, register_profile
from .schemes import SCHEMES, register_scheme
from .registry import Parameter, PluginError
from .stopping import STOP_RULES, Monitor, StopRule, register_stop_rule

__all__ = ["Parameter", "Profile", "Shape", "register_profile", "StopRule", "Monitor", "register_stop_rule", "Scheme",
           "register_scheme",
           "PluginError", "load_installed", "load_file", "catalogue"]

ENTRY_POINT_GROUPS = {"tipcli.profiles": PROFILES, "tipcli.stopping_rules": STOP_RULES, "tipcli.schemes": SCHEMES}
_BASES = {"tipcli.profiles": Profile, "tipcli.stopping_rules": StopRule, "tipcli.schemes": Scheme}
_NAME_ATTRIBUTES = {"tipcli.profiles": "profile_name", "tipcli.stopping_rules": "rule_name", "tipcli.schemes": "name"}
_loaded_files: dict[str, str] = {}
_installed_done = False


def load_installed(force: bool = False) -> list[str]:
    """Load plugins of installed packages once; returns warnings for those that failed.

    A plugin that fails to import only warns: the failure is remembered, and a scenario that
    names it gets an error that says why it is missing.
    """
    global _installed_done
    if (_installed_done and not force) or os.environ.get("TIPCLI_DISABLE_PLUGINS", "") not in ("", "0"):
        return []
    _installed_done = True
    from importlib.metadata import entry_points

    problems = []
    for group, registry in ENTRY_POINT_GROUPS.items():
        for ep in entry_points(group=group):
            dist = getattr(ep, "dist", None)
            source = f"package {dist.name}" if dist is not None else f"package entry point {ep.value}"
            try:
                with registry.source(source):
                    obj = ep.load()
                    if ep.name not in registry:
                        _check_plugin_class(obj, group, ep.name)
                        registry.add(ep.name, obj)
                        setattr(obj, _NAME_ATTRIBUTES[group], ep.name)
            except Exception as exc:  # a broken installed plugin must not break unrelated runs
                message = f"{source} ({ep.value}): {type(exc).__name__}: {exc}"
                registry.broken.setdefault(ep.name, message)
                problems.append(f"plugin {ep.name!r} from {message}")
                warnings.warn(f"tipcli: could not load plugin {ep.name!r} from {message}", stacklevel=2)
    return problems


def _check_plugin_class(obj, group: str, name: str) -> None:
    base = _BASES[group]
    if not (isinstance(obj, type) and issubclass(obj, base)):
        raise PluginError(f"entry point {name!r} must name a subclass of tipcli.plugins.{base.__name__}, got {obj!r}")


def load_file(path, relative_to=None) -> str:
    """Import a plugin file (once); its decorators register what it defines.

    Raises PluginError naming the file when it is missing, fails to import or registers a
    duplicate name.
    """
    p = Path(path)
    if relative_to is not None and not p.is_absolute():
        p = Path(relative_to) / p
    p = p.resolve()
    key = str(p)
    if key in _loaded_files:
        return _loaded_files[key]
    if not p.is_file():
        raise PluginError(f"plugin file {path} not found" + (f" (looked in {p.parent})" if relative_to else ""))
    name = "tipcli_plugin_" + hashlib.sha1(key.encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(name, p)
    if spec is None or spec.loader is None:
        raise PluginError(f"plugin file {path} cannot be imported (is it a .py file?)")
    module = importlib.util.module_from_spec(spec)
    source = f"file {path}"
    sys.modules[name] = module
    try:
        with PROFILES.source(source), STOP_RULES.source(source):
            spec.loader.exec_module(module)
    except PluginError as exc:
        sys.modules.pop(name, None)
        raise PluginError(f"plugin file {path}: {exc}") from None
    except BaseException as exc:
        sys.modules.pop(name, None)
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        raise PluginError(f"plugin file {path} failed to import: {type(exc).__name__}: {exc}") from None
    _loaded_files[key] = source
    return source


def catalogue() -> list[dict]:
    """Every registered profile and stopping rule: kind, name, source, parameters, summary."""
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
