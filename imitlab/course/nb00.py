"""Notebook 00 (the tour) and 08: the learning cost of Table II, as functions of any table."""

from __future__ import annotations

from ..imitator import Decision
from .exercise import INT, Exercise, checker

__all__ = ["check_learning_cost", "check_total_cost", "LEARNING_COST", "TOTAL_COST"]

_NAMES = ("A", "B", "C", "D", "E", "F", "G", "JumpJack_13_29", "Squat_14_14", "Jog_14_14", "KneeRaise_13_29")


def _columns(rng):
    """Columns of Table II's kind: 1 to 30 cells, every share of learned cells (none, all), motion
    names of one letter and of many."""
    out = [(["A"],), (["A->B"],), (["B"] * 17,), (["A->B"] * 17,), (["JumpJack_13_29->JumpJack_14_14"] * 5,)]
    for _ in range(60):
        n = int(rng.integers(1, 31))
        share = rng.choice([0.0, 1.0, rng.uniform()])
        target = str(rng.choice(_NAMES))
        col = [target if rng.uniform() < share else f"{rng.choice(_NAMES)}->{target}" for _ in range(n)]
        out.append((col,))
    return out


def _learned(column):
    return sum(Decision.parse(d).learned for d in column)


LEARNING_COST = Exercise(
    name="learning_cost", kind=INT, reference=_learned, cases=_columns,
    show=lambda a: f"the column {a[0][:4]}{' …' if len(a[0]) > 4 else ''} ({len(a[0])} cells)",
    mistakes=dict(modified=lambda c: sum("->" in d for d in c),
                  every_cell=lambda c: len(c)))

TOTAL_COST = Exercise(
    name="total_cost", kind=INT, reference=lambda costs: sum(costs.values()),
    cases=lambda rng: [({"A": 17},), ({"A": 0, "B": 0},)] + [
        ({m: int(rng.integers(0, 18)) for m in _NAMES[:int(rng.integers(1, 8))]},) for _ in range(40)],
    show=lambda a: f"the costs {a[0]}",
    mistakes=dict(every_joint=lambda c: 17 * len(c),
                  modified=lambda c: 17 * len(c) - sum(c.values()),
                  motions=lambda c: len(c)))

check_learning_cost = checker(LEARNING_COST)
check_total_cost = checker(TOTAL_COST)
