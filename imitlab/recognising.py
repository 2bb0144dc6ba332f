"""The recognising part (paper §III-A, eq. 7–8) beyond the paper's own steps: where a rhythmic motion
starts, and whether λ_recog's alignment explains the motion.

The paper scores the motion element vector O_A under every learned λ by Viterbi (eq. 8) and compares
the best score with Th_familiar.  imitlab's defaults add two readings (``docs/readings.md``):

* **Any start** (``config.cyclic_start``): a rhythmic motion has no privileged start, but a
  left-to-right λ is traversed from S_1 to S_N, so a motion recorded from another point of its cycle
  (a quarter later, or from the middle of its rest) scores as another motion.  :func:`start_lags`
  finds, by circular cross-correlation of the observed angles against λ's own training observation,
  where in λ's cycle A starts; the reading :func:`decode_best` kept scores O_A both as observed and started there,
  and keeps the better (each pair's ``lag``).
* **The shape check** (``config.shape_tolerance``): the HMM sees angles through elements 20° and
  more wide, so a small motion inside one element, or any motion that visits the same elements in the
  same order, looks like a learned one.  :func:`phase_maps` follows λ_recog's Viterbi alignment on the
  angles themselves (:mod:`imitlab.alignment`), and the motion is familiar only where the best affine
  copy of recog along it leaves at most that share of A's motion unexplained.  The phase map is what
  the modifying part then plays recog along (``config.phase="alignment"``).
"""

from __future__ import annotations

import numpy as np

from .alignment import ALIGN_RATE_HZ, NOISE_SMOOTH_S, aligned_residual, cyclic_lag, refine, rolled_rows, state_map
from .dmp import period_table, sample_periodic
from .symbols import decode_many
from .ties import LOG_P_TIE

__all__ = ["start_lags", "decode_best", "other_reading", "read_best", "own_paths", "align_rate_angles", "phase_maps",
           "shape_check", "learned_spread", "at_learned_amplitude", "STILL_SD_DEG", "MAX_RESCALE"]


def _resampled(x, n: int) -> np.ndarray:
    """Rows of ``x`` (K, T), one period each, at n evenly spaced frames (periodic, linear)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    T = x.shape[1]
    # rows laid out one after another: a row's sums then run as a lone row's do (batch independence)
    return np.ascontiguousarray(sample_periodic(x.T, float(T), np.arange(n) * (T / n)).T)


def start_lags(pos_obs, entries, levels) -> np.ndarray:
    """For each row: where in λ's cycle the observation starts (A's frame t shows λ's frame t + lag), in
    A's observation frames (0 … T_A − 1).

    ``pos_obs`` (K, T_A): A's angles at the observation rate; ``entries``: each row's learned motion (its
    training observation, as element angles ``levels[k]``, resampled to T_A frames)."""
    pos_obs = np.atleast_2d(pos_obs)
    T = pos_obs.shape[1]
    ref = np.stack([_resampled(np.asarray(lv, float)[e.observations], T)[0]
                    for e, lv in zip(entries, levels, strict=True)])
    return cyclic_lag(pos_obs, ref)


#: A joint whose angles spread less than this (standard deviation, degrees) is still: its amplitude is
#: not matched (the sensor noise of a still joint is 0.1°).
STILL_SD_DEG = 1.0
#: The most the recognising part rescales A's amplitude to a learned motion's (the modifying part's
#: bound on r0's change, :func:`imitlab.modifying.observed_amplitude`).
MAX_RESCALE = 4.0


def learned_spread(entries) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation of each learned motion's own period (its ξ), each over its own row."""
    dense = np.ascontiguousarray(period_table([e.primitive for e in entries]).T)  # (K, n_dense)
    return dense.mean(axis=1), dense.std(axis=1)


def at_learned_amplitude(pos_obs, mean_x, sd_x) -> tuple[np.ndarray, np.ndarray]:
    """A's angles moved to a learned motion's mean and, where both move, scaled to its spread (within
    [1/:data:`MAX_RESCALE`, :data:`MAX_RESCALE`]): ``(angles (K, T), gain (K,))``."""
    P = np.atleast_2d(np.asarray(pos_obs, dtype=float))
    m_a, sd_a = P.mean(axis=1), P.std(axis=1)
    ok = (sd_a > STILL_SD_DEG) & (np.asarray(sd_x) > STILL_SD_DEG)
    g = np.where(ok, np.clip(np.asarray(sd_x) / np.where(ok, sd_a, 1.0), 1 / MAX_RESCALE, MAX_RESCALE), 1.0)
    return np.asarray(mean_x)[:, None] + g[:, None] * (P - m_a[:, None]), g


def decode_best(symbols, obs, alt, *, complete_pass: bool):
    """Eq. 8 of each row of ``obs`` (K, T) and of ``alt`` (another reading of the same frames: started
    where λ's cycle starts, at λ's amplitude) under its λ, keeping the better; a tie keeps ``obs``.

    Returns ``(log P (K,), paths (K, T) of the reading kept, alt used (K,) of bool)``."""
    obs = np.atleast_2d(np.asarray(obs, dtype=np.int64))
    alt = np.atleast_2d(np.asarray(alt, dtype=np.int64))
    lp, paths = decode_many(symbols, obs, complete_pass=complete_pass)
    differ = np.flatnonzero((alt != obs).any(axis=1))
    used = np.zeros(len(obs), dtype=bool)
    if differ.size:
        lp2, paths2 = decode_many([symbols[k] for k in differ], alt[differ], complete_pass=complete_pass)
        for i in np.flatnonzero(lp2 > lp[differ] + LOG_P_TIE):  # ties keep the observation as it is
            k = differ[i]
            lp[k], paths[k], used[k] = lp2[i], paths2[i], True
    return lp, paths, used


def other_reading(pos_obs, entries, joints, elements, config):
    """The observation of each row as it reads from where its λ's cycle starts (``config.cyclic_start``)
    and at λ's amplitude and mean (``config.free_amplitude``), for :func:`decode_best`.

    Parameters
    ----------
    pos_obs : (K, T_A)
        A's angles at the observation rate, one row per (joint, λ).
    entries : list of LearnedMotion
    joints : list of str
    elements : MotionElements

    Returns
    -------
    obs : ndarray (K, T_A) of int
    lags : ndarray (K,)
    rescale : list of ``(gain, A's mean, λ's mean)`` or None per row
    """
    pos = np.atleast_2d(np.asarray(pos_obs, dtype=float))
    lags = (start_lags(pos, entries, [elements.angles(j) for j in joints]) if config.cyclic_start
            else np.zeros(len(pos), dtype=np.int64))
    rescale = [None] * len(pos)
    if config.free_amplitude:
        mean_x, sd_x = learned_spread(entries)
        at, gain = at_learned_amplitude(pos, mean_x, sd_x)
        rescale = [(float(g), float(a), float(x)) for g, a, x in zip(gain, pos.mean(axis=1), mean_x, strict=True)]
        pos = at
    alt = elements.quantise(pos.T, joints).T
    return rolled_rows(alt, lags), lags, rescale


def read_best(symbols, obs, config, *, entries=None, pos=None, joints=None, elements=None):
    """Eq. 8 of each row of ``obs`` (K, T_A) under its λ: as observed, or with ``config.cyclic_start`` /
    ``free_amplitude`` from the better of that and :func:`other_reading` (which needs each row's learned
    motion ``entries``, A's angles ``pos`` (K, T_A), ``joints`` and ``elements``).

    Returns ``(log P (K,), paths (K, T_A) as scored, lags (K,), rescales)``: a row's lag is 0 and its
    rescale None where the observation as it is was kept."""
    obs = np.atleast_2d(obs)
    if config.cyclic_start or config.free_amplitude:
        alt, lags, rescale = other_reading(pos, entries, joints, elements, config)
        lp, paths, used = decode_best(symbols, obs, alt, complete_pass=config.complete_pass)
        return lp, paths, np.where(used, lags, 0), [r if u else None for r, u in zip(rescale, used, strict=True)]
    lp, paths = decode_many(symbols, obs, complete_pass=config.complete_pass)
    return lp, paths, np.zeros(len(obs), dtype=np.int64), [None] * len(obs)


def own_paths(entries, *, complete_pass: bool) -> np.ndarray:
    """The Viterbi path of each learned motion's own training observation under its own λ: which
    stretch of recog each state stands for.  (K, T_r) for entries of one T_r; a list otherwise."""
    by_len: dict = {}
    for k, e in enumerate(entries):
        by_len.setdefault(len(e.observations), []).append(k)
    out = [None] * len(entries)
    for ks in by_len.values():
        _, paths = decode_many([entries[k].symbol for k in ks], np.stack([entries[k].observations for k in ks]),
                               complete_pass=complete_pass)
        for i, k in enumerate(ks):
            out[k] = paths[i]
    return out


def align_rate_angles(motion, columns) -> np.ndarray:
    """Columns of ``motion`` over one period at :data:`imitlab.alignment.ALIGN_RATE_HZ`: (K, L)."""
    L = max(4, int(round(len(motion) / motion.rate_hz * ALIGN_RATE_HZ)))
    return _resampled(np.asarray(motion.q[:, columns], float).T, L)


def phase_maps(entries, paths, lags, pos_align, n_obs: int, n_states: int, *, complete_pass: bool,
               scale=None):
    """λ_recog's alignment refined on the angles, and how much of A it leaves unexplained.

    Parameters
    ----------
    entries : list of LearnedMotion
        λ_recog and ξ_recog of each row.
    paths : (K, T_A)
        Q_A^recog of the observation as scored (started ``lags`` frames later).
    lags : (K,)
        the reading :func:`decode_best` kept's lags.
    pos_align : (K, L)
        A's angles over one period at :data:`~imitlab.alignment.ALIGN_RATE_HZ` (:func:`align_rate_angles`).
    n_obs : int
        T_A.

    Returns
    -------
    phase : ndarray (K, L)
        For each of L frames over A's period, the frame (of L over recog's period, fractional and
        unwrapped) that it shows.
    residual : ndarray (K,)
        :func:`imitlab.alignment.aligned_residual` along it.
    """
    pos_align = np.atleast_2d(pos_align)
    K, L = pos_align.shape
    if not K:
        return np.zeros((0, L)), np.zeros(0)
    r_paths = own_paths(entries, complete_pass=complete_pass)
    r_period = period_table([e.primitive for e in entries])  # (n_dense, K): one period of each recog
    r = _resampled(r_period.T, L)  # (K, L), recog played over A's period
    u = np.arange(L) * (n_obs / L)  # A's frames at the observation rate
    coarse = np.empty((K, L))
    for k, e in enumerate(entries):
        lag = int(lags[k])
        rot = (u + lag) % n_obs  # where frame u of A falls in the observation as scored
        m = state_map(np.asarray(paths[k])[None], r_paths[k][None], n_states, rot)[0] * (L / e.n_obs)
        coarse[k] = np.where(u + lag >= n_obs, m + L, m)  # unwrapped: one pass over recog's period
    phase = refine(pos_align, r, coarse, ALIGN_RATE_HZ)
    residual, _, _ = aligned_residual(pos_align, r, phase, smooth=int(round(NOISE_SMOOTH_S * ALIGN_RATE_HZ)))
    return phase, residual


def shape_check(entries, paths, lags, pos_align, n_obs: int, config) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The shape check of recognition (``config.shape_tolerance``, beyond the paper) of candidate rows:
    each λ_recog's alignment refined on A's angles (:func:`phase_maps`) and whether the best affine copy
    of recog along it leaves more of A unexplained than the tolerance allows.

    Returns ``(phase (K, L), residual (K,), refused (K,) of bool)``; with a tolerance of 0 nothing is
    refused."""
    pos_align = np.atleast_2d(pos_align)
    phase, residual = phase_maps(entries, paths, lags, pos_align, n_obs, config.n_states,
                                 complete_pass=config.complete_pass)
    refused = np.zeros(len(residual), dtype=bool) if config.shape_tolerance <= 0 else \
        ~(residual <= config.shape_tolerance)
    return phase, residual, refused
