"""Rotations from Euler angles and forward kinematics over a tree of bones (numpy only)."""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...rotations import axis_rotation
from .reading import err

__all__ = ["euler_matrices", "forward_kinematics"]


def euler_matrices(axes: str, angles, *, intrinsic: bool, degrees: bool = True) -> np.ndarray:
    """Rotation matrices from Euler angles, (..., 3, 3); the same as
    ``scipy.spatial.transform.Rotation.from_euler`` (``axes`` upper case for intrinsic, lower case
    for extrinsic), without its per-call overhead.

    Intrinsic "ZYX" (about z, then the new y, then the new x) is Rz · Ry · Rx; extrinsic "xyz"
    (about x, then the fixed y, then the fixed z) is also Rz · Ry · Rx.
    """
    a = np.asarray(angles, dtype=float)
    if a.shape[-1] != len(axes):
        raise ConfigError(f"{len(axes)} axes {axes!r} need as many angles, got shape {a.shape}")
    if degrees:
        a = np.radians(a)
    out = None
    seq = range(len(axes)) if intrinsic else range(len(axes) - 1, -1, -1)
    for k in seq:
        m = axis_rotation(axes[k].lower(), a[..., k])
        out = m if out is None else out @ m
    return out


def extrinsic(order: str, angles, degrees: bool, source, line) -> np.ndarray:
    """An ASF rotation: Euler angles taken extrinsic in ``order`` (a permutation of XYZ)."""
    order = order.strip()
    if sorted(order.upper()) != ["X", "Y", "Z"]:
        raise err(f"rotation order {order!r} must be a permutation of XYZ", source, line)
    return euler_matrices(order.lower(), angles, intrinsic=False, degrees=degrees)


def forward_kinematics(local, parents, directions, lengths, root_pos, offsets=None, translations=None):
    """World rotations and bone ends by forward kinematics.

    ASF (``offsets`` None): a bone starts at its parent's end and ends at start + length · R · d.
    BVH: a joint starts at parent start + R_parent · offset (+ its own position channels,
    ``translations`` (T, B, 3)) and ends at start + length · R · d."""
    T, B = local.shape[:2]
    R = np.empty_like(local)
    starts = np.empty((T, B, 3))
    ends = np.empty((T, B, 3))
    for i in range(B):
        p = parents[i]
        if p < 0:
            R[:, i] = local[:, i]
            starts[:, i] = root_pos
        else:
            R[:, i] = R[:, p] @ local[:, i]
            starts[:, i] = ends[:, p] if offsets is None else starts[:, p] + R[:, p] @ offsets[i]
            if translations is not None:
                starts[:, i] += translations[:, i]
        ends[:, i] = starts[:, i] + lengths[i] * (R[:, i] @ directions[i])
    return R, starts, ends
