"""Median-of-repeats timing, shared by the benchmarks."""

import json
import os
import statistics
import time

#: The configuration the benchmarks run (fields of ImitatorConfig over the defaults), from the environment's
#: ``IMITLAB_BENCH_CONFIG`` (JSON): ``python -m benchmarks.compare`` sets it to time another commit's
#: configuration on this code.  Empty: the defaults.
CONFIG = json.loads(os.environ.get("IMITLAB_BENCH_CONFIG") or "{}")


def load() -> str:
    """The machine's load averages (1, 5, 15 min), as printed beside every figure."""
    return "load " + "/".join(f"{x:.1f}" for x in os.getloadavg())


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
    print(f"{line}   [{load()}]", flush=True)


def report_ratio(label: str, ratio: float, budget: float | None = None) -> None:
    """One line: a paired ratio, and against its budget when there is one."""
    line = f"{label:<58s} {ratio:9.2f} ×"
    if budget is not None:
        line += f"   (budget {budget:.2f}×: {'within' if ratio <= budget else 'OVER'})"
    print(f"{line}   [{load()}]", flush=True)
