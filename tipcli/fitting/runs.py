"""The runs of a fit, in this process or on the sweep executors' workers.

``FitRuns`` makes runs of a ``Problem`` at given parameter vectors: one after another here
(no executor), or as many at once as the executor has slots. A worker keeps each problem it
has run (the parsed scenario, its plugins, the data) between runs, and the scheme's set-up
matrices (cached per resolution in the process) with it; each run builds its scenario anew,
since the free keys change what is built. The results are the raw residuals (distances and
speed differences), which the fit weights here, so that the same runs serve both stages of a
fit and its checks. A run's outlines come back too and are kept by the problem, so that
evaluating the same parameters again in this process costs no run.
"""
from __future__ import annotations

import hashlib
import json
import time
from concurrent.futures import FIRST_COMPLETED, Future, wait
from typing import Optional, Sequence

import numpy as np

from ..common.errors import ScenarioError
from .problem import Problem, RunFailed

# In a worker process: the problems it has run, by their key (a fit has one, its check of the
# discretisation a second).
_WORKER_PROBLEMS: dict = {}
WORKER_PROBLEMS_KEPT = 4
KEPT_RECORDS = 64             # runs' records the fit keeps here


def problem_key(spec: dict) -> str:
    """A key of a problem's spec without its weights (the raw residuals do not depend on them)."""
    text = json.dumps({k: v for k, v in spec.items() if k != "weights"}, sort_keys=True, default=str)
    return hashlib.sha1(text.encode("utf-8")).hexdigest()


def run_in_worker(key: str, spec: dict, x: list) -> dict:
    """One run of the problem ``spec`` at ``x`` (for any ``concurrent.futures`` executor): its
    ``sim``, ``dist`` and ``dv``, or ``failed`` (a numerical failure) or ``scenario_error``
    (file, key, message: invalid values); ``seconds``. The problem is kept for later runs."""
    problem = _WORKER_PROBLEMS.get(key)
    if problem is None:
        if len(_WORKER_PROBLEMS) >= WORKER_PROBLEMS_KEPT:
            _WORKER_PROBLEMS.clear()
        problem = _WORKER_PROBLEMS[key] = Problem.from_spec(spec)
    start = time.perf_counter()
    try:
        sim = problem.simulate(x)
        dist, dv = problem.raw_residuals(sim)
    except RunFailed as exc:
        return {"failed": str(exc), "seconds": time.perf_counter() - start}
    except ScenarioError as exc:
        return {"scenario_error": (exc.file, exc.key, exc.message), "seconds": time.perf_counter() - start}
    return {"sim": sim, "dist": dist, "dv": dv, "seconds": time.perf_counter() - start}


def _point_key(problem_id: str, x) -> tuple:
    return problem_id, np.asarray(x, dtype=float).tobytes()


class FitRuns:
    """Runs of fit problems, here (``pool`` None) or on a ``SweepExecutor``'s workers.

    ``raw(problem, xs)`` gives each run's (distances, speed differences), None for a run that
    failed numerically (counted in ``problem.failures``); a ScenarioError of a run is raised.
    ``prefetch(problem, xs)`` queues runs that will probably be asked for next (the Jacobian's
    points while the optimiser waits for its misfit) and drops the queued runs that were not
    asked for again; a run already started is never stopped.

    ``critical_path``: the runs on the fit's critical path, counting every run as one unit of
    time: a run starts when it is submitted and a slot is free, the optimiser goes on when the
    runs it waits for have ended, and a run made here adds one. One after another it is the number
    of runs; on two slots a point's run and its Jacobian's n columns count (n + 1) / 2. It depends
    on the order of the runs, not on their times. ``unused``: runs finished on speculation that
    were never asked for (the columns of points the optimiser did not accept).
    """

    def __init__(self, pool=None):
        self.pool = pool
        self.slots = pool.slots if pool is not None else 1
        self._specs: dict = {}      # id(problem) -> (key, spec)
        self._queue: list = []      # point keys waiting for a slot, in order
        self._points: dict = {}     # point key -> (problem, x)
        self._running: dict = {}    # Future -> point key
        self._done: dict = {}       # point key -> record
        self._clock = 0.0           # the optimiser's time, in runs (critical_path)
        self._free_at = [0.0] * self.slots  # when each slot is next free, in runs
        self._ends: dict = {}       # point key -> when its run ends, in runs
        self._asked: set = set()    # point keys whose records were asked for
        self._speculative = 0       # runs finished that were not asked for when submitted

    @property
    def parallel(self) -> bool:
        return self.pool is not None and self.slots > 1

    def _key(self, problem: Problem, x) -> tuple:
        entry = self._specs.get(id(problem))
        if entry is None:
            spec = problem.spec()
            entry = self._specs[id(problem)] = (problem_key(spec), spec, problem)
        return _point_key(entry[0], x)

    def prefetch(self, problem: Problem, xs: Sequence, replace: bool = False) -> None:
        """Queue runs at ``xs`` (after those queued; ``replace``: instead of them)."""
        keys = [self._key(problem, x) for x in xs]
        if replace:
            for k in self._queue:
                if k not in keys:
                    self._points.pop(k, None)
            self._queue = [k for k in self._queue if k in keys]
        started = set(self._running.values())
        for k, x in zip(keys, xs):
            if k in self._done or k in self._queue or k in started or problem.cached(x) is not None:
                continue
            self._points[k] = (problem, np.array(x, dtype=float))
            self._queue.append(k)
        self._pump()

    @property
    def critical_path(self) -> float:
        """The runs on the critical path so far (see the class)."""
        return self._clock

    @property
    def unused(self) -> int:
        """Runs finished on speculation whose results were never asked for."""
        return self._speculative + sum(1 for k in self._done if k not in self._asked)

    def _advance(self, keys: list) -> None:
        """The optimiser has the records of ``keys``: it goes on once the last of their runs has
        ended (in runs); they count as asked for."""
        self._asked.update(keys)
        self._clock = max([self._clock] + [self._ends[k] for k in keys if k in self._ends])

    def _pump(self) -> None:
        while self._queue and len(self._running) < self.slots:
            k = self._queue.pop(0)
            problem, x = self._points[k]
            key, spec, _ = self._specs[id(problem)]
            self._running[self.pool.executor.submit(run_in_worker, key, spec, x.tolist())] = k
            slot = min(range(len(self._free_at)), key=self._free_at.__getitem__)
            self._free_at[slot] = self._ends[k] = max(self._clock, self._free_at[slot]) + 1.0

    def _here_counted(self, problem: Problem, make):
        """``make()``, a run here (or the problem's kept run): one unit more on the critical path
        when it ran."""
        before = problem.runs
        try:
            return make()
        finally:
            self._clock += problem.runs - before

    def _collect(self, future: Future) -> None:
        k = self._running.pop(future)
        problem, x = self._points.pop(k)
        try:
            record = future.result()
        except Exception as exc:  # a worker died, the cluster went away: the fit cannot go on
            raise RunFailed(f"a worker failed: {type(exc).__name__}: {exc}") from None
        problem.runs += 1
        problem.run_seconds += record.get("seconds", 0.0)
        if "failed" in record:
            problem.failures += 1
        elif "sim" in record:
            problem.remember(x, record["sim"])
        self._done[k] = record

    def _wait(self, keys: list) -> None:
        while any(k not in self._done for k in keys):
            self._pump()
            finished, _ = wait(list(self._running), return_when=FIRST_COMPLETED)
            for fut in finished:
                self._collect(fut)

    def _forget_old(self) -> None:
        if len(self._done) > KEPT_RECORDS:  # the latest runs only
            for old in list(self._done)[:-KEPT_RECORDS // 2]:
                del self._done[old]
                if old not in self._asked:
                    self._speculative += 1
                self._asked.discard(old)
                self._ends.pop(old, None)

    def _ask_first(self, problem: Problem, keys: list, xs: Sequence) -> None:
        """Queue the runs at ``xs`` (``keys``) not yet made or started before those queued."""
        started = set(self._running.values())
        first = []
        for k, x in zip(keys, xs):
            if k in started or k in first:
                continue
            if k in self._queue:
                self._queue.remove(k)
            self._points[k] = (problem, np.array(x, dtype=float))
            first.append(k)
        self._queue = first + self._queue

    def raw(self, problem: Problem, xs: Sequence) -> list[Optional[tuple]]:
        """(distances, speed differences) of a run at each of ``xs``; None where it failed."""
        if not self.parallel:
            return [self._here_counted(problem, lambda x=x: self._here(problem, x)) for x in xs]
        self._forget_old()
        keys = [self._key(problem, x) for x in xs]
        away = [(k, x) for k, x in zip(keys, xs) if k not in self._done and problem.cached(x) is None]
        self._ask_first(problem, [k for k, _ in away], [x for _, x in away])
        self._wait([k for k, _ in away])
        self._advance(keys)
        return [self._result(self._done[k]) if k in self._done
                else self._here_counted(problem, lambda x=x: self._here(problem, x)) for k, x in zip(keys, xs)]

    def run_at(self, problem: Problem, x):
        """The run at ``x`` (made on a worker when the runs are parallel, and waited for): its
        ``Simulated``; RunFailed with the run's own message when it failed numerically,
        ScenarioError for invalid values."""
        if not self.parallel:
            return self._here_counted(problem, lambda: problem.simulate(x))
        k = self._key(problem, x)
        if problem.cached(x) is not None:
            self._advance([k])
            return problem.simulate(x)
        if k not in self._done:
            self._ask_first(problem, [k], [x])
            self._wait([k])
        self._advance([k])
        record = self._done[k]
        if "failed" in record:
            raise RunFailed(record["failed"])
        self._result(record)  # a ScenarioError is raised
        return record["sim"]

    def simulated(self, problem: Problem, x):
        """The run at ``x``: a worker's, when it made it and it is still kept, else made here."""
        key = self._key(problem, x) if self.parallel else None
        record = self._done.get(key) if self.parallel else None
        if record is not None and "sim" in record:
            self._advance([key])
            return record["sim"]
        return self._here_counted(problem, lambda: problem.simulate(x))

    @staticmethod
    def _here(problem: Problem, x) -> Optional[tuple]:
        try:
            return problem.raw_residuals(problem.simulate(x))
        except RunFailed:
            return None

    @staticmethod
    def _result(record: dict) -> Optional[tuple]:
        if "scenario_error" in record:
            raise ScenarioError(*record["scenario_error"])
        if "failed" in record:
            return None
        return record["dist"], record["dv"]

    def weighted(self, problem: Problem, xs: Sequence) -> list[np.ndarray]:
        """The weighted residual vector at each of ``xs`` (a failed run: the problem's penalty)."""
        return [problem.penalty() if r is None else problem.weighted(*r) for r in self.raw(problem, xs)]

    def drop_queued(self) -> None:
        """Forget the runs queued on speculation and not started (an optimiser that has stopped
        will not ask for them); the running ones end in their workers and are kept."""
        for k in self._queue:
            self._points.pop(k, None)
        self._queue.clear()

    def close(self) -> None:
        """Forget the queued runs and cancel what has not started (the running ones end in their
        workers)."""
        self.drop_queued()
        for fut in list(self._running):
            fut.cancel()
