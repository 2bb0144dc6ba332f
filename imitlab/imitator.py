"""The imitative motion generation system (paper §III, Fig. 2), joint by joint.

For each joint of an instructed motion A:

1. **Recognise** (§III-A).  Resample Pos_A to the observation rate and quantise it into the motion
   element vector O_A (eq. 7).  Score O_A under every motion symbol λ_X this joint has learned by
   Viterbi and take the best, λ_recog (eq. 8).
2. If log P(O_A | λ_recog) < Th_familiar, or the joint knows nothing yet, **learn** (§III-B):
   Baum-Welch λ_A, rhythmic-DMP ξ_A, DB_K ∪= {(λ_A, ξ_A)} (eq. 9), generate Pos_A^imit.
3. Otherwise **modify** (§III-C): E_A from λ_recog's emissions along the Viterbi path (eq. 10);
   Pos_recog^imit generated with A's duration (eq. 14: τ scaled by T_A / T_recog in seconds) and,
   beyond eq. 12, A's amplitude and mean (r0 and the constant part of Y_m from Pos_A against
   Pos_recog^imit), observed and decoded as A is into D_recog (eq. 11); the per-frame Y_m from
   E_A − D_recog (eq. 13); DB_M ∪= {ξ_recog→A} (eq. 15); generate Pos_A^imit.

The decision rule
-----------------
:func:`familiarity`, :func:`judge` and :func:`decide` are the one place where "best score over the
known motions < Th → learn, otherwise modify from the best" is written; :func:`modify` is eq. 10–14.
The Imitator, the order search (:mod:`imitlab.experiments`) and the notebook panels call them.
Ties between equally good known motions go to the one learned first (lowest index).

The motion error err_X (eq. 16) is the mean absolute difference between the instructed and the
imitative trajectory in degrees, at the instructed motion's own rate.

Reading eq. 13 and 14
---------------------
* Eq. 13, *additive* (default): y_m_i = y_m^recog + (e_A_i − d_recog_i).  Read literally, eq. 13
  *replaces* y_m by e_A_i − d_recog_i, a difference near 0°, which moves the oscillation's centre
  to about 0° whatever the joint's learned offset was; ``offset="literal"`` does that, to compare.
* E_A − D_recog is taken through a running median and averaged over ``offset_window`` states'
  length, 2.5 · T_A / N frames by default (``offset_window=0`` uses it raw): two Viterbi paths
  that change state a frame or two apart make a short, large difference (a state's mean element
  against the next one's) that is not a difference of the motions.  With ``amplitude="observed"``
  its mean is removed: A's mean is already the observed one.
* D_recog, ``reference="expected"`` (default): eq. 10 and eq. 11 estimate A and recog in two
  different ways — E_A is a state's *mean* element, D_recog the *nearest* element — so their
  difference is never zero, not even when A is recog itself (docs/results.md measures it).
  imitlab reads recog the way it reads A: Pos_recog^imit, already modified in τ, r0 and mean,
  observed at A's frames, quantised (eq. 7) and decoded by λ_recog, its expected elements
  (eq. 10) are D_recog.  Then E_A − D_recog is what τ, r0 and the mean do not already give.
  ``reference="nearest"`` is eq. 11 as printed (the nearest elements of that trajectory),
  ``reference="recorded"`` the reading before issue 17 (the element vector λ_recog was trained
  on, stretched to T_A frames).
* A per-frame Y_m shifts the output frame by frame (``offset_mode="output"``, default), which is
  what a constant y_m does; ``"attractor"`` feeds it through eq. 4, whose lag smears it.
* Eq. 14 writes τ^recog→A = T_A / T_recog, with the learned τ taken as the unit; imitlab stores τ
  in seconds, so the modified τ is τ_recog · T_A / T_recog, with T the two durations in seconds
  (``tau_from="seconds"``; ``"frames"`` counts frames at the observation rate, which rounds).
* Eq. 12 keeps r0; the paper names r0 the amplitude (§II-D), and imitlab's default
  ``amplitude="observed"`` scales it by A's spread against recog's (our extension).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from .config import KNOWLEDGE_FIELDS, OBS_RATE_HZ, REFERENCE_FRAMES, ImitatorConfig
from .dmp import PrimitiveData, fit_primitives, period_table, rollout, sample_periodic
from .elements import MotionElements
from .joints import limit_arrays
from .knowledge import LearnedMotion, ModifyingData, MotionKnowledge
from .motion import Motion
from .symbols import MotionSymbol, decode_many, fit_symbols, soften_many
from .ties import DEG_TIE, LOG_P_TIE, first_max, first_min

__all__ = ["Imitator", "ImitatorConfig", "ImitationResult", "JointResult", "Decision", "motion_error",
           "observe", "fit_symbol", "familiarity", "judge", "decide", "modify", "modify_many", "prefill_references",
           "within_range", "OBS_RATE_HZ", "REFERENCE_FRAMES"]


#: How far the modifying part may shift a primitive's phase (``phase_align``), in observation frames.
PHASE_ALIGN_FRAMES = 0.25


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
    out = np.zeros(x.shape)
    for shift, wk in zip(k, w, strict=True):  # tap by tap: one order of the sum for every row
        if wk:
            out += wk * np.roll(x, -shift, axis=-1)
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


def within_range(q, joint_names) -> np.ndarray:
    """``q`` (T, J) clipped to the robot's joint ranges: what the robot can perform (and eq. 16 measures)."""
    return np.clip(np.asarray(q, dtype=float), *limit_arrays(joint_names))


def motion_error(instructed, imitative) -> float:
    """Eq. 16: err = (1/T) Σ_t |pos_t − pos_t^imit|, degrees."""
    a, b = np.asarray(instructed, float), np.asarray(imitative, float)
    return float(np.mean(np.abs(a - b)))


def motion_errors(instructed, imitative) -> np.ndarray:
    """Eq. 16 of every column of two (T, K) arrays at once: (K,), each as :func:`motion_error` gives it."""
    d = np.abs(np.asarray(instructed, float) - np.asarray(imitative, float))
    return np.ascontiguousarray(d.T).mean(axis=1)  # each column summed as a 1-D array is


# -- observation (§III-A, eq. 7) ----------------------------------------------------------------
def observe(motion: Motion, config: ImitatorConfig, elements: MotionElements) -> tuple[np.ndarray, np.ndarray]:
    """Pos_A at the observation rate over one period, and its motion element vector O_A (eq. 7).

    The motion is taken as one period of ``len(motion) / rate_hz`` seconds (it wraps around) and
    sampled at t_0 + k / ``config.obs_rate_hz``, k = 0 … T_obs − 1.

    Returns
    -------
    angles : ndarray (T_obs, J), degrees
    elements : ndarray (T_obs, J) of int, motion element indices
    """
    period = len(motion) / motion.rate_hz
    n_obs = n_observed(motion, config)
    if n_obs < config.n_states:
        raise ValueError(
            f"motion {motion.name!r} lasts {period:.2f} s: {n_obs} frames at {config.obs_rate_hz:g} Hz, fewer "
            f"than the N = {config.n_states} HMM states; it must last at least "
            f"{config.n_states / config.obs_rate_hz:.2f} s")
    t_obs = motion.t[0] + np.arange(n_obs) / config.obs_rate_hz
    t_ext = np.append(motion.t, motion.t[0] + period)
    q_ext = np.vstack([motion.q, motion.q[:1]])
    pos = np.column_stack([np.interp(t_obs, t_ext, q_ext[:, j]) for j in range(q_ext.shape[1])])
    return pos, elements.quantise(pos, motion.joint_names)


def n_observed(motion: Motion, config: ImitatorConfig) -> int:
    """T_obs: the number of frames :func:`observe` gives for ``motion``."""
    return int(round(len(motion) / motion.rate_hz * config.obs_rate_hz))


def soft_emissions(config: ImitatorConfig) -> bool:
    """Whether ``config``'s emission model softens λ after Baum-Welch (a sweep or a blur), or is the
    plain HMM."""
    return config.emission_blur_deg > 0 or config.emission_sweep > 0 or config.emission_blur_rel > 0


def emission_weights(pos, joint: str, config: ImitatorConfig, elements: MotionElements):
    """The soft elements of Pos_A that the emission model of ``config`` learns from
    (:func:`imitlab.elements.element_weights`), or None for the plain HMM (no sweep, no blur).

    ``pos`` (T,) gives (T, N_q); ``pos`` (T, K) with ``joint`` a list of K joints gives (K, T, N_q)."""
    c = config
    if not soft_emissions(c):
        return None
    kw = {"dt": 1.0 / c.obs_rate_hz, "blur_deg": c.emission_blur_deg, "sweep": c.emission_sweep,
          "blur_rel": c.emission_blur_rel}
    if np.ndim(pos) == 2:
        return elements.weights_many(pos, list(joint), **kw)
    return elements.weights(pos, joint, **kw)


def fit_symbol(O, pos, joint: str, config: ImitatorConfig, elements: MotionElements) -> MotionSymbol:
    """λ_A of one joint by Baum-Welch (§III-B), with the emission model of ``config``."""
    return MotionSymbol.from_config(config).fit(O, weights=emission_weights(pos, joint, config, elements))


# -- the decision rule (§III-A): written once ------------------------------------------------------
def familiarity(log_p, n_obs: int, config: ImitatorConfig):
    """The value compared with Th_familiar: log P(O_A | λ) (eq. 8), or, with
    ``config.normalized_threshold``, log P · reference_frames / T_A.  Works on arrays."""
    log_p = np.asarray(log_p, dtype=float)
    return log_p * (config.reference_frames / n_obs) if config.normalized_threshold else log_p


def judge(scores, config: ImitatorConfig):
    """Eq. 8 and the threshold: the most familiar known motion and whether it is familiar.

    Parameters
    ----------
    scores : array_like (..., X)
        :func:`familiarity` of O_A under each known λ_X, in learning order; −inf where X is not known.
    config : ImitatorConfig

    Returns
    -------
    best : ndarray (...) of int
        Index of λ_recog.  Scores within :data:`imitlab.ties.LOG_P_TIE` of the best are tied, and
        ties go to the lowest index, the motion learned first.
    best_score : ndarray (...)
        The best score (−inf when nothing is known).
    familiar : ndarray (...) of bool
        ``best_score >= Th_familiar`` (§III-A: otherwise the joint goes to the learning part).
    """
    scores = np.asarray(scores, dtype=float)
    if scores.shape[-1] == 0:
        shape = scores.shape[:-1]
        return np.zeros(shape, dtype=int), np.full(shape, -np.inf), np.zeros(shape, dtype=bool)
    safe = np.where(np.isnan(scores), -np.inf, scores)
    best = first_max(safe, LOG_P_TIE)  # the earliest learned of the motions tied for the best (imitlab.ties)
    best_score = np.max(safe, axis=-1)  # the best score itself, whichever of the tied it belongs to
    return best, best_score, best_score >= config.threshold


def decide(familiar, config: ImitatorConfig, modified_error_deg=None, force=False):
    """Learn (True) or modify (False) each joint: the paper's rule, and verified reuse.

    Parameters
    ----------
    familiar : array_like of bool
        :func:`judge`'s verdict.  Unfamiliar joints are learned (§III-A).
    config : ImitatorConfig
        With ``config.verify``, a familiar joint whose modified trajectory is more than
        ``config.tolerance_deg`` from the observation (eq. 16) is learned as well.
    modified_error_deg : array_like, optional
        eq. 16 of the modified trajectory (needed with ``verify``; NaN counts as beyond tolerance).
    force : array_like of bool, optional
        Joints to learn whatever the rest says (the physics step of verified reuse).
    """
    learn = ~np.asarray(familiar, dtype=bool) | np.asarray(force, dtype=bool)
    if config.verify:
        if modified_error_deg is None:
            raise ValueError("verified reuse needs the modified joints' errors")
        err = np.asarray(modified_error_deg, dtype=float)
        learn = learn | ~(err <= config.tolerance_deg)
    return learn


@dataclass(frozen=True)
class Decision:
    """What the system did with one joint of one motion.

    Attributes
    ----------
    learned : bool
        True: the learning part (eq. 9); False: the modifying part (eq. 15).
    source : str
        The learned motion whose knowledge generated the trajectory (the label itself when learned).
    target : str
        The instructed motion (its label in the knowledge when learned).
    """

    learned: bool
    source: str
    target: str

    #: The arrow of the paper's notation ("A->B": B made by modifying A; the paper prints A → B).
    ARROW = "->"

    @property
    def notation(self) -> str:
        """The paper's notation: ``'A'`` (learned as A) or ``'A->B'`` (B made by modifying A)."""
        return self.target if self.learned else f"{self.source}{self.ARROW}{self.target}"

    @classmethod
    def parse(cls, notation: str) -> Decision:
        """The inverse of :attr:`notation`: ``'A'`` → learned A, ``'A->B'`` → B modified from A.

        Raises
        ------
        ValueError
            For an empty label or more than one arrow, naming the text.
        """
        if not isinstance(notation, str):
            raise ValueError(f"a decision is written 'A' or 'A->B', got {notation!r}")
        parts = [p.strip() for p in notation.split(cls.ARROW)]
        if len(parts) > 2 or not all(parts):
            raise ValueError(f"a decision is written 'A' or 'A->B', got {notation!r}")
        if len(parts) == 1:
            return cls(True, parts[0], parts[0])
        return cls(False, parts[0], parts[1])

    def __str__(self):
        return self.notation


# -- the modifying part (§III-C): eq. 10–14 --------------------------------------------------------
def modify(entry: LearnedMotion, states, n_obs: int, joint: str, config: ImitatorConfig,
           elements: MotionElements, cache: dict | None = None, *, pos=None, duration_s: float | None = None):
    """ξ_recog → ξ_recog→A for one joint (eq. 10–14).

    Parameters
    ----------
    entry : LearnedMotion
        (λ_recog, ξ_recog) and recog's observation.
    states : array_like (T_A,)
        Q_A^recog, the Viterbi path of O_A under λ_recog (eq. 8).
    n_obs : int
        T_A, frames of A at the observation rate.
    joint : str
    config : ImitatorConfig
    elements : MotionElements
        The quantisation (eq. 1) of this joint.
    cache : dict, optional
        Reused D_recog per (entry, T_A) for ``reference="recorded"`` (D_recog then depends on nothing else).
    pos : array_like (T_A,), optional
        Pos_A at the observation rate (what :func:`observe` returns for this joint).  Needed by
        ``amplitude="observed"``; without it r0 and the mean are kept.
    duration_s : float, optional
        A's duration in seconds (``len(motion) / rate_hz``).  With ``tau_from="seconds"`` (default)
        eq. 14 is T_A / T_recog in seconds: τ_recog · duration_s / (2π τ_recog); without it, or with
        ``tau_from="frames"``, the ratio of observation frames n_obs / T_recog.

    Returns
    -------
    xi : PrimitiveData
        ξ_recog→A: W of recog (eq. 12), τ scaled by T_A / T_recog (eq. 14), r0 and the constant part of
        Y_m from A's observed spread and mean (``amplitude="observed"``, beyond eq. 12), and the per-frame
        Y_m from E_A − D_recog (eq. 13).
    steps : dict
        ``states``, ``E`` (eq. 10), ``D`` (eq. 11), ``offset_raw``, ``offset``, ``tau_scale``,
        ``amplitude_gain``, ``mean_shift`` and, for the readings that generate recog, ``pos_recog``
        (Pos_recog^imit as modified by τ, r0 and the mean, at the observation rate).
    """
    out = modify_many([entry], [states], n_obs, [joint], config, elements, cache, pos=[pos], duration_s=duration_s)
    return out[0]


def modify_many(entries, states, n_obs: int, joints, config: ImitatorConfig, elements: MotionElements,
                cache: dict | None = None, *, pos=None, duration_s: float | None = None) -> list:
    """:func:`modify` of many joints observed with the same T_A (the familiar joints of one motion, or
    every familiar pair of :func:`imitlab.experiments.precompute`), batched: the rollouts of
    Pos_recog^imit in one :func:`~imitlab.dmp.rollout` (the dense ones one per period), the phase
    alignment's candidates at once, and the D_recog decodes (``reference="expected"``) in one
    :func:`~imitlab.symbols.decode_many`.  The same results as :func:`modify` one by one.

    Parameters
    ----------
    entries, states, joints : sequences of equal length
        Per joint: (λ_recog, ξ_recog), Q_A^recog and the joint's name, as :func:`modify` takes them.
    pos : sequence of (array_like (T_A,) or None), optional
        Per joint, Pos_A at the observation rate.
    duration_s : float, optional
        A's duration in seconds (one motion: the same for every joint).

    Returns
    -------
    list of (xi, steps)
        :func:`modify`'s result for each joint, in order.
    """
    entries, states, joints = list(entries), list(states), list(joints)
    K = len(entries)
    if not (len(states) == len(joints) == K):
        raise ValueError(f"modify_many needs one path and one joint per entry: {K} entries, "
                         f"{len(states)} paths, {len(joints)} joints")
    pos = [None] * K if pos is None else [None if p is None else np.asarray(p, dtype=float) for p in pos]
    if not K:
        return []
    xis = [e.primitive for e in entries]
    levels = [elements.angles(j) for j in joints]
    E = [e.symbol.expected_elements(s, lv) for e, s, lv in zip(entries, states, levels, strict=True)]  # eq. 10
    if config.tau_from == "seconds" and duration_s is not None:
        scale = [float(duration_s) / xi.period for xi in xis]  # eq. 14: T_A / T_recog, both in seconds
    else:
        scale = [n_obs / e.n_obs for e in entries]  # eq. 14 in observation frames (rounded durations)
    steps = [{} for _ in range(K)]
    r0 = [xi.r0 for xi in xis]
    gain, shift, t0 = [1.0] * K, [0.0] * K, [0.0] * K
    pos_recog = [None] * K
    if config.reference != "recorded" or config.amplitude == "observed":
        # Pos_recog^imit (eq. 11) with the modified τ, sampled where A was observed: one rollout
        raw_all = rollout(xis, n_obs, 1.0 / config.obs_rate_hz, tau_scale=np.array(scale))  # (T_A, K)
        ym = np.array([float(xi.y_m) for xi in xis])  # learned ξ: one offset each
        seen = [k for k in range(K) if pos[k] is not None]
        if config.amplitude == "observed" and seen:
            # Beyond eq. 12: A's amplitude about its mean, against recog's.  r0 scales the oscillation
            # about y_m (dmp: the system is linear in y − y_m, z and f), the mean follows with Y_m.
            # (every statistic over one joint's row: numpy reduces a row in one order whatever else is
            # in the batch, a column of a (T, K) array not)
            P = np.stack([pos[k] for k in seen])  # (K', T_A)
            R = np.ascontiguousarray(raw_all[:, seen].T)
            sd_a, sd_r = P.std(axis=1), R.std(axis=1)
            ok = (sd_a > 1e-9) & (sd_r > 1e-9)
            g = np.where(ok, np.clip(sd_a / np.where(ok, sd_r, 1.0), 0.25, 4.0), 1.0)
            scaled = ym[seen, None] + g[:, None] * (R - ym[seen, None])
            sh = P.mean(axis=1) - scaled.mean(axis=1)
            raw_all[:, seen] = (scaled + sh[:, None]).T
            for i, k in enumerate(seen):
                gain[k], shift[k], r0[k] = float(g[i]), float(sh[i]), xis[k].r0 * float(g[i])
        raw = [raw_all[:, k] for k in range(K)]
        align = seen if config.phase_align and config.offset_mode == "output" else []
        if align:
            # The observation knows A's phase to within half a frame: align recog's within it
            # (beyond the paper; the rollout is periodic, so the shift is a phase shift t0).
            # The dense periods, one rollout per period (a motion's joints share it), 11 candidates at once.
            t_obs = np.arange(n_obs) / config.obs_rate_hz
            half = PHASE_ALIGN_FRAMES / config.obs_rate_hz
            cands = np.linspace(-half, half, 11)
            lo, hi = limit_arrays(joints)
            by_period: dict = {}
            for k in align:
                by_period.setdefault(xis[k].period * scale[k], []).append(k)
            for period, ks in by_period.items():
                dense_all = period_table([xis[k] for k in ks])  # one period of each, in phase (any τ)
                g, sh = np.array([gain[k] for k in ks]), np.array([shift[k] for k in ks])
                dense = ym[ks] + g * (dense_all - ym[ks]) + sh  # (n_dense, G), as A's amplitude and mean
                at = (t_obs[None, :] + cands[:, None]).ravel()
                cand = np.clip(sample_periodic(dense, period, at), lo[ks], hi[ks]).reshape(len(cands), n_obs, len(ks))
                P = np.stack([pos[k] for k in ks])  # (G, T_A)
                dev = np.ascontiguousarray(np.abs(P[:, None, :] - cand.transpose(2, 0, 1)))  # (G, candidates, T_A)
                errs = dev.mean(axis=2)  # eq. 16 of each shift, each over its own row
                best = cands[first_min(errs, DEG_TIE, axis=1)]  # ties: the earliest candidate (imitlab.ties)
                moved = np.flatnonzero(best != 0)
                if moved.size:
                    shifted = sample_periodic(dense[:, moved], period, t_obs[:, None] + best[moved][None, :])
                    for c, i in enumerate(moved):
                        raw[ks[i]] = shifted[:, c]
                for i, k in enumerate(ks):
                    t0[k] = float(best[i])
        lo, hi = limit_arrays(joints)
        for k in range(K):
            pos_recog[k] = np.clip(raw[k], lo[k], hi[k])
            steps[k]["pos_recog"] = pos_recog[k]
    D = [None] * K
    if config.reference == "nearest":  # eq. 11 as printed: the nearest elements of Pos_recog^imit
        D = [elements.quantised_angles(pos_recog[k][:, None], [joints[k]])[:, 0] for k in range(K)]
    elif config.reference == "expected":  # Pos_recog^imit observed and decoded as A is (eq. 7, 8, 10), one batch
        O_r = elements.quantise(np.column_stack(pos_recog), joints).T
        _, paths = decode_many([e.symbol for e in entries], O_r, complete_pass=config.complete_pass)
        D = [e.symbol.expected_elements(path, lv) for e, path, lv in zip(entries, paths, levels, strict=True)]
    else:  # "recorded": the element vector λ_recog was trained on, stretched to T_A frames, decoded
        for k, (entry, lv) in enumerate(zip(entries, levels, strict=True)):
            key = (id(entry), n_obs, config.complete_pass)
            hit = cache.get(key) if cache is not None else None
            if hit is None or hit[0] is not entry:
                idx = np.minimum((np.arange(n_obs) / (n_obs / entry.n_obs)).astype(int),
                                 len(entry.observations) - 1)
                _, path_recog = entry.symbol.decode(entry.observations[idx], complete_pass=config.complete_pass)
                hit = (entry, entry.symbol.expected_elements(path_recog, lv))
                if cache is not None:
                    cache[key] = hit
            D[k] = hit[1]
    for k, xi in enumerate(xis):
        if config.amplitude == "spread":  # the amplitude follows E_A's spread against D_recog's
            sd, se = float(np.std(D[k])), float(np.std(E[k]))
            gain[k] = float(np.clip(se / sd, 0.25, 4.0)) if sd > 1e-9 and se > 1e-9 else 1.0
            D[k] = D[k].mean() + gain[k] * (D[k] - D[k].mean())  # recog as it will be generated with the new r0
            r0[k] = xi.r0 * gain[k]
    raw_all = np.stack(E) - np.stack(D)  # (K, T_A): every joint's E_A − D_recog, smoothed together
    width = config.offset_window * n_obs / config.n_states
    delta_all = smooth_periodic(median_periodic(raw_all, width) if config.offset_median else raw_all, width)
    if config.amplitude == "observed":  # the mean is A's observed one (``shift``): E_A − D_recog adds only the shape
        centred = [k for k in range(K) if pos[k] is not None]
        delta_all[centred] -= delta_all[centred].mean(axis=1, keepdims=True)
    by_period: dict = {}
    for k in range(K):
        if t0[k] != 0:  # Y_m is read at the primitive's phase, (t + t0) / τ: store delta there
            by_period.setdefault(xis[k].period * scale[k], []).append(k)
    for period, ks in by_period.items():
        phases = np.arange(n_obs) / n_obs * period
        x = (phases[None, :] - np.array([t0[k] for k in ks])[:, None]) % period
        delta_all[ks] = interp_periodic(x, np.arange(n_obs) / config.obs_rate_hz, delta_all[ks], period)
    out = []
    for k, xi in enumerate(xis):
        Dk, Ek, raw_off, delta = D[k], E[k], raw_all[k], delta_all[k]
        y_m = xi.y_m + shift[k] + delta if config.offset == "additive" else delta  # eq. 13
        xi_mod = xi.replace(tau=xi.tau * scale[k], y_m=y_m, r0=r0[k], t0=t0[k])  # eq. 12, 14
        steps[k].update({"states": states[k], "E": Ek, "D": Dk, "offset_raw": raw_off, "offset": delta,
                         "tau_scale": scale[k], "amplitude_gain": gain[k], "mean_shift": shift[k],
                         "phase_shift_s": t0[k]})
        out.append((xi_mod, steps[k]))
    return out


def prefill_references(entries, joints, n_obs: int, config: ImitatorConfig, elements: MotionElements,
                       cache: dict) -> None:
    """D_recog of :func:`modify` (``reference="recorded"``) for many learned motions at once: one
    batched Viterbi instead of one per entry.  Fills ``cache`` as :func:`modify` would."""
    if config.reference != "recorded":  # the other readings decode Pos_recog^imit as A is observed
        return
    todo = [(e, jn) for e, jn in zip(entries, joints, strict=True)
            if (id(e), n_obs, config.complete_pass) not in cache]
    if not todo:
        return
    obs = np.stack([e.observations[np.minimum((np.arange(n_obs) / (n_obs / e.n_obs)).astype(int),
                                              len(e.observations) - 1)] for e, _ in todo])
    _, paths = decode_many([e.symbol for e, _ in todo], obs, complete_pass=config.complete_pass)
    for (e, jn), path in zip(todo, paths, strict=True):
        cache[(id(e), n_obs, config.complete_pass)] = (e, e.symbol.expected_elements(path, elements.angles(jn)))


@dataclass
class JointResult:
    """What happened to one joint.

    Attributes
    ----------
    joint : str
    decision : Decision
    log_likelihoods : dict of str to float
        log P(O_A | λ_X) for every motion X the joint knew before.
    score : float or None
        The value compared with Th (:func:`familiarity`); None if nothing was known.
    primitive : PrimitiveData
        ξ_A, or ξ_recog→A.
    trajectory : ndarray (T,)
        Pos_A^imit in degrees at the instructed rate, within the joint's range (what the robot performs).
    error_deg : float
        err (eq. 16) of that trajectory.
    learned_error_deg : float
        The error had this joint been learned instead (Fig. 7's comparison).
    steps : dict
        Intermediate vectors at the observation rate: ``O``, ``states``, ``E``, ``D``, ``offset``.
    """

    joint: str
    decision: Decision
    log_likelihoods: dict
    score: float | None
    primitive: PrimitiveData
    trajectory: np.ndarray
    error_deg: float
    learned_error_deg: float
    steps: dict = field(default_factory=dict, repr=False)

    @property
    def learned(self) -> bool:
        return self.decision.learned

    @property
    def source(self) -> str:
        return self.decision.source


@dataclass
class ImitationResult:
    """The result of imitating one instructed motion.

    Attributes
    ----------
    name : str
    joints : dict of str to JointResult
    instructed : Motion
    motion : Motion
        The whole imitative motion (same times and joints as the instructed one).
    verification : dict or None
        With verified reuse, what the physics step did (see :func:`imitlab.experiments.imitate_verified`).
    """

    name: str
    joints: dict
    instructed: Motion
    motion: Motion
    verification: dict | None = None  # the physics step of verified reuse (experiments.imitate_verified)

    @property
    def decisions(self) -> dict:
        """Joint → :class:`Decision`."""
        return {j: r.decision for j, r in self.joints.items()}

    @property
    def notation(self) -> dict:
        """Joint → the paper's notation ('A', 'A->B')."""
        return {j: r.decision.notation for j, r in self.joints.items()}

    @property
    def errors_deg(self) -> dict:
        """Joint → err (eq. 16), degrees."""
        return {j: r.error_deg for j, r in self.joints.items()}

    @property
    def learned_errors_deg(self) -> dict:
        """Joint → the error if it had been learned."""
        return {j: r.learned_error_deg for j, r in self.joints.items()}

    @property
    def log_likelihoods(self) -> dict:
        """Joint → {known motion: log P}."""
        return {j: dict(r.log_likelihoods) for j, r in self.joints.items()}

    @property
    def learning_cost(self) -> int:
        """Number of joints learned (the paper's learning cost)."""
        return sum(r.learned for r in self.joints.values())

    @property
    def summed_error(self) -> float:
        """Sum of all joint errors (Table III's 'Error')."""
        return float(sum(r.error_deg for r in self.joints.values()))

    def __repr__(self):
        return (f"ImitationResult({self.name!r}, cost {self.learning_cost}/{len(self.joints)}, "
                f"summed error {self.summed_error:.1f} deg)")


class Imitator:
    """Recognise, learn or modify, per joint (Fig. 2).

    Parameters
    ----------
    config : ImitatorConfig or dict, optional
        Every parameter (see :class:`imitlab.config.ImitatorConfig`); default the paper's
        N = 20, N_q = 10, Th = −100 with imitlab's readings of what the paper leaves open.
    knowledge : MotionKnowledge, optional
        Start from existing knowledge (e.g. :meth:`MotionKnowledge.load`); it must have been made
        with the same knowledge parameters (N, N_q, rate, kernels, floors, limits).
    fit_cache : dict, optional
        Fitted motion symbols by motion element vector, shared with other Imitators (of any
        configuration: the key holds the symbol's parameters); :meth:`prefit` fills it in one batch.
    **params
        Fields of the config to override, e.g. ``Imitator(threshold=-80)``.

    Attributes
    ----------
    config : ImitatorConfig
    knowledge : MotionKnowledge
        DB_K and DB_M, kept between calls to :meth:`imitate`.
    elements : MotionElements
        The quantisation of every joint (eq. 1).
    """

    def __init__(self, config: ImitatorConfig | dict | None = None, *, knowledge: MotionKnowledge | None = None,
                 fit_cache: dict | None = None, **params):
        self.config = c = ImitatorConfig.make(config, **params)
        self.elements = MotionElements(c.n_levels, c.limits_dict)
        params = {**c.to_dict(), "limits": c.knowledge_params(self.elements.limits)["limits"]}
        if knowledge is None:
            knowledge = MotionKnowledge(params=params)
        else:
            stored = knowledge.params or {}
            diff = {k: (stored.get(k), params[k]) for k in KNOWLEDGE_FIELDS
                    if k in stored and stored.get(k) != params[k]}
            if diff:
                raise ValueError(f"the knowledge was made with other parameters (stored, requested): {diff}")
            knowledge.params = params
        self.knowledge = knowledge
        self._d_cache = {}
        self.fit_cache = {} if fit_cache is None else fit_cache

    # -- the learning part's Baum-Welch, batched ---------------------------------------------------
    def _new_symbol(self) -> MotionSymbol:
        """An unfitted λ of this configuration (a copy of one made once: making one validates a
        whole configuration, which would cost more than fitting it)."""
        if getattr(self, "_template", None) is None:
            self._template = MotionSymbol.from_config(self.config)
            self._template_key = tuple(sorted(self._template.get_params().items()))
        return copy.copy(self._template)

    def fit_symbols(self, sequences) -> list[MotionSymbol]:
        """λ of each motion element vector (eq. 9's Baum-Welch), the missing ones fitted in one batch
        (:func:`imitlab.symbols.fit_symbols`) and kept in :attr:`fit_cache`."""
        self._new_symbol()
        seqs = [np.ascontiguousarray(o, dtype=np.int64) for o in sequences]
        keys = [(o.tobytes(), len(o), self._template_key) for o in seqs]
        todo = {k: o for k, o in zip(keys, seqs, strict=True) if k not in self.fit_cache}
        if todo:
            fitted = fit_symbols([self._new_symbol() for _ in todo], list(todo.values()))
            for k, sym in zip(todo, fitted, strict=True):
                self.fit_cache[k] = sym
        return [copy.copy(self.fit_cache[k]) for k in keys]  # λ is not changed after fitting

    def learn_symbols(self, sequences, positions, joints) -> list[MotionSymbol]:
        """λ of each joint to learn (eq. 9): Baum-Welch (:meth:`fit_symbols`), then the emission
        model of the configuration (:func:`imitlab.symbols.soften_many` on the soft elements of
        Pos_A), the missing ones in one batch, kept in :attr:`fit_cache`.

        Parameters
        ----------
        sequences : sequence of array_like (T,) of int
            O of each joint (eq. 7).
        positions : sequence of array_like (T,)
            Pos_A of each joint at the observation rate, degrees.
        joints : sequence of str
        """
        c = self.config
        if not soft_emissions(c):
            return self.fit_symbols(sequences)
        self._new_symbol()
        seqs = [np.ascontiguousarray(o, dtype=np.int64) for o in sequences]
        pos = [np.ascontiguousarray(p, dtype=float) for p in positions]
        model = (c.emission_blur_deg, c.emission_sweep, c.emission_blur_rel, c.obs_rate_hz, self._template_key)
        keys = [("soft", o.tobytes(), p.tobytes(), j, self.elements.limits[j], model)
                for o, p, j in zip(seqs, pos, joints, strict=True)]
        todo: dict = {}
        for i, k in enumerate(keys):
            if k not in self.fit_cache:
                todo.setdefault(k, i)
        hard = dict(zip(todo.values(), self.fit_symbols([seqs[i] for i in todo.values()]), strict=True))
        by_length: dict = {}
        for i in todo.values():
            by_length.setdefault(len(seqs[i]), []).append(i)
        for idx in by_length.values():  # soft elements and the soft M-step, one batch per length
            weights = emission_weights(np.column_stack([pos[i] for i in idx]), [joints[i] for i in idx], c,
                                       self.elements)
            soften_many([hard[i] for i in idx], [seqs[i] for i in idx], list(weights))
            for i in idx:
                self.fit_cache[keys[i]] = hard[i]
        fresh = [self.fit_cache[k] for k in dict.fromkeys(keys)]
        _prepare_logs(fresh)  # the Viterbi's logarithms, once per learned λ (its copies share them)
        return [copy.copy(self.fit_cache[k]) for k in keys]  # λ is not changed after learning

    def primitives(self, motions) -> list:
        """ξ of every joint of each motion (eq. 3–6, :func:`~imitlab.dmp.fit_primitives`) and the
        trajectories they generate, within the joint ranges: ``[(xis, trajectory (T, J)), ...]``.
        The motions of one length and rate are fitted and rolled out together; kept in
        :attr:`fit_cache`."""
        c = self.config
        keys = [("own", m.q.tobytes(), m.q.shape, float(m.rate_hz), c.n_kernels, tuple(m.joint_names))
                for m in motions]
        by_shape: dict = {}
        for m, k in zip(motions, keys, strict=True):
            if k not in self.fit_cache:
                by_shape.setdefault((len(m), float(m.rate_hz)), {})[k] = m
        for (T, rate), todo in by_shape.items():
            dt = 1.0 / rate
            ms = list(todo.values())
            xis = fit_primitives(np.hstack([m.q for m in ms]), dt, c.n_kernels)
            traj = rollout(xis, T, dt)
            start = 0
            for k, m in todo.items():
                J = m.q.shape[1]
                self.fit_cache[k] = (xis[start:start + J], within_range(traj[:, start:start + J], m.joint_names))
                start += J
        return [self.fit_cache[k] for k in keys]

    def prefit(self, motions) -> None:
        """Learn the motion symbols of every joint of every motion in one batch (:meth:`learn_symbols`),
        and their primitives (:meth:`primitives`), so that learning them later (:meth:`imitate`)
        finds them in :attr:`fit_cache`.  Changes no knowledge."""
        motions = [self._check_motion(m) for m in motions]
        self.primitives(motions)
        observed = [(np.ascontiguousarray(O.T), np.ascontiguousarray(pos.T), m.joint_names)
                    for (pos, O), m in ((self.observe(m), m) for m in motions)]  # joint by joint
        self.learn_symbols([o for O, _, _ in observed for o in O], [p for _, P, _ in observed for p in P],
                           [name for _, _, names in observed for name in names])

    def get_params(self) -> dict:
        """The configuration as a JSON-safe dict (:meth:`ImitatorConfig.to_dict`)."""
        return self.config.to_dict()

    # -- observation -----------------------------------------------------------------------------
    def observe(self, motion: Motion) -> tuple[np.ndarray, np.ndarray]:
        """Pos_A at the observation rate and O_A (eq. 7): :func:`observe` with this config."""
        return observe(self._check_motion(motion), self.config, self.elements)

    def recognise(self, motion: Motion) -> dict:
        """Eq. 7–8 without learning: joint → {known motion: log P}.  Changes nothing."""
        _, O = self.observe(motion)
        return {joint: {x: e.symbol.score(O[:, j], complete_pass=self.config.complete_pass)
                        for x, e in self.knowledge.db_k.get(joint, {}).items()}
                for j, joint in enumerate(motion.joint_names)}

    def _check_motion(self, motion):
        if not isinstance(motion, Motion):
            raise TypeError(f"imitate() takes an imitlab Motion, got {type(motion).__name__}")
        return motion

    def modify(self, joint: str, source: str, motion: Motion):
        """Force the modifying part (eq. 10–14) of one joint of ``motion`` from the learned ``source``.

        Whatever Th says; for showing the steps of any pair (the paper's Fig. 6).  Returns
        ``(log P, ξ_source→A, steps, trajectory)``; the knowledge is not changed."""
        entry = self.knowledge.db_k[joint][source]
        pos, O = self.observe(motion)
        j = motion.joint_names.index(joint)
        lp, states = entry.symbol.decode(O[:, j], complete_pass=self.config.complete_pass)
        xi_mod, steps = modify(entry, states, len(O), joint, self.config, self.elements, self._d_cache,
                               pos=pos[:, j], duration_s=len(motion) / motion.rate_hz)
        traj = within_range(rollout([xi_mod], len(motion), 1.0 / motion.rate_hz, offset_mode=self.config.offset_mode),
                            [joint])[:, 0]
        return lp, xi_mod, steps, traj

    # -- the system ------------------------------------------------------------------------------
    def imitate(self, motion: Motion, name: str | None = None, *, learn: tuple | set = ()) -> ImitationResult:
        """Imitate one instructed motion and update the knowledge (Fig. 2).

        Parameters
        ----------
        motion : Motion
            The instructed motion; every joint in it is imitated.
        name : str, optional
            Its label in the knowledge and the notation (default ``motion.name``).
        learn : collection of str, optional
            Joints to learn whatever recognition says (used by verified reuse's physics step).

        Returns
        -------
        ImitationResult
        """
        return self.imitate_many([motion], [name], learn=[learn])[0]

    def imitate_many(self, motions, names=None, *, learn=None) -> list[ImitationResult]:
        """Imitate several instructed motions one after another, the knowledge growing between them:
        what :meth:`imitate` of each in turn gives, to the bit, with the work of all of them batched.

        Without verified reuse a joint's decision depends only on its scores (eq. 8 and Th), so the
        decisions of every motion are taken first, in order, from one batched Viterbi of every joint
        under every λ it may know by then (the knowledge's and those the earlier motions learn); then
        every familiar joint of every motion is modified in one :func:`modify_many` per observation
        length and rolled out in one :func:`~imitlab.dmp.rollout` per frame rate, and the knowledge
        is updated motion by motion.  With ``config.verify`` (the decision needs the modified error)
        the motions are taken one at a time.

        Parameters
        ----------
        motions : sequence of Motion
        names : sequence of str, optional
            Each motion's label (default its name).
        learn : sequence of collections of str, optional
            Per motion, joints to learn whatever recognition says.

        Returns
        -------
        list of ImitationResult, in order.
        """
        c = self.config
        motions = [self._check_motion(m) for m in motions]
        names = list(names) if names is not None else [None] * len(motions)
        if len(names) != len(motions):
            raise ValueError(f"names= needs one name per motion: {len(motions)} motions, {len(names)} names")
        names = [str(n or m.name) for n, m in zip(names, motions, strict=True)]
        learn = [set(x) for x in (learn if learn is not None else [()] * len(motions))]
        if len(learn) != len(motions):
            raise ValueError(f"learn= needs one collection per motion: {len(motions)} motions, {len(learn)} given")
        for m, forced in zip(motions, learn, strict=True):
            unknown = forced - set(m.joint_names)
            if unknown:
                raise ValueError(f"learn= names joints the motion does not have: {sorted(unknown)}")
        if c.verify and len(motions) > 1:
            return [self.imitate_many([m], [n], learn=[f])[0] for m, n, f in zip(motions, names, learn, strict=True)]
        n_m = len(motions)
        observed = [self.observe(m) for m in motions]
        by_joint = [(np.ascontiguousarray(O.T), np.ascontiguousarray(pos.T)) for pos, O in observed]  # joint by joint
        own = self.primitives(motions)  # ξ_A of every joint: to learn, and for the learned error (Fig. 7)
        # λ that the earlier motions may learn, in one batch (the later ones are scored under them)
        early = [(k, j) for k in range(n_m - 1) for j in range(len(motions[k].joint_names))]
        lam = dict(zip(early, self._learn(early, by_joint, motions), strict=True))
        # Recognition (eq. 7, 8): every joint of every motion under every λ it may know by then (the
        # knowledge's, by label, and the earlier motions', by (x,): used if x learns that joint), one
        # batched Viterbi per observation length
        cand = {}
        for k, m in enumerate(motions):
            for j, joint in enumerate(m.joint_names):
                cand[(k, j)] = [(lab, e.symbol) for lab, e in self.knowledge.db_k.get(joint, {}).items()] + \
                    [((x,), lam[(x, motions[x].joint_names.index(joint))]) for x in range(k)
                     if joint in motions[x].joint_names]
        scored = {}
        by_length: dict = {}
        for k in range(n_m):
            by_length.setdefault(len(observed[k][1]), []).append(k)
        for ks in by_length.values():
            rows = [(k, j, key, sym) for k in ks for j in range(len(motions[k].joint_names))
                    for key, sym in cand[(k, j)]]
            if rows:
                lp_all, paths_all = decode_many([r[3] for r in rows],
                                                np.stack([observed[k][1][:, j] for k, j, _, _ in rows]),
                                                complete_pass=c.complete_pass)
                for (k, j, key, _), lp, path in zip(rows, lp_all, paths_all, strict=True):
                    scored[(k, j, key)] = (float(lp), path)
        # The recognising part (eq. 8 and Th), motion by motion, with the labels the knowledge will give
        source = {joint: {lab: lab for lab in known} for joint, known in self.knowledge.db_k.items()}
        learned_label, entries, plans = {}, {}, []
        modified = {}
        for k, m in enumerate(motions):
            n_obs = len(observed[k][1])
            judged, familiar_to = {}, []
            known = [source.get(joint, {}) for joint in m.joint_names]
            lls = [{lab: scored[(k, j, key)][0] for lab, key in kn.items()} for j, kn in enumerate(known)]
            table = np.full((len(known), max([len(x) for x in lls] + [1])), -np.inf)  # every joint at once
            for j, ll in enumerate(lls):
                table[j, :len(ll)] = list(ll.values())
            best, best_score, familiar = judge(familiarity(table, n_obs, c), c)
            for j, joint in enumerate(m.joint_names):
                judged[joint] = (lls[j], float(best_score[j]) if lls[j] else None, bool(familiar[j]))
                if familiar[j]:
                    recog = list(lls[j])[int(best[j])]
                    familiar_to.append((j, joint, recog, known[j][recog]))
            if c.verify:  # the decision needs the modified errors: this motion's modifications first
                modified.update(self._modify_and_roll_out([(k, *f) for f in familiar_to], motions, observed,
                                                          scored, entries, learned_label))
            learn_now = [j for j, joint in enumerate(m.joint_names)
                         if decide(judged[joint][2], c, modified[(k, j)][4] if (k, j) in modified else np.nan,
                                   joint in learn[k])]
            for j in learn_now:
                joint = m.joint_names[j]
                label = _fresh_label(names[k], source.get(joint, {}))
                source.setdefault(joint, {})[label] = (k,)
                learned_label[(k, j)] = label
            plans.append((judged, familiar_to))
        # The learning part (eq. 9): λ_A of every joint learned (Baum-Welch and the emission model), one batch
        todo = list(learned_label)
        lam.update(zip(todo, self._learn(todo, by_joint, motions), strict=True))
        for k, j in todo:
            entries[(k, j)] = LearnedMotion(lam[(k, j)], own[k][0][j], len(observed[k][1]),
                                            observed[k][1][:, j].copy())
        if not c.verify:  # every familiar joint of every motion: modified and rolled out together
            modified.update(self._modify_and_roll_out([(k, *f) for k, (_, fam) in enumerate(plans) for f in fam],
                                                      motions, observed, scored, entries, learned_label))
        # The knowledge and the results, motion by motion
        results = []
        for k, m in enumerate(motions):
            judged, _ = plans[k]
            pos_obs, O = observed[k]
            xis, own_traj = own[k]
            learned_errs = motion_errors(m.q, own_traj)
            out = {}
            for j, joint in enumerate(m.joint_names):
                lls, score, _ = judged[joint]
                own_j = own_traj[:, j].copy()  # (the cached trajectory stays as it is)
                learned_err = float(learned_errs[j])
                steps = {"O": O[:, j], "pos_obs": pos_obs[:, j]}
                mod = modified.get((k, j))
                if (k, j) in learned_label:  # λ_A by Baum-Welch, ξ_A by the rhythmic DMP
                    label = learned_label[(k, j)]
                    self.knowledge.learn(joint, label, entries[(k, j)])
                    if mod:
                        steps["rejected_modification"] = {"source": mod[0], "error_deg": mod[4]}
                    out[joint] = JointResult(joint, Decision(True, label, label), lls, score, xis[j], own_j,
                                             learned_err, learned_err, steps)
                else:  # modifying part (eq. 15)
                    recog, xi_mod, steps2, traj, err = mod
                    steps.update(steps2)
                    self.knowledge.add_modifying(ModifyingData(joint, recog, names[k], xi_mod))
                    out[joint] = JointResult(joint, Decision(False, recog, names[k]), lls, score, xi_mod, traj,
                                             err, learned_err, steps)
            imit = Motion(f"{names[k]}_imitative", m.t, np.column_stack([out[j].trajectory for j in m.joint_names]),
                          m.joint_names)
            results.append(ImitationResult(names[k], out, m, imit))
        return results

    def _learn(self, pairs, by_joint, motions) -> list:
        """:meth:`learn_symbols` of joints ``(k, j)`` of the motions (``by_joint[k]``: O and Pos_A, a row per joint)."""
        return self.learn_symbols([by_joint[k][0][j] for k, j in pairs], [by_joint[k][1][j] for k, j in pairs],
                                  [motions[k].joint_names[j] for k, j in pairs])

    def _modify_and_roll_out(self, todo, motions, observed, scored, entries, learned_label) -> dict:
        """The modifying part (eq. 10–14) of familiar joints ``(k, j, joint, recog label, score key)``:
        those of one observation length and duration in one :func:`modify_many`, then every modified ξ
        of one length and frame rate in one rollout.  Returns ``(k, j) → (recog, ξ, steps, trajectory,
        eq. 16 error)``."""
        c = self.config
        by_label = {(motions[k].joint_names[j], lab): entries[(k, j)] for (k, j), lab in learned_label.items()
                    if (k, j) in entries}
        groups: dict = {}
        for item in todo:
            m = motions[item[0]]
            groups.setdefault((len(observed[item[0]][1]), len(m) / m.rate_hz), []).append(item)
        mods = {}
        for (n_obs, duration), items in groups.items():
            ents = [by_label[(joint, recog)] if (joint, recog) in by_label else self.knowledge.db_k[joint][recog]
                    for _, _, joint, recog, _ in items]
            joints = [joint for _, _, joint, _, _ in items]
            # D_recog of every λ_recog in one batched Viterbi (``reference="recorded"``), then eq. 10–14
            prefill_references(ents, joints, n_obs, c, self.elements, self._d_cache)
            out = modify_many(ents, [scored[(k, j, key)][1] for k, j, _, _, key in items], n_obs, joints, c,
                              self.elements, self._d_cache, pos=[observed[k][0][:, j] for k, j, _, _, _ in items],
                              duration_s=duration)
            for (k, j, _, recog, _), (xi_mod, steps) in zip(items, out, strict=True):
                mods[(k, j)] = (recog, xi_mod, steps)
        by_rate: dict = {}
        for k, j in mods:
            by_rate.setdefault((len(motions[k]), float(motions[k].rate_hz)), []).append((k, j))
        modified = {}
        for (T, rate), kj in by_rate.items():
            trajs = within_range(rollout([mods[x][1] for x in kj], T, 1.0 / rate, offset_mode=c.offset_mode),
                                 [motions[k].joint_names[j] for k, j in kj])
            errs = motion_errors(np.column_stack([motions[k].q[:, j] for k, j in kj]), trajs)  # eq. 16 of each
            for i, (k, j) in enumerate(kj):
                modified[(k, j)] = (*mods[(k, j)], trajs[:, i], float(errs[i]))
        return modified


def _prepare_logs(symbols) -> None:
    """Make the Viterbi logarithms (:meth:`MotionSymbol._log_params`) of the symbols that lack them,
    those of one shape in one stack."""
    MotionSymbol.prepare_logs([s for s in symbols if not s._logs_current()])


def _fresh_label(name: str, known: dict) -> str:
    """``name``, or ``name#2``, ``name#3`` … when this joint already learned a motion of that name."""
    label, k = name, 2
    while label in known:
        label, k = f"{name}#{k}", k + 1
    return label
