"""Notebook 09 (the learning order): counting orders, and the Pareto front of Table III's kind.

The front is :func:`imitlab.experiments.pareto_front`, with its tie rule: orders with the same cost
and the same error are one point of the front, and the first of them in the list stands for it.
"""

from __future__ import annotations

from math import factorial

import numpy as np

from .feedback import Feedback, call, no, num, number, ok

__all__ = ["check_n_orders", "check_pareto", "PARETO_COST", "PARETO_ERROR"]

#: The check's data: eight orders' (cost, error) with two tied orders (1 and 7) and one point (4)
#: that another (2) beats only on error, at equal cost.
PARETO_COST = np.array([41, 43, 39, 45, 39, 41, 44, 43])
PARETO_ERROR = np.array([203.3, 193.0, 261.8, 175.4, 262.0, 251.5, 180.0, 193.0])


def check_n_orders(answer, names: str) -> Feedback:
    """The number of learning orders of the motions ``names``: n!."""
    v, bad = number(answer, "the count")
    if bad is not None:
        return bad
    n = len(names)
    if v == factorial(n):
        return ok(f"{n}! = {factorial(n)} orders of {names}.")
    if v == n ** n:
        return no("that lets a motion come twice: each motion is learned once, so the second has one choice fewer.")
    if v == n:
        return no("that is the number of motions; count the ways to line them up.")
    if v == 2 ** n:
        return no("that counts subsets; an order lines up all the motions.")
    return no(f"the first motion can be any of {n}, the second any of the {n - 1} left, …")


def check_pareto(fn) -> Feedback:
    """``fn(cost, error)`` -> indices of the orders on the Pareto front, as
    :func:`imitlab.experiments.pareto_front` (one order per tied point, the first)."""
    from ..experiments import pareto_front

    cost, error = PARETO_COST.copy(), PARETO_ERROR.copy()
    got, bad = call(fn, cost, error, returns="the list of indices")
    if bad is not None:
        return bad
    try:
        got = sorted(int(i) for i in np.asarray(got).ravel())
    except (TypeError, ValueError):
        return no("return the indices of the orders (whole numbers), not their costs or errors")
    want = sorted(int(i) for i in pareto_front(cost, error))
    if got == want:
        return ok(f"the front is orders {want}: lower cost only at the price of more error.")
    missing = sorted(set(want) - set(got))
    extra = sorted(set(got) - set(want))
    tied = [i for i in extra if any(cost[i] == cost[k] and error[i] == error[k] and k < i for k in range(len(cost)))]
    beaten = [i for i in extra if i not in tied]
    if beaten:
        i = beaten[0]
        return no(f"order {i} (cost {num(cost[i])}, error {num(error[i])}) is beaten: another order is at least as "
                  "good in both and better in one. Compare it with every other order.")
    if tied:
        i = tied[0]
        return no(f"order {i} ties with an earlier order at cost {num(cost[i])}, error {num(error[i])}: "
                  "the front keeps one order per point, the first in the list.")
    i = missing[0]
    return no(f"order {i} (cost {num(cost[i])}, error {num(error[i])}) is missing: no other order is as cheap "
              "and as accurate.")
