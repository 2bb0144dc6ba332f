"""Notebook 08 (the experiment): eq. 16, and the table of the system's options."""

from __future__ import annotations

import numpy as np

from ..paper import FIG7_MAX_MODIFIED_DEG
from .exercise import FLOAT, Exercise, checker
from .mode import fast_mode
from .nb00 import check_learning_cost

__all__ = ["check_motion_error", "check_learning_cost", "variants_table", "VARIANT_COLUMNS", "MOTION_ERROR"]


def _pairs(rng):
    """An instructed and an imitative trajectory: 1 to 500 frames, errors of both signs (they cancel in a
    plain mean), one large outlier (the RMS and the maximum differ from the mean of |·|)."""
    out = [(np.array([0.0, 10.0, 20.0, 10.0, 0.0]), np.array([1.0, 8.0, 23.0, 10.0, -2.0])),
           (np.array([5.0]), np.array([5.0])), (np.array([0.0, 0.0]), np.array([2.0, -2.0]))]
    for _ in range(30):
        n = int(rng.integers(1, 500))
        a = rng.uniform(-90, 90, n)
        b = a + rng.normal(0, rng.uniform(0.1, 10), n)
        if n > 3 and rng.uniform() < 0.5:
            b[int(rng.integers(n))] += rng.uniform(-60, 60)
        out.append((a, b))
    return out


MOTION_ERROR = Exercise(
    name="motion_error", kind=FLOAT, reference=lambda a, b: float(np.mean(np.abs(np.asarray(a) - np.asarray(b)))),
    cases=_pairs, show=lambda a: f"{len(a[0])} frames",
    mistakes=dict(sum=lambda a, b: float(np.sum(np.abs(a - b))),
                  signed=lambda a, b: float(np.mean(a - b)),
                  signed_total=lambda a, b: float(abs(np.mean(a - b))),
                  rms=lambda a, b: float(np.sqrt(np.mean((a - b) ** 2))),
                  mean_square=lambda a, b: float(np.mean((a - b) ** 2)),
                  largest=lambda a, b: float(np.max(np.abs(a - b)))))

check_motion_error = checker(MOTION_ERROR)


#: The variants table's columns: label → key of :func:`imitlab.experiments.variants`'s rows.
VARIANT_COLUMNS = {
    "variant": "variant",
    "total cost": "total_cost",
    "cells = paper (of 119)": "paper_agreement",
    "modified driving joints": "modified_driving",
    f"of them > {FIG7_MAX_MODIFIED_DEG:g}°": "modified_driving_over_4",
    "mean modified error (°)": "mean_modified_error_deg",
    "max modified error (°)": "max_modified_error_deg",
    "max learned error (°)": "max_learned_error_deg",
    "motions that stand (of 7)": "upright",
}


def variants_table(motions, *, fast: bool | None = None) -> list[dict]:
    """Table II under each option of :data:`imitlab.experiments.VARIANTS`, as rows with labelled
    columns (:data:`VARIANT_COLUMNS`) and numbers rounded for reading.

    In fast mode (``IMITLAB_FAST``) only the first three options run, without the physics check.
    """
    from ..experiments import VARIANTS, variants

    fast = fast_mode() if fast is None else fast
    names = list(VARIANTS)[:3] if fast else None
    rows = variants(motions, physics=not fast, names=names)
    out = []
    for r in rows:
        row = {}
        for label, key in VARIANT_COLUMNS.items():
            if key not in r:
                continue
            v = r[key]
            row[label] = f"{v:.2f}" if isinstance(v, float) else v
        out.append(row)
    return out
