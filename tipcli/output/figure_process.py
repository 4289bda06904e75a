"""A run's figures drawn in forked processes that import matplotlib while the run computes.

matplotlib's import and the three figures cost more than a short run itself. On a machine with a
second core the console entry point (``launch.py``) forks a figure process (two with four cores or
more) before the command line is imported (``FigureProcesses``): each child imports matplotlib at
once (without the property lists and signatures of matplotlib's ``set``, ``_without_setter_docs``),
in parallel with the parent's imports, build and simulation, makes the figures' frames (what does
not depend on the data: ``plots.make_frames``) and imports what drawing them needs
(``plots.import_for_drawing``) while the run goes on, then waits for the figures'
data (``plots.RunFigures``, plain arrays) on a pipe, draws its share of the figures (``SHARES``)
into the folder being written, each figure after the first in a forked helper (the run has ended
by then, so the cores are free), and answers with the list of figures that failed. Tables are
written by the parent meanwhile.

The child ignores Ctrl-C and SIGTERM (the parent decides what an interrupt means), dies with its parent (also
on SIGKILL), never runs the parent's exit handlers (``os._exit``), and is killed and reaped when
the parent no longer needs it. Where fork is not available or safe (not Linux, other threads
running, one core), figures are drawn in the process itself, as they are for the Python API.
"""
from __future__ import annotations

import os
import pickle
import select
import signal
import sys
import threading
from pathlib import Path
from typing import Optional


def available() -> bool:
    """Whether a figure process helps and is safe here: Linux, fork, no other thread, 2+ cores."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return False
    if threading.active_count() != 1:  # fork copies only this thread: another's locks could hang the child
        return False
    try:
        return len(os.sched_getaffinity(0)) > 1
    except (AttributeError, OSError):  # pragma: no cover
        return (os.cpu_count() or 1) > 1


def _readable(fd: int) -> bool:
    """Whether reading ``fd`` would not block (data, or the other end closed)."""
    return bool(select.select([fd], [], [], 0)[0])


def _read_all(fd: int) -> bytes:
    chunks = []
    while True:
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


# The figures each process draws. With four cores or more, two processes of about equal drawing
# times (the curvature figure recomputes every snapshot's geometry; the shape and convergence
# figures are quicker). With two or three, one process draws all three: on two cores a second
# one competes with the run for the CPU while both import matplotlib, and the main job took
# 3.1-3.6 s with two against 2.7-2.9 s with one (docs/performance.md).
SHARES = {1: (("shape.png", "curvature.png", "convergence.png"),),
          2: (("curvature.png",), ("shape.png", "convergence.png"))}


def shares(cores: Optional[int] = None) -> tuple:
    """The figures' shares for a machine with ``cores`` cores (this one's by default)."""
    if cores is None:
        cores = _cores()
    return SHARES[2 if cores >= 4 else 1]


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover
        return os.cpu_count() or 1


def _without_setter_docs() -> None:  # pragma: no cover - runs in a figure process
    """For a figure process only, before matplotlib's artists are imported: no property list in
    the docstrings of their ``set`` methods, and no signature listing those properties.

    matplotlib writes, as it imports each artist class, a docstring for its ``set`` method that
    lists every property with its accepted values (``matplotlib.artist.kwdoc``, which reads every
    setter's docstring): about a quarter of its import here (0.25 s of 1.0). It also gives that
    ``set`` a signature with one keyword per property (``Artist._update_set_signature_and_
    docstring``, which inspects every setter and alias of the class). Both are only for help
    pages and editors; ``set`` itself reads its keywords through the alias tables either way. A
    process that only draws never shows them, so there the list is empty and the signature is
    not made (only the mark that tells matplotlib a class's ``set`` is its own is kept); what is
    drawn does not change (the same PNG bytes as drawn in the run's own process,
    tests/test_figure_process.py). Nothing is changed where matplotlib has no such functions,
    and never in the user's own process."""
    try:
        import matplotlib.artist as artist
    except Exception:  # noqa: BLE001 - a missing or broken matplotlib is said when the figures are drawn
        return
    if callable(getattr(artist, "kwdoc", None)):
        artist.kwdoc = lambda *args, **kwargs: ""
    base = getattr(artist, "Artist", None)
    if base is not None and hasattr(base, "_update_set_signature_and_docstring") and hasattr(
            getattr(base, "set", None), "_autogenerated_signature"):
        def mark_only(cls):
            cls.set._autogenerated_signature = True

        base._update_set_signature_and_docstring = classmethod(mark_only)


def _draw_in_parallel(draw, names: tuple) -> list:  # pragma: no cover - runs in a figure process
    """``draw(share)`` for each of ``names``, the first here and each other one in a forked helper:
    by the time the data arrives the run has ended, so the cores are free for the drawing, and
    the helpers share this process's imported matplotlib. Returns the figures that failed."""
    helpers = []
    if _cores() > 1:
        for name in names[1:]:
            inbox, outbox = os.pipe()
            pid = os.fork()
            if pid == 0:
                os.close(inbox)
                problems = [f"{name} not written: the figure helper failed"]
                try:
                    from ..common.processes import die_with_parent

                    die_with_parent()
                    problems = draw((name,))
                except BaseException as exc:  # noqa: BLE001 - the figure process is told
                    problems = [f"{name} not written: {type(exc).__name__}: {exc}"]
                finally:
                    try:
                        _write_all(outbox, pickle.dumps(problems))
                    finally:
                        os._exit(0)
            os.close(outbox)
            helpers.append((name, pid, inbox))
    problems = list(draw(names[:1] if helpers else names))
    for name, pid, inbox in helpers:
        try:
            reply = _read_all(inbox)
        finally:
            os.close(inbox)
            os.waitpid(pid, 0)
        problems += pickle.loads(reply) if reply else [f"{name} not written: the figure helper ended without "
                                                       "an answer"]
    return problems


class FigureProcess:
    """One forked process that draws one run's figures (those named in ``names``; all by
    default) with ``draw``, or is dismissed (``close``)."""

    def __init__(self, names: Optional[tuple] = None):
        self.names = names
        self._lost: Optional[tuple] = None  # (data, out) of figures the child could not be given
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child (its coverage is its answer, checked by the tests)
            os.close(self._to_child)
            os.close(self._from_child)
            self._child(to_child_r, from_child_w, names)
        self.pid: Optional[int] = pid
        os.close(to_child_r)
        os.close(from_child_w)

    @staticmethod
    def _child(inbox: int, outbox: int, names: Optional[tuple]) -> None:  # pragma: no cover - runs in the child
        problems = None
        try:
            # The parent decides what an interrupt means: a Ctrl-C, or a SIGTERM sent to the whole
            # process group (``timeout``, a batch system ending a job), leaves the figures to draw.
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            from ..common.processes import die_with_parent

            die_with_parent()
            _without_setter_docs()  # kept: main job 7.1 s against 8.4 s without (medians of 9, docs/performance.md)
            from . import plots

            frames: dict = {}
            try:
                plots.load_matplotlib()  # the import that overlaps the run
                # then, while the run goes on, what of the figures does not depend on its data
                frames = plots.make_frames(tuple(names or plots.RUN_FIGURES), ready=lambda: _readable(inbox))
                if not _readable(inbox):
                    plots.import_for_drawing()
            except Exception:  # noqa: BLE001 - said when the figures are drawn
                pass
            request = _read_all(inbox)
            if request:
                data, out, names = pickle.loads(request)
                problems = _draw_in_parallel(lambda share: plots.draw_run_figures(data, Path(out), share, frames),
                                             tuple(names or plots.RUN_FIGURES))
        except BaseException as exc:  # noqa: BLE001 - the parent is told, whatever happened
            problems = [f"figures not written: {type(exc).__name__}: {exc}"]
        finally:
            try:
                if problems is not None:
                    _write_all(outbox, pickle.dumps(problems))
            finally:
                os._exit(0)

    def start(self, data, out: Path) -> None:
        """Send ``data`` (``plots.RunFigures``) to be drawn into ``out``; ``finish`` waits for it."""
        if self.pid is None or self._to_child < 0:
            raise RuntimeError("this figure process has already been used")
        try:
            _write_all(self._to_child, pickle.dumps((data, str(out), self.names)))
        except BrokenPipeError:  # the child is gone (killed from outside): finish draws them here
            self._lost = (data, out)
        finally:
            os.close(self._to_child)
            self._to_child = -1

    def finish(self) -> list[str]:
        """Wait for the figures sent by ``start``; returns the figures that failed. Figures the
        child could not be given (it had ended) are drawn in this process."""
        try:
            reply = _read_all(self._from_child)
        finally:
            status = self._reap()
        lost, self._lost = self._lost, None
        if lost is not None:
            from . import plots

            return plots.draw_run_figures(lost[0], Path(lost[1]), tuple(self.names or plots.RUN_FIGURES))
        if not reply:
            return [f"figures not written: the figure process ended without an answer (status {status})"]
        return pickle.loads(reply)

    def draw(self, data, out: Path) -> list[str]:
        """``start`` then ``finish``."""
        self.start(data, out)
        return self.finish()

    def close(self) -> None:
        """Dismiss an unused child (kill and reap it); nothing if it has drawn already."""
        if self.pid is None:
            return
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:  # pragma: no cover
            pass
        self._reap()

    def _reap(self) -> int:
        for fd in (self._to_child, self._from_child):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:  # pragma: no cover
                    pass
        self._to_child = self._from_child = -1
        pid, self.pid = self.pid, None
        while True:
            try:
                return os.waitpid(pid, 0)[1]
            except InterruptedError:  # pragma: no cover
                continue
            except ChildProcessError:  # pragma: no cover
                return 0


class FigureProcesses:
    """Figure processes, one per share of the figures (``shares()``), used as one: the same
    ``start``, ``finish``, ``draw`` and ``close`` as a ``FigureProcess``."""

    def __init__(self, groups: Optional[tuple] = None):
        self.processes: list[FigureProcess] = []
        try:
            for names in (shares() if groups is None else groups):
                self.processes.append(FigureProcess(names))
        except BaseException:
            self.close()
            raise

    def start(self, data, out: Path) -> None:
        for process in self.processes:
            process.start(data, out)

    def finish(self) -> list[str]:
        problems: list[str] = []
        for process in self.processes:
            problems += process.finish()
        return problems

    def draw(self, data, out: Path) -> list[str]:
        self.start(data, out)
        return self.finish()

    def close(self) -> None:
        for process in self.processes:
            process.close()


class FigureSink:
    """Where a command's figures are drawn, made once at the entrance and handed down.

    The console entry point (``launch.main``) makes it; the use case that writes figures asks it
    for a figure process (``for_run``).

    Parameters
    ----------
    enabled : bool
        Figures may go to a forked figure process (the console entry point, on a machine where
        that is safe and helps; off with ``TIPCLI_FIGURE_PROCESS=0``). Otherwise, as for the
        Python API and in-process callers, they are drawn in the process itself.
    early : FigureProcesses, optional
        A figure process forked before the command line was imported, for the run that asks for it.
    """

    ENV = "TIPCLI_FIGURE_PROCESS"

    def __init__(self, enabled: bool = False, early: Optional[FigureProcesses] = None):
        self.enabled = enabled
        self._early = early

    @classmethod
    def from_environment(cls, environ=None) -> "FigureSink":
        """The sink the environment asks for (the one place ``TIPCLI_FIGURE_PROCESS`` is read)."""
        environ = os.environ if environ is None else environ
        return cls(enabled=environ.get(cls.ENV, "1") != "0")

    def fork_early(self) -> None:
        """Fork the figure process now, before the heavy imports, where it is enabled and safe."""
        if self.enabled and self._early is None and available():
            self._early = FigureProcesses()

    def for_run(self, plots: bool):
        """The figure process that draws a run's figures; the caller closes it after the run is written.

        Parameters
        ----------
        plots : bool
            Whether the run draws figures at all.

        Returns
        -------
        FigureProcesses or None
            The early process, else one forked now; None where the figures are drawn in this
            process (figures off, the sink disabled, or forking not available).
        """
        early, self._early = self._early, None
        if not plots or not self.enabled:
            if early is not None:
                early.close()
            return None
        if early is not None:
            return early
        return FigureProcesses() if available() else None

    def close(self) -> None:
        """Dismiss an early process nobody used (the command failed before it ran)."""
        early, self._early = self._early, None
        if early is not None:
            early.close()
