"""Small process helpers shared by the sweep pool and the figure process (Linux specifics)."""
from __future__ import annotations

import os
import signal
from contextlib import nullcontext

_PR_SET_PDEATHSIG = 1
# The environment variables that size the BLAS thread pools NumPy may load.
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread_unless_set() -> None:
    """Size every BLAS pool to one thread before NumPy is imported, unless the environment sizes them.

    The command line's runs solve small systems, where more BLAS threads only cost time
    (``one_blas_thread``). Nothing happens once NumPy is loaded.
    """
    import sys

    if "numpy" not in sys.modules:
        for name in BLAS_THREADS:
            os.environ.setdefault(name, "1")


def blas_pools_single() -> bool:
    """Whether the environment sizes every BLAS pool to one thread (NumPy then starts no BLAS
    threads as it loads)."""
    return all(os.environ.get(name) == "1" for name in BLAS_THREADS)


def one_blas_thread():
    """A context in which NumPy's linear algebra runs on one thread.

    A run's dense systems are small (tens to a few hundred unknowns): a multi-threaded BLAS only
    adds synchronisation, 3 to 17 times the CPU at 161 points (docs/performance.md). The command
    line sets BLAS_THREADS before NumPy loads; a Python session that imported NumPy first gets
    its pools limited here through threadpoolctl for the length of the run.
    """
    if blas_pools_single():
        return nullcontext()
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - a dependency; without it the pools stay as they are
        return nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def die_with_parent() -> None:
    """Linux: have the kernel kill this process (SIGKILL) when its parent process dies.

    The sweep pool's forkserver and workers call it (a sweep killed even by SIGKILL takes its pool
    with it), and so does a run's figure process.
    """
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux: the callers' own checks remain
        pass


_interrupt_noted = False


def on_interrupt(signum, frame) -> None:
    """The command line's handler of SIGINT and SIGTERM: the interrupt is noted
    (``interrupt_noted``), then raised as KeyboardInterrupt wherever the main thread is."""
    global _interrupt_noted
    _interrupt_noted = True
    raise KeyboardInterrupt


def interrupt_noted() -> bool:
    """Whether this process was sent SIGINT or SIGTERM since ``handle_interrupts``. A loop that
    asks stops even when the KeyboardInterrupt landed in a finaliser (a ``__del__``, a weakref
    callback), where Python cannot raise it and goes on."""
    return _interrupt_noted


def handle_interrupts() -> None:
    """For a command-line process: SIGTERM like Ctrl-C, both noted (``on_interrupt``).

    SIGINT only where Python handles it (not where it was inherited ignored). A KeyboardInterrupt
    that lands in a finaliser, which Python would print as "Exception ignored in ..." with a
    traceback, is left to the loops that ask ``interrupt_noted``."""
    import sys

    signal.signal(signal.SIGTERM, on_interrupt)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, on_interrupt)
    if not getattr(sys.unraisablehook, "keeps_interrupts", False):
        previous = sys.unraisablehook

        def hook(unraisable) -> None:
            if not isinstance(unraisable.exc_value, KeyboardInterrupt):
                previous(unraisable)

        hook.keeps_interrupts = True  # type: ignore[attr-defined]
        sys.unraisablehook = hook


def ignore_further_interrupts() -> None:
    """Once a command ends because it was interrupted (exit 130), the process ends with 130.

    A later Ctrl-C or SIGTERM while it winds down is ignored. And CPython marks a process to end
    by SIGINT itself (exit status -2, no message) when a KeyboardInterrupt left code that exec()
    ran from a string, as dataclasses do while a module is imported, even where the interrupt was
    then handled; an exec() that completes clears that mark, so one is run here."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            signal.signal(sig, signal.SIG_IGN)
        except (ValueError, OSError):  # pragma: no cover - not the main thread
            pass
    exec("")  # noqa: S102 - clears CPython's mark of an unhandled KeyboardInterrupt (above)
