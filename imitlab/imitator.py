"""The imitative motion generation system (paper §III, Fig. 2), joint by joint.

For each joint of an instructed motion A:

1. **Recognise** (§III-A).  Resample Pos_A to the observation rate and quantise it into the motion
   element vector O_A (eq. 7).  Score O_A under every motion symbol λ_X this joint has learned by
   Viterbi and take the best, λ_recog (eq. 8).
2. If log P(O_A | λ_recog) < Th_familiar, or the joint knows nothing yet, **learn** (§III-B):
   Baum-Welch λ_A, rhythmic-DMP ξ_A, DB_K ∪= {(λ_A, ξ_A)} (eq. 9), generate Pos_A^imit.
3. Otherwise **modify** (§III-C): E_A from λ_recog's emissions along the Viterbi path (eq. 10);
   generate Pos_recog^imit stretched to A's length and quantise it into D_recog (eq. 11);
   ξ_recog→A keeps W and r0 (eq. 12), takes the per-frame offset Y_m from E_A − D_recog (eq. 13)
   and τ scaled by T_A / T_recog (eq. 14); DB_M ∪= {ξ_recog→A} (eq. 15); generate Pos_A^imit.

The motion error err_X (eq. 16) is the mean absolute difference between the instructed and the
imitative trajectory in degrees, at the instructed motion's own rate.

Reading eq. 13 and 14
---------------------
* Eq. 13, *additive* (default): y_m_i = y_m^recog + (e_A_i − d_recog_i).  Read literally, eq. 13
  *replaces* y_m by e_A_i − d_recog_i, a difference near 0°, which moves the oscillation's centre
  to about 0° whatever the joint's learned offset was; ``offset="literal"`` does that, to compare.
* E_A − D_recog is averaged over ``offset_window`` states' length, 1.5 · T_A / N frames by default
  (``offset_smoothing="none"`` uses it raw).  Within a state E_A is one value (the state's mean
  element), so the raw difference steps at every state change.  Measured on A…G (mean modified
  error of driving joints in Table II / in 1.3× slower, 0.9× smaller copies): window 0 →
  9.6° / 5.1°, 1 state → 8.4° / 4.2°, 1.5 → 8.7° / 3.8°, 2 → 9.4° / 3.4°, 3 → 11.7° / 2.8°.
* D_recog, ``reference="expected"`` (default): eq. 10 and eq. 11 estimate A and recog in two
  different ways — E_A is a state's *mean* element, D_recog the *nearest* element — so their
  difference is never zero, not even when A is recog itself (4–6° of error on A…G imitated twice).
  imitlab reads recog the way it reads A: the element vector λ_recog was trained on, stretched
  to T_A frames, decoded by λ_recog, and its expected elements (eq. 10) are D_recog.  Then
  imitating a motion twice reproduces it exactly.  ``reference="nearest"`` is eq. 11 as
  printed: the nearest elements of Pos_recog^imit.
* A per-frame Y_m shifts the output frame by frame (``offset_mode="output"``, default), which is
  what a constant y_m does; ``"attractor"`` feeds it through eq. 4, whose lag smears it.
* Eq. 14 writes τ^recog→A = T_A / T_recog, with the learned τ taken as the unit; imitlab stores τ
  in seconds, so the modified τ is τ_recog · T_A / T_recog, with T counted in frames at the
  observation rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .dmp import DEFAULT_N_KERNELS, PrimitiveData, fit_primitives, rollout
from .elements import MotionElements
from .knowledge import LearnedMotion, ModifyingData, MotionKnowledge
from .motion import Motion
from .symbols import EMISSION_FLOOR, TRANSITION_FLOOR, MotionSymbol, decode_many

__all__ = ["Imitator", "ImitationResult", "JointResult", "motion_error", "OBS_RATE_HZ"]

#: Default observation rate of the HMMs, frames per second.  Measured on the Radio Gymnastics
#: motions (5.6 s each) with N = 20, N_q = 10 and the emission floor 1e-3: at 10 Hz (56 frames,
#: about 3 per state) every joint scores −33 … −61 under its own λ, so Th = −100 accepts a motion
#: seen before, while moving joints of other motions score far below −100.  At 15 Hz one joint
#: of C already scores −107 under its own λ, at 20 Hz most driving joints do (−94 … −148), and
#: at 5 Hz too much looks familiar (D's arms modified from A and B with 15–25° errors).
OBS_RATE_HZ = 10.0
#: Frames the length-normalised threshold refers to (5.6 s at 10 Hz).
REFERENCE_FRAMES = 56


def state_means(x, states) -> np.ndarray:
    """Replace every frame of ``x`` by the mean over the run of frames in the same HMM state."""
    x = np.asarray(x, dtype=float)
    states = np.asarray(states)
    out = np.empty_like(x)
    starts = np.flatnonzero(np.r_[True, states[1:] != states[:-1]])
    ends = np.r_[starts[1:], len(x)]
    for a, b in zip(starts, ends, strict=False):
        out[a:b] = x[a:b].mean()
    return out


def smooth_periodic(x, width: float) -> np.ndarray:
    """Centred moving average over ``width`` frames (fractional widths allowed), wrapping around
    the period."""
    x = np.asarray(x, dtype=float)
    if width <= 1:
        return x.copy()
    half = width / 2
    k = np.arange(-int(np.ceil(half)), int(np.ceil(half)) + 1)
    w = np.clip(half + 0.5 - np.abs(k), 0, 1)
    w /= w.sum()
    n = len(x)
    if n <= len(k):
        return np.full(n, x.mean())
    return (x[(np.arange(n)[:, None] + k) % n] * w).sum(axis=1)


def motion_error(instructed, imitative) -> float:
    """Eq. 16: err = (1/T) Σ_t |pos_t − pos_t^imit|, degrees."""
    a, b = np.asarray(instructed, float), np.asarray(imitative, float)
    return float(np.mean(np.abs(a - b)))


@dataclass
class JointResult:
    """What happened to one joint.

    Attributes
    ----------
    joint : str
    decision : str
        Paper notation: ``'A'`` (learned as A) or ``'A->B'`` (B made by modifying A).
    learned : bool
    source : str
        The motion whose knowledge generated the trajectory (A itself when learned).
    log_likelihoods : dict of str to float
        log P(O_A | λ_X) for every motion X the joint knew before.
    score : float or None
        The value compared with Th (normalised when that option is on); None if nothing was known.
    primitive : PrimitiveData
        ξ_A, or ξ_recog→A.
    trajectory : ndarray (T,)
        Pos_A^imit in degrees at the instructed rate.
    error_deg : float
        err (eq. 16).
    learned_error_deg : float
        The error had this joint been learned instead (Fig. 7's comparison).
    steps : dict
        Intermediate vectors at the observation rate: ``O``, ``states``, ``E``, ``D``, ``offset``.
    """

    joint: str
    decision: str
    learned: bool
    source: str
    log_likelihoods: dict
    score: float | None
    primitive: PrimitiveData
    trajectory: np.ndarray
    error_deg: float
    learned_error_deg: float
    steps: dict = field(default_factory=dict, repr=False)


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
    """

    name: str
    joints: dict
    instructed: Motion
    motion: Motion

    @property
    def decisions(self) -> dict:
        """Joint → notation ('A', 'A->B')."""
        return {j: r.decision for j, r in self.joints.items()}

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

    n_learned = learning_cost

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
    n_states : int
        N, HMM states (paper: 20).
    n_levels : int
        N_q, motion elements (paper: 10).
    threshold : float
        Th_familiar (paper: −100).
    obs_rate_hz : float
        Observation rate of the HMMs, frames per second (default 10; see :data:`OBS_RATE_HZ` and
        :mod:`imitlab.symbols` for why log P, and so Th, depends on it).
    n_kernels : int
        DMP kernels per joint.
    emission_floor, transition_floor : float
        Least HMM emission and transition probabilities (see :mod:`imitlab.symbols`).
    complete_pass : bool
        Variant: the Viterbi path must end in the last state (off in the paper).  It stops a
        still joint from looking familiar to a moving motion by sitting in one state.
    normalized_threshold : bool
        Variant: compare log P · (reference_frames / T) with Th, so Th means the same for short
        and long motions (off in the paper).
    reference_frames : int
        The length the normalised threshold refers to (default 56 = 5.6 s at 10 Hz).
    offset : {"additive", "literal"}
        Reading of eq. 13 (see the module docstring).
    offset_smoothing : {"state", "none"}
        Average E_A − D_recog over ``offset_window`` HMM states' length, or use it raw.
    offset_window : float
        Width of that average in states (default 1.5).
    offset_mode : {"output", "attractor"}
        A per-frame Y_m shifts the output directly, or goes through eq. 4 (see :func:`imitlab.dmp.rollout`).
    reference : {"expected", "nearest"}
        How D_recog is read (see the module docstring); "nearest" is eq. 11 as printed.
    limits : dict, optional
        ``{joint: (θ_min, θ_max)}`` for the motion elements; default the model's joint limits.
    random_state : int
        Seed for every HMM fit.
    knowledge : MotionKnowledge, optional
        Start from existing knowledge (e.g. :meth:`MotionKnowledge.load`).

    Attributes
    ----------
    knowledge : MotionKnowledge
        DB_K and DB_M, kept between calls to :meth:`imitate`.
    """

    def __init__(self, n_states: int = 20, n_levels: int = 10, threshold: float = -100.0, *,
                 obs_rate_hz: float = OBS_RATE_HZ, n_kernels: int = DEFAULT_N_KERNELS,
                 emission_floor: float = EMISSION_FLOOR, transition_floor: float = TRANSITION_FLOOR,
                 complete_pass: bool = False,
                 normalized_threshold: bool = False, reference_frames: int = REFERENCE_FRAMES,
                 offset: str = "additive", offset_smoothing: str = "state", offset_mode: str = "output",
                 reference: str = "expected", offset_window: float = 1.5,
                 limits: dict | None = None, random_state: int = 0,
                 knowledge: MotionKnowledge | None = None):
        if not isinstance(threshold, (int, float)) or not math.isfinite(threshold):
            raise ValueError(f"threshold must be a finite number, got {threshold!r}")
        if not (obs_rate_hz > 0 and math.isfinite(obs_rate_hz)):
            raise ValueError(f"obs_rate_hz must be a positive number, got {obs_rate_hz!r}")
        if offset not in ("additive", "literal"):
            raise ValueError(f"offset must be 'additive' or 'literal', got {offset!r}")
        if offset_smoothing not in ("state", "none"):
            raise ValueError(f"offset_smoothing must be 'state' or 'none', got {offset_smoothing!r}")
        if offset_mode not in ("output", "attractor"):
            raise ValueError(f"offset_mode must be 'output' or 'attractor', got {offset_mode!r}")
        if reference not in ("nearest", "expected"):
            raise ValueError(f"reference must be 'nearest' or 'expected', got {reference!r}")
        MotionSymbol(n_states, n_levels, emission_floor=emission_floor,
                     transition_floor=transition_floor)  # validates N, N_q, floors
        self.n_states, self.n_levels = int(n_states), int(n_levels)
        self.threshold = float(threshold)
        self.obs_rate_hz = float(obs_rate_hz)
        self.n_kernels = int(n_kernels)
        self.emission_floor = float(emission_floor)
        self.transition_floor = float(transition_floor)
        self.complete_pass = bool(complete_pass)
        self.normalized_threshold = bool(normalized_threshold)
        self.reference_frames = int(reference_frames)
        self.offset = offset
        self.offset_smoothing = offset_smoothing
        self.offset_mode = offset_mode
        self.reference = reference
        if not offset_window >= 0:
            raise ValueError(f"offset_window must be >= 0 states, got {offset_window!r}")
        self.offset_window = float(offset_window)
        self.random_state = random_state
        self.elements = MotionElements(n_levels, limits)
        params = self._knowledge_params()
        if knowledge is None:
            knowledge = MotionKnowledge(params=params)
        elif knowledge.params and knowledge.params != params:
            diff = {k: (knowledge.params.get(k), v) for k, v in params.items() if knowledge.params.get(k) != v}
            raise ValueError(f"the knowledge was made with other parameters (stored, requested): {diff}")
        self.knowledge = knowledge
        self._d_cache = {}  # D_recog of a learned motion at a length (depends on nothing else)

    def _knowledge_params(self) -> dict:
        return {"n_states": self.n_states, "n_levels": self.n_levels, "obs_rate_hz": self.obs_rate_hz,
                "n_kernels": self.n_kernels, "emission_floor": self.emission_floor,
                "transition_floor": self.transition_floor,
                "limits": {k: list(v) for k, v in sorted(self.elements.limits.items())}}

    def get_params(self) -> dict:
        """The constructor parameters (for reports)."""
        return {"n_states": self.n_states, "n_levels": self.n_levels, "threshold": self.threshold,
                "obs_rate_hz": self.obs_rate_hz, "n_kernels": self.n_kernels,
                "emission_floor": self.emission_floor, "transition_floor": self.transition_floor,
                "complete_pass": self.complete_pass,
                "normalized_threshold": self.normalized_threshold, "offset": self.offset,
                "offset_smoothing": self.offset_smoothing, "offset_mode": self.offset_mode,
                "reference": self.reference, "offset_window": self.offset_window,
                "random_state": self.random_state}

    # -- observation -----------------------------------------------------------------------------
    def observe(self, motion: Motion) -> tuple[np.ndarray, np.ndarray]:
        """Pos_A at the observation rate over one period, and its motion element vector O_A (eq. 7).

        Returns ``(angles (T_obs, J), symbols (T_obs, J))``.  The motion is one period of
        ``len(motion) / rate_hz`` seconds, sampled at k / obs_rate_hz.
        """
        period = len(motion) / motion.rate_hz
        n_obs = int(round(period * self.obs_rate_hz))
        if n_obs < self.n_states:
            raise ValueError(
                f"motion {motion.name!r} lasts {period:.2f} s: {n_obs} frames at {self.obs_rate_hz:g} Hz, fewer "
                f"than the N = {self.n_states} HMM states; it must last at least "
                f"{self.n_states / self.obs_rate_hz:.2f} s")
        t_obs = motion.t[0] + np.arange(n_obs) / self.obs_rate_hz
        t_ext = np.append(motion.t, motion.t[0] + period)
        q_ext = np.vstack([motion.q, motion.q[:1]])  # one period: the motion wraps around
        pos = np.column_stack([np.interp(t_obs, t_ext, q_ext[:, j]) for j in range(q_ext.shape[1])])
        return pos, self.elements.quantise(pos, motion.joint_names)

    def _judge(self, log_p: float, n_obs: int) -> float:
        return log_p * self.reference_frames / n_obs if self.normalized_threshold else log_p

    # -- the system ------------------------------------------------------------------------------
    def recognise(self, motion: Motion) -> dict:
        """Eq. 7–8 without learning: joint → {known motion: log P}.  Changes nothing."""
        _, O = self.observe(self._check_motion(motion))
        out = {}
        for j, joint in enumerate(motion.joint_names):
            out[joint] = {x: e.symbol.score(O[:, j], complete_pass=self.complete_pass)
                          for x, e in self.knowledge.db_k.get(joint, {}).items()}
        return out

    def _check_motion(self, motion):
        if not isinstance(motion, Motion):
            raise TypeError(f"imitate() takes an imitlab Motion, got {type(motion).__name__}")
        return motion

    def imitate(self, motion: Motion, name: str | None = None) -> ImitationResult:
        """Imitate one instructed motion and update the knowledge (Fig. 2).

        Parameters
        ----------
        motion : Motion
            The instructed motion; every joint in it is imitated.
        name : str, optional
            Its label in the knowledge and the notation (default ``motion.name``).

        Returns
        -------
        ImitationResult
        """
        motion = self._check_motion(motion)
        name = str(name or motion.name)
        pos_obs, O = self.observe(motion)
        n_obs = len(O)
        dt, T = 1.0 / motion.rate_hz, len(motion)
        period = T * dt
        dt_obs = 1.0 / self.obs_rate_hz
        # ξ_A of every joint: needed to learn, and for the learned-error comparison (Fig. 7)
        own = fit_primitives(motion.q, dt, self.n_kernels)
        own_traj = rollout(own, T, dt)
        # Recognition (eq. 7, 8): every joint under every motion it knows, in one batched Viterbi.
        pairs = [(j, x) for j, joint in enumerate(motion.joint_names)
                 for x in self.knowledge.db_k.get(joint, {})]
        lp_all, paths_all = decode_many([self.knowledge.db_k[motion.joint_names[j]][x].symbol for j, x in pairs],
                                        O[:, [j for j, _ in pairs]].T.reshape(len(pairs), n_obs),
                                        complete_pass=self.complete_pass)
        decoded = {joint: {} for joint in motion.joint_names}
        for (j, x), lp, path in zip(pairs, lp_all, paths_all, strict=False):
            decoded[motion.joint_names[j]][x] = (float(lp), path)
        results, pending = {}, []
        for j, joint in enumerate(motion.joint_names):
            pos = motion.q[:, j]
            learned_err = motion_error(pos, own_traj[:, j])
            known = self.knowledge.db_k.get(joint, {})
            lls = {x: d[0] for x, d in decoded[joint].items()}
            recog = max(lls, key=lls.get) if lls else None
            score = self._judge(lls[recog], n_obs) if recog else None
            steps = {"O": O[:, j], "pos_obs": pos_obs[:, j]}
            if recog is None or not score >= self.threshold:
                label = name
                k = 2
                while label in known:
                    label, k = f"{name}#{k}", k + 1
                sym = MotionSymbol(self.n_states, self.n_levels, emission_floor=self.emission_floor,
                                   transition_floor=self.transition_floor,
                                   random_state=self.random_state).fit(O[:, j])
                xi = own[j]
                self.knowledge.learn(joint, label, LearnedMotion(sym, xi, n_obs, period, O[:, j].copy()))
                traj = own_traj[:, j]
                results[joint] = JointResult(joint, label, True, label, lls, score, xi, traj,
                                             learned_err, learned_err, steps)
                continue
            xi_mod, steps2 = self._modify(known[recog], decoded[joint][recog][1], n_obs, dt_obs, joint)
            steps.update(steps2)
            self.knowledge.add_modifying(ModifyingData(joint, recog, name, xi_mod))
            pending.append((j, joint, recog, lls, score, xi_mod, learned_err, steps))
        # Generation (eq. 12–14) of every modified joint in one vectorised rollout.
        if pending:
            trajs = rollout([xi_mod for *_, xi_mod, _, _ in pending], T, dt, offset_mode=self.offset_mode)
            for (j, joint, recog, lls, score, xi_mod, learned_err, steps), traj in zip(pending, trajs.T, strict=True):
                results[joint] = JointResult(joint, f"{recog}->{name}", False, recog, lls, score, xi_mod,
                                             traj, motion_error(motion.q[:, j], traj), learned_err, steps)
        results = {joint: results[joint] for joint in motion.joint_names}
        imit = Motion(f"{name}_imitative", motion.t,
                      np.column_stack([results[j].trajectory for j in motion.joint_names]),
                      motion.joint_names, clip=True)
        return ImitationResult(name, results, motion, imit)

    def _modify(self, entry: LearnedMotion, states, n_obs: int, dt_obs: float, joint: str):
        """Eq. 10–14 for one joint: returns ξ_recog→A and the intermediate vectors."""
        xi = entry.primitive
        levels = self.elements.angles(joint)
        E = entry.symbol.expected_elements(states, levels)  # eq. 10
        scale = n_obs / entry.n_obs  # eq. 14: T_A / T_recog
        steps = {}
        if self.reference == "nearest":
            pos_recog = rollout([xi], n_obs, dt_obs, tau_scale=scale)[:, 0]  # recog's motion, eq. 11
            D = self.elements.quantised_angles(pos_recog[:, None], [joint])[:, 0]
            steps["pos_recog"] = pos_recog
        else:  # recog as λ_recog learned it, read exactly as A is read (expected elements, eq. 10)
            key = (id(entry), n_obs, self.complete_pass)
            hit = self._d_cache.get(key)
            if hit is None or hit[0] is not entry:
                idx = np.minimum((np.arange(n_obs) / scale).astype(int), len(entry.observations) - 1)
                o_recog = entry.observations[idx]
                _, path_recog = entry.symbol.decode(o_recog, complete_pass=self.complete_pass)
                hit = self._d_cache[key] = (entry, entry.symbol.expected_elements(path_recog, levels))
            D = hit[1]
        raw = E - D
        width = self.offset_window * n_obs / self.n_states
        delta = smooth_periodic(raw, width) if self.offset_smoothing == "state" else raw
        y_m = xi.y_m + delta if self.offset == "additive" else delta  # eq. 13
        xi_mod = xi.replace(tau=xi.tau * scale, y_m=y_m)  # eq. 12
        steps.update({"states": states, "E": E, "D": D, "offset_raw": raw, "offset": delta, "tau_scale": scale})
        return xi_mod, steps
