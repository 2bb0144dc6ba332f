"""Checks for the notebooks' exercises: feedback a learner can act on, not a bare assert.

Every ``check_*`` function takes the learner's answer (a number, an array or a function), works
out the right answer itself from the imitlab core, and returns a :class:`Feedback`: ``passed``,
and a message that says what is right, or what looks wrong and a hint (the usual mistakes are
recognised: 1-based indices, radians for degrees, a sum for a mean, ...).  A Feedback shows
itself in a notebook, so a cell can end with the check.

Core layer: numpy and the imitlab core only.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from math import factorial

import numpy as np

from .elements import element_angles, quantise
from .joints import JOINT_NAMES

__all__ = ["Feedback", "check_learning_cost", "check_total_cost", "check_joint_column", "check_t_pose",
           "check_duration", "check_range_of_motion", "check_element_angles", "check_quantise",
           "check_left_to_right", "check_log_likelihood", "check_decision", "check_threshold_cost",
           "check_phase", "check_amplitude", "check_tau_scale", "check_expected_elements", "check_offset",
           "check_motion_error", "check_n_orders", "check_pareto", "check_knee_angle", "check_period"]


@dataclass
class Feedback:
    """The outcome of a check: ``passed`` and a message for the learner."""

    passed: bool
    message: str

    def __bool__(self) -> bool:
        return self.passed

    def __repr__(self) -> str:
        return ("✔ " if self.passed else "✘ ") + self.message

    def _repr_html_(self) -> str:
        colour, mark = ("#1a7f37", "✔ Correct.") if self.passed else ("#b35900", "✘ Not yet.")
        return (f'<div style="border-left:4px solid {colour};padding:4px 10px;margin:4px 0">'
                f'<b style="color:{colour}">{mark}</b> {html.escape(self.message)}</div>')


def _ok(msg: str) -> Feedback:
    return Feedback(True, msg)


def _no(msg: str) -> Feedback:
    return Feedback(False, msg)


def _call(fn, *args):
    """Run the learner's function; an exception becomes feedback, not a traceback."""
    try:
        return fn(*args), None
    except Exception as exc:  # noqa: BLE001 - the learner's code may raise anything
        return None, _no(f"your function raised {type(exc).__name__}: {exc}")


def _number(x, what: str):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None, _no(f"{what} should be a number, got {type(x).__name__} {x!r}")
    if not np.isfinite(v):
        return None, _no(f"{what} should be a finite number, got {v}")
    return v, None


# -- 00, 08: learning cost ----------------------------------------------------------------------
def check_learning_cost(answer, decisions) -> Feedback:
    """The learning cost of one motion: how many of its joints were learned (Table II).

    ``decisions`` is a column of Table II, e.g. ``["A", "A->B", "B", ...]``: a cell without
    an arrow was learned.
    """
    v, bad = _number(answer, "the learning cost")
    if bad is not None:
        return bad
    learned = sum("->" not in d for d in decisions)
    if v == learned:
        return _ok(f"{learned} of {len(decisions)} joints were learned; the other {len(decisions) - learned} "
                   "reused a motion already known.")
    if v == len(decisions) - learned:
        return _no("that is the number of modified joints (cells with an arrow). The cost counts "
                   "the joints learned anew.")
    if v == len(decisions):
        return _no("that is every joint. Only the cells without an arrow (X->Y) were learned.")
    return _no(f"count the cells without an arrow in the column: there are {len(decisions)} cells.")


def check_total_cost(answer, learning_cost: dict) -> Feedback:
    """The total learning cost of an order: the sum over its motions (Table II's last row)."""
    v, bad = _number(answer, "the total")
    if bad is not None:
        return bad
    total = sum(learning_cost.values())
    if v == total:
        return _ok(f"{total} joints learned in all, against {17 * len(learning_cost)} for learning everything.")
    if v == 17 * len(learning_cost):
        return _no("that is what learning every joint of every motion would cost; add the row of "
                   "learning costs instead.")
    return _no("add the learning cost of every motion (the last row of the table).")


# -- 01: the robot ----------------------------------------------------------------------------
def check_joint_column(answer, joint: str) -> Feedback:
    """The column of ``joint`` in every (T, 17) array (0-based, JOINT_NAMES order)."""
    if joint not in JOINT_NAMES:
        raise KeyError(f"unknown joint {joint!r}")
    k = JOINT_NAMES.index(joint)
    v, bad = _number(answer, "the column")
    if bad is not None:
        return bad
    if v == k:
        return _ok(f"q[:, {k}] is {joint}: the order of imitlab.JOINT_NAMES.")
    if v == k + 1:
        return _no(f"{k + 1} is the paper's joint number (1-based); numpy columns count from 0.")
    return _no("look the joint up in imitlab.JOINT_NAMES (a list: .index gives its position).")


def check_t_pose(pose: dict) -> Feedback:
    """A T-pose: both arms straight out sideways (shoulder rolls), every other joint at 0."""
    if not isinstance(pose, dict):
        return _no(f"a pose is a dict {{joint: degrees}}, got {type(pose).__name__}")
    unknown = [j for j in pose if j not in JOINT_NAMES]
    if unknown:
        return _no(f"unknown joint names {unknown}; see imitlab.JOINT_NAMES")
    lr, rr = float(pose.get("l_shoulder_roll", 0.0)), float(pose.get("r_shoulder_roll", 0.0))
    if abs(lr) < 1.6 and abs(rr) < 1.6 and max(abs(lr), abs(rr)) > 0:
        return _no("those look like radians; every imitlab API takes degrees.")
    if abs(lr + 90) < 5 and abs(rr - 90) < 5:
        return _no("left and right are mirrored: the left arm goes out with a positive roll, the right "
                   "with a negative one.")
    if abs(lr - 90) > 5 or abs(rr + 90) > 5:
        return _no(f"l_shoulder_roll = {lr:g}°, r_shoulder_roll = {rr:g}°: an arm straight out is a "
                   "roll of 90° from hanging down; try the sliders to find the signs.")
    others = {j: v for j, v in pose.items() if j not in ("l_shoulder_roll", "r_shoulder_roll") and abs(v) > 5}
    if others:
        return _no(f"the arms are right, but these joints should stay at 0: {sorted(others)}")
    return _ok("a T-pose: the left roll is +90°, the right −90°, because the right side mirrors the left.")


# -- 02: motions --------------------------------------------------------------------------------
def check_duration(answer, motion) -> Feedback:
    """A motion's duration in seconds: last time minus first time."""
    v, bad = _number(answer, "the duration")
    if bad is not None:
        return bad
    t = np.asarray(motion.t, float)
    d = float(t[-1] - t[0])
    if abs(v - d) < 1e-6:
        return _ok(f"{d:.2f} s: {len(t)} frames, {len(t) - 1} intervals of {1000 * (t[1] - t[0]):.0f} ms.")
    if v == len(t):
        return _no("that is the number of frames; the duration is in seconds (look at motion.t).")
    if abs(v - len(t) / motion.rate_hz) < 1e-6:
        return _no("off by one frame: T frames span T − 1 intervals.")
    return _no("the times are motion.t, in seconds: subtract the first from the last.")


def check_range_of_motion(answer, motion, joint: str) -> Feedback:
    """How far ``joint`` moves in ``motion``: maximum minus minimum angle, degrees."""
    v, bad = _number(answer, "the range")
    if bad is not None:
        return bad
    q = np.asarray(motion.column(joint), float)
    r = float(q.max() - q.min())
    if abs(v - r) < 1e-6:
        return _ok(f"{joint} sweeps {r:.1f}° in {motion.name}.")
    if abs(v - np.radians(r)) < 1e-6:
        return _no("that is in radians; motions are in degrees.")
    if abs(v - q.max()) < 1e-6:
        return _no("that is the largest angle; the range is largest minus smallest.")
    return _no("use motion.column(joint) and subtract its minimum from its maximum.")


# -- 03: motion elements ------------------------------------------------------------------------
def check_element_angles(fn) -> Feedback:
    """``fn(lo, hi, n_levels)`` -> the N_q element angles of eq. 1 (degrees)."""
    for lo, hi, n in [(-5.0, 190.6, 10), (-90.0, 90.0, 3), (0.0, 1.0, 2)]:
        got, bad = _call(fn, lo, hi, n)
        if bad is not None:
            return bad
        want = element_angles(lo, hi, n)
        got = np.asarray(got, dtype=float)
        if got.shape != want.shape:
            return _no(f"for N_q = {n} there should be {n} angles, got shape {got.shape}")
        if not np.allclose(got, want, atol=1e-9):
            if np.allclose(got, lo + (hi - lo) * np.arange(n) / n):
                return _no("divide by N_q − 1, not N_q: the last element must be exactly θ_max.")
            if np.allclose(got, lo + (hi - lo) * np.arange(1, n + 1) / (n - 1)):
                return _no("count i from 0, so that the first element is exactly θ_min.")
            return _no(f"for θ_min = {lo}, θ_max = {hi}, N_q = {n} expected {np.round(want, 2)}, "
                       f"got {np.round(got, 2)}")
    return _ok("eq. 1: N_q evenly spaced angles from θ_min to θ_max.")


def check_quantise(fn) -> Feedback:
    """``fn(q, lo, hi, n_levels)`` -> the element index (0…N_q−1) nearest every angle (eq. 7)."""
    rng = np.random.default_rng(0)
    lo, hi, n = -30.0, 150.0, 10
    q = np.concatenate([rng.uniform(lo, hi, 200), [lo, hi, lo + 10.0, lo + 9.999]])
    got, bad = _call(fn, q, lo, hi, n)
    if bad is not None:
        return bad
    want = quantise(q, lo, hi, n)
    got = np.asarray(got)
    if got.shape != want.shape:
        return _no(f"one symbol per frame: expected shape {want.shape}, got {got.shape}")
    if np.allclose(got, element_angles(lo, hi, n)[want]):
        return _no("those are the element angles θ_u; return their indices (the symbols o_i) instead.")
    if np.array_equal(got, want + 1):
        return _no("the symbols count from 0 here (hmmlearn's categories 0…N_q−1).")
    if not np.array_equal(got, want):
        k = int(np.flatnonzero(got != want)[0])
        theta = element_angles(lo, hi, n)[want[k]]
        return _no(f"angle {q[k]:.3f}° should map to element {want[k]} (θ = {theta:.1f}°), "
                   f"got {got[k]}: take the nearest element, not the one below.")
    return _ok("eq. 7: every frame becomes the index of its nearest motion element.")


# -- 04: motion symbols -------------------------------------------------------------------------
def check_left_to_right(A) -> Feedback:
    """A left-to-right transition matrix (Fig. 1): stay or move one state on; rows sum to 1."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 2:
        return _no(f"A is square, N × N, got shape {A.shape}")
    if np.any(A < 0):
        return _no("probabilities cannot be negative")
    if not np.allclose(A.sum(axis=1), 1.0):
        return _no("each row is a distribution over the next state and sums to 1; "
                   f"rows sum to {np.round(A.sum(1), 3)}")
    i, j = np.indices(A.shape)
    if np.any(A[(j != i) & (j != i + 1)] > 0):
        bad = [(int(a), int(b)) for a, b in zip(*np.nonzero((A > 0) & (j != i) & (j != i + 1)), strict=False)]
        return _no(f"a left-to-right HMM only stays (a_ii) or moves on by one (a_i,i+1); these are not: {bad[:4]}")
    if A[-1, -1] != 1.0:
        return _no("the last state S_N has nowhere to go: a_NN = 1")
    return _ok(f"{A.shape[0]} states, each staying or moving one state on, as in the paper's Fig. 1.")


def _forward_log_p(startprob, A, B, O) -> float:
    alpha = np.asarray(startprob, float) * B[:, O[0]]
    log_p = 0.0
    for o in O[1:]:
        c = alpha.sum()
        log_p += np.log(c)
        alpha = (alpha / c) @ A * B[:, o]
    return float(log_p + np.log(alpha.sum()))


def check_log_likelihood(fn) -> Feedback:
    """``fn(startprob, A, B, O)`` -> log P(O | λ) by the forward algorithm (summed over paths)."""
    rng = np.random.default_rng(1)
    N, K, T = 4, 5, 60
    A = np.diag(np.full(N, 0.8)) + np.diag(np.full(N - 1, 0.2), 1)
    A[-1, -1] = 1.0
    B = rng.dirichlet(np.ones(K), N)
    start = np.eye(N)[0]
    O = np.sort(rng.integers(0, K, T))
    got, bad = _call(fn, start, A, B, O)
    if bad is not None:
        return bad
    v, bad = _number(got, "log P")
    if bad is not None:
        return bad
    want = _forward_log_p(start, A, B, O)
    if abs(v - want) < 1e-6 * max(1.0, abs(want)):
        return _ok(f"log P(O | λ) = {want:.3f} for T = {T}: a sum over every state path.")
    if v > 0 or abs(v - np.exp(want)) < 1e-12:
        return _no("return the logarithm of P (a negative number for a long O), not P itself.")
    return _no(f"expected {want:.3f}, got {v:.3f}. Hint: α_1 = π ⊙ B[:, o_1]; α_t+1 = (α_t A) ⊙ B[:, o_t+1]; "
               "rescale α each step and add the logs of the scales.")


# -- 05: recognition ----------------------------------------------------------------------------
def check_decision(fn) -> Feedback:
    """``fn(log_p, threshold)`` -> "learn" or "modify", the rule after eq. 8."""
    from .config import ImitatorConfig
    from .imitator import decide, judge

    def rule(lp, th):  # the system's own rule, written once in imitlab.imitator
        cfg = ImitatorConfig(threshold=th)
        return "learn" if bool(decide(judge([lp], cfg)[2], cfg)) else "modify"

    cases = [(lp, th, rule(lp, th)) for lp, th in
             [(-250.0, -100.0), (-40.0, -100.0), (-100.0, -100.0), (-100.5, -100.0), (float("-inf"), -100.0)]]
    for lp, th, want in cases:
        got, bad = _call(fn, lp, th)
        if bad is not None:
            return bad
        if str(got).lower() != want:
            if lp == th:
                return _no("at log P = Th exactly the joint is familiar: the paper modifies when log P ≥ Th.")
            if lp == float("-inf"):
                return _no("a joint with no learned motion (log P = −∞) must be learned.")
            return _no(f"log P = {lp:g} with Th = {th:g} should give {want!r}, got {got!r}")
    return _ok("below Th the joint is unfamiliar and learned; at or above it, a learned motion is modified.")


def check_threshold_cost(answer, cost_at, target: int) -> Feedback:
    """A threshold Th at which the total learning cost is at most ``target``.

    ``cost_at(th)`` gives the total cost at a threshold (from the notebook's precomputed pieces).
    """
    v, bad = _number(answer, "Th")
    if bad is not None:
        return bad
    c = int(cost_at(v))
    if c <= target:
        return _ok(f"at Th = {v:g} the robot learns {c} joints (≤ {target}).")
    higher = int(cost_at(v + 50.0))
    hint = "lower Th (more negative): more joints count as familiar" if higher >= c else "raise Th"
    return _no(f"at Th = {v:g} the total cost is {c} > {target}; {hint}.")


# -- 06: DMP ----------------------------------------------------------------------------------
def check_phase(fn) -> Feedback:
    """``fn(t, tau)`` -> the phase φ(t) of eq. 3 (τ φ' = 1, φ(0) = 0), radians."""
    t = np.linspace(0, 3, 31)
    got, bad = _call(fn, t, 2.0)
    if bad is not None:
        return bad
    got = np.asarray(got, float)
    if got.shape != t.shape:
        return _no(f"one phase per time: expected shape {t.shape}, got {got.shape}")
    if np.allclose(got, t / 2.0):
        return _ok("φ = t/τ: a larger τ makes the motion slower.")
    if np.allclose(got, t * 2.0):
        return _no("τ φ' = 1 means φ' = 1/τ: divide by τ.")
    if np.allclose(got, np.mod(t / 2.0, 2 * np.pi)):
        return _ok("φ = t/τ (wrapped to 2π, which the kernels ψ_i do anyway).")
    return _no("integrate τ φ' = 1 from φ(0) = 0.")


def check_amplitude(fn) -> Feedback:
    """``fn(t, r_init, r0, mu, tau)`` -> r(t) solving eq. 3: τ r' = −μ (r − r0)."""
    t = np.linspace(0, 2, 41)
    args = (t, 0.2, 1.0, 3.0, 0.5)
    got, bad = _call(fn, *args)
    if bad is not None:
        return bad
    got = np.asarray(got, float)
    want = 1.0 + (0.2 - 1.0) * np.exp(-3.0 * t / 0.5)
    if got.shape == t.shape and np.allclose(got, want, atol=1e-6):
        return _ok("r relaxes exponentially to r0 with time constant τ/μ: r0 sets the amplitude.")
    if got.shape == t.shape and np.allclose(got, 1.0 + (0.2 - 1.0) * np.exp(-3.0 * t * 0.5), atol=1e-6):
        return _no("the rate is μ/τ, not μ·τ.")
    return _no("solve τ r' = −μ (r − r0): r(t) = r0 + (r(0) − r0)·exp(−μ t / τ).")


def check_tau_scale(answer, T_instructed: float, T_recog: float) -> Feedback:
    """τ of eq. 14: T_A / T_recog, the instructed motion's length over the learned one's."""
    v, bad = _number(answer, "τ")
    if bad is not None:
        return bad
    want = T_instructed / T_recog
    if abs(v - want) < 1e-6:
        return _ok(f"τ = {want:.3f}: the learned motion is stretched to the instructed motion's length.")
    if abs(v - T_recog / T_instructed) < 1e-6:
        return _no("upside down: eq. 14 is T_A / T_recog (instructed over learned).")
    return _no("eq. 14: divide the instructed motion's length by the learned motion's.")


# -- 07: modifying ------------------------------------------------------------------------------
def check_expected_elements(fn) -> Feedback:
    """``fn(B, states, theta)`` -> E_A of eq. 10: e_i = Σ_j b_{q_i}(u_j) θ_{u_j}."""
    rng = np.random.default_rng(2)
    B = rng.dirichlet(np.ones(6), 4)
    states = np.repeat(np.arange(4), 5)
    theta = element_angles(-30.0, 120.0, 6)
    got, bad = _call(fn, B, states, theta)
    if bad is not None:
        return bad
    got = np.asarray(got, float)
    want = B[states] @ theta
    if got.shape != want.shape:
        return _no(f"one expected angle per frame: expected shape {want.shape}, got {got.shape}")
    if np.allclose(got, want):
        return _ok("E_A: at each frame, the mean angle the Viterbi state emits.")
    if np.allclose(got, theta[np.argmax(B[states], axis=1)]):
        return _no("that is the most likely element; eq. 10 is the expectation (probability-weighted mean).")
    return _no("for frame i take row B[states[i]] and weight the element angles θ by it.")


def check_offset(fn) -> Feedback:
    """``fn(E, D)`` -> the literal eq. 13 offsets y_m,i = e_i − d_i (degrees)."""
    E = np.array([10.0, 12.0, 30.0, 31.0])
    D = np.array([0.0, 15.0, 20.0, 40.0])
    got, bad = _call(fn, E, D)
    if bad is not None:
        return bad
    got = np.asarray(got, float)
    if got.shape == E.shape and np.allclose(got, E - D):
        return _ok("eq. 13: the offset moves the learned trajectory towards the expected elements.")
    if got.shape == E.shape and np.allclose(got, D - E):
        return _no("the sign is reversed: y_m = e − d (expected minus learned).")
    if got.shape == E.shape and np.allclose(got, np.abs(E - D)):
        return _no("keep the sign: the offset can move the trajectory down as well as up.")
    return _no("subtract D from E frame by frame.")


# -- 08: the experiment -------------------------------------------------------------------------
def check_motion_error(fn) -> Feedback:
    """``fn(instructed, imitative)`` -> err of eq. 16, the mean absolute difference (degrees)."""
    a = np.array([0.0, 10.0, 20.0, 10.0, 0.0])
    b = np.array([1.0, 8.0, 23.0, 10.0, -2.0])
    got, bad = _call(fn, a, b)
    if bad is not None:
        return bad
    v, bad = _number(got, "err")
    if bad is not None:
        return bad
    want = float(np.mean(np.abs(a - b)))
    if abs(v - want) < 1e-9:
        return _ok(f"eq. 16: the mean of |pos − pos_imit| over the T frames ({want:g}° here).")
    if abs(v - np.sum(np.abs(a - b))) < 1e-9:
        return _no("that is the sum; eq. 16 divides by T_X.")
    if abs(v - np.mean(a - b)) < 1e-9:
        return _no("take the absolute value of each difference first, or errors cancel out.")
    if abs(v - np.sqrt(np.mean((a - b) ** 2))) < 1e-9:
        return _no("that is the RMS error; eq. 16 is the mean absolute error.")
    return _no("average |pos_t − pos_imit_t| over the frames.")


# -- 09: the learning order ---------------------------------------------------------------------
def check_n_orders(answer, names: str) -> Feedback:
    """The number of learning orders of the motions ``names``: n!."""
    v, bad = _number(answer, "the count")
    if bad is not None:
        return bad
    n = len(names)
    if v == factorial(n):
        return _ok(f"{n}! = {factorial(n)} orders of {names}.")
    if v == n ** n:
        return _no("each motion is learned once: n·(n−1)·…·1, not n^n.")
    return _no(f"the first motion can be any of {n}, the second any of the {n - 1} left, …")


def _pareto(cost, error):
    cost, error = np.asarray(cost, float), np.asarray(error, float)
    keep = []
    for i in range(len(cost)):
        dominated = np.any((cost <= cost[i]) & (error <= error[i]) & ((cost < cost[i]) | (error < error[i])))
        if not dominated:
            keep.append(i)
    return np.array(keep, dtype=int)


def check_pareto(fn) -> Feedback:
    """``fn(cost, error)`` -> indices of the orders no other order beats in both (the Pareto front)."""
    cost = np.array([41, 43, 39, 45, 39, 41, 44])
    error = np.array([203.3, 193.0, 261.8, 175.4, 262.0, 251.5, 180.0])
    got, bad = _call(fn, cost, error)
    if bad is not None:
        return bad
    want = _pareto(cost, error)
    got = np.sort(np.asarray(got, dtype=int).ravel())
    if np.array_equal(got, want):
        return _ok(f"the front is orders {want.tolist()}: lower cost only at the price of more error.")
    missing = sorted(set(want.tolist()) - set(got.tolist()))
    extra = sorted(set(got.tolist()) - set(want.tolist()))
    return _no(f"missing {missing}, not on the front {extra}. An order is on the front when no other "
               "has both lower-or-equal cost and lower-or-equal error (and one strictly lower).")


# -- 10: the human instructor -------------------------------------------------------------------
def check_knee_angle(fn) -> Feedback:
    """``fn(thigh, shank)`` -> the knee angle in degrees: ∠(thigh, shank) of two unit directions,
    0 for a straight leg (what :func:`imitlab.retarget.retarget` gives the robot's knee)."""
    cases = [((0.0, 0.0, -1.0), (0.0, 0.0, -1.0), 0.0),
             ((0.0, 0.0, -1.0), (-np.sqrt(0.5), 0.0, -np.sqrt(0.5)), 45.0),
             ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), 90.0),
             ((np.sqrt(0.5), 0.0, -np.sqrt(0.5)), (-np.sqrt(0.5), 0.0, -np.sqrt(0.5)), 90.0)]
    for thigh, shank, want in cases:
        got, bad = _call(fn, np.array(thigh), np.array(shank))
        if bad is not None:
            return bad
        v, bad = _number(got, "the angle")
        if bad is not None:
            return bad
        if abs(v - want) <= 1e-6:
            continue
        if abs(v - np.radians(want)) <= 1e-6:
            return _no("that is in radians; imitlab's angles are degrees (np.degrees).")
        if abs(v - (180.0 - want)) <= 1e-6:
            return _no("that is the inner angle at the knee (180° for a straight leg); the joint angle is "
                       "the angle between the two bone directions, 0° when straight.")
        return _no(f"thigh {thigh}, shank {shank}: expected {want:.0f}°, got {v:.4g}°. "
                   "Hint: arccos of the dot product of the unit directions.")
    return _ok("the knee angle is the angle between the bone directions: 0° straight, 90° for a right angle.")


def check_period(answer, q, rate_hz: float) -> Feedback:
    """The period, in seconds, of a rhythmic (T, J) trajectory sampled at ``rate_hz``, read from its
    autocorrelation; within 10 % of :func:`imitlab.retarget.find_period`."""
    from .retarget import find_period

    v, bad = _number(answer, "the period")
    if bad is not None:
        return bad
    want, _ = find_period(q, rate_hz)
    if abs(v - want) <= 0.1 * want:
        return _ok(f"the autocorrelation peaks at {want:.3f} s; you said {v:.3f} s.")
    if abs(v / rate_hz - want) <= 0.1 * want:
        return _no(f"{v:g} looks like a lag in frames; divide by the rate ({rate_hz:g} Hz) to get seconds.")
    if abs(2 * v - want) <= 0.1 * want:
        return _no("that is half a cycle: the first peak of the autocorrelation is one whole cycle.")
    if abs(v - 2 * want) <= 0.1 * want:
        return _no("that is two cycles: take the first peak that reaches nearly the highest one.")
    return _no(f"not quite ({v:.3f} s): find the first lag > 0 where the autocorrelation peaks.")
