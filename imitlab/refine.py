"""Refining a retargeted motion toward the human's hand and ankle positions (robot layer: MuJoCo).

:func:`imitlab.retarget.retarget` copies limb *directions*.  Where the robot cannot copy a limb's
direction exactly (no upper-arm rotation, no hip yaw, clipped joints) the hand or the foot ends up
elsewhere than the person's, scaled to the robot's size.  :func:`refine_positions` moves each
frame's joint angles, with ``mujoco.minimize.least_squares``, to reduce

    Σ_hands |p_hand(q) − p_shoulder − s_arm · (human wrist − human shoulder)|²
  + Σ_feet  |p_ankle(q) − p_hip − s_leg · (human ankle − human hip)|²
  + w² · |q − q_analytic|²   (radians)

with the joint limits as bounds.  The human vectors are taken in the chest (arms) and pelvis
(legs) frames with the robot's axes, scaled by the robot's limb length over the human's (s_arm,
s_leg); the prior toward the analytic solution keeps its branch (no flips) and the parts the
positions do not see (the foot's orientation, the neck).  Degrees in and out.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import minimize

from .joints import JOINT_LIMITS_DEG, JOINT_NAMES
from .retarget import CMU_TO_ROBOT
from .robot import hinge_qpos_adr, load_model

__all__ = ["refine_positions", "HAND_TIP"]

#: The hand tip below the elbow, in the forearm's frame (FACTS: ≈ 0.07 m).
HAND_TIP = np.array([0.0, 0.0, -0.07])
_SIDES = ("l", "r")


def _human_targets(clip, t, axes):
    """Per frame and side: wrist − shoulder (chest frame) and ankle − hip (pelvis frame), unit-free."""
    P = np.asarray(axes, float)
    k = np.clip(np.round(np.asarray(t) * clip.rate_hz).astype(int), 0, clip.n_frames - 1)
    R = clip.rotations[k]
    pel, che = clip.index(clip.roles["pelvis"]), clip.index(clip.roles["chest"])
    out = {}
    for s in _SIDES:
        ua, fa = clip.index(clip.roles[f"{s}_upper_arm"]), clip.index(clip.roles[f"{s}_forearm"])
        th, sh = clip.index(clip.roles[f"{s}_thigh"]), clip.index(clip.roles[f"{s}_shank"])
        arm = clip.ends[k, fa] - clip.starts[k, ua]
        leg = clip.ends[k, sh] - clip.starts[k, th]
        out[f"{s}_hand"] = np.einsum("ij,tkj,tk->ti", P, R[:, che], arm) / (clip.lengths[ua] + clip.lengths[fa])
        out[f"{s}_ankle"] = np.einsum("ij,tkj,tk->ti", P, R[:, pel], leg) / (clip.lengths[th] + clip.lengths[sh])
    return out


class _Robot:
    def __init__(self):
        self.model = load_model(scene=False)
        self.data = mujoco.MjData(self.model)
        self.adr = hinge_qpos_adr(self.model)
        b = {n: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)
             for s in _SIDES for n in (f"{s}_upper_arm", f"{s}_forearm", f"{s}_thigh", f"{s}_ankle")}
        self.b = b
        self.data.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
        self.fk(np.zeros(len(JOINT_NAMES)))
        d = self.data
        self.arm_len = {s: float(np.linalg.norm(d.xpos[b[f"{s}_forearm"]] - d.xpos[b[f"{s}_upper_arm"]]))
                        + float(np.linalg.norm(HAND_TIP)) for s in _SIDES}
        self.leg_len = {s: float(np.linalg.norm(d.xpos[b[f"{s}_ankle"]] - d.xpos[b[f"{s}_thigh"]])) for s in _SIDES}

    def fk(self, q_rad):
        self.data.qpos[self.adr] = q_rad
        mujoco.mj_kinematics(self.model, self.data)
        d, b = self.data, self.b
        out = {}
        for s in _SIDES:
            fa = b[f"{s}_forearm"]
            out[f"{s}_hand"] = d.xpos[fa] + d.xmat[fa].reshape(3, 3) @ HAND_TIP - d.xpos[b[f"{s}_upper_arm"]]
            out[f"{s}_ankle"] = d.xpos[b[f"{s}_ankle"]] - d.xpos[b[f"{s}_thigh"]]
        return out


def refine_positions(motion, clip, *, t_clip=None, prior_weight: float = 0.05, axes=CMU_TO_ROBOT,
                     max_iter: int = 20) -> tuple[np.ndarray, dict]:
    """Least-squares refinement of hand and ankle positions, frame by frame.

    Parameters
    ----------
    motion : Motion
        The retargeted motion (17 joints, degrees), e.g. ``Retargeted.motion`` or a slice of it.
    clip : MocapClip
        The capture it came from.
    t_clip : ndarray (T,), optional
        The capture time of each motion frame (default ``motion.t``).
    prior_weight : float
        w: metres of position error worth one radian of departure from the analytic angles.
    max_iter : int
        Iterations of ``mujoco.minimize.least_squares`` per frame.

    Returns
    -------
    q : ndarray (T, 17)
        Refined angles in degrees, within the joint limits.
    report : dict
        ``hand_error_mm`` and ``ankle_error_mm`` (mean over frames and sides, at the robot's size)
        ``before`` and ``after``, and ``max_change_deg`` (largest |refined − analytic|).
    """
    rob = _Robot()
    q0 = np.radians(motion.full())
    t = motion.t if t_clip is None else np.asarray(t_clip, float)
    target = _human_targets(clip, t, axes)
    scale = {f"{s}_hand": rob.arm_len[s] for s in _SIDES} | {f"{s}_ankle": rob.leg_len[s] for s in _SIDES}
    keys = list(scale)
    lo = np.radians([JOINT_LIMITS_DEG[n][0] for n in JOINT_NAMES])
    hi = np.radians([JOINT_LIMITS_DEG[n][1] for n in JOINT_NAMES])
    out = np.empty_like(q0)
    err_before, err_after = {k: [] for k in keys}, {k: [] for k in keys}

    for f in range(len(q0)):
        goal = {k: scale[k] * target[k][f] for k in keys}
        prior = np.clip(q0[f], lo, hi)

        def residual(x, goal=goal, prior=prior):
            x = np.atleast_2d(x.T).T  # (17, n)
            cols = []
            for j in range(x.shape[1]):
                p = rob.fk(x[:, j])
                r = [p[k] - goal[k] for k in keys]
                cols.append(np.concatenate(r + [prior_weight * (x[:, j] - prior)]))
            return np.stack(cols, axis=1)

        p0 = rob.fk(prior)
        for k in keys:
            err_before[k].append(float(np.linalg.norm(p0[k] - goal[k])))
        x, _ = minimize.least_squares(prior.copy(), residual, bounds=(lo, hi), max_iter=max_iter,
                                      verbose=minimize.Verbosity.SILENT)
        out[f] = x
        p1 = rob.fk(x)
        for k in keys:
            err_after[k].append(float(np.linalg.norm(p1[k] - goal[k])))
    q = np.degrees(out)
    rep = {"hand_error_mm": {"before": 1000 * float(np.mean(err_before["l_hand"] + err_before["r_hand"])),
                             "after": 1000 * float(np.mean(err_after["l_hand"] + err_after["r_hand"]))},
           "ankle_error_mm": {"before": 1000 * float(np.mean(err_before["l_ankle"] + err_before["r_ankle"])),
                              "after": 1000 * float(np.mean(err_after["l_ankle"] + err_after["r_ankle"]))},
           "max_change_deg": float(np.max(np.abs(q - np.degrees(np.clip(q0, lo, hi)))))}
    return q, rep
