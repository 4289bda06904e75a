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

from .core.model import NumericalInstability

MAX_RECORDS = 1e6          # recorded times (output.every) in one run
MAX_OUTLINE_POINTS = 1e6   # points of the initial outline, growth zone and shank
MAX_STEPS = 1e9            # time steps of the paper scheme
MAX_ADVANCE = 1e6          # tip advance in growth-zone lengths at the initial tip speed
WARN_STEPS = 1e7           # a note: the run will take hours
WARN_MEMORY = 2**30        # a note: the run will hold more than 1 GiB
BYTES_PER_POINT = 16       # one (r, z) point of a recorded outline
BYTES_PER_ROW = 600        # one history row (a dict of floats)
MEMORY_FRACTION = 0.75     # default memory budget: this fraction of the machine's memory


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
    """What a scenario asks for: points, recorded outlines, steps (None when the scheme
    chooses its own), tip advance in zone lengths, and bytes held at the end."""

    outline_points: int
    records: float
    steps: Optional[float]
    advance: Optional[float]
    memory: float
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"outline_points": self.outline_points, "records": self.records, "steps": self.steps,
                "tip_advance_zone_lengths": self.advance, "memory_bytes": self.memory}


@dataclass
class RunBudget:
    """Wall-clock seconds and resident bytes a run may use (None: no limit)."""

    seconds: Optional[float] = None
    memory: Optional[int] = None
    check_every: int = 16
    _start: Optional[float] = None
    _calls: int = 0

    def start(self) -> None:
        """Reset the clock: it starts at the first ``check``, after the first step (whose time
        includes one-time imports, not work the scenario asks for)."""
        self._start = None
        self._calls = 0

    def check(self, state) -> None:
        """Raise BudgetExceeded when the run is over its budget (cheap: the clock every call,
        the memory every ``check_every`` calls)."""
        self._calls += 1
        if self._start is None:
            self._start = time.perf_counter()
        if self.seconds is not None:
            spent = time.perf_counter() - self._start
            if spent > self.seconds:
                raise BudgetExceeded(f"the run went over its wall-clock budget of {self.seconds:g} s "
                                     f"(numerics.max_seconds or --max-seconds) after {state.steps} steps; "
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


def predict_work(sc, outline_points: int, first_step: Optional[float], tip_speed: float) -> WorkEstimate:
    """The work of the whole run from its settings and its first state.

    ``first_step`` is the scheme's stable step on the initial state (None for a scheme that
    chooses its own steps); ``tip_speed`` the initial tip speed (length/time).
    """
    t_end, every = sc.stop.t_end, sc.output.every
    records = t_end / every
    rules = {r.get("rule"): r for r in sc.stop.rules}
    horizon = t_end
    if "tip-length" in rules and tip_speed > 0:
        length = rules["tip-length"].get("length")
        if isinstance(length, (int, float)):
            horizon = min(horizon, float(length) / tip_speed)
    steps = None
    if first_step is not None:  # a step of 0 (rates that overflow) is infinitely many steps
        steps = horizon / min(first_step, every) if first_step > 0 else math.inf
        if "max-steps" in rules and isinstance(rules["max-steps"].get("steps"), (int, float)):
            steps = min(steps, float(rules["max-steps"]["steps"]))
    advance = abs(tip_speed) * horizon / sc.growth_zone.arc_length
    kept = (min(records, horizon / every) + 2) if sc.output.outlines else 2
    rows = (steps / sc.output.history_every if steps is not None else 0.0) + min(records, horizon / every)
    memory = kept * outline_points * BYTES_PER_POINT + rows * BYTES_PER_ROW
    return WorkEstimate(outline_points=outline_points, records=records, steps=steps, advance=advance, memory=memory)


def refuse_or_note(sc, work: WorkEstimate, memory_budget: Optional[int]) -> list[str]:
    """Raise ScenarioError when the predicted work is absurd; return notes when it is large."""
    from .errors import ScenarioError

    rules = {r.get("rule") for r in sc.stop.rules}
    if work.records > MAX_RECORDS:
        raise ScenarioError(sc.file, "output.every",
                            f"output.every = {sc.output.every:g} asks for {work.records:.3g} recorded times up to "
                            f"t_end = {sc.stop.t_end:g} (at most {MAX_RECORDS:g}); every step also lands on "
                            f"each of them")
    bounded = bool(rules & {"max-steps", "wall-clock"})
    if work.steps is not None and work.steps > MAX_STEPS and not bounded:
        raise ScenarioError(sc.file, "stop.t_end",
                            f"the run would take about {work.steps:.3g} time steps (t_end = {sc.stop.t_end:g} "
                            f"over a stable step of {sc.stop.t_end / work.steps:.3g} at the start; at most "
                            f"{MAX_STEPS:g}): shorten t_end or check the turgor, extensibility and points")
    if work.advance is not None and work.advance > MAX_ADVANCE and not bounded:
        raise ScenarioError(sc.file, "stop.t_end",
                            f"at its initial tip speed the cell would advance {work.advance:.3g} growth-zone "
                            f"lengths by t_end = {sc.stop.t_end:g} (at most {MAX_ADVANCE:g}): shorten t_end, "
                            f"or check the turgor and extensibility")
    if memory_budget is not None and work.memory > memory_budget:
        raise ScenarioError(sc.file, "output.every",
                            f"the run would hold about {_gib(work.memory)} of outlines and history "
                            f"({work.outline_points} points x {work.records:.3g} records), more than its memory "
                            f"budget of {_gib(memory_budget)}: record less often, set output.outlines = false, "
                            f"or raise numerics.max_memory_mb")
    notes = []
    if work.steps is not None and work.steps > WARN_STEPS:
        notes.append(f"the run will take about {work.steps:.3g} time steps (hours); numerics.max_seconds "
                     f"or --max-seconds bounds its wall-clock time")
    if work.memory > WARN_MEMORY:
        notes.append(f"the run will hold about {_gib(work.memory)} of outlines and history")
    return notes
