"""Containing plugin code: what a plugin's own failure is reported as.

A profile or stopping rule from a plugin runs code tipcli does not control. Whatever it raises
(an exception, ``sys.exit``) is turned into a ``PluginFailure`` whose message names the
profile or rule, where it comes from, what went wrong and the line of the user's file it
happened at (the last frame of the traceback that lies in a plugin file or package).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Optional

# Resolved paths of plugin files and of the directories (or module files) of plugin packages;
# tipcli.plugins adds to them as it loads plugins.
PLUGIN_PATHS: set[str] = set()
_TIPCLI_DIR = str(Path(__file__).resolve().parent.parent)
_RUNNING: list[str] = []  # labels of the plugin code running now (innermost last)
_INTERRUPTED: list = [None, None]  # the KeyboardInterrupt last seen leaving plugin code, and that code's label


class PluginFailure(RuntimeError):
    """Plugin code raised, called sys.exit or returned something unusable.

    ``info`` is a dict for summaries: kind ("profile" | "stopping rule"), name, source, and
    file and line when known.
    """

    def __init__(self, message: str, info: Optional[dict] = None):
        self.info = dict(info or {})
        super().__init__(message)


def _resolved(filename: str) -> str:
    try:
        return os.path.realpath(filename)
    except (OSError, ValueError):
        return filename


def _in_plugin(path: str) -> bool:
    return path in PLUGIN_PATHS or any(path.startswith(p + os.sep) for p in PLUGIN_PATHS)


def _outside_tipcli_and_python(path: str) -> bool:
    if path.startswith(_TIPCLI_DIR + os.sep) or path.startswith("<"):
        return False
    prefixes = {os.path.realpath(p) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    return not any(path.startswith(p + os.sep) for p in prefixes)


def location(exc: BaseException) -> Optional[tuple[str, int]]:
    """(file, line) of the last traceback frame in a plugin file or package; failing that, the
    last frame outside tipcli and the Python installation; None when there is none."""
    frames = []
    tb = exc.__traceback__
    while tb is not None:
        frames.append((_resolved(tb.tb_frame.f_code.co_filename), tb.tb_lineno))
        tb = tb.tb_next
    for test in (_in_plugin, _outside_tipcli_and_python):
        hits = [f for f in frames if test(f[0])]
        if hits:
            return hits[-1]
    return None


def display_path(path: str) -> str:
    """``path`` relative to the working directory when it lies below it, else absolute."""
    try:
        return str(Path(path).relative_to(Path.cwd()))
    except ValueError:
        return path


def _hint(exc: BaseException) -> str:
    """For a misspelt attribute of an object tipcli hands to plugins (a Monitor, a Shape): what it has."""
    import dataclasses

    if not isinstance(exc, AttributeError):
        return ""
    obj = getattr(exc, "obj", None)
    if obj is None or not dataclasses.is_dataclass(obj) or not type(obj).__module__.startswith("tipcli."):
        return ""
    fields = ", ".join(f.name for f in dataclasses.fields(obj))
    return f" (a {type(obj).__name__} has: {fields})"


def what_happened(exc: BaseException) -> str:
    """'raised KeyError: 'tip'' or 'called sys.exit(0)'."""
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r})"
    text = str(exc)
    return f"raised {type(exc).__name__}" + (f": {text}" if text else "") + _hint(exc)


def failure(label: str, exc: BaseException, info: Optional[dict] = None) -> PluginFailure:
    """The PluginFailure for ``exc`` raised by the plugin code described by ``label``
    (e.g. "profile 'two-zones' (file my_profiles.py)")."""
    info = dict(info or {})
    where = location(exc)
    at = ""
    if where is not None:
        info.setdefault("file", where[0])
        info.setdefault("line", where[1])
        at = f" at {display_path(where[0])}, line {where[1]}"
    info["error"] = what_happened(exc)
    return PluginFailure(f"{label} {what_happened(exc)}{at}", info)


def running(interrupt: Optional[BaseException] = None) -> Optional[str]:
    """The plugin code running now, or the one ``interrupt`` (a KeyboardInterrupt) came out of
    (for a message on Ctrl-C); None when there is none."""
    if interrupt is not None and _INTERRUPTED[0] is interrupt:
        return _INTERRUPTED[1]
    return _RUNNING[-1] if _RUNNING else None


class Running:
    """``with Running(label):`` marks plugin code as running (for ``running()``)."""

    __slots__ = ("label",)

    def __init__(self, label: str):
        self.label = label

    def __enter__(self):
        _RUNNING.append(self.label)

    def __exit__(self, exc_type, exc, tb):
        _RUNNING.pop()
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt) and _INTERRUPTED[0] is not exc:
            _INTERRUPTED[:] = [exc, self.label]  # the innermost plugin code it came out of
        return False


SLOW_SECONDS = 10.0  # plugin code running this long while a scenario loads gets a note


class SlowPluginNote:
    """``with SlowPluginNote(say):`` calls ``say(text)`` once when one piece of plugin code has
    been running for SLOW_SECONDS (a profile that never returns would otherwise look like a hang)."""

    def __init__(self, say):
        import threading

        self.say = say
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._watch, daemon=True)

    def _watch(self) -> None:
        import time

        seen, since = None, time.monotonic()
        step = min(0.5, SLOW_SECONDS / 4)
        while not self.done.wait(step):
            now_running = _RUNNING[-1] if _RUNNING else None
            if now_running != seen:
                seen, since = now_running, time.monotonic()
            elif seen is not None and time.monotonic() - since >= SLOW_SECONDS:
                self.say(f"note: {seen} has been running for {SLOW_SECONDS:g} s; press Ctrl-C to stop it")
                return

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        self.thread.join()
        return False
