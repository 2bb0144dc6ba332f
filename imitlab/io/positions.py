"""Joint positions → a :class:`~imitlab.io.mocap.MocapClip`: retargeting where a format gives where the
joints are and no bone rotations (a video's pose landmarks, :mod:`imitlab.io.video`).

:func:`imitlab.retarget.retarget` reads four things of a clip: the limbs' directions, the pelvis and
chest frames (legs are read in the first, arms and head in the second), the head's frame (the neck's
yaw) and each foot's frame (the ankle).  Positions give the directions; the frames need two axes
each, chosen here from the points (columns forward, left, up):

* **pelvis** — left along right hip → left hip, up along the trunk (mid-hip → mid-shoulder) made
  square to it, forward = left × up.  No point lies on the pelvis's own up: the trunk stands for it,
  so a hip bend is read with the trunk's lean taken off (the robot has no waist either).
* **chest** — the same with the shoulders.
* **head** — left along right ear → left ear, up the chest's, forward = left × up: the neck's yaw is
  the head's forward in the chest frame (the nose is not needed).
* **foot** — forward along heel → toe, left level (up × forward): three points nearly on a line do
  not show the sole's roll, so a foot is read level across, as on a floor.
* **limbs** (upper arm, forearm, thigh, shank) — the parent's frame turned by the smallest rotation
  that takes its down axis onto the limb.

The clip's world is :func:`person_frame`: forward, left and up of the person, found from the points
themselves (feet below the shoulders, the hips' left–right axis), whatever the axes of the data.
Its skeleton map is ``"positions"``; its bones are named by their roles (:data:`imitlab.io.mocap.ROLES`),
and its unit is the metre.  Only numpy is used.
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError
from .mocap import ROLES, MocapClip

__all__ = ["POINTS", "LIMBS", "person_frame", "clip_from_positions", "limb_directions", "limb_errors_deg"]

#: The points a position format must give, per frame (the person's own left and right).
POINTS = ("l_ear", "r_ear", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist",
          "l_hip", "r_hip", "l_knee", "r_knee", "l_ankle", "r_ankle", "l_heel", "r_heel", "l_toe", "r_toe")
#: Each limb the robot copies the direction of, as (from point, to point).
LIMBS = {f"{s}_{limb}": (f"{s}_{a}", f"{s}_{b}") for s in "lr"
         for limb, a, b in (("upper_arm", "shoulder", "elbow"), ("forearm", "elbow", "wrist"),
                            ("thigh", "hip", "knee"), ("shank", "knee", "ankle"))}
#: Each limb's parent bone.
_PARENTS = {"upper_arm": "chest", "forearm": "{s}_upper_arm", "thigh": "pelvis", "shank": "{s}_thigh"}
_EPS = 1e-9
_UP = np.array([0.0, 0.0, 1.0])
_DOWN = -_UP


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > _EPS, n, 1.0)


def _mid(p, a, b):
    return 0.5 * (p[a] + p[b])


def person_frame(points) -> np.ndarray:
    """The person's forward, left and up in the data's axes, as the rows of a rotation F (a vector v
    of the data is F @ v in the person's frame).

    Up is the mean direction from the mid-ankle to the mid-shoulder (the feet below the shoulders),
    left the mean direction from the right hip to the left made square to up, forward = left × up.
    One frame for the whole clip: the person turning is motion, not a change of axes.
    """
    p = {k: np.asarray(v, float) for k, v in points.items()}
    up = _unit(np.sum(_unit(_mid(p, "l_shoulder", "r_shoulder") - _mid(p, "l_ankle", "r_ankle")), axis=0))
    left = np.sum(_unit(p["l_hip"] - p["r_hip"]), axis=0)
    left = _unit(left - np.dot(left, up) * up)
    return np.stack([np.cross(left, up), left, up])


def _frames(left, up):
    """Rotations (T, 3, 3) with columns forward, left, up: ``left`` kept, ``up`` made square to it."""
    left = _unit(left)
    up = _unit(up - np.sum(up * left, axis=-1, keepdims=True) * left)
    return np.stack([np.cross(left, up), left, up], axis=-1)


def _foot_frames(heel_to_toe, fallback_left):
    """Foot rotations: forward along heel → toe, left level (up × forward); where the foot points
    straight up or down, left is ``fallback_left``."""
    fwd = _unit(heel_to_toe)
    left = np.cross(_UP, fwd)
    flat = np.linalg.norm(left, axis=-1) < 1e-3
    left[flat] = fallback_left[flat]
    left = _unit(left - np.sum(left * fwd, axis=-1, keepdims=True) * fwd)
    return np.stack([fwd, left, np.cross(fwd, left)], axis=-1)


def _smallest_rotation(a, b):
    """Rotations (T, 3, 3) taking the unit vector ``a`` (3,) onto the unit vectors ``b`` (T, 3); for b = −a,
    the half turn about the axis square to a nearest x."""
    v = np.cross(a, b)
    c = b @ a
    K = np.zeros(b.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    opposite = c < -1.0 + 1e-9
    k = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    R = np.eye(3) + K + (K @ K) * k[..., None, None]
    if np.any(opposite):
        ax = np.array([1.0, 0.0, 0.0]) - a[0] * a
        ax = ax / np.linalg.norm(ax) if np.linalg.norm(ax) > 1e-6 else np.array([0.0, 1.0, 0.0])
        R[opposite] = 2.0 * np.outer(ax, ax) - np.eye(3)
    return R


def _check_points(points):
    missing = [k for k in POINTS if k not in points]
    if missing:
        raise DataError(f"positions lack the points {missing}; a position format gives {list(POINTS)}")
    shapes = {np.shape(points[k]) for k in POINTS}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2 or next(iter(shapes))[1] != 3:
        raise DataError(f"every point needs the same (T, 3) array of positions, got shapes {sorted(shapes)}")


def clip_from_positions(points, rate_hz: float, *, name: str, source: str, frame=None, grounded: bool = False
                        ) -> MocapClip:
    """A clip the retargeting takes, from joint positions.

    Parameters
    ----------
    points : dict of str to ndarray (T, 3)
        Every name of :data:`POINTS`, in metres, in any axes.
    rate_hz : float
        Frames per second (the frames evenly spaced).
    frame : ndarray (3, 3), optional
        The person's frame (:func:`person_frame` of ``points`` when None).
    grounded : bool
        The points carry no height above the floor (they are centred at the hips, as MediaPipe's
        are): put the lowest point of the feet (ankle, heel, toe) on the floor, z = 0, in every frame.
        A jump is then read as standing.

    Returns
    -------
    MocapClip
        Bones named by their roles, world = the person's frame (x forward, y left, z up), metres:
        retarget it with ``axes=numpy.eye(3)``.
    """
    _check_points(points)
    F = person_frame(points) if frame is None else np.asarray(frame, float)
    p = {k: np.asarray(points[k], float) @ F.T for k in POINTS}
    if grounded:
        low = np.min([p[f"{s}_{k}"][:, 2] for s in "lr" for k in ("ankle", "heel", "toe")], axis=0)
        p = {k: v - np.outer(low, _UP) for k, v in p.items()}
    T = len(p["l_hip"])
    hip, shoulder = _mid(p, "l_hip", "r_hip"), _mid(p, "l_shoulder", "r_shoulder")
    trunk = shoulder - hip
    R = {"pelvis": _frames(p["l_hip"] - p["r_hip"], trunk), "chest": _frames(p["l_shoulder"] - p["r_shoulder"], trunk)}
    R["head"] = _frames(p["l_ear"] - p["r_ear"], R["chest"][..., 2])
    # bone: (parent, start, end, rest direction)
    bones = {"pelvis": (None, hip, hip, np.zeros(3)), "chest": ("pelvis", hip, shoulder, _UP),
             "head": ("chest", shoulder, _mid(p, "l_ear", "r_ear"), _UP)}
    for s in "lr":
        R[f"{s}_foot"] = _foot_frames(p[f"{s}_toe"] - p[f"{s}_heel"], R["pelvis"][..., 1])
        for part, parent in _PARENTS.items():
            a, b = LIMBS[f"{s}_{part}"]
            bones[f"{s}_{part}"] = (parent.format(s=s), p[a], p[b], _DOWN)
        bones[f"{s}_foot"] = (f"{s}_shank", p[f"{s}_ankle"], p[f"{s}_toe"], np.array([1.0, 0.0, 0.0]))
    names = tuple(r for r in ROLES if r in bones)
    for limb in LIMBS:  # the parent's frame turned onto the limb: no twist of its own
        par = R[bones[limb][0]]
        u = np.einsum("tji,tj->ti", par, _unit(bones[limb][2] - bones[limb][1]))
        R[limb] = par @ _smallest_rotation(_DOWN, u)
    idx = {n: i for i, n in enumerate(names)}
    parents = tuple(-1 if bones[n][0] is None else idx[bones[n][0]] for n in names)
    rot = np.stack([R[n] for n in names], axis=1)
    local = rot.copy()
    for i, par in enumerate(parents):
        if par >= 0:
            local[:, i] = np.swapaxes(rot[:, par], -1, -2) @ rot[:, i]
    starts = np.stack([bones[n][1] for n in names], axis=1)
    ends = np.stack([bones[n][2] for n in names], axis=1)
    lengths = np.median(np.linalg.norm(ends - starts, axis=-1), axis=0) if T else np.zeros(len(names))
    directions = np.stack([bones[n][3] for n in names])
    return MocapClip(name, str(source), float(rate_hz), names, parents, directions, lengths, local, rot, starts, ends,
                     1.0, {n: n for n in names}, "positions")


def limb_directions(points, frame=None) -> dict:
    """Each limb's unit direction (T, 3) in the person's frame (:func:`person_frame` of ``points``)."""
    _check_points(points)
    F = person_frame(points) if frame is None else np.asarray(frame, float)
    return {limb: _unit((np.asarray(points[b], float) - np.asarray(points[a], float)) @ F.T)
            for limb, (a, b) in LIMBS.items()}


def limb_errors_deg(points, truth) -> dict:
    """Per limb, how far ``points``' directions are from ``truth``'s, each in its own person's frame:
    ``{limb: {"mean": …, "p90": …, "max": …}}`` in degrees over the frames (both (T, 3) per point)."""
    a, b = limb_directions(points), limb_directions(truth)
    out = {}
    for limb in LIMBS:
        err = np.degrees(np.arctan2(np.linalg.norm(np.cross(a[limb], b[limb]), axis=-1),
                                    np.sum(a[limb] * b[limb], axis=-1)))  # accurate near 0 and 180°
        out[limb] = {"mean": float(err.mean()), "p90": float(np.percentile(err, 90)), "max": float(err.max())}
    return out
