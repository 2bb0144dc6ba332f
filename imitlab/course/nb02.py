"""Notebook 02 (motions): duration and range of motion."""

from __future__ import annotations

import numpy as np

from .feedback import Feedback, no, num, number, ok

__all__ = ["check_duration", "check_range_of_motion"]


def check_duration(answer, motion) -> Feedback:
    """A motion's duration in seconds: last time minus first time."""
    v, bad = number(answer, "the duration")
    if bad is not None:
        return bad
    t = np.asarray(motion.t, float)
    d = float(t[-1] - t[0])
    if abs(v - d) < 1e-6:
        return ok(f"{d:.2f} s: {len(t)} frames, {len(t) - 1} intervals of {1000 * (t[1] - t[0]):.0f} ms.")
    if v == len(t):
        return no("that is the number of frames; the duration is in seconds (look at motion.t).")
    if abs(v - len(t) / motion.rate_hz) < 1e-6:
        return no("off by one frame: T frames span T − 1 intervals.")
    if abs(v - 1000 * d) < 1e-3:
        return no("that looks like milliseconds; motion.t is in seconds.")
    return no(f"the times are motion.t, in seconds; your {num(v)} s is not the span from the first to the last.")


def check_range_of_motion(answer, motion, joint: str) -> Feedback:
    """How far ``joint`` moves in ``motion``: maximum minus minimum angle, degrees."""
    v, bad = number(answer, "the range")
    if bad is not None:
        return bad
    q = np.asarray(motion.column(joint), float)
    r = float(q.max() - q.min())
    if abs(v - r) < 1e-6:
        return ok(f"{joint} sweeps {r:.1f}° in {motion.name}.")
    if abs(v - np.radians(r)) < 1e-6:
        return no("that is in radians; motions are in degrees.")
    if abs(v - q.max()) < 1e-6:
        return no("that is the largest angle; the range is largest minus smallest.")
    if abs(v - (q[-1] - q[0])) < 1e-6 or abs(v - abs(q[-1] - q[0])) < 1e-6:
        return no("that is the change from the first frame to the last; the joint moves in between.")
    return no("use motion.column(joint): how far apart are its smallest and its largest angle?")
