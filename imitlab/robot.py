"""The KHR-2HV in MuJoCo: load the model, convert units at one boundary, forward kinematics.

Degrees are the unit of every imitlab API and data file; MuJoCo works in radians.  The only
conversion happens in :func:`to_mujoco` and :func:`from_mujoco`.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .joints import EXPECTED_JOINTS, JOINT_NAMES, ModelError, check_joint_names
from .paths import model_dir

__all__ = [
    "ModelError", "load_model", "model_joint_names", "to_mujoco", "from_mujoco",
    "forward_kinematics", "KinematicsResult", "pose_vector",
]


def scene_path() -> Path:
    """Path of ``scene.xml`` (robot, floor, light, camera)."""
    return model_dir() / "scene.xml"


def robot_path() -> Path:
    """Path of ``khr2hv.xml`` (the robot alone)."""
    return model_dir() / "khr2hv.xml"


def model_joint_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of the model's hinge joints, in model order."""
    return tuple(
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    )


def load_model(path: str | Path | None = None, *, scene: bool = True) -> mujoco.MjModel:
    """Compile the KHR-2HV model and check its joints.

    Parameters
    ----------
    path : path-like, optional
        An MJCF file.  Default: ``scene.xml`` (``scene=True``) or ``khr2hv.xml``.
    scene : bool
        With no ``path``: load the scene with floor and light, or the robot alone.

    Returns
    -------
    mujoco.MjModel

    Raises
    ------
    ModelError
        Naming the file: it is missing, does not compile, or its hinge joints or actuators are not
        the 17 expected ones in order.
    """
    path = Path(path) if path is not None else (scene_path() if scene else robot_path())
    if not path.is_file():
        raise ModelError(f"{path}: robot model file not found")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelError(f"{path}: MuJoCo could not compile the model: {exc}") from None
    names = model_joint_names(model)
    check_joint_names(names, path, EXPECTED_JOINTS)
    act = tuple(
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0])
        for i in range(model.nu)
    )
    if act != names:
        raise ModelError(f"{path}: actuators must drive the joints in joint order; got {list(act)}")
    return model


def hinge_qpos_adr(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of the hinge joints, in :data:`JOINT_NAMES` order."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
    return model.jnt_qposadr[ids]


def to_mujoco(q_deg) -> np.ndarray:
    """Degrees (imitlab) to radians (MuJoCo).  The one place the conversion happens."""
    return np.deg2rad(np.asarray(q_deg, dtype=float))


def from_mujoco(q_rad) -> np.ndarray:
    """Radians (MuJoCo) to degrees (imitlab)."""
    return np.rad2deg(np.asarray(q_rad, dtype=float))


def pose_vector(pose: dict[str, float] | None = None) -> np.ndarray:
    """A 17-vector in degrees from ``{joint: degrees}``; unnamed joints are 0.

    Raises
    ------
    KeyError
        For a name that is not a KHR-2HV joint, listing the valid names.
    """
    q = np.zeros(len(JOINT_NAMES))
    for name, val in (pose or {}).items():
        if name not in JOINT_NAMES:
            raise KeyError(f"unknown joint {name!r}; joints are {list(JOINT_NAMES)}")
        q[JOINT_NAMES.index(name)] = float(val)
    return q


class KinematicsResult:
    """Body frames of a trajectory: ``pos`` (T, n_bodies, 3) in metres, ``rot`` (T, n_bodies, 3, 3).

    Frames are in the torso frame (torso origin at 0, no rotation) unless a base was given.
    """

    def __init__(self, body_names, pos, rot):
        self.body_names = tuple(body_names)
        self.pos = pos
        self.rot = rot

    def __getitem__(self, body: str) -> np.ndarray:
        """Positions of one body, shape (T, 3)."""
        return self.pos[:, self.body_names.index(body)]


def _robot_bodies(model):
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, model.nbody)]




def forward_kinematics(q_deg, model: mujoco.MjModel | None = None, *,
                       base_height: float = 0.0) -> KinematicsResult:
    """Forward kinematics of a whole trajectory.

    Parameters
    ----------
    q_deg : array_like, shape (T, 17) or (17,)
        Joint angles in degrees, :data:`JOINT_NAMES` order.
    model : mujoco.MjModel, optional
        Default: the robot model (no scene).
    base_height : float
        Height of the torso origin; 0 gives positions in the torso frame.

    Returns
    -------
    KinematicsResult
        Body origins and orientations, bodies in model order (torso first), then the model's
        sites (``l_hand_tip``, ``r_hand_tip``, ``l_sole``, ``r_sole``, ``head_top``, ...).
    """
    q = np.atleast_2d(np.asarray(q_deg, dtype=float))
    if q.shape[1] != len(JOINT_NAMES):
        raise ValueError(f"q_deg must have {len(JOINT_NAMES)} columns (JOINT_NAMES order), got {q.shape[1]}")
    if not np.all(np.isfinite(q)):
        raise ValueError("q_deg contains NaN or infinity")
    model = model or _default_robot_model()
    data = mujoco.MjData(model)
    adr = hinge_qpos_adr(model)
    names = _robot_bodies(model)
    nbody = len(names)
    names += [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
    nb = len(names)
    pos = np.empty((len(q), nb, 3))
    rot = np.empty((len(q), nb, 3, 3))
    qrad = to_mujoco(q)
    root = model.jnt_qposadr[0] if model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE else None
    for t in range(len(q)):
        data.qpos[:] = 0
        if root is not None:
            data.qpos[root:root + 7] = [0, 0, base_height, 1, 0, 0, 0]
        data.qpos[adr] = qrad[t]
        mujoco.mj_kinematics(model, data)
        pos[t, :nbody] = data.xpos[1:]
        rot[t, :nbody] = data.xmat[1:].reshape(nbody, 3, 3)
        pos[t, nbody:] = data.site_xpos
        rot[t, nbody:] = data.site_xmat.reshape(-1, 3, 3)
    return KinematicsResult(names, pos, rot)


_ROBOT_MODEL = None


def _default_robot_model():
    global _ROBOT_MODEL
    if _ROBOT_MODEL is None:
        _ROBOT_MODEL = load_model(scene=False)
    return _ROBOT_MODEL


def joint_table(model: mujoco.MjModel | None = None) -> list[dict]:
    """One row per joint: number, name, parent and child body, anchor, axis, range in degrees."""
    model = model or _default_robot_model()
    rows = []
    for k, name in enumerate(JOINT_NAMES, start=1):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        child = model.jnt_bodyid[j]
        parent = model.body_parentid[child]
        lo, hi = from_mujoco(model.jnt_range[j])
        rows.append({
            "#": k, "joint": name,
            "parent": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, parent),
            "child": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, child),
            "anchor (m)": tuple(round(float(v), 4) for v in model.body_pos[child]),
            "axis": tuple(int(round(float(v))) for v in model.jnt_axis[j]),
            "min (deg)": round(float(lo), 1), "max (deg)": round(float(hi), 1),
        })
    return rows
