"""``tipcli sweep``: plan the members, skip the complete ones, run the rest, report.

Layout of a sweep directory::

    DIR/sweep.json          the axes and every member's id, values and overrides
    DIR/summary.csv         one row per member (rewritten as members finish)
    DIR/gallery.png         final tips and curvature profiles side by side
    DIR/members/<id>/       one member: the same files as ``tipcli run``
"""
from __future__ import annotations

import importlib.util
import json
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from ..common.processes import interrupt_noted
from .design import Member, SweepDesign, SweepError, design_from_options, design_from_table, plan_members
from .worker import OK_STATUSES, empty_record, is_complete, read_member

SUMMARY_EVERY = 2.0  # s between rewrites of summary.csv while the sweep runs

EXIT_OK, EXIT_INVALID, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 130


@dataclass
class SweepOptions:
    """Everything ``tipcli sweep`` was asked for."""

    scenario: Path
    out: Optional[Path] = None
    grid: list = field(default_factory=list)
    zipped: list = field(default_factory=list)
    ranges: list = field(default_factory=list)
    samples: Optional[int] = None
    seed: Optional[int] = None
    sets: list = field(default_factory=list)
    workers: Optional[int] = None
    executor: str = "local"
    scheduler: Optional[str] = None
    resume: bool = False
    fail_fast: bool = False
    progress: str = "auto"
    overwrite: bool = False  # rerun every member into an existing sweep folder
    plots: Optional[bool] = None  # each member's PNGs; None: the [sweep] table's member_figures (false)
    gallery: bool = True
    plugins: list = field(default_factory=list)  # plugin files (.py), loaded here and in every worker


@dataclass
class SweepOutcome:
    """What a sweep did: its directory, members, their records and the exit code."""

    out_dir: Path
    members: list
    records: dict
    skipped: int
    exit_code: int
    run_seconds: float  # wall time of the members phase (s)
    run_cpu_seconds: float = 0.0  # CPU time of this process in the members phase (s)
    phases: dict = field(default_factory=dict)  # wall s: "pool start", "after the members" (table, gallery)


def _say(text: str) -> None:
    print(text, file=sys.stdout, flush=True)


def member_figures(opts: SweepOptions, scenario) -> bool:
    """Whether the members draw their PNGs: the option if given, else the [sweep] table's
    ``member_figures`` (default false: members write their tables, the sweep its gallery)."""
    if opts.plots is not None:
        return bool(opts.plots)
    return bool((scenario.sweep or {}).get("member_figures", False))


def sweep_design(opts: SweepOptions, scenario) -> SweepDesign:
    """The command-line axes if any are given, else the scenario's [sweep] table."""
    if opts.grid or opts.zipped or opts.ranges or opts.samples is not None:
        return design_from_options(opts.grid, opts.zipped, opts.ranges, opts.samples, opts.seed)
    if scenario.sweep:
        design = design_from_table(scenario.sweep, scenario.file)
        if opts.seed is not None:
            if opts.seed < 0:
                raise SweepError(f"--seed must not be negative, got {opts.seed}")
            design.seed = opts.seed
        return design
    raise SweepError(f"{scenario.file}: no sweep axes: give --grid, --zip or --random with --range, "
                     "or a [sweep] table in the scenario")


class _Lock:
    """An exclusive lock on DIR/.sweep.lock (released when the process ends, even when killed)."""

    def __init__(self, out_dir: Path):
        self.path = out_dir / ".sweep.lock"
        self.fh = None

    def __enter__(self):
        self.fh = self.path.open("a")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.close()
            raise SweepError(f"another sweep is writing to {self.path.parent}") from None
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            self.fh.close()


def _remove_staging(members_dir: Path) -> int:
    """Remove the staging directories of members killed while writing; returns how many."""
    n = 0
    for p in members_dir.iterdir():
        if p.name.startswith(".") and (p.name.endswith(".partial") or ".old-" in p.name) and p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
            n += 1
    return n


def _write_plan(path: Path, opts: SweepOptions, design: SweepDesign, members: list, provenance: dict) -> None:
    from .report import write_atomic

    plan = {"scenario": str(opts.scenario), "sets": list(opts.sets), "axes": design.describe(),
            "provenance": provenance,
            "members": [{"id": m.id, "parameters": m.parameters, "overrides": m.overrides,
                         **({"error": m.error} if m.error else {})} for m in members]}
    write_atomic(path, json.dumps(plan, indent=2, default=str) + "\n")


def reconcile(tasks: list, records: dict) -> None:
    """Give each member of ``tasks`` the status its own folder shows: a member that finished while
    the sweep was stopping says so in its summary.json; one with no record was not finished."""
    for t in tasks:
        if records.get(t.member.id, {}).get("status") in OK_STATUSES:
            continue
        own = read_member(t.out_dir)
        if own is not None and own["status"] in OK_STATUSES:
            records[t.member.id] = own
        elif t.member.id not in records:
            records[t.member.id] = empty_record("interrupted", "not finished: the sweep was interrupted")


class _GalleryInBackground:
    """gallery.png prepared in a thread while the members run (matplotlib's import, the figure,
    its axes and ticks) and drawn member by member as they finish (``report.Gallery``), so that
    after the last member only its lines, the scales and the file are left. The workers are up
    when it starts: nothing forks from this process any more."""

    def __init__(self, members: list, keys: list, members_dir: Path, title: str, records: dict):
        import queue
        import threading

        from .report import Gallery

        self.gallery = Gallery(members, keys, members_dir, title)
        self.inbox: "queue.Queue" = queue.Queue()
        self.failure: Optional[BaseException] = None
        for member_id, record in records.items():  # known before the run: resumed, or not loaded
            self.add(member_id, record)
        self.thread = threading.Thread(target=self._work, name="tipcli-gallery", daemon=True)
        self.thread.start()

    def _work(self) -> None:
        try:
            self.gallery.prepare(warm_up=True)
            while (item := self.inbox.get()) is not None:
                self.gallery.add(*item)
        except Exception as exc:  # said when the gallery is written
            self.failure = exc

    def add(self, member_id: str, record: dict) -> None:
        """A member finished: draw it when the thread gets to it."""
        self.inbox.put((member_id, dict(record)))

    def stop(self, wait: bool = True) -> None:
        """No more members: the thread ends once it has drawn those it was given (``wait``: for
        it; an interrupted sweep leaves it, a daemon, to end with the process)."""
        self.inbox.put(None)
        if wait:
            self.thread.join()

    def finish(self, path: Path, records: dict) -> Optional[Path]:
        """Wait for the thread, then write ``path`` (``Gallery.finish``); a failure in the thread
        is raised here."""
        self.stop()
        if self.failure is not None:
            raise self.failure
        return self.gallery.finish(path, records)


def _load_plugin_files(files: list) -> list[str]:
    """Load the ``--plugin`` files here (a broken one stops the sweep before it starts) and return
    their absolute paths, for the workers to load in turn."""
    from ..extensions.loader import PluginError, load_file

    paths = []
    for f in files:
        try:
            load_file(f)
        except PluginError as exc:
            raise SweepError(f"--plugin {f}: {exc}") from None
        paths.append(str(Path(f).resolve()))
    return paths


def run_sweep(opts: SweepOptions) -> SweepOutcome:
    """Run a sweep end to end (raises ScenarioError or SweepError for invalid input)."""
    from ..output.folders import OutputError, claim
    from ..extensions.provenance import provenance
    from ..scenario import load_scenario

    if opts.executor not in ("local", "dask"):
        raise SweepError(f"unknown executor '{opts.executor}' (known: local, dask)")
    if opts.executor == "local" and opts.scheduler:
        raise SweepError("--scheduler is for the dask executor: give --executor dask or leave --executor out")
    if opts.executor == "dask" and importlib.util.find_spec("distributed") is None:
        raise SweepError("the dask executor needs the optional package 'distributed': pip install 'tipcli[dask]' "
                         "(in a checkout: pip install '.[dask]')")
    if opts.workers is not None and opts.workers < 1:
        raise SweepError(f"--workers must be at least 1, got {opts.workers}")
    if opts.executor == "local":
        from .execute import start_local_workers_early

        start_local_workers_early(figures=bool(opts.plots))
    plugins = _load_plugin_files(opts.plugins)
    base = load_scenario(opts.scenario, opts.sets)
    design = sweep_design(opts, base)
    members, duplicates = plan_members(opts.scenario, design, opts.sets)
    keys = design.keys
    requested = Path(opts.out) if opts.out is not None else Path("runs") / f"{base.name}-sweep"
    try:  # --resume and --overwrite continue in an existing sweep folder; else a new numbered one
        folder = claim(requested, "sweep", overwrite=opts.resume or opts.overwrite)
    except OutputError as exc:
        raise SweepError(str(exc)) from None
    try:
        if opts.resume:
            _check_same_scenario(folder.path, opts.scenario)
        return _run_claimed(opts, folder, base, design, members, duplicates, keys, plugins, provenance)
    finally:
        folder.release()


def _check_same_scenario(out_dir: Path, scenario) -> None:
    """--resume carries on the sweep in ``out_dir``: SweepError where its sweep.json names a
    scenario file of another name (its members would sit beside this sweep's, and its summary be
    replaced). The name, not the path: the same file moved, or a shipped scenario from another
    installation, carries on."""
    try:
        before = json.loads((out_dir / "sweep.json").read_text(encoding="utf-8")).get("scenario")
    except (OSError, ValueError, AttributeError):  # a new folder, or no plan written yet
        return
    if before and Path(before).name != Path(scenario).name:
        raise SweepError(f"--resume carries on the sweep in {out_dir}, which sweeps {before}; this command sweeps "
                         f"{scenario}: give that scenario, or another --out for a new sweep")


def _run_claimed(opts, folder, base, design, members, duplicates, keys, plugins, provenance) -> "SweepOutcome":
    """The sweep in its claimed ``folder``: the plan, the members' records, the members run, the
    report; each stage a function below."""
    from .display import make_sweep_progress

    out_dir = folder.path
    for note in folder.notes:
        _say(f"note: {note}")
    members_dir = out_dir / "members"
    members_dir.mkdir(parents=True, exist_ok=True)
    seed = design.seed if design.samples else None
    record = provenance(dask=opts.executor == "dask", seed=seed)
    with _Lock(out_dir):
        folder.mark_open()
        _remove_staging(members_dir)
        _write_plan(out_dir / "sweep.json", opts, design, members, record)
        if duplicates:
            _say(f"note: {duplicates} member{'s' * (duplicates != 1)} resolved to the same values as an "
                 "earlier one and will not run twice")
        records, tasks, skipped = _first_records(opts, members, members_dir)
        counts, tasks = _first_counts(opts, members, tasks, records, skipped)
        tally = _Tally(out_dir / "summary.csv", members, records, keys, base, counts,
                       make_sweep_progress(opts.progress))
        tally.save(force=True)
        phases: dict = {}
        interrupted, run_seconds, run_cpu = _run_members(opts, base, tasks, tally, plugins, record, phases)
        after = time.perf_counter()
        reconcile(tasks, records)
        tally.save(force=True)
        bad = _report(opts, out_dir, members, records, keys, tasks, base, interrupted, tally.gallery)
        folder.mark_written("interrupted" if interrupted else ("failed" if bad else "completed"))
        phases["after the members"] = time.perf_counter() - after
    code = EXIT_INTERRUPTED if interrupted else (EXIT_FAILED if bad else EXIT_OK)
    return SweepOutcome(out_dir=out_dir, members=members, records=records, skipped=skipped, exit_code=code,
                        run_seconds=run_seconds, run_cpu_seconds=run_cpu, phases=phases)


def _first_records(opts: SweepOptions, members: list, members_dir: Path) -> tuple[dict, list, int]:
    """The records known before any member runs (a member whose values did not load: failed; with
    --resume, a complete member read back) and the tasks of the others: (records, tasks, skipped)."""
    from .execute import Task

    records: dict[str, dict] = {}
    tasks: list[Task] = []
    skipped = 0
    for m in members:
        if m.error:
            records[m.id] = empty_record("failed", m.error)
        elif opts.resume and is_complete(members_dir / m.id):
            records[m.id] = read_member(members_dir / m.id)
            skipped += 1
        else:
            tasks.append(Task(m, (members_dir / m.id).resolve()))
    if opts.resume:
        _say(f"resuming: {skipped} of {len(members)} members complete, {len(tasks)} to run")
    return records, tasks, skipped


def _first_counts(opts: SweepOptions, members: list, tasks: list, records: dict, skipped: int) -> tuple:
    """The counts before the run, and the tasks left to run: with --fail-fast, none once a
    member has failed to load (each is recorded as cancelled)."""
    from .display import Counts

    counts = Counts(total=len(members), skipped=skipped, started=time.perf_counter())
    counts.failed = counts.invalid = sum(1 for m in members if m.error)
    if opts.fail_fast and counts.failed:
        for t in tasks:
            records[t.member.id] = empty_record("cancelled", "not run: an earlier member failed (--fail-fast)")
        counts.cancelled, tasks = len(tasks), []
    return counts, tasks


class _Tally:
    """The members' records and counts as they finish: the progress display is told, and
    summary.csv rewritten (at most every SUMMARY_EVERY seconds unless forced)."""

    def __init__(self, path: Path, members: list, records: dict, keys: list, base, counts, display):
        self.path, self.members, self.records, self.keys, self.base = path, members, records, keys, base
        self.counts, self.display = counts, display
        self.last_write = 0.0
        self.gallery: Optional[_GalleryInBackground] = None  # told of each member as it finishes

    def save(self, force: bool = False) -> None:
        from ..output.columns import sweep_units
        from .report import write_summary_csv

        now = time.perf_counter()
        if force or now - self.last_write >= SUMMARY_EVERY:
            self.last_write = now
            write_summary_csv(self.path, self.members, self.records, self.keys, sweep_units(self.base))

    def on_done(self, member: Member, record: dict, running: int) -> None:
        counts = self.counts
        self.records[member.id] = record
        counts.running = running
        status = record["status"]
        if status in OK_STATUSES:
            counts.done += 1
        elif status == "cancelled":
            counts.cancelled += 1
        else:
            counts.failed += 1
        self.display.member_done(counts, member, record)
        if self.gallery is not None:
            self.gallery.add(member.id, record)
        self.save()

    def on_tick(self, running: int) -> None:
        self.counts.running = running
        self.display.tick(self.counts)


def _run_members(opts: SweepOptions, base, tasks: list, tally: _Tally, plugins: list,
                 record: dict, phases: Optional[dict] = None) -> tuple[bool, float, float]:
    """Run ``tasks`` on the sweep's executor (no more workers than tasks); returns (interrupted,
    wall seconds, CPU seconds of this process) of the members phase. ``phases`` is given the
    wall time the pool took to start ("pool start")."""
    from .execute import SweepExecutor, default_workers, run_tasks

    counts, display = tally.counts, tally.display
    interrupted = False
    run_seconds = run_cpu = 0.0
    # No more worker processes than members to run.
    workers = min(opts.workers or default_workers(), max(1, len(tasks)))
    figures = member_figures(opts, base)
    pool = SweepExecutor(opts.executor, workers, opts.scheduler, figures=figures)
    if not tasks:
        return interrupted, run_seconds, run_cpu
    asked = time.perf_counter()
    try:
        with pool:
            start = counts.started = time.perf_counter()  # the members phase starts once the pool is up
            if phases is not None:
                phases["pool start"] = start - asked
            cpu_start = time.process_time()
            if opts.gallery:
                tally.gallery = _GalleryInBackground(tally.members, tally.keys, tasks[0].out_dir.parent, base.name,
                                                     tally.records)
            display.start(counts, base.name, pool.description)
            try:
                run_tasks(pool, str(Path(opts.scenario).resolve()), tasks, figures, opts.fail_fast,
                          tally.on_done, tally.on_tick, plugins=plugins, provenance=record)
            except KeyboardInterrupt:
                interrupted = counts.interrupted = True
                pool.abort()
            finally:
                run_seconds, run_cpu = time.perf_counter() - start, time.process_time() - cpu_start
                counts.running = 0
                display.end(counts)
    except KeyboardInterrupt:  # while the pool started, or while it closed after the last member
        interrupted = counts.interrupted = True
        pool.abort()
    if interrupt_noted():  # also one that landed where Python could not raise it (a finaliser)
        interrupted = counts.interrupted = True
    return interrupted, run_seconds, run_cpu


def _report(opts: SweepOptions, out_dir: Path, members: list, records: dict, keys: list, tasks: list, base,
            interrupted: bool, gallery: Optional[_GalleryInBackground] = None) -> int:
    """The table of members, gallery.png (unless interrupted; ``gallery``: the one drawn while the
    members ran, else drawn now) and the closing lines; returns how many members are not ok."""
    from ..accuracy.ladder import MISS_FACTOR
    from ..output.columns import sweep_units
    from .report import print_table, write_gallery

    if interrupted:
        left = sum(1 for t in tasks if records[t.member.id]["status"] not in OK_STATUSES)
        if left:
            _say(f"interrupted: {len(tasks) - left} of {len(tasks)} members finished; {left} to run with --resume")
        else:
            _say(f"interrupted after the members: all {len(tasks)} finished; nothing is left to run")
    print_table(members, records, keys, units=sweep_units(base))  # the metrics' units in the headers
    if gallery is not None and interrupted:
        gallery.stop(wait=False)
    if opts.gallery and not interrupted:
        try:
            if gallery is not None:
                gallery.finish(out_dir / "gallery.png", records)
            else:
                write_gallery(out_dir / "gallery.png", members, records, keys, out_dir / "members", base.name)
        except Exception as exc:  # a figure problem must not hide the results
            _say(f"warning: gallery.png not written: {type(exc).__name__}: {exc}")
    bad = sum(1 for r in records.values() if r["status"] not in OK_STATUSES)
    _say(f"{len(members) - bad} of {len(members)} members ok" + (f", {bad} not" if bad else ""))
    missed = [r for r in records.values() if r["status"] in OK_STATUSES and (r.get("missed_by") or 0.0) > MISS_FACTOR]
    if missed:
        worst = max(r["missed_by"] for r in missed)
        _say(f"warning: {len(missed)} of {len(members)} members miss their stated accuracy by more than "
             f"{MISS_FACTOR:g}x (by up to {worst:.3g}x; each member's estimate is summary.csv's error_estimate and "
             "its summary.json's error_estimate, which says what would meet it)")
    compressed = [r for r in records.values() if r.get("compressed_from") is not None]
    if compressed:
        _say(f"warning: the wall of {len(compressed)} of {len(members)} members is in compression at some time "
             "(sigma_theta < 0, outside the membrane model; each member's summary.json's compression says where "
             "and when)")
    _say(f"results in {out_dir}")
    return bad
