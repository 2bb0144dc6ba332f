"""Every exercise's check: its right answer passes, and the typical wrong answers of that exercise are
rejected with feedback that names the mistake, never the solution, in plain numbers.

``CASES`` lists, per exercise, the right answer and at least two typical wrong ones, each with a
phrase its feedback must contain.  The test data tell the answers apart: motions of different
lengths for τ (eq. 14), a sequence long enough to underflow without rescaling for the forward
algorithm, a dot product just above 1 for the knee angle, a tie for the Pareto front.
"""

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab import course as ex
from imitlab.course import nb04
from imitlab.elements import element_angles, quantise
from imitlab.experiments import pareto_front
from imitlab.motion import Motion


def _motion():
    t = np.arange(0, 2.0001, 0.02)
    q = np.zeros((len(t), 17))
    q[:, 1] = 60 + 50 * np.sin(np.pi * t)
    return Motion("wave", t, q)


WAVE = _motion()
J = WAVE.joint_names[1]
COL = ["A", "A->B", "B", "B", "A->B"]
COSTS = {"A": 17, "B": 12}


def _forward(start, A, B, O, rescale=True):
    alpha, lp = start * B[:, O[0]], 0.0
    for o in O[1:]:
        c = alpha.sum() if rescale else 1.0
        lp += np.log(c)
        alpha = (alpha / c) @ A * B[:, o]
    return lp + np.log(alpha.sum())


def _viterbi(start, A, B, O):
    with np.errstate(divide="ignore"):
        d, lA, lB = np.log(start) + np.log(B[:, O[0]]), np.log(A), np.log(B)
    for o in O[1:]:
        d = np.max(d[:, None] + lA, axis=0) + lB[:, o]
    return d.max()


def _quantise_floor(q, lo, hi, n):
    return np.floor((np.asarray(q) - lo) / ((hi - lo) / (n - 1))).astype(int)


def _pareto_all_ties(cost, error):
    c, e = np.asarray(cost), np.asarray(error)
    return [i for i in range(len(c)) if not np.any((c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i])))]


def _pareto_non_strict(cost, error):  # drops an order beaten only "<=" in both: removes every tie too
    c, e = np.asarray(cost), np.asarray(error)
    return [i for i in range(len(c)) if not np.any((c <= c[i]) & (e <= e[i]) & (np.arange(len(c)) != i))]


def _knee(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


L2R = np.diag([0.8, 0.8, 0.8, 1.0]) + np.diag([0.2, 0.2, 0.2], 1)
_jump = L2R.copy()
_jump[0, 2], _jump[0, 0] = 0.1, 0.7
_open_end = L2R.copy()
_open_end[-1, -1] = 0.8  # the last row written like the others

JOG_RATE = 50.0
_t = np.arange(0, 6, 1 / JOG_RATE)
JOG = np.column_stack([np.sin(2 * np.pi * _t / 0.7), np.sin(2 * np.pi * _t / 0.7 + np.pi),
                       0.3 * np.sin(4 * np.pi * _t / 0.7)])
JOG_PERIOD = 0.7


def _variant(k_of, about_mean=True, clock=True):
    """Exercise 4 of notebook 07 (make B faster), right or with one typical mistake."""
    def fn(t, q, rate_hz, tempo, amplitude):
        k = k_of(tempo)
        t2 = np.arange(int(round(len(t) * k))) / rate_hz
        q2 = np.interp(t2 / k if clock else t2, t - t[0], q)
        m = q2.mean() if about_mean else 0.0
        return t2, m + amplitude * (q2 - m)
    return fn


def _feedback_check(name):
    """The call that turns an answer into Feedback, for each exercise."""
    return {
        "learning_cost": lambda a: ex.check_learning_cost(a, COL),
        "total_cost": lambda a: ex.check_total_cost(a, COSTS),
        "joint_column": lambda a: ex.check_joint_column(a, "r_knee"),
        "t_pose": ex.check_t_pose,
        "duration": lambda a: ex.check_duration(a, WAVE),
        "range_of_motion": lambda a: ex.check_range_of_motion(a, WAVE, J),
        "element_angles": ex.check_element_angles,
        "quantise": ex.check_quantise,
        "left_to_right": ex.check_left_to_right,
        "log_likelihood": ex.check_log_likelihood,
        "decision": ex.check_decision,
        "threshold_cost": lambda a: ex.check_threshold_cost(a, lambda th: 40 if th <= -150 else 57, 45),
        "phase": ex.check_phase,
        "amplitude": ex.check_amplitude,
        "expected_elements": ex.check_expected_elements,
        "offset": ex.check_offset,
        "tau_scale": ex.check_tau_scale,
        "variant": ex.check_variant,
        "motion_error": ex.check_motion_error,
        "n_orders": lambda a: ex.check_n_orders(a, "ABDG"),
        "pareto": ex.check_pareto,
        "knee_angle": ex.check_knee_angle,
        "period": lambda a: ex.check_period(a, JOG, JOG_RATE),
        "squat_pose": ex.check_squat_pose,
        "person_axes": ex.check_person_axes,
        "fill_gap": ex.check_fill_gap,
    }[name]


rk = JOINT_NAMES.index("r_knee")
def _axes(p, image_up=False, square=True, sign=1.0, side=1.0):
    """Notebook 11: the person's forward, left, up from their points (and typical slips)."""
    up = np.array([0.0, -1.0, 0.0]) if image_up else (p["l_shoulder"] + p["r_shoulder"] - p["l_ankle"] - p["r_ankle"])
    up = up / np.linalg.norm(up)
    left = side * (p["l_hip"] - p["r_hip"])
    left = left - (np.dot(left, up) * up if square else 0.0)
    left = left / np.linalg.norm(left)
    fwd = sign * np.cross(left, up)
    return fwd / np.linalg.norm(fwd), left, up


def _fill(t, x, seen, over=None):
    y = np.array(x, float)
    k = t if over is None else over
    y[~seen] = np.interp(k[~seen], k[seen], y[seen])
    return y


def _hold(t, x, seen):
    y = np.array(x, float)
    for i in range(len(y)):
        if not seen[i]:
            y[i] = y[i - 1]
    return y


#: exercise -> (right answer, [(typical wrong answer, phrase its feedback names), ...])
CASES = {
    "learning_cost": (3, [(2, "modified joints"), (5, "every joint"), (2.5, "whole number")]),
    "total_cost": (29, [(34, "learning every joint"), (5, "modified"), (2, "number of motions")]),
    "joint_column": (rk, [(rk + 1, "1-based"), (JOINT_NAMES.index("l_knee"), "the other side")]),
    "t_pose": ({"l_shoulder_roll": 90, "r_shoulder_roll": -90},
               [({"l_shoulder_roll": -90, "r_shoulder_roll": 90}, "swapped in sign"),
                ({"l_shoulder_roll": 1.57, "r_shoulder_roll": -1.57}, "radians"),
                ({"l_shoulder_pitch": 90, "r_shoulder_pitch": -90}, "roll"),
                ({"l_shoulder_roll": 90, "r_shoulder_roll": -90, "neck_yaw": 30}, "stay at 0")]),
    "duration": (WAVE.t[-1] - WAVE.t[0], [(len(WAVE.t), "number of frames"), (len(WAVE.t) / WAVE.rate_hz, "off by one"),
                                         (1000 * (WAVE.t[-1] - WAVE.t[0]), "milliseconds")]),
    "range_of_motion": (np.ptp(WAVE.column(J)), [(np.radians(np.ptp(WAVE.column(J))), "radians"),
                                                 (WAVE.column(J).max(), "largest angle"),
                                                 (WAVE.column(J)[-1] - WAVE.column(J)[0], "first frame to the last")]),
    "element_angles": (element_angles, [(lambda lo, hi, n: lo + (hi - lo) * np.arange(n) / n, "falls short of θ_max"),
                                        (lambda lo, hi, n: lo + (hi - lo) * np.arange(1, n + 1) / (n - 1),
                                         "exactly θ_min"),
                                        (lambda lo, hi, n: np.radians(element_angles(lo, hi, n)), "radians")]),
    "quantise": (quantise, [(lambda q, lo, hi, n: element_angles(lo, hi, n)[quantise(q, lo, hi, n)], "index"),
                            (lambda q, lo, hi, n: quantise(q, lo, hi, n) + 1, "count from 0"),
                            (_quantise_floor, "nearest")]),
    "left_to_right": (L2R, [(L2R.T, "below the diagonal"), (L2R * 0.5, "sum to"), (_jump, "moves on by one"),
                            (_open_end, "a_NN")]),
    "log_likelihood": (_forward, [(lambda *a: _forward(*a, rescale=False), "underflowed"),
                                  (lambda *a: np.exp(_forward(*a)), "logarithm"),
                                  (_viterbi, "Viterbi")]),
    "decision": (lambda lp, th: "learn" if lp < th else "modify",
                 [(lambda lp, th: "learn" if lp <= th else "modify", "exactly"),
                  (lambda lp, th: "modify" if lp < th else "learn", "other way round"),
                  (lambda lp, th: "learn" if lp < -100 else "modify", "not with a fixed number")]),
    "threshold_cost": (-200, [(-100, "which way"), (50, "negative")]),
    "phase": (lambda t, tau: t / tau, [(lambda t, tau: t * tau, "faster for a larger τ"),
                                       (lambda t, tau: 2 * np.pi * t / tau, "no 2π"),
                                       (lambda t, tau: t / tau + 1, "φ(0)")]),
    "amplitude": (lambda t, r, r0, mu, tau: r0 + (r - r0) * np.exp(-mu * t / tau),
                  [(lambda t, r, r0, mu, tau: r0 + (r - r0) * np.exp(-mu * t * tau), "wrong speed"),
                   (lambda t, r, r0, mu, tau: r0 + (r - r0) * np.exp(mu * t / tau), "away from r0"),
                   (lambda t, r, r0, mu, tau: np.full_like(t, r0), "r(0) should be")]),
    "expected_elements": (lambda B, s, th: B[s] @ th,
                          [(lambda B, s, th: th[np.argmax(B[s], axis=1)], "most likely element"),
                           (lambda B, s, th: np.full(len(s), (B @ th).mean()), "does not change with the state"),
                           (lambda B, s, th: th[s], "not an element")]),
    "offset": (lambda E, D: E - D, [(lambda E, D: D - E, "reversed"), (lambda E, D: np.abs(E - D), "keep the sign")]),
    "tau_scale": (lambda a, r: a / r, [(lambda a, r: r / a, "upside down"), (lambda a, r: a - r, "ratio"),
                                       (lambda a, r: 1.0, "your τ is 1")]),
    "variant": (_variant(lambda s: 1 / s),
                [(_variant(lambda s: s), "1/tempo"), (_variant(lambda s: 1 / s, about_mean=False), "about 0"),
                 (_variant(lambda s: 1 / s, clock=False), "clock"), (lambda t, q, r, s, a: (t, q), "frames")]),
    "motion_error": (lambda a, b: np.mean(np.abs(a - b)),
                     [(lambda a, b: np.sum(np.abs(a - b)), "sum"), (lambda a, b: np.mean(a - b), "absolute"),
                      (lambda a, b: np.sqrt(np.mean((a - b) ** 2)), "RMS"),
                      (lambda a, b: np.max(np.abs(a - b)), "largest difference")]),
    "n_orders": (24, [(256, "twice"), (4, "number of motions"), (16, "subsets")]),
    "pareto": (pareto_front,
               [(_pareto_all_ties, "ties"), (lambda c, e: [int(np.argmin(c))], "missing"),
                (lambda c, e: list(range(len(c))), "beaten"), (_pareto_non_strict, "missing")]),
    "knee_angle": (_knee, [(lambda a, b: np.radians(_knee(a, b)), "radians"), (lambda a, b: 180 - _knee(a, b), "inner"),
                           (lambda a, b: float(np.degrees(np.arccos(np.dot(a, b)))), "Clip")]),
    "period": (JOG_PERIOD, [(JOG_PERIOD * JOG_RATE, "frames"), (JOG_PERIOD / 2, "half a cycle"),
                            (2 * JOG_PERIOD, "two cycles")]),
    # notebook 10: a robot without a waist squats with its hips and ankles (the torso upright, the CoM over the feet)
    "squat_pose": (lambda k: (k / 2, k / 2), [(lambda k: (0.0, 0.0), "leans back"), (lambda k: (k, 0.0), "behind"),
                                              (lambda k: (0.0, k), "in front of"),
                                              (lambda k: (np.radians(k / 2), np.radians(k / 2)), "radians")]),
    # notebook 11: a video's person's own axes, and a landmark's gap filled in time
    "person_axes": (_axes, [(lambda p: _axes(p, image_up=True), "image's up"), (lambda p: _axes(p, square=False),
                                                                                "not square"),
                            (lambda p: _axes(p, sign=-1.0), "behind the person"),
                            (lambda p: _axes(p, side=-1.0), "person's right")]),
    "fill_gap": (_fill, [(lambda t, x, s: _fill(t, x, s, over=np.arange(len(t), dtype=float)), "frame number"),
                         (_hold, "holds the last seen value"), (lambda t, x, s: np.interp(t, t[s], np.asarray(x)[s])
                                                                 + 0.01, "changed frames that were seen")]),
}

#: The exercises the course notebooks call, each listed above.
EXERCISES = sorted(n[len("check_"):] for n in ex.__all__ if n.startswith("check_"))


def test_every_exercise_is_listed():
    assert sorted(CASES) == EXERCISES
    for name, (_, wrong) in CASES.items():
        assert len(wrong) >= 2, f"{name}: {len(wrong)} typical wrong answers"


@pytest.mark.parametrize("name", EXERCISES)
def test_right_answer_passes(name):
    fb = _feedback_check(name)(CASES[name][0])
    assert fb.passed, fb.message
    assert "✔" in repr(fb) and "Correct" in fb._repr_html_()


CASE_IDS = [(n, k) for n in EXERCISES for k in range(len(CASES[n][1]))]


@pytest.mark.parametrize(("name", "k"), CASE_IDS, ids=[f"{n}-{k}" for n, k in CASE_IDS])
def test_typical_wrong_answer_is_rejected_with_its_reason(name, k):
    answer, phrase = CASES[name][1][k]
    fb = _feedback_check(name)(answer)
    assert not fb.passed, f"{name}: a wrong answer passed: {fb.message}"
    assert phrase in fb.message, f"{name}: {fb.message!r} does not say {phrase!r}"
    assert "Not yet" in fb._repr_html_()
    assert "np.float64" not in fb.message and "array(" not in fb.message, fb.message


def test_no_feedback_gives_the_closed_form_away():
    """06: the wrong-answer feedback names the mistake, never r(t) itself (nor φ = t/τ, τ = T_A/T_recog)."""
    for name in ("amplitude", "phase", "tau_scale", "expected_elements", "offset", "motion_error", "knee_angle"):
        for answer, _ in CASES[name][1]:
            msg = _feedback_check(name)(answer).message
            for formula in ("exp(", "r0 + (", "t / τ", "t/τ", "T_A / T_recog", "B[states] @", "e − d", "arccos("):
                assert formula not in msg, f"{name}: feedback gives away {formula!r}: {msg}"


def test_unanswered_exercises_say_so():
    for check in (ex.check_learning_cost, ex.check_duration, ex.check_n_orders):
        args = {ex.check_learning_cost: (COL,), ex.check_duration: (WAVE,), ex.check_n_orders: ("ABDG",)}[check]
        fb = check(None, *args)
        assert not fb.passed and "still None" in fb.message
    fb = ex.check_quantise(lambda q, lo, hi, n: 1 / 0)
    assert not fb.passed and "ZeroDivisionError" in fb.message
    assert "function itself" in ex.check_phase(3.0).message


@pytest.mark.precision
def test_the_underflow_case_really_underflows_without_rescaling():
    """The forward check's long sequence: P(O | λ) is below the smallest double, so an unscaled α is 0."""
    start, A, B, O = nb04._model(800)
    with np.errstate(divide="ignore"):
        assert _forward(start, A, B, O, rescale=False) == -np.inf
    assert np.isfinite(_forward(start, A, B, O)) and _forward(start, A, B, O) < -745
    # and the reference agrees with hmmlearn's forward algorithm
    from hmmlearn.hmm import CategoricalHMM
    h = CategoricalHMM(A.shape[0], init_params="", params="")
    h.startprob_, h.transmat_, h.emissionprob_ = start, A, B
    h.n_features = B.shape[1]
    assert nb04._forward_log_p(start, A, B, O) == pytest.approx(h.score(O[:, None]))


def test_tau_check_uses_motions_of_different_lengths():
    """All seven gymnastics motions have one length, where τ = T_recog/T_A also gives 1: the check's
    own pairs differ, so the upside-down τ fails."""
    assert not ex.check_tau_scale(lambda a, r: r / a).passed
    assert ex.check_tau_scale(lambda a, r: a / r).passed


def test_pareto_check_matches_the_library_front():
    from imitlab.course.nb09 import PARETO_COST, PARETO_ERROR
    front = list(pareto_front(PARETO_COST, PARETO_ERROR))
    assert sorted(front) == [0, 1, 2, 3, 6]  # 7 ties with 1, 4 is beaten by 2 at equal cost, 5 by 0
    assert sorted(_pareto_all_ties(PARETO_COST, PARETO_ERROR)) == [0, 1, 2, 3, 6, 7]

