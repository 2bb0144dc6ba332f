"""The KHR-2HV performing a motion in MuJoCo physics: position servos with the real limits.

Each servo follows its target with MuJoCo's position actuator (±2 N·m) while the target itself
moves at most ``servo_max_velocity`` (7.48 rad/s, read from the model) — the KRS-788HV's speed
cap, as Webots' motor ``maxVelocity``.  Joint angles are read from the joint-position sensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .joints import JOINT_NAMES
from .robot import from_mujoco, hinge_qpos_adr, load_model, to_mujoco

__all__ = ["SimResult", "perform", "physics_check", "UPRIGHT_MIN_HEIGHT", "UPRIGHT_MAX_TILT_DEG"]

#: The robot counts as upright while its torso origin stays above this height (m) …
UPRIGHT_MIN_HEIGHT = 0.15
#: … and its torso tilts less than this (degrees).
UPRIGHT_MAX_TILT_DEG = 30.0


@dataclass
class SimResult:
    """What the simulated robot did.

    Attributes
    ----------
    t : ndarray (T,)
        Sample times, s.
    q : ndarray (T, 17)
        Joint angles read from the sensors, degrees (with the requested sensor noise).
    target : ndarray (T, 17)
        The commanded angles at the same times, degrees.
    torso_height : ndarray (T,)
        Torso origin height, m.
    tilt_deg : ndarray (T,)
        Angle between the torso's z axis and the vertical.
    """

    t: np.ndarray
    q: np.ndarray
    target: np.ndarray
    torso_height: np.ndarray
    tilt_deg: np.ndarray

    @property
    def upright(self) -> bool:
        """Torso above 0.15 m and tilted less than 30° throughout."""
        return bool(self.torso_height.min() > UPRIGHT_MIN_HEIGHT and self.tilt_deg.max() < UPRIGHT_MAX_TILT_DEG)

    @property
    def tracking_error_deg(self) -> float:
        """Mean |measured − commanded| over joints and time, degrees."""
        return float(np.mean(np.abs(self.q - self.target)))


_SCENE = None


def _scene():
    global _SCENE
    if _SCENE is None:
        _SCENE = load_model()
    return _SCENE


def perform(t, q_deg, *, joint_names=JOINT_NAMES, record_hz: float = 50.0, noise_deg: float = 0.0,
            seed: int = 0, settle_s: float = 0.5, model=None) -> SimResult:
    """Let the simulated KHR-2HV perform a trajectory, standing on the floor.

    Parameters
    ----------
    t : array_like (T,)
        Times of the targets, s.
    q_deg : array_like (T, J)
        Target angles in degrees for ``joint_names``; other joints hold 0.
    record_hz : float
        Sensor sampling rate.
    noise_deg : float
        Standard deviation of Gaussian sensor noise, degrees (potentiometer noise).
    seed : int
        Seed of the noise.
    settle_s : float
        Time standing at the first target before the motion starts.

    Returns
    -------
    SimResult, sampled at ``t[0] + k / record_hz`` over the motion's duration.
    """
    model = model or _scene()
    t = np.asarray(t, float)
    q = np.asarray(q_deg, float)
    full = np.zeros((len(t), len(JOINT_NAMES)))
    for i, n in enumerate(joint_names):
        full[:, JOINT_NAMES.index(n)] = q[:, i]
    target_rad = to_mujoco(full)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    adr = hinge_qpos_adr(model)
    data.qpos[adr] = target_rad[0]
    data.ctrl[:] = target_rad[0]
    mujoco.mj_forward(model, data)
    vmax = float(model.numeric("servo_max_velocity").data[0])
    h = model.opt.timestep
    torso = model.body("torso").id
    # settle on the floor
    for _ in range(int(round(settle_s / h))):
        mujoco.mj_step(model, data)
    rec_t = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * record_hz + 1e-9)) + 1) / record_hz
    n_rec = len(rec_t)
    out_q = np.empty((n_rec, len(JOINT_NAMES)))
    out_target = np.empty_like(out_q)
    height = np.empty(n_rec)
    tilt = np.empty(n_rec)
    cmd = target_rad[0].copy()
    sensor_adr = [model.sensor_adr[model.sensor(f"{n}_pos").id] for n in JOINT_NAMES]
    steps_per_rec = max(1, int(round(1.0 / (record_hz * h))))
    step_t = t[0] + np.arange((n_rec - 1) * steps_per_rec + 1) * h
    goals = np.column_stack([np.interp(step_t, t, target_rad[:, j]) for j in range(target_rad.shape[1])])
    k = 0
    for r in range(n_rec):
        if r > 0:
            for _ in range(steps_per_rec):
                k += 1
                cmd += np.clip(goals[k] - cmd, -vmax * h, vmax * h)  # the servo's speed cap
                data.ctrl[:] = cmd
                mujoco.mj_step(model, data)
        out_q[r] = from_mujoco(data.sensordata[sensor_adr])
        out_target[r] = from_mujoco(goals[k])
        height[r] = data.xpos[torso][2]
        zaxis = data.xmat[torso].reshape(3, 3)[:, 2]
        tilt[r] = np.degrees(np.arccos(np.clip(zaxis[2], -1.0, 1.0)))
    if noise_deg > 0:
        out_q = out_q + np.random.default_rng(seed).normal(0.0, noise_deg, out_q.shape)
    cols = [JOINT_NAMES.index(n) for n in joint_names]
    return SimResult(rec_t, out_q[:, cols], out_target[:, cols], height, tilt)


def physics_check(motion, **kw) -> SimResult:
    """Perform a Motion in physics (no noise) and report tracking and uprightness."""
    return perform(motion.t, motion.q, joint_names=motion.joint_names, record_hz=motion.rate_hz, **kw)
