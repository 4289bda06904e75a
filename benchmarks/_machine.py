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
