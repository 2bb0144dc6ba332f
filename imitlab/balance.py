"""The balance step: a retargeted motion the robot can perform standing (robot layer: MuJoCo, mink).

:func:`imitlab.retarget.retarget` copies the directions of a person's limbs.  A person squats by
bending the waist and pushing the hips back, jogs with flight phases and lifts a knee after shifting
their weight; a robot that copies the angles alone falls over (0 of the 8 shared exercises stood).
:func:`balance` turns the retargeted angles into angles the KHR-2HV can perform on the floor, frame
by frame, by differential inverse kinematics on ``mink`` (a QP per step, solved by DAQP), with the
robot's floating base free:

* **posture** — follow the retargeted joint angles (the motion the imitator sees);
* **hands and feet** — the person's hand (wrist − shoulder) and foot (ankle − hip) vectors, scaled
  by the robot's limb length over the person's, in a frame with the world's vertical and the
  pelvis' heading (:class:`Person`);
* **support** — a foot that the person has on the ground stays flat and still where it landed
  (a high-weight pose task on its sole); the robot's feet never both leave the floor (it cannot jump:
  position servos, 1.6 kg): through the person's flight phases the last support is kept;
* **centre of mass** — over the support polygon of the feet on the ground, shrunk by a margin
  (:class:`SupportPolygonLimit`, a linear inequality on the CoM Jacobian); before the person lifts a
  foot the CoM is pulled over the other one, and the foot lifts only once the CoM is there (the
  delay is reported);
* **limits** — the joint limits and the servos' 7.48 rad/s (``mink.ConfigurationLimit``,
  ``mink.VelocityLimit``).

What the robot cannot do is reported, not hidden: flight frames, delayed lifts, feet kept down.
:func:`metrics` measures a performance (end-effector error, foot skating, clipping, tilt, CoM
margin).  Degrees in and out (radians inside MuJoCo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np

from .joints import JOINT_NAMES, limit_arrays
from .robot import from_mujoco, hinge_qpos_adr, load_model, to_mujoco

__all__ = ["Person", "person_from_clip", "rhythmic_clip_times", "Balanced", "balance", "balance_and_perform",
           "metrics", "support_track", "support_polygon", "polygon_margin", "SupportPolygonLimit", "HeightLimit",
           "Robot", "LIMB_SITES", "RUNGS", "pose_geometry"]

_SIDES = ("l", "r")
#: The robot's points that stand for the person's: (site or body, kind).
LIMB_SITES = {"hand": "{s}_hand_tip", "shoulder": "{s}_upper_arm", "hip": "{s}_thigh", "ankle": "{s}_ankle",
              "foot": "{s}_foot", "sole": "{s}_sole"}


# -- the person ------------------------------------------------------------------------------------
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
        The person's foot on the ground (lower than ``contact_height`` above that level).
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


def _heading(forward):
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
    from .bodyframe import person_frame
    from .contacts import CONTACT_HEIGHT, foot_contact

    fr = frame or person_frame(clip)
    W, f_rest = fr.world, fr.rest[0]
    contact_height = CONTACT_HEIGHT if contact_height is None else contact_height
    unit = clip.unit_m or 1.0
    k = np.clip(np.round(np.asarray(t_clip, float) * clip.rate_hz).astype(int), 0, clip.n_frames - 1)
    r = clip.roles

    def at(part, end, frames=k):
        i = clip.index(r[part])
        return (clip.ends if end else clip.starts)[frames, i] @ W.T * unit

    H = _heading(np.einsum("ij,tjk,k->ti", W, clip.rotations[k, clip.index(r["pelvis"])], f_rest))

    def local(v):
        return np.einsum("tji,tj->ti", H, v)

    hand, foot, height, contact = {}, {}, {}, {}
    every = slice(None)
    for s in _SIDES:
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


# -- the robot -------------------------------------------------------------------------------------
class Robot:
    """The KHR-2HV for kinematics: its model, the ids of the points the balance step uses, the soles."""

    def __init__(self, model=None):
        self.model = model or load_model(scene=False)
        m = self.model
        self.adr = hinge_qpos_adr(m)
        self.dof = np.array([m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in JOINT_NAMES])
        self.site = {s: {k: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, v.format(s=s))
                         for k, v in LIMB_SITES.items() if k in ("hand", "sole")} for s in _SIDES}
        self.body = {s: {k: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, v.format(s=s))
                         for k, v in LIMB_SITES.items() if k in ("shoulder", "hip", "ankle", "foot")} for s in _SIDES}
        self.sole_geom = {s: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{s}_sole_col") for s in _SIDES}
        self.torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.data = mujoco.MjData(m)
        self.lo, self.hi = limit_arrays(JOINT_NAMES)
        self.vmax = float(m.numeric("servo_max_velocity").data[0])
        # the limb lengths at the zero pose, from the model (hand tip site, body origins)
        d = self.data
        d.qpos[:] = 0
        d.qpos[3] = 1.0
        mujoco.mj_kinematics(m, d)
        self.arm_len = {s: float(np.linalg.norm(d.site_xpos[self.site[s]["hand"]] - d.xpos[self.body[s]["shoulder"]]))
                        for s in _SIDES}
        self.leg_len = {s: float(np.linalg.norm(d.xpos[self.body[s]["ankle"]] - d.xpos[self.body[s]["hip"]]))
                        for s in _SIDES}
        self.sole_height = float(d.xpos[self.torso][2] - d.site_xpos[self.site["l"]["sole"]][2])
        self.ankle_over_sole = float(d.xpos[self.body["l"]["ankle"]][2] - d.site_xpos[self.site["l"]["sole"]][2])

    def _subtrees(self):
        if not hasattr(self, "_sub"):
            m = self.model
            child = [m.jnt_bodyid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in JOINT_NAMES]
            inside = np.zeros((len(JOINT_NAMES), m.nbody), bool)
            for j, c in enumerate(child):
                for b in range(m.nbody):
                    x = b
                    while x > 0 and x != c:
                        x = m.body_parentid[x]
                    inside[j, b] = x == c
            self._sub = inside.astype(float)
            self._kp = m.actuator_gainprm[:, 0].copy()
            self._jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
            self._leg = [any(x in n for x in ("hip", "knee", "ankle")) for n in JOINT_NAMES]
            self._roll = [j for j, n in enumerate(JOINT_NAMES) if n.endswith(("hip_roll", "ankle_roll"))]
        return self._sub

    def sag_deg(self, data, share) -> np.ndarray:
        """How far each servo sags under the weight it holds, degrees (17,), in a pose with
        ``share`` (side → fraction of the weight on that foot): q_reached ≈ q_command − sag.

        A position servo holds torque τ = kp (q_command − q).  A joint whose far side hangs free holds
        that side's weight, τ = −a · ((c − p) × M g) with M, c the far side's mass and centre; a joint
        of a supporting leg holds the rest of the robot above it instead, in the share of the weight
        that leg carries (on both feet the pitches only: the rolls close a loop through the floor)."""
        inside = self._subtrees()
        m = self.model
        g = np.array([0.0, 0.0, -9.81])
        mx = m.body_mass[:, None] * data.xipos  # (nbody, 3)
        ms = inside @ m.body_mass  # (17,) mass beyond each joint
        cs = inside @ mx
        m_all, c_all = float(m.body_mass[1:].sum()), mx[1:].sum(axis=0)
        a, p = data.xaxis[self._jid], data.xanchor[self._jid]
        tau_child = np.einsum("ij,ij->i", a, np.cross(cs - ms[:, None] * p, g))
        tau_rest = np.einsum("ij,ij->i", a, np.cross((c_all - cs) - (m_all - ms)[:, None] * p, g))
        f = np.array([share.get(n[0], 0.0) if self._leg[j] else 0.0 for j, n in enumerate(JOINT_NAMES)])
        sag = np.degrees(((1.0 - f) * -tau_child + f * tau_rest) / self._kp)
        if min(share.get("l", 0.0), share.get("r", 0.0)) > 0:
            # on both feet the legs' rolls close a loop: the floor, not their servos, takes the side load
            sag[self._roll] = 0.0
        return sag

    def qpos(self, q_deg, base=None):
        """A qpos from 17 angles (degrees) and a base (x, y, z, qw, qx, qy, qz)."""
        qp = np.zeros(self.model.nq)
        qp[:7] = [0, 0, self.sole_height, 1, 0, 0, 0] if base is None else base
        qp[self.adr] = to_mujoco(q_deg)
        return qp

    def sole_corners(self, data, side):
        """The four bottom corners of a sole's collision box, world frame (4, 3)."""
        g = self.sole_geom[side]
        sx, sy, sz = self.model.geom_size[g]
        R = data.geom_xmat[g].reshape(3, 3)
        c = data.geom_xpos[g]
        loc = np.array([[sx, sy, -sz], [sx, -sy, -sz], [-sx, -sy, -sz], [-sx, sy, -sz]])
        return c + loc @ R.T


# -- the support polygon ---------------------------------------------------------------------------
def support_polygon(points) -> np.ndarray:
    """The convex hull (counter-clockwise, (n, 2)) of points (k, 2 or 3) on the floor."""
    p = np.unique(np.round(np.asarray(points, float)[:, :2], 12), axis=0)
    if len(p) < 3:
        return p
    p = p[np.lexsort((p[:, 1], p[:, 0]))]

    def half(pts):
        h = []
        for q in pts:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (q[1] - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (q[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(q)
        return h

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _edges(poly):
    """Outward unit normals N (n, 2) and offsets d (n,): inside ⇔ N x ≤ d."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.sum(n * a, axis=1)


def polygon_margin(point, poly) -> float:
    """Signed distance from a point (x, y) to the polygon's boundary: > 0 inside, < 0 outside (m)."""
    N, d = _edges(np.asarray(poly, float))
    x = np.asarray(point, float)[:2]
    inside = d - N @ x
    if np.all(inside >= 0):
        return float(inside.min())
    # outside: the distance to the nearest edge segment
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    s = np.clip(np.sum((x - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    return -float(np.min(np.linalg.norm(a + s[:, None] * ab - x, axis=1)))


class SupportPolygonLimit(mink.Limit):
    """The centre of mass over a support polygon, shrunk by ``margin``: N (c + J_c Δq)_xy ≤ d − margin.

    Where the CoM is outside already, the bound asks it to come back by ``gain`` of the distance per
    step (a mink limit in the manner of ``ConfigurationLimit``).
    """

    def __init__(self, margin: float = 0.004, gain: float = 0.5):
        self.margin = margin
        self.gain = gain
        self.N = None
        self.d = None

    def set_polygon(self, poly):
        N, d = _edges(np.asarray(poly, float))
        self.N, self.d = N, d - self.margin

    def compute_qp_inequalities(self, configuration, dt):
        if self.N is None:
            return mink.Constraint()
        jac = np.empty((3, configuration.nv))
        mujoco.mj_jacSubtreeCom(configuration.model, configuration.data, jac, 1)
        c = configuration.data.subtree_com[1][:2]
        G = self.N @ jac[:2]
        h = self.gain * (self.d - self.N @ c)
        return mink.Constraint(G=G, h=h)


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


def _runs(mask):
    """(start, stop) of the runs of True in a boolean array."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    e = np.flatnonzero(np.diff(m.astype(int)))
    return list(zip(e[::2], e[1::2], strict=True))


def _plan_contacts(contacts, T, dt, min_single_s):
    """The supports the robot plans for, from the person's.

    The robot cannot jump or run: through a flight phase (both of the person's feet up) both of its
    feet stay down, and so does a foot whose lift begins or ends in flight (the steps of a jog, the
    uneven landings of a jumping jack: no time to move the weight across).  Single supports shorter
    than ``min_single_s`` become double too.  Returns the plan and the share of flight frames."""
    c = {s: np.asarray(contacts[s], bool) for s in _SIDES}
    flight = ~(c["l"] | c["r"])
    want = {s: np.ones(T, bool) for s in _SIDES}
    n_min = int(round(min_single_s / dt))
    for s in _SIDES:
        for a, b in _runs(~c[s]):
            near_flight = flight[a:b].any() or (a > 0 and flight[a - 1]) or (b < T and flight[b])
            if not near_flight and b - a >= n_min:
                want[s][a:b] = False
    return want, float(flight.mean())


# -- the step --------------------------------------------------------------------------------------
@dataclass
class Balanced:
    """A balanced motion: the angles to perform and what the balance step did.

    Attributes
    ----------
    q : ndarray (T, 17)
        Joint angles, degrees, within the limits and the servo speed.
    base : ndarray (T, 7)
        The floating base the kinematics put the robot at (x, y, z, qw, qx, qy, qz).
    contact : dict side → ndarray (T,) of bool
        The robot's supporting feet.
    com_margin_mm : ndarray (T,)
        The kinematic CoM's distance inside the support polygon.
    report : dict
        See :func:`balance`.
    """

    q: np.ndarray
    base: np.ndarray
    contact: dict
    com_margin_mm: np.ndarray
    report: dict


def _flat(R):
    """The yaw-only rotation nearest R (the sole flat on the floor)."""
    x = R[:, 0].copy()
    x[2] = 0.0
    x /= max(np.linalg.norm(x), 1e-9)
    return np.column_stack([x, [-x[1], x[0], 0.0], [0.0, 0.0, 1.0]])


def _se3(R, p):
    return mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R), p)


def balance(t, q_deg, person: Person | None = None, *, robot: Robot | None = None, contacts=None,
            iterations: int = 1, posture_cost: float = 1.0, hand_cost: float = 2.0, foot_cost: float = 20.0,
            stance_cost: float = 400.0, com_cost: float = 100.0, torso_cost: float = 40.0, margin: float = 0.006,
            lift_margin: float = 0.012, preview_s: float = 0.6, min_single_s: float = 0.15, com_accel: float = 0.8,
            torso_min_height: float = 0.165, warmup_s: float = 1.0, periodic: bool = True, swing_speed: float = 0.2,
            swing_joint_speed: float = 1.5, compensate_sag: bool = True, keep_feet_down: bool = False) -> Balanced:
    """Make a motion performable standing: posture, hands and feet, CoM over the support, limits.

    A periodic motion (a rhythmic cut): the robot starts standing straight on both feet
    ``warmup_s`` before the end of the cycle, steps through to the end (not recorded), then through
    the whole cycle, so the first frame continues from the last.  Otherwise (``periodic=False``) it
    steps from standing into the first frame for ``warmup_s``.

    Parameters
    ----------
    t : array_like (T,)
        Frame times, s (uniform).
    q_deg : array_like (T, 17)
        The retargeted (or imitative) joint angles, degrees.
    person : Person, optional
        The person's hand and foot vectors and foot contacts per frame; without it the feet stay
        down and only the posture, the torso and the CoM are followed.
    contacts : dict side → (T,) bool, optional
        The supports to plan for (default the person's).
    iterations : int
        QP steps per frame (each within its share of the servo speed).
    posture_cost, hand_cost, foot_cost, stance_cost, com_cost, torso_cost : float
        Task weights (posture per radian; hands, swinging feet, supporting feet and CoM per metre;
        the torso upright per radian).
    margin : float
        The CoM stays this far inside the support polygon (m).
    lift_margin : float
        A foot lifts only when the CoM is this far inside the other sole, at rest (m).
    preview_s : float
        How far ahead a coming single support sends the CoM over its foot.
    min_single_s : float
        Shorter single supports of the person (an uneven landing) are planned as double.
    com_accel : float
        Peak acceleration of the CoM's reference as it moves between feet (m/s²): a weight shift
        of the robot's 46 mm between ankles takes 0.53 s at 0.8 m/s².
    swing_joint_speed : float
        The speed limit of a lifted leg's joints (rad/s, below the servo's 7.48): a lift that
        waited for the CoM does not catch up with a jerk that would tip the robot.
    compensate_sag : bool
        Add to each commanded angle the sag of its position servo under the weight it holds
        (:meth:`Robot.sag_deg`), so that the robot reaches the planned angles.
    swing_speed : float
        The fastest a lifted foot follows the person's (m/s).
    torso_min_height : float
        The torso's origin stays this high (m); the physics check counts a robot below 0.15 m fallen.
    keep_feet_down : bool
        Both feet stay on the ground throughout.

    Returns
    -------
    Balanced
        ``report``: ``flight_share`` (frames the person has both feet up), ``kept_down_share``
        (per side: frames the person's foot is up and the robot's down), ``lifts`` and
        ``lift_delay_s`` (per side: the robot's lifts, and their mean wait for the CoM),
        ``lift_frames`` (side and frame of each lift, in order),
        ``min_com_margin_mm``, ``qp_fallbacks`` (steps solved without the support polygon).
    """
    rob = robot or Robot()
    m = rob.model
    t = np.asarray(t, float)
    q_in = np.clip(np.asarray(q_deg, float), rob.lo, rob.hi)
    T = len(t)
    dt = float(np.median(np.diff(t))) if T > 1 else 0.02
    if person is not None and len(person) != T:
        raise ValueError(f"the person has {len(person)} frames, the motion {T}")
    if contacts is None:
        contacts = person.contact if person is not None else {s: np.ones(T, bool) for s in _SIDES}
    want, flight_share = _plan_contacts(contacts, T, dt, min_single_s)
    from .contacts import WALK_FLIGHT

    # a person who jumps or runs steps at a cadence the robot cannot shift its weight in: feet down
    if keep_feet_down or person is None or flight_share > WALK_FLIGHT:
        want = {s: np.ones(T, bool) for s in _SIDES}

    conf = mink.Configuration(m)
    d = conf.data
    posture = mink.PostureTask(m, cost=posture_cost)
    com = mink.ComTask(cost=np.array([com_cost, com_cost, 0.0]))
    torso = mink.FrameTask("torso", "body", position_cost=0.0, orientation_cost=torso_cost)
    hands = {s: mink.FrameTask(f"{s}_hand_tip", "site", position_cost=hand_cost, orientation_cost=0.0)
             for s in _SIDES}
    feet = {s: mink.FrameTask(f"{s}_sole", "site", position_cost=stance_cost, orientation_cost=stance_cost)
            for s in _SIDES}
    swing = {s: mink.FrameTask(f"{s}_ankle", "body", position_cost=foot_cost, orientation_cost=0.0)
             for s in _SIDES}
    poly_limit = SupportPolygonLimit(margin)
    limits = [mink.ConfigurationLimit(m, gain=0.95), HeightLimit(m, "torso", torso_min_height)]
    # the servo speed; a lifted leg slower (swing_joint_speed), so that it does not jerk the support
    speed = {side: mink.VelocityLimit(m, {n: (swing_joint_speed if n.startswith(side + "_") and
                                              any(p in n for p in ("hip", "knee", "ankle")) else rob.vmax)
                                          for n in JOINT_NAMES}) for side in ("", "l", "r")}
    ankle_over_sole = rob.ankle_over_sole

    # standing straight on both feet
    conf.update(rob.qpos(np.zeros(len(JOINT_NAMES))))
    for s in _SIDES:
        sid = rob.site[s]["sole"]
        p = d.site_xpos[sid].copy()
        feet[s].set_target(_se3(_flat(d.site_xmat[sid].reshape(3, 3)), np.array([p[0], p[1], 0.0])))
    state = {s: "stance" for s in _SIDES}
    out_q = np.empty((T, len(JOINT_NAMES)))
    out_base = np.empty((T, 7))
    out_contact = {s: np.zeros(T, bool) for s in _SIDES}
    margins = np.empty(T)
    kept_down = {s: 0 for s in _SIDES}
    delays = {s: [] for s in _SIDES}
    lift_frames = []
    waiting = {s: 0 for s in _SIDES}
    fallbacks = 0
    n_prev = max(1, int(round(preview_s / dt)))
    shift, ref = None, None

    def sole_center(s):
        """Where the CoM rests over a foot: above its ankle joints (the foot body's origin), where the
        weight puts no torque on the compliant ankle servos (the sole's centre is 10 mm outward)."""
        return d.xpos[rob.body[s]["foot"]][:2].copy()

    polys = {}

    def sole_poly(sides):
        """The support polygon of the supporting soles, where their tasks hold them (kept until the
        supports change)."""
        key = (tuple(sides), tuple(id(feet[s].transform_target_to_world) for s in sides))
        if key not in polys:
            polys.clear()
            polys[key] = support_polygon(np.vstack([rob.sole_corners(d, s) for s in sides]))
        return polys[key]

    warm = min(T, int(round(warmup_s / dt)))
    lead_in = list(range(T - warm, T)) if periodic else [0] * warm
    for i, k in enumerate(lead_in + list(range(T))):
        record = i >= warm
        settled = shift is not None and (k - shift[2]) % T * dt >= shift[3] - 1e-9
        # 1. supports: a foot lifts when asked and the CoM rests over the other; lands when low
        for s in _SIDES:
            o = "r" if s == "l" else "l"
            if state[s] == "stance" and not want[s][k]:
                if (state[o] == "stance" and settled
                        and polygon_margin(d.subtree_com[1], sole_poly([o])) >= lift_margin):
                    state[s] = "swing"
                    if record:
                        delays[s].append(waiting[s] * dt)
                        lift_frames.append((s, int(k)))
                    waiting[s] = 0
                else:
                    waiting[s] += 1
                    kept_down[s] += record
            elif state[s] == "swing" and want[s][k]:
                state[s] = "landing"
            if state[s] == "landing":
                sid = rob.site[s]["sole"]
                R = d.site_xmat[sid].reshape(3, 3)
                if rob.sole_corners(d, s)[:, 2].max() < 0.0015:
                    state[s] = "stance"
                    p = d.site_xpos[sid]
                    feet[s].set_target(_se3(_flat(R), np.array([p[0], p[1], 0.0])))
        stance = [s for s in _SIDES if state[s] == "stance"]
        # 2. the CoM's goal: the single support coming within the preview, else the middle of the support
        goal = None
        if len(stance) == 1:
            goal = sole_center(stance[0])
        else:
            for j in range(k, k + n_prev):
                up = [s for s in _SIDES if not want[s][j % T if periodic else min(j, T - 1)]]
                if len(up) == 1:
                    o = "r" if up[0] == "l" else "l"
                    goal = sole_center(o)
                    break
        if goal is None:
            goal = np.mean([sole_center(s) for s in stance], axis=0)
        # the reference moves to a new goal on a cosine profile with peak acceleration com_accel
        if shift is None or np.linalg.norm(goal - shift[1]) > 0.003:
            start = d.subtree_com[1][:2].copy() if shift is None else ref
            dur = max(dt, math.sqrt(0.5 * math.pi ** 2 * float(np.linalg.norm(goal - start)) / com_accel))
            shift = (start, goal.copy(), k, dur)
        start, g_end, k0, dur = shift
        a = min(1.0, ((k - k0) % T + 1) * dt / dur)
        ref = start + (g_end - start) * 0.5 * (1 - math.cos(math.pi * a))
        com.set_target(np.array([ref[0], ref[1], 0.0]))
        posture.set_target(rob.qpos(q_in[k]))
        torso.set_target(_se3(_flat(d.xmat[rob.torso].reshape(3, 3)), np.zeros(3)))
        poly_limit.set_polygon(sole_poly(stance))
        # 3. the QP steps
        h = dt / iterations
        for _ in range(iterations):
            tasks = [posture, com, torso] + [feet[s] for s in stance]
            Rt = _flat(d.xmat[rob.torso].reshape(3, 3))
            if person is not None:
                for s in _SIDES:
                    sh = d.xpos[rob.body[s]["shoulder"]]
                    hands[s].set_target(_se3(np.eye(3), sh + Rt @ (rob.arm_len[s] * person.hand[s][k])))
                    tasks.append(hands[s])
            for s in _SIDES:
                if state[s] == "stance":
                    continue
                ank = d.xpos[rob.body[s]["ankle"]]
                if state[s] == "swing" and person is not None:
                    p = d.xpos[rob.body[s]["hip"]] + Rt @ (rob.leg_len[s] * person.foot[s][k])
                    p[2] = max(p[2], ankle_over_sole + 0.005)
                    step = p - ank  # the foot moves at most swing_speed: no jerk on the support
                    n = float(np.linalg.norm(step))
                    if n > swing_speed * h:
                        p = ank + step * (swing_speed * h / n)
                    swing[s].set_orientation_cost(0.0)
                    swing[s].set_target(_se3(np.eye(3), p))
                else:  # landing: straight down, the sole flat, slowing to touch the floor softly
                    above = ank[2] - ankle_over_sole
                    p = np.array([ank[0], ank[1], ank[2] - min(0.25 * h, 0.25 * above + 0.0002)])
                    swing[s].set_orientation_cost(foot_cost * 0.1)
                    swing[s].set_target(_se3(_flat(d.xmat[rob.body[s]["ankle"]].reshape(3, 3)), p))
                tasks.append(swing[s])
            lifted = [s for s in _SIDES if state[s] != "stance"]
            lim = limits + [speed[lifted[0] if len(lifted) == 1 else ""]]
            try:
                v = mink.solve_ik(conf, tasks, h, "daqp", damping=1e-5, limits=lim + [poly_limit])
            except mink.NoSolutionFound:
                fallbacks += record
                v = mink.solve_ik(conf, tasks, h, "daqp", damping=1e-5, limits=lim)
            conf.integrate_inplace(v, h)
        if record:
            out_q[k] = from_mujoco(d.qpos[rob.adr])
            if compensate_sag:
                c = d.subtree_com[1][:2]
                if len(stance) == 2:
                    pl, pr = sole_center("l"), sole_center("r")
                    u = pr - pl
                    x = float(np.clip(np.dot(c - pl, u) / max(np.dot(u, u), 1e-12), 0.0, 1.0))
                    share = {"l": 1.0 - x, "r": x}
                else:
                    share = {stance[0]: 1.0}
                out_q[k] += rob.sag_deg(d, share)
            out_base[k] = d.qpos[:7]
            for s in _SIDES:
                out_contact[s][k] = state[s] == "stance"
            margins[k] = 1000 * polygon_margin(d.subtree_com[1], sole_poly(stance))
    out_q = np.clip(out_q, rob.lo, rob.hi)
    rep = {"flight_share": flight_share,
           "kept_down_share": {s: kept_down[s] / T for s in _SIDES},
           "lifts": {s: len(delays[s]) for s in _SIDES}, "lift_frames": lift_frames,
           "lift_delay_s": {s: float(np.mean(delays[s])) if delays[s] else 0.0 for s in _SIDES},
           "min_com_margin_mm": float(margins.min()),
           "qp_fallbacks": int(fallbacks), "keep_feet_down": bool(keep_feet_down)}
    return Balanced(out_q, out_base, out_contact, margins, rep)


def metrics(q_deg, base, person: Person | None = None, *, robot: Robot | None = None, rate_hz: float = 50.0,
            contact_height: float = 0.004, q_command=None) -> dict:
    """What a performance achieved, from its joint angles and floating base (e.g. from physics).

    Parameters
    ----------
    q_deg : array_like (T, 17)
        Joint angles reached (e.g. ``SimResult.q``), degrees.
    base : array_like (T, 7)
        The floating base (``SimResult.base``).
    person : Person, optional
        For the end-effector error.
    contact_height : float
        A sole whose lowest corner is below this (m) is on the floor.
    q_command : array_like (T, 17), optional
        The commanded angles, for ``clipped_share`` (default ``q_deg``).

    Returns
    -------
    dict
        ``end_effector_error_mm`` (``l_hand``, ``r_hand``, ``l_foot``, ``r_foot``: mean |robot − scaled
        person| of the hand − shoulder and ankle − hip vectors in the heading frame, robot scale),
        ``foot_skating_mm_s`` (mean and max horizontal speed of a sole on the floor),
        ``clipped_share`` (frames with a commanded joint at a limit), ``max_tilt_deg``,
        ``com_margin_mm`` (min and mean distance of the CoM inside the support polygon of the soles
        on the floor; negative outside), ``feet_on_floor_share`` and ``foot_lift_mm`` (per side, the
        highest its sole's lowest corner rose).
    """
    rob = robot or Robot()
    m, d = rob.model, rob.data
    q = np.atleast_2d(np.asarray(q_deg, float))
    T = len(q)
    ee = {f"{s}_{p}": [] for s in _SIDES for p in ("hand", "foot")}
    sole_xy = {s: np.empty((T, 2)) for s in _SIDES}
    on = {s: np.empty(T, bool) for s in _SIDES}
    lift = {s: np.empty(T) for s in _SIDES}
    margin = np.empty(T)
    tilt = np.empty(T)
    for k in range(T):
        d.qpos[:] = rob.qpos(q[k], base[k])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        Rt = d.xmat[rob.torso].reshape(3, 3)
        tilt[k] = math.degrees(math.acos(float(np.clip(Rt[2, 2], -1, 1))))
        H = _flat(Rt)
        for s in _SIDES:
            if person is not None:
                hv = H.T @ (d.site_xpos[rob.site[s]["hand"]] - d.xpos[rob.body[s]["shoulder"]])
                fv = H.T @ (d.xpos[rob.body[s]["ankle"]] - d.xpos[rob.body[s]["hip"]])
                ee[f"{s}_hand"].append(np.linalg.norm(hv - rob.arm_len[s] * person.hand[s][k]))
                ee[f"{s}_foot"].append(np.linalg.norm(fv - rob.leg_len[s] * person.foot[s][k]))
            corners = rob.sole_corners(d, s)
            sole_xy[s][k] = d.site_xpos[rob.site[s]["sole"]][:2]
            on[s][k] = corners[:, 2].min() < contact_height
            lift[s][k] = corners[:, 2].min()
        pts = [rob.sole_corners(d, s) for s in _SIDES if on[s][k]]
        margin[k] = 1000 * polygon_margin(d.subtree_com[1], support_polygon(np.vstack(pts))) if pts else np.nan
    speeds = []
    for s in _SIDES:
        v = np.linalg.norm(np.diff(sole_xy[s], axis=0), axis=1) * rate_hz
        both = on[s][1:] & on[s][:-1]
        speeds.append(v[both])
    sp = np.concatenate(speeds) * 1000
    qc = q if q_command is None else np.asarray(q_command, float)
    at_limit = (qc <= rob.lo + 0.05) | (qc >= rob.hi - 0.05)
    out = {"foot_skating_mm_s": {"mean": float(sp.mean()) if len(sp) else 0.0,
                                 "max": float(sp.max()) if len(sp) else 0.0},
           "clipped_share": float(at_limit.any(axis=1).mean()),
           "max_tilt_deg": float(tilt.max()),
           "com_margin_mm": {"min": float(np.nanmin(margin)) if np.isfinite(margin).any() else None,
                             "mean": float(np.nanmean(margin)) if np.isfinite(margin).any() else None},
           "feet_on_floor_share": {s: float(on[s].mean()) for s in _SIDES},
           "foot_lift_mm": {s: 1000 * float(lift[s].max()) for s in _SIDES}}
    if person is not None:
        out["end_effector_error_mm"] = {k: 1000 * float(np.mean(v)) for k, v in ee.items()}
    return out


#: The settings :func:`balance_and_perform` tries, in order, until the robot stands in physics:
#: faster lifted legs (higher knee raises); the default; slower legs and weight shifts; both feet down.
RUNGS = ({"swing_joint_speed": 2.5}, {}, {"swing_joint_speed": 1.0, "com_accel": 0.6}, {"keep_feet_down": True})


def balance_and_perform(items, *, robot: Robot | None = None, rungs=RUNGS, **kw) -> list:
    """Balance several motions and perform them in MuJoCo; a motion that falls is balanced again
    with the next, more careful settings (:data:`RUNGS`) until it stands.

    Parameters
    ----------
    items : list of (t, q_deg, Person or None)

    Returns
    -------
    list of (Balanced, SimResult)
        ``Balanced.report["rung"]`` is the index of the settings that stood (or the last tried),
        ``report["settings"]`` those settings.
    """
    from .sim import perform_many

    rob = robot or Robot()
    out = [None] * len(items)
    todo = list(range(len(items)))
    for r, extra in enumerate(rungs):
        done = [balance(items[i][0], items[i][1], items[i][2], robot=rob, **{**kw, **extra}) for i in todo]
        sims = perform_many([(items[i][0], b.q) for i, b in zip(todo, done, strict=True)],
                            bases=[b.base[0] for b in done])
        left = []
        for i, b, s in zip(todo, done, sims, strict=True):
            b.report["rung"], b.report["settings"] = r, dict(extra)
            out[i] = (b, s)
            if not s.upright:
                left.append(i)
        todo = left
        if not todo:
            break
    return out


def support_track(q_deg, base, *, robot: Robot | None = None, contact_height: float = 0.004):
    """The centre of mass on the floor and the support polygon, frame by frame, of a performance.

    Returns
    -------
    com : ndarray (T, 3)
        The CoM (world); its projection on the floor is its x, y.
    polygons : list of ndarray (n, 2)
        The convex hull of the soles on the floor (empty (0, 2) with both feet up).
    """
    rob = robot or Robot()
    m, d = rob.model, rob.data
    q = np.atleast_2d(np.asarray(q_deg, float))
    com = np.empty((len(q), 3))
    polys = []
    for k in range(len(q)):
        d.qpos[:] = rob.qpos(q[k], base[k])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        com[k] = d.subtree_com[1]
        pts = [c for s in _SIDES for c in [rob.sole_corners(d, s)] if c[:, 2].min() < contact_height]
        polys.append(support_polygon(np.vstack(pts)) if pts else np.zeros((0, 2)))
    return com, polys


def pose_geometry(q_deg, *, robot: Robot | None = None) -> dict:
    """A pose standing flat on both soles: ``tilt_deg`` (the torso's z axis from the soles' normal),
    ``com_ahead_mm`` (the CoM ahead of the middle of the soles; negative: behind) and
    ``hip_ahead_mm`` (the right hip ahead of the right ankle), in the soles' frame."""
    rob = robot or Robot()
    d = rob.data
    d.qpos[:] = rob.qpos(q_deg)
    mujoco.mj_kinematics(rob.model, d)
    mujoco.mj_comPos(rob.model, d)
    R = d.site_xmat[rob.site["r"]["sole"]].reshape(3, 3)
    up = d.xmat[rob.torso].reshape(3, 3)[:, 2]
    mid = 0.5 * (d.site_xpos[rob.site["l"]["sole"]] + d.site_xpos[rob.site["r"]["sole"]])
    return {"tilt_deg": math.degrees(math.acos(float(np.clip(R[:, 2] @ up, -1.0, 1.0)))),
            "com_ahead_mm": 1000 * float((R.T @ (d.subtree_com[1] - mid))[0]),
            "hip_ahead_mm": 1000 * float((R.T @ (d.xpos[rob.body["r"]["hip"]] - d.xpos[rob.body["r"]["ankle"]]))[0])}
