"""The three exercises whose answer is a value (a T-pose, a threshold, a period read from a plot), with
hypothesis: random wrong values (perturbed numbers, the other sign, radians, the wrong type) are
rejected unless they are right by a judge that does not share the check's code.

* T-pose: forward kinematics says where the arms point (both straight out sideways, within half a
  degree) and every other joint is at its zero;
* threshold: the library's decisions at that threshold learn at most the target's joints;
* period: within 10 % of the library's autocorrelation period of the jog (the exercise's reading
  tolerance), a number of seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from imitlab import JOINT_NAMES
from imitlab.course import catalog

COUNTS: dict = {}
SETTINGS = settings(max_examples=150, derandomize=True, deadline=None)


def _count(name, passed):
    c = COUNTS.setdefault(name, {"tried": 0, "rejected": 0})
    c["tried"] += 1
    c["rejected"] += not passed


def _number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


# -- the T-pose, judged by forward kinematics ----------------------------------------------------------
def _arms_out(pose) -> bool:
    from imitlab.robot import forward_kinematics, pose_vector

    fk = forward_kinematics(pose_vector({j: float(v) for j, v in pose.items()}))
    for side, out in (("l", 1.0), ("r", -1.0)):
        arm = fk[f"{side}_hand_tip"][0] - fk[f"{side}_upper_arm"][0]
        angle = np.degrees(np.arccos(np.clip(out * arm[1] / np.linalg.norm(arm), -1, 1)))
        if angle > 0.5:
            return False
    return True


def _t_pose_right(pose) -> bool:
    if not isinstance(pose, dict) or not all(j in JOINT_NAMES and _number(v) for j, v in pose.items()):
        return False
    rest = [abs(float(v)) for j, v in pose.items() if j not in ("l_shoulder_roll", "r_shoulder_roll")]
    return all(r <= 0.5 for r in rest) and _arms_out(pose)


ROLL = st.one_of(st.sampled_from([90.0, -90.0, 0.0, 1.5708, -1.5708, 89.0, 91.0, 180.0, 45.0]),
                 st.floats(-100, 100).filter(lambda v: abs(abs(v) - 90.5) > 0.05 and abs(abs(v) - 89.5) > 0.05),
                 st.integers(-95, 95))
OTHER = st.sampled_from([j for j in JOINT_NAMES if j not in ("l_shoulder_roll", "r_shoulder_roll")])


@SETTINGS
@example(l_roll=90.0, r_roll=-90.0, extra=None, as_text=False)
@example(l_roll=89.8, r_roll=-90.3, extra=("neck_yaw", 0.2), as_text=False)
@example(l_roll=90, r_roll=-90, extra=("l_knee", 0.0), as_text=False)
@example(l_roll=90.0, r_roll=-90.0, extra=("r_elbow", 5.0), as_text=False)
@given(l_roll=ROLL, r_roll=ROLL, extra=st.none() | st.tuples(OTHER, st.sampled_from([0.0, 0.2, 5.0, -30.0, 90.0])),
       as_text=st.booleans())
def test_t_pose(l_roll, r_roll, extra, as_text):
    pose = {"l_shoulder_roll": l_roll, "r_shoulder_roll": r_roll}
    if extra is not None:
        pose[extra[0]] = extra[1]
    if as_text:
        pose["l_shoulder_roll"] = str(l_roll)
    passed = catalog.checks()["check_t_pose"](pose).passed
    _count("t_pose", passed)
    assert passed == _t_pose_right(pose), pose


# -- the threshold, judged by the library's decisions ----------------------------------------------------
@pytest.fixture(scope="module")
def pieces():
    import imitlab
    from imitlab.experiments import precompute

    return precompute(imitlab.load_gymnastics(), min_threshold=-300)


THRESHOLDS = st.one_of(st.floats(-300, 20, allow_nan=False), st.integers(-300, 0),
                       st.sampled_from(["-250", True, None]))


@SETTINGS
@given(th=THRESHOLDS)
def test_threshold(pieces, th):
    from imitlab.course.nb05 import threshold_target
    from imitlab.experiments import decisions_at
    from imitlab.paper import MOTIONS

    def cost_at(t):
        return decisions_at(pieces, MOTIONS, t)["total_cost"]

    target = threshold_target(cost_at)
    passed = catalog.checks()["check_threshold_cost"](th, cost_at, target).passed
    _count("threshold_cost", passed)
    right = _number(th) and th <= 0 and decisions_at(pieces, MOTIONS, float(th))["total_cost"] <= target
    assert passed == right, th


# -- the period, judged by the library's autocorrelation ---------------------------------------------------
@pytest.fixture(scope="module")
def jog():
    t = np.arange(0, 6, 1 / 50.0)
    q = np.column_stack([np.sin(2 * np.pi * t / 0.7), np.sin(2 * np.pi * t / 0.7 + np.pi),
                         0.3 * np.sin(4 * np.pi * t / 0.7)])
    return q, 50.0


@SETTINGS
@example(factor=1.0, kind="s")
@example(factor=1.05, kind="s")
@given(factor=st.floats(0.2, 5.0).filter(lambda f: abs(f - 0.9) > 1e-3 and abs(f - 1.1) > 1e-3),
       kind=st.sampled_from(["s", "frames", "str", "int", "negative"]))
def test_period(jog, factor, kind):
    from imitlab.retarget import find_period

    q, rate = jog
    true = find_period(q, rate)[0]
    v = {"s": true * factor, "frames": true * factor * rate, "str": str(true * factor),
         "int": int(round(true * factor)), "negative": -true * factor}[kind]
    passed = catalog.checks()["check_period"](v, q, rate).passed
    _count("period", passed)
    assert passed == (_number(v) and abs(v - true) <= 0.1 * true), v


def test_zz_report_the_counts():
    if not COUNTS:
        pytest.skip("no value tried in this run")
    for name, c in sorted(COUNTS.items()):
        print(f"\n{name}: {c['tried']} values tried, {c['rejected']} rejected")
    assert all(0 < c["rejected"] < c["tried"] for c in COUNTS.values())
