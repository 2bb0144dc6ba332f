"""What the balance step follows of a person: hand and foot vectors and foot contacts (numpy only).

:func:`person_from_clip` reads them from a motion-capture clip at the capture times of a motion's
frames, in a frame with the world's vertical and the pelvis's heading (:mod:`imitlab.bodyframe`), the
limbs divided by the person's own limb lengths (so any unit and any build read alike), the contacts
from :func:`imitlab.contacts.foot_contact`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..joints import SIDES

__all__ = ["Person", "person_from_clip", "rhythmic_clip_times"]


@dataclass
class Person:
    """What the balance step follows of a person, one row per motion frame (robot axes, metres).

    Attributes
    ----------
    hand, foot : dict side → ndarray (T, 3)
        Wrist − shoulder and ankle − hip, in the heading frame (x forward, y left, z up), divided by
        the person's arm and leg length (unit-free: multiply by the robot's).
    foot_height : dict side → ndarray (T,)
        The foot's lowest point (ankle or toe) above its floor level in the motion, in leg lengths.
    contact : dict side → ndarray (T,) of bool
        The person's foot on the ground (:func:`imitlab.contacts.foot_contact`).
    t_clip : ndarray (T,)
        The capture time of each frame.
    """

    hand: dict
    foot: dict
    foot_height: dict
    contact: dict
    t_clip: np.ndarray
    info: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.t_clip)

    @property
    def flight(self) -> np.ndarray:
        """Frames with both of the person's feet off the ground."""
        return ~(self.contact["l"] | self.contact["r"])


def heading_frames(forward):
    """Yaw-only frames (T, 3, 3) from the pelvis's facing (T, 3) in robot axes (z up)."""
    fwd = np.array(forward, float)
    fwd[:, 2] = 0.0
    n = np.linalg.norm(fwd, axis=1, keepdims=True)
    fwd = fwd / np.where(n > 1e-9, n, 1.0)
    H = np.zeros((len(fwd), 3, 3))
    H[:, :, 0] = fwd
    H[:, :, 1] = np.stack([-fwd[:, 1], fwd[:, 0], np.zeros(len(fwd))], axis=1)
    H[:, 2, 2] = 1.0
    return H


def person_from_clip(clip, t_clip, *, frame=None, contact_height: float | None = None) -> Person:
    """The person's hand and foot vectors and foot contacts at capture times ``t_clip``.

    Parameters
    ----------
    clip : imitlab.io.mocap.MocapClip
        With ``roles`` for pelvis and each limb's bones.
    t_clip : array_like (T,)
        The capture time of each motion frame (a rhythmic cut: ``info["t_clip"]``).
    frame : imitlab.bodyframe.PersonFrame, optional
        The person's frame (default: found from the clip, :func:`imitlab.bodyframe.person_frame`):
        positions are read in its world frame (the vertical up), the heading is the pelvis's facing.
    contact_height : float, optional
        A foot is on the ground within this share of the leg's length of its floor level, or within
        :data:`imitlab.contacts.CONTACT_HEIGHT_SLOW` and slow (:func:`imitlab.contacts.foot_contact`).
    """
    from ..bodyframe import person_frame
    from ..contacts import CONTACT_HEIGHT, foot_contact

    fr = frame or person_frame(clip)
    W, f_rest = fr.world, fr.rest[0]
    contact_height = CONTACT_HEIGHT if contact_height is None else contact_height
    unit = clip.unit_m or 1.0
    k = np.clip(np.round(np.asarray(t_clip, float) * clip.rate_hz).astype(int), 0, clip.n_frames - 1)
    r = clip.roles

    def at(part, end, frames=k):
        i = clip.index(r[part])
        return (clip.ends if end else clip.starts)[frames, i] @ W.T * unit

    H = heading_frames(np.einsum("ij,tjk,k->ti", W, clip.rotations[k, clip.index(r["pelvis"])], f_rest))

    def local(v):
        return np.einsum("tji,tj->ti", H, v)

    hand, foot, height, contact = {}, {}, {}, {}
    every = slice(None)
    for s in SIDES:
        arm = sum(clip.lengths[clip.index(r[f"{s}_{p}"])] for p in ("upper_arm", "forearm")) * unit
        leg = sum(clip.lengths[clip.index(r[f"{s}_{p}"])] for p in ("thigh", "shank")) * unit
        hand[s] = local(at(f"{s}_forearm", True) - at(f"{s}_upper_arm", False)) / arm
        foot[s] = local(at(f"{s}_shank", True) - at(f"{s}_thigh", False)) / leg
        height[s], contact[s] = foot_contact(at(f"{s}_shank", True, every), at(f"{s}_foot", True, every), leg,
                                             clip.rate_hz, k, height=contact_height)
    return Person(hand, foot, height, contact, np.asarray(t_clip, float),
                  {"contact_height": contact_height, "frame": fr.to_dict()})


def rhythmic_clip_times(info, n_frames: int) -> np.ndarray:
    """The capture time of each frame of a rhythmic cut (:func:`imitlab.cycles.rhythmic_motion`'s info)."""
    L = info["t1"] - info["t0"]
    return info["t0"] + ((np.arange(n_frames) + info["phase_shift_frames"]) % n_frames) * L / n_frames
