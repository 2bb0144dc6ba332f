"""Notebook 09 (the order of learning): how many orders, and the Pareto front of Table III's kind.

The front is :func:`imitlab.experiments.pareto_front`, with its tie rule: orders with the same cost
and the same error are one point of the front, and the first of them in the list stands for it.
"""

from __future__ import annotations

from math import factorial

import numpy as np

from .exercise import INDICES, INT, Exercise, Mistake, checker
from .feedback import num

__all__ = ["check_n_orders", "check_pareto", "N_ORDERS", "PARETO"]

N_ORDERS = Exercise(
    name="n_orders", what="the count", kind=INT, returns="the count",
    reference=lambda names: factorial(len(names)),
    cases=lambda rng: [(s,) for s in ("A", "AB", "ABDG", "ABCDEFG", "BDG", "ABCDEFGHIJ", "XY", "JKLMNOPQ")],
    show=lambda a: f"the motions {a[0]!r}",
    hint="An order lines every motion up once. Write out the orders of two motions, then of three, by hand: how "
         "does the count grow with each motion added?",
    passed="every motion once, in any order: the choices for each place multiply.",
    mistakes=(Mistake(lambda s: len(s) ** len(s), "that lets a motion come twice: each motion is learned once, so "
                      "each place after the first has one choice fewer."),
              Mistake(lambda s: len(s), "that is the number of motions; count the ways to line them up."),
              Mistake(lambda s: 2 ** len(s), "that counts subsets; an order lines up all the motions."),
              Mistake(lambda s: factorial(len(s) - 1), "one place short: every motion has a place in the order.")))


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
    name="pareto", what="the front", kind=INDICES, returns="the list of indices",
    reference=_front, cases=_fronts, accept=lambda args, got, want: got == want,
    show=lambda a: f"{len(a[0])} orders with costs {list(map(int, a[0][:6]))}{' …' if len(a[0]) > 6 else ''}"
                   f" and errors {[num(x) for x in a[1][:6]]}{' …' if len(a[1]) > 6 else ''}",
    hint="An order is on the front when no other order is at least as good in both cost and error and better in "
         "one; of orders tied in both, the front keeps the first. Compare each order with every other.",
    passed="the front: a lower cost only at the price of more error.",
    mistakes=(Mistake(_all_ties, "orders tied in both cost and error are one point of the front: keep only the "
                      "first of them in the list."),
              Mistake(_cost_sorted, "some of your orders are beaten by an order of the same cost and a lower error: "
                      "compare each order with every other, not only with those before it in cost."),
              Mistake(lambda c, e: list(range(len(c))), "that keeps every order: some are beaten by another that "
                      "is at least as good in both.")))

check_n_orders = checker(N_ORDERS)
check_pareto = checker(PARETO)
