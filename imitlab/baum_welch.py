"""Batched Baum-Welch for left-to-right categorical HMMs (paper §III-B: learning the motion symbol λ).

:func:`fit_left_to_right` fits B independent HMMs, one per sequence, in one pass of numpy over the
batch: every joint of a motion, or every joint of every motion of a sweep, at once.  Each model is
left-to-right (Fig. 1): a state moves only to itself or to the next one, so the forward and
backward recursions (Rabiner's scaled forward-backward) touch two diagonals of A instead of N².

It computes what hmmlearn's :class:`~hmmlearn.hmm.CategoricalHMM` computes when it is set up as
:meth:`imitlab.symbols.MotionSymbol.initial_hmm` sets it up (``implementation="scaling"``,
``params="te"``, ``init_params=""``, priors 1), read from hmmlearn 0.3.3's source:

* **E-step**: scaled forward α̂ (each frame normalised to sum 1; hmmlearn stops with an underflow
  error when a frame's sum falls below 1e-300, and so does this; how it is scaled here is below),
  backward β̂ scaled by the same factors, posteriors γ = α̂ β̂ normalised per frame, transition counts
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
handles every sequence of the batch at once, so the overhead is paid once per frame for all of them:
the forward pass of each sequence and its backward pass (run forwards on the time-reversed sequence
with the states reversed) share three calls per frame.  The models that stopped drop out of the
batch when it is laid out again (when fewer than :data:`RELAYOUT` of them still run).

How the lattice is scaled, and why it is still hmmlearn's.  hmmlearn normalises every frame of the
forward lattice: c_t is the frame's sum before, α̂_t sums to 1, and log P = Σ_t log c_t.  Here only
the frames 0, k, 2k, … (k = :data:`BLOCK`) are normalised, by R_j, their sum before; the frames in
between are left as the recursion makes them.  So the lattice at frame t is hmmlearn's α̂_t times a
positive factor (the product of hmmlearn's c over the block so far), and every quantity taken from
it is a ratio in which that factor cancels:

* log P = Σ_j log R_j + log (the last frame's sum) = Σ_t log c_t (the product telescopes);
* γ_t = α_t β_t / g_t with g_t = Σ_i α_t(i) β_t(i) = P / (F_t G_t), F_t and G_t being the scales
  the forward and backward lattices were divided by up to frame t (so g_t comes from the R_j, in
  logs, without a pass over the lattice);
* ξ_t−1(i, j): its numerators are the stay and next terms the forward pass adds up at frame t (kept
  in place, divided by R_j with the frame they make), its normaliser c_t g_t.

Floating point is scale-free except near the underflow, so the block scaling gives hmmlearn's
numbers to rounding as long as the factor stays far from it.  Within a block the forward sums only
shrink (rows of A sum to at most 1, emission probabilities are at most 1) and the backward ones grow
at most twofold a frame (a column of a left-to-right A sums to at most 2), so checking the sums at
the normalised frames and the last one bounds them all, to within 2^k: if one falls below
:data:`MIN_BLOCK_SUM` (or is not finite), the iteration is run again with every frame normalised
(k = 1), which is hmmlearn's scaling with hmmlearn's underflow error (a frame whose c_t is below
1e-300).  What remains: a lattice value below 2.2e-308 / MIN_BLOCK_SUM of its frame's sum can lose
digits where hmmlearn's (down to 2.2e-308) would not.  It could show at 1e-9 only if later frames
favoured its state over all the others by a factor of that size; within one block that makes the
block's sum small enough for the check, spread over several blocks it would not be caught.  No fit
of motion elements comes near that (tests/test_baum_welch.py fits one whose blocks fall to 1e-321).

The frames after a short sequence's end (in a ragged batch) read an extra element whose tabled
terms are 1 (stay) and 0 (next), so the lattice there only repeats itself and stays finite; they
are left out of every count.  The work arrays are kept per thread between fits (up to
:data:`POOL_BYTES`): the first touch of fresh memory costs a page fault per 4 kB, which on a virtual
machine is a large part of a fit.
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError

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
        raise ConfigError("the batched Baum-Welch takes left-to-right HMMs: a_ij = 0 unless j = i or j = i + 1")
    return stay, nxt


def _as_batch(obs, n_levels):
    seqs = [np.asarray(o) for o in obs]
    for b, o in enumerate(seqs):
        if o.ndim != 1 or o.size == 0:
            raise ConfigError(f"sequence {b}: a motion element vector is a non-empty 1-D array, got shape {o.shape}")
        if not np.issubdtype(o.dtype, np.integer):
            raise ConfigError(f"sequence {b}: motion elements must be integers, got dtype {o.dtype}")
    lengths = np.array([len(o) for o in seqs], dtype=np.int64)
    T = int(lengths.max())
    O = np.zeros((len(seqs), T), dtype=np.int64)
    for b, o in enumerate(seqs):
        O[b, :len(o)] = o
    if O.min() < 0 or O.max() >= n_levels:  # (the padding is 0, in range)
        for b, o in enumerate(seqs):
            if o.min() < 0 or o.max() >= n_levels:
                raise ConfigError(f"sequence {b}: motion elements must be in 0 … {n_levels - 1}, got {o.min()} … "
                                 f"{o.max()}")
    return O, lengths


#: Frames per block of the lattice's scaling: frames 0, k, 2k, … are normalised, the others not
#: (see the module docstring).
BLOCK = 16
#: A block whose lattice sums fall below this is run again with every frame normalised (hmmlearn's
#: own scaling, ``BLOCK`` = 1), so that no lattice value comes near the floating-point underflow.
MIN_BLOCK_SUM = 1e-100
#: Lay the batch out again when fewer than this share of the sequences laid out are still running.
RELAYOUT = 0.8
#: Work arrays kept between fits, per thread, up to this many bytes (a larger fit's are let go).
POOL_BYTES = 64 * 2**20
_POOLS = threading.local()


def _thread_pool() -> dict:
    """This thread's work arrays: kept between fits, because the first touch of fresh memory costs
    a page fault per 4 kB, a large part of a fit's time on a virtual machine."""
    pool = getattr(_POOLS, "pool", None)
    if pool is None or sum(a.nbytes for a in pool.values()) > POOL_BYTES:  # (left by a fit that failed)
        pool = _POOLS.pool = {}
    return pool


def _keep_pool(pool: dict) -> None:
    if sum(a.nbytes for a in pool.values()) > POOL_BYTES:
        _POOLS.pool = {}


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
            raise ConfigError(f"{name} rows must sum to 1")
    if int(n_iter) != n_iter or n_iter < 0:
        raise ConfigError(f"n_iter must be a non-negative integer, got {n_iter!r}")
    # λ of the whole batch in the recursion's layout: a row of N per sequence, B as (N_q, B, N)
    St, Nt, Et = stay, nxt, np.ascontiguousarray(E.transpose(2, 0, 1))
    hist = np.zeros((Bn, int(n_iter)))  # log P of each iteration, before its M-step
    iters = np.zeros(Bn, dtype=np.int64)
    converged = np.zeros(Bn, dtype=bool)
    active = np.arange(Bn)
    pool = _thread_pool()
    lay, members, at, lam, gone, frozen, prev = None, active, None, None, None, None, None
    slack = -np.sqrt(np.finfo(float).eps)

    def write_back():  # the λ of the members that stopped, into the batch's
        _put([St, Nt, Et], members[gone], frozen)

    for it in range(int(n_iter)):
        if active.size == 0:
            break
        if lay is None or active.size < RELAYOUT * members.size:  # lay out again the sequences still running
            # λ of the members, kept here while they run
            if lay is None:
                lam = [pi, St, Nt, Et]
            else:
                write_back()
                lam = [pi[active], *_pick(lam[1:], at)]
            members = active
            lay = _Layout(O[members, :int(lengths[members].max())], lengths[members], N, Q, pool)
            at = np.arange(members.size)  # where each active sequence is among the members
            gone, frozen = at[:0], _pick(lam[1:], at[:0])  # the members that stopped, and their λ
        lp, *lam[1:] = _em_step(lay, *lam)
        if gone.size:  # the members that stopped keep their λ
            _put(lam[1:], gone, frozen)
            lp = lp[at]
        hist[active, it] = lp
        if it:
            gain = lp - prev
            slow = gain < slack
            if slow.any():
                for b in active[slow]:  # hmmlearn's warning, in words
                    _log.warning("sequence %d is not converging: %r is not greater than %r", b, hist[b, it],
                                 hist[b, it - 1])
            done = gain < tol
        else:
            done = np.zeros(active.size, dtype=bool)
        if it + 1 == n_iter:
            done[:] = True
        if done.any():
            stop = active[done]
            converged[stop] = True
            iters[stop] = it + 1
            gone = np.concatenate([gone, at[done]])
            frozen = _pick(lam[1:], gone)
            run = ~done
            active, at, prev = active[run], at[run], lp[run]
        else:
            prev = lp
    if lay is not None:
        write_back()
    _keep_pool(pool)
    if n_iter == 0:
        converged[:] = True
    A = np.zeros((Bn, N, N))
    idx = np.arange(N)
    A[:, idx, idx] = St
    A[:, idx[:-1], idx[:-1] + 1] = Nt
    return BaumWelchResult(pi, A, np.ascontiguousarray(Et.transpose(1, 2, 0)),
                           [hist[b, :iters[b]].copy() for b in range(Bn)], iters, converged)


def _pick(lam, idx):
    """(a_ii, a_i,i+1, B) of the sequences ``idx`` of a batch."""
    s, n, E = lam
    return [s[idx], n[idx], E[:, idx]]


def _put(lam, idx, values) -> None:
    """Set (a_ii, a_i,i+1, B) of the sequences ``idx`` of a batch."""
    s, n, E = lam
    s[idx], n[idx], E[:, idx] = values


def _buffer(pool: dict, name: str, shape, dtype=float) -> np.ndarray:
    """A work array of ``shape`` from ``pool``: one buffer per name, reused by every layout of a fit
    and by later fits of the same thread."""
    n = math.prod(shape)
    buf = pool.get(name)
    if buf is None or buf.size < n:
        buf = pool[name] = np.empty(n, dtype)
    return buf[:n].reshape(shape)


class _Layout:
    """Index and work arrays for one batch of b sequences, in the recursion's layout ``(T, 2b, N)``.

    Chains ``:b`` run the forward pass of each sequence; chains ``b:`` its backward pass on the
    time-reversed sequence with the states reversed (state k of the reversed chain is N − 1 − k),
    so that both move mass from state k − 1 to state k and share every numpy call.  A frame is
    one flat row of 2b × N values: moving mass to the next state is a shift by one along it (the
    first state of each chain takes nothing, its next term being 0).  The frames after a sequence's
    end read the extra element N_q, whose tabled terms are 1 (stay) and 0 (next): there the lattice
    only repeats itself, so it stays finite.
    """

    def __init__(self, O, lengths, n_states, n_levels, pool):
        b, T = O.shape
        N, Q = n_states, n_levels
        self.b, self.T, self.N, self.Q = b, T, N, Q
        self.lengths = lengths
        self.ragged = ragged = bool(np.any(lengths != T))
        OT = O.T
        m = np.arange(T)[:, None]
        # the element each chain reads at step m: frame m forward; frame L_c − m backward (m ≥ 1)
        O2 = np.empty((T, 2 * b), dtype=np.intp)
        if ragged:
            inside = m < lengths[None, :]
            O2[:, :b] = np.where(inside, OT, Q)
            O2[:, b:] = np.where(inside, OT[np.clip(lengths[None, :] - m, 0, T - 1), np.arange(b)], Q)
        else:
            O2[:, :b] = OT
            O2[0, b:] = OT[-1]
            O2[1:, b:] = OT[:0:-1]
        # row (o, c) of the tables laid out (N_q + 1, 2b, N)
        self.table_rows = O2 * (2 * b) + np.arange(2 * b, dtype=np.intp)  # (T, 2b)
        # where γ_t(n) of sequence c counts: bin (o_t, c, n) of a (N_q, b, N) array
        self.count_index = _buffer(pool, "count_index", (T, b, N), np.intp)
        np.add(((OT * b + np.arange(b)) * N)[:, :, None], np.arange(N, dtype=np.intp), out=self.count_index)
        self.first = (OT[0], np.arange(b))  # b_n(o_0) of each sequence, (b, N)
        # the backward step that holds frame t of sequence c: L_c − 1 − t
        self.back = np.clip(lengths[None, :] - 1 - m, 0, T - 1)  # (T, b)
        if ragged:
            # β̃ at frame t of sequence c: row (L_c − 1 − t, b + c) of the lattice, states reversed
            self.bwd_rows = self.back * (2 * b) + b + np.arange(b)
            self.outside = ~inside  # (T, b): padded frames
            self.last = (np.concatenate([lengths, lengths]) - 1, np.arange(2 * b))
        # work arrays
        self.ES = _buffer(pool, "ES", (Q + 1, 2 * b, N))
        self.EN = _buffer(pool, "EN", (Q + 1, 2 * b, N))
        self.EN[:, :, 0] = 0.0  # nothing enters the first state
        self.ES[Q], self.EN[Q] = 1.0, 0.0  # after the end of a sequence
        self.CS = CS = _buffer(pool, "CS", (T, 2 * b, N))
        self.CN = CN = _buffer(pool, "CN", (T, 2 * b, N))
        self.lat = lat = _buffer(pool, "lat", (T, 2 * b, N))
        self.gamma = _buffer(pool, "gamma", (T, b, N))
        self.bz = _buffer(pool, "bz", (T, b, N))
        self.bwd = _buffer(pool, "bwd", (T, b, N)) if ragged else None
        self.ones = np.ones(N)
        # the operands of every frame of the recursion, flat (views, made once per layout)
        flat, cs, cn = (x.reshape(T, 2 * b * N) for x in (lat, CS, CN))
        self.frames = list(zip(flat[:-1], flat[:-1, :-1], flat[1:], cs[1:], cn[1:], cn[1:, 1:], strict=True))
        self.norm = list(zip(lat, CS, CN, strict=True))  # and as (2b, N), for the normalised frames
        self._blocks: dict = {}

    def blocks(self, block: int):
        """For blocks of ``block`` frames: (the normalised frames 0, k, 2k, …; a mask (frames, 2b) of
        those inside each sequence; the block of each forward frame (T,); the block of the backward
        step of each frame (T, b) and its column in the lattice (b,))."""
        if block not in self._blocks:
            b, T = self.b, self.T
            frames = np.arange(0, T, block)
            inside = frames[:, None] < self.lengths[None, :]
            if self.ragged:
                back, cols = self.back // block, np.arange(b, 2 * b)
            else:
                back, cols = self.back[:, 0] // block, slice(b, 2 * b)
            self._blocks[block] = (frames, np.concatenate([inside, inside], axis=1), np.arange(T) // block,
                                   back, cols)
        return self._blocks[block]


def _em_step(lay: _Layout, pi, stay, nxt, E, block: int = BLOCK):
    """One EM iteration for a batch: (log P before the update, new a_ii, new a_i,i+1, new B).

    Arguments and results in the recursion's layout: π, a_ii (b, N), a_i,i+1 (b, N − 1), B (N_q, b, N).
    """
    b, N, Q = lay.b, lay.N, lay.Q
    # a_nn b_n(o) and a_n−1,n b_n(o) of the 2b chains tabled per element o (small), then gathered for
    # every frame; forward chains as given, backward chains with the states reversed
    ES, EN = lay.ES, lay.EN
    np.multiply(E, stay, out=ES[:Q, :b])
    np.multiply(E[:, :, ::-1], stay[:, ::-1], out=ES[:Q, b:])
    np.multiply(E[:, :, 1:], nxt, out=EN[:Q, :b, 1:])  # forward: a_n−1,n b_n(o_t)
    np.multiply(E[:, :, :0:-1], nxt[:, ::-1], out=EN[:Q, b:, 1:])  # backward, reversed: a_i,i+1 b_i+1(o_t+1)
    CS, CN, lat = lay.CS, lay.CN, lay.lat
    np.take(ES.reshape(-1, N), lay.table_rows, axis=0, out=CS, mode="clip")  # (no buffering with "clip")
    np.take(EN.reshape(-1, N), lay.table_rows, axis=0, out=CN, mode="clip")
    # α̂ in lat[:, :b], the reversed β̃ in lat[:, b:]
    np.multiply(pi, E[lay.first], out=lat[0, :b])
    lat[0, b:] = 1.0
    frames, in_seq, fwd_block, bwd_block, bwd_cols = lay.blocks(block)
    R = np.empty((len(frames), 2 * b))  # the lattice's sums at the normalised frames, before
    Rc = R[:, :, None]
    mul, add, div = np.multiply, np.add, np.divide
    rsum = np.add.reduce  # each chain's sum over its states, the same order whatever the batch
    norm = lay.norm
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rsum(lat[0], axis=1, out=R[0])
        div(lat[0], Rc[0], lat[0])
        j = 1
        # three numpy calls per frame for every chain of the batch, more every block frames; the
        # stay and next terms stay in CS and CN for ξ, scaled as the frame they make
        for t, (prev, prev_head, a, cs, cn, cn_tail) in enumerate(lay.frames, 1):
            mul(prev, cs, cs)
            mul(prev_head, cn_tail, cn_tail)
            add(cs, cn, a)
            if t % block == 0:
                a2, cs2, cn2 = norm[t]
                rsum(a2, axis=1, out=R[j])
                r = Rc[j]
                div(a2, r, a2)
                div(cs2, r, cs2)
                div(cn2, r, cn2)
                j += 1
        # each chain's sum at its last frame (1 there if that frame was normalised)
        last = lat[-1].sum(axis=1) if not lay.ragged else lat[lay.last].sum(axis=1)
        Rin = R if not lay.ragged else np.where(in_seq, R, 1.0)
        if block > 1:
            if not (Rin.min() >= MIN_BLOCK_SUM and last.min() >= MIN_BLOCK_SUM):  # (False for NaN too)
                return _em_step(lay, pi, stay, nxt, E, block=1)
        elif not np.all(Rin[:, :b] >= MIN_FRAME_SUM):
            t_bad, c_bad = np.argwhere(~(Rin[:, :b] >= MIN_FRAME_SUM))[0]
            raise ConfigError(f"forward pass failed with underflow (as hmmlearn's would): frame {t_bad} of "
                             f"sequence {c_bad} of the batch")
        # the scales applied so far, in logs: log F_t of the forward lattice at frame t (Σ log R up to
        # its block) and log G_m of the backward one at step m
        cum = np.log(Rin).cumsum(axis=0)
        # log P = Σ_t log c_t (hmmlearn's scale factors) = log F_L−1 + log of the last frame's sum
        log_prob = cum[-1, :b] + np.log(last[:b])
        # g_t = Σ_i α̂_t(i) β̃_t(i) = P / (F_t G_L−1−t): 1 / g_t for every frame
        inv_g = np.exp(cum[fwd_block, :b] + cum[bwd_block, bwd_cols] - log_prob)  # (T, b)
    if lay.ragged:
        inv_g[lay.outside] = 0.0
        bwd = np.take(lat.reshape(-1, N), lay.bwd_rows, axis=0, out=lay.bwd, mode="clip")[:, :, ::-1]
    else:  # every sequence as long as the batch: the reversed lattice, read backwards
        bwd = lat[::-1, b:, ::-1]
    bwd = np.multiply(bwd, inv_g[:, :, None], out=lay.bz)  # β̃_t / g_t
    # γ_t = α̂_t β̃_t / g_t, and the emission counts Σ_t γ_t(i) [o_t = k] in one weighted bincount
    gamma = np.multiply(lat[:, :b], bwd, out=lay.gamma)
    counts = np.bincount(lay.count_index.ravel(), weights=gamma.ravel(), minlength=Q * b * N).reshape(Q, b, N)
    # ξ_t−1(i, j) = α̂_t−1(i) a_ij b_j(o_t) β̃_t(j) / (c_t g_t): the stay and next terms the forward
    # pass left in CS and CN at frame t, times β̃_t / g_t
    xs = np.einsum("tcn,tcn->cn", CS[1:, :b], bwd[1:])
    xn = np.einsum("tcn,tcn->cn", CN[1:, :b, 1:], bwd[1:, :, 1:])
    # M-step: A keeps its zeros (hmmlearn's np.where(A == 0, 0, ξ): here each term of ξ_ij has the
    # factor a_ij, and the lattice is finite, so a zero a_ij counts exactly 0), rows normalised (zero
    # rows stay zero); B the normalised counts
    rows = xs.copy()
    rows[:, :-1] += xn
    rows[rows == 0] = 1.0
    xs /= rows
    xn /= rows[:, :-1]
    cs = counts.sum(axis=0)
    cs[cs == 0] = 1.0
    counts /= cs
    return log_prob, xs, xn, counts
