"""Which part of a learned motion each moment of an instructed one matches: the phase map.

Beyond the paper.  The modifying part of the paper (eq. 12–14) plays a learned motion with one
constant tempo, τ^recog→A = T_A / T_recog, so that a performance that starts late, keeps an uneven
tempo or pauses is reproduced out of step.  But the recognising part already aligned the two: the
Viterbi path Q_A^recog of eq. 8 puts every observed frame of A in a state of λ_recog, and the same
λ's path of recog's own observation says which stretch of recog each state stands for.  So:

1. :func:`state_map` — the recogniser's alignment as a map from A's time to recog's time: the
   start of each state in A maps onto its start in recog, linearly in between (a frame or so of
   resolution: a state lasts about T / N).
2. :func:`refine` — that map refined on the angles themselves, within a band around it, by dynamic
   time warping (:func:`banded_dtw`) at the recording rate, then smoothed: the phase map.
3. :func:`aligned_residual` — how much of A's motion the best affine copy of recog, played along
   the phase map, leaves unexplained (the recognising part's shape check).

A rhythmic motion has no privileged start: :func:`cyclic_lag` finds by circular cross-correlation
where in its cycle an instructed motion starts against a learned one, and the recognising part
scores the observation started there as well (``imitlab.imitator``).

Everything here is numpy, batched over rows (joints): row k of every argument belongs together.
"""

from __future__ import annotations

import numpy as np

from .ties import first_min

__all__ = ["state_bounds", "state_map", "cyclic_lag", "rolled_rows", "banded_dtw", "refine", "aligned_residual",
           "moving_average", "ALIGN_RATE_HZ", "BAND_S", "SMOOTH_S", "MAX_STEP"]

#: The rate the phase map is refined at, frames per second (the recordings' and the DMP's rate).
ALIGN_RATE_HZ = 50.0
#: Two warping paths whose summed costs (in units of each signal's spread) differ by less than this are
#: tied, and the one with the smaller steps is kept (:mod:`imitlab.ties`).
PATH_TIE = 1e-9
#: What a frame of a warp away from the steady tempo costs in :func:`banded_dtw`, degrees: far below any
#: difference of angles that matters, far above the sensor noise's effect on a joint at rest.
STEP_COST_DEG = 0.05
#: Rounds of :func:`refine`: the affine fit along the map, then the warp, in turn.
REFINE_ROUNDS = 2
#: The shape check compares A averaged over this long, seconds (a tenth of a second: sensor noise
#: averages out, a motion of the exercises' pace does not).
NOISE_SMOOTH_S = 0.1
#: Half-width of the band around the recogniser's map that the refinement searches, seconds: a state
#: of λ lasts about 0.28 s (5.6 s over 20 states), and the map is right to within a frame or two.
BAND_S = 0.25
#: The recogniser's map is smoothed over this long before the band is laid around it, and the refined
#: map over a tenth of it, seconds.
SMOOTH_S = 0.3
#: The refined map advances recog by at most this many frames per frame of A (and at least 0): A may
#: be up to this much faster than recog locally, or pause.
MAX_STEP = 2


def state_bounds(paths, n_states: int) -> np.ndarray:
    """Where each state of a left-to-right path begins: (K, N + 1) frame indices, the last being T.

    A state the path never visits (possible only where the path may skip) begins where the next one does."""
    paths = np.atleast_2d(np.asarray(paths, dtype=np.int64))
    K, T = paths.shape
    out = np.full((K, n_states + 1), T, dtype=float)
    for s in range(n_states - 1, -1, -1):
        hit = paths == s
        first = np.where(hit.any(axis=1), hit.argmax(axis=1), -1)
        out[:, s] = np.where(first >= 0, first, out[:, s + 1])
    return out


def state_map(path_a, path_r, n_states: int, t_a):
    """The recogniser's alignment as a map of A's time onto recog's, in frames of each.

    Parameters
    ----------
    path_a : array_like (K, T_A)
        Q_A^recog, the Viterbi path of A's observation under λ_recog (eq. 8).
    path_r : array_like (K, T_r)
        The Viterbi path of recog's own observation under λ_recog.
    t_a : array_like (M,)
        A's times, in A's observation frames (may be fractional).

    Returns
    -------
    ndarray (K, M)
        recog's time, in recog's observation frames, for each time of ``t_a``: state s's first frame in
        A maps onto its first frame in recog, linearly in between.
    """
    a = state_bounds(path_a, n_states)
    r = state_bounds(path_r, n_states)
    t_a = np.asarray(t_a, dtype=float)
    return np.stack([np.interp(t_a, a[k], r[k]) for k in range(len(a))])


def moving_average(x, width: int, axis: int = -1) -> np.ndarray:
    """Centred moving average over ``width`` samples (odd), the ends continued by reflection about
    the end value (a straight line stays straight)."""
    x = np.asarray(x, dtype=float)
    width = int(width) | 1
    if width <= 1:
        return x.copy()
    half = width // 2
    x = np.moveaxis(x, axis, -1)
    lo = 2 * x[..., :1] - x[..., 1:half + 1][..., ::-1]
    hi = 2 * x[..., -1:] - x[..., -half - 1:-1][..., ::-1]
    ext = np.concatenate([lo, x, hi], axis=-1)
    c = np.cumsum(np.concatenate([np.zeros(ext.shape[:-1] + (1,)), ext], axis=-1), axis=-1)
    out = (c[..., width:] - c[..., :-width]) / width
    return np.moveaxis(out, -1, axis)


def cyclic_lag(a, r) -> np.ndarray:
    """Where in its cycle ``a`` starts against ``r``: the lag k (frames, 0 … T − 1) that maximises
    the circular cross-correlation Σ_t (a_t − ā)(r_(t+k) − r̄), row by row.

    ``a`` and ``r`` are (K, T), one period each, sampled at the same number of frames."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    r = np.atleast_2d(np.asarray(r, dtype=float))
    fa = np.fft.rfft(a - a.mean(axis=1, keepdims=True), axis=1)
    fr = np.fft.rfft(r - r.mean(axis=1, keepdims=True), axis=1)
    xc = np.fft.irfft(np.conj(fa) * fr, n=a.shape[1], axis=1)
    # the first of the lags within a relative 1e-9 of the best (a lag that wins by a last bit is no lag)
    return np.argmax(xc >= xc.max(axis=1, keepdims=True) - 1e-9 * np.abs(xc).max(axis=1, keepdims=True), axis=1)


def rolled_rows(X, shifts) -> np.ndarray:
    """Row k of X (K, T) rolled by ``shifts[k]`` frames: ``np.roll(X[k], shifts[k])`` for every row at
    once (a row read from another start in its cycle, :func:`cyclic_lag`'s lag)."""
    X = np.asarray(X)
    n = X.shape[1]
    return np.take_along_axis(X, (np.arange(n)[None, :] - np.asarray(shifts, dtype=np.int64)[:, None]) % n, axis=1)


def banded_dtw(a, r, centre, half: int, max_step: int = MAX_STEP, step_cost: float = STEP_COST_DEG) -> np.ndarray:
    """Dynamic time warping of each row of ``a`` onto the cyclic ``r`` within a band.

    Parameters
    ----------
    a : array_like (K, T)
        The instructed angles.
    r : array_like (K, R)
        One period of the learned angles (indices wrap around).
    centre : array_like (K, T)
        For every frame of ``a``, where in ``r`` the band is centred (unwrapped, may exceed R).
    half : int
        The band: ``round(centre) ± half``.
    max_step : int
        The path advances in ``r`` by 0 … ``max_step`` frames per frame of ``a``.
    step_cost : float
        Added for every frame the path advances more or less than one: where the angles do not tell
        (a joint at rest) the path keeps a steady tempo.

    Returns
    -------
    ndarray (K, T)
        The index in ``r`` (unwrapped) that each frame of ``a`` is matched with, minimising the summed
        |a − r| along the path.  Where no path stays in the band, the band's centre.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    r = np.atleast_2d(np.asarray(r, dtype=float))
    K, T = a.shape
    R = r.shape[1]
    base = np.rint(np.atleast_2d(centre)).astype(np.int64)  # (K, T)
    offs = np.arange(-half, half + 1)
    W = len(offs)
    rows = np.arange(K)[:, None]

    def cost(i):
        return np.abs(a[:, i:i + 1] - r[rows, (base[:, i:i + 1] + offs) % R])

    D = cost(0)
    back = np.zeros((T, K, W), dtype=np.int8)
    cols = np.arange(W)[None, :]
    for i in range(1, T):
        shift = (base[:, i] - base[:, i - 1])[:, None]  # column c at i is column c + shift − step at i − 1
        best = np.full((K, W), np.inf)
        arg = np.zeros((K, W), dtype=np.int8)
        for step in range(max_step + 1):
            c = cols + shift - step
            ok = (c >= 0) & (c < W)
            cand = np.where(ok, np.take_along_axis(D, np.clip(c, 0, W - 1), axis=1), np.inf)
            cand = cand + step_cost * abs(step - 1)  # the steady tempo unless the angles say otherwise
            better = cand < best - PATH_TIE  # ties (imitlab.ties): the smallest step
            best = np.where(better, cand, best)
            arg = np.where(better, step, arg)
        D = best + cost(i)
        back[i] = arg
    out = base.astype(float)
    found = np.isfinite(D).any(axis=1)
    k = first_min(np.where(np.isfinite(D), D, np.inf), PATH_TIE, axis=1)
    path = np.empty((K, T), dtype=np.int64)
    for i in range(T - 1, -1, -1):
        path[:, i] = base[:, i] + offs[k]
        if i:
            k = k + (base[:, i] - base[:, i - 1]) - back[i, np.arange(K), k]
            k = np.clip(k, 0, W - 1)
    out[found] = path[found]
    return out


def refine(a, r_period, coarse, rate_hz: float, *, band_s: float = BAND_S, smooth_s: float = SMOOTH_S,
           rounds: int = REFINE_ROUNDS) -> np.ndarray:
    """The phase map: the recogniser's coarse map refined on the angles.

    recog is compared with A under the affine change (gain about recog's mean, and a shift) that fits A
    best along the current map (least squares, the gain within [1/4, 4] as r0's), so that a smaller or
    larger, moved copy is aligned as the original is; the fit and the warp are found in turn,
    ``rounds`` times, within a band of ``band_s`` around the (smoothed) recogniser's map.

    Parameters
    ----------
    a : array_like (K, T)
        The instructed angles at ``rate_hz``.
    r_period : array_like (K, R)
        One period of each learned motion's angles, sampled at R = T frames (recog played at A's
        duration).
    coarse : array_like (K, T)
        The recogniser's map (:func:`state_map`) in frames of ``r_period`` (unwrapped).

    Returns
    -------
    ndarray (K, T)
        For every frame of A, the (fractional, unwrapped) frame of ``r_period`` it shows.
    """
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=float)))  # (row sums as a lone row's)
    r = np.ascontiguousarray(np.atleast_2d(np.asarray(r_period, dtype=float)))
    centre = moving_average(np.atleast_2d(coarse), int(round(smooth_s * rate_hz)))
    phase = centre
    half = max(1, int(round(band_s * rate_hz)))
    for _ in range(max(1, int(rounds))):
        g, sh = affine_fit(a, _sample_cyclic(r, phase))
        path = banded_dtw(a, sh[:, None] + g[:, None] * r, centre, half)
        phase = moving_average(path, max(1, int(round(smooth_s * rate_hz / 3))))
    return phase


def affine_fit(a, b) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the gain g (least squares, within [1/4, 4]; 1 where b does not move) and shift s with
    a ≈ s + g b."""
    am, bm = a.mean(axis=1, keepdims=True), b.mean(axis=1, keepdims=True)
    var = ((b - bm) ** 2).mean(axis=1)
    cov = ((a - am) * (b - bm)).mean(axis=1)
    ok = var > 1e-9
    g = np.where(ok, np.clip(cov / np.where(ok, var, 1.0), 1 / MAX_GAIN, MAX_GAIN), 1.0)
    return g, am[:, 0] - g * bm[:, 0]


def aligned_residual(a, r_period, phase, smooth: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How much of A the best affine copy of recog along the phase map leaves unexplained.

    The copy is ``mean_A + g (R(φ) − mean R(φ))`` with g the ratio of the spreads (as the modifying
    part scales r0); the residual is its mean absolute difference from A (eq. 16) divided by A's mean
    absolute deviation from its mean, at least :data:`RESIDUAL_FLOOR_DEG` (a still joint is not
    divided by its noise).  ``smooth`` > 1 first averages A over that many frames (wrapping around),
    so that sensor noise does not count as a difference of shape.

    Returns
    -------
    residual : ndarray (K,)
        0: A is recog, time-warped and scaled; 1: the copy explains no more than A's mean does.
    error_deg : ndarray (K,)
        The copy's eq. 16 error, degrees.
    gain : ndarray (K,)
    """
    a = np.ascontiguousarray(np.atleast_2d(np.asarray(a, dtype=float)))  # (row sums as a lone row's)
    if smooth:  # the shape, not the sensor noise: A over a tenth of a second
        a = _smooth_cyclic(a, smooth)
    along = _sample_cyclic(np.atleast_2d(r_period), np.atleast_2d(phase))
    g = _spread_ratio(a, along)
    copy = a.mean(axis=1, keepdims=True) + g[:, None] * (along - along.mean(axis=1, keepdims=True))
    err = np.abs(copy - a).mean(axis=1)
    mad = np.abs(a - a.mean(axis=1, keepdims=True)).mean(axis=1)
    return err / np.maximum(mad, RESIDUAL_FLOOR_DEG), err, g


#: The least spread :func:`aligned_residual` divides by, degrees: the potentiometer noise of a still
#: joint (0.1°) and the tremor of a held pose are far below it, a driving joint's swing far above.
RESIDUAL_FLOOR_DEG = 2.0
#: The amplitude change the modifying part makes at most (r0 scaled within [1/4, 4]).
MAX_GAIN = 4.0


def _smooth_cyclic(x, width: int) -> np.ndarray:
    """Centred moving average of each row over ``width`` samples (odd), wrapping around the period."""
    width = int(width) | 1
    half = width // 2
    ext = np.concatenate([x[:, -half:], x, x[:, :half]], axis=1) if half else x
    c = np.cumsum(np.concatenate([np.zeros((x.shape[0], 1)), ext], axis=1), axis=1)
    return (c[:, width:] - c[:, :-width]) / width


def _spread_ratio(a, b) -> np.ndarray:
    sa, sb = a.std(axis=1), b.std(axis=1)
    ok = (sa > 1e-9) & (sb > 1e-9)
    return np.where(ok, np.clip(sa / np.where(ok, sb, 1.0), 1 / MAX_GAIN, MAX_GAIN), 1.0)


def _sample_cyclic(r, x) -> np.ndarray:
    """Row k of ``r`` (K, R), periodic, linearly interpolated at the fractional indices ``x[k]``."""
    R = r.shape[1]
    i0 = np.floor(x).astype(np.int64)
    f = x - i0
    rows = np.arange(r.shape[0])[:, None]
    lo, hi = r[rows, i0 % R], r[rows, (i0 + 1) % R]
    return lo + (hi - lo) * f
