"""The one error a scenario can raise: it names the file, the key and the problem."""
from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario is malformed. ``file`` and ``key`` (dotted, e.g. "wall.extensibility.width")
    say where; the message says what is wrong."""

    def __init__(self, file, key: str, message: str):
        self.file = str(file)
        self.key = key
        self.message = message
        where = f"{self.file}: " + (f"[{key}] " if key else "")
        super().__init__(where + message)
