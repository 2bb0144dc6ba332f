"""How the tests compare imitlab with another library or with numbers computed on another machine.

Across machines numpy's vector units (AVX-512 or not) and OpenBLAS's kernels change the last bits of
``exp``, ``log``, ``sin``, ``cos`` and matrix products.  So a comparison with scipy, hmmlearn or
pydmps, or with a number stored in the repository, is within a stated tolerance: units in the last
place (:func:`assert_ulp`) or a relative error.  Decisions (states, costs, choices) are integers and
equal exactly (:func:`assert_same_decisions`, which refuses floats).  Comparisons of imitlab with
itself on one machine (a batch against one at a time, a cache against a fresh computation) may stay
exact (``np.array_equal``).
"""

import numpy as np

#: Units in the last place that another library's transcendental functions may differ by.
MAX_ULP = 8


def assert_ulp(actual, desired, maxulp: int = MAX_ULP):
    """``actual`` and ``desired`` agree within ``maxulp`` units in the last place (infinities and
    zeros exactly)."""
    a, d = np.asarray(actual, dtype=float), np.asarray(desired, dtype=float)
    assert a.shape == d.shape, (a.shape, d.shape)
    fin = np.isfinite(d)
    assert np.all(a[~fin] == d[~fin]), "non-finite values differ"
    np.testing.assert_array_max_ulp(a[fin], d[fin], maxulp=maxulp)


def assert_same_decisions(actual, desired):
    """Integer or boolean decisions (Viterbi states, learning costs, which λ) equal exactly."""
    a, d = np.asarray(actual), np.asarray(desired)
    for x in (a, d):
        assert x.dtype.kind in "biu", f"decisions are integers or booleans, not {x.dtype}"
    assert a.shape == d.shape and (a == d).all(), (a, d)


def path_log_prob(sym, obs, states) -> float:
    """log P(O, Q | λ) of one state path under a fitted MotionSymbol (π, A, B)."""
    pi, A, B = sym.startprob_, sym.transmat_, sym.emissionprob_
    with np.errstate(divide="ignore"):
        lp = np.log(pi[states[0]]) + np.log(B[states[0], obs[0]])
        for t in range(1, len(obs)):
            lp += np.log(A[states[t - 1], states[t]]) + np.log(B[states[t], obs[t]])
    return float(lp)


def assert_same_path_or_tie(sym, obs, p, q, tol: float = 1e-9):
    """Two Viterbi paths of ``obs`` agree, or where they differ both are equally likely under ``sym``
    within ``tol`` (a tie that the two computations broke in different places)."""
    p, q = np.asarray(p), np.asarray(q)
    if (p == q).all():
        return
    a, b = path_log_prob(sym, obs, p), path_log_prob(sym, obs, q)
    assert abs(a - b) <= tol * max(1.0, abs(a)), f"paths differ and are not tied: {a} against {b}"
