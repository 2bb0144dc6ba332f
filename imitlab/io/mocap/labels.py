"""Exercise labels of the CMU calisthenics trials: one integer per 0.1 s, and their runs."""

from __future__ import annotations

import numpy as np

from .reading import err, read_lines

__all__ = ["LABEL_NAMES", "read_labels", "label_segments"]

#: The exercise labels of the CMU calisthenics trials (one integer per 0.1 s).
LABEL_NAMES = {1: "JumpJack", 2: "Jog", 3: "Squat", 4: "KneeRaise", 5: "ArmCircle", 6: "Twist", 7: "SideReach",
               8: "Box", 9: "UpDown", 10: "ToeTouchOneHand", 11: "SideBend", 12: "ToeTouchTwoHands"}


def read_labels(path, *, rate_hz: float = 10.0) -> np.ndarray:
    """Read an exercise-label file: whitespace-separated integers, one per 1 / ``rate_hz`` s."""
    path, lines = read_lines(path)
    out = []
    for ln, raw in enumerate(lines, start=1):
        for tok in raw.split():
            try:
                v = int(tok)
            except ValueError:
                raise err(f"label {tok!r} is not a whole number", path, ln) from None
            if v not in LABEL_NAMES:
                raise err(f"unknown label {v}; labels are {LABEL_NAMES}", path, ln)
            out.append(v)
    if not out:
        raise err("no labels", path, None)
    return np.array(out, dtype=int)


def label_segments(labels, *, rate_hz: float = 10.0) -> list[dict]:
    """Runs of equal labels: ``[{"name", "label", "t0", "t1", "duration"}, …]`` in seconds."""
    labels = np.asarray(labels)
    edges = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, edges]
    stops = np.r_[edges, len(labels)]
    return [{"name": LABEL_NAMES[int(labels[a])], "label": int(labels[a]), "t0": a / rate_hz, "t1": b / rate_hz,
             "duration": (b - a) / rate_hz} for a, b in zip(starts, stops, strict=True)]
