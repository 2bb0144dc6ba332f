"""Notebook 04 (motion symbols): the left-to-right structure (Fig. 1) and the forward algorithm."""

from __future__ import annotations

import numpy as np

from .exercise import FLOAT, FLOAT_ARRAY, Exercise, checker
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
    name="left_to_right", kind=FLOAT_ARRAY, reference=_left_to_right, cases=_stays,
    show=lambda a: f"stay = {vec(a[0][:5], 3)[:-1]}{', …' if len(a[0]) > 5 else ''}) (N = {len(a[0]) + 1} states)",
    mistakes=dict(transposed=lambda s: _left_to_right(s).T,
                  never_leaves=lambda s: np.eye(len(s) + 1),
                  last_state=lambda s: np.diag(np.r_[s, s[-1:]]) + np.diag(1 - np.asarray(s), 1),
                  swapped=lambda s: np.diag(np.r_[1 - np.asarray(s), 1.0]) + np.diag(np.asarray(s), 1)))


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
    name="log_likelihood", kind=FLOAT, reference=_forward_log_p, cases=_models, atol=1e-6, rtol=1e-9,
    show=lambda a: f"N = {a[1].shape[0]} states, N_q = {a[2].shape[1]} elements, T = {len(a[3])} symbols",
    mistakes=dict(unscaled=_unscaled,
                  probability=lambda *a: float(np.exp(_forward_log_p(*a))),
                  viterbi=_viterbi_log_p,
                  transposed=lambda s, A, B, O: _forward_log_p(s, A.T, B, O),
                  start=lambda s, A, B, O: _forward_log_p(np.eye(len(s))[0], A, B, O)))

check_left_to_right = checker(LEFT_TO_RIGHT)
check_log_likelihood = checker(LOG_LIKELIHOOD)


