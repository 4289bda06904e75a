"""Small process helpers shared by the sweep pool and the figure process (Linux specifics)."""
from __future__ import annotations

import signal

_PR_SET_PDEATHSIG = 1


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
