"""The run layer: the stepping loop, stopping rules, recording and progress callbacks.

It knows the stepper contract and the built scenario, nothing about files or terminals.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Optional, Protocol

import numpy as np

from ..core.model import Evaluation, NumericalInstability
from ..core.scheme import CellState, join_outline
from ..scenario.build import BOUNDARY, BuiltScenario, rebuild_after_limit, rebuild_after_places
from ..extensions.schemes import scheme_after_limit, yield_places_unresolved
from ..common.plugin_failures import PluginFailure
from ..common.processes import interrupt_noted
from ..extensions.stopping import Monitor, build_rules, reason_to_stop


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
    # The first run of a default made again at more points at a yield front or jump (usecases.run).
    refined_from: Optional[dict] = None
    # The fields of ``[output] fields`` over time (tipcli.output.recording.FieldRecorder.table).
    fields: dict = field(default_factory=dict)
    # Where and when the wall was in compression on the recorded states (_Recorder.compression).
    compression: Optional[dict] = None

    @property
    def tip_speed(self) -> Optional[float]:
        if self.final is None:
            return None
        return float(self.final.velocity.normal[0])


COLLAPSE_RATIO = 1e-5  # a step this much smaller than the run's largest means the state is blowing up
# sigma_theta / sigma_s below minus this is compression (round-off on a cylinder's end stays far above it)
COMPRESSION_TOLERANCE = 1e-9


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
    from ..scenario.budget import bounded_record

    r, z = bounded_record(*state.outline(), state.points)
    return Snapshot(time=state.time, r=r.copy(), z=z.copy(), growth_points=state.points)


def _time_text(t: float, sc) -> str:
    """A time for a message, with its unit: "10 min", or "10 (nondimensional)"."""
    return f"{t:g} {sc.unit('time')}" if sc.physical else f"{t:g} (nondimensional)"


def compression_of(ev: Evaluation, time: float) -> Optional[dict]:
    """Where the state ``ev`` (at ``time``) is in compression, or None: sigma_theta < 0 (sigma_s is
    tensile wherever kappa_theta > 0), the least ``ratio`` = sigma_theta / sigma_s at ``s``, its
    ``sigma_theta`` (stress), the ``extent`` [first, last] of the arc lengths in compression
    (length), with ``first_time`` = ``time`` and ``first_s`` = ``s``."""
    ratio = ev.sigma_theta / ev.sigma_s  # the state's own stresses (equilibrium.hoop_stress_ratio)
    i = int(np.argmin(ratio))
    if not ratio[i] < -COMPRESSION_TOLERANCE:
        return None
    where = ev.geom.s[ratio < -COMPRESSION_TOLERANCE]
    return {"first_time": float(time), "first_s": float(ev.geom.s[i]), "time": float(time), "s": float(ev.geom.s[i]),
            "ratio": float(ratio[i]), "sigma_theta": float(ev.sigma_theta[i]),
            "extent": [float(where.min()), float(where.max())]}


def _length_text(s: float, sc) -> str:
    return f"{s:.4g} {sc.unit('length')}" if sc.physical else f"{s:.4g}"


def compression_warning(c: dict, sc) -> str:
    """The warning for a state or run whose wall was in compression (``compression_of``,
    ``RunResult.compression``)."""
    a, b = c["extent"]
    extent = f"s = {_length_text(a, sc)}" if b - a < 1e-9 * max(1.0, abs(b)) else (
        f"s = {_length_text(a, sc)} to {_length_text(b, sc)}")
    most = f"sigma_theta down to {c['ratio']:.2g} sigma_s (at s = {_length_text(c['s'], sc)}) on {extent}"
    if c["time"] == c["first_time"]:
        when = f"at t = {_time_text(c['time'], sc)}: {most}"
    else:
        when = (f"from t = {_time_text(c['first_time'], sc)} at s = {_length_text(c['first_s'], sc)}; at its most, "
                f"t = {_time_text(c['time'], sc)}, {most}")
    return (f"the wall is in compression (its hoop stress sigma_theta < 0, where kappa_s > 2 kappa_theta) {when}: "
            "the model carries turgor by wall tension alone (a membrane, the paper's assumption iii) and a wall in "
            "compression wrinkles or buckles, which it does not describe: the shape there is the model's "
            "answer, not a cell's (docs/model.md, \"A wall in compression\")")


def compression_status(c: dict, sc) -> str:
    """The final status line's words for it."""
    return (f"wall in compression from t = {_time_text(c['first_time'], sc)} at s = {_length_text(c['first_s'], sc)}"
            " (outside the membrane model)")


def simulate(built: BuiltScenario, callbacks: tuple = ()) -> RunResult:
    """Run ``built`` until t_end, a stopping rule, an interrupt or a numerical failure (its
    linear algebra on one BLAS thread: ``processes.one_blas_thread``).

    Where ``auto`` chose the scheme and the run stopped at a limit of that scheme's own
    discretisation (``NumericalInstability.scheme_limit``), ``built`` is rebuilt on the scheme
    ``auto`` falls back to (``build.rebuild_after_limit``; its scheme_reason says why) and run
    again from its start: the result is that run's."""
    result = _recorded(built, callbacks)
    diagnosis = result.diagnosis or {}
    if result.status in ("completed", "stopped"):
        appeared = yield_places_unresolved(built.scenario, built.stepper)
        if appeared and rebuild_after_places(built, "; ".join(p.describe() for p in appeared)):
            return _recorded(built, callbacks)
    if result.status == "failed" and diagnosis.get("scheme_limit"):
        again = scheme_after_limit(built.scenario)
        at = f"t = {_time_text(diagnosis['time'], built.scenario)}"
        if rebuild_after_limit(built, diagnosis["scheme_limit"], at):
            return _recorded(built, callbacks)
        result.stop_reason = result.stop_reason.replace(_again_text(again), f"; the {again} scheme does not take it")
    return result


def _again_text(scheme: str) -> str:
    """What a run that ``simulate`` makes again on ``scheme`` adds to its first run's stop reason."""
    return f"; running it again from its start on the {scheme} scheme"


def _recorded(built: BuiltScenario, callbacks: tuple) -> RunResult:
    """One run of ``built`` with its fields recorded (``simulate``)."""
    from ..output.recording import FieldRecorder
    from ..common.processes import one_blas_thread

    recorder = FieldRecorder.for_run(built)  # None when [output] fields is empty
    with one_blas_thread():
        result = _simulate(built, tuple(callbacks) + ((recorder,) if recorder else ()))
    if recorder is not None:
        result.fields = recorder.table()
    return result


class _Recorder:
    """The history rows and recorded outlines of a run, as the loop makes them."""

    def __init__(self, built: BuiltScenario):
        self.built = built
        self.state = built.stepper.state
        self.outlines = built.scenario.output.outlines
        self.history: list[dict] = []
        self.snapshots = [_snapshot(self.state)]
        self.last_dt = 0.0
        self.last_row_step = -1
        self._last_kappa: Optional[np.ndarray] = None
        self._last_t: Optional[float] = None
        self.compression: Optional[dict] = None

    def note_compression(self, ev: Evaluation, time: float) -> None:
        """Keep where the hoop stress is compressive (``compression_of``): the first time it was
        (``first_time``, ``first_s``) and the recorded state where it was most."""
        now = compression_of(ev, time)
        if now is None:
            return
        if self.compression is None:
            self.compression = now
        elif now["ratio"] < self.compression["ratio"]:
            self.compression.update({k: v for k, v in now.items() if not k.startswith("first_")})

    def record(self, ev: Evaluation) -> dict:
        """A history row of the current state (evaluated as ``ev``)."""
        state = self.state
        k = ev.geom.kappa_s
        if self._last_kappa is not None and state.time > self._last_t and len(self._last_kappa) == len(k):
            # the rms of the change: np.mean's sum and division without its checks (the same float)
            rms = math.sqrt(float(np.add.reduce((k - self._last_kappa) ** 2, axis=None)) / k.size)
            change = float(rms / abs(k[0]) / (state.time - self._last_t))
        else:
            change = None  # nothing to compare with (the first record): written empty
        self._last_kappa, self._last_t = k.copy(), state.time
        self.last_row_step = state.steps
        self.note_compression(ev, state.time)
        row = {"step": state.steps, "t": state.time, "dt": self.last_dt, "tip_z": state.tip_position,
               "tip_speed": float(ev.velocity.normal[0]), "shape_change": change,
               "growth_length": state.growth_length}
        if self.built.reference is not None:  # (the grid's arc lengths made only for it)
            row["error_vs_analytic"] = self.built.error_vs_analytic(state.s, k)
        self.history.append(row)
        return row

    def outline(self) -> None:
        """Record the outline now, when the scenario records outlines."""
        if self.outlines:
            self.snapshots.append(_snapshot(self.state))


@dataclass
class _Ending:
    """How the loop ended: status, reason, diagnosis (for a failure) and the last valid state as
    (evaluation, growth length, time)."""

    status: str = "completed"
    reason: str = ""
    diagnosis: Optional[dict] = None
    last_good: Optional[tuple] = None

    def failed(self, exc: Exception) -> None:
        """The run failed with ``exc`` (a NumericalInstability or a RuleFailure)."""
        self.status, self.reason = "failed", str(exc)
        if isinstance(exc, RuleFailure):
            self.diagnosis = {"what": str(exc), "rule": exc.rule, "where_s": None, "time": None, "step": None}
            plugin = exc.plugin
        else:
            self.diagnosis = {"what": exc.what, "where_s": exc.where, "time": exc.time, "step": exc.step}
            plugin = getattr(exc, "plugin", None)
        if plugin:
            self.diagnosis["plugin"] = plugin
        if getattr(exc, "scheme_limit", ""):
            self.diagnosis["scheme_limit"] = exc.scheme_limit
        from ..scenario.budget import BudgetExceeded

        if isinstance(exc, BudgetExceeded):
            self.diagnosis["budget"] = True


def _simulate(built: BuiltScenario, callbacks: tuple) -> RunResult:
    stepper = built.stepper
    state = stepper.state
    for cb in callbacks:
        cb.on_start(built)
    start = _time.perf_counter()
    rec = _Recorder(built)
    end = _Ending(reason=f"reached t_end = {_time_text(built.scenario.stop.t_end, built.scenario)}")
    if built.budget is not None:
        built.budget.start()  # (a run made again keeps what the first spent: build.rebuild_after_limit)
    try:
        _loop(built, callbacks, rec, end, start)
    except NumericalInstability as exc:
        end.failed(exc)
        again = scheme_after_limit(built.scenario) if exc.scheme_limit else ""
        if again:  # simulate runs it again: the progress display says so as this run ends
            end.reason += _again_text(again)
    except RuleFailure as exc:
        end.failed(exc)
        end.diagnosis.update(time=state.time, step=state.steps)
    except KeyboardInterrupt:
        end.status, end.reason = ("interrupted",
                                  f"interrupted by the user at t = {_time_text(state.time, built.scenario)}")
    final, final_s = _final(built, rec, end)
    snapshots = [snap for snap in rec.snapshots if np.all(np.isfinite(snap.r)) and np.all(np.isfinite(snap.z))]
    err = built.error_vs_analytic(final_s, final.geom.kappa_s) if final is not None else None
    evals = {k: f.evaluations for k, f in built.fields.items() if f is not None}
    result = RunResult(status=end.status, stop_reason=end.reason, state=state, final=final, history=rec.history,
                       snapshots=snapshots, wall_seconds=_time.perf_counter() - start, diagnosis=end.diagnosis,
                       error_vs_analytic=err, field_evaluations=evals, final_s=final_s,
                       compression=rec.compression)
    built.notes.extend(note for note in stepper.notes() if note not in built.notes)
    for cb in callbacks:
        cb.on_end(result)
    return result


def _loop(built: BuiltScenario, callbacks: tuple, rec: _Recorder, end: _Ending, start: float) -> None:
    """Step until t_end or a stopping rule (``end`` says which); raises what stops it otherwise."""
    sc, stepper = built.scenario, built.stepper
    state = stepper.state
    rules = build_rules(sc.stop.rules)
    t_end, every = sc.stop.t_end, sc.output.every
    switches = list(sc.growth_zone.switches)
    # An error-controlled scheme takes few, long steps: record (and ask the stopping rules) at
    # every one, or a rule could fire many steps late.
    hist_every = 1 if stepper.error_controlled else sc.output.history_every
    z0 = state.tip_position
    next_snapshot = every
    largest_dt = 0.0
    rec.record(stepper.evaluate())
    while state.time < t_end * (1 - 1e-12):
        if interrupt_noted():  # an interrupt that landed where Python could not raise it
            raise KeyboardInterrupt
        while switches and state.time >= switches[0][0] - 1e-12 * max(1.0, t_end):
            stepper.boundary = BOUNDARY[switches.pop(0)[1]]
        t_max = min(t_end, next_snapshot, switches[0][0] if switches else np.inf)
        before_length, before_time = state.growth_length, state.time
        report = stepper.step(t_max)
        _check_step(built, report, before_time)
        rec.last_dt = report.dt
        end.last_good = (report.evaluation, before_length, state.time - report.dt)
        largest_dt = _check_collapse(report, largest_dt, state)
        hit_snapshot = state.time >= next_snapshot * (1 - 1e-12)
        if state.steps % hist_every == 0 or hit_snapshot or state.time >= t_end * (1 - 1e-12):
            monitor = _monitor(built, rec, z0, start, bool(callbacks))
            for cb in callbacks:
                cb.on_record(monitor, rec.history[-1])
            fired = _ask_rules(rules, monitor)
            if fired:
                end.status, end.reason = "stopped", fired
                rec.outline()
                return
        if hit_snapshot:
            rec.outline()
            next_snapshot += every


def _check_step(built: BuiltScenario, report, before_time: float) -> None:
    """Raise NumericalInstability when the step did not advance the time, and BudgetExceeded when
    the run is over its budget."""
    state = built.stepper.state
    if not state.time > before_time:
        raise NumericalInstability(f"the time step ({report.dt:.3g}) no longer advances the time "
                                   f"{before_time:.17g} in double precision", state.time, None, state.steps)
    if built.budget is not None:
        built.budget.check(state)


def _check_collapse(report, largest_dt: float, state: CellState) -> float:
    """Raise NumericalInstability when a stability-limited step collapsed below COLLAPSE_RATIO of
    the largest so far (the state is blowing up); returns the largest."""
    if report.limited_by in ("diffusion", "displacement"):
        largest_dt = max(largest_dt, report.dt)
        if report.dt < COLLAPSE_RATIO * largest_dt:
            raise NumericalInstability(
                f"the time step collapsed to {report.dt:.3g} ({COLLAPSE_RATIO:g} of its largest value, "
                f"{report.limited_by} limit)", state.time, report.limiting_s, state.steps)
    return largest_dt


def _monitor(built: BuiltScenario, rec: _Recorder, z0: float, start: float, watched: bool) -> Monitor:
    """Record the current state and what the stopping rules and callbacks see of it."""
    stepper = built.stepper
    state = stepper.state
    ev = stepper.evaluate()
    row = rec.record(ev)
    return Monitor(time=state.time, steps=state.steps, wall_seconds=_time.perf_counter() - start,
                   tip_advance=state.tip_position - z0,
                   shape_change=row["shape_change"] if row["shape_change"] is not None else float("inf"),
                   error=row.get("error_vs_analytic"), pole_curvature=float(ev.geom.kappa_s[0]),
                   tip_speed=row["tip_speed"], state=state, scheme_metrics=stepper.metrics() if watched else {},
                   units=built.scenario.units)


def _final(built: BuiltScenario, rec: _Recorder, end: _Ending) -> tuple[Optional[Evaluation], np.ndarray]:
    """The final evaluation and its grid's arc length: the last state's (recorded once), or for a
    failed run the last valid state's, never the broken one."""
    stepper = built.stepper
    state = stepper.state
    final = None
    if end.status != "failed":
        try:
            final = stepper.evaluate()
            if rec.last_row_step != state.steps:
                rec.record(final)
        except NumericalInstability as exc:
            end.failed(exc)
    if end.status != "failed":
        if not rec.outlines or rec.snapshots[-1].time < state.time:
            rec.snapshots.append(_snapshot(state))
        return final, state.s
    if end.last_good is None:
        return None, state.s
    from ..scenario.budget import bounded_record

    final, length, t_good = end.last_good
    if not rec.snapshots or rec.snapshots[-1].time < t_good:  # a state is recorded once
        r, z = bounded_record(*join_outline(final.geom.r, final.geom.z, state.shank_r, state.shank_z),
                              len(final.geom.r))
        rec.snapshots.append(Snapshot(time=t_good, r=r, z=z, growth_points=len(final.geom.r)))
    rec.note_compression(final, t_good)
    if end.diagnosis is not None:
        end.diagnosis["last_good_time"] = t_good
        if rec.compression is not None:
            end.diagnosis["compression"] = rec.compression
    return final, np.linspace(0.0, length, len(final.geom.r))
