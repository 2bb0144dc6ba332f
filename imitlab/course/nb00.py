"""Notebook 00 (the tour) and 08: the learning cost of Table II."""

from __future__ import annotations

from ..imitator import Decision
from .feedback import Feedback, no, num, number, ok

__all__ = ["check_learning_cost", "check_total_cost"]


def check_learning_cost(answer, decisions) -> Feedback:
    """The learning cost of one motion: how many of its joints were learned (Table II).

    ``decisions`` is a column of Table II, e.g. ``["A", "A->B", "B", ...]``: a cell without
    an arrow was learned.
    """
    v, bad = number(answer, "the learning cost")
    if bad is not None:
        return bad
    n = len(decisions)
    learned = sum(Decision.parse(d).learned for d in decisions)
    if v == learned:
        return ok(f"{learned} of {n} joints were learned; the other {n - learned} reused a motion already known.")
    if v == n - learned:
        return no("that is the number of modified joints (the cells with an arrow). The cost counts "
                  "the joints learned anew.")
    if v == n:
        return no(f"that is every joint ({n}). Only the cells without an arrow (X->Y) were learned.")
    if v != int(v) or v < 0 or v > n:
        return no(f"a count of joints is a whole number from 0 to {n}, got {num(v)}.")
    return no(f"count the cells without an arrow in the column ({n} cells); a cell is a string, and "
              "'->' in cell tells whether it has one.")


def check_total_cost(answer, learning_cost: dict) -> Feedback:
    """The total learning cost of an order: the sum over its motions (Table II's last row)."""
    v, bad = number(answer, "the total")
    if bad is not None:
        return bad
    total = sum(learning_cost.values())
    everything = 17 * len(learning_cost)
    if v == total:
        return ok(f"{total} joints learned in all, against {everything} for learning everything.")
    if v == everything:
        return no("that is what learning every joint of every motion would cost; add the row of "
                  "learning costs instead.")
    if v == everything - total:
        return no("that counts the modified joints; the cost counts the learned ones.")
    if v == len(learning_cost):
        return no("that is the number of motions; add their costs (the dict's values).")
    return no("add the learning cost of every motion: the values of the dict, one per motion.")
