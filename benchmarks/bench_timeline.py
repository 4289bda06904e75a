"""On-demand benchmark: where the wall time of ``tipcli sweep`` (fig8-sweep) and of the shipped
fit goes, at 1 and 2 workers: a timeline per process.

Usage::

    python benchmarks/bench_timeline.py                    # both commands, 1 and 2 workers, 1 round
    python benchmarks/bench_timeline.py --command fit --rounds 2
    python benchmarks/bench_timeline.py --command sweep --workers 2 --events   # every event
    python benchmarks/bench_timeline.py --before /tmp/src    # and a source tree, interleaved

Each command runs as a fresh process (the installed console entry point) with a
``sitecustomize`` module of this script's on its ``PYTHONPATH``: every Python process of the
command (the command itself, the pool's forkserver and workers, the figure process) then writes
time stamps into one log: its interpreter's start (or its fork), the
imports done (the command line imported; the forkserver's preload), the beginning and end of
each member, each model run, the optimiser's stages, the fit's checks, gallery.png's and
fit.png's work, and its end with its CPU seconds. Nothing of tipcli is changed: the functions
are wrapped as their modules are imported.

It prints, per process relative to the command's start: its role, start, imports done, its
runs or members (start-end), its end and CPU seconds; then the phases of the command's own
process and how busy each process kept a core (CPU / lifetime). The load average (1 min)
before each command is printed beside it, and the parallel capacity before each round
(``_machine.parallel_capacity``): on a shared machine read the figures with them.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import adopt_orphans, cpu_model, parallel_capacity, run_timed  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FIT = ["fit", "scenarios/fit/cell.toml", "--data", "scenarios/fit/obs.csv", "--tip-speed",
       "scenarios/fit/speeds.csv", "--align", "none", "--free", "cell.radius=0.8:1.3", "--free",
       "wall.extensibility.width=0.2:1", "--free", "wall.flow_coupling=0.1:0.9"]
SWEEP = ["sweep", "scenarios/sweeps/fig8-sweep.toml"]

# The instrumentation: a sitecustomize module that every Python process of the command imports at
# its start. TARGETS: module -> (attribute path, label) of the functions wrapped after the module
# is executed (so that the names other modules import from it are the wrapped ones).
SITECUSTOMIZE = textwrap.dedent('''
    import functools, os, sys, time

    _LOG = os.environ.get("TIPCLI_TIMELINE_LOG")
    _fd = None

    def emit(event):
        global _fd
        if _LOG is None:
            return
        if _fd is None:
            _fd = os.open(_LOG, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        os.write(_fd, f"{time.time():.6f} {os.getpid()} {os.getppid()} {event}\\n".encode())

    def _cpu():
        t = os.times()
        return t.user + t.system

    if _LOG is not None:
        emit("python up " + " ".join(sys.argv)[:80])
        os.register_at_fork(after_in_child=lambda: emit("forked"))
        import atexit
        atexit.register(lambda: emit(f"exit cpu {_cpu():.3f}"))
        _real_exit = os._exit

        def _exit(code):
            emit(f"exit cpu {_cpu():.3f}")
            _real_exit(code)

        os._exit = _exit

        TARGETS = {
            "tipcli.cli": [("", "cli imported")],
            "tipcli.sweep.worker": [("run_member", "member"), ("preload", "preload")],
            "tipcli.sweep.execute": [("SweepExecutor.__enter__", "pool start"), ("run_tasks", "members phase"),
                                     ("SweepExecutor.close", "pool close")],
            "tipcli.sweep.command": [("run_sweep", "run_sweep"), ("_GalleryInBackground._work", "gallery thread"),
                                     ("_report", "report")],
            "tipcli.sweep.report": [("Gallery.prepare", "gallery prepare"), ("Gallery.finish", "gallery finish"),
                                    ("write_gallery", "gallery drawn at once")],
            "tipcli.scenario.load": [("load_scenario", "load_scenario")],
            "tipcli.fitting.problem": [("Problem.simulate", "run")],
            "tipcli.fitting.runs": [("run_in_worker", "worker run")],
            "tipcli.fitting.procedure": [("prepare", "prepare"), ("run_fit", "run_fit"), ("_checks", "checks"),
                                         ("_first_run", "first run"), ("_tracing", "tracing")],
            "tipcli.fitting.optimiser": [("solve", "stage")],
            "tipcli.fitting.profile": [("profile_intervals", "profiles")],
            "tipcli.fitting.report": [("write_fit", "write_fit")],
            "tipcli.fitting.figure": [("draw_problems", "fit.png"), ("_import_pyplot", "matplotlib import")],
        }

        def _wrap(f, label):
            @functools.wraps(f)
            def wrapper(*args, **kwargs):
                emit("B " + label)
                try:
                    return f(*args, **kwargs)
                finally:
                    emit("E " + label)
            return wrapper

        def _patch(module, items):
            for path, label in items:
                if not path:
                    emit(label)
                    continue
                owner, *rest = path.split(".")
                if rest:
                    cls = getattr(module, owner, None)
                    if cls is not None and hasattr(cls, rest[0]):
                        setattr(cls, rest[0], _wrap(getattr(cls, rest[0]), label))
                elif hasattr(module, owner):
                    setattr(module, owner, _wrap(getattr(module, owner), label))

        import importlib.abc

        class _Finder(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path, target=None):
                if name not in TARGETS:
                    return None
                for finder in sys.meta_path:
                    if finder is self or not hasattr(finder, "find_spec"):
                        continue
                    spec = finder.find_spec(name, path, target)
                    if spec is not None:
                        break
                else:
                    return None
                run = spec.loader.exec_module

                def exec_module(module, run=run, name=name):
                    run(module)
                    _patch(module, TARGETS[name])

                spec.loader.exec_module = exec_module
                return spec

        sys.meta_path.insert(0, _Finder())
''')


def tipcli_command() -> list[str]:
    script = Path(sys.executable).with_name("tipcli")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "from tipcli.launch import main; main()"]


def read_log(path: Path) -> dict:
    """pid -> {"ppid", "events": [(t, text)]}"""
    procs: dict = defaultdict(lambda: {"ppid": None, "events": []})
    for line in path.read_text().splitlines():
        t, pid, ppid, text = line.split(" ", 3)
        p = procs[int(pid)]
        p["ppid"] = int(ppid) if p["ppid"] is None else p["ppid"]
        p["events"].append((float(t), text))
    return procs


def roles(procs: dict, main: int) -> dict:
    out = {}
    for pid, p in procs.items():
        texts = [e for _, e in p["events"]]
        if pid == main:
            out[pid] = "command"
        elif any(e.startswith("B preload") for e in texts) and not any("member" in e or "worker run" in e
                                                                       for e in texts):
            out[pid] = "forkserver"
        elif any(e.startswith("B member") or e.startswith("B worker run") for e in texts):
            out[pid] = "worker"
        elif any("fit.png" in e or "matplotlib import" in e for e in texts):
            out[pid] = "figure process"
        elif "forked" in texts and procs.get(p["ppid"]) is not None and out.get(p["ppid"]) == "forkserver":
            out[pid] = "worker (idle)"
        else:
            out[pid] = "other (" + (texts[0].split(" ", 2)[-1][:40] if texts else "?") + ")"
    return out


def intervals(events: list, label: str) -> list[tuple]:
    """(begin, end) of every B/E pair of ``label`` (nested calls: the outermost)."""
    out, depth, begin = [], 0, None
    for t, e in events:
        if e == "B " + label:
            if depth == 0:
                begin = t
            depth += 1
        elif e == "E " + label and depth:
            depth -= 1
            if depth == 0:
                out.append((begin, t))
    return out


def first(events: list, text: str):
    return next((t for t, e in events if e == text or e.startswith(text)), None)


def report(procs: dict, main: int, wall: float, show_events: bool, t0: float) -> dict:
    """Print the timeline; returns figures of it (seconds from ``t0``, the command's start as this
    process saw it: /proc's creation times are in whole seconds since boot)."""
    role = roles(procs, main)
    order = sorted(procs, key=lambda p: procs[p]["events"][0][0])
    figures: dict = {"cpu": {}, "runs": {}}
    for pid in order:
        ev = procs[pid]["events"]
        start = first(ev, "forked") or first(ev, "python up")
        end = ev[-1][0]
        cpu = next((float(e.split()[-1]) for _, e in reversed(ev) if e.startswith("exit cpu")), None)
        up = first(ev, "cli imported") or first(ev, "E preload")
        life = end - start
        busy = f", {100 * cpu / life:.0f}% of a core over its life" if cpu is not None and life > 0 else ""
        print(f"  {role[pid]:>15} {pid}: start {start - t0:6.2f}"
              + (f", imports done {up - t0:6.2f}" if up else "")
              + f", end {end - t0:6.2f}, CPU {cpu if cpu is not None else float('nan'):.2f} s{busy}")
        figures["cpu"][f"{role[pid]} {pid}"] = cpu
        for label in ("member", "run", "worker run"):
            spans = intervals(ev, label)
            if label == "run" and role[pid] == "worker":
                continue  # inside its worker runs
            if spans:
                figures["runs"].setdefault(role[pid], []).extend(spans)
                text = ", ".join(f"{a - t0:.2f}-{b - t0:.2f}" for a, b in spans)
                print(f"{'':>20}{len(spans)} {label}{'s' * (len(spans) != 1)} ({sum(b - a for a, b in spans):.2f} s): "
                      + textwrap.shorten(text, 600, placeholder=" ..."))
        for label in ("pool start", "members phase", "gallery thread", "gallery prepare", "gallery finish",
                      "gallery drawn at once", "report", "prepare", "first run", "stage", "checks", "tracing",
                      "profiles", "write_fit", "fit.png", "matplotlib import", "preload", "pool close"):
            spans = intervals(ev, label)
            if spans:
                print(f"{'':>20}{label}: " + ", ".join(f"{a - t0:.2f}-{b - t0:.2f} ({b - a:.2f} s)" for a, b in spans))
                figures.setdefault(label, []).extend((a - t0, b - t0) for a, b in spans)
        if show_events:
            for t, e in ev:
                print(f"{'':>24}{t - t0:7.3f} {e}")
    print(f"  whole command: {wall:.2f} s ({procs[main]['events'][-1][0] - t0:.2f} s to its last event)")
    figures["wall"] = wall
    spans = sorted(span for spans in figures["runs"].values() for span in spans)
    if spans:
        begin, end = spans[0][0] - t0, max(b for _, b in spans) - t0
        busy = sum(b - a for a, b in spans)
        print(f"  critical path: {begin:.2f} s before the first member or run, {end - begin:.2f} s from it to the "
              f"last one's end ({busy:.2f} s of runs in all: {busy / max(end - begin, 1e-9):.2f} at once on "
              f"average), {wall - end:.2f} s after")
        others = sum(c for k, c in figures["cpu"].items() if c is not None and not k.startswith("command")
                     and not k.startswith("worker"))
        print(f"  CPU besides the command and its workers (forkserver, figure process, ...): {others:.2f} s")
        figures["phases"] = (begin, end - begin, wall - end)
    return figures


def one(command: list, workers: int, tmp: Path, show_events: bool, source: str = "") -> dict:
    site = tmp / "site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(SITECUSTOMIZE)
    log = tmp / f"timeline-{command[0]}-{workers}-{time.time_ns()}.log"
    env = {**os.environ, "TIPCLI_TIMELINE_LOG": str(log),
           "PYTHONPATH": os.pathsep.join([str(site)] + [p for p in [source, os.environ.get("PYTHONPATH")] if p])}
    args = tipcli_command() + command + ["--workers", str(workers), "--out", str(tmp / f"out-{command[0]}"),
                                         "--overwrite", "--progress", "none"]
    load = os.getloadavg()[0]
    t0 = time.time()
    wall, cpu, done = run_timed(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    procs = read_log(log)
    main = next(pid for pid, p in procs.items() if p["ppid"] == os.getpid())
    tree = f" ({source})" if source else ""
    print(f"{command[0]} --workers {workers}{tree}: {wall:.2f} s wall, {cpu:.2f} s CPU in all its processes "
          f"(load average {load:.2f} before, {os.getloadavg()[0]:.2f} after)")
    figures = report(procs, main, wall, show_events, t0)
    figures["load"] = load
    summary = tmp / f"out-{command[0]}" / "fit.json"
    if command[0] == "fit" and summary.exists():
        import json

        fitted = json.loads(summary.read_text())
        print(f"  fit.json: {fitted.get('runs')} runs, {fitted.get('critical_path_runs')} on the critical path "
              f"(each run one unit), {fitted.get('unused_runs')} made on speculation and not used")
    return figures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--command", choices=("fit", "sweep", "both"), default="both")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--events", action="store_true", help="print every event of every process")
    ap.add_argument("--before", default="", help="a source tree (git archive COMMIT | tar -x -C DIR) run "
                    "interleaved with this checkout, first on its PYTHONPATH")
    args = ap.parse_args()
    adopt_orphans()
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; the load average is printed beside each command")
    commands = {"fit": [FIT], "sweep": [SWEEP], "both": [SWEEP, FIT]}[args.command]
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            print(f"round {k + 1}: parallel capacity {parallel_capacity():.2f} (2 t_one / t_two of a CPU-bound "
                  "loop; 2.0: a second core was free for this session)")
            for command in commands:
                order = args.workers if k % 2 == 0 else list(reversed(args.workers))
                for w in order:
                    trees = ["", args.before] if args.before else [""]
                    for source in (trees if k % 2 == 0 else trees[::-1]):
                        one(command, w, Path(tmp), args.events, source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
