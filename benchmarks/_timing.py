"""Timing helpers of the benchmarks.  They use nothing flagsim added recently, so that a
benchmark runs against an older checkout too (``run.py --against REV``)."""

from __future__ import annotations

import platform
import statistics
import time


def median_time(fn, repeats: int, min_time: float = 0.2) -> float:
    """Median over ``repeats`` of the seconds per call of ``fn``, each repeat calling it
    until ``min_time`` s have passed; one call first, uncounted (compiles, warms caches)."""
    fn()
    times = []
    for _ in range(repeats):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            el = time.perf_counter() - t0
            if el >= min_time:
                break
        times.append(el / n)
    return statistics.median(times)


def cpu_model() -> str:
    """The CPU's model name (machines change: quote it with every number)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
