"""The person's feet on the ground: contact and flight from foot height and speed (numpy only).

A foot is on the ground where its lowest point (ankle or toes) is within :data:`CONTACT_HEIGHT` of its
floor level, or within :data:`CONTACT_HEIGHT_SLOW` and the lower of the ankle and the toes moves slower
than :data:`CONTACT_SPEED` (a heel planted while the toes rise, toes planted while
the heel rises: a walk's stance).  Heights and speeds are in the person's world frame
(:mod:`imitlab.bodyframe`), in leg lengths (hip to ankle), so any unit and any build read alike.  The
floor level is each foot's 2nd percentile of its lowest point (a lone frame lower than the rest does
not lift every other frame into the air).

Measured (docs/mocap.md): a walk from another library's demo data had 38.6% flight by height alone
and has 1.7% now; CMU trial 01_01's hops keep 17%.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONTACT_HEIGHT", "CONTACT_HEIGHT_SLOW", "CONTACT_SPEED", "WALK_FLIGHT", "foot_contact"]

#: A capture whose feet are both off the floor in more of the frames than this jumps or runs; a walk's
#: double supports leave no flight (measured 1.7–2.3% on a captured walk: contact reading at the seams).
WALK_FLIGHT = 0.05
#: A foot this close to its floor (share of the leg's length; 2.9 cm of CMU's 0.82 m legs) is down.
CONTACT_HEIGHT = 0.035
#: A foot this close to its floor and slower than :data:`CONTACT_SPEED` is down (8.2 cm of 0.82 m).
CONTACT_HEIGHT_SLOW = 0.10
#: Leg lengths per second (0.41 m/s for 0.82 m legs; a walk's swing foot moves at 3–4 m/s).
CONTACT_SPEED = 0.5


def foot_contact(ankle, toe, leg: float, rate_hz: float, frames=None, *, height: float = CONTACT_HEIGHT,
                 slow_height: float = CONTACT_HEIGHT_SLOW, speed: float = CONTACT_SPEED):
    """A foot's height above its floor (leg lengths) and its contact, frame by frame.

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
        consecutive frames around each, the floor level from these frames.  Default: all.

    Returns
    -------
    height : ndarray (T,)
    contact : ndarray (T,) of bool
    """
    ankle, toe = np.asarray(ankle, float), np.asarray(toe, float)
    k = np.arange(len(ankle)) if frames is None else np.asarray(frames, int)
    if len(ankle) > 1:
        v = [np.linalg.norm(np.gradient(p, axis=0), axis=1) for p in (ankle, toe)]
        slow = (np.minimum(v[0], v[1]) * rate_hz / leg < speed)[k]
    else:
        slow = np.ones(len(k), bool)
    low = np.minimum(ankle[k, 2], toe[k, 2])
    h = (low - np.percentile(low, 2.0)) / leg
    return h, (h < height) | ((h < slow_height) & slow)
