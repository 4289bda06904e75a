"""The live display of a sweep: a rich panel on a terminal, plain lines elsewhere.

Both show members done, running and failed, the throughput (members per second of wall time,
counting the members run by this invocation) and the estimated time left.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Optional

from .design import format_value
from .worker import OK_STATUSES


@dataclass
class Counts:
    """Where the sweep stands: members in all, skipped (complete from before), done (completed or
    stopped), failed (failed or interrupted), cancelled (not run after a failure), running."""

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    cancelled: int = 0
    running: int = 0
    started: float = 0.0
    interrupted: bool = False
    invalid: int = 0  # members recorded as failed before the run (their values did not load)

    @property
    def finished(self) -> int:
        return self.done + self.failed + self.cancelled

    @property
    def left(self) -> int:
        return self.total - self.skipped - self.finished

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    @property
    def throughput(self) -> Optional[float]:
        """Members run per second of wall time since the members started."""
        ran = self.finished - self.invalid
        if ran <= 0 or self.elapsed <= 0:
            return None
        return ran / self.elapsed

    @property
    def eta(self) -> Optional[float]:
        """Seconds left at the current throughput."""
        rate = self.throughput
        return None if rate is None else self.left / rate


def _eta(counts: Counts) -> str:
    eta = counts.eta
    return "-" if eta is None else f"{eta:.0f} s"


def _rate(counts: Counts) -> str:
    rate = counts.throughput
    return "-" if rate is None else f"{rate:.3g}/s"


def end_line(counts: Counts) -> str:
    text = f"{counts.done} ok, {counts.failed} failed"
    if counts.cancelled:
        text += f", {counts.cancelled} cancelled"
    if counts.skipped:
        text += f", {counts.skipped} complete from before"
    return text + f" ({counts.elapsed:.1f} s)"


def member_label(parameters: dict) -> str:
    return " ".join(f"{k}={format_value(v)}" for k, v in parameters.items())


class PlainSweepProgress:
    """A line when the sweep starts, one per finished member, one every ``interval`` s, one at the end."""

    def __init__(self, stream=None, interval: float = 30.0):
        self.stream = stream or sys.stderr
        self.interval = interval
        self._last = 0.0

    def _print(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def start(self, counts: Counts, title: str, where: str) -> None:
        self._last = time.perf_counter()
        skipped = f", {counts.skipped} complete from before" if counts.skipped else ""
        self._print(f"tipcli: sweep {title}: {counts.total} members{skipped}, on {where}")

    def member_done(self, counts: Counts, member, record: dict) -> None:
        self._last = time.perf_counter()
        secs = record.get("elapsed")
        took = f" in {secs:.1f} s" if secs is not None else ""
        n = counts.skipped + counts.finished
        self._print(f"  [{n}/{counts.total}] {member.id} {member_label(member.parameters)}: {record['status']}"
                    f" ({record['stop_reason']}){took} | done {counts.done} running {counts.running} "
                    f"failed {counts.failed} | {_rate(counts)} eta {_eta(counts)}")

    def tick(self, counts: Counts) -> None:
        now = time.perf_counter()
        if now - self._last >= self.interval:
            self._last = now
            self._print(f"  ... done {counts.done} running {counts.running} failed {counts.failed} "
                        f"left {counts.left} | {_rate(counts)} eta {_eta(counts)}")

    def end(self, counts: Counts) -> None:
        self._print(f"tipcli: sweep {'interrupted' if counts.interrupted else 'finished'}: {end_line(counts)}")


class RichSweepProgress:
    """A live panel: a bar over the members, the counts, throughput and ETA, the last members."""

    RECENT = 5

    def __init__(self, console=None):
        from rich.console import Console

        self.console = console or Console(stderr=True)
        self.live = None
        self.recent: list[tuple[str, str, str, str]] = []

    def start(self, counts: Counts, title: str, where: str) -> None:
        from rich.live import Live
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.counts = counts
        self.progress = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), console=self.console)
        self.task = self.progress.add_task(f"sweep {title}", total=counts.total, completed=counts.skipped)
        self.where = where
        self.live = Live(self._render(), console=self.console, refresh_per_second=4, transient=False)
        self.live.start()

    def _render(self):
        from rich.console import Group
        from rich.table import Table

        c = self.counts
        stats = Table.grid(padding=(0, 2))
        for _ in range(6):
            stats.add_column()
        stats.add_row("[dim]done[/dim]", f"[green]{c.done}[/green]", "[dim]running[/dim]", f"{c.running}",
                      "[dim]failed[/dim]", f"[red]{c.failed}[/red]" if c.failed else "0")
        stats.add_row("[dim]throughput[/dim]", _rate(c), "[dim]time left[/dim]", _eta(c),
                      "[dim]from before[/dim]", str(c.skipped))
        parts = [self.progress, stats, f"[dim]on {self.where}[/dim]"]
        if self.recent:
            recent = Table(show_header=False, box=None, padding=(0, 1))
            for row in self.recent[-self.RECENT:]:
                recent.add_row(*row)
            parts.append(recent)
        return Group(*parts)

    def member_done(self, counts: Counts, member, record: dict) -> None:
        style = "green" if record["status"] in OK_STATUSES else "red"
        secs = record.get("elapsed")
        from rich.markup import escape

        self.recent.append((member.id, escape(member_label(member.parameters)), f"[{style}]{record['status']}[/]",
                            "" if secs is None else f"{secs:.1f} s"))
        self.progress.update(self.task, completed=counts.skipped + counts.finished)
        if self.live is not None:
            self.live.update(self._render())

    def tick(self, counts: Counts) -> None:
        if self.live is not None:
            self.live.update(self._render())

    def end(self, counts: Counts) -> None:
        if self.live is not None:
            self.live.update(self._render())
            self.live.stop()
            self.live = None
        style = "green" if not (counts.failed or counts.cancelled or counts.interrupted) else "red"
        word = "interrupted" if counts.interrupted else "finished"
        self.console.print(f"[{style}]sweep {word}[/]: {end_line(counts)}")


class NoSweepProgress:
    def start(self, counts, title, where): ...
    def member_done(self, counts, member, record): ...
    def tick(self, counts): ...
    def end(self, counts): ...


def make_sweep_progress(mode: str):
    """'auto' (rich on a terminal, plain otherwise), 'rich', 'plain' or 'none'."""
    if mode == "none":
        return NoSweepProgress()
    if mode == "auto":
        mode = "rich" if sys.stderr.isatty() else "plain"
    return RichSweepProgress() if mode == "rich" else PlainSweepProgress()
