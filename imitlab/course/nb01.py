"""Notebook 01 (the robot): a joint's column in every trajectory, and a pose."""

from __future__ import annotations

import numpy as np

from ..joints import JOINT_NAMES
from .exercise import INT, Exercise, checker
from .feedback import Feedback, no, num, ok

__all__ = ["check_joint_column", "check_t_pose", "JOINT_COLUMN"]


def _mirror(joint: str) -> str:
    side = {"l_": "r_", "r_": "l_"}.get(joint[:2])
    return side + joint[2:] if side else joint


JOINT_COLUMN = Exercise(
    name="joint_column", kind=INT, reference=JOINT_NAMES.index, cases=lambda rng: [(j,) for j in JOINT_NAMES],
    show=lambda a: f"the joint {a[0]!r}",
    mistakes=dict(one_based=lambda j: JOINT_NAMES.index(j) + 1,
                  other_side=lambda j: JOINT_NAMES.index(_mirror(j)),
                  negative=lambda j: JOINT_NAMES.index(j) - len(JOINT_NAMES)))

check_joint_column = checker(JOINT_COLUMN)


def check_t_pose(pose: dict) -> Feedback:
    """A T-pose: both arms straight out sideways (shoulder rolls), every other joint at 0."""
    if not isinstance(pose, dict):
        return no(f"a pose is a dict {{joint: degrees}}, got {type(pose).__name__}")
    unknown = [j for j in pose if j not in JOINT_NAMES]
    if unknown:
        return no(f"unknown joint names {unknown}; see imitlab.JOINT_NAMES")
    for j, v in pose.items():
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)) \
                or not np.isfinite(v):
            return no(f"the angle of {j} should be a number of degrees, got {type(v).__name__} {v!r}")
    lr, rr = float(pose.get("l_shoulder_roll", 0.0)), float(pose.get("r_shoulder_roll", 0.0))
    pitches = {j: float(pose.get(j, 0.0)) for j in ("l_shoulder_pitch", "r_shoulder_pitch")}
    if lr == 0 and rr == 0 and any(abs(p) > 45 for p in pitches.values()):
        return no("a shoulder pitch swings the arm forward and up; out sideways is another joint of the shoulder.")
    if abs(lr) < 1.6 and abs(rr) < 1.6 and max(abs(lr), abs(rr)) > 0:
        return no("those look like radians; every imitlab API takes degrees.")
    if abs(lr + 90) < 5 and abs(rr - 90) < 5:
        return no("left and right are swapped in sign: the sides mirror each other. Try each roll's slider "
                  "and note which way its arm goes out.")
    if abs(lr - 90) > 0.5 or abs(rr + 90) > 0.5:
        return no(f"l_shoulder_roll = {num(lr)}°, r_shoulder_roll = {num(rr)}°: is each arm straight out, level "
                  "with the shoulder? Try the sliders to find the angle and the signs.")
    others = {j: v for j, v in pose.items() if j not in ("l_shoulder_roll", "r_shoulder_roll") and abs(v) > 0.5}
    if others:
        return no(f"the arms are right, but these joints should stay at 0: {sorted(others)}")
    return ok("a T-pose: the two shoulder rolls have opposite signs, because the right side mirrors the left.")
