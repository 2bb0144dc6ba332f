"""The exercises' checks: a right answer passes, a wrong one fails with a hint about its mistake."""

import numpy as np
import pytest

from imitlab import course as ex
from imitlab.course import nb04
from imitlab.elements import element_angles, quantise
from imitlab.motion import Motion


@pytest.fixture
def motion():
    t = np.arange(0, 2.0001, 0.02)
    q = np.zeros((len(t), 17))
    q[:, 1] = 60 + 50 * np.sin(np.pi * t)
    return Motion("wave", t, q)


def passes(fb):
    assert fb.passed, fb.message
    assert "✔" in repr(fb) and "Correct" in fb._repr_html_()


def fails(fb, hint):
    assert not fb.passed
    assert hint in fb.message, fb.message
    assert "Not yet" in fb._repr_html_()


def test_learning_cost():
    col = ["A", "A->B", "B", "B", "A->B"]
    passes(ex.check_learning_cost(3, col))
    fails(ex.check_learning_cost(2, col), "modified")
    fails(ex.check_total_cost(17 * 2, {"A": 17, "B": 12}), "every joint")
    passes(ex.check_total_cost(29, {"A": 17, "B": 12}))


def test_joint_column_and_t_pose():
    from imitlab import JOINT_NAMES
    k = JOINT_NAMES.index("l_shoulder_pitch")
    passes(ex.check_joint_column(k, "l_shoulder_pitch"))
    fails(ex.check_joint_column(k + 1, "l_shoulder_pitch"), "1-based")
    passes(ex.check_t_pose({"l_shoulder_roll": 90, "r_shoulder_roll": -90}))
    fails(ex.check_t_pose({"l_shoulder_roll": -90, "r_shoulder_roll": 90}), "swapped in sign")
    fails(ex.check_t_pose({"l_shoulder_roll": 1.57, "r_shoulder_roll": -1.57}), "radians")
    fails(ex.check_t_pose({"l_shoulder_roll": 90, "r_shoulder_roll": -90, "neck_yaw": 30}), "stay at 0")
    fails(ex.check_t_pose({"tail": 3}), "unknown joint")


def test_duration_and_range(motion):
    passes(ex.check_duration(motion.t[-1] - motion.t[0], motion))
    fails(ex.check_duration(len(motion.t), motion), "number of frames")
    j = motion.joint_names[1]
    passes(ex.check_range_of_motion(np.ptp(motion.column(j)), motion, j))
    fails(ex.check_range_of_motion(np.radians(np.ptp(motion.column(j))), motion, j), "radians")
    fails(ex.check_range_of_motion(motion.column(j).max(), motion, j), "largest angle")


def test_elements_and_quantise():
    passes(ex.check_element_angles(element_angles))
    fails(ex.check_element_angles(lambda lo, hi, n: lo + (hi - lo) * np.arange(n) / n), "falls short")
    passes(ex.check_quantise(quantise))
    angles = lambda q, lo, hi, n: element_angles(lo, hi, n)[quantise(q, lo, hi, n)]  # noqa: E731
    fails(ex.check_quantise(angles), "index of the element")
    floor = lambda q, lo, hi, n: np.floor((np.asarray(q) - lo) / ((hi - lo) / (n - 1))).astype(int)  # noqa: E731
    fails(ex.check_quantise(floor), "nearest")
    fails(ex.check_quantise(lambda q, lo, hi, n: 1 / 0), "ZeroDivisionError")


def test_left_to_right_and_forward():
    A = np.diag([0.9, 0.9, 1.0]) + np.diag([0.1, 0.1], 1)
    passes(ex.check_left_to_right(A))
    B = A.copy()
    B[0, 2], B[0, 0] = 0.05, 0.85
    fails(ex.check_left_to_right(B), "only stays")
    fails(ex.check_left_to_right(A * 0.5), "sums to 1")

    def forward(start, A, B, O):
        alpha, lp = start * B[:, O[0]], 0.0
        for o in O[1:]:
            c = alpha.sum()
            lp += np.log(c)
            alpha = (alpha / c) @ A * B[:, o]
        return lp + np.log(alpha.sum())

    passes(ex.check_log_likelihood(forward))
    fails(ex.check_log_likelihood(lambda *a: np.exp(forward(*a))), "logarithm")
    fails(ex.check_log_likelihood(lambda *a: forward(*a) - 1.0), "Check the")
    # the reference agrees with hmmlearn's forward algorithm
    from hmmlearn.hmm import CategoricalHMM
    rng = np.random.default_rng(3)
    h = CategoricalHMM(3, init_params="", params="")
    h.startprob_, h.transmat_, h.emissionprob_ = np.eye(3)[0], A, rng.dirichlet(np.ones(4), 3)
    h.n_features = 4
    O = rng.integers(0, 4, 30)
    assert nb04._forward_log_p(h.startprob_, A, h.emissionprob_, O) == pytest.approx(h.score(O[:, None]))


def test_decision_and_threshold():
    passes(ex.check_decision(lambda lp, th: "learn" if lp < th else "modify"))
    fails(ex.check_decision(lambda lp, th: "learn" if lp <= th else "modify"), "exactly")
    fails(ex.check_decision(lambda lp, th: "modify" if lp < th else "learn"), "other way round")
    cost_at = lambda th: 40 if th <= -150 else 57  # noqa: E731
    passes(ex.check_threshold_cost(-200, cost_at, 45))
    fails(ex.check_threshold_cost(-100, cost_at, 45), "which way")


def test_dmp_checks():
    passes(ex.check_phase(lambda t, tau: t / tau))
    fails(ex.check_phase(lambda t, tau: t * tau), "faster for a larger τ")
    passes(ex.check_amplitude(lambda t, r, r0, mu, tau: r0 + (r - r0) * np.exp(-mu * t / tau)))
    fails(ex.check_amplitude(lambda t, r, r0, mu, tau: r0 + (r - r0) * np.exp(-mu * t * tau)), "wrong speed")
    passes(ex.check_tau_scale(lambda a, r: a / r))
    fails(ex.check_tau_scale(lambda a, r: r / a), "upside down")


def test_modifying_checks():
    passes(ex.check_expected_elements(lambda B, s, th: B[s] @ th))
    fails(ex.check_expected_elements(lambda B, s, th: th[np.argmax(B[s], axis=1)]), "expectation")
    passes(ex.check_offset(lambda E, D: E - D))
    fails(ex.check_offset(lambda E, D: D - E), "reversed")


def test_experiment_and_order_checks():
    passes(ex.check_motion_error(lambda a, b: np.mean(np.abs(a - b))))
    fails(ex.check_motion_error(lambda a, b: np.sum(np.abs(a - b))), "sum")
    fails(ex.check_motion_error(lambda a, b: np.mean(a - b)), "absolute")
    passes(ex.check_n_orders(24, "ABDG"))
    fails(ex.check_n_orders(256, "ABDG"), "twice")
    from imitlab.experiments import pareto_front
    passes(ex.check_pareto(lambda c, e: pareto_front(c, e)))
    fails(ex.check_pareto(lambda c, e: [int(np.argmin(c))]), "missing")
