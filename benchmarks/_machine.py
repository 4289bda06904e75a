"""What machine a benchmark ran on (shared by the benchmark scripts)."""
from __future__ import annotations

import platform
import subprocess
import sys
import time


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (Linux), else what platform reports."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


SPIN = "x = 0\nfor i in range(4_000_000):\n    x += i * i\n"  # a CPU-bound loop of about a second


def parallel_capacity() -> float:
    """2 t_one / t_two of a CPU-bound loop: one process alone, then two at once (2.0: a second
    core was free; 1.0: the two shared one core's worth of CPU)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", SPIN], check=True)
    one = time.perf_counter() - start
    start = time.perf_counter()
    both = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(2)]
    for p in both:
        p.wait()
    return 2.0 * one / (time.perf_counter() - start)


_PR_SET_CHILD_SUBREAPER = 36


def adopt_orphans() -> bool:
    """Linux: make this process the reaper of its descendants' orphans (a pool's forkserver, its
    workers), so that ``run_timed`` can wait for them and count their CPU time. False where the
    kernel does not offer it (then only the processes a command waits for are counted)."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _children_cpu() -> float:
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_timed(args: list, **kwargs) -> tuple[float, float, subprocess.CompletedProcess]:
    """Run the command ``args`` (``subprocess.run`` keywords), then wait for the processes it
    left (with ``adopt_orphans``: its pool's workers and forkserver); returns (wall seconds until
    the command ended, CPU seconds of the command and every process it started, the completed
    process)."""
    import os

    cpu = _children_cpu()
    start = time.perf_counter()
    done = subprocess.run(args, check=True, **kwargs)
    wall = time.perf_counter() - start
    while True:  # the orphans adopted end with the command (they die with their parent)
        try:
            os.wait()
        except ChildProcessError:
            break
    return wall, _children_cpu() - cpu, done


def stepped(stepper, t_end: float) -> float:
    """Step ``stepper`` to ``t_end``; the CPU seconds of the stepping (``time.process_time``)."""
    start = time.process_time()
    while stepper.state.time < t_end * (1 - 1e-12):
        stepper.step(t_end)
    return time.process_time() - start
