"""A motion-capture trial after forward kinematics: :class:`MocapClip`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...errors import DataError
from .roles import ROLES, missing_roles_message

__all__ = ["MocapClip"]


@dataclass
class MocapClip:
    """A motion-capture trial after forward kinematics.

    Attributes
    ----------
    name : str
    source : str
    rate_hz : float
    bones : tuple of str
        Parents before children; ``bones[0]`` is the root.
    parents : tuple of int
    directions : ndarray (B, 3)
        Unit rest direction of each bone in the rest pose's world frame (zero for zero-length bones).
    lengths : ndarray (B,)
    local : ndarray (T, B, 3, 3)
        Rotation of each bone relative to its parent (L).
    rotations : ndarray (T, B, 3, 3)
        World rotation of each bone (R = R_parent · L).
    starts, ends : ndarray (T, B, 3)
        Where each bone starts and ends, in file units.
    unit_m : float or None
        Metres per file unit.
    roles : dict of str to str
        Body parts (:data:`ROLES`: pelvis, chest, head, l_upper_arm, …) → bone name, for retargeting.
    skeleton_map : str
        The name of the skeleton map that gave ``roles``.
    rest_starts : ndarray (B, 3) or None
        Where each bone starts in the rest pose (every local rotation the identity, the root at the
        origin): the skeleton's own geometry, which the person's frame and the map checks read.
    start_frame : int
        The first frame of the file this clip holds (calibration frames dropped before it).
    """

    name: str
    source: str
    rate_hz: float
    bones: tuple
    parents: tuple
    directions: np.ndarray
    lengths: np.ndarray
    local: np.ndarray
    rotations: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    unit_m: float | None = None
    roles: dict = field(default_factory=dict)
    skeleton_map: str = ""
    rest_starts: np.ndarray | None = None
    start_frame: int = 0

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    def __len__(self) -> int:
        return self.n_frames

    @property
    def t(self) -> np.ndarray:
        """Frame times in seconds, from 0."""
        return np.arange(self.n_frames) / self.rate_hz

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.rate_hz

    def index(self, bone: str) -> int:
        try:
            return self.bones.index(bone)
        except ValueError:
            raise DataError(f"{self.name}: no bone {bone!r}; bones are {list(self.bones)}") from None

    def direction(self, bone: str) -> np.ndarray:
        """World direction of a bone, (T, 3): R · direction."""
        i = self.index(bone)
        return self.rotations[:, i] @ self.directions[i]

    def direction_in_parent(self, bone: str, rest_direction=None) -> np.ndarray:
        """The bone's direction in its parent's frame, (T, 3): L · direction."""
        i = self.index(bone)
        d = self.directions[i] if rest_direction is None else np.asarray(rest_direction, float)
        return self.local[:, i] @ d

    def role(self, part: str) -> str:
        """The bone that plays a body part (``"l_thigh"`` → ``"lfemur"``)."""
        if part not in self.roles:
            raise DataError(f"{self.name}: no bone for {part!r}; known parts {sorted(self.roles)}")
        return self.roles[part]

    def frames(self, start: int = 0, stop: int | None = None) -> MocapClip:
        """Frames ``start:stop`` as a new clip."""
        sl = slice(start, stop)
        return MocapClip(self.name, self.source, self.rate_hz, self.bones, self.parents, self.directions,
                         self.lengths, self.local[sl], self.rotations[sl], self.starts[sl], self.ends[sl],
                         self.unit_m, dict(self.roles), self.skeleton_map, self.rest_starts,
                         self.start_frame + range(self.n_frames)[sl].start if self.n_frames else self.start_frame)

    def rest_points(self) -> np.ndarray:
        """Where each bone starts in the rest pose (B, 3): :attr:`rest_starts`, or for a clip made without
        it, each bone starting at its parent's end (the ASF rule)."""
        if self.rest_starts is not None:
            return self.rest_starts
        out = np.zeros((len(self.bones), 3))
        for i, p in enumerate(self.parents):
            if p >= 0:
                out[i] = out[p] + self.lengths[p] * self.directions[p]
        return out

    def missing_roles(self, need=ROLES) -> str | None:
        """None if a bone plays every role in ``need``, else the one-line reason (the missing roles,
        the nearest bone names, ``--skeleton-map``)."""
        missing = [r for r in need if r not in self.roles]
        if not missing:
            return None
        return missing_roles_message(self, missing)

    def __repr__(self):
        return (f"MocapClip({self.name!r}, {self.n_frames} frames at {self.rate_hz:g} Hz, "
                f"{len(self.bones)} bones)")
