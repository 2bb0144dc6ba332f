"""Ties: the one place where imitlab decides between floats that may be equal.

Across machines the last bits of a float change: numpy sends ``log``, ``exp``, ``sin`` and ``cos``
to other code on a CPU with other vector units (AVX-512 or not), and OpenBLAS picks another kernel
for a matrix product.  Two quantities that are equal in exact arithmetic (a *structural* tie: two
Viterbi paths through equal transition probabilities, two learned motions with the same model, two
orders with the same summed error) then come out equal on one machine and a few units in the last
place apart on another.  A decision that compares them exactly can flip between machines.

So every such decision compares within a tolerance and breaks the tie by a stated rule:

==================================  ==========================  ======================================
decision                            tolerance                   rule among the tied
==================================  ==========================  ======================================
λ_recog, eq. 8 (``judge``)          :data:`LOG_P_TIE`           the motion learned first
the Viterbi path (``symbols``)      :data:`LOG_P_TIE`           stay in the state
the phase alignment (``modify``)    :data:`DEG_TIE`             the first candidate (the earliest)
Pareto front and order ranking      :data:`DEG_TIE` (summed)    the first order in the input
==================================  ==========================  ======================================

The threshold Th_familiar and the verification tolerance are not ties between two computed values
but a computed value against a constant; docs/developer.md ("Exact float decisions") measures how far
every decision of the experiments lies from them.

The tolerances lie far above what a change of machine does to these values (a log-likelihood is a
sum of a few hundred logarithms, each of which moves by a unit in the last place) and far below any
difference that a decision is meant to resolve; docs/developer.md gives the measured figures.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOG_P_TIE", "DEG_TIE", "first_max", "first_min", "tied_with", "rank_stable"]

#: Log-probabilities (natural log) closer than this are tied.
LOG_P_TIE = 1e-9
#: Angles and errors in degrees closer than this are tied.
DEG_TIE = 1e-9


def first_max(x, tol: float, axis: int = -1) -> np.ndarray:
    """Index of the first entry within ``tol`` of the maximum along ``axis`` (NaN counts as −inf).

    With ``tol = 0`` this is ``np.argmax``.  Where every entry is −inf, 0."""
    x = np.asarray(x, dtype=float)
    safe = np.where(np.isnan(x), -np.inf, x)
    top = np.max(safe, axis=axis, keepdims=True)
    return np.argmax(safe >= top - tol, axis=axis)


def first_min(x, tol: float, axis: int = -1) -> np.ndarray:
    """Index of the first entry within ``tol`` of the minimum along ``axis`` (NaN counts as +inf)."""
    return first_max(-np.asarray(x, dtype=float), tol, axis=axis)


def tied_with(x, best, tol: float) -> np.ndarray:
    """Where ``x`` is within ``tol`` below ``best`` or above it (``best`` broadcast against ``x``):
    the entries that :func:`first_max` treats as the maximum."""
    x = np.asarray(x, dtype=float)
    return np.where(np.isnan(x), -np.inf, x) >= np.asarray(best, dtype=float) - tol


def rank_stable(cost, error, tol: float = DEG_TIE) -> np.ndarray:
    """Indices that sort by ``cost`` (exact: integers), then by ``error``, where errors of one cost
    that chain within ``tol`` of each other are tied and keep their order in the input.

    A float sum's last digits do not reorder tied entries, and no grid is imposed on the errors (a
    rounding grid would split two tied values that straddle one of its lines)."""
    cost = np.asarray(cost)
    error = np.asarray(error, dtype=float)
    idx = np.lexsort((np.arange(len(error)), error, cost))  # by cost, error, then input order
    c, e = cost[idx], error[idx]
    new_group = np.ones(len(idx), dtype=bool)
    new_group[1:] = (c[1:] != c[:-1]) | (e[1:] - e[:-1] > tol)
    group = np.cumsum(new_group)
    return idx[np.lexsort((idx, group))]  # within a group of ties: input order
