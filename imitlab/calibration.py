"""Calibration frames: a T-pose or A-pose at the start of a capture, held or snapped to (numpy only).

Many exporters start with the skeleton's calibration pose (CMU's BVH conversions have a T-pose frame
0, then the capture); read as motion, the arms would swing from it to the first real frame at
thousands of degrees a second.  :func:`calibration_frames` finds the leading frames in such a pose:

* **the pose**: both upper arms raised sideways (30–100° from hanging, mostly to the side, in the
  chest's frame), elbows and knees straight (within :data:`STRAIGHT_DEG`);
* **held or snapped to**: the run lasts at least :data:`HELD_S`, or the limbs leave it faster than a
  person moves (:data:`SNAP_DEG_S`).

A capture that starts with its arms raised and moves on smoothly (a jumping jack's top) keeps its
frames; so does a capture that is all in the pose.
"""

from __future__ import annotations

import numpy as np

from .rotations import angle_between, unit

__all__ = ["calibration_frames", "STRAIGHT_DEG", "HELD_S", "SNAP_DEG_S", "MAX_CALIBRATION_S"]

#: Elbows and knees within this (deg) of straight.
STRAIGHT_DEG = 20.0
#: A pose held this long (s) at the start is a calibration pose.
HELD_S = 0.3
#: A limb leaving the pose faster than this (deg/s) snaps from a calibration pose (no limb of a
#: person moves at 1500°/s; a fast arm swing is about 1000°/s).
SNAP_DEG_S = 1500.0
#: The longest calibration at the start (s).
MAX_CALIBRATION_S = 5.0


def _in_frame(clip, R, part):
    return unit(np.einsum("tji,tj->ti", R, clip.direction(clip.roles[part])))


def _pose(clip, rest):
    """Per frame: in a T- or A-pose (arms raised sideways, elbows and knees straight)."""
    Rc = clip.rotations[:, clip.index(clip.roles["chest"])] @ rest.T  # chest frame, robot axes
    ok = np.ones(clip.n_frames, bool)
    for s, side in (("l", 1.0), ("r", -1.0)):
        u = _in_frame(clip, Rc, f"{s}_upper_arm")
        f = _in_frame(clip, Rc, f"{s}_forearm")
        raised = np.degrees(np.arccos(np.clip(-u[:, 2], -1, 1)))  # 0 hanging, 90 level
        ok &= (raised > 30) & (raised < 100) & (side * u[:, 1] > np.abs(u[:, 0]))
        ok &= np.degrees(angle_between(u, f)) < STRAIGHT_DEG
        t = unit(clip.direction(clip.roles[f"{s}_thigh"]))
        sh = unit(clip.direction(clip.roles[f"{s}_shank"]))
        ok &= np.degrees(angle_between(t, sh)) < STRAIGHT_DEG
    return ok


def calibration_frames(clip, frame) -> int:
    """How many frames at the start are a calibration pose, held or snapped to (0 if none).

    Parameters
    ----------
    clip : imitlab.io.mocap.MocapClip
    frame : imitlab.bodyframe.PersonFrame
    """
    pose = _pose(clip, frame.rest)
    if not pose[0] or pose.all():
        return 0
    k = int(np.argmin(pose))  # the first frame out of the pose
    if k > MAX_CALIBRATION_S * clip.rate_hz:
        return 0
    if k >= HELD_S * clip.rate_hz:
        return k
    step = 0.0
    for part in ("l_upper_arm", "r_upper_arm", "l_forearm", "r_forearm", "l_thigh", "r_thigh"):
        d = unit(clip.direction(clip.roles[part])[k - 1:k + 1])
        step = max(step, float(np.degrees(angle_between(d[0], d[1]))))
    return k if step * clip.rate_hz > SNAP_DEG_S else 0
