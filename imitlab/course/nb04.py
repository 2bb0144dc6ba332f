"""Notebook 04 (motion symbols): the left-to-right structure (Fig. 1) and the forward algorithm."""

from __future__ import annotations

import numpy as np

from .exercise import FLOAT, FLOAT_ARRAY, Exercise, Mistake, checker
from .feedback import vec

__all__ = ["check_left_to_right", "check_log_likelihood", "LEFT_TO_RIGHT", "LOG_LIKELIHOOD"]


def _left_to_right(stay) -> np.ndarray:
    stay = np.asarray(stay, float)
    n = len(stay) + 1
    A = np.zeros((n, n))
    A[np.arange(n - 1), np.arange(n - 1)] = stay
    A[np.arange(n - 1), np.arange(1, n)] = 1.0 - stay
    A[-1, -1] = 1.0
    return A


def _stays(rng):
    """Stay probabilities of N − 1 states: equal (the notebook's 0.8) and unequal, N from 2 to 25,
    one state that never stays (0) and one that nearly always does."""
    out = [(np.full(4, 0.8),), (np.array([0.5]),), (np.array([0.0, 0.9, 0.99]),), (np.array([0.3, 0.7]),)]
    out += [(rng.uniform(0.01, 0.99, int(rng.integers(1, 25))),) for _ in range(30)]
    return out


LEFT_TO_RIGHT = Exercise(
    name="left_to_right", what="A", kind=FLOAT_ARRAY, returns="A",
    reference=_left_to_right, cases=_stays,
    show=lambda a: f"stay = {vec(a[0][:5], 3)[:-1]}{', …' if len(a[0]) > 5 else ''}) (N = {len(a[0]) + 1} states)",
    hint="Fig. 1: from each state the model either stays or moves one state on, nowhere else; each row is a "
         "probability distribution over the next state; and the last state has nowhere further to go.",
    passed="N states, each staying or moving one state on, as in the paper's Fig. 1; the last one absorbing.",
    mistakes=(Mistake(lambda s: _left_to_right(s).T, "your band is below the diagonal: a_ij is the move from S_i "
                      "(row) to S_j (column), and a left-to-right model moves to a higher state."),
              Mistake(lambda s: np.eye(len(s) + 1), "that model never leaves its first state: with probability "
                      "1 − a_ii it moves on."),
              Mistake(lambda s: np.diag(np.r_[s, s[-1:]]) + np.diag(1 - np.asarray(s), 1),
                      "the last state S_N has nowhere to go: what must a_NN be for its row to sum to 1?"),
              Mistake(lambda s: np.diag(np.r_[1 - np.asarray(s), 1.0]) + np.diag(np.asarray(s), 1),
                      "stay and move on are swapped: a_ii is the probability of staying in S_i.")))


def _forward_log_p(startprob, A, B, O) -> float:
    alpha = np.asarray(startprob, float) * B[:, O[0]]
    log_p = 0.0
    for o in O[1:]:
        c = alpha.sum()
        log_p += np.log(c)
        alpha = (alpha / c) @ A * B[:, o]
    return float(log_p + np.log(alpha.sum()))


def _viterbi_log_p(startprob, A, B, O) -> float:
    with np.errstate(divide="ignore"):
        lA, lB, d = np.log(A), np.log(B), np.log(np.asarray(startprob, float)) + np.log(B[:, O[0]])
    for o in O[1:]:
        d = np.max(d[:, None] + lA, axis=0) + lB[:, o]
    return float(d.max())


def _unscaled(startprob, A, B, O) -> float:
    alpha = np.asarray(startprob, float) * B[:, O[0]]
    for o in O[1:]:
        alpha = alpha @ A * B[:, o]
    with np.errstate(divide="ignore"):
        return float(np.log(alpha.sum()))


def _model(rng, T: int, start_in_first: bool = True):
    """A left-to-right λ of 2–8 states with unequal stays, 2–8 elements, and T symbols."""
    N, K = int(rng.integers(2, 9)), int(rng.integers(2, 9))
    A = _left_to_right(rng.uniform(0.5, 0.995, N - 1))
    B = rng.dirichlet(np.ones(K), N)
    O = np.sort(rng.integers(0, K, T)) if rng.uniform() < 0.5 else rng.integers(0, K, T)
    start = np.eye(N)[0] if start_in_first else rng.dirichlet(np.ones(N))
    return start, A, B, O


def _models(rng):
    """Short and long O (T = 1 to 1000; from about T = 400 on, P(O | λ) is below the smallest double,
    1e-308, and only a forward pass that rescales α gets it), starts in S_1 and spread."""
    out = []
    for T in (1, 2, 5, 60, 60, 200, 800, 1000):
        for first in (True, False):
            out.append(_model(rng, T, first))
    return out


LOG_LIKELIHOOD = Exercise(
    name="log_likelihood", what="log P", kind=FLOAT, returns="log_p",
    reference=_forward_log_p, cases=_models, atol=1e-6, rtol=1e-9,
    show=lambda a: f"N = {a[1].shape[0]} states, N_q = {a[2].shape[1]} elements, T = {len(a[3])} symbols",
    hint="Go through the forward algorithm of notebook 04's introduction step by step: the start (π and the "
         "first symbol), the step from one frame to the next (A, then the next symbol's emissions) and the end; "
         "every rescaling must enter log P once.",
    passed="log P(O | λ): a sum over every state path, rescaled at every frame so that it never underflows.",
    mistakes=(Mistake(_unscaled, "right for short O, but for long ones you return −inf or a wrong number: α "
                      "underflowed to 0, because P(O | λ) is smaller than any double. Rescale α at every frame "
                      "and keep track of the scales in log P."),
              Mistake(lambda *a: float(np.exp(_forward_log_p(*a))), "return the logarithm of P (a negative number "
                      "for a long O), not P itself."),
              Mistake(_viterbi_log_p, "that is the log-probability of the best single state path (Viterbi, a max); "
                      "the forward algorithm sums over every path."),
              Mistake(lambda s, A, B, O: _forward_log_p(s, A.T, B, O), "α moves through A the wrong way round: a_ij "
                      "is the move from S_i to S_j, so a left-to-right model only moves to higher states."),
              Mistake(lambda s, A, B, O: _forward_log_p(np.eye(len(s))[0], A, B, O), "the start: where the model "
                      "begins is π (startprob), which need not be S_1.")))

check_left_to_right = checker(LEFT_TO_RIGHT)
check_log_likelihood = checker(LOG_LIKELIHOOD)


