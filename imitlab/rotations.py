"""Small rotation and vector helpers shared by the readers, retargeting and the person's frame (numpy)."""

from __future__ import annotations

import numpy as np

__all__ = ["axis_rotation", "unit", "angle_between", "wrap"]


def axis_rotation(axis: str, angle_rad) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about the x, y or z axis by ``angle_rad`` (any shape)."""
    a = np.asarray(angle_rad, float)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(a.shape + (3, 3))
    i = "xyz".index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    m[..., i, i] = 1
    m[..., j, j] = c
    m[..., k, k] = c
    m[..., j, k] = -s
    m[..., k, j] = s
    return m


def unit(v):
    """Vectors (..., 3) scaled to length 1 (a zero vector stays zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def angle_between(a, b):
    """Angle between unit vectors, radians, accurate near 0 and π."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def wrap(x):
    """Angles (radians) into [−π, π)."""
    return (x + np.pi) % (2 * np.pi) - np.pi
