"""The command line's stdout and stderr when their reader goes away.

``tipcli run x | head -1``, a ``tee`` that was stopped, a log viewer closed: the pipe's reader is
gone, and the next line written to it fails with EPIPE. Without this, that failure ended the
command wherever it landed (exit 1, through click), and a run or a sweep in progress lost its
results. A command's results are its files, not its lines: ``ReaderProof`` streams take the
command's lines, and once their reader has gone they point their file descriptor at /dev/null
and let the command finish and write what it computed.
"""
from __future__ import annotations

import errno
import os
import sys


class ReaderProof:
    """A text stream (``stream``: sys.stdout or sys.stderr) whose writes never fail because its
    reader went away: after the first EPIPE, its descriptor writes to /dev/null (``gone``).
    Everything else is the stream's own (``isatty``, ``fileno``, ``encoding``, ...)."""

    def __init__(self, stream):
        self.stream = stream
        self.gone = False

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except OSError as exc:
            self._lost(exc)
            return len(text)

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self.stream.flush()
        except OSError as exc:
            self._lost(exc)

    def _lost(self, exc: OSError) -> None:
        """The write failed with ``exc``: raised again unless its reader is gone (EPIPE)."""
        if exc.errno != errno.EPIPE:
            raise exc
        self.gone = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, self.stream.fileno())
            finally:
                os.close(devnull)
            self.stream.flush()  # what the buffer still holds, now to /dev/null
        except (OSError, ValueError):  # pragma: no cover - no descriptor: the text is dropped
            pass

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def reader_proof_outputs() -> None:
    """Make sys.stdout and sys.stderr ``ReaderProof`` (once; for a command-line process)."""
    for name in ("stdout", "stderr"):
        stream = getattr(sys, name)
        if stream is not None and not isinstance(stream, ReaderProof):
            setattr(sys, name, ReaderProof(stream))
