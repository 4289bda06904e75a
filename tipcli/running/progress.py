"""Progress reporting for runs: a live rich display on a terminal, plain lines elsewhere.

What a run shows by default is what its user follows: the simulated time with its unit, the tip
speed, how fast the shape still changes, the error against an analytic reference where there is
one, and the wall time left. The solver's own work (step number, step size, right-hand-side
evaluations, Jacobians, the coefficient tail of the spectral scheme) is shown with ``verbose``
(``tipcli run --verbose``)."""
from __future__ import annotations

import sys
import time
from typing import Optional


ETA_MIN_SECONDS = 2.0  # no estimate of the time left before this much wall time ...
ETA_MIN_FRACTION = 0.02  # ... and this fraction of t_end have passed


class Eta:
    """Wall time left, from the rate at which simulated time advances, smoothed.

    The first steps of a run are not typical (a transient, the start-up of an adaptive step), so
    there is no estimate until ETA_MIN_SECONDS of wall time and ETA_MIN_FRACTION of t_end have
    passed; after that the rate is an exponential average over the recent records.
    """

    def __init__(self, t_end: float, smoothing: float = 0.3):
        self.t_end = t_end
        self.smoothing = smoothing
        self.rate: Optional[float] = None  # simulated time per wall second
        self._last: Optional[tuple[float, float]] = None

    def update(self, wall: float, t: float) -> Optional[float]:
        if self._last is not None and wall > self._last[0] and t > self._last[1]:
            rate = (t - self._last[1]) / (wall - self._last[0])
            self.rate = rate if self.rate is None else (1 - self.smoothing) * self.rate + self.smoothing * rate
        if self._last is None or wall > self._last[0]:
            self._last = (wall, t)
        if self.rate is None or wall < ETA_MIN_SECONDS or t < ETA_MIN_FRACTION * self.t_end:
            return None
        return max(self.t_end - t, 0.0) / self.rate


def _fmt(v, spec=".3g") -> str:
    return "-" if v is None else format(v, spec)


def _units(sc) -> tuple[str, str]:
    """' min' and ' um/min' after times and speeds of a physical scenario; '' otherwise."""
    if not sc.physical:
        return "", ""
    return f" {sc.unit('time')}", f" {sc.unit('speed')}"


def _per_time(sc) -> str:
    """The unit of a rate of shape change: '/min', or '' in a nondimensional scenario."""
    return f"/{sc.unit('time')}" if sc.physical else ""


def _begin(progress, built):
    """Set on ``progress`` (either display) what a run's lines need: t_end, the units of times,
    speeds and rates, and the estimator of the time left. Returns the run's scenario."""
    sc = built.scenario
    progress.t_end = sc.stop.t_end
    progress.time_unit, progress.speed_unit = _units(sc)
    progress.per_time = _per_time(sc)
    progress.eta = Eta(progress.t_end)
    return sc


def wall_time_text(seconds: Optional[float]) -> str:
    """Wall time left as a person says it: '-' (no estimate yet), '40 s', '12 min', '2.5 h'."""
    if seconds is None:
        return "-"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class PlainProgress:
    """One line per ``interval`` seconds of wall time (and at the start and the end):
    ``t=1.2/40 min (3.0%) tip_speed=1.01 um/min shape_change=0.012/min left=35 s``; with
    ``verbose`` also the step, its size and the scheme's own metrics."""

    def __init__(self, stream=None, interval: float = 2.0, verbose: bool = False):
        self.stream = stream or sys.stderr
        self.interval = interval
        self.verbose = verbose
        self._last = -1e9
        self._start = 0.0

    def on_start(self, built):
        sc = _begin(self, built)
        self._start = time.perf_counter()
        print(f"tipcli: running {sc.name} ({sc.numerics.scheme}, {sc.numerics.points} points) to t = {self.t_end:g}"
              f"{self.time_unit}", file=self.stream, flush=True)

    def on_record(self, m, row):
        now = time.perf_counter()
        if now - self._last < self.interval:
            return
        self._last = now
        err = f" error={_fmt(m.error)}" if m.error is not None else ""
        change = "-" if row.get("shape_change") is None else f"{_fmt(m.shape_change)}{self.per_time}"
        eta = self.eta.update(m.wall_seconds, m.time)
        solver = ""
        if self.verbose:  # the solver's own work
            solver = f" step={m.steps} dt={row['dt']:.3g}{self.time_unit}" + "".join(
                f" {k.replace(' ', '_')}={_fmt(v)}" for k, v in m.scheme_metrics.items())
        print(f"  t={m.time:.4g}/{self.t_end:g}{self.time_unit} ({100 * m.time / self.t_end:5.1f}%) "
              f"tip_speed={row['tip_speed']:.4g}{self.speed_unit} shape_change={change}{err} "
              f"left={wall_time_text(eta)}{solver}", file=self.stream, flush=True)

    def on_end(self, result):
        print(f"tipcli: {result.status}: {result.stop_reason} ({result.state.steps} steps, "
              f"{result.wall_seconds:.1f} s)", file=self.stream, flush=True)


class RichProgress:
    """A live panel: progress bar towards t_end and the run's convergence metrics."""

    def __init__(self, console=None, verbose: bool = False):
        from rich.console import Console

        self.console = console or Console(stderr=True)
        self.live = None
        self.verbose = verbose

    def on_start(self, built):
        from rich.live import Live
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        sc = _begin(self, built)
        self.title = f"{sc.name} ({sc.numerics.scheme}, {sc.numerics.points} points)"
        self.progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                 TextColumn("{task.percentage:>5.1f}%"), TimeElapsedColumn(), console=self.console)
        self.task = self.progress.add_task(self.title, total=self.t_end)
        self.metrics = {}
        self.live = Live(self._render(), console=self.console, refresh_per_second=8, transient=False)
        self.live.start()
        self._last = 0.0

    def _render(self):
        from rich.console import Group
        from rich.table import Table

        table = Table.grid(padding=(0, 2))
        for _ in range(4):
            table.add_column()
        items = list(self.metrics.items())
        for i in range(0, len(items), 2):
            pair = items[i:i + 2]
            cells = []
            for k, v in pair:
                cells += [f"[dim]{k}[/dim]", v]
            table.add_row(*cells)
        return Group(self.progress, table)

    def on_record(self, m, row):
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        self.progress.update(self.task, completed=min(m.time, self.t_end))
        eta = self.eta.update(m.wall_seconds, m.time)
        change = "-" if row.get("shape_change") is None else f"{_fmt(m.shape_change)}{self.per_time}"
        self.metrics = {
            "time": f"{m.time:.4g} / {self.t_end:g}{self.time_unit}", "step": str(m.steps),
            "dt": f"{row['dt']:.3g}{self.time_unit}", "tip speed": f"{row['tip_speed']:.4g}{self.speed_unit}",
            "shape change": change, "error vs analytic": _fmt(m.error),
            "wall time left": "-" if eta is None else f"~{wall_time_text(eta)}",
        }
        if self.verbose:  # the solver's own work
            self.metrics.update((k, _fmt(v)) for k, v in m.scheme_metrics.items())
        self.live.update(self._render())

    def on_end(self, result):
        if self.live is not None:
            self.progress.update(self.task, completed=min(result.state.time, self.t_end))
            if self.metrics:  # the last frame shows where the run ended, not its last record
                self.metrics["time"] = f"{result.state.time:.4g} / {self.t_end:g}{self.time_unit}"
                self.metrics["step"] = str(result.state.steps)
            self.live.update(self._render())
            self.live.stop()
        style = {"completed": "green", "stopped": "green", "interrupted": "yellow", "failed": "red"}[result.status]
        self.console.print(f"[{style}]{result.status}[/]: {result.stop_reason} "
                           f"({result.state.steps} steps, {result.wall_seconds:.1f} s)")


def make_progress(mode: str, verbose: bool = False):
    """'auto' (rich on a terminal, plain otherwise), 'rich', 'plain' or 'none'; ``verbose``: also
    the solver's own work."""
    if mode == "none":
        return None
    if mode == "auto":
        mode = "rich" if sys.stderr.isatty() else "plain"
    return RichProgress(verbose=verbose) if mode == "rich" else PlainProgress(verbose=verbose)
