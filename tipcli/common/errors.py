"""The errors of tipcli's commands, each carrying the exit code the command line ends with.

``ScenarioError`` is the one error a scenario can raise: it names the file, the key and the
problem. ``CommandError`` is any other refusal or failure of a command (``tipcli.api``); its
``exit_code`` says which: 2 invalid input, 3 a numerical (or plugin) failure, 4 results that
could not be written, 130 interrupted. The command line prints ``error: <message>`` and exits
with that code; a Python caller catches the error.
"""
from __future__ import annotations

EXIT_OK, EXIT_INVALID, EXIT_NUMERICAL, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


class TipcliError(Exception):
    """The base of tipcli's command errors: ``exit_code`` is the command line's exit code."""

    exit_code = EXIT_INVALID


class ScenarioError(TipcliError, ValueError):
    """A scenario is malformed (exit code 2): where, and what is wrong.

    Parameters
    ----------
    file : str or os.PathLike
        The scenario file (or another input file) at fault.
    key : str
        The dotted key at fault, e.g. "wall.extensibility.width" ("" for the file as a whole).
    message : str
        What is wrong, in a sentence.
    """

    def __init__(self, file, key: str, message: str):
        self.file = str(file)
        self.key = key
        self.message = message
        where = f"{self.file}: " + (f"[{key}] " if key else "")
        super().__init__(where + message)


class CommandError(TipcliError, ValueError):
    """A command refused its input or failed: the message says why, ``exit_code`` how it ends
    (``EXIT_INVALID`` unless given)."""

    def __init__(self, message: str, exit_code: int = EXIT_INVALID):
        self.message = message
        self.exit_code = exit_code
        super().__init__(message)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) stopped a command; the message says during what (exit 130). A
    KeyboardInterrupt, so that ``except Exception`` does not swallow it."""

    exit_code = EXIT_INTERRUPTED

    def __init__(self, message: str = "interrupted", plain: bool = False):
        self.plain = plain  # said without "error: " (the results are safe)
        super().__init__(message)
