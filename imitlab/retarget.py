"""Retargeting human motion capture onto the KHR-2HV's 17 joints (numpy and scipy only).

The robot copies the *directions* of the human's limbs, not their positions:

1. **Frames.**  Legs are read in the pelvis frame, arms and head in the chest frame, both with
   the robot's axes (+x forward, +y left, +z up).  The robot has no waist, so the chest's motion
   relative to the pelvis (bend, side bend, twist) is not reproduced; :func:`retarget` lists it in
   the report.
2. **Arms.**  The upper-arm direction u gives the 2-DOF shoulder: with the arm hanging along −z,
   u = R_y(b₁) R_x(b₂) (0, 0, −1), so b₂ = asin u_y and b₁ = atan2(−u_x, −u_z), or the other branch
   (b₁ + 180°, 180° − b₂).  Both place the arm alike, but the pitch is undefined when the arm points
   along ±y (sideways, the shoulder's singularity), where it jumps.  imitlab picks the branch closest
   to the last *reliable* pitch (continuity, no flips), then smooths the pitch with weights
   w = 1 − u_y² (how much the pitch moves the arm), so that through the singularity it is
   interpolated from its neighbours, and takes b₂ = atan2(u·y, u·e(b₁)), e(b₁) the arm's down
   direction after the pitch.  The elbow (a hinge about the upper arm's x axis) takes the human's
   elbow angle ∠(u, f), its sign chosen per bent stretch to put the forearm nearest the human's.
3. **Legs.**  The hip roll a₁ puts the hip–ankle line in the robot's leg plane, on the side of the
   person's own knee axis thigh × shank (:func:`_leg_plane`; a bent, turned-out leg with the ankle
   level with the hip follows the knee axis instead).  In that plane the thigh gives the hip pitch;
   the knee takes the human's knee angle ∠(thigh, shank), never negative (the plane's side makes it
   bend the person's way); the ankle pitch and roll are what is left of the foot's rotation
   relative to the shank (intrinsic Y-X-Z; the Z part, hip yaw, has no joint and goes to the
   report).  :func:`bent_against` checks the result on the robot's own kinematics: a knee bent
   against the person's is refused (:class:`RetargetError`), an elbow's share is reported.
4. **Signal.**  Angles from atan2 (hip, ankle, neck) are unwrapped, the knee and elbow (bounded
   limb angles with a side) are not.  A zero-phase Butterworth low-pass (``sosfiltfilt``) at ``cutoff_hz``, linear
   resampling to ``rate_hz`` (50 Hz), clipping at :data:`imitlab.JOINT_LIMITS_DEG`.  Joint values
   follow the model's axes (docs/conventions.md): angle about +x or +y times the axis' sign.

:func:`imitlab.cycles.rhythmic_motion` then cuts a labelled exercise to a whole number of cycles for the rhythmic
DMP (period by autocorrelation, at least 2 s, the loop closed), giving an :class:`imitlab.Motion`.
Degrees everywhere; arrays time-major (T, 17).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .bodyframe import person_frame
from .errors import ConfigError, RetargetError
from .joints import JOINT_AXES, JOINT_LIMITS_DEG, JOINT_NAMES, ModelError, limit_arrays, servo_max_speed_deg_s
from .motion import Motion
from .rotations import angle_between as _angle_between
from .rotations import axis_rotation
from .rotations import unit as _unit
from .rotations import wrap as _wrap

__all__ = ["RetargetError", "Retargeted", "retarget", "motion_report",
           "bent_against", "CMU_TO_ROBOT", "MIN_DURATION_S", "BEND_CHECK_DEG",
           "axis_rotation"]

#: CMU world axes (x = subject's left, y up, z forward) → robot axes (x forward, y left, z up).
CMU_TO_ROBOT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: An observation needs N = 20 frames at 10 Hz (imitlab.imitator), so a rhythmic motion lasts ≥ 2 s.
MIN_DURATION_S = 2.0

_EX, _EY, _EZ = np.eye(3)


# RetargetError lives in imitlab.errors (a sibling of the format errors); it is imported here.
def _sign(joint: str, base) -> float:
    """+1 or −1: the joint's axis along ``base`` (the model's axes are all ± x, y or z)."""
    s = float(np.dot(JOINT_AXES[joint], base))
    if abs(abs(s) - 1.0) > 1e-9:
        raise ModelError(f"{joint}'s axis {JOINT_AXES[joint]} is not along {base}")
    return s


def whittaker(y, w, lam: float) -> np.ndarray:
    """Weighted Whittaker smoother: argmin_z Σ w_t (z_t − y_t)² + λ Σ (Δ² z_t)².

    Where the weights are ~0 the result is interpolated smoothly from the neighbours.  With all
    weights 1 it is a zero-phase low-pass with gain 1 / (1 + λ (2 − 2 cos ω)²).
    """
    from scipy.linalg import solveh_banded  # here: importing scipy takes seconds, reading a file does not

    y = np.asarray(y, float)
    n = len(y)
    if n < 3:
        return y.copy()
    w = np.asarray(w, float)
    # D'D for second differences, as a symmetric banded matrix (upper form, 2 superdiagonals)
    d0 = np.full(n, 6.0)
    d0[[0, -1]] = 1.0
    d0[[1, -2]] = 5.0
    d1 = np.full(n - 1, -4.0)
    d1[[0, -1]] = -2.0
    d2 = np.ones(n - 2)
    ab = np.zeros((3, n))
    ab[2] = w + lam * d0
    ab[1, 1:] = lam * d1
    ab[0, 2:] = lam * d2
    return solveh_banded(ab, w * y)


def _arm_dirs(b1, b2):
    """R_y(b1) R_x(b2) (0, 0, -1), broadcasting."""
    return np.stack(np.broadcast_arrays(-np.cos(b2) * np.sin(b1), np.sin(b2), -np.cos(b2) * np.cos(b1)), axis=-1)


def _best_roll(u, b1, lo, hi):
    """The roll that brings the arm nearest u at pitch b1, within [lo, hi] (radians, about +x)."""
    e = np.stack(np.broadcast_arrays(-np.sin(b1), 0.0 * b1, -np.cos(b1)), axis=-1)
    r = np.arctan2(u[..., 1], np.sum(u * e, axis=-1))
    # the roll range may straddle ±180°: take the representative nearest the range's middle
    mid = 0.5 * (lo + hi)
    r = mid + _wrap(r - mid)
    return np.clip(r, lo, hi)


def _shoulder(u, f, side: str, rate_hz: float, step_deg: float = 2.0, motion_cost: float = 80.0,
              base_cost: float = 3.0, over_cost: float = 1.0):
    """Shoulder pitch/roll and elbow (radians, about +y, +x, +x) from upper-arm u and forearm f.

    The pitch path is the cheapest (dynamic programming) over a grid of pitches within the joint's
    range: per frame, the squared angle (deg²) between u and the nearest arm direction the robot
    reaches at that pitch (the roll optimal, within its range); per step, ``motion_cost`` · (Δ pitch
    in grid steps)², and never faster than the servo (7.48 rad/s).  Away from the singularity the
    pitch follows the human exactly; near it (arm along ±y) a tiny direction gain would need a fast
    swing of the pitch, and the roll does the work instead — so there are no branch flips.
    """
    T = len(u)
    sp, sr = _sign(f"{side}_shoulder_pitch", _EY), _sign(f"{side}_shoulder_roll", _EX)
    plo, phi = sorted(np.radians(JOINT_LIMITS_DEG[f"{side}_shoulder_pitch"]) * sp)
    rlo, rhi = sorted(np.radians(JOINT_LIMITS_DEG[f"{side}_shoulder_roll"]) * sr)
    # multiples of the step (so 0 is on the grid), within the range
    lo_k, hi_k = math.ceil(np.degrees(plo) / step_deg - 1e-9), math.floor(np.degrees(phi) / step_deg + 1e-9)
    grid = np.radians(np.arange(lo_k, hi_k + 1) * step_deg)
    path = _pitch_path(u, grid, rlo, rhi, rate_hz, step_deg, motion_cost, base_cost, over_cost)
    b1 = whittaker(grid[path], np.ones(T), 2.0)  # remove the grid's steps
    b1 = np.clip(b1, plo, phi)
    b2 = _best_roll(u, b1, rlo, rhi)
    w = np.clip(1.0 - u[:, 1] ** 2, 0.0, 1.0)
    flex = _angle_between(u, f)
    return b1, b2, _elbow_sign(u, f, b1, flex) * flex, w


def _pitch_path(u, grid, rlo, rhi, rate_hz, step_deg, motion_cost, base_cost, over_cost) -> np.ndarray:
    """The cheapest path of grid indices (T,) for the shoulder pitch (:func:`_shoulder`)."""
    T, G = len(u), len(grid)
    rolls = _best_roll(u[:, None, :], grid[None, :], rlo, rhi)  # (T, G)
    dirs = _arm_dirs(grid[None, :], rolls)
    err = np.degrees(_angle_between(dirs, u[:, None, :])) ** 2  # (T, G)
    # the arm raised over the front (pitch past 90°) costs a little, so that an arm up and slightly
    # forward stays on the frontal branch instead of swinging the pitch over the top
    err = err + over_cost * np.maximum(np.abs(np.degrees(grid)) - 90.0, 0.0)[None, :] ** 2
    K = min(G, max(1, int(math.ceil(servo_max_speed_deg_s() / rate_hz / step_deg))))  # no wider than the grid
    cost = err[0] + np.degrees(grid) ** 2  # start near the zero pose unless the arm says otherwise
    back = np.zeros((T, G), dtype=np.int32)
    near = np.clip(u[:, 1] ** 2, 0.0, 1.0)  # sin² of the arm's angle to the frontal plane ... 1 at ±y
    shifts = np.arange(-K, K + 1)
    step_cost = (shifts * step_deg) ** 2  # (S,)
    rows = np.arange(G)[None, :] - shifts[:, None] + K  # (S, G): source index in the padded cost
    weight = base_cost + motion_cost * near
    padded = np.full(G + 2 * K, np.inf)
    cols = np.arange(G)
    steps = weight[:, None] * step_cost[None, :]  # (T, S)
    for k in range(1, T):
        padded[K:K + G] = cost
        cand = padded[rows]
        cand += steps[k][:, None]
        j = cand.argmin(axis=0)
        back[k] = rows[j, cols] - K
        cost = cand[j, cols] + err[k]
    path = np.empty(T, dtype=np.int64)
    path[-1] = int(np.argmin(cost))
    for k in range(T - 1, 0, -1):
        path[k - 1] = back[k, path[k]]
    return path


def _elbow_sign(u, f, b1, flex) -> np.ndarray:
    """The elbow's side (±1 per frame): the one whose forearm best matches the person's, kept while the
    elbow stays bent; near-straight frames take the side of the next bent stretch (a flip at ~0°)."""
    T = len(u)
    axis = np.stack([np.cos(b1), np.zeros(T), -np.sin(b1)], axis=1)  # R_y(b1) x: the elbow axis
    fits = []
    for s in (1.0, -1.0):
        # Rodrigues: rotate u about axis by s·flex (u ⟂ axis)
        ang = s * flex
        fr = u * np.cos(ang)[:, None] + np.cross(axis, u) * np.sin(ang)[:, None]
        fits.append(np.sum(fr * f, axis=1))
    straight = flex < np.radians(8.0)
    sign = np.empty(T)
    k, last = 0, None
    while k < T:  # stretches of bent frames between near-straight ones
        j = k
        while j < T and straight[j] == straight[k]:
            j += 1
        if not straight[k]:
            gain = float(np.mean(fits[0][k:j] - fits[1][k:j]))  # > 0: + fits better
            if last is None:
                last = 1.0 if gain >= 0 else -1.0
            elif gain * last < -0.3:  # change sides only when the other side fits clearly better
                last = -last
            sign[k:j] = last
        k = j
    if last is None:
        last = 1.0
    nxt = last
    for k in range(T - 1, -1, -1):
        if straight[k]:
            sign[k] = nxt
        else:
            nxt = sign[k]
    return sign


def _tilt_from_down(d):
    """The smallest rotation taking (0, 0, −1) to the unit vector d."""
    down = np.array([0.0, 0.0, -1.0])
    d = d / np.linalg.norm(d)
    v = np.cross(down, d)
    s, c = np.linalg.norm(v), float(np.dot(down, d))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = v / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def _euler_yxz(Q):
    """Intrinsic Y-X-Z angles of rotation matrices Q = R_y(α) R_x(β) R_z(γ), radians."""
    beta = np.arcsin(np.clip(-Q[..., 1, 2], -1.0, 1.0))
    alpha = np.arctan2(Q[..., 0, 2], Q[..., 2, 2])
    gamma = np.arctan2(Q[..., 1, 0], Q[..., 1, 1])
    return alpha, beta, gamma


def _leg_plane(t, s, a):
    """The robot leg's hip roll a1 (radians, about +x), frame by frame, from the limb's own geometry.

    The robot's thigh and shank move in the plane through +x whose normal, the robot's knee axis,
    is n(a1) = R_x(a1) y = (0, cos a1, sin a1).  Two candidates for n:

    * n_a ⟂ the hip–ankle line a: the plane holds a, so the robot's ankle lies in the person's
      direction from the hip.  Of the two opposite normals ±(−a_z, a_y) the one nearest the
      person's knee axis is taken where the knee is bent (and its axis is not along x), else the one
      nearest the previous frame's (the first frame: n = +y, the zero pose), blended.  Nothing
      flips when the thigh passes the horizontal.
    * n_k, the part across x of the person's own knee axis k = t × s (the axis a flexion turns the
      thigh's direction into the shank's), where the knee is bent.

    n is n_a, except where the knee is bent, the ankle is near the hip's height (a within 15° of
    level, blended to 30°) and n_a and n_k differ by more than 60° (blended from 30°): a bent,
    turned-out leg as in sitting down, where the level line a would make n_a lay the robot's leg
    flat and bend its knee sideways.  There n is n_k.  Below 10° of knee bend (a smoothstep to 30°)
    n is n_a.
    """
    T = len(t)
    k = np.cross(t, s)
    kn = np.linalg.norm(k, axis=1)
    nk = k[:, 1:] / np.where(kn > 0, kn, 1.0)[:, None]
    na = np.stack([-a[:, 2], a[:, 1]], axis=1)
    na = na / np.maximum(np.linalg.norm(na, axis=1, keepdims=True), 1e-12)

    def smooth(x):
        x = np.clip(x, 0.0, 1.0)
        return x * x * (3 - 2 * x)

    bent = smooth((np.degrees(_angle_between(t, s)) - 10.0) / 20.0) * np.minimum(np.linalg.norm(nk, axis=1) / 0.3, 1.0)
    ca = np.abs(np.sum(na * nk, axis=1)) / np.maximum(np.linalg.norm(nk, axis=1), 1e-12)  # cos(n_a, n_k)
    gap = np.degrees(np.arccos(np.clip(ca, -1.0, 1.0)))
    level = smooth((0.5 - np.abs(a[:, 2]) / np.linalg.norm(a, axis=1)) / 0.25)  # a within 15° (to 30°) of level
    wk = (bent * level * smooth((gap - 30.0) / 30.0)).tolist()
    side = bent.tolist()  # how far the knee axis, not the previous frame, picks n_a's side
    na_, nk_ = na.tolist(), nk.tolist()
    out = np.empty(T)
    ry, rz = 1.0, 0.0  # the previous frame's normal
    for i in range(T):
        ay, az = na_[i]
        ky, kz = nk_[i]
        w = wk[i]
        b = side[i]
        if ay * (b * ky + (1.0 - b) * ry) + az * (b * kz + (1.0 - b) * rz) < 0:
            ay, az = -ay, -az
        vy, vz = w * ky + (1.0 - w) * ay + 1e-3 * ry, w * kz + (1.0 - w) * az + 1e-3 * rz
        n = math.hypot(vy, vz)
        ry, rz = vy / n, vz / n
        out[i] = math.atan2(rz, ry)
    return out


def _leg(t, s, lt, ls, F):
    """Leg angles (radians, about +x, +y, +y, +y, +x) and the foot's unreproducible yaw.

    The knee takes the person's angle ∠(thigh, shank), never negative: its side comes from the
    leg plane (:func:`_leg_plane`), which follows the person's knee axis, not from a sign of the
    in-plane flexion (that sign flipped, and np.unwrap added 360°, once the thigh rose past
    horizontal with the ankle above the hip).
    """
    a = t * lt + s * ls
    a1 = _leg_plane(t, s, a)
    Rx = axis_rotation("x", a1)
    tp = np.einsum("tji,tj->ti", Rx, t)  # R_x(a1)ᵀ t
    a2 = np.arctan2(-tp[:, 0], -tp[:, 2])
    a3 = _angle_between(t, s)
    Rshank = Rx @ axis_rotation("y", a2 + a3)
    Q = np.swapaxes(Rshank, -1, -2) @ F
    a4, a5, yaw = _euler_yxz(Q)
    return a1, a2, a3, a4, a5, yaw


@dataclass
class Retargeted:
    """A retargeted trial.

    Attributes
    ----------
    name : str
    t, q : ndarray (T,), (T, 17)
        At ``rate_hz`` (50 Hz), degrees, clipped at the joint limits.
    q_raw : ndarray (T, 17)
        The same before clipping (filtered).
    t_fine, q_fine : ndarray
        Filtered, unclipped angles at the capture rate (120 Hz), for cutting segments.
    human : dict of str to ndarray (T,)
        The human's own angles at ``t``, degrees, unfiltered: ``l_knee``, ``r_knee`` (∠ thigh–shank),
        ``l_elbow``, ``r_elbow`` (∠ upper arm–forearm), and the trunk: ``trunk_bend``,
        ``trunk_side_bend``, ``trunk_twist`` (chest relative to pelvis, intrinsic Z-Y-X).
    report : dict
        See :func:`motion_report`, plus ``trunk`` and ``not_reproduced``.
    rate_hz : float
    """

    name: str
    t: np.ndarray
    q: np.ndarray
    q_raw: np.ndarray
    t_fine: np.ndarray
    q_fine: np.ndarray
    human: dict
    report: dict
    rate_hz: float
    info: dict = field(default_factory=dict)

    @property
    def motion(self) -> Motion:
        """The whole trial as a Motion (17 joints, clipped)."""
        return Motion(self.name, self.t, self.q, JOINT_NAMES)


def motion_report(t, q, q_raw=None) -> dict:
    """What the robot is asked to do: clipping, speeds and jumps.

    Parameters
    ----------
    t : ndarray (T,)
    q : ndarray (T, 17)
        Clipped angles, degrees, JOINT_NAMES order.
    q_raw : ndarray (T, 17), optional
        The angles before clipping (default ``q``).

    Returns
    -------
    dict
        ``frames``, ``rate_hz``, ``duration_s``; ``clipped`` (joint → share of frames outside the
        joint's limits before clipping); ``max_speed_deg_s`` (joint → peak |Δq| / Δt);
        ``servo_max_speed_deg_s`` (428.6, 7.48 rad/s) and ``over_speed`` (joints faster than
        that); ``max_jump_deg`` and ``max_jump_joint`` (largest frame-to-frame change).
    """
    t = np.asarray(t, float)
    q = np.asarray(q, float)
    q_raw = q if q_raw is None else np.asarray(q_raw, float)
    lo, hi = limit_arrays(JOINT_NAMES)
    vmax = servo_max_speed_deg_s()
    out = (q_raw < lo - 1e-9) | (q_raw > hi + 1e-9)
    dt = np.diff(t)
    dq = np.abs(np.diff(q, axis=0))
    speed = dq / dt[:, None] if len(dt) else np.zeros((0, q.shape[1]))
    jump = dq.max(axis=0) if len(dq) else np.zeros(q.shape[1])
    jmax = int(np.argmax(jump))
    rate = (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 else float("nan")
    return {
        "frames": int(len(t)),
        "rate_hz": round(float(rate), 9),
        "duration_s": float(t[-1] - t[0] + (1.0 / rate if len(t) > 1 else 0.0)),
        "clipped": {n: float(out[:, k].mean()) for k, n in enumerate(JOINT_NAMES)},
        "max_speed_deg_s": {n: float(speed[:, k].max()) if len(speed) else 0.0 for k, n in enumerate(JOINT_NAMES)},
        "servo_max_speed_deg_s": vmax,
        "over_speed": [n for k, n in enumerate(JOINT_NAMES)
                       if len(speed) and speed[:, k].max() > vmax],
        "max_jump_deg": float(jump[jmax]),
        "max_jump_joint": JOINT_NAMES[jmax],
    }


#: A knee or elbow "bends against the person" where both bend by more than this (deg) and about axes
#: more than 120° apart (cos < −0.5).
BEND_CHECK_DEG = 15.0


def bent_against(q, limbs) -> dict:
    """Per knee and elbow, the share of frames where the robot bends it the other way than the person.

    The robot's limbs come from its own joint angles (the leg R_x(hip roll) R_y(hip pitch), the knee
    about the same y; the arm R_y(pitch) R_x(roll), the elbow about the same x), the person's from
    the capture, both in the same body frame.  A bend turns the upper limb's direction into the
    lower one's about the axis e = unit(upper × lower); a joint counts in a frame where both bend by
    more than :data:`BEND_CHECK_DEG` (and less than 180° minus it, where e is still defined) and the
    robot's e and the person's are more than 120° apart.  (Axes near 90° apart are a pose the robot
    cannot take, such as a knee turned out to the side; not a bend the other way.)  The check does
    not depend on how the angles were found.

    Parameters
    ----------
    q : ndarray (T, 17)
        Degrees, JOINT_NAMES order.
    limbs : dict
        ``"l_knee"`` … → (upper, lower): the person's unit limb directions (T, 3), robot axes.

    Returns
    -------
    dict
        Joint → share of the frames.
    """
    q = np.radians(np.asarray(q, float))
    down = np.array([0.0, 0.0, -1.0])
    lim = math.radians(BEND_CHECK_DEG)

    def col(n, base):
        return q[:, JOINT_NAMES.index(n)] * _sign(n, base)

    out = {}
    for j, (hu, hl) in limbs.items():
        side = j[0]
        if j.endswith("_knee"):
            Rx = axis_rotation("x", col(f"{side}_hip_roll", _EX))
            a2 = col(f"{side}_hip_pitch", _EY)
            ru = Rx @ axis_rotation("y", a2) @ down
            rl = Rx @ axis_rotation("y", a2 + col(j, _EY)) @ down
        else:
            Ry = axis_rotation("y", col(f"{side}_shoulder_pitch", _EY))
            b2 = col(f"{side}_shoulder_roll", _EX)
            ru = Ry @ axis_rotation("x", b2) @ down
            rl = Ry @ axis_rotation("x", b2 + col(j, _EX)) @ down
        er, eh = _unit(np.cross(ru, rl)), _unit(np.cross(hu, hl))
        br, bh = _angle_between(ru, rl), _angle_between(hu, hl)
        bent = (br > lim) & (bh > lim) & (br < np.pi - lim) & (bh < np.pi - lim)
        bad = bent & (np.sum(er * eh, axis=-1) < -0.5)
        out[j] = float(bad.mean()) if len(bad) else 0.0
    return out


def _bones(clip):
    need = ["pelvis", "chest", "head"] + [f"{s}_{p}" for s in "lr" for p in
                                           ("upper_arm", "forearm", "thigh", "shank", "foot")]
    missing = [p for p in need if p not in clip.roles]
    if missing:
        why = clip.missing_roles(need) if hasattr(clip, "missing_roles") else None
        why = why or f"the skeleton has no bones for {missing} (roles: {clip.roles})"
        raise RetargetError(f"{clip.name}: {why}", source=clip.source)
    out = {p: clip.index(clip.roles[p]) for p in need}
    for p in ("upper_arm", "forearm", "thigh", "shank"):  # their directions are copied
        for s in "lr":
            if not clip.lengths[out[f"{s}_{p}"]] > 0:
                raise RetargetError(f"{clip.name}: bone {clip.roles[f'{s}_{p}']!r} ({s}_{p}) has no length: it has no "
                                    "child and its End Site offset is zero", source=clip.source)
    return out


def _check_rates(clip, rate_hz, cutoff_hz):
    """The output rate and the low-pass's cut-off against each other and the capture rate."""
    if not (rate_hz > 0 and cutoff_hz > 0):
        raise ConfigError(f"rate_hz and cutoff_hz must be positive, got {rate_hz}, {cutoff_hz}")
    if cutoff_hz >= rate_hz / 2:
        raise ConfigError(f"cutoff_hz {cutoff_hz:g} must be below half the output rate {rate_hz:g} Hz")
    if cutoff_hz >= clip.rate_hz / 2:
        raise RetargetError(f"{clip.name}: captured at {clip.rate_hz:g} Hz, too slow for the {cutoff_hz:g} Hz "
                            f"low-pass (it needs more than {2 * cutoff_hz:g} Hz); pass a cut-off below "
                            f"{clip.rate_hz / 2:g} Hz (import-mocap --cutoff)", source=clip.source)
    if clip.n_frames < 2:
        raise RetargetError(f"{clip.name}: {clip.n_frames} frame; a motion needs at least 2", source=clip.source)


class _BodyFrames:
    """A clip's bone directions in the pelvis's and the chest's frames, with the robot's axes: P Rᵀ v."""

    def __init__(self, clip, b, P):
        self.clip, self.b, self.P = clip, b, P
        Rw = clip.rotations
        self.Rw, self.Rp, self.Rc = Rw, Rw[:, b["pelvis"]], Rw[:, b["chest"]]
        self.to_pelvis = np.einsum("ij,tkj->tik", P, self.Rp)  # P · Rpᵀ
        self.to_chest = np.einsum("ij,tkj->tik", P, self.Rc)

    def direction(self, M, part):
        return _unit(np.einsum("tij,tj->ti", M, self.clip.direction(self.clip.roles[part])))


def _arm(fr, side, ang, human, limbs, extra):
    """One arm's shoulder pitch and roll and elbow (radians, the joints' own values) into ``ang``."""
    u, f = fr.direction(fr.to_chest, f"{side}_upper_arm"), fr.direction(fr.to_chest, f"{side}_forearm")
    b1, b2, b3, w = _shoulder(u, f, side, fr.clip.rate_hz)
    ang[f"{side}_shoulder_pitch"] = _sign(f"{side}_shoulder_pitch", _EY) * b1
    ang[f"{side}_shoulder_roll"] = _sign(f"{side}_shoulder_roll", _EX) * b2
    ang[f"{side}_elbow"] = _sign(f"{side}_elbow", _EX) * b3
    human[f"{side}_elbow"] = np.degrees(_angle_between(u, f))
    limbs[f"{side}_elbow"] = (u, f)
    extra[f"{side}_arm_singular_share"] = float(np.mean(w < 0.25))


def _leg_angles(fr, side, ang, human, limbs, extra):
    """One leg's hip roll and pitch, knee and ankle pitch and roll (radians) into ``ang``."""
    clip, b, P = fr.clip, fr.b, fr.P
    t_, s_ = fr.direction(fr.to_pelvis, f"{side}_thigh"), fr.direction(fr.to_pelvis, f"{side}_shank")
    lt = clip.lengths[b[f"{side}_thigh"]]
    ls = clip.lengths[b[f"{side}_shank"]]
    Rf = fr.Rw[:, b[f"{side}_foot"]]
    # the rest pose's foot is square to its shank, which may be tilted (CMU: 20° outward)
    tilt = _tilt_from_down(P @ clip.directions[b[f"{side}_shank"]])
    F = np.einsum("tij,jk->tik", fr.to_pelvis @ Rf, P.T) @ tilt  # P Rpᵀ Rf Pᵀ · tilt
    a1, a2, a3, a4, a5, yaw = _leg(t_, s_, lt, ls, F)
    ang[f"{side}_hip_roll"] = _sign(f"{side}_hip_roll", _EX) * a1
    ang[f"{side}_hip_pitch"] = _sign(f"{side}_hip_pitch", _EY) * a2
    ang[f"{side}_knee"] = _sign(f"{side}_knee", _EY) * a3
    ang[f"{side}_ankle_pitch"] = _sign(f"{side}_ankle_pitch", _EY) * a4
    ang[f"{side}_ankle_roll"] = _sign(f"{side}_ankle_roll", _EX) * a5
    human[f"{side}_knee"] = np.degrees(_angle_between(t_, s_))
    limbs[f"{side}_knee"] = (t_, s_)
    extra[f"{side}_foot_yaw_deg"] = np.degrees(yaw)


def _head_and_trunk(fr, ang):
    """The neck's yaw into ``ang``; the trunk (chest in the pelvis frame, intrinsic Z-Y-X): twist, bend,
    side bend (radians)."""
    P = fr.P
    H = fr.to_chest @ fr.Rw[:, fr.b["head"]] @ P.T
    yaw_left = np.arctan2(H[:, 1, 0], H[:, 0, 0])
    ang["neck_yaw"] = _sign("neck_yaw", _EZ) * np.unwrap(yaw_left)
    Q = fr.to_pelvis @ fr.Rc @ P.T
    twist = np.arctan2(Q[:, 1, 0], Q[:, 0, 0])
    bend = np.arcsin(np.clip(-Q[:, 2, 0], -1, 1))
    side_bend = np.arctan2(Q[:, 2, 1], Q[:, 2, 2])
    return twist, bend, side_bend


def _joint_values(ang, T) -> np.ndarray:
    """Degrees (T, 17): continuous, then shifted by whole turns into each joint's range.  Only angles
    that come from atan2 (hip, ankle, neck) can pass ±180° and are unwrapped; the knee and elbow are the
    person's limb angles with a side, within ±180° (a jump there is a change of side, not a turn)."""
    q_src = np.empty((T, len(JOINT_NAMES)))
    for k, n in enumerate(JOINT_NAMES):
        x = np.degrees(ang[n] if n.endswith(("_knee", "_elbow")) else np.unwrap(ang[n]))
        lo, hi = JOINT_LIMITS_DEG[n]
        mid = 0.5 * (lo + hi)
        x = x - 360.0 * np.round((np.median(x) - mid) / 360.0)
        q_src[:, k] = x
    return q_src


def _low_pass(q_src, cutoff_hz, rate_hz):
    """The zero-phase 4th-order Butterworth low-pass at the capture rate."""
    from scipy.signal import butter, sosfiltfilt

    T = len(q_src)
    sos = butter(4, cutoff_hz, btype="low", fs=rate_hz, output="sos")
    padlen = min(3 * (2 * len(sos) + 1) * 4, T - 1)
    return sosfiltfilt(sos, q_src, axis=0, padlen=padlen) if T > 12 else q_src.copy()


def _check_bends(clip, rep):
    """A knee is a hinge like the robot's: one bent the other way is a fault, refused.  The robot's elbow
    is not the person's (no upper-arm rotation): its side is kept per bent stretch, so that it never
    swings through straight at speed, and the frames on the other side are reported."""
    against = {j: v for j, v in rep["bent_against"].items() if v > 0 and j.endswith("_knee")}
    if against:
        raise RetargetError(f"{clip.name}: the robot's " + ", ".join(f"{j} in {100 * v:.1f}% of the frames"
                                                                      for j, v in against.items())
                            + " would bend against the person's (a retargeting fault; please report it)",
                            source=clip.source)


def _report(clip, t, q, q_raw, hum, limbs, extra):
    """:func:`motion_report` with ``bent_against``, ``trunk`` and ``not_reproduced``; a knee bent against
    the person's is refused."""
    def at_out_vec(v):
        return _unit(np.column_stack([np.interp(t, clip.t, v[:, i]) for i in range(3)]))

    rep = motion_report(t, q, q_raw)
    rep["bent_against"] = bent_against(q, {j: (at_out_vec(a), at_out_vec(b_)) for j, (a, b_) in limbs.items()})
    _check_bends(clip, rep)
    rep["trunk"] = {k: [float(hum[k].min()), float(hum[k].max())]
                    for k in ("trunk_bend", "trunk_side_bend", "trunk_twist")}
    rep["not_reproduced"] = {
        "trunk_deg": "chest relative to pelvis (the robot has no waist): ranges above",
        "foot_yaw_deg": {s: [float(extra[f"{s}_foot_yaw_deg"].min()), float(extra[f"{s}_foot_yaw_deg"].max())]
                         for s in "lr"},
        "arm_near_singularity_share": {s: extra[f"{s}_arm_singular_share"] for s in "lr"},
    }
    return rep


def retarget(clip, *, rate_hz: float = 50.0, cutoff_hz: float = 8.0, axes=None, frame=None) -> Retargeted:
    """Map a human motion-capture clip onto the KHR-2HV's 17 joints.

    Parameters
    ----------
    clip : imitlab.io.mocap.MocapClip
        Forward kinematics of the trial, with ``roles`` naming pelvis, chest, head and each
        limb's bones.
    rate_hz : float
        Output rate (50 Hz).
    cutoff_hz : float
        Cut-off of the zero-phase 4th-order Butterworth low-pass applied to the joint angles.
    axes : ndarray (3, 3), optional
        The skeleton's rest axes → robot axes, if known (CMU's: :data:`CMU_TO_ROBOT`).
    frame : imitlab.bodyframe.PersonFrame, optional
        The person's frame; default :func:`imitlab.bodyframe.person_frame` of the clip (found from the
        data).  Its ``rest`` gives the axes; it is kept in ``info["frame"]``.

    Returns
    -------
    Retargeted
    """
    _check_rates(clip, rate_hz, cutoff_hz)
    b = _bones(clip)
    if axes is None:
        frame = frame or person_frame(clip)
        axes = frame.rest
    fr = _BodyFrames(clip, b, np.asarray(axes, float))
    ang, human, limbs, extra = {}, {}, {}, {}  # joint → radians (its own value); the person's angles
    for side in "lr":
        _arm(fr, side, ang, human, limbs, extra)
        _leg_angles(fr, side, ang, human, limbs, extra)
    twist, bend, side_bend = _head_and_trunk(fr, ang)
    q_fine = _low_pass(_joint_values(ang, clip.n_frames), cutoff_hz, clip.rate_hz)
    # resample at rate_hz, then clip at the limits
    n_out = int(math.floor(clip.duration * rate_hz + 1e-9)) + 1
    t = np.arange(n_out) / rate_hz
    q_raw = np.column_stack([np.interp(t, clip.t, q_fine[:, k]) for k in range(q_fine.shape[1])])
    lo, hi = limit_arrays(JOINT_NAMES)
    q = np.clip(q_raw, lo, hi)
    hum = {k: np.interp(t, clip.t, v) for k, v in human.items()}
    hum.update({"trunk_bend": np.interp(t, clip.t, np.degrees(bend)),
                "trunk_side_bend": np.interp(t, clip.t, np.degrees(side_bend)),
                "trunk_twist": np.interp(t, clip.t, np.degrees(twist))})
    rep = _report(clip, t, q, q_raw, hum, limbs, extra)
    return Retargeted(clip.name, t, q, q_raw, clip.t, q_fine, hum, rep, float(rate_hz),
                      {"cutoff_hz": cutoff_hz, "source": clip.source, "frame": frame})


# -- rhythmic segments live in imitlab.cycles; the old names still import from here
_CYCLES = ("rhythmic_motion", "find_period", "MAX_STRETCH", "CLOSURE_DEG")


def __getattr__(name):
    if name in _CYCLES:
        from .cycles import CLOSURE_DEG, MAX_STRETCH, find_period, rhythmic_motion

        return {"rhythmic_motion": rhythmic_motion, "find_period": find_period, "MAX_STRETCH": MAX_STRETCH,
                "CLOSURE_DEG": CLOSURE_DEG}[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
