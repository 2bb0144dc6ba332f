"""Notebook 05 (recognition): the rule after eq. 8, and the threshold's effect on the cost."""

from __future__ import annotations

from .feedback import Feedback, call, no, num, number, ok

__all__ = ["check_decision", "check_threshold_cost"]


def check_decision(fn) -> Feedback:
    """``fn(log_p, threshold)`` -> "learn" or "modify", the rule after eq. 8."""
    from ..config import ImitatorConfig
    from ..imitator import decide, judge

    def rule(lp, th):  # the paper's rule after eq. 8, written once in imitlab.imitator
        cfg = ImitatorConfig.paper(threshold=th)
        return "learn" if bool(decide(judge([lp], cfg)[2], cfg)) else "modify"

    cases = [(-250.0, -100.0), (-40.0, -100.0), (-100.0, -100.0), (-100.5, -100.0), (-30.0, -20.0),
             (float("-inf"), -100.0)]
    answers = {}
    for lp, th in cases:
        got, bad = call(fn, lp, th)
        if bad is not None:
            return bad
        answers[(lp, th)] = str(got).lower()
    wrong = [(lp, th) for lp, th in cases if answers[(lp, th)] != rule(lp, th)]
    if not wrong:
        return ok("below Th the joint is unfamiliar and learned; at or above it, a learned motion is modified.")
    if all(answers[c] not in ("learn", "modify") for c in cases):
        return no(f"return one of the two words 'learn' or 'modify', got {answers[cases[0]]!r}")
    if len(wrong) == len(cases):
        return no("every answer is the other way round: a log P below Th means unfamiliar.")
    if wrong == [(-100.0, -100.0)]:
        return no("at log P = Th exactly: is the joint familiar (log P ≥ Th) or not?")
    if wrong == [(float("-inf"), -100.0)]:
        return no("a joint with no learned motion has log P = −∞: can it be modified from anything?")
    lp, th = wrong[0]
    return no(f"log P = {num(lp)} with Th = {num(th)} gives {answers[(lp, th)]!r}: compare log P with Th, "
              "not with a fixed number.")


def check_threshold_cost(answer, cost_at, target: int) -> Feedback:
    """A threshold Th at which the total learning cost is at most ``target``.

    ``cost_at(th)`` gives the total cost at a threshold (from the notebook's precomputed pieces).
    """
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
