"""Median-of-repeats timing, shared by the benchmarks."""

import statistics
import time


def median_time(fn, repeats: int = 7, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` runs, after ``warmup`` runs."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def report(label: str, seconds: float, budget: float | None = None) -> None:
    """One line: the figure in ms, and against its budget when there is one."""
    line = f"{label:<58s} {1000 * seconds:9.1f} ms"
    if budget is not None:
        verdict = "within" if seconds <= budget else "OVER"
        line += f"   (budget {1000 * budget:.0f} ms: {verdict}, {seconds / budget:.2f}×)"
    print(line, flush=True)
