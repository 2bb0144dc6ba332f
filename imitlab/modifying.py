"""The modifying part (paper §III-C, eq. 10–15): a learned motion reused for an instructed one.

One named function per equation or reading; :func:`modify_many` composes them for many joints at
once and :func:`modify` is its one-joint case.  In the order of the paper:

===============================  ===========================================================
:func:`expected_elements`        eq. 10: E_A, λ_recog's mean element along Q_A^recog
:func:`tau_scale`                eq. 14: τ^recog→A = τ_recog · T_A / T_recog
:func:`observed_amplitude`       beyond eq. 12: r0 and the mean from A's observed spread and mean
:func:`phase_shift`              beyond the paper: recog's phase aligned within a quarter frame
:func:`warp_from_phase`          beyond the paper: a phase that follows the instruction
:func:`reference_elements`       eq. 11: D_recog, under the reading of ``config.reference``
:func:`offsets`                  eq. 13: Y_m from E_A − D_recog (additive, median, average)
:func:`modified_primitive`       eq. 12: ξ_recog→A
===============================  ===========================================================

Every function takes its joints as rows (K of them) and reduces each row by itself, so a joint's
result does not depend on the others in the batch (``modify_many`` of K joints is ``modify`` of each,
to the bit).  docs/readings.md says what each reading is and why it is the default.
"""

from __future__ import annotations

import numpy as np

from .alignment import rolled_rows
from .config import ImitatorConfig
from .dmp import PrimitiveData, period_table, rollout, sample_periodic
from .elements import MotionElements
from .errors import ConfigError
from .joints import limit_arrays
from .memo import current, lookup
from .symbols import decode_many
from .ties import DEG_TIE, first_min

__all__ = ["expected_elements", "tau_scale", "observed_amplitude", "phase_shift", "warp_from_phase",
           "reference_elements", "offsets", "modified_primitive", "modify", "modify_many", "prefill_references",
           "smooth_periodic", "median_periodic", "interp_periodic", "PHASE_ALIGN_FRAMES"]

#: How far the modifying part may shift a primitive's phase (``phase_align``), in observation frames.
PHASE_ALIGN_FRAMES = 0.25


# -- periodic sequences ----------------------------------------------------------------------------
def smooth_periodic(x, width: float) -> np.ndarray:
    """Centred moving average over ``width`` frames (fractional widths allowed), wrapping around
    the period (the last axis: ``x`` may hold several sequences of one length, one a row)."""
    x = np.asarray(x, dtype=float)
    if width <= 1:
        return x.copy()
    half = width / 2
    k = np.arange(-int(np.ceil(half)), int(np.ceil(half)) + 1)
    w = np.clip(half + 0.5 - np.abs(k), 0, 1)
    w /= w.sum()
    n = x.shape[-1]
    if n <= len(k):
        return np.repeat(np.ascontiguousarray(x).mean(axis=-1, keepdims=True), n, axis=-1)
    m = int(k[-1])
    wrapped = np.concatenate([x[..., n - m:], x, x[..., :m]], axis=-1)  # x[t + shift] at column m + t + shift
    out = np.zeros(x.shape)
    for shift, wk in zip(k, w, strict=True):  # tap by tap: one order of the sum for every row
        if wk:
            out += wk * wrapped[..., m + shift:m + shift + n]
    return out


def median_periodic(x, width: float) -> np.ndarray:
    """Centred running median over the odd number of frames nearest ``width`` (at least 3), wrapping
    around the period (the last axis, as :func:`smooth_periodic`): a difference that lasts less than
    half the window is dropped."""
    x = np.asarray(x, dtype=float)
    k = max(3, int(round(width)) // 2 * 2 + 1)
    n = x.shape[-1]
    if n < k or width <= 1:
        return x.copy()
    half = k // 2
    return np.median(x[..., (np.arange(n)[:, None] + np.arange(-half, half + 1)) % n], axis=-1)


def interp_periodic(x, xp, fp, period: float) -> np.ndarray:
    """``np.interp(x[k], xp, fp[k], period=period)`` for every row k at once, to the bit.

    Parameters
    ----------
    x : array_like (K, M)
    xp : array_like (T,), increasing
    fp : array_like (K, T)
    """
    x = np.asarray(x, dtype=float) % period  # what np.interp does with a period, step by step
    xp = np.asarray(xp, dtype=float) % period
    order = np.argsort(xp)
    xp = xp[order]
    fp = np.asarray(fp, dtype=float)[:, order]
    xp = np.concatenate((xp[-1:] - period, xp, xp[0:1] + period))
    fp = np.concatenate((fp[:, -1:], fp, fp[:, 0:1]), axis=1)
    j = np.clip(np.searchsorted(xp, x, side="right") - 1, 0, len(xp) - 2)  # xp[j] <= x < xp[j + 1]
    rows = np.arange(fp.shape[0])[:, None]
    f0, f1 = fp[rows, j], fp[rows, j + 1]
    slope = (f1 - f0) / (xp[j + 1] - xp[j])
    return np.where(xp[j] == x, f0, slope * (x - xp[j]) + f0)


# -- the equations ---------------------------------------------------------------------------------
def expected_elements(entries, states, levels) -> list:
    """Eq. 10: e_Ai = Σ_j b_q(u_j) θ_u_j along each Viterbi path Q_A^recog (one per joint)."""
    return [e.symbol.expected_elements(s, lv) for e, s, lv in zip(entries, states, levels, strict=True)]


def tau_scale(entries, n_obs: int, config: ImitatorConfig, duration_s: float | None) -> list:
    """Eq. 14: the factor τ^recog→A / τ_recog = T_A / T_recog of each joint.

    ``tau_from="seconds"`` (with ``duration_s``): the two durations in seconds; otherwise the ratio of
    observation frames n_obs / T_recog (the paper's frame counts, which round)."""
    if config.tau_from == "seconds" and duration_s is not None:
        return [float(duration_s) / e.primitive.period for e in entries]
    return [n_obs / e.n_obs for e in entries]


def observed_amplitude(pos, pos_recog, y_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Beyond eq. 12: A's amplitude about its mean against recog's, and A's mean.

    Parameters
    ----------
    pos : (K, T)
        Pos_A at the observation rate.
    pos_recog : (K, T)
        Pos_recog^imit with the modified τ, observed where A was.
    y_m : (K,)
        recog's offsets.

    Returns
    -------
    gain : (K,)
        std Pos_A / std Pos_recog^imit within [1/4, 4] (1 where either is still): the factor of r0.
    shift : (K,)
        What moves recog's mean, once scaled, to A's: the constant part of Y_m.
    scaled : (K, T)
        Pos_recog^imit with that amplitude and mean.
    """
    P, R = np.asarray(pos, float), np.asarray(pos_recog, float)
    ym = np.asarray(y_m, float)[:, None]
    sd_a, sd_r = P.std(axis=1), R.std(axis=1)  # every statistic over one joint's row
    ok = (sd_a > 1e-9) & (sd_r > 1e-9)
    g = np.where(ok, np.clip(sd_a / np.where(ok, sd_r, 1.0), 0.25, 4.0), 1.0)
    scaled = ym + g[:, None] * (R - ym)
    sh = P.mean(axis=1) - scaled.mean(axis=1)
    return g, sh, scaled + sh[:, None]


def phase_shift(dense, period: float, pos, joints, obs_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Beyond the paper: the phase shift t0 within ± :data:`PHASE_ALIGN_FRAMES` of an observation frame
    (11 candidates) at which recog's period, ``dense`` (n_dense, G), is closest to Pos_A (eq. 16).

    The observation fixes A's phase only to within half a frame.  Candidates whose errors tie
    (:data:`imitlab.ties.DEG_TIE`) go to the earliest.  Returns ``(t0 (G,), Pos_recog^imit (T, G)
    at t0)``."""
    P = np.asarray(pos, float)  # (G, T_A)
    n_obs = P.shape[1]
    t_obs = np.arange(n_obs) / obs_rate_hz
    half = PHASE_ALIGN_FRAMES / obs_rate_hz
    cands = np.linspace(-half, half, 11)
    lo, hi = limit_arrays(joints)
    at = (t_obs[None, :] + cands[:, None]).ravel()
    G = dense.shape[1]
    cand = np.clip(sample_periodic(dense, period, at), lo, hi).reshape(len(cands), n_obs, G)
    dev = np.ascontiguousarray(np.abs(P[:, None, :] - cand.transpose(2, 0, 1)))  # (G, candidates, T_A)
    errs = dev.mean(axis=2)  # eq. 16 of each shift, each over its own row
    best = cands[first_min(errs, DEG_TIE, axis=1)]
    shifted = sample_periodic(dense, period, t_obs[:, None] + best[None, :])
    return best, shifted


def warp_from_phase(phase_frames, period: float) -> np.ndarray:
    """Beyond the paper: the per-frame phase shift of a primitive whose phase follows the instruction.

    ``phase_frames`` (K, L): for each of L frames spread evenly over A's period, the (unwrapped,
    fractional) frame of recog's period, sampled at L frames, that it shows
    (:func:`imitlab.alignment.refine`).  Returns (K, L): seconds to add to t at each frame (the
    ``warp`` of :class:`~imitlab.dmp.PrimitiveData`), so that the rollout at time t shows the limit cycle
    at t + warp(t)."""
    ph = np.atleast_2d(np.asarray(phase_frames, dtype=float))
    L = ph.shape[1]
    return (ph - np.arange(L)[None, :]) * (period / L)


def reference_elements(entries, joints, pos_recog, n_obs: int, config: ImitatorConfig,
                       elements: MotionElements, levels, lags=None) -> list:
    """Eq. 11: D_recog of each joint, under the reading ``config.reference``.

    ``"nearest"``: eq. 11 as printed, the nearest element angles of Pos_recog^imit.  ``"expected"``:
    Pos_recog^imit observed and decoded as A is (eq. 7, 8), its expected elements (eq. 10), one batched
    Viterbi.  ``"recorded"``: the element vector λ_recog was trained on, stretched to T_A frames and
    decoded (kept in the running memo, :mod:`imitlab.memo`, per (λ_recog, O_recog, T_A))."""
    K = len(entries)
    if config.reference == "nearest":
        return [elements.quantised_angles(pos_recog[k][:, None], [joints[k]])[:, 0] for k in range(K)]
    if config.reference == "expected":
        lags = [0] * K if lags is None else lags
        O_r = elements.quantise(np.column_stack(pos_recog), joints).T
        O_r = rolled_rows(O_r, lags)  # decoded from recog's start
        _, paths = decode_many([e.symbol for e in entries], O_r, complete_pass=config.complete_pass)
        paths = rolled_rows(np.asarray(paths), -np.asarray(lags))  # back in A's frame order
        return [e.symbol.expected_elements(path, lv) for e, path, lv in zip(entries, paths, levels, strict=True)]
    def recorded(entry, lv):
        _, path_recog = entry.symbol.decode(_stretched(entry, n_obs), complete_pass=config.complete_pass)
        return entry.symbol.expected_elements(path_recog, lv)

    return [lookup(_reference_key(e, n_obs, config, lv), lambda e=e, lv=lv: recorded(e, lv))
            for e, lv in zip(entries, levels, strict=True)]


def _stretched(entry, n_obs: int) -> np.ndarray:
    """O_recog, the element vector λ_recog was trained on, stretched to T_A frames."""
    return entry.observations[np.minimum((np.arange(n_obs) / (n_obs / entry.n_obs)).astype(int),
                                         len(entry.observations) - 1)]


def _reference_key(entry, n_obs: int, config: ImitatorConfig, levels) -> tuple:
    """What the recorded D_recog depends on, by content: λ_recog, O_recog, T_A, the pass and the levels."""
    s = entry.symbol
    return ("modifying.D", s.startprob_.tobytes(), s.transmat_.tobytes(), s.emissionprob_.tobytes(),
            np.asarray(entry.observations).tobytes(), n_obs, config.complete_pass, np.asarray(levels).tobytes())


def offsets(E, D, n_obs: int, config: ImitatorConfig, centred) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 13: E_A − D_recog of every joint (rows), through a running median and an average over
    ``config.offset_window`` states' length; the rows in ``centred`` (where A's observed mean already
    set the constant part) lose their mean.  Returns ``(raw, smoothed)``, both (K, T_A)."""
    raw = np.stack(E) - np.stack(D)
    width = config.offset_window * n_obs / config.n_states
    delta = smooth_periodic(median_periodic(raw, width) if config.offset_median else raw, width)
    centred = list(centred)
    if centred:
        delta[centred] -= delta[centred].mean(axis=1, keepdims=True)
    return raw, delta


def modified_primitive(xi: PrimitiveData, scale: float, delta, shift: float, r0: float, t0: float,
                       config: ImitatorConfig, warp=None) -> PrimitiveData:
    """Eq. 12: ξ_recog→A = {W_recog, r0, τ^recog→A, Y_m^recog→A}: τ scaled (eq. 14), Y_m = y_m^recog +
    A's mean shift + (E_A − D_recog) (eq. 13, additive) or E_A − D_recog alone (literal), and the
    phase (``t0``, ``warp``) beyond the paper."""
    y_m = xi.y_m + shift + delta if config.offset == "additive" else delta
    return xi.replace(tau=xi.tau * scale, y_m=y_m, r0=r0, t0=t0, warp=warp)


# -- composed ------------------------------------------------------------------------------------
def modify(entry, states, n_obs: int, joint: str, config: ImitatorConfig, elements: MotionElements,
           *, pos=None, duration_s: float | None = None, phase=None, lag: int = 0, rescale=None):
    """ξ_recog → ξ_recog→A for one joint (eq. 10–14): :func:`modify_many` of one.

    Parameters
    ----------
    entry : LearnedMotion
        (λ_recog, ξ_recog) and recog's observation.
    states : array_like (T_A,)
        Q_A^recog, the Viterbi path of O_A under λ_recog (eq. 8).
    n_obs : int
        T_A, frames of A at the observation rate.
    pos : array_like (T_A,), optional
        Pos_A at the observation rate; needed by ``amplitude="observed"``.
    duration_s : float, optional
        A's duration in seconds (eq. 14 with ``tau_from="seconds"``).
    phase : array_like (L,), optional
        The phase map (:func:`imitlab.alignment.refine`): recog's frame, of L over its period, that each
        of L frames over A's period shows.  Given, the modified phase follows it (``warp``) instead of
        the constant τ and the quarter-frame alignment.
    lag : int, optional
        Where in recog's cycle A starts (:func:`imitlab.recognising.decode_best`): A's frame t shows
        recog's frame t + lag.
    rescale : tuple, optional
        ``(gain, A's mean, recog's mean)`` where recognition read A at recog's amplitude.

    Returns
    -------
    xi : PrimitiveData
        ξ_recog→A.
    steps : dict
        ``states``, ``E`` (eq. 10), ``D`` (eq. 11), ``offset_raw``, ``offset``, ``tau_scale``,
        ``amplitude_gain``, ``mean_shift``, ``phase_shift_s`` and, for the readings that generate recog,
        ``pos_recog`` (Pos_recog^imit as modified, at the observation rate).
    """
    out = modify_many([entry], [states], n_obs, [joint], config, elements, pos=[pos], duration_s=duration_s,
                      phases=[phase], lags=[lag], rescales=[rescale])
    return out[0]


def modify_many(entries, states, n_obs: int, joints, config: ImitatorConfig, elements: MotionElements,
                *, pos=None, duration_s: float | None = None, phases=None,
                lags=None, rescales=None) -> list:
    """:func:`modify` of many joints observed with the same T_A, batched; the same results as
    :func:`modify` one by one.  ``pos`` and ``phases`` are per joint (each may be None); ``lags`` per
    joint: where in recog's cycle A starts (:func:`imitlab.recognising.decode_best`), 0 by default;
    ``rescales`` per joint: None, or ``(gain, A's mean, recog's mean)`` where recognition read A at
    recog's amplitude (then eq. 11 reads Pos_recog^imit the same way, and E_A − D_recog is scaled back).

    Returns a list of ``(xi, steps)``, one per joint, in order."""
    entries, states, joints = list(entries), list(states), list(joints)
    K = len(entries)
    if not (len(states) == len(joints) == K):
        raise ConfigError(f"modify_many needs one path and one joint per entry: {K} entries, "
                         f"{len(states)} paths, {len(joints)} joints")
    pos = [None] * K if pos is None else [None if p is None else np.asarray(p, dtype=float) for p in pos]
    phases = [None] * K if phases is None else list(phases)
    lags = [0] * K if lags is None else [int(x) for x in lags]
    rescales = [None] * K if rescales is None else list(rescales)
    if not K:
        return []
    xis = [e.primitive for e in entries]
    levels = [elements.angles(j) for j in joints]
    E = expected_elements(entries, states, levels)  # eq. 10
    scale = tau_scale(entries, n_obs, config, duration_s)  # eq. 14
    r0 = [xi.r0 for xi in xis]
    gain, shift = [1.0] * K, [0.0] * K
    # A's frame t shows recog's frame t + lag: with the constant tempo, the primitive starts lag frames in
    t0 = [lag / config.obs_rate_hz if phases[k] is None else 0.0 for k, lag in enumerate(lags)]
    warps = [None] * K
    pos_recog = [None] * K
    steps = [{} for _ in range(K)]
    if config.reference != "recorded" or config.amplitude == "observed":  # Pos_recog^imit, as A is observed
        pos_recog = _recog_as_modified(xis, scale, n_obs, joints, config, pos, phases, lags, warps, t0, gain, shift,
                                       r0)
        for k in range(K):
            steps[k]["pos_recog"] = pos_recog[k]
    read = [p if r is None or p is None else r[2] + r[0] * (p - r[1]) for p, r in zip(pos_recog, rescales, strict=True)]
    D = reference_elements(entries, joints, read, n_obs, config, elements, levels, lags)  # eq. 11
    for k, xi in enumerate(xis):
        if config.amplitude == "spread":  # the amplitude follows E_A's spread against D_recog's
            sd, se = float(np.std(D[k])), float(np.std(E[k]))
            gain[k] = float(np.clip(se / sd, 0.25, 4.0)) if sd > 1e-9 and se > 1e-9 else 1.0
            D[k] = D[k].mean() + gain[k] * (D[k] - D[k].mean())  # recog as it will be generated with the new r0
            r0[k] = xi.r0 * gain[k]
    centred = [k for k in range(K) if pos[k] is not None] if config.amplitude == "observed" else []
    raw_all, delta_all = offsets(E, D, n_obs, config, centred)  # eq. 13
    for k, r in enumerate(rescales):
        if r is not None:  # E_A and D_recog read at recog's amplitude: their difference back at A's
            raw_all[k] /= r[0]
            delta_all[k] /= r[0]
    _to_primitive_phase(delta_all, xis, scale, t0, warps, n_obs, config.obs_rate_hz)
    out = []
    for k, xi in enumerate(xis):
        xi_mod = modified_primitive(xi, scale[k], delta_all[k], shift[k], r0[k], t0[k], config, warps[k])  # eq. 12
        steps[k].update({"states": states[k], "E": E[k], "D": D[k], "offset_raw": raw_all[k], "offset": delta_all[k],
                         "tau_scale": scale[k], "amplitude_gain": gain[k], "mean_shift": shift[k],
                         "phase_shift_s": t0[k]})
        out.append((xi_mod, steps[k]))
    return out


def _recog_as_modified(xis, scale, n_obs, joints, config, pos, phases, lags, warps, t0, gain, shift, r0) -> list:
    """Pos_recog^imit of every joint as ξ_recog→A will generate it, observed where A was: the modified τ
    (and the phase map, filling ``warps``), A's amplitude and mean (``amplitude="observed"``, filling
    ``gain``, ``shift``, ``r0``), the quarter-frame phase alignment (filling ``t0``); within the joints'
    ranges."""
    K = len(xis)
    raw = _generated(xis, scale, n_obs, config, phases, warps, t0)
    ym = np.array([float(xi.y_m) for xi in xis])
    seen = [k for k in range(K) if pos[k] is not None]
    if config.amplitude == "observed" and seen:
        g, sh, scaled = observed_amplitude(np.stack([pos[k] for k in seen]), np.stack([raw[k] for k in seen]), ym[seen])
        for i, k in enumerate(seen):
            raw[k] = scaled[i]
            gain[k], shift[k], r0[k] = float(g[i]), float(sh[i]), xis[k].r0 * float(g[i])
    align = ([k for k in seen if phases[k] is None and not lags[k]]
             if config.phase_align and config.offset_mode == "output" else [])
    by_period: dict = {}
    for k in align:
        by_period.setdefault(xis[k].period * scale[k], []).append(k)
    for period, ks in by_period.items():  # one period table per period (a motion's joints share it)
        g, sh = np.array([gain[k] for k in ks]), np.array([shift[k] for k in ks])
        dense = ym[ks] + g * (period_table([xis[k] for k in ks]) - ym[ks]) + sh  # as A's amplitude and mean
        best, shifted = phase_shift(dense, period, np.stack([pos[k] for k in ks]), [joints[k] for k in ks],
                                    config.obs_rate_hz)
        for i, k in enumerate(ks):
            t0[k] = float(best[i])
            if best[i] != 0:
                raw[k] = shifted[:, i]
    lo, hi = limit_arrays(joints)
    return [np.clip(raw[k], lo[k], hi[k]) for k in range(K)]


def _generated(xis, scale, n_obs, config, phases, warps, t0) -> list:
    """Pos_recog^imit of every joint with the modified τ, sampled where A was observed: one rollout for
    the constant tempo (from ``t0`` where A starts elsewhere in recog's cycle); along its phase map
    (filling ``warps``) for a joint that has one."""
    raw_all = rollout(xis, n_obs, 1.0 / config.obs_rate_hz, tau_scale=np.array(scale))  # (T_A, K)
    raw = [raw_all[:, k] for k in range(len(xis))]
    moved = [k for k, ph in enumerate(phases) if ph is not None or t0[k]]
    for k in moved:
        if phases[k] is not None:
            warps[k] = warp_from_phase(phases[k], xis[k].period * scale[k])[0]
    if moved:  # the phase-shifted and warped ones in one rollout (each column as it would be alone)
        shifted = [xis[k].replace(tau=xis[k].tau * scale[k], warp=warps[k], t0=t0[k]) for k in moved]
        table = rollout(shifted, n_obs, 1.0 / config.obs_rate_hz)
        for i, k in enumerate(moved):
            raw[k] = table[:, i]
    return raw


def _to_primitive_phase(delta_all, xis, scale, t0, warps, n_obs, obs_rate_hz) -> None:
    """Y_m is read at t + t0 (:func:`imitlab.dmp.rollout`); E_A − D_recog is known at A's frames: move
    each phase-shifted joint's row there (in place).  A warp moves the limit cycle only, not Y_m."""
    by_period: dict = {}
    for k in range(len(xis)):
        if t0[k] != 0:
            by_period.setdefault(xis[k].period * scale[k], []).append(k)
    for period, ks in by_period.items():
        phases = np.arange(n_obs) / n_obs * period
        x = (phases[None, :] - np.array([t0[k] for k in ks])[:, None]) % period
        delta_all[ks] = interp_periodic(x, np.arange(n_obs) / obs_rate_hz, delta_all[ks], period)


def prefill_references(entries, joints, n_obs: int, config: ImitatorConfig, elements: MotionElements) -> None:
    """D_recog of :func:`modify` (``reference="recorded"``) for many learned motions at once: one
    batched Viterbi instead of one per entry, kept in the running memo as :func:`modify` would."""
    memo = current()
    if config.reference != "recorded" or memo is None:  # the other readings decode Pos_recog^imit as A is observed
        return
    keyed = [(e, elements.angles(jn)) for e, jn in zip(entries, joints, strict=True)]
    keyed = [(e, lv, _reference_key(e, n_obs, config, lv)) for e, lv in keyed]
    todo = list({k: (e, lv, k) for e, lv, k in keyed if memo.find(k) is None}.values())
    if not todo:
        return
    _, paths = decode_many([e.symbol for e, _, _ in todo], np.stack([_stretched(e, n_obs) for e, _, _ in todo]),
                           complete_pass=config.complete_pass)
    for (e, lv, k), path in zip(todo, paths, strict=True):
        memo.put(k, e.symbol.expected_elements(path, lv))
