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
  ``reference="recorded"`` an earlier reading (the element vector λ_recog was trained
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
import functools
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .config import KNOWLEDGE_FIELDS, OBS_RATE_HZ, REFERENCE_FRAMES, ImitatorConfig
from .dmp import PrimitiveData, fit_primitives, rollout
from .elements import MotionElements
from .errors import ConfigError
from .joints import limit_arrays, servo_max_speed_deg_s
from .knowledge import LearnedMotion, ModifyingData, MotionKnowledge
from .memo import Memo, using
from .modifying import (
    PHASE_ALIGN_FRAMES,
    interp_periodic,
    median_periodic,
    modify,
    modify_many,
    prefill_references,
    smooth_periodic,
)
from .motion import Motion
from .recognising import align_rate_angles, phase_maps, read_best, shape_check
from .symbols import MotionSymbol, fit_symbols, soften_many
from .ties import LOG_P_TIE, first_max

__all__ = ["Imitator", "ImitatorConfig", "ImitationResult", "JointResult", "Decision", "motion_error",
           "observe", "fit_symbol", "familiarity", "judge", "decide", "modify", "modify_many", "prefill_references",
           "within_range", "OBS_RATE_HZ", "REFERENCE_FRAMES", "PHASE_ALIGN_FRAMES", "smooth_periodic",
           "median_periodic", "interp_periodic", "aligns", "performed"]


def within_range(q, joint_names) -> np.ndarray:
    """``q`` (T, J) clipped to the robot's joint ranges: what the robot can perform (and eq. 16 measures)."""
    return np.clip(np.asarray(q, dtype=float), *limit_arrays(joint_names))


def performed(q, joint_names, rate_hz: float) -> np.ndarray:
    """What the robot performs of a modified trajectory ``q`` (T, J): within its joint ranges, and no
    faster than its servos (:func:`imitlab.joints.servo_max_speed_deg_s`): each frame moves at most that far
    from the one before, from the first frame on, as a rate-limited servo follows its target.  A
    phase that follows the instruction (``config.phase="alignment"``) can read a learned motion faster
    than it was learned; eq. 16 measures what the robot can do."""
    q = within_range(q, joint_names)
    step = servo_max_speed_deg_s() / float(rate_hz) * (1 - 1e-9)  # (strictly within, whatever the rounding)
    d = np.diff(q, axis=0)
    fast = np.flatnonzero((np.abs(d) > step).any(axis=0)) if len(d) else []
    if not len(fast):
        return q
    out = q.copy()  # only the joints that would move too fast are followed frame by frame (the others are
    for j in fast:  # as they are, whatever else is performed with them)
        target, y = q[:, j].tolist(), [float(q[0, j])]
        for x in target[1:]:
            y.append(y[-1] + min(max(x - y[-1], -step), step))
        out[:, j] = y
    return out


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
        raise ConfigError(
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


def judge(scores, config: ImitatorConfig, *, recog: bool = True):
    """Eq. 8 and the threshold: the most familiar known motion and whether it is familiar.

    Parameters
    ----------
    scores : array_like (..., X)
        :func:`familiarity` of O_A under each known λ_X, in learning order; −inf where X is not known.
    config : ImitatorConfig
    recog : bool, optional
        False: leave λ_recog out (``best`` is None), for a caller that reads only the verdict.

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
    # the earliest learned of the motions tied for the best (imitlab.ties)
    best = first_max(safe, LOG_P_TIE) if recog else None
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
            raise ConfigError("verified reuse needs the modified joints' errors")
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
            raise ConfigError(f"a decision is written 'A' or 'A->B', got {notation!r}")
        parts = [p.strip() for p in notation.split(cls.ARROW)]
        if len(parts) > 2 or not all(parts):
            raise ConfigError(f"a decision is written 'A' or 'A->B', got {notation!r}")
        if len(parts) == 1:
            return cls(True, parts[0], parts[0])
        return cls(False, parts[0], parts[1])

    def __str__(self):
        return self.notation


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


def _in_own_memo(method):
    """Run an :class:`Imitator` method with the Imitator's memo as the one its work keeps values in."""
    @functools.wraps(method)
    def run(self, *args, **kwargs):
        with using(self.cache):
            return method(self, *args, **kwargs)
    return run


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
    cache : Memo, optional
        What the Imitator computes once and keeps (:mod:`imitlab.memo`): fitted λ by motion element
        vector, ξ by motion, the DMP's tables; shared with other Imitators if given (of any
        configuration: a key holds the parameters it depends on); :meth:`prefit` fills it in one batch.
        ``imitator.cache.clear()`` forgets it all; the results are the same with or without it.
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
                 cache: Memo | None = None, **params):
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
                raise ConfigError(f"the knowledge was made with other parameters (stored, requested): {diff}")
            knowledge.params = params
        self.knowledge = knowledge
        if cache is not None and not isinstance(cache, Memo):
            raise ConfigError(f"cache must be an imitlab.memo.Memo, got {type(cache).__name__}")
        self.cache = Memo() if cache is None else cache

    # -- the learning part's Baum-Welch, batched ---------------------------------------------------
    def _new_symbol(self) -> MotionSymbol:
        """An unfitted λ of this configuration (a copy of one made once: making one validates a
        whole configuration, which would cost more than fitting it)."""
        if getattr(self, "_template", None) is None:
            self._template = MotionSymbol.from_config(self.config)
            self._template_key = tuple(sorted(self._template.get_params().items()))
        return copy.copy(self._template)

    @_in_own_memo
    def fit_symbols(self, sequences) -> list[MotionSymbol]:
        """λ of each motion element vector (eq. 9's Baum-Welch), the missing ones fitted in one batch
        (:func:`imitlab.symbols.fit_symbols`) and kept in :attr:`cache`."""
        self._new_symbol()
        seqs = [np.ascontiguousarray(o, dtype=np.int64) for o in sequences]
        keys = [("λ", o.tobytes(), len(o), self._template_key) for o in seqs]
        found = {k: self.cache.find(k) for k in dict.fromkeys(keys)}
        todo = {k: o for k, o in zip(keys, seqs, strict=True) if found[k] is None}
        if todo:
            fitted = fit_symbols([self._new_symbol() for _ in todo], list(todo.values()))
            for k, sym in zip(todo, fitted, strict=True):
                self.cache.put(k, sym)
                found[k] = sym
        return [copy.copy(found[k]) for k in keys]  # λ is not changed after fitting

    @_in_own_memo
    def learn_symbols(self, sequences, positions, joints) -> list[MotionSymbol]:
        """λ of each joint to learn (eq. 9): Baum-Welch (:meth:`fit_symbols`), then the emission
        model of the configuration (:func:`imitlab.symbols.soften_many` on the soft elements of
        Pos_A), the missing ones in one batch, kept in :attr:`cache`.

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
        found = {k: self.cache.find(k) for k in dict.fromkeys(keys)}
        todo: dict = {}
        for i, k in enumerate(keys):
            if found[k] is None:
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
                self.cache.put(keys[i], hard[i])
                found[keys[i]] = hard[i]
        _prepare_logs(list(found.values()))  # the Viterbi's logarithms, once per learned λ (its copies share them)
        return [copy.copy(found[k]) for k in keys]  # λ is not changed after learning

    @_in_own_memo
    def primitives(self, motions) -> list:
        """ξ of every joint of each motion (eq. 3–6, :func:`~imitlab.dmp.fit_primitives`) and the
        trajectories they generate, within the joint ranges: ``[(xis, trajectory (T, J)), ...]``.
        The motions of one length and rate are fitted and rolled out together; kept in
        :attr:`cache`."""
        c = self.config
        keys = [("own", m.q.tobytes(), m.q.shape, float(m.rate_hz), c.n_kernels, tuple(m.joint_names))
                for m in motions]
        found = {k: self.cache.find(k) for k in dict.fromkeys(keys)}
        by_shape: dict = {}
        for m, k in zip(motions, keys, strict=True):
            if found[k] is None:
                by_shape.setdefault((len(m), float(m.rate_hz)), {})[k] = m
        for (T, rate), todo in by_shape.items():
            dt = 1.0 / rate
            ms = list(todo.values())
            xis = fit_primitives(np.hstack([m.q for m in ms]), dt, c.n_kernels)
            traj = rollout(xis, T, dt)
            start = 0
            for k, m in todo.items():
                J = m.q.shape[1]
                found[k] = (xis[start:start + J], within_range(traj[:, start:start + J], m.joint_names))
                self.cache.put(k, found[k])
                start += J
        return [found[k] for k in keys]

    @_in_own_memo
    def prefit(self, motions) -> None:
        """Learn the motion symbols of every joint of every motion in one batch (:meth:`learn_symbols`),
        and their primitives (:meth:`primitives`), so that learning them later (:meth:`imitate`)
        finds them in :attr:`cache`.  Changes no knowledge."""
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

    @_in_own_memo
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

    @_in_own_memo
    def modify(self, joint: str, source: str, motion: Motion):
        """Force the modifying part (eq. 10–14) of one joint of ``motion`` from the learned ``source``.

        Whatever Th says; for showing the steps of any pair (the paper's Fig. 6).  Returns
        ``(log P, ξ_source→A, steps, trajectory)``; the knowledge is not changed."""
        entry = self.knowledge.db_k[joint][source]
        pos, O = self.observe(motion)
        j = motion.joint_names.index(joint)
        lp, states = entry.symbol.decode(O[:, j], complete_pass=self.config.complete_pass)
        xi_mod, steps = modify(entry, states, len(O), joint, self.config, self.elements,
                               pos=pos[:, j], duration_s=len(motion) / motion.rate_hz)
        traj = performed(rollout([xi_mod], len(motion), 1.0 / motion.rate_hz, offset_mode=self.config.offset_mode),
                         [joint], motion.rate_hz)[:, 0]
        return lp, xi_mod, steps, traj

    @_in_own_memo
    def alignment(self, motion: Motion, joint: str, source: str) -> dict:
        """λ_source's alignment of one joint of ``motion`` on the angles, whatever Th says: ``log_p`` (eq.
        8, from the better start with ``cyclic_start``), ``lag``, ``phase`` (the phase map) and
        ``shape_residual`` (:func:`imitlab.recognising.phase_maps`).  Changes nothing."""
        c = self.config
        entry = self.knowledge.db_k[joint][source]
        pos, O = self.observe(motion)
        j = motion.joint_names.index(joint)
        lp, paths, lags, _ = read_best([entry.symbol], O[:, j][None], c, entries=[entry], pos=pos[:, j][None],
                                       joints=[joint], elements=self.elements)
        lag = int(lags[0])
        phase, residual = phase_maps([entry], paths, [lag], align_rate_angles(motion, [j]), len(O), c.n_states,
                                     complete_pass=c.complete_pass)
        return {"log_p": float(lp[0]), "lag": lag, "phase": phase[0], "shape_residual": float(residual[0])}

    # -- the system ------------------------------------------------------------------------------
    @_in_own_memo
    def imitate(self, motion: Motion, name: str | None = None, *, learn: tuple | set = (),
                batched: bool = True) -> ImitationResult:
        """Imitate one instructed motion and update the knowledge: the paper's Fig. 2, joint by joint.

        Observe A (eq. 7); then for each joint: recognise it under every learned λ (eq. 8), decide
        against Th_familiar (eq. 8; beyond the paper, the shape check and the check of the modified
        error), and either learn it (λ_A by Baum-Welch, ξ_A by the rhythmic DMP: eq. 3–6, stored in DB_K
        by eq. 9) or modify the learned motion it resembles (eq. 10–14, stored in DB_M by eq. 15).

        The loop below is the method.  ``batched=True`` (the default) runs the same work through the
        batch engine, :meth:`imitate_many`: every joint's Viterbi runs, alignments, modifications and
        Baum-Welch fits in one batch each, several times faster and the same to the bit (the tests
        compare the two on every reading).

        Parameters
        ----------
        motion : Motion
            The instructed motion; every joint in it is imitated.
        name : str, optional
            Its label in the knowledge and the notation (default ``motion.name``).
        learn : collection of str, optional
            Joints to learn whatever recognition says (used by verified reuse's physics step).
        batched : bool, optional
            Run the batch engine (default) instead of the loop, with the same results.

        Returns
        -------
        ImitationResult
        """
        if batched:
            return self.imitate_many([motion], [name], learn=[learn])[0]
        (motion,), (name,), (forced,) = self._arguments([motion], [name], [learn])
        pos, O = self.observe(motion)  # eq. 7: Pos_A and O_A at the observation rate
        ((xis, own),) = self.primitives([motion])  # ξ_A of every joint (eq. 3–6), kept if a joint is learned
        own_errors = motion_errors(motion.q, own)  # eq. 16 of learning: Fig. 7's "learned" bar
        out = {}
        for j, joint in enumerate(motion.joint_names):
            seen = _Joint(motion, name, j, joint, pos[:, j], O[:, j])
            known = self.knowledge.db_k.get(joint, {})
            scored = self._recognise_joint(seen, known)  # eq. 8: log P(O_A | λ_X), every λ_X of DB_K
            verdict = self._judge_joint(seen, known, scored)  # eq. 8: λ_recog, Th (and the shape check)
            mod = self._modify_joint(seen, known, scored, verdict) if verdict.familiar else None  # eq. 10–14
            if decide(verdict.familiar, self.config, mod[4] if mod else np.nan, joint in forced):
                lam = self.learn_symbols([seen.O], [seen.pos], [joint])[0]  # λ_A by Baum-Welch
                entry = LearnedMotion(lam, xis[j], len(O), seen.O.copy())  # with ξ_A (eq. 3–6)
                label = _fresh_label(name, known)
            else:
                entry = label = None
            out[joint] = self._stored(seen, verdict, label, entry, mod, xis[j], own[:, j], own_errors[j])  # eq. 9, 15
        return self._result(motion, name, out)

    def _recognise_joint(self, seen: _Joint, known: dict) -> dict:
        """Eq. 8 of one joint under every learned λ of that joint (``known``: label → LearnedMotion), from
        the better start with ``cyclic_start``: label → (log P, Q_A^recog in A's frame order, the start
        lag, the path as scored, λ's amplitude or None)."""
        c = self.config
        labels = list(known)
        if not labels:
            return {}
        K = len(labels)
        lp, paths, lags, rescale = read_best([known[x].symbol for x in labels], np.repeat(seen.O[None], K, axis=0), c,
                                             entries=[known[x] for x in labels],
                                             pos=np.repeat(seen.pos[None], K, axis=0), joints=[seen.joint] * K,
                                             elements=self.elements)
        return {x: _scored(lp[i], paths[i], int(lags[i]), rescale[i]) for i, x in enumerate(labels)}

    def _judge_joint(self, seen: _Joint, known: dict, scored: dict) -> _Verdict:
        """Eq. 8's decision of one joint: the familiarity of every λ, the shape check of those Th accepts
        (beyond the paper), λ_recog and whether it is familiar."""
        c = self.config
        lls = {x: scored[x][0] for x in known}
        scores = familiarity(np.array([list(lls.values()) or [-np.inf]]), len(seen.O), c)
        checked = []
        if aligns(c):  # the alignment on the angles of every λ that Th accepts: the shape check
            cands = [i for i in range(len(lls)) if scores[0, i] >= c.threshold]
            labels = [list(lls)[i] for i in cands]
            phase, residual, refused = shape_check([known[x] for x in labels], [scored[x][3] for x in labels],
                                                   [scored[x][2] for x in labels],
                                                   align_rate_angles(seen.motion, [seen.j] * len(labels)),
                                                   len(seen.O), c)
            checked = sorted([(phase[t], float(residual[t]), scored[x][2], x, float(scores[0, i]))
                              for t, (i, x) in enumerate(zip(cands, labels, strict=True))], key=lambda r: -r[4])
            scores[0, [i for i, r in zip(cands, refused, strict=True) if r]] = -np.inf
        best, best_score, familiar = judge(scores, c)
        recog = list(lls)[int(best[0])] if familiar[0] else None
        shown = [x[:4] for x in checked if not familiar[0] or x[3] == recog]
        return _Verdict(lls, float(best_score[0]) if lls else None, bool(familiar[0]), recog,
                        shown[0] if shown else None)

    def _modify_joint(self, seen: _Joint, known: dict, scored: dict, verdict: _Verdict) -> tuple:
        """The modifying part of one familiar joint (eq. 10–14) and what the robot performs of it:
        ``(recog, ξ_recog→A, steps, trajectory, eq. 16 error)``."""
        c, m = self.config, seen.motion
        _, states, lag, _, rescale = scored[verdict.recog]
        phase = verdict.aligned[0] if c.phase == "alignment" and verdict.aligned is not None else None
        xi, steps = modify(known[verdict.recog], states, len(seen.O), seen.joint, c, self.elements, pos=seen.pos,
                           duration_s=len(m) / m.rate_hz, phase=phase, lag=lag, rescale=rescale)
        traj = performed(rollout([xi], len(m), 1.0 / m.rate_hz, offset_mode=c.offset_mode), [seen.joint],
                         m.rate_hz)
        return verdict.recog, xi, steps, traj[:, 0], float(motion_errors(m.q[:, [seen.j]], traj)[0])

    def _stored(self, seen: _Joint, verdict: _Verdict, label, entry, mod, xi_own, traj_own, err_own) -> JointResult:
        """One joint's knowledge and result: DB_K ∪= {(λ_A, ξ_A)} under ``label`` (eq. 9), or DB_M ∪=
        {ξ_recog→A} (eq. 15)."""
        steps = {"O": seen.O, "pos_obs": seen.pos}
        if verdict.aligned is not None:
            a = verdict.aligned
            steps.update({"shape_residual": a[1], "start_lag": a[2], "shape_source": a[3]})
        err_own = float(err_own)
        if label is not None:  # λ_A by Baum-Welch, ξ_A by the rhythmic DMP (eq. 9)
            self.knowledge.learn(seen.joint, label, entry)
            if mod:
                steps["rejected_modification"] = {"source": mod[0], "error_deg": mod[4]}
            return JointResult(seen.joint, Decision(True, label, label), verdict.lls, verdict.score, xi_own,
                               traj_own.copy(), err_own, err_own, steps)
        recog, xi_mod, steps_mod, traj, err = mod  # the modifying part (eq. 15)
        steps.update(steps_mod)
        self.knowledge.add_modifying(ModifyingData(seen.joint, recog, seen.name, xi_mod))
        return JointResult(seen.joint, Decision(False, recog, seen.name), verdict.lls, verdict.score, xi_mod, traj,
                           err, err_own, steps)

    @staticmethod
    def _result(motion: Motion, name: str, joints: dict) -> ImitationResult:
        imit = Motion(f"{name}_imitative", motion.t,
                      np.column_stack([joints[j].trajectory for j in motion.joint_names]), motion.joint_names)
        return ImitationResult(name, joints, motion, imit)

    @_in_own_memo
    def imitate_many(self, motions, names=None, *, learn=None) -> list[ImitationResult]:
        """Imitate several instructed motions one after another, the knowledge growing between them:
        what :meth:`imitate` of each in turn gives, to the bit, with the work of all of them batched.

        Fig. 2, box by box: observe every motion (eq. 7); recognise every joint under every λ it may know
        by then (eq. 8: the knowledge's, and those the earlier motions learn, in one batched Viterbi);
        decide, motion by motion (Th, and beyond the paper the shape check and the check of the modified
        error); learn every joint to learn in one batch (eq. 3–6); modify every familiar joint (eq.
        10–14); store DB_K and DB_M (eq. 9, 15).  Where a decision needs a motion's own modifications
        (the check) or alignments, the motions are taken one at a time.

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
        motions, names, learn = self._arguments(motions, names, learn)
        if (c.verify or aligns(c)) and len(motions) > 1:  # decisions that need this motion's own work first
            return [self.imitate_many([m], [n], learn=[f])[0] for m, n, f in zip(motions, names, learn, strict=True)]
        run = self._observe_all(motions, names, learn)  # eq. 7, ξ_A of every joint, λ the earlier ones may learn
        self._recognise_all(run)  # eq. 8: every joint of every motion under every λ it may know
        for k in range(len(motions)):
            self._decide(run, k)  # eq. 8 and Th (and the shape check, the check): learn or modify
        self._learning_part(run)  # eq. 3–6 and 9's λ_A: every joint to learn, one batch
        if not c.verify:  # eq. 10–14: every familiar joint of every motion, modified and rolled out together
            run.modified.update(self._modify_and_roll_out(
                [(k, *f) for k, (_, fam) in enumerate(run.plans) for f in fam], motions, run.observed, run.scored,
                run.entries, run.learned_label, run.aligned))
        return [self._store(run, k) for k in range(len(motions))]  # DB_K and DB_M (eq. 9, 15)

    def _arguments(self, motions, names, learn):
        """``imitate_many``'s arguments, checked: (motions, names, forced joints per motion)."""
        motions = [self._check_motion(m) for m in motions]
        names = list(names) if names is not None else [None] * len(motions)
        if len(names) != len(motions):
            raise ConfigError(f"names= needs one name per motion: {len(motions)} motions, {len(names)} names")
        names = [str(n or m.name) for n, m in zip(names, motions, strict=True)]
        learn = [set(x) for x in (learn if learn is not None else [()] * len(motions))]
        if len(learn) != len(motions):
            raise ConfigError(f"learn= needs one collection per motion: {len(motions)} motions, {len(learn)} given")
        for m, forced in zip(motions, learn, strict=True):
            unknown = forced - set(m.joint_names)
            if unknown:
                raise ConfigError(f"learn= names joints the motion does not have: {sorted(unknown)}")
        return motions, names, learn

    def _observe_all(self, motions, names, learn) -> _Run:
        """The observation of every motion (eq. 7), ξ_A of every joint (to learn, and for the learned error
        of Fig. 7), and λ of every joint of the motions before the last (the later ones are scored under
        them), in one batch."""
        observed = [self.observe(m) for m in motions]
        by_joint = [(np.ascontiguousarray(O.T), np.ascontiguousarray(pos.T)) for pos, O in observed]  # joint by joint
        early = [(k, j) for k in range(len(motions) - 1) for j in range(len(motions[k].joint_names))]
        lam = dict(zip(early, self._learn(early, by_joint, motions), strict=True))
        source = {joint: {lab: lab for lab in known} for joint, known in self.knowledge.db_k.items()}
        return _Run(motions, names, learn, observed, by_joint, self.primitives(motions), lam, source)

    def _recognise_all(self, run: _Run) -> None:
        """Eq. 8's Viterbi of every joint of every motion under every λ it may know by then (the
        knowledge's, by label, and the earlier motions', by (x,): used if x learns that joint), one batch
        per observation length, from the better start (``cyclic_start``); fills ``run.scored``."""
        c, motions, observed = self.config, run.motions, run.observed
        by_length: dict = {}
        for k in range(len(motions)):
            by_length.setdefault(len(observed[k][1]), []).append(k)
        for ks in by_length.values():
            rows = [(k, j, key, sym) for k in ks for j, joint in enumerate(motions[k].joint_names)
                    for key, sym in self._candidates(run, k, joint)]
            if not rows:
                continue
            obs = np.stack([observed[k][1][:, j] for k, j, _, _ in rows])
            other = self._other_rows(rows, motions, observed) if c.cyclic_start or c.free_amplitude else {}
            # (with the other reading, one motion at a time: every candidate is known)
            lp_all, paths_all, lags, rescale = read_best([r[3] for r in rows], obs, c, **other)
            for i, ((k, j, key, _), lp, path) in enumerate(zip(rows, lp_all, paths_all, strict=True)):
                run.scored[(k, j, key)] = _scored(lp, path, int(lags[i]), rescale[i])

    def _candidates(self, run: _Run, k: int, joint: str) -> list:
        """The (key, λ) a joint of motion ``k`` may be recognised under: the knowledge's, then the earlier
        motions' (if they learn it)."""
        motions = run.motions
        return [(lab, e.symbol) for lab, e in self.knowledge.db_k.get(joint, {}).items()] + \
            [((x,), run.lam[(x, motions[x].joint_names.index(joint))]) for x in range(k)
             if joint in motions[x].joint_names]

    def _decide(self, run: _Run, k: int) -> None:
        """The recognising part's decision for every joint of motion ``k`` (eq. 8 and Th; beyond the paper
        the shape check and the check of the modified error): which joints are learned, under which label."""
        c, m = self.config, run.motions[k]
        n_obs = len(run.observed[k][1])
        judged, familiar_to = {}, []
        known = [run.source.get(joint, {}) for joint in m.joint_names]
        lls = [{lab: run.scored[(k, j, key)][0] for lab, key in kn.items()} for j, kn in enumerate(known)]
        table = np.full((len(known), max([len(x) for x in lls] + [1])), -np.inf)  # every joint at once
        for j, ll in enumerate(lls):
            table[j, :len(ll)] = list(ll.values())
        scores = familiarity(table, n_obs, c)
        if aligns(c):  # the alignment on the angles of every λ that Th accepts: the shape check
            checked = self._shape_check(k, m, known, lls, scores, run.observed, run.scored)
        best, best_score, familiar = judge(scores, c)
        for j, joint in enumerate(m.joint_names):
            judged[joint] = (lls[j], float(best_score[j]) if lls[j] else None, bool(familiar[j]))
            if familiar[j]:
                recog = list(lls[j])[int(best[j])]
                familiar_to.append((j, joint, recog, known[j][recog]))
            if aligns(c):  # the phase map of λ_recog (or the shape of the best λ Th accepted)
                shown = [x for x in checked.get(j, []) if not familiar[j] or x[3] == recog]
                if shown:
                    run.aligned[(k, j)] = shown[0]
        if c.verify:  # the decision needs the modified errors: this motion's modifications first
            run.modified.update(self._modify_and_roll_out([(k, *f) for f in familiar_to], run.motions, run.observed,
                                                          run.scored, run.entries, run.learned_label, run.aligned))
        for j, joint in enumerate(m.joint_names):
            err = run.modified[(k, j)][4] if (k, j) in run.modified else np.nan
            if decide(judged[joint][2], c, err, joint in run.learn[k]):
                label = _fresh_label(run.names[k], run.source.get(joint, {}))
                run.source.setdefault(joint, {})[label] = (k,)
                run.learned_label[(k, j)] = label
        run.plans.append((judged, familiar_to))

    def _learning_part(self, run: _Run) -> None:
        """The learning part's λ_A (Baum-Welch and the emission model) of every joint to learn, one batch,
        with its ξ_A (eq. 3–6): ``run.entries``."""
        todo = list(run.learned_label)
        run.lam.update(zip(todo, self._learn(todo, run.by_joint, run.motions), strict=True))
        for k, j in todo:
            run.entries[(k, j)] = LearnedMotion(run.lam[(k, j)], run.own[k][0][j], len(run.observed[k][1]),
                                                run.observed[k][1][:, j].copy())

    def _store(self, run: _Run, k: int) -> ImitationResult:
        """Motion ``k``'s knowledge (DB_K ∪= {(λ_A, ξ_A)}, eq. 9; DB_M ∪= {ξ_recog→A}, eq. 15) and result."""
        m, name = run.motions[k], run.names[k]
        judged, _ = run.plans[k]
        pos_obs, O = run.observed[k]
        xis, own_traj = run.own[k]
        learned_errs = motion_errors(m.q, own_traj)
        out = {}
        for j, joint in enumerate(m.joint_names):
            lls, score, familiar = judged[joint]
            verdict = _Verdict(lls, score, familiar, None, run.aligned.get((k, j)))
            out[joint] = self._stored(_Joint(m, name, j, joint, pos_obs[:, j], O[:, j]), verdict,
                                      run.learned_label.get((k, j)), run.entries.get((k, j)), run.modified.get((k, j)),
                                      xis[j], own_traj[:, j], learned_errs[j])
        return self._result(m, name, out)

    def _learn(self, pairs, by_joint, motions) -> list:
        """:meth:`learn_symbols` of joints ``(k, j)`` of the motions (``by_joint[k]``: O and Pos_A, a row per joint)."""
        return self.learn_symbols([by_joint[k][0][j] for k, j in pairs], [by_joint[k][1][j] for k, j in pairs],
                                  [motions[k].joint_names[j] for k, j in pairs])

    def _other_rows(self, rows, motions, observed) -> dict:
        """What :func:`imitlab.recognising.read_best` needs for the other reading of candidate rows
        ``(k, j, label, λ)``: each row's learned motion, A's angles, the joints and the elements."""
        joints = [motions[k].joint_names[j] for k, j, _, _ in rows]
        entries = [self.knowledge.db_k[joint][key] for joint, (_, _, key, _) in zip(joints, rows, strict=True)]
        return {"entries": entries,
                "pos": np.stack([observed[k][0][:, j] for k, j, _, _ in rows]), "joints": joints,
                "elements": self.elements}

    def _shape_check(self, k, m, known, lls, scores, observed, scored) -> dict:
        """The shape check (:func:`imitlab.recognising.shape_check`) of every (joint, λ) of motion ``k``
        whose score reaches Th, in one batch; a refused λ's entry of ``scores`` is set to −inf (in place).
        Returns joint index → ``[(phase map, residual, start lag, label), ...]``, best score first."""
        c = self.config
        cands = [(j, i, lab) for j, ll in enumerate(lls) for i, lab in enumerate(ll) if scores[j, i] >= c.threshold]
        if not cands:
            return {}
        joints = [m.joint_names[j] for j, _, _ in cands]
        ents = [self.knowledge.db_k[jn][known[j][lab]] for jn, (j, _, lab) in zip(joints, cands, strict=True)]
        rows = [scored[(k, j, known[j][lab])] for j, _, lab in cands]
        phase, residual, refused = shape_check(ents, [r[3] for r in rows], [r[2] for r in rows],
                                               align_rate_angles(m, [j for j, _, _ in cands]), len(observed[k][1]), c)
        out: dict = {}
        for x, (j, i, lab) in enumerate(cands):
            out.setdefault(j, []).append((phase[x], float(residual[x]), rows[x][2], lab, float(scores[j, i])))
            if refused[x]:
                scores[j, i] = -np.inf
        return {j: [x[:4] for x in sorted(v, key=lambda x: -x[4])] for j, v in out.items()}

    def _modify_and_roll_out(self, todo, motions, observed, scored, entries, learned_label, aligned=None) -> dict:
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
            prefill_references(ents, joints, n_obs, c, self.elements)
            aligned = aligned or {}
            out = modify_many(ents, [scored[(k, j, key)][1] for k, j, _, _, key in items], n_obs, joints, c,
                              self.elements, pos=[observed[k][0][:, j] for k, j, _, _, _ in items],
                              duration_s=duration, lags=[scored[(k, j, key)][2] for k, j, _, _, key in items],
                              rescales=[scored[(k, j, key)][4] for k, j, _, _, key in items],
                              phases=[aligned[(k, j)][0] if c.phase == "alignment" and (k, j) in aligned else None
                                      for k, j, _, _, _ in items])
            for (k, j, _, recog, _), (xi_mod, steps) in zip(items, out, strict=True):
                mods[(k, j)] = (recog, xi_mod, steps)
        by_rate: dict = {}
        for k, j in mods:
            by_rate.setdefault((len(motions[k]), float(motions[k].rate_hz)), []).append((k, j))
        modified = {}
        for (T, rate), kj in by_rate.items():
            trajs = performed(rollout([mods[x][1] for x in kj], T, 1.0 / rate, offset_mode=c.offset_mode),
                              [motions[k].joint_names[j] for k, j in kj], rate)
            errs = motion_errors(np.column_stack([motions[k].q[:, j] for k, j in kj]), trajs)  # eq. 16 of each
            for i, (k, j) in enumerate(kj):
                modified[(k, j)] = (*mods[(k, j)], trajs[:, i], float(errs[i]))
        return modified


class _Joint(NamedTuple):
    """One joint of an instructed motion, as :meth:`Imitator.imitate` watches it."""

    motion: Motion
    name: str
    j: int
    joint: str
    pos: np.ndarray  # Pos_A of the joint at the observation rate
    O: np.ndarray  # O_A of the joint (eq. 7)


class _Verdict(NamedTuple):
    """The recognising part's verdict on one joint (eq. 8)."""

    lls: dict  # label → log P(O_A | λ_label)
    score: float | None  # the best familiarity (None: nothing learned for this joint)
    familiar: bool
    recog: str | None  # λ_recog's label, when familiar
    aligned: tuple | None  # (phase map, residual, start lag, label) of the shape check's λ


def _scored(lp, path, lag: int, rescale) -> tuple:
    """One joint's score under one λ: (log P, Q_A^recog in A's frame order, the start lag, the path as
    scored, λ's amplitude reading or None)."""
    return float(lp), np.roll(path, -lag) if lag else path, lag, path, rescale


@dataclass
class _Run:
    """What one call of :meth:`Imitator.imitate_many` works on, box by box of Fig. 2."""

    motions: list
    names: list
    learn: list
    observed: list
    by_joint: list
    own: list
    lam: dict
    source: dict
    scored: dict = field(default_factory=dict)
    learned_label: dict = field(default_factory=dict)
    entries: dict = field(default_factory=dict)
    plans: list = field(default_factory=list)
    modified: dict = field(default_factory=dict)
    aligned: dict = field(default_factory=dict)


def aligns(config: ImitatorConfig) -> bool:
    """Whether recognition or modification reads λ_recog's alignment beyond the paper (a start search,
    the shape check, a phase along the alignment): then a motion's decisions need its own work first."""
    return config.cyclic_start or config.free_amplitude or config.shape_tolerance > 0 or config.phase == "alignment"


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
