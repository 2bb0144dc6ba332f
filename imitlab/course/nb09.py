"""Notebook 09 (the order of learning): how many orders, and the Pareto front of Table III's kind.

The front is :func:`imitlab.experiments.pareto_front`, with its tie rule: orders with the same cost
and the same error are one point of the front, and the first of them in the list stands for it.
"""

from __future__ import annotations

from math import factorial

import numpy as np

from .exercise import INDICES, INT, Exercise, checker
from .feedback import num

__all__ = ["check_n_orders", "check_pareto", "N_ORDERS", "PARETO"]

N_ORDERS = Exercise(
    name="n_orders", kind=INT, reference=lambda names: factorial(len(names)),
    cases=lambda rng: [(s,) for s in ("A", "AB", "ABDG", "ABCDEFG", "BDG", "ABCDEFGHIJ", "XY", "JKLMNOPQ")],
    show=lambda a: f"the motions {a[0]!r}",
    mistakes=dict(repeats=lambda s: len(s) ** len(s),
                  motions=lambda s: len(s),
                  subsets=lambda s: 2 ** len(s),
                  one_short=lambda s: factorial(len(s) - 1)))


def _fronts(rng):
    """(cost, error) of 1–60 orders: small integer costs (many orders share one), errors with exact
    ties (the same decisions give the same error), a point beaten only at equal cost, one order alone."""
    out = [(np.array([41, 43, 39, 45, 39, 41, 44, 43]), np.array([203.3, 193.0, 261.8, 175.4, 262.0, 251.5, 180.0,
                                                                  193.0])),
           (np.array([1, 1, 2]), np.array([5.0, 3.0, 1.0])), (np.array([3]), np.array([7.0])),
           (np.array([2, 2, 2]), np.array([4.0, 4.0, 4.0]))]
    for _ in range(40):
        n = int(rng.integers(1, 61))
        cost = rng.integers(30, 30 + int(rng.integers(1, 15)), n)
        pool = np.round(rng.uniform(100, 300, max(1, n // 2)), 1)
        out.append((cost, rng.choice(pool, n)))
    return out


def _front(cost, error):
    from ..experiments import pareto_front

    return sorted(int(i) for i in pareto_front(cost, error))


def _all_ties(cost, error):
    c, e = np.asarray(cost), np.asarray(error)
    return [i for i in range(len(c)) if not np.any((c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i])))]


def _cost_sorted(cost, error):
    """A stable sort by cost, keeping each order that improves the error seen so far at a new cost."""
    idx = np.argsort(cost, kind="stable")
    front, best = [], np.inf
    for i in idx:
        if error[i] < best:
            front.append(int(i))
            best = error[i]
    return front


PARETO = Exercise(
    name="pareto", kind=INDICES, reference=_front, cases=_fronts, accept=lambda args, got, want: got == want,
    show=lambda a: f"{len(a[0])} orders with costs {list(map(int, a[0][:6]))}{' …' if len(a[0]) > 6 else ''}"
                   f" and errors {[num(x) for x in a[1][:6]]}{' …' if len(a[1]) > 6 else ''}",
    mistakes=dict(ties=_all_ties,
                  same_cost=_cost_sorted,
                  everything=lambda c, e: list(range(len(c)))))

check_n_orders = checker(N_ORDERS)
check_pareto = checker(PARETO)
