"""Batched Baum-Welch for left-to-right categorical HMMs (paper §III-B: learning the motion symbol λ).

:func:`fit_left_to_right` fits B independent HMMs, one per sequence, in one pass of numpy over the
batch: every joint of a motion, or every joint of every motion of a sweep, at once.  Each model is
left-to-right (Fig. 1): a state moves only to itself or to the next one, so the forward and
backward recursions (Rabiner's scaled forward-backward) touch two diagonals of A instead of N².

It computes what hmmlearn's :class:`~hmmlearn.hmm.CategoricalHMM` computes when it is set up as
:meth:`imitlab.symbols.MotionSymbol.initial_hmm` sets it up (``implementation="scaling"``,
``params="te"``, ``init_params=""``, priors 1), read from hmmlearn 0.3.3's source:

* **E-step**: scaled forward α̂ (each frame normalised to sum 1; hmmlearn stops with an underflow
  error when a frame's sum falls below 1e-300, and so does this), backward β̂ scaled by the same
  factors, posteriors γ = α̂ β̂ normalised per frame, transition counts
  ξ_ij = Σ_t α̂_t(i) a_ij b_j(o_t+1) β̂_t+1(j), emission counts Σ_t γ_t(i) [o_t = k].
  log P(O | λ) = −Σ_t log c_t, computed **before** the M-step.
* **M-step**: π is not trained (it stays S_1); A keeps its zeros (``np.where(A == 0, 0, ξ)``) and
  each row is normalised, a row whose counts are all zero staying all zero (hmmlearn's
  ``normalize`` divides it by 1); B is the normalised counts, with no epsilon, a zero row staying zero.
* **Stopping**: after the M-step of iteration k the log-likelihood of iteration k (computed before
  that M-step) is appended to the history; the fit stops when k = ``n_iter`` or the last two
  entries differ by less than ``tol`` (hmmlearn's ``ConvergenceMonitor``).  Each model of the batch
  stops on its own; the ones still running carry on.

imitlab's floors (emission and transition floors, the rows of unvisited states) are not part of
Baum-Welch: :func:`imitlab.symbols.apply_floors` applies them afterwards, to either fit.

Why it is faster than hmmlearn.  hmmlearn runs the recursions in C++ but pays Python overhead per
sequence and per iteration (``split_X_lengths``, ``check_array``, ``normalize``, ``np.add.at``); a
Table II fit is 56 frames of 20 states, so that overhead is most of its time.  Here each numpy call
handles every sequence of the batch at once, so the overhead is paid once per frame for all of them.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

__all__ = ["BaumWelchResult", "fit_left_to_right", "left_to_right_diagonals"]

_log = logging.getLogger("imitlab.baum_welch")

#: hmmlearn's forward pass gives up when a frame's probability sums to less than this.
MIN_FRAME_SUM = 1e-300


@dataclass
class BaumWelchResult:
    """What :func:`fit_left_to_right` learned, one row per sequence.

    Attributes
    ----------
    startprob : ndarray (B, N)
        π, unchanged (not trained, as with hmmlearn's ``params="te"``).
    transmat : ndarray (B, N, N)
        A after the last M-step (zeros where the initial A had zeros; all-zero rows for states
        whose transitions were never counted).
    emissionprob : ndarray (B, N, N_q)
        B after the last M-step (all-zero rows for states with no posterior mass).
    history : list of ndarray
        log P(O | λ) of every iteration of each sequence, each computed before that iteration's
        M-step (hmmlearn's ``monitor_.history``).
    n_iter : ndarray (B,) of int
        Iterations run (``monitor_.iter``).
    converged : ndarray (B,) of bool
        hmmlearn's ``monitor_.converged``: True when the tolerance was met *or* ``n_iter`` was reached.
    """

    startprob: np.ndarray
    transmat: np.ndarray
    emissionprob: np.ndarray
    history: list
    n_iter: np.ndarray
    converged: np.ndarray


def left_to_right_diagonals(transmat) -> tuple[np.ndarray, np.ndarray]:
    """(a_ii (…, N), a_i,i+1 (…, N − 1)) of left-to-right transition matrices.

    Raises
    ------
    ValueError
        If some A has a non-zero entry off its two diagonals.
    """
    A = np.asarray(transmat, dtype=float)
    N = A.shape[-1]
    stay = np.diagonal(A, axis1=-2, axis2=-1).copy()
    nxt = np.diagonal(A, 1, axis1=-2, axis2=-1).copy()
    band = np.eye(N, dtype=bool) | np.eye(N, k=1, dtype=bool)
    if np.any(A[..., ~band] != 0):
        raise ValueError("the batched Baum-Welch takes left-to-right HMMs: a_ij = 0 unless j = i or j = i + 1")
    return stay, nxt


def _as_batch(obs, n_levels):
    seqs = [np.asarray(o) for o in obs]
    for b, o in enumerate(seqs):
        if o.ndim != 1 or o.size == 0:
            raise ValueError(f"sequence {b}: a motion element vector is a non-empty 1-D array, got shape {o.shape}")
        if not np.issubdtype(o.dtype, np.integer):
            raise ValueError(f"sequence {b}: motion elements must be integers, got dtype {o.dtype}")
        if o.min() < 0 or o.max() >= n_levels:
            raise ValueError(f"sequence {b}: motion elements must be in 0 … {n_levels - 1}, got {o.min()} … {o.max()}")
    lengths = np.array([len(o) for o in seqs], dtype=np.int64)
    T = int(lengths.max())
    O = np.zeros((len(seqs), T), dtype=np.int64)
    for b, o in enumerate(seqs):
        O[b, :len(o)] = o
    return O, lengths


def fit_left_to_right(obs, startprob, transmat, emissionprob, *, n_iter: int = 50,
                      tol: float = 1e-3) -> BaumWelchResult:
    """Baum-Welch for B left-to-right categorical HMMs at once, each on its own sequence.

    Parameters
    ----------
    obs : sequence of array_like of int
        B motion element vectors O (eq. 7), symbols 0 … N_q − 1; their lengths may differ.
    startprob : array_like (B, N) or (N,)
        π of each model (kept as it is).
    transmat : array_like (B, N, N) or (N, N)
        Initial left-to-right A of each model (non-zero only on the diagonal and the one above).
    emissionprob : array_like (B, N, N_q) or (N, N_q)
        Initial B of each model.
    n_iter : int
        Most EM iterations per model.
    tol : float
        Stop a model when its log-likelihood gains less than this in one iteration.

    Returns
    -------
    BaumWelchResult

    Raises
    ------
    ValueError
        For symbols out of range, a transition matrix that is not left-to-right, rows that do not
        sum to 1, or a forward pass that underflows (as hmmlearn's does).
    """
    E0 = np.asarray(emissionprob, dtype=float)
    Q = E0.shape[-1]
    O, lengths = _as_batch(obs, Q)
    Bn, T = O.shape
    N = E0.shape[-2]
    E = np.array(np.broadcast_to(E0, (Bn, N, Q)))
    pi = np.array(np.broadcast_to(np.asarray(startprob, dtype=float), (Bn, N)))
    stay, nxt = left_to_right_diagonals(np.broadcast_to(np.asarray(transmat, dtype=float), (Bn, N, N)))
    row_sums = (pi.sum(axis=-1), stay + np.pad(nxt, ((0, 0), (0, 1))), E.sum(axis=-1))
    for name, sums in zip(("startprob", "transmat", "emissionprob"), row_sums, strict=True):
        if not np.allclose(sums, 1):  # hmmlearn's _check_sum_1
            raise ValueError(f"{name} rows must sum to 1")
    if int(n_iter) != n_iter or n_iter < 0:
        raise ValueError(f"n_iter must be a non-negative integer, got {n_iter!r}")
    hist = np.zeros((Bn, int(n_iter)))  # log P of each iteration, before its M-step
    iters = np.zeros(Bn, dtype=np.int64)
    converged = np.zeros(Bn, dtype=bool)
    active = np.arange(Bn)
    running = np.ones(Bn, dtype=bool)
    lay, members = None, active
    for it in range(int(n_iter)):
        if active.size == 0:
            break
        if lay is None or active.size < 0.7 * members.size:  # lay out again the sequences still running
            members = active
            lay = _Layout(O[members, :int(lengths[members].max())], lengths[members], N, Q)
        lp, s_new, n_new, e_new = _em_step(lay, pi[members], stay[members], nxt[members], E[members])
        run = running[members]  # the others stopped: their λ stays as it is
        stay[members[run]], nxt[members[run]], E[members[run]] = s_new[run], n_new[run], e_new[run]
        lp = lp[run]
        hist[active, it] = lp
        iters[active] = it + 1
        if it:
            gain = lp - hist[active, it - 1]
            for b in active[gain < -np.sqrt(np.finfo(float).eps)]:  # hmmlearn's warning, in words
                _log.warning("sequence %d is not converging: %r is not greater than %r", b, hist[b, it],
                             hist[b, it - 1])
            done = (gain < tol) | (it + 1 == n_iter)
        else:
            done = np.full(active.size, it + 1 == n_iter)
        converged[active[done]] = True
        running[active[done]] = False
        active = active[~done]
    if n_iter == 0:
        converged[:] = True
    A = np.zeros((Bn, N, N))
    idx = np.arange(N)
    A[:, idx, idx] = stay
    A[:, idx[:-1], idx[:-1] + 1] = nxt
    return BaumWelchResult(pi, A, E, [hist[b, :iters[b]].copy() for b in range(Bn)], iters, converged)


class _Layout:
    """Index arrays for one batch of sequences, in the recursion's layout ``(T, N, 2b)``.

    Columns ``:b`` run the forward pass of each sequence; columns ``b:`` its backward pass on the
    time-reversed sequence with the states reversed (state k of the reversed chain is N − 1 − k),
    so that both move mass from state k − 1 to state k and share every numpy call.
    """

    def __init__(self, O, lengths, n_states, n_levels):
        b, T = O.shape
        N, Q = n_states, n_levels
        self.b, self.T, self.N, self.Q = b, T, N, Q
        self.lengths = lengths
        m = np.arange(T)[:, None]
        cols = np.arange(b)[None, :]
        # the backward pass of sequence c at step m ≥ 1 reads frame L_c − m
        rev = O[cols, np.clip(lengths[None, :] - m, 0, T - 1)]  # (T, b)
        O2 = np.concatenate([O.T, rev], axis=1)  # (T, 2b)
        # flat index of (o, n, c) in tables laid out (Q, N, 2b) and (Q, N − 1, 2b)
        q = O2[:, None, :].astype(np.intp)
        c = np.arange(2 * b, dtype=np.intp)[None, None, :]
        self.stay_index = q * (N * 2 * b) + np.arange(N, dtype=np.intp)[None, :, None] * (2 * b) + c
        self.next_index = q * ((N - 1) * 2 * b) + np.arange(N - 1, dtype=np.intp)[None, :, None] * (2 * b) + c
        # β̃ at frame t of sequence c: the reversed lattice at step L_c − 1 − t, state N − 1 − n
        back = np.clip(lengths[None, :] - 1 - m, 0, T - 1)  # (T, b)
        self.bwd_index = (back[:, None, :] * (N * 2 * b) + (N - 1 - np.arange(N))[None, :, None] * (2 * b)
                          + b + np.arange(b)[None, None, :]).astype(np.intp)
        self.valid = m < lengths[None, :]  # (T, b)
        self.first = O[:, 0]
        self.ragged = bool(np.any(lengths != T))
        # work arrays, reused by every iteration on this batch: fresh multi-megabyte arrays cost a
        # page fault per 4 kB on first touch, which is most of the time on a virtual machine
        self.CS = np.empty((T, N, 2 * b))
        self.CN = np.empty((T, N - 1, 2 * b))
        self.lat = np.empty((T, N, 2 * b))
        self.sums = np.empty((T, 2 * b))
        self.bwd = np.empty((T, N, b))
        self.gamma = np.empty((T, N, b))
        self.bz = np.empty((T - 1, N, b))
        # where γ_t(n) of sequence c counts: bin (c, n, o_t) of a (b, N, Q) array
        self.count_index = ((np.arange(b)[None, None, :] * N + np.arange(N)[None, :, None]) * Q
                            + O.T[:, None, :]).ravel()


def _em_step(lay: _Layout, pi, stay, nxt, E):
    """One EM iteration for a batch: (log P before the update, new a_ii, new a_i,i+1, new B).

    The backward pass has its own per-frame scaling; the posteriors γ_t and ξ_t are normalised
    per frame (each sums to 1 in exact arithmetic, and hmmlearn's scaled products do too), so they
    equal hmmlearn's to rounding.
    """
    b, T, N = lay.b, lay.T, lay.N
    # parameters of the 2b chains: forward (as given), backward (states reversed)
    # a_nn b_n(o) and a_n−1,n b_n(o) tabled per element o (small), then gathered for every frame
    # (every operand contiguous in the recursion's layout: numpy is slow on mixed layouts)
    E2 = np.concatenate([E, E[:, ::-1]], axis=0).transpose(2, 1, 0)  # (Q, N, 2b)
    stay2 = np.concatenate([stay, stay[:, ::-1]], axis=0).T  # (N, 2b)
    ES = np.ascontiguousarray(E2 * stay2)
    EN = np.empty((lay.Q, N - 1, 2 * b))
    EN[:, :, :b] = E2[:, 1:, :b] * nxt.T  # forward: a_n−1,n b_n(o_t)
    EN[:, :, b:] = E2[:, :-1, b:] * nxt[:, ::-1].T  # backward, reversed: a_i,i+1 b_i+1(o_t+1)
    CS, CN, lat, sums = lay.CS, lay.CN, lay.lat, lay.sums
    np.take(ES.ravel(), lay.stay_index, out=CS, mode="clip")  # (no buffering with "clip")
    np.take(EN.ravel(), lay.next_index, out=CN, mode="clip")
    fp0 = E[np.arange(b), :, lay.first].T  # b_n(o_0), (N, b)
    # α̂ in lat[:, :, :b], the reversed β̃ in lat[:, :, b:]
    np.multiply(pi.T, fp0, out=lat[0, :, :b])
    lat[0, :, b:] = 1.0
    ones = np.ones(N)
    tmp = np.empty((N - 1, 2 * b))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for t in range(T):  # five numpy calls per frame, for every chain of the batch
            a = lat[t]
            if t:
                prev = lat[t - 1]
                np.multiply(prev, CS[t], out=a)
                np.multiply(prev[:-1], CN[t], out=tmp)
                a[1:] += tmp
            np.dot(ones, a, out=sums[t])
            np.divide(a, sums[t], out=a)
    fsum = sums[:, :b]
    if lay.ragged:
        fsum = np.where(lay.valid, fsum, 1.0)
    if not np.all(fsum >= MIN_FRAME_SUM):
        t_bad, c_bad = np.argwhere(~(fsum >= MIN_FRAME_SUM))[0]
        raise ValueError(f"forward pass failed with underflow (as hmmlearn's would): frame {t_bad} of sequence "
                         f"{c_bad} of the batch")
    log_prob = np.log(fsum).sum(axis=0)
    fwd = lat[:, :, :b]
    if lay.ragged:
        bwd = np.take(lat.ravel(), lay.bwd_index, out=lay.bwd, mode="clip")  # (T, N, b)
    else:  # every sequence as long as the batch: the reversed lattice, read backwards
        bwd = lat[::-1, ::-1, b:]
    if lay.ragged:
        fwd = np.where(lay.valid[:, None, :], fwd, 0.0)  # padded frames may hold NaN
        np.copyto(bwd, 0.0, where=~lay.valid[:, None, :])
    # γ_t = α̂_t β̃_t / g_t with g_t = Σ_i α̂_t(i) β̃_t(i) (an all-zero frame is divided by 1, as
    # hmmlearn's normalize does)
    gamma = np.multiply(fwd, bwd, out=lay.gamma)
    g = gamma.sum(axis=1)  # (T, b)
    g[g == 0] = 1.0
    gamma /= g[:, None, :]
    # emission counts Σ_t γ_t(i) [o_t = k], one weighted bincount for the whole batch
    counts = np.bincount(lay.count_index, weights=gamma.ravel(), minlength=b * N * lay.Q).reshape(b, N, lay.Q)
    # ξ_t(i, j) = α̂_t(i) a_ij b_j(o_t+1) β̃_t+1(j) / z_t, where z_t (Σ_ij of the numerator) equals
    # s_t+1 g_t+1, s_t+1 being the forward sum of frame t + 1 before its scaling
    bz = np.multiply(bwd[1:], (1.0 / (fsum[1:] * g[1:]))[:, None, :], out=lay.bz)
    xs = np.einsum("tnb,tnb,tnb->bn", fwd[:-1], CS[1:, :, :b], bz)
    xn = np.einsum("tnb,tnb,tnb->bn", fwd[:-1, :-1], CN[1:, :, :b], bz[:, 1:])
    # M-step: A keeps its zeros, rows normalised (zero rows stay zero); B the normalised counts
    s_new = np.where(stay == 0, 0.0, xs)
    n_new = np.where(nxt == 0, 0.0, xn)
    rows = s_new.copy()
    rows[:, :-1] += n_new
    rows[rows == 0] = 1.0
    s_new /= rows
    n_new /= rows[:, :-1]
    cs = counts.sum(axis=2, keepdims=True)
    cs[cs == 0] = 1.0
    counts /= cs
    return log_prob, s_new, n_new, counts
