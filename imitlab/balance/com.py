"""The centre of mass's path: over the supporting foot, or the middle of both, moving between goals on
a cosine profile (pure numpy).

Before the person lifts a foot (within ``preview_s``) the goal is the other foot; on one foot it is that
foot; else the middle of the supporting feet.  A new goal (more than :data:`GOAL_MOVE_M` away) starts a
move from the current reference, lasting as long as a cosine profile with the peak acceleration
``com_accel`` needs: a weight shift of the robot's 46 mm between ankles takes 0.53 s at 0.8 m/s².
"""

from __future__ import annotations

import math

import numpy as np

from ..joints import SIDES, other_side

__all__ = ["ComPath", "GOAL_MOVE_M"]

#: A goal this far (m) from the current move's end starts a new move.
GOAL_MOVE_M = 0.003


class ComPath:
    """The CoM's reference on the floor, frame by frame.

    Parameters
    ----------
    want : dict side → (T,) bool
        The planned supports (:func:`imitlab.balance.supports.plan_supports`).
    dt : float
        The frame time (s).
    settings : BalanceSettings
        ``preview_s``, ``com_accel`` and ``periodic`` (a cycle: the preview wraps round).
    """

    def __init__(self, want, dt, settings):
        self.want, self.dt = want, dt
        self.T = len(want[SIDES[0]])
        self.accel, self.periodic = settings.com_accel, settings.periodic
        self.n_preview = max(1, int(round(settings.preview_s / dt)))
        self.move = None  # (start, goal, first frame, duration)
        self.ref = None

    def settled(self, k) -> bool:
        """The current move has reached its goal by frame ``k``."""
        m = self.move
        return m is not None and (k - m[2]) % self.T * self.dt >= m[3] - 1e-9

    def goal(self, k, stance, centre) -> np.ndarray:
        """Where the CoM should rest at frame ``k``: ``centre(side)`` of the foot to stand on."""
        if len(stance) == 1:
            return centre(stance[0])
        for j in range(k, k + self.n_preview):
            up = [s for s in SIDES if not self.want[s][j % self.T if self.periodic else min(j, self.T - 1)]]
            if len(up) == 1:
                return centre(other_side(up[0]))
        return np.mean([centre(s) for s in stance], axis=0)

    def reference(self, k, goal, com_xy) -> np.ndarray:
        """The reference at frame ``k`` towards ``goal``; ``com_xy`` starts the first move."""
        if self.move is None or np.linalg.norm(goal - self.move[1]) > GOAL_MOVE_M:
            start = com_xy.copy() if self.move is None else self.ref
            dur = max(self.dt, math.sqrt(0.5 * math.pi ** 2 * float(np.linalg.norm(goal - start)) / self.accel))
            self.move = (start, goal.copy(), k, dur)
        start, end, k0, dur = self.move
        a = min(1.0, ((k - k0) % self.T + 1) * self.dt / dur)
        self.ref = start + (end - start) * 0.5 * (1 - math.cos(math.pi * a))
        return self.ref
