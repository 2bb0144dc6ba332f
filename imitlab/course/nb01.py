"""Notebook 01 (the robot): columns of a trajectory and a pose."""

from __future__ import annotations

from ..joints import JOINT_NAMES
from .feedback import Feedback, no, num, number, ok

__all__ = ["check_joint_column", "check_t_pose"]


def check_joint_column(answer, joint: str) -> Feedback:
    """The column of ``joint`` in every (T, 17) array (0-based, JOINT_NAMES order)."""
    if joint not in JOINT_NAMES:
        raise KeyError(f"unknown joint {joint!r}")
    k = JOINT_NAMES.index(joint)
    v, bad = number(answer, "the column")
    if bad is not None:
        return bad
    if v == k:
        return ok(f"q[:, {k}] is {joint}: the order of imitlab.JOINT_NAMES.")
    if v == k + 1:
        return no(f"{k + 1} is the paper's joint number (1-based); numpy columns count from 0.")
    mirror = joint.replace("l_", "#").replace("r_", "l_").replace("#", "r_")
    if mirror in JOINT_NAMES and mirror != joint and v == JOINT_NAMES.index(mirror):
        return no(f"that column is {mirror}, the other side: l_ is the robot's left, r_ its right.")
    if v == k - len(JOINT_NAMES):
        return no("a negative index counts from the end; it works in numpy, but give the column number 0…16.")
    return no("look the joint up in imitlab.JOINT_NAMES (a list: .index gives its position).")


def check_t_pose(pose: dict) -> Feedback:
    """A T-pose: both arms straight out sideways (shoulder rolls), every other joint at 0."""
    if not isinstance(pose, dict):
        return no(f"a pose is a dict {{joint: degrees}}, got {type(pose).__name__}")
    unknown = [j for j in pose if j not in JOINT_NAMES]
    if unknown:
        return no(f"unknown joint names {unknown}; see imitlab.JOINT_NAMES")
    lr, rr = float(pose.get("l_shoulder_roll", 0.0)), float(pose.get("r_shoulder_roll", 0.0))
    pitches = {j: float(pose.get(j, 0.0)) for j in ("l_shoulder_pitch", "r_shoulder_pitch")}
    if lr == 0 and rr == 0 and any(abs(p) > 45 for p in pitches.values()):
        return no("a shoulder pitch swings the arm forward and up; out sideways is the shoulder roll.")
    if abs(lr) < 1.6 and abs(rr) < 1.6 and max(abs(lr), abs(rr)) > 0:
        return no("those look like radians; every imitlab API takes degrees.")
    if abs(lr + 90) < 5 and abs(rr - 90) < 5:
        return no("left and right are swapped in sign: the sides mirror each other. Try each roll's slider "
                  "and note which way its arm goes out.")
    if abs(lr - 90) > 5 or abs(rr + 90) > 5:
        return no(f"l_shoulder_roll = {num(lr)}°, r_shoulder_roll = {num(rr)}°: an arm straight out is a "
                  "roll of 90° from hanging down; try the sliders to find the signs.")
    others = {j: v for j, v in pose.items() if j not in ("l_shoulder_roll", "r_shoulder_roll") and abs(v) > 5}
    if others:
        return no(f"the arms are right, but these joints should stay at 0: {sorted(others)}")
    return ok("a T-pose: the left roll is +90°, the right −90°, because the right side mirrors the left.")
