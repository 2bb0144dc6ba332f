"""The person's feet on the ground: contact and flight from foot height and speed (numpy only).

A foot is on the ground where its lowest point (ankle or toes) is within :data:`CONTACT_HEIGHT` of the
floor under it, or within :data:`CONTACT_HEIGHT_SLOW` and the lower of the ankle and the toes moves
slower than :data:`CONTACT_SPEED`.  Heights and speeds are in the person's world frame
(:mod:`imitlab.bodyframe`), in leg lengths (hip to ankle), so any unit and any build read alike.

* **The floor under the foot** (:func:`floor_levels`): the 2nd percentile of the foot's lowest point
  over the frames where it is still, within a step of where it is (the foot's cell of
  :data:`FLOOR_CELL` leg lengths and the eight around it).  A capture's floor is not level in the
  file's axes to the millimetre, and over a walk's travel a small tilt is more than the contact height;
  a capture in place has one floor level.
* **A still foot** may read higher than a moving one and still stand: the kinematics of a deep squat
  lift a planted foot, and a foot rolls onto its heel or toes.  :data:`CONTACT_HEIGHT_SLOW` is the
  measured noise of standing: the mean plus :data:`STANDING_NOISE_SD` standard deviations of both
  feet's heights over the standing frames (:func:`standing`: both feet still for :data:`STANDING_S`)
  of every capture imitlab is tested on.

The measurements are in docs/mocap.md ("Contacts"); ``tests/test_contacts.py`` makes them again.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

__all__ = ["CONTACT_HEIGHT", "CONTACT_HEIGHT_SLOW", "CONTACT_SPEED", "WALK_FLIGHT", "FLOOR_CELL",
           "FLOOR_PERCENTILE", "STANDING_S", "STANDING_NOISE_SD", "foot_contact", "floor_levels", "foot_tracks",
           "foot_speed", "standing", "standing_heights"]

#: A capture whose feet are both off the floor in more of the frames than this jumps or runs; a walk's
#: double supports leave none.
WALK_FLIGHT = 0.05
#: A foot this close to the floor (share of the leg's length; 2.9 cm of CMU's 0.82 m legs) is down.
CONTACT_HEIGHT = 0.035
#: A foot this close to the floor and slower than :data:`CONTACT_SPEED` is down: the mean plus
#: :data:`STANDING_NOISE_SD` standard deviations of the heights of standing feet (docs/mocap.md).
CONTACT_HEIGHT_SLOW = 0.106
#: Leg lengths per second (0.41 m/s for 0.82 m legs), far below a foot in the air in a walk (docs/mocap.md).
CONTACT_SPEED = 0.5
#: The floor is read in square cells of this many leg lengths (the foot's cell and its 8 neighbours).
FLOOR_CELL = 0.5
#: The floor is this percentile of a still foot's lowest point (a lone low frame, such as a T-pose
#: frame 0 with the feet below the capture's, does not lift every other frame into the air).
FLOOR_PERCENTILE = 2.0
#: Both feet still for this long (s) is standing: a flight that long needs a jump of 0.31 m, and a foot
#: in the air is not still.
STANDING_S = 0.5
#: :data:`CONTACT_HEIGHT_SLOW` is the standing heights' mean plus this many standard deviations.
STANDING_NOISE_SD = 4.0


def foot_speed(ankle, toe, rate_hz: float) -> np.ndarray:
    """The speed (units per second) of the slower of the ankle and the toes, frame by frame."""
    v = [np.linalg.norm(np.gradient(np.asarray(p, float), axis=0), axis=1) for p in (ankle, toe)]
    return np.minimum(v[0], v[1]) * rate_hz


def _lowest(ankle, toe):
    """The height of the lower of the ankle and the toes, and where it is (x, y)."""
    toe_lower = toe[:, 2] < ankle[:, 2]
    point = np.where(toe_lower[:, None], toe, ankle)
    return point[:, 2], point[:, :2]


def floor_levels(xy, low, still, leg: float, *, cell: float = FLOOR_CELL,
                 percentile: float = FLOOR_PERCENTILE) -> np.ndarray:
    """The floor's height under a foot, frame by frame (module docstring).

    Parameters
    ----------
    xy : ndarray (T, 2)
        Where the foot's lowest point is on the floor.
    low : ndarray (T,)
        Its height.
    still : ndarray (T,) of bool
        The frames the foot is still in (the floor is read from these).
    leg : float
        The leg's length, in the unit of ``xy`` and ``low``.

    Returns
    -------
    ndarray (T,)
        The ``percentile`` of ``low`` over the still frames in the frame's cell (``cell`` leg lengths)
        and the eight around it; where there are none, over every still frame (or every frame).
    """
    xy, low, still = np.asarray(xy, float), np.asarray(low, float), np.asarray(still, bool)
    everywhere = float(np.percentile(low[still] if still.any() else low, percentile))
    cells = np.floor(xy / (cell * leg)).astype(np.int64)
    samples = defaultdict(list)
    for (cx, cy), z in zip(cells[still].tolist(), low[still].tolist(), strict=True):
        samples[(cx, cy)].append(z)
    where, inverse = np.unique(cells, axis=0, return_inverse=True)
    levels = np.empty(len(where))
    for i, (cx, cy) in enumerate(where.tolist()):
        near = [z for dx in (-1, 0, 1) for dy in (-1, 0, 1) for z in samples.get((cx + dx, cy + dy), ())]
        levels[i] = float(np.percentile(near, percentile)) if near else everywhere
    return levels[inverse.ravel()]


def foot_contact(ankle, toe, leg: float, rate_hz: float, frames=None, *, height: float = CONTACT_HEIGHT,
                 slow_height: float = CONTACT_HEIGHT_SLOW, speed: float = CONTACT_SPEED, cell: float = FLOOR_CELL):
    """A foot's height above the floor under it (leg lengths) and its contact, frame by frame.

    Parameters
    ----------
    ankle, toe : ndarray (T, 3)
        The ankle and the toes in the person's world frame (z up), any unit.
    leg : float
        The leg's length (hip to ankle) in that unit.
    rate_hz : float
        Frames per second of ``ankle`` and ``toe`` (consecutive capture frames).
    frames : array_like of int, optional
        The frames to answer for (a rhythmic cut's, in its order); the speeds come from the
        consecutive frames around each, the floor from these frames.  Default: all.
    height, slow_height, speed, cell : float
        :data:`CONTACT_HEIGHT`, :data:`CONTACT_HEIGHT_SLOW`, :data:`CONTACT_SPEED`, :data:`FLOOR_CELL`.

    Returns
    -------
    height : ndarray (T,)
    contact : ndarray (T,) of bool
    """
    ankle, toe = np.asarray(ankle, float), np.asarray(toe, float)
    k = np.arange(len(ankle)) if frames is None else np.asarray(frames, int)
    if len(ankle) > 1:
        slow = (foot_speed(ankle, toe, rate_hz) / leg < speed)[k]
    else:
        slow = np.ones(len(k), bool)
    low, xy = _lowest(ankle[k], toe[k])
    h = (low - floor_levels(xy, low, slow, leg, cell=cell)) / leg
    return h, (h < height) | ((h < slow_height) & slow)


def foot_tracks(clip, world) -> dict:
    """Side → (ankle (T, 3), toes (T, 3), leg length): the ends of the shank and the foot roles, in the
    world frame ``world`` (3, 3: rows the robot's axes, z up), in the clip's unit."""
    out = {}
    for s in ("l", "r"):
        leg = sum(clip.lengths[clip.index(clip.roles[f"{s}_{p}"])] for p in ("thigh", "shank"))
        ends = [clip.ends[:, clip.index(clip.roles[f"{s}_{p}"])] @ world.T for p in ("shank", "foot")]
        out[s] = (ends[0], ends[1], float(leg))
    return out


def standing(tracks, rate_hz: float) -> np.ndarray:
    """The frames (T,) of bool where both feet have been and stay still (slower than
    :data:`CONTACT_SPEED`) for :data:`STANDING_S` around the frame."""
    w = max(1, int(round(0.5 * STANDING_S * rate_hz)))
    still = None
    for ankle, toe, leg in tracks.values():
        s = foot_speed(ankle, toe, rate_hz) / leg < CONTACT_SPEED
        still = s if still is None else still & s
    moving = np.concatenate([[0], np.cumsum(~still)])
    T = len(still)
    lo, hi = np.clip(np.arange(T) - w, 0, T), np.clip(np.arange(T) + w + 1, 0, T)
    return (moving[hi] - moving[lo]) == 0


def standing_heights(clip, frame=None) -> np.ndarray:
    """Both feet's heights above the floor (leg lengths, :func:`foot_contact`) in a clip's standing
    frames (:func:`standing`): the noise of a planted foot, to measure :data:`CONTACT_HEIGHT_SLOW`."""
    from .bodyframe import person_frame

    fr = frame or person_frame(clip)
    tracks = foot_tracks(clip, fr.world)
    mask = standing(tracks, clip.rate_hz)
    return np.concatenate([foot_contact(a, t, leg, clip.rate_hz)[0][mask] for a, t, leg in tracks.values()])
