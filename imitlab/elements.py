"""Motion elements: quantised joint angles (paper §II-B, eq. 1; §III-A eq. 7; §III-C eq. 11).

A joint's range of motion [θ_min, θ_max] is divided into N_q evenly spaced *motion element*
angles (eq. 1).  A trajectory becomes a *motion element vector* O by taking, at every frame, the
nearest element (eq. 7); the same nearest-element rule gives the quantised angle vector D of a
generated trajectory (eq. 11).

Eq. 1 as printed, θ_u_i = θ_min + (θ_max − θ_min)·i/(N_q − 1) for i = 1…N_q, overshoots θ_max at
i = N_q; imitlab counts i = 0…N_q − 1 so that the first element is θ_min and the last θ_max
exactly.  Symbols are returned 0-based (u_1 is symbol 0).
"""

from __future__ import annotations

import numpy as np

from .config import validated
from .joints import JOINT_LIMITS_DEG

__all__ = ["element_angles", "quantise", "quantised_angles", "MotionElements"]


def element_angles(theta_min: float, theta_max: float, n_levels: int) -> np.ndarray:
    """The motion element angles D = {θ_u_1, …, θ_u_Nq} of eq. 1, in degrees.

    Parameters
    ----------
    theta_min, theta_max : float
        The joint's range of motion, degrees, ``theta_min < theta_max``.
    n_levels : int
        N_q >= 2.

    Returns
    -------
    ndarray, shape (n_levels,)
        ``theta_min`` first and ``theta_max`` last, evenly spaced.
    """
    n_levels = validated(n_levels=n_levels).n_levels  # the config's rule and message
    if not (np.isfinite(theta_min) and np.isfinite(theta_max)) or not theta_min < theta_max:
        raise ValueError(f"need a finite range theta_min < theta_max, got [{theta_min}, {theta_max}]")
    i = np.arange(int(n_levels))
    out = theta_min + (theta_max - theta_min) * i / (n_levels - 1)
    out[-1] = theta_max
    return out


def quantise(angles, theta_min, theta_max, n_levels: int) -> np.ndarray:
    """Eq. 7: the index of the nearest motion element for each angle.

    Angles outside the range map to the end elements.  Ties (an angle exactly half-way) go to the
    lower element.  Broadcasts: ``angles`` of shape (T, J) with per-joint ``theta_min``/``max`` of
    shape (J,).

    Returns
    -------
    ndarray of int
        Symbols 0 … n_levels − 1, same shape as ``angles``.
    """
    a = np.asarray(angles, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError("cannot quantise NaN or infinite angles")
    lo = np.asarray(theta_min, dtype=float)
    hi = np.asarray(theta_max, dtype=float)
    step = (hi - lo) / (n_levels - 1)
    x = (a - lo) / step
    idx = np.ceil(x - 0.5)  # nearest; exact half-way rounds down
    return np.clip(idx, 0, n_levels - 1).astype(np.int64)


def quantised_angles(angles, theta_min, theta_max, n_levels: int) -> np.ndarray:
    """Eq. 11: the nearest element *angle* for each angle (D_recog)."""
    lo = np.asarray(theta_min, dtype=float)
    hi = np.asarray(theta_max, dtype=float)
    k = quantise(angles, lo, hi, n_levels)
    return lo + (hi - lo) * k / (n_levels - 1)


class MotionElements:
    """Motion elements of every joint: N_q levels over each joint's range of motion.

    Parameters
    ----------
    n_levels : int
        N_q, the number of quantisation levels (paper: 10).
    limits : dict of str to (float, float), optional
        ``{joint: (θ_min, θ_max)}`` in degrees; default the model's joint limits
        (:data:`imitlab.JOINT_LIMITS_DEG`).  Joints not listed use the default.
    """

    def __init__(self, n_levels: int = 10, limits: dict | None = None):
        element_angles(0.0, 1.0, n_levels)  # validates n_levels
        self.n_levels = int(n_levels)
        self.limits = dict(JOINT_LIMITS_DEG)
        for name, (lo, hi) in (limits or {}).items():
            if name not in JOINT_LIMITS_DEG:
                raise KeyError(f"unknown joint {name!r} in limits")
            element_angles(lo, hi, n_levels)
            self.limits[name] = (float(lo), float(hi))

    def angles(self, joint: str) -> np.ndarray:
        """The element angles of one joint (eq. 1); made once per joint (read-only)."""
        cache = self.__dict__.setdefault("_angles", {})
        if joint not in cache:
            lo, hi = self.limits[joint]
            cache[joint] = element_angles(lo, hi, self.n_levels)
            cache[joint].flags.writeable = False
        return cache[joint]

    def _bounds(self, joints):
        lo = np.array([self.limits[j][0] for j in joints])
        hi = np.array([self.limits[j][1] for j in joints])
        return lo, hi

    def quantise(self, q, joints) -> np.ndarray:
        """Eq. 7 for a (T, J) array whose columns are ``joints``; returns int symbols (T, J)."""
        lo, hi = self._bounds(joints)
        return quantise(q, lo, hi, self.n_levels)

    def quantised_angles(self, q, joints) -> np.ndarray:
        """Eq. 11 for a (T, J) array: nearest element angles."""
        lo, hi = self._bounds(joints)
        return quantised_angles(q, lo, hi, self.n_levels)
