"""The balance step's differential-IK problem on ``mink``: its tasks, its limits and one frame's QP
steps (robot layer: MuJoCo, mink).

* **tasks**: the retargeted posture; the person's hand and foot vectors, times the robot's limb
  lengths, in a frame with the world's vertical and the torso's heading; the torso upright; the CoM
  over its reference (:mod:`imitlab.balance.com`); each supporting sole flat and where it landed.
* **limits**: the joint limits; the servos' speed, a lifted leg's slower (``swing_joint_speed``); the
  CoM inside the support polygon (:class:`imitlab.balance.supports.SupportPolygonLimit`); the torso
  at least ``torso_min_height`` high (:class:`HeightLimit`).  A step the QP cannot solve with the
  support polygon is solved without it, and counted.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from ..joints import JOINT_NAMES, SIDES
from .supports import LANDED_M, SupportPolygonLimit

__all__ = ["HeightLimit", "Tasks", "flat", "se3", "SOLVER", "DAMPING"]

#: The QP solver and the damping of every step.
SOLVER, DAMPING = "daqp", 1e-5
#: A swinging ankle stays this far (m) above its standing height.
SWING_CLEARANCE_M = 0.005


def flat(R):
    """The yaw-only rotation nearest R (the sole flat on the floor)."""
    x = R[:, 0].copy()
    x[2] = 0.0
    x /= max(np.linalg.norm(x), 1e-9)
    return np.column_stack([x, [-x[1], x[0], 0.0], [0.0, 0.0, 1.0]])


def se3(R, p):
    return mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R), p)


class HeightLimit(mink.Limit):
    """A body's origin at least ``z_min`` above the floor: −J_z Δq ≤ gain · (z − z_min)."""

    def __init__(self, model, body: str, z_min: float, gain: float = 0.5):
        self.body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        self.z_min = z_min
        self.gain = gain

    def compute_qp_inequalities(self, configuration, dt):
        jac = np.empty((3, configuration.nv))
        mujoco.mj_jacBody(configuration.model, configuration.data, jac, None, self.body)
        z = configuration.data.xpos[self.body][2]
        return mink.Constraint(G=-jac[2:3], h=np.array([self.gain * (z - self.z_min)]))


def _speed_limits(model, vmax, swing_joint_speed):
    """The servo speed for every joint; with one leg lifted (``"l"``, ``"r"``) its joints slower."""
    def leg(n, side):
        return n.startswith(side + "_") and any(p in n for p in ("hip", "knee", "ankle"))

    return {side: mink.VelocityLimit(model, {n: (swing_joint_speed if leg(n, side) else vmax) for n in JOINT_NAMES})
            for side in ("", "l", "r")}


class Tasks:
    """The robot's configuration, its mink tasks and limits, and the QP steps of a frame."""

    def __init__(self, robot, settings):
        m = robot.model
        s = settings
        self.robot, self.settings = robot, s
        self.conf = mink.Configuration(m)
        self.data = self.conf.data
        self.posture = mink.PostureTask(m, cost=s.posture_cost)
        self.com = mink.ComTask(cost=np.array([s.com_cost, s.com_cost, 0.0]))
        self.torso = mink.FrameTask("torso", "body", position_cost=0.0, orientation_cost=s.torso_cost)
        self.hands = {x: mink.FrameTask(f"{x}_hand_tip", "site", position_cost=s.hand_cost, orientation_cost=0.0)
                      for x in SIDES}
        self.feet = {x: mink.FrameTask(f"{x}_sole", "site", position_cost=s.stance_cost, orientation_cost=s.stance_cost)
                     for x in SIDES}
        self.swing = {x: mink.FrameTask(f"{x}_ankle", "body", position_cost=s.foot_cost, orientation_cost=0.0)
                      for x in SIDES}
        self.polygon = SupportPolygonLimit(s.margin)
        self.limits = [mink.ConfigurationLimit(m, gain=0.95), HeightLimit(m, "torso", s.torso_min_height)]
        self.speed = _speed_limits(m, robot.vmax, s.swing_joint_speed)

    def stand(self):
        """Standing straight on both feet, each sole held where it is."""
        self.conf.update(self.robot.qpos(np.zeros(len(JOINT_NAMES))))
        for s in SIDES:
            self.plant(s)

    def plant(self, side):
        """Hold a sole flat on the floor where it is now."""
        sid = self.robot.site[side]["sole"]
        R = self.data.site_xmat[sid].reshape(3, 3)
        p = self.data.site_xpos[sid]
        self.feet[side].set_target(se3(flat(R), np.array([p[0], p[1], 0.0])))

    def sole_down(self, side) -> bool:
        """A sole's highest corner touches the floor (:data:`imitlab.balance.supports.LANDED_M`)."""
        return bool(self.robot.sole_corners(self.data, side)[:, 2].max() < LANDED_M)

    def sole_centre(self, side) -> np.ndarray:
        """Where the CoM rests over a foot: above its ankle joints (the foot body's origin), where the
        weight puts no torque on the compliant ankle servos (the sole's centre is 10 mm outward)."""
        return self.data.xpos[self.robot.body[side]["foot"]][:2].copy()

    def com_xy(self) -> np.ndarray:
        return self.data.subtree_com[1][:2]

    def set_frame(self, q_deg, ref, polygon):
        """One frame's targets: the posture, the CoM reference, the torso upright, the support polygon."""
        self.com.set_target(np.array([ref[0], ref[1], 0.0]))
        self.posture.set_target(self.robot.qpos(q_deg))
        self.torso.set_target(se3(flat(self.data.xmat[self.robot.torso].reshape(3, 3)), np.zeros(3)))
        self.polygon.set_polygon(polygon)

    def _hand_targets(self, hand, Rt):
        """The hands at the person's hand vectors from the robot's shoulders (``hand``: side → (3,))."""
        d, rob = self.data, self.robot
        for s in SIDES:
            sh = d.xpos[rob.body[s]["shoulder"]]
            self.hands[s].set_target(se3(np.eye(3), sh + Rt @ (rob.arm_len[s] * hand[s])))
        return [self.hands[s] for s in SIDES]

    def _swing_target(self, s, state, foot, Rt, h):
        """A lifted foot's target: the person's foot vector from the hip, at most ``swing_speed`` from
        where it is; a landing foot straight down, flat, slowing to touch the floor softly."""
        d, rob, st = self.data, self.robot, self.settings
        ank = d.xpos[rob.body[s]["ankle"]]
        task = self.swing[s]
        if state == "swing" and foot is not None:
            p = d.xpos[rob.body[s]["hip"]] + Rt @ (rob.leg_len[s] * foot[s])
            p[2] = max(p[2], rob.ankle_over_sole + SWING_CLEARANCE_M)
            step = p - ank  # the foot moves at most swing_speed: no jerk on the support
            n = float(np.linalg.norm(step))
            if n > st.swing_speed * h:
                p = ank + step * (st.swing_speed * h / n)
            task.set_orientation_cost(0.0)
            task.set_target(se3(np.eye(3), p))
        else:
            above = ank[2] - rob.ankle_over_sole
            p = np.array([ank[0], ank[1], ank[2] - min(0.25 * h, 0.25 * above + 0.0002)])
            task.set_orientation_cost(st.foot_cost * 0.1)
            task.set_target(se3(flat(d.xmat[rob.body[s]["ankle"]].reshape(3, 3)), p))
        return task

    def solve(self, state, hand=None, foot=None, dt=0.02) -> int:
        """The QP steps of one frame (``iterations`` of ``dt / iterations``), the configuration
        integrated; ``state``: side → stance/swing/landing; ``hand``, ``foot``: the person's vectors at
        this frame (side → (3,)), or None.  Returns how many steps were solved without the support
        polygon."""
        st = self.settings
        h = dt / st.iterations
        fallbacks = 0
        for _ in range(st.iterations):
            stance = [s for s in SIDES if state[s] == "stance"]
            tasks = [self.posture, self.com, self.torso] + [self.feet[s] for s in stance]
            Rt = flat(self.data.xmat[self.robot.torso].reshape(3, 3))
            if hand is not None:
                tasks += self._hand_targets(hand, Rt)
            tasks += [self._swing_target(s, state[s], foot, Rt, h) for s in SIDES if state[s] != "stance"]
            lifted = [s for s in SIDES if state[s] != "stance"]
            lim = self.limits + [self.speed[lifted[0] if len(lifted) == 1 else ""]]
            try:
                v = mink.solve_ik(self.conf, tasks, h, SOLVER, damping=DAMPING, limits=lim + [self.polygon])
            except mink.NoSolutionFound:
                fallbacks += 1
                v = mink.solve_ik(self.conf, tasks, h, SOLVER, damping=DAMPING, limits=lim)
            self.conf.integrate_inplace(v, h)
        return fallbacks
