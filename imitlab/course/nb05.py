"""Notebook 05 (recognition): the rule after eq. 8, and the threshold's effect on the cost."""

from __future__ import annotations

import numpy as np

from ..paper import THRESHOLD
from .exercise import STR, Exercise, checker
from .feedback import Feedback, no, num, number, ok

__all__ = ["check_decision", "check_threshold_cost", "threshold_target", "threshold_curves", "DECISION"]


def _rule(lp, th) -> str:
    """The system's own rule, written once in imitlab.imitator."""
    from ..config import ImitatorConfig
    from ..imitator import decide, judge

    cfg = ImitatorConfig.paper(threshold=th)  # the paper's rule, Th alone
    return "learn" if bool(decide(judge([lp], cfg)[2], cfg)) else "modify"


def _scores(rng):
    """(log P, Th): far below and above, exactly at Th (the edge), a hair either side of it, −∞ (no
    motion learned yet), thresholds other than the paper's, and log P in [−1300, 0]."""
    out = [(-250.0, -100.0), (-40.0, -100.0), (-100.0, -100.0), (-100.5, -100.0), (-99.5, -100.0),
           (-100.01, -100.0), (-99.99, -100.0), (-30.0, -20.0), (-25.0, -20.0), (float("-inf"), -100.0),
           (float("-inf"), -500.0), (0.0, -1.0)]
    for _ in range(60):
        th = float(-rng.choice([1.0, 5.0, 20.0, 100.0, 250.0, 600.0]) * rng.uniform(0.5, 2.0))
        lp = float(th + rng.choice([-1, 1]) * rng.uniform(0.01, 400)) if rng.uniform() < 0.7 else th
        out.append((min(lp, 0.0), th))
    return out


DECISION = Exercise(
    name="decision", kind=STR, reference=_rule, cases=_scores,
    show=lambda a: f"log P = {num(a[0])} and Th = {num(a[1])}",
    mistakes=dict(at_threshold=lambda lp, th: "learn" if lp <= th else "modify",
                  reversed=lambda lp, th: "modify" if lp < th else "learn",
                  ignores_threshold=lambda lp, th: "learn" if lp < -100 else "modify",
                  words=lambda lp, th: "Learn" if lp < th else "Modify"))

check_decision = checker(DECISION)


def threshold_target(cost_at) -> int:
    """The learning cost the threshold exercise asks for: what a threshold well below the paper's
    reaches, so that the paper's Th does not meet it and a looser one does."""
    return int(cost_at(2.5 * THRESHOLD))


def check_threshold_cost(answer, cost_at, target: int) -> Feedback:
    """A threshold Th at which the total learning cost is at most ``target``.

    ``cost_at(th)`` gives the total cost at a threshold (from the notebook's precomputed pieces).
    """
    if isinstance(answer, (bool, np.bool_, str)):
        return no(f"Th is a number (a log-likelihood), got {type(answer).__name__} {answer!r}")
    v, bad = number(answer, "Th")
    if bad is not None:
        return bad
    if v > 0:
        return no("Th is a log-likelihood, so it is negative (log P ≤ 0).")
    try:
        c = int(cost_at(v))
    except ValueError as exc:
        return no(str(exc))
    if c <= target:
        return ok(f"at Th = {num(v)} the robot learns {c} joints (≤ {target}).")
    return no(f"at Th = {num(v)} the total cost is {c} > {target}: which way must Th move for more joints to "
              "count as familiar?")


def threshold_curves(thresholds=(-400, -300, -200, -150, -120, -100, -80, -60, -40, -20)) -> dict:
    """The threshold curves of the paper's method and of imitlab's defaults
    (:func:`imitlab.experiments.natural_variants`, :func:`~imitlab.experiments.threshold_curve`), after
    learning A–G.  In fast mode, four of the natural variants and five random motions (the full set:
    ``python -m benchmarks natural``)."""
    from ..config import ImitatorConfig
    from ..experiments import NATURAL_VARIANTS, natural_variants, threshold_curve
    from .mode import fast_mode

    fast = fast_mode()
    pick = [v for v in NATURAL_VARIANTS if v[1] in ("rest_before", "cyclic_shift", "uneven_tempo", "tempo_amplitude")]
    variants = pick[::3] if fast else NATURAL_VARIANTS
    out = {}
    for name, cfg in (("the paper's method", ImitatorConfig.paper()), ("imitlab's defaults", ImitatorConfig())):
        rep = natural_variants(config=cfg, variants=variants, n_random=5 if fast else 20, leave_one_out=False)
        out[name] = threshold_curve(rep, thresholds)
    return out
