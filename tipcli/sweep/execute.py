"""Run sweep members on a ``concurrent.futures`` executor: a local process pool or a Dask cluster.

Both executors go through the same loop: members are submitted a few at a time (one more than
the parallel slots, so that a worker never waits and ``--fail-fast`` leaves little to cancel),
results are collected as they arrive and reported to the display.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, CancelledError, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

from ..common.processes import die_with_parent, interrupt_noted
from .design import Member, SweepError
from .worker import OK_STATUSES, empty_record, run_member

POLL_SECONDS = 0.2
# A member is one long, single-process call. On the local cluster the sweep starts for itself,
# Dask's stack sampler, GIL monitor, memory manager and frequent system polling only cost CPU
# (together about 15% of a one-second member); they are turned off or slowed down there.
QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.target": False,
    "distributed.worker.memory.spill": False,
    "distributed.worker.memory.pause": False,
    "distributed.worker.memory.terminate": False,
    "distributed.worker.memory.monitor-interval": "10s",
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.admin.tick.interval": "1s",
    # Dask's default also sets MALLOC_TRIM_THRESHOLD_=65536 in its workers, which makes glibc return
    # freed memory at once: a member then takes 3.5 times the page faults it takes alone.
    # The workers' own log lines (a member cancelled by Ctrl-C, a worker closing, a heartbeat that
    # finds the scheduler gone while an interrupted sweep shuts its cluster down, logged at ERROR
    # with a traceback) are Dask's housekeeping, not the sweep's news: a member's failure comes
    # back through its future, and the sweep reports what happened in its own words.
    "distributed.nanny.pre-spawn-environ": {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1,
                                            "DASK_LOGGING__DISTRIBUTED": "critical"},
}


def quiet_dask_logs() -> None:
    """Dask's warnings in this process (nanny, scheduler, client) only from errors up, and none of
    the event loop's callback tracebacks: an interrupt while the client closes cancels its pending
    calls, and tornado would print each (``tornado.application``, "Exception in callback ...
    sync.<locals>.cancel"). A member's failure is its record's, a cluster's the sweep's error."""
    import logging

    for name in ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.core",
                 "distributed.worker", "distributed.client"):
        logging.getLogger(name).setLevel(logging.ERROR)
    logging.getLogger("tornado.application").setLevel(logging.CRITICAL)


def default_workers() -> int:
    """The number of CPU cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


WATCH_SECONDS = 0.5
def _gone(pid: int) -> bool:
    """True when process ``pid`` has ended (a zombie waiting to be reaped counts as ended)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # pragma: no cover - the pid now belongs to another user's process
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except (OSError, IndexError):
        return False


def _watch_sweep(sweep_pid: int) -> None:
    """End this worker as soon as the sweep process is gone, so that no member is written after
    the sweep released its folder (where the kernel's parent-death signal is not available)."""
    import threading

    def watch() -> None:
        while not _gone(sweep_pid):
            time.sleep(WATCH_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="tipcli-sweep-watch", daemon=True).start()


def _init_local_worker(sweep_pid: Optional[int] = None, figures: bool = False) -> None:
    """Process-pool worker start: leave Ctrl-C to the sweep (it stops the workers), end with the
    sweep, and preload (a no-op when the forkserver has preloaded)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    if sweep_pid is not None:
        if _gone(sweep_pid):
            os._exit(1)
        _watch_sweep(sweep_pid)
    from .worker import preload

    preload(figures)


def _local_context(figures: bool = False):
    """forkserver where available (a fork of a process with threads is unsafe), else spawn.

    The forkserver imports what members need (matplotlib only when they draw figures) once, and
    every worker is forked from it with those imports; it starts with this process's first pool
    (later pools of the same process share it, and import what it lacks themselves).
    """
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["tipcli.sweep._preload_figures" if figures else "tipcli.sweep._preload"])
        return ctx
    return multiprocessing.get_context("spawn")


def start_local_workers_early(figures: bool = False) -> None:
    """Start the process pool's forkserver now, so that it imports what members need while this
    process loads the scenario and plans the members (on a second core: in parallel). The pool
    forks its workers from it later; nothing happens where there is no forkserver."""
    ctx = _local_context(figures)
    if ctx.get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver

    try:
        forkserver.ensure_running()
    except (OSError, ValueError):  # pragma: no cover - the pool will start it, or say why
        pass


def _drop_unstarted_clusters() -> None:
    """Close the Dask clusters of this process that an interrupt caught while they started, and
    forget them: distributed's own exit hook would close them again and fail on workers that never
    started (an AssertionError printed after "interrupted")."""
    import logging

    quiet_dask_logs()
    # The workers' start-up tasks end in errors nobody waits for now: asyncio would print each.
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
    try:
        from distributed.deploy.spec import SpecCluster
    except ImportError:  # pragma: no cover - distributed was importable a moment ago
        return
    for cluster in list(getattr(SpecCluster, "_instances", ())):
        try:
            cluster.close(timeout=5)
        except BaseException:  # noqa: BLE001 - a cluster that never started cannot close cleanly
            pass
        SpecCluster._instances.discard(cluster)


class SweepExecutor:
    """A ``concurrent.futures.Executor`` for members and the number of members it runs at once.

    kind "local": a process pool of ``workers`` processes. kind "dask": the executor of a
    ``distributed.Client`` connected to ``scheduler`` or to a LocalCluster of ``workers``
    single-threaded worker processes started for the sweep (and closed after it). ``figures``: the
    members draw their figures (the workers then import matplotlib as they start).
    """

    def __init__(self, kind: str = "local", workers: Optional[int] = None, scheduler: Optional[str] = None,
                 figures: bool = False):
        self.kind = kind
        self.figures = figures
        self.workers = workers or default_workers()
        self.scheduler = scheduler
        self.executor: Optional[Executor] = None
        self.slots = self.workers
        self.description = ""
        self._client = None
        self._cluster = None

    def __enter__(self) -> "SweepExecutor":
        if self.kind == "local":
            from concurrent.futures import ProcessPoolExecutor

            self.executor = ProcessPoolExecutor(max_workers=self.workers, mp_context=_local_context(self.figures),
                                                initializer=_init_local_worker,
                                                initargs=(os.getpid(), self.figures))
            # Start the workers now (they start lazily), so that the members phase is members only.
            wait([self.executor.submit(int) for _ in range(self.workers)])
            self.description = f"local process pool, {self.workers} worker{'s' * (self.workers != 1)}"
        elif self.kind == "dask":
            self._start_dask()
        else:
            raise SweepError(f"unknown executor '{self.kind}' (known: local, dask)")
        return self

    def _start_dask(self) -> None:
        try:
            self._start_dask_cluster()
        except KeyboardInterrupt:  # while the cluster starts: no half-started cluster left to atexit
            self._drop_start()
            raise
        except RuntimeError as exc:
            # A Ctrl-C that lands inside threading.Condition.wait while distributed waits for its
            # cluster leaves the lock released twice: "release unlocked lock", raised while the
            # KeyboardInterrupt is handled. It is the interrupt, and is treated as one.
            if not isinstance(exc.__context__, KeyboardInterrupt):
                raise
            self._drop_start()
            raise KeyboardInterrupt from None

    def _drop_start(self) -> None:
        _drop_unstarted_clusters()
        self._client = self._cluster = None

    def _start_dask_cluster(self) -> None:
        try:
            import distributed
        except ImportError:
            raise SweepError("the dask executor needs the optional package 'distributed': "
                             "pip install 'tipcli[dask]' (in a checkout: pip install '.[dask]')") from None
        try:
            if self.scheduler:
                self._client = distributed.Client(self.scheduler, timeout="20s")
            else:
                import dask.config

                with dask.config.set(QUIET_WORKERS):
                    self._cluster = distributed.LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                                             processes=True, dashboard_address=None)
                self._client = distributed.Client(self._cluster)
        except (OSError, TimeoutError) as exc:
            self.close()
            where = f"the Dask scheduler at {self.scheduler}" if self.scheduler else "a local Dask cluster"
            raise SweepError(f"could not connect to {where}: {exc}") from None
        from .worker import preload

        self._client.run(preload, self.figures)
        threads = sum(self._client.nthreads().values())
        self.slots = max(1, threads)
        self.executor = self._client.get_executor(pure=False)
        where = f"Dask scheduler {self.scheduler}" if self.scheduler else "local Dask cluster"
        nworkers = len(self._client.nthreads())
        self.description = f"{where}, {nworkers} worker{'s' * (nworkers != 1)}, {threads} thread{'s' * (threads != 1)}"

    def abort(self) -> None:
        """Stop now: cancel what has not started and stop the running members (Ctrl-C)."""
        if self.kind == "dask":
            quiet_dask_logs()
        if self.kind == "local" and self.executor is not None:
            processes = list(getattr(self.executor, "_processes", {}).values())
            self.executor.shutdown(wait=False, cancel_futures=True)
            for proc in processes:
                if proc.is_alive():
                    proc.terminate()
            self.executor = None
        self.close(block=False)

    def close(self, block: bool = True) -> None:
        """Shut the executor down (waiting for running members when ``block``), then the cluster."""
        if self.kind == "dask":
            quiet_dask_logs()  # an interrupt may land while it closes
        # An interrupt in the middle of this leaves the rest to ``abort``: the executor is kept
        # until it has shut down (abort stops its processes), the client and the cluster are
        # forgotten before they close (not closed twice).
        if self.executor is not None:
            self.executor.shutdown(wait=block)
            self.executor = None
        client, self._client = self._client, None
        if client is not None:
            client.close()
        cluster, self._cluster = self._cluster, None
        if cluster is not None:
            cluster.close()

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None and issubclass(exc_type, KeyboardInterrupt):
            self.abort()
        else:
            self.close()


@dataclass
class Task:
    """A member to run and the directory its results go to."""

    member: Member
    out_dir: Path


def _record_of(future: Future) -> dict:
    try:
        return future.result()
    except CancelledError:
        return empty_record("cancelled", "cancelled after a failure (--fail-fast)")
    except BaseException as exc:  # the worker process died, the cluster went away, ...
        return empty_record("failed", f"worker error: {type(exc).__name__}: {exc}")


def run_tasks(pool: SweepExecutor, scenario: str, tasks: list[Task], plots: bool, fail_fast: bool,
              on_done: Callable[[Member, dict, int], None], on_tick: Callable[[int], None],
              plugins: Sequence[str] = (), provenance: Optional[dict] = None) -> bool:
    """Run ``tasks`` on ``pool``; ``on_done(member, record, running)`` for each member as it finishes,
    ``on_tick(running)`` as time passes (running: members in progress).

    With ``fail_fast`` the first failed member stops the submission and cancels what has not
    started; the members already running finish. Returns True when it stopped early.
    """
    queue = list(reversed(tasks))
    in_flight: dict[Future, Task] = {}
    window = pool.slots + 1
    stopped = False
    while queue or in_flight:
        while queue and not stopped and len(in_flight) < window:
            task = queue.pop()
            try:
                fut = pool.executor.submit(run_member, scenario, list(task.member.overrides), str(task.out_dir), plots,
                                           list(plugins), provenance)
            except Exception as exc:  # a broken pool, a closed client
                on_done(task.member, empty_record("failed", f"worker error: {type(exc).__name__}: {exc}"),
                        min(pool.slots, len(in_flight)))
                continue
            in_flight[fut] = task
        done, _ = wait(list(in_flight), timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
        if interrupt_noted():  # an interrupt that landed where Python could not raise it
            raise KeyboardInterrupt
        for fut in done:
            task = in_flight.pop(fut)
            record = _record_of(fut)
            on_done(task.member, record, min(pool.slots, len(in_flight)))
            if fail_fast and not stopped and record["status"] not in OK_STATUSES and record["status"] != "cancelled":
                stopped = True
                for other in in_flight:
                    other.cancel()
                while queue:
                    skipped = empty_record("cancelled", "not run: an earlier member failed (--fail-fast)")
                    on_done(queue.pop().member, skipped, min(pool.slots, len(in_flight)))
        on_tick(min(pool.slots, len(in_flight)))
    return stopped
