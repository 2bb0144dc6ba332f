"""Notebook 04 (motion symbols): the left-to-right structure (Fig. 1) and the forward algorithm."""

from __future__ import annotations

import numpy as np

from .feedback import Feedback, array, call_float, no, num, ok, vec

__all__ = ["check_left_to_right", "check_log_likelihood"]


def check_left_to_right(A) -> Feedback:
    """A left-to-right transition matrix (Fig. 1): stay or move one state on; rows sum to 1."""
    A, bad = array(A, "A")
    if bad is not None:
        return bad
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 2:
        return no(f"A is square, N × N, got shape {A.shape}")
    if np.any(A < 0):
        return no("probabilities cannot be negative")
    i, j = np.indices(A.shape)
    if np.any(A[j == i - 1] > 0) and not np.any(A[j == i + 1] > 0):
        return no("your band is below the diagonal: a_ij is the move from S_i (row) to S_j (column), "
                  "and a left-to-right model moves to a higher state.")
    if np.allclose(A[:-1].sum(axis=1), 1.0) and not np.isclose(A[-1, -1], 1.0):
        return no("the last state S_N has nowhere to go: what must a_NN be?")
    if not np.allclose(A.sum(axis=1), 1.0):
        return no("each row is a distribution over the next state and sums to 1; "
                  f"your rows sum to {vec(A.sum(1), 3)}")
    if np.any(A[(j != i) & (j != i + 1)] > 0):
        bad = [(int(a), int(b)) for a, b in zip(*np.nonzero((A > 0) & (j != i) & (j != i + 1)), strict=False)]
        return no(f"a left-to-right HMM only stays (a_ii) or moves on by one (a_i,i+1); these are not: {bad[:4]}")
    return ok(f"{A.shape[0]} states, each staying or moving one state on, as in the paper's Fig. 1.")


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


def _model(T: int):
    rng = np.random.default_rng(1)
    N, K = 4, 5
    A = np.diag(np.full(N, 0.98)) + np.diag(np.full(N - 1, 0.02), 1)
    A[-1, -1] = 1.0
    B = rng.dirichlet(np.ones(K), N)
    O = np.sort(rng.integers(0, K, T))
    return np.eye(N)[0], A, B, O


def check_log_likelihood(fn) -> Feedback:
    """``fn(startprob, A, B, O)`` -> log P(O | λ) by the forward algorithm (summed over paths).

    Checked on a short O (T = 60) and on a long one (T = 800), whose P(O | λ) is far below the
    smallest double (about 1e-308): only a forward pass that rescales α gets it.
    """
    for T in (60, 800):
        start, A, B, O = _model(T)
        with np.errstate(all="ignore"):
            v, bad = call_float(fn, start, A, B, O, what="log P", returns="log_p")
        if bad is not None:
            return bad
        want = _forward_log_p(start, A, B, O)
        if abs(v - want) < 1e-6 * max(1.0, abs(want)):
            continue
        if T > 60 and not np.isfinite(v):
            return no(f"right for T = 60, but for T = {T} you return {num(v)}: α underflowed to 0, because P(O | λ) "
                      "is smaller than any double. Divide α by its sum c_t at every frame and add up log c_t.")
        if not np.isfinite(v):
            return no(f"for T = {T} you return {num(v)}: look for a log of 0 (a zero probability) or 0/0.")
        if v > 0 or (want > -700 and abs(v - np.exp(want)) < 1e-12):
            return no("return the logarithm of P (a negative number for a long O), not P itself.")
        vit = _viterbi_log_p(start, A, B, O)
        if abs(v - vit) < 1e-6 * max(1.0, abs(vit)):
            return no("that is the log-probability of the best single state path (Viterbi, a max); the forward "
                      "algorithm sums over every path.")
        return no(f"for T = {T}, log P should be near {want:.0f}, your {num(v, 6)} is not. Check the "
                  "start α_1 = π ⊙ B[:, o_1], the step α_t+1 = (α_t A) ⊙ B[:, o_t+1], and that every scale "
                  "enters the sum once.")
    return ok(f"log P(O | λ) = {want:.1f} for T = {T}: a sum over every state path, rescaled so it does not underflow.")
