"""The run layer: the stepping loop, stopping rules, recording and progress callbacks.

It knows the stepper contract and the built scenario, nothing about files or terminals.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Optional, Protocol

import numpy as np

from .core.model import Evaluation, NumericalInstability
from .core.scheme import CellState
from .scenario.build import BOUNDARY, BuiltScenario
from .plugin_failures import PluginFailure
from .stopping import Monitor, build_rules, reason_to_stop


class Callback(Protocol):
    def on_start(self, built: BuiltScenario) -> None: ...
    def on_record(self, monitor: Monitor, row: dict) -> None: ...
    def on_end(self, result: "RunResult") -> None: ...


@dataclass
class Snapshot:
    """The whole outline at one recorded time."""

    time: float
    r: np.ndarray
    z: np.ndarray
    growth_points: int


@dataclass
class RunResult:
    """What a run did and why it stopped. status: completed | stopped | interrupted | failed.

    ``final`` is the evaluation of the last state (for a failed run: the last valid state,
    whose time is ``diagnosis["last_good_time"]``).
    """

    status: str
    stop_reason: str
    state: CellState
    final: Optional[Evaluation]
    history: list[dict]
    snapshots: list[Snapshot]
    wall_seconds: float
    diagnosis: Optional[dict] = None
    error_vs_analytic: Optional[float] = None
    field_evaluations: dict = field(default_factory=dict)
    final_s: Optional[np.ndarray] = None  # nominal arc length of ``final``'s grid
    # The run's own error estimate (accuracy.run_error_estimate), once the caller has made it.
    error_estimate: Optional[dict] = None
    # The fields of ``[output] fields`` over time (tipcli.output.recording.FieldRecorder.table).
    fields: dict = field(default_factory=dict)

    @property
    def tip_speed(self) -> Optional[float]:
        if self.final is None:
            return None
        return float(self.final.velocity.normal[0])


COLLAPSE_RATIO = 1e-5  # a step this much smaller than the run's largest means the state is blowing up


class RuleFailure(RuntimeError):
    """A stopping rule raised or answered something that is not a reason."""

    def __init__(self, rule: str, message: str, plugin: Optional[dict] = None):
        self.rule = rule
        self.plugin = plugin
        super().__init__(message)


def _ask_rules(rules, monitor) -> Optional[str]:
    """The first rule that says stop gives the reason; a rule that fails is contained
    (see stopping.reason_to_stop for the answer contract)."""
    for rule in rules:
        try:
            answer = reason_to_stop(rule, monitor)
        except PluginFailure as exc:
            plugin = exc.info if rule.source != "built-in" else None
            raise RuleFailure(rule.rule_name, str(exc), plugin) from None
        if answer is not None:
            return answer
    return None


def _snapshot(state: CellState) -> Snapshot:
    """The outline now, its shank sampled (``budget.bounded_record``): a record is bounded in points."""
    from .budget import bounded_record

    r, z = bounded_record(*state.outline(), state.points)
    return Snapshot(time=state.time, r=r.copy(), z=z.copy(), growth_points=state.points)


def _time_text(t: float, sc) -> str:
    """A time for a message, with its unit: "10 min", or "10 (nondimensional)"."""
    return f"{t:g} {sc.unit('time')}" if sc.physical else f"{t:g} (nondimensional)"


def simulate(built: BuiltScenario, callbacks: tuple = ()) -> RunResult:
    """Run ``built`` until t_end, a stopping rule, an interrupt or a numerical failure (its
    linear algebra on one BLAS thread: ``processes.one_blas_thread``)."""
    from .output.recording import FieldRecorder
    from .processes import one_blas_thread

    recorder = FieldRecorder.for_run(built)  # None when [output] fields is empty
    with one_blas_thread():
        result = _simulate(built, tuple(callbacks) + ((recorder,) if recorder else ()))
    if recorder is not None:
        result.fields = recorder.table()
    return result


def _simulate(built: BuiltScenario, callbacks: tuple) -> RunResult:
    sc = built.scenario
    stepper = built.stepper
    state = stepper.state
    rules = build_rules(sc.stop.rules)
    t_end = sc.stop.t_end
    switches = list(sc.growth_zone.switches)
    every = sc.output.every
    # An error-controlled scheme takes few, long steps: record (and ask the stopping rules) at
    # every one, or a rule could fire many steps late.
    hist_every = 1 if stepper.error_controlled else sc.output.history_every
    for cb in callbacks:
        cb.on_start(built)
    start = _time.perf_counter()
    z0 = state.tip_position
    history: list[dict] = []
    snapshots = [_snapshot(state)]
    next_snapshot = every
    status, reason, diagnosis = "completed", f"reached t_end = {_time_text(t_end, sc)}", None
    last_kappa, last_t = None, None
    last_row_step = -1

    def record(ev: Evaluation) -> dict:
        nonlocal last_kappa, last_t, last_row_step
        k = ev.geom.kappa_s
        if last_kappa is not None and state.time > last_t and len(last_kappa) == len(k):
            change = float(np.sqrt(np.mean((k - last_kappa) ** 2)) / abs(k[0]) / (state.time - last_t))
        else:
            change = None  # nothing to compare with (the first record): written empty
        last_kappa, last_t = k.copy(), state.time
        last_row_step = state.steps
        row = {"step": state.steps, "t": state.time, "dt": last_dt, "tip_z": state.tip_position,
               "tip_speed": float(ev.velocity.normal[0]), "shape_change": change,
               "growth_length": state.growth_length}
        err = built.error_vs_analytic(state.s, k)
        if err is not None:
            row["error_vs_analytic"] = err
        history.append(row)
        return row

    last_dt = 0.0
    largest_dt = 0.0
    last_good = None  # (evaluation, growth length, time) of the last state known to be valid
    budget = built.budget
    if budget is not None:
        budget.start()
    try:
        ev = stepper.evaluate()
        record(ev)
        while state.time < t_end * (1 - 1e-12):
            while switches and state.time >= switches[0][0] - 1e-12 * max(1.0, t_end):
                stepper.boundary = BOUNDARY[switches.pop(0)[1]]
            t_max = min(t_end, next_snapshot, switches[0][0] if switches else np.inf)
            before_length, before_time = state.growth_length, state.time
            report = stepper.step(t_max)
            if not state.time > before_time:
                raise NumericalInstability(f"the time step ({report.dt:.3g}) no longer advances the time "
                                           f"{before_time:.17g} in double precision", state.time, None, state.steps)
            if budget is not None:
                budget.check(state)
            last_dt = report.dt
            last_good = (report.evaluation, before_length, state.time - report.dt)
            if report.limited_by in ("diffusion", "displacement"):
                largest_dt = max(largest_dt, report.dt)
                if report.dt < COLLAPSE_RATIO * largest_dt:
                    raise NumericalInstability(
                        f"the time step collapsed to {report.dt:.3g} ({COLLAPSE_RATIO:g} of its largest value, "
                        f"{report.limited_by} limit)", state.time, report.limiting_s, state.steps)
            hit_snapshot = state.time >= next_snapshot * (1 - 1e-12)
            if state.steps % hist_every == 0 or hit_snapshot or state.time >= t_end * (1 - 1e-12):
                ev = stepper.evaluate()
                row = record(ev)
                monitor = Monitor(time=state.time, steps=state.steps, wall_seconds=_time.perf_counter() - start,
                                  tip_advance=state.tip_position - z0,
                                  shape_change=row["shape_change"] if row["shape_change"] is not None else float("inf"),
                                  error=row.get("error_vs_analytic"), pole_curvature=float(ev.geom.kappa_s[0]),
                                  tip_speed=row["tip_speed"], state=state,
                                  scheme_metrics=stepper.metrics() if callbacks else {})
                for cb in callbacks:
                    cb.on_record(monitor, row)
                fired = _ask_rules(rules, monitor)
                if fired:
                    status, reason = "stopped", fired
                    if sc.output.outlines:
                        snapshots.append(_snapshot(state))
                    break
            if hit_snapshot:
                if sc.output.outlines:
                    snapshots.append(_snapshot(state))
                next_snapshot += every
    except NumericalInstability as exc:
        from .budget import BudgetExceeded

        status, reason = "failed", str(exc)
        diagnosis = {"what": exc.what, "where_s": exc.where, "time": exc.time, "step": exc.step}
        if getattr(exc, "plugin", None):
            diagnosis["plugin"] = exc.plugin
        if isinstance(exc, BudgetExceeded):
            diagnosis["budget"] = True
    except RuleFailure as exc:
        status, reason = "failed", str(exc)
        diagnosis = {"what": str(exc), "rule": exc.rule, "where_s": None, "time": state.time, "step": state.steps}
        if exc.plugin:
            diagnosis["plugin"] = exc.plugin
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted by the user at t = {_time_text(state.time, sc)}"
    final = None
    if status != "failed":
        try:
            final = stepper.evaluate()
            if last_row_step != state.steps:
                record(final)
        except NumericalInstability as exc:
            status, reason = "failed", str(exc)
            diagnosis = {"what": exc.what, "where_s": exc.where, "time": exc.time, "step": exc.step}
            if getattr(exc, "plugin", None):
                diagnosis["plugin"] = exc.plugin
    final_s = state.s
    if status == "failed":
        # Report the last valid state, never the broken one.
        if last_good is not None:
            from .budget import bounded_record

            final, length, t_good = last_good
            final_s = np.linspace(0.0, length, len(final.geom.r))
            if not snapshots or snapshots[-1].time < t_good:  # a state is recorded once
                r, z = bounded_record(np.concatenate((final.geom.r, state.shank_r)),
                                      np.concatenate((final.geom.z, state.shank_z)), len(final.geom.r))
                snapshots.append(Snapshot(time=t_good, r=r, z=z, growth_points=len(final.geom.r)))
            if diagnosis is not None:
                diagnosis["last_good_time"] = t_good
    elif not sc.output.outlines or snapshots[-1].time < state.time:
        snapshots.append(_snapshot(state))
    snapshots = [snap for snap in snapshots if np.all(np.isfinite(snap.r)) and np.all(np.isfinite(snap.z))]
    err = None
    if final is not None:
        err = built.error_vs_analytic(final_s, final.geom.kappa_s)
    evals = {k: f.evaluations for k, f in built.fields.items() if f is not None}
    result = RunResult(status=status, stop_reason=reason, state=state, final=final, history=history,
                       snapshots=snapshots, wall_seconds=_time.perf_counter() - start, diagnosis=diagnosis,
                       error_vs_analytic=err, field_evaluations=evals, final_s=final_s)
    built.notes.extend(note for note in stepper.notes() if note not in built.notes)
    for cb in callbacks:
        cb.on_end(result)
    return result
