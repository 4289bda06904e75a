"""Resource guards: the work a scenario asks for, predicted before it runs, and the wall-clock
and memory budget a run keeps to.

``predict_outline_points`` and ``predict_work`` let ``check`` and ``run`` refuse a scenario whose
work is absurd (more than MAX_RECORDS recorded outlines, more than MAX_STEPS time steps, more
memory than the budget) before any of it is allocated. ``RunBudget.check`` is called by the run
loop after every step and stops the run with a diagnosis (exit 3) when its wall-clock time or
its memory goes over the budget.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..core.model import NumericalInstability

MAX_RECORDS = 1e6          # recorded times (output.every) in one run
MAX_OUTLINE_POINTS = 1e6   # points of the initial outline, growth zone and shank
MAX_STEPS = 1e9            # time steps of the paper scheme
MAX_ADVANCE = 1e6          # tip advance in growth-zone lengths at the initial tip speed
WARN_STEPS = 1e7           # a note: the run will take hours
WARN_MEMORY = 2**30        # a note: the run will hold more than 1 GiB
BYTES_PER_POINT = 16       # one (r, z) point of a recorded outline
BYTES_PER_ROW = 600        # one history row (a dict of floats)
MEMORY_FRACTION = 0.75     # default memory budget: this fraction of the machine's memory
MAX_SECONDS = 6 * 3600.0   # a run predicted to take longer is refused unless a budget bounds it
WARN_SECONDS = 60.0        # a note: the run will take minutes
BYTES_PER_OUTLINE_ROW = 48  # one row of outline.csv (t, index, r, z, region)
BYTES_PER_HISTORY_ROW = 110  # one row of history.csv
# An error-controlled (implicit) scheme takes about this many steps per unit of the largest
# strain rate times the time (measured on the shipped scenarios with the spectral scheme at
# tolerance 1e-6: 107-212 steps for 1.8-23 units), plus its start-up steps.
STEPS_PER_RATE_TIME = 10.0
STARTUP_STEPS = 100.0


def record_shank_limit(growth_points: int) -> int:
    """Most shank points one recorded outline holds: the shank beyond the growth zone is
    sampled, not written point by point (a follows-tip run adds a point every time wall leaves
    the zone, tens of thousands over a long run)."""
    return max(2 * int(growth_points), 64)


def bounded_record(r: np.ndarray, z: np.ndarray, growth_points: int) -> tuple[np.ndarray, np.ndarray]:
    """The outline (growth zone then shank) with its shank sampled to at most
    ``record_shank_limit`` points: the shank next to the zone (half the limit) point by point,
    the rest at even steps of index, the base point always kept."""
    limit = record_shank_limit(growth_points)
    n_shank = len(r) - growth_points
    if n_shank <= limit:
        return r, z
    near = limit // 2
    far = np.unique(np.linspace(growth_points + near, len(r) - 1, limit - near).round().astype(int))
    keep = np.concatenate((np.arange(growth_points + near), far))
    return r[keep], z[keep]


def _default_step_seconds(points: int) -> float:
    """One step of a scheme without a cost model: as an explicit step costs (measured: 1-3.4 ms a
    step of the paper scheme at 41-161 points, overhead-bound; load 2-6 on 2 cores)."""
    return 1.0e-3 + 2.0e-6 * points


def predict_seconds(scheme: str, points: int, steps: Optional[float], layout: Optional[dict] = None) -> Optional[float]:
    """Predicted wall-clock seconds of ``steps`` steps of ``scheme`` at ``points`` points (None
    when the steps are unknown): the scheme's own cost per step (its ``cost_model``, told the
    run's ``layout`` where the scheme gives one: ``Scheme.work_layout``), or a default explicit
    step for a scheme without one."""
    return predict_step_cost(scheme, points, steps, layout)[0]


def predict_step_cost(scheme: str, points: int, steps: Optional[float],
                      layout: Optional[dict] = None) -> tuple[Optional[float], Optional[str]]:
    """(``predict_seconds``, why that is only a lower bound or None)."""
    if steps is None:
        return None, None
    from ..extensions.schemes import SCHEMES

    model = SCHEMES[scheme].cost_model if scheme in SCHEMES else None
    if model is None:
        return float(steps) * _default_step_seconds(int(points)), None
    cost = model(int(points), None, layout=layout) if layout else model(int(points), None)
    return float(steps) * cost.seconds, cost.beyond or getattr(cost, "lower", None)


def predict_steps(error_controlled: bool, horizon: float, every: float, first_step: Optional[float],
                  step_cap: Optional[float], rate: float, layout: Optional[dict] = None) -> Optional[float]:
    """Time steps to reach ``horizon``.

    An explicit scheme: its stable step on the initial state (``first_step``; the stiffness its
    values imply), capped by the recording interval. An error-controlled scheme: at least one
    step per ``step_cap`` (a fixed largest step) and per recorded time, and about
    STEPS_PER_RATE_TIME steps per unit of ``rate`` (the largest strain rate, 1/time) times the
    time, besides the steps of each start of its integrator (STARTUP_STEPS, or the scheme's own
    ``layout["startup_steps"]``): at t = 0 and at each of ``layout["breakpoints"]`` (the schedule's,
    where it restarts) before ``horizon``. None when nothing can be said.
    """
    if not error_controlled:
        if first_step is None:
            return None
        return horizon / min(first_step, every) if first_step > 0 else math.inf
    layout = layout or {}
    starts = 1 + sum(1 for t in layout.get("breakpoints", ()) if 0.0 < t < horizon)
    startup = layout.get("startup_steps") or STARTUP_STEPS
    counts = [horizon / every, startup * starts + STEPS_PER_RATE_TIME * rate * horizon]
    if step_cap is not None and step_cap > 0:
        counts.append(horizon / step_cap)
    steps = max(counts)
    return steps if math.isfinite(steps) else math.inf


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 86400:.3g} days"


class BudgetExceeded(NumericalInstability):
    """A run went over its wall-clock or memory budget."""


def machine_memory() -> Optional[int]:
    """Physical memory of this machine in bytes (None when unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def resident_memory() -> Optional[int]:
    """Resident memory of this process in bytes (None when unknown)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        pass
    try:
        import resource
        import sys

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return int(peak if sys.platform == "darwin" else peak * 1024)
    except Exception:  # pragma: no cover - no way to measure
        return None


def default_memory_budget() -> Optional[int]:
    total = machine_memory()
    return None if total is None else int(MEMORY_FRACTION * total)


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


@dataclass
class WorkEstimate:
    """What a scenario asks for: points, recorded outlines, steps (None when unknown), tip
    advance in zone lengths, bytes held at the end, wall-clock seconds and bytes written."""

    outline_points: int
    records: float
    steps: Optional[float]
    advance: Optional[float]
    memory: float
    notes: list[str] = field(default_factory=list)
    seconds: Optional[float] = None
    output_bytes: float = 0.0
    seconds_beyond: Optional[str] = None  # why ``seconds`` is only a lower bound (None: a prediction)


@dataclass
class RunBudget:
    """Wall-clock seconds and resident bytes a run may use (None: no limit)."""

    seconds: Optional[float] = None
    memory: Optional[int] = None
    check_every: int = 16
    # what set ``seconds``, for the message of a run that goes over it (``limit_seconds``)
    seconds_source: str = "numerics.max_seconds or --max-seconds"
    _start: Optional[float] = None
    _calls: int = 0
    _before: float = 0.0  # seconds spent by an earlier run of the same command (``carry``)

    def start(self) -> None:
        """Reset the clock: it starts at the first ``check``, after the first step (whose time
        includes one-time imports, not work the scenario asks for)."""
        self._start = None
        self._calls = 0

    def spent(self) -> float:
        """Seconds counted against the budget so far."""
        return self._before + (0.0 if self._start is None else time.perf_counter() - self._start)

    def limit_seconds(self, seconds: float, source: str) -> None:
        """Allow at most ``seconds`` (of wall clock) where that is less than the budget has, saying
        ``source`` when the run goes over it."""
        if self.seconds is None or seconds < self.seconds:
            self.seconds, self.seconds_source = seconds, source

    def carry(self, earlier: "RunBudget") -> None:
        """Count what ``earlier`` (the budget of a run this one repeats) has spent against this one."""
        self._before = earlier.spent()

    def check(self, state) -> None:
        """Raise BudgetExceeded when the run is over its budget (cheap: the clock every call,
        the memory every ``check_every`` calls)."""
        self._calls += 1
        if self._start is None:
            self._start = time.perf_counter()
        if self.seconds is not None:
            spent = self._before + time.perf_counter() - self._start
            if spent > self.seconds:
                raise BudgetExceeded(f"the run went over its wall-clock budget of {self.seconds:g} s "
                                     f"({self.seconds_source}) after {state.steps} steps; "
                                     f"the scenario asks for more work than that", state.time, None, state.steps)
        if self.memory is not None and self._calls % self.check_every == 0:
            used = resident_memory()
            if used is not None and used > self.memory:
                raise BudgetExceeded(f"the run went over its memory budget of {_gib(self.memory)} "
                                     f"(numerics.max_memory_mb or --max-memory-mb): it holds {_gib(used)} "
                                     f"after {state.steps} steps", state.time, None, state.steps)


def outline_length(sc, table_length: Optional[float] = None) -> float:
    """Length of the initial meridian (growth zone and shank), in length units."""
    c, arc = sc.cell, sc.growth_zone.arc_length
    if c.shape == "hemisphere":
        quarter = 0.5 * math.pi * c.radius
        return max(quarter, arc) + 2.0 * c.radius
    if c.shape == "sphere":
        return math.pi * c.radius
    if c.shape == "ellipse":
        # The quarter ellipse of semi-axes (a, aspect a) has length arc; the shank is 2a.
        b = c.aspect
        h = ((1 - b) / (1 + b)) ** 2
        unit = 0.25 * math.pi * (1 + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h)))  # Ramanujan
        return arc + 2.0 * arc / unit
    return table_length if table_length is not None else arc


def predict_outline_points(sc, initial_points: int, table_length: Optional[float] = None) -> int:
    """Points of the initial outline: ``initial_points`` on the growth zone and the shank
    sampled at the same spacing."""
    arc = sc.growth_zone.arc_length
    spacing = arc / (initial_points - 1)
    shank = max(outline_length(sc, table_length) - arc, 0.0)
    ratio = shank / spacing
    return initial_points + (int(math.ceil(ratio)) if math.isfinite(ratio) and ratio < 1e18 else 10**18)


def _rule_bounds(sc, tip_speed: float) -> tuple[float, Optional[float]]:
    """(the time the run is predicted to reach: t_end, or sooner where a tip-length rule fires at
    the initial tip speed; the steps a max-steps rule allows, or None)."""
    rules = {r.get("rule"): r for r in sc.stop.rules}
    horizon = sc.stop.t_end
    length = rules.get("tip-length", {}).get("length")
    if tip_speed > 0 and isinstance(length, (int, float)):
        horizon = min(horizon, float(length) / tip_speed)
    steps = rules.get("max-steps", {}).get("steps")
    return horizon, (float(steps) if isinstance(steps, (int, float)) else None)


def predict_work(sc, outline_points: int, first_step: Optional[float], tip_speed: float, *,
                 error_controlled: bool = False, rate: float = 0.0, growth_points: Optional[int] = None,
                 scheme: Optional[str] = None, layout: Optional[dict] = None) -> WorkEstimate:
    """The work of the whole run from its settings and its first state.

    ``first_step`` is an explicit scheme's stable step on the initial state (None for a scheme
    that chooses its own steps); ``tip_speed`` the initial tip speed (length/time); ``rate`` the
    largest strain rate on the initial state (1/time), from which an error-controlled scheme's
    steps are estimated; ``growth_points`` the points of the growth zone (the recorded shank is
    bounded by them: ``record_shank_limit``); ``layout`` what the scheme's run is made of
    (``Scheme.work_layout``: its nodes, elements, restarts), for its steps and its cost model.
    """
    t_end, every = sc.stop.t_end, sc.output.every
    records = t_end / every
    horizon, step_limit = _rule_bounds(sc, tip_speed)
    steps = predict_steps(error_controlled, horizon, every, first_step, sc.numerics.dt, rate, layout)
    if steps is not None and step_limit is not None:
        steps = min(steps, step_limit)
    advance = abs(tip_speed) * horizon / sc.growth_zone.arc_length
    seconds, beyond = predict_step_cost(scheme or sc.numerics.scheme, sc.numerics.points, steps, layout)
    # A wall-clock budget ends the run early: what it holds and writes is bounded by it too.
    done = 1.0
    if sc.numerics.max_seconds is not None and seconds is not None and seconds > sc.numerics.max_seconds:
        done = sc.numerics.max_seconds / seconds
    done_steps = steps * done if steps is not None else None
    kept = (min(records, horizon / every) * done + 2) if sc.output.outlines else 2
    rows = ((done_steps / sc.output.history_every if done_steps is not None else 0.0)
            + min(records, horizon / every) * done)
    if error_controlled and done_steps is not None:
        rows = done_steps + min(records, horizon / every) * done  # it records at every step
    memory = kept * outline_points * BYTES_PER_POINT + rows * BYTES_PER_ROW
    points = growth_points if growth_points is not None else sc.numerics.points
    per_record = min(outline_points, points + record_shank_limit(points) + 1)
    written = kept * per_record * BYTES_PER_OUTLINE_ROW + rows * BYTES_PER_HISTORY_ROW
    return WorkEstimate(outline_points=outline_points, records=records, steps=steps, advance=advance, memory=memory,
                        seconds=seconds, output_bytes=written, seconds_beyond=beyond)


def refuse_or_note(sc, work: WorkEstimate, memory_budget: Optional[int]) -> list[str]:
    """Raise ScenarioError when the predicted work is absurd; return notes when it is large."""
    _refuse(sc, work, memory_budget)
    return _notes(work)


def _refuse(sc, work: WorkEstimate, memory_budget: Optional[int]) -> None:
    """Raise ScenarioError, naming the key to change, when the predicted work is absurd."""
    from ..common.errors import ScenarioError

    rules = {r.get("rule") for r in sc.stop.rules}
    bounded = bool(rules & {"max-steps", "wall-clock"}) or sc.numerics.max_seconds is not None
    limits = (  # (whether the work is over the limit, the key to change, what is said), in order
        (work.records > MAX_RECORDS, "output.every",
         lambda: f"output.every = {sc.output.every:g} asks for {work.records:.3g} recorded times up to "
                 f"t_end = {sc.stop.t_end:g} (at most {MAX_RECORDS:g}); every step also lands on "
                 f"each of them"),
        (work.steps is not None and work.steps > MAX_STEPS and not bounded, "stop.t_end",
         lambda: f"the run would take about {work.steps:.3g} time steps (t_end = {sc.stop.t_end:g} "
                 f"over a stable step of {sc.stop.t_end / work.steps:.3g} at the start; at most "
                 f"{MAX_STEPS:g}): shorten t_end or check the turgor, extensibility and points"),
        (work.seconds is not None and work.seconds > MAX_SECONDS and not bounded, "stop.t_end",
         lambda: f"the run would take about {_duration(work.seconds)} ({work.steps:.3g} time steps of "
                 f"the {sc.numerics.scheme} scheme at {sc.numerics.points} points; at most "
                 f"{_duration(MAX_SECONDS)} without a budget): shorten t_end, check the values "
                 f"(a stiff wall needs tiny steps), or give a wall-clock budget with --max-seconds "
                 f"(numerics.max_seconds) to run it for that long"),
        (work.output_bytes > sc.output.max_mb * 2**20, "output.every",
         lambda: f"the run would write about {work.output_bytes / 2**20:.3g} MiB of outlines and history "
                 f"(more than output.max_mb = {sc.output.max_mb:g}): record less often (output.every), "
                 f"set output.outlines = false, or raise output.max_mb"),
        (work.advance is not None and work.advance > MAX_ADVANCE and not bounded, "stop.t_end",
         lambda: f"at its initial tip speed the cell would advance {work.advance:.3g} growth-zone "
                 f"lengths by t_end = {sc.stop.t_end:g} (at most {MAX_ADVANCE:g}): shorten t_end, "
                 f"or check the turgor and extensibility"),
        (memory_budget is not None and work.memory > memory_budget, "output.every",
         lambda: f"the run would hold about {_gib(work.memory)} of outlines and history "
                 f"({work.outline_points} points x {work.records:.3g} records), more than its memory "
                 f"budget of {_gib(memory_budget)}: record less often, set output.outlines = false, "
                 f"or raise numerics.max_memory_mb"),
    )
    for over, key, message in limits:
        if over:
            raise ScenarioError(sc.file, key, message())


def _notes(work: WorkEstimate) -> list[str]:
    """Notes on large predicted work: minutes or hours, more than WARN_MEMORY held."""
    notes = []
    if work.seconds is not None and work.seconds > WARN_SECONDS:
        notes.append(f"the run will take about {_duration(work.seconds)} ({work.steps:.3g} time steps); "
                     f"numerics.max_seconds or --max-seconds bounds its wall-clock time")
    elif work.steps is not None and work.steps > WARN_STEPS:
        notes.append(f"the run will take about {work.steps:.3g} time steps (hours); numerics.max_seconds "
                     f"or --max-seconds bounds its wall-clock time")
    if work.memory > WARN_MEMORY:
        notes.append(f"the run will hold about {_gib(work.memory)} of outlines and history")
    return notes
