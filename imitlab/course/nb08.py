"""Notebook 08 (the experiment): eq. 16, and the table of the system's options."""

from __future__ import annotations

import numpy as np

from ..paper import FIG7_MAX_MODIFIED_DEG
from .feedback import Feedback, call_number, no, num, ok
from .mode import fast_mode
from .nb00 import check_learning_cost

__all__ = ["check_motion_error", "check_learning_cost", "variants_table", "VARIANT_COLUMNS"]


def check_motion_error(fn) -> Feedback:
    """``fn(instructed, imitative)`` -> err of eq. 16, the mean absolute difference (degrees)."""
    a = np.array([0.0, 10.0, 20.0, 10.0, 0.0])
    b = np.array([1.0, 8.0, 23.0, 10.0, -2.0])
    v, bad = call_number(fn, a, b, what="err")
    if bad is not None:
        return bad
    want = float(np.mean(np.abs(a - b)))
    if abs(v - want) < 1e-9:
        return ok(f"eq. 16: the mean of |pos − pos_imit| over the T frames ({num(want)}° here).")
    if abs(v - np.sum(np.abs(a - b))) < 1e-9:
        return no("that is the sum; eq. 16 divides by T_X.")
    if abs(v - np.mean(a - b)) < 1e-9 or abs(v - abs(np.mean(a - b))) < 1e-9:
        return no("take the absolute value of each difference first, or errors of opposite sign cancel out.")
    if abs(v - np.sqrt(np.mean((a - b) ** 2))) < 1e-9 or abs(v - np.mean((a - b) ** 2)) < 1e-9:
        return no("that squares the differences (an RMS or a mean square); eq. 16 is the mean absolute error.")
    if abs(v - np.max(np.abs(a - b))) < 1e-9:
        return no("that is the largest difference; eq. 16 averages over the frames.")
    return no("average |pos_t − pos_imit_t| over the frames.")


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
