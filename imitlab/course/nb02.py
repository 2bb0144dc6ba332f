"""Notebook 02 (motions): a motion's duration and a joint's range of motion, for any motion."""

from __future__ import annotations

import numpy as np

from .exercise import FLOAT, Exercise, checker
from .feedback import vec

__all__ = ["check_duration", "check_range_of_motion", "DURATION", "RANGE_OF_MOTION"]


def _times(rng):
    """Time stamps of motions: 2 to 600 frames at 10–200 Hz, starting at 0 or later (a clip cut from
    a longer recording)."""
    out = [(np.array([0.0, 0.02]),), (np.array([3.0, 3.5, 4.0]),), (np.arange(282) / 50.0,)]
    for _ in range(40):
        n, rate = int(rng.integers(2, 600)), float(rng.choice([10.0, 20.0, 50.0, 60.0, 120.0, 200.0]))
        start = float(rng.choice([0.0, rng.uniform(0.1, 30.0)]))
        out.append((start + np.arange(n) / rate,))
    return out


def _show_t(a) -> str:
    t = a[0]
    return f"t = {vec(t[:3], 4)[:-1]}, … {t[-1]:.4g}) ({len(t)} frames)"


DURATION = Exercise(
    name="duration", kind=FLOAT, reference=lambda t: float(t[-1] - t[0]), cases=_times, show=_show_t,
    mistakes=dict(frames=lambda t: float(len(t)),
                  off_by_one=lambda t: len(t) / ((len(t) - 1) / (t[-1] - t[0])),
                  last_stamp=lambda t: float(t[-1]),
                  milliseconds=lambda t: 1000.0 * (t[-1] - t[0])))


def _columns(rng):
    """A joint's angles: swings, a joint at rest, negative ranges, one spike, ends that differ."""
    out = [(np.zeros(5),), (np.array([-30.0, -10.0, -20.0]),), (np.array([5.0]),)]
    for _ in range(40):
        n = int(rng.integers(2, 400))
        t = np.linspace(0, 1, n)
        q = rng.uniform(-90, 90) + rng.uniform(0, 80) * np.sin(2 * np.pi * rng.uniform(0.3, 3) * t + rng.uniform(0, 6))
        if rng.uniform() < 0.3:
            q[int(rng.integers(n))] += rng.uniform(-60, 60)
        out.append((q,))
    return out


RANGE_OF_MOTION = Exercise(
    name="range_of_motion", kind=FLOAT, reference=lambda q: float(np.max(q) - np.min(q)), cases=_columns,
    show=lambda a: f"angles {vec(a[0][:4], 4)[:-1]}{', …' if len(a[0]) > 4 else ''}) ({len(a[0])} frames)",
    mistakes=dict(radians=lambda q: float(np.radians(np.max(q) - np.min(q))),
                  largest=lambda q: float(np.max(q)),
                  first_to_last=lambda q: float(q[-1] - q[0]),
                  first_to_last_size=lambda q: float(abs(q[-1] - q[0])),
                  absolute=lambda q: float(np.max(np.abs(q)) - np.min(np.abs(q)))))

check_duration = checker(DURATION)
check_range_of_motion = checker(RANGE_OF_MOTION)
