"""Every exercise's check: its right answers pass (the closed form and equivalent ones: a loop, a wrapped
phase, an Euler integration), the typical wrong answers are rejected with feedback that names the
mistake, in plain numbers, and the wrong answers a learner found passing before (a knee angle that
is wrong beyond 90°, the identity as a left-to-right matrix, a Pareto front by a stable sort on cost,
a count given as a string) are rejected.

The random wrong variants of every reference are in test_exercise_mutants.py; the scan of all feedback
for the solutions' expressions in test_feedback_scan.py.
"""

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab import course as ex
from imitlab.course import catalog, nb04
from imitlab.elements import element_angles, quantise
from imitlab.experiments import pareto_front


def _knee(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def _euler_amplitude(t, r_init, r0, mu, tau):
    r = np.empty_like(t)
    r[0] = r_init
    for k in range(1, len(t)):
        r[k] = r[k - 1] - (t[k] - t[k - 1]) * mu / tau * (r[k - 1] - r0)
    return r


def _forward_loop(start, A, B, O):
    """The forward algorithm written with explicit loops over states (another right answer)."""
    N = len(start)
    alpha = [start[i] * B[i, O[0]] for i in range(N)]
    lp = 0.0
    for o in O[1:]:
        c = sum(alpha)
        lp += np.log(c)
        alpha = [sum(alpha[i] / c * A[i, j] for i in range(N)) * B[j, o] for j in range(N)]
    return float(lp + np.log(sum(alpha)))


def _pareto_loop(cost, error):
    front = []
    for i in range(len(cost)):
        beaten = any(cost[k] <= cost[i] and error[k] <= error[i] and (cost[k] < cost[i] or error[k] < error[i])
                     for k in range(len(cost)))
        tied_before = any(cost[k] == cost[i] and error[k] == error[i] for k in range(i))
        if not beaten and not tied_before:
            front.append(i)
    return front


#: exercise -> right answers other than the library's own (each must pass)
RIGHT = {
    "learning_cost": [lambda c: sum("->" not in d for d in c), lambda c: len([d for d in c if "->" not in d]),
                      lambda c: int(np.sum(["->" not in d for d in c]))],
    "total_cost": [lambda c: sum(c.values()), lambda c: int(np.sum(list(c.values())))],
    "joint_column": [JOINT_NAMES.index, lambda j: list(JOINT_NAMES).index(j)],
    "duration": [lambda t: t[-1] - t[0], lambda t: float(np.ptp(t))],
    "range_of_motion": [lambda q: q.max() - q.min(), lambda q: float(np.ptp(q))],
    "element_angles": [element_angles, lambda lo, hi, n: np.linspace(lo, hi, n)],
    "quantise": [quantise, lambda q, lo, hi, n: np.argmin(np.abs(np.asarray(q)[:, None]
                                                                 - element_angles(lo, hi, n)), axis=1)],
    "left_to_right": [lambda s: np.diag(np.append(s, 1.0)) + np.diag(1 - np.asarray(s), 1)],
    "log_likelihood": [nb04._forward_log_p, _forward_loop],
    "decision": [lambda lp, th: "learn" if lp < th else "modify", lambda lp, th: "modify" if lp >= th else "learn"],
    "phase": [lambda t, tau: t / tau, lambda t, tau: np.mod(t / tau, 2 * np.pi), lambda t, tau: np.cumsum(
        np.r_[0.0, np.diff(t)]) / tau],
    "amplitude": [lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t / tau), _euler_amplitude],
    "expected_elements": [lambda B, s, th: B[s] @ th, lambda B, s, th: np.array([B[k] @ th for k in s]),
                          lambda B, s, th: np.sum(B[s] * th, axis=1)],
    "offset": [lambda E, D: E - D, lambda E, D: -(D - E)],
    "tau_scale": [lambda a, r: a / r, lambda a, r: float(a) / float(r)],
    "variant": [],  # the library's own (reference) is tried below
    "motion_error": [lambda a, b: np.mean(np.abs(a - b)), lambda a, b: float(np.sum(np.abs(a - b)) / len(a))],
    "n_orders": [lambda s: int(np.prod(range(1, len(s) + 1))), lambda s: __import__("math").factorial(len(s))],
    "pareto": [lambda c, e: list(pareto_front(c, e)), _pareto_loop],
    "knee_angle": [_knee, lambda a, b: float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))))],
    "squat_pose": [lambda k: (k / 2, k / 2), lambda k: (0.5 * k, 0.5 * k)],
}

#: exercise -> (wrong answer, phrase its feedback must contain): typical mistakes written as a learner
#: writes them, not copied from the checks' own lists
WRONG = {
    "learning_cost": [(lambda c: sum("->" in d for d in c), "modified"), (len, "every cell"),
                      (lambda c: str(sum("->" not in d for d in c)), "int"),
                      (lambda c: float(sum("->" not in d for d in c)), "int")],
    "total_cost": [(lambda c: 17 * len(c), "learning every joint"), (len, "number of motions"),
                   (lambda c: str(sum(c.values())), "int")],
    "joint_column": [(lambda j: JOINT_NAMES.index(j) + 1, "1-based"), (lambda j: "r_knee", "int")],
    "duration": [(lambda t: float(len(t)), "number of frames"), (lambda t: float(t[-1]), "does not start at 0"),
                 (lambda t: 1000 * (t[-1] - t[0]), "milliseconds"), (lambda t: int(t[-1] - t[0]), "float")],
    "range_of_motion": [(lambda q: np.radians(q.max() - q.min()), "radians"), (lambda q: q.max(), "largest angle"),
                        (lambda q: q[-1] - q[0], "first frame to the last")],
    "element_angles": [(lambda lo, hi, n: lo + (hi - lo) * np.arange(n) / n, "falls short of θ_max"),
                       (lambda lo, hi, n: np.radians(element_angles(lo, hi, n)), "radians")],
    "quantise": [(lambda q, lo, hi, n: quantise(q, lo, hi, n) + 1, "count from 0"),
                 (lambda q, lo, hi, n: np.round((q - lo) / ((hi - lo) / (n - 1))), "integer")],
    "left_to_right": [(lambda s: np.eye(len(s) + 1), "never leaves"),
                      (lambda s: (np.diag(np.append(s, 1.0)) + np.diag(1 - np.asarray(s), 1)).T, "below the diagonal")],
    "log_likelihood": [(lambda *a: np.exp(nb04._forward_log_p(*a)), "logarithm"),
                       (nb04._viterbi_log_p, "Viterbi"), (nb04._unscaled, "underflow")],
    "decision": [(lambda lp, th: "learn" if lp <= th else "modify", "exactly"),
                 (lambda lp, th: "modify" if lp < th else "learn", "other way round"),
                 (lambda lp, th: "learn" if lp < -100 else "modify", "ignores the threshold"),
                 (lambda lp, th: lp < th, "str")],
    "phase": [(lambda t, tau: t * tau, "faster for a larger τ"), (lambda t, tau: 2 * np.pi * t / tau, "no 2π")],
    "amplitude": [(lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(mu * t / tau), "away from r0"),
                  (lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t * tau), "wrong speed")],
    "expected_elements": [(lambda B, s, th: th[np.argmax(B[s], axis=1)], "most likely element")],
    "offset": [(lambda E, D: D - E, "reversed"), (lambda E, D: np.abs(E - D), "keep the sign")],
    "tau_scale": [(lambda a, r: r / a, "upside down"), (lambda a, r: a - r, "ratio")],
    "variant": [(lambda t, q, r, s, a: (t, q), "the motion itself")],
    "motion_error": [(lambda a, b: np.sum(np.abs(a - b)), "sum"), (lambda a, b: np.mean(a - b), "cancel"),
                     (lambda a, b: np.sqrt(np.mean((a - b) ** 2)), "RMS")],
    "n_orders": [(lambda s: len(s) ** len(s), "twice"), (lambda s: float(__import__("math").factorial(len(s))), "int")],
    "pareto": [(lambda c, e: list(range(len(c))), "keeps every order")],
    "knee_angle": [(lambda a, b: np.radians(_knee(a, b)), "radians"), (lambda a, b: 180 - _knee(a, b), "inner"),
                   (lambda a, b: float(np.degrees(np.arccos(np.dot(a, b)))), "arccos's domain")],
    "squat_pose": [(lambda k: (0.0, 0.0), "leans back"), (lambda k: (k, 0.0), "behind"),
                   (lambda k: (0.0, k), "in front of"), (lambda k: (np.radians(k / 2),) * 2, "radians")],
}

#: wrong answers that passed the checks before (each tried on one hand-made example)
ONCE_PASSED = {
    "knee_angle": lambda a, b: float(np.degrees(np.arccos(np.clip(abs(np.dot(a, b)), -1, 1)))),
    "left_to_right": lambda s: np.eye(len(s) + 1),
    "pareto": lambda c, e: [int(i) for i in np.argsort(c, kind="stable")
                            if e[i] < min([np.inf] + [e[k] for k in np.argsort(c, kind="stable")[
                                :list(np.argsort(c, kind="stable")).index(i)]])],
    "learning_cost": lambda c: "12",
    "decision": lambda lp, th: "learn" if lp / 56 < th / 56 - 1e-3 else "modify",
}

FUNCTIONS = sorted(catalog.function_exercises())


def test_every_function_exercise_is_listed_here():
    assert sorted(RIGHT) == FUNCTIONS == sorted(WRONG)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_the_reference_and_equivalent_answers_pass(name):
    spec = catalog.function_exercises()[name]
    check = catalog.checks()[f"check_{name}"]
    for fn in [spec.reference, *RIGHT[name]]:
        fb = check(fn)
        assert fb.passed, f"{name}: a right answer fails: {fb.message}"
        assert "✔" in repr(fb) and "Correct" in fb._repr_html_()


@pytest.mark.parametrize("name", FUNCTIONS)
def test_typical_wrong_answers_are_rejected_with_their_reason(name):
    check = catalog.checks()[f"check_{name}"]
    for fn, phrase in WRONG[name]:
        fb = check(fn)
        assert not fb.passed, f"{name}: a wrong answer passed: {fb.message}"
        assert phrase in fb.message, f"{name}: {fb.message!r} does not say {phrase!r}"
        assert "Not yet" in fb._repr_html_()
        assert "np.float64" not in fb.message and "array(" not in fb.message, fb.message


@pytest.mark.parametrize("name", FUNCTIONS)
def test_each_known_mistake_is_told_apart_by_the_exercise_data(name):
    """The inputs tell every listed mistake from the right answer and from the other mistakes."""
    spec = catalog.function_exercises()[name]
    for m in spec.mistakes:
        fb = catalog.checks()[f"check_{name}"](m.fn)
        assert not fb.passed and fb.message == m.message, f"{name}: {m.message!r} heard as {fb.message!r}"


@pytest.mark.parametrize("name", sorted(ONCE_PASSED))
def test_wrong_answers_that_once_passed_are_rejected(name):
    fb = catalog.checks()[f"check_{name}"](ONCE_PASSED[name])
    assert not fb.passed, fb.message


def test_the_domains_hold_the_edges():
    """Angles beyond 90° (the knee reaches 131.6°), unequal stay probabilities, ties, long sequences."""
    knees = [_knee(a, b) for a, b in catalog.function_exercises()["knee_angle"].inputs()]
    assert max(knees) > 131.6 and min(knees) == 0.0
    stays = [s for (s,) in catalog.function_exercises()["left_to_right"].inputs()]
    assert any(np.ptp(s) > 0.3 for s in stays) and max(len(s) for s in stays) >= 20
    fronts = catalog.function_exercises()["pareto"].inputs()
    assert any(len({(c, e) for c, e in zip(*f, strict=True)}) < len(f[0]) for f in fronts)  # exact ties
    assert max(len(a[3]) for a in catalog.function_exercises()["log_likelihood"].inputs()) >= 800
    scores = catalog.function_exercises()["decision"].inputs()
    assert any(lp == th for lp, th in scores) and any(lp == -np.inf for lp, _ in scores)


def test_unanswered_exercises_say_so():
    assert "returns None" in ex.check_joint_column(lambda j: None).message
    assert "ZeroDivisionError" in ex.check_quantise(lambda q, lo, hi, n: 1 / 0).message
    assert "function itself" in ex.check_phase(3.0).message
    assert "still None" in ex.check_period(None, np.zeros((10, 2)), 50.0).message


def test_value_exercises_check_types_strictly():
    jog_t = np.arange(0, 6, 1 / 50.0)
    jog = np.column_stack([np.sin(2 * np.pi * jog_t / 0.7), np.sin(2 * np.pi * jog_t / 0.7 + np.pi)])
    assert ex.check_period(0.7, jog, 50.0).passed
    assert not ex.check_period("0.7", jog, 50.0).passed
    assert "half a cycle" in ex.check_period(0.35, jog, 50.0).message
    assert ex.check_t_pose({"l_shoulder_roll": 90.0, "r_shoulder_roll": -90.0}).passed
    assert not ex.check_t_pose({"l_shoulder_roll": "90", "r_shoulder_roll": -90.0}).passed
    assert "swapped" in ex.check_t_pose({"l_shoulder_roll": -90, "r_shoulder_roll": 90}).message
    assert not ex.check_t_pose({"l_shoulder_roll": 85.0, "r_shoulder_roll": -85.0}).passed

    def cost_at(th):
        return 40 if th <= -150 else 57
    assert ex.check_threshold_cost(-200, cost_at, 45).passed
    assert "which way" in ex.check_threshold_cost(-100, cost_at, 45).message
    assert not ex.check_threshold_cost("-200", cost_at, 45).passed and not ex.check_threshold_cost(True, cost_at, 45)


def test_the_underflow_case_really_underflows_without_rescaling():
    """The forward check's long sequences: P(O | λ) is below the smallest double, so an unscaled α is 0."""
    long = [a for a in catalog.function_exercises()["log_likelihood"].inputs() if len(a[3]) >= 800]
    assert long and all(nb04._unscaled(*a) == -np.inf for a in long)
    start, A, B, O = long[0]
    from hmmlearn.hmm import CategoricalHMM
    h = CategoricalHMM(A.shape[0], init_params="", params="")
    h.startprob_, h.transmat_, h.emissionprob_ = start, A, B
    h.n_features = B.shape[1]
    assert nb04._forward_log_p(start, A, B, O) == pytest.approx(h.score(O[:, None]))


def test_a_check_gives_the_same_verdict_every_time():
    fb = [ex.check_knee_angle(lambda a, b: 90.0).message for _ in range(2)]
    assert fb[0] == fb[1]
