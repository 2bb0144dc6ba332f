"""The KHR-2HV performing a motion in MuJoCo physics: position servos with the real limits.

Each servo follows its target with MuJoCo's position actuator (±2 N·m) while the target itself
moves at most ``servo_max_velocity`` (7.48 rad/s, read from the model) — the KRS-788HV's speed
cap, as Webots' motor ``maxVelocity``.  Joint angles are read from the joint-position sensors.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from .errors import ConfigError
from .joints import JOINT_NAMES
from .robot import from_mujoco, hinge_qpos_adr, load_model, to_mujoco

__all__ = ["SimResult", "perform", "perform_many", "physics_check", "UPRIGHT_MIN_HEIGHT", "UPRIGHT_MAX_TILT_DEG"]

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
    base : ndarray (T, 7) or None
        The floating base: torso position (m) and orientation quaternion (w, x, y, z), for
        replaying the performance (a fall included) in a viewer.
    """

    t: np.ndarray
    q: np.ndarray
    target: np.ndarray
    torso_height: np.ndarray
    tilt_deg: np.ndarray
    base: np.ndarray | None = None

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


def _servo_commands(goals: np.ndarray, start: np.ndarray, max_step: float) -> np.ndarray:
    """The commanded angle at every physics step: the goal, approached at most ``max_step`` a step.

    ``goals`` is (steps, …) and ``start`` (…): several performances may be stacked on the last
    axes, each computed exactly as alone (the steps are elementwise)."""
    cmd = np.empty_like(goals)
    c = np.array(start, dtype=float)
    for k in range(len(goals)):
        c += np.clip(goals[k] - c, -max_step, max_step)  # the servo's speed cap
        cmd[k] = c
    return cmd


def _prepare(model, t, q_deg, joint_names, record_hz, settle_s, base0=None, *, commands: bool = True):
    """Initial state, per-step controls and the recording plan of one performance.

    ``base0``: the floating base of the first pose (e.g. imitlab.balance's, feet on the floor), or
    None for the home keyframe's.  With ``commands=False`` the control is ``(n_settle, target_0,
    goals)`` instead, for :func:`perform_many` to run the servo commands of every performance together."""
    t = np.asarray(t, float)
    q = np.asarray(q_deg, float)
    if t.ndim != 1 or q.shape != (len(t), len(joint_names)) or len(t) < 2:
        raise ConfigError(f"perform needs times (T,) and angles (T, {len(joint_names)}) with T >= 2, "
                         f"got {t.shape} and {q.shape}")
    full = np.zeros((len(t), len(JOINT_NAMES)))
    for i, n in enumerate(joint_names):
        full[:, JOINT_NAMES.index(n)] = q[:, i]
    target_rad = to_mujoco(full)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    if base0 is not None:  # the floating base of the first pose (e.g. imitlab.balance's, feet on the floor)
        data.qpos[:7] = np.asarray(base0, float)
    data.qpos[hinge_qpos_adr(model)] = target_rad[0]
    data.ctrl[:] = target_rad[0]
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    vmax = float(model.numeric("servo_max_velocity").data[0])
    h = model.opt.timestep
    n_settle = int(round(settle_s / h))
    rec_t = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * record_hz + 1e-9)) + 1) / record_hz
    steps_per_rec = max(1, int(round(1.0 / (record_hz * h))))
    step_t = t[0] + np.arange((len(rec_t) - 1) * steps_per_rec + 1) * h
    goals = np.column_stack([np.interp(step_t, t, target_rad[:, j]) for j in range(target_rad.shape[1])])
    # standing at the first target while settling, then the speed-capped servo commands
    if not commands:
        control = (n_settle, target_rad[0], goals[1:], vmax * h)
    else:
        control = np.vstack([np.broadcast_to(target_rad[0], (n_settle, len(JOINT_NAMES))),
                             _servo_commands(goals[1:], target_rad[0], vmax * h)])
    # the state after step i is output i: record after settling, then every steps_per_rec steps
    rec_idx = n_settle - 1 + np.arange(len(rec_t)) * steps_per_rec
    return state0, control, rec_t, rec_idx, from_mujoco(goals[::steps_per_rec])


def perform_many(performances, *, joint_names=JOINT_NAMES, record_hz: float = 50.0, noise_deg: float = 0.0,
                 seed: int = 0, settle_s: float = 0.5, model=None, n_threads: int = 2, bases=None) -> list:
    """:func:`perform` for several trajectories ``[(t, q_deg), …]`` at once, in parallel threads.

    MuJoCo's ``rollout`` runs every performance in C without the GIL, ``n_threads`` at a time.
    Results equal :func:`perform`'s one by one; performance b draws its sensor noise from seed + b.
    ``bases``: per performance, the floating base (x, y, z, qw, qx, qy, qz) of its first pose, or
    None for the home keyframe's (the robot standing straight).
    """
    model = model or _scene()
    if settle_s <= 0:
        raise ConfigError(f"settle_s must be positive, got {settle_s}")
    bases = [None] * len(performances) if bases is None else list(bases)
    if len(bases) != len(performances):
        raise ConfigError(f"bases has {len(bases)} entries for {len(performances)} performances")
    plans = [_prepare(model, t, q, joint_names, record_hz, settle_s, b, commands=False)
             for (t, q), b in zip(performances, bases, strict=True)]
    if not plans:
        return []
    # every performance's servo commands in one pass over the steps (padded with its last goal)
    n_goal = max(len(p[1][2]) for p in plans)
    goals = np.stack([np.vstack([p[1][2], np.broadcast_to(p[1][2][-1:], (n_goal - len(p[1][2]), p[1][2].shape[1]))])
                      for p in plans], axis=1)  # (steps, P, 17)
    cmds = _servo_commands(goals, np.stack([p[1][1] for p in plans]), plans[0][1][3])
    plans = [(p[0], np.vstack([np.broadcast_to(p[1][1], (p[1][0], len(JOINT_NAMES))), cmds[:len(p[1][2]), b]]),
              *p[2:]) for b, p in enumerate(plans)]
    n_step = max(len(p[1]) for p in plans)
    control = np.stack([np.vstack([p[1], np.broadcast_to(p[1][-1], (n_step - len(p[1]), p[1].shape[1]))])
                        for p in plans])
    datas = [mujoco.MjData(model) for _ in range(max(1, min(n_threads, len(plans))))]
    state, sensors = rollout.rollout(model, datas, np.stack([p[0] for p in plans]), control)
    sensor_adr = [model.sensor_adr[model.sensor(f"{n}_pos").id] for n in JOINT_NAMES]
    cols = [JOINT_NAMES.index(n) for n in joint_names]
    out = []
    for b, (_, _, rec_t, rec_idx, targets) in enumerate(plans):
        q = from_mujoco(sensors[b, rec_idx][:, sensor_adr])
        base = state[b, rec_idx, 1:8]  # time, then the free joint: position, quaternion (w x y z)
        quat = base[:, 3:] / np.linalg.norm(base[:, 3:], axis=1, keepdims=True)
        cos_tilt = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)  # z of the torso's z axis
        tilt = np.degrees(np.arccos(np.clip(cos_tilt, -1.0, 1.0)))
        if noise_deg > 0:
            q = q + np.random.default_rng(seed + b).normal(0.0, noise_deg, q.shape)
        out.append(SimResult(rec_t, q[:, cols], targets[:, cols], base[:, 2].copy(), tilt,
                             np.column_stack([base[:, :3], quat])))
    return out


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
    return perform_many([(t, q_deg)], joint_names=joint_names, record_hz=record_hz, noise_deg=noise_deg,
                        seed=seed, settle_s=settle_s, model=model, n_threads=1)[0]


def physics_check(motion, **kw) -> SimResult:
    """Perform a Motion in physics (no noise) and report tracking and uprightness."""
    return perform(motion.t, motion.q, joint_names=motion.joint_names, record_hz=motion.rate_hz, **kw)
