"""The paper's published settings and numbers, written once (Okuzawa et al., §IV, Tables II–III, Fig. 7).

Everything that compares a result with the paper (the experiments' JSON, docs/results.md, the
notebooks' panels and plots) reads them from here.
"""

from __future__ import annotations

import itertools

__all__ = ["PAPER", "PAPER_DEFAULTS", "MOTIONS", "N_STATES", "N_LEVELS", "THRESHOLD", "TABLE2", "TABLE2_COST",
           "TABLE3", "FIG7_MAX_MODIFIED_DEG", "FIG7_MAX_LEARNED_DEG", "TABLE3_BEST_PATTERNS", "table2_grid",
           "paper_agreement"]

#: The seven instructed motions of Table I, in the order they were taught (§IV-A).
MOTIONS = "ABCDEFG"
#: The paper's stated experimental settings (§IV-A): N = 20, N_q = 10, Th_familiar = −100.
N_STATES = 20
N_LEVELS = 10
THRESHOLD = -100.0
PAPER_DEFAULTS = {"n_states": N_STATES, "n_levels": N_LEVELS, "threshold": THRESHOLD}

#: Table II as printed, one string per joint 1–17 (the paper's joint numbers = imitlab.JOINT_NAMES
#: order): the decision for motions A…G, "X" learned as X, "X->Y" Y made by modifying X.
_TABLE2_ROWS = [
    "A A->B A->C A->D A->E A->F A->G",
    "A B C B->D E F G",
    "A B C D B->E F B->G",
    "A B C B->D E F G",
    "A B C B->D E F G",
    "A B C D E B->F B->G",
    "A B C B->D E F G",
    "A A->B A->C D A->E A->F D->G",
    "A B A->C D A->E A->F A->G",
    "A B A->C A->D A->E A->F A->G",
    "A B A->C A->D A->E A->F A->G",
    "A A->B A->C D A->E A->F D->G",
    "A A->B A->C D A->E A->F D->G",
    "A B A->C D A->E A->F A->G",
    "A B A->C A->D A->E A->F A->G",
    "A B A->C A->D A->E A->F A->G",
    "A A->B A->C D A->E A->F D->G",
]
#: Table II: motion → the 17 decisions, in the form of ``experiments.table2()["table"]``.
TABLE2 = {m: [row.split()[k] for row in _TABLE2_ROWS] for k, m in enumerate(MOTIONS)}
#: Table II's learning cost row.
TABLE2_COST = {"A": 17, "B": 12, "C": 6, "D": 8, "E": 5, "F": 5, "G": 4}
#: Fig. 7: every modified driving joint is within this error (deg) ...
FIG7_MAX_MODIFIED_DEG = 4.0
#: ... and the largest error of a learned one is this (C3).
FIG7_MAX_LEARNED_DEG = 4.7
#: Table III: pattern → (order, cost, summed error); patterns are the 24 orders of A, B, D, G.
TABLE3 = {k + 1: ("".join(o), c, e) for k, (o, c, e) in enumerate(zip(
    itertools.permutations("ABDG"),
    [41, 43, 41, 41, 45, 43, 39, 41, 39, 39, 41, 41, 41, 41, 39, 39, 41, 41, 45, 43, 45, 45, 43, 43],
    [203.3, 193.0, 203.5, 203.5, 175.4, 193.2, 261.8, 251.5, 261.8, 261.8, 251.5, 251.5, 203.5, 203.5,
     262.0, 262.0, 203.5, 203.5, 175.4, 193.2, 175.4, 175.4, 193.2, 193.2], strict=True))}
#: The least-cost patterns of Table III, and the rules the paper draws from them (§IV-C).
TABLE3_BEST_PATTERNS = (7, 9, 10, 15, 16)
TABLE3_RULES = ("B before A", "B before G", "D before G")

#: Everything in one dict (kept for the results page and older callers).
PAPER = {
    **PAPER_DEFAULTS,
    "table2": TABLE2,
    "table2_cost": TABLE2_COST,
    "table2_total": sum(TABLE2_COST.values()),
    "fig7_max_modified_deg": FIG7_MAX_MODIFIED_DEG,
    "fig7_max_learned_deg": FIG7_MAX_LEARNED_DEG,
    "table3": TABLE3,
    "table3_cost_range": (min(c for _, c, _ in TABLE3.values()), max(c for _, c, _ in TABLE3.values())),
    "table3_best": [TABLE3[p][0] for p in TABLE3_BEST_PATTERNS],
    "table3_rules": TABLE3_RULES,
}


def table2_grid(order: str = MOTIONS) -> dict:
    """The paper's Table II for the motions in ``order`` (motion → 17 decisions)."""
    return {m: list(TABLE2[m]) for m in order}


def paper_agreement(table: dict, order: str = MOTIONS) -> int:
    """How many cells of ``table`` (motion → 17 notations) equal the paper's Table II, over ``order``."""
    return sum(a == b for m in order for a, b in zip(table[m], TABLE2[m], strict=True))
