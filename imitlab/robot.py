"""The KHR-2HV in MuJoCo: load the model, convert units at one boundary, forward kinematics.

Degrees are the unit of every imitlab API and data file; MuJoCo works in radians.  The only
conversion happens in :func:`to_mujoco` and :func:`from_mujoco`.  :class:`Robot` is the robot for
kinematics and statics (its model, the points that stand for a person's hands and feet, its limb
lengths, its soles and the sag of its position servos), the one the balance step and its metrics use.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .errors import DataError
from .joints import EXPECTED_JOINTS, JOINT_NAMES, SIDES, ModelError, check_joint_names, limit_arrays
from .paths import model_dir

__all__ = [
    "ModelError", "load_model", "model_joint_names", "to_mujoco", "from_mujoco",
    "forward_kinematics", "KinematicsResult", "pose_vector", "Robot", "LIMB_SITES", "SIDES",
]

#: The robot's points that stand for the person's: (site or body name, ``{s}`` the side).
LIMB_SITES = {"hand": "{s}_hand_tip", "shoulder": "{s}_upper_arm", "hip": "{s}_thigh", "ankle": "{s}_ankle",
              "foot": "{s}_foot", "sole": "{s}_sole"}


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
        raise DataError(f"q_deg must have {len(JOINT_NAMES)} columns (JOINT_NAMES order), got {q.shape[1]}")
    if not np.all(np.isfinite(q)):
        raise DataError("q_deg contains NaN or infinity")
    model = model or load_model(scene=False)  # (about 2 ms)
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


def joint_table(model: mujoco.MjModel | None = None) -> list[dict]:
    """One row per joint: number, name, parent and child body, anchor, axis, range in degrees."""
    model = model or load_model(scene=False)  # (about 2 ms)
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


def _name_id(model, kind, name) -> int:
    return mujoco.mj_name2id(model, kind, name)


class Robot:
    """The KHR-2HV for kinematics and statics: its model, the ids of the points that stand for a person's
    hands and feet (:data:`LIMB_SITES`), its limb lengths at the zero pose, its soles and the sag of its
    position servos.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The robot alone (no floor), and a data to compute in.
    adr, dof : ndarray (17,)
        qpos and dof addresses of the joints, :data:`JOINT_NAMES` order.
    site, body : dict side → dict
        Site ids (``hand``, ``sole``) and body ids (``shoulder``, ``hip``, ``ankle``, ``foot``).
    arm_len, leg_len : dict side → float
        Shoulder to hand tip, hip to ankle (m), from the model.
    sole_height, ankle_over_sole : float
        The torso's and the ankle's height over the soles standing straight (m).
    lo, hi : ndarray (17,)
        The joint limits (degrees); ``vmax`` the servo speed (rad/s).
    """

    def __init__(self, model=None):
        self.model = model or load_model(scene=False)
        m = self.model
        obj = mujoco.mjtObj
        self.adr = hinge_qpos_adr(m)
        self.dof = np.array([m.jnt_dofadr[_name_id(m, obj.mjOBJ_JOINT, n)] for n in JOINT_NAMES])
        self.site = {s: {k: _name_id(m, obj.mjOBJ_SITE, v.format(s=s))
                         for k, v in LIMB_SITES.items() if k in ("hand", "sole")} for s in SIDES}
        self.body = {s: {k: _name_id(m, obj.mjOBJ_BODY, v.format(s=s))
                         for k, v in LIMB_SITES.items() if k in ("shoulder", "hip", "ankle", "foot")} for s in SIDES}
        self.sole_geom = {s: _name_id(m, obj.mjOBJ_GEOM, f"{s}_sole_col") for s in SIDES}
        self.torso = _name_id(m, obj.mjOBJ_BODY, "torso")
        self.data = mujoco.MjData(m)
        self.lo, self.hi = limit_arrays(JOINT_NAMES)
        self.vmax = float(m.numeric("servo_max_velocity").data[0])
        self._limb_lengths()

    def _limb_lengths(self):
        """The limb lengths at the zero pose, from the model (hand tip site, body origins)."""
        m, d = self.model, self.data
        d.qpos[:] = 0
        d.qpos[3] = 1.0
        mujoco.mj_kinematics(m, d)
        self.arm_len = {s: float(np.linalg.norm(d.site_xpos[self.site[s]["hand"]] - d.xpos[self.body[s]["shoulder"]]))
                        for s in SIDES}
        self.leg_len = {s: float(np.linalg.norm(d.xpos[self.body[s]["ankle"]] - d.xpos[self.body[s]["hip"]]))
                        for s in SIDES}
        self.sole_height = float(d.xpos[self.torso][2] - d.site_xpos[self.site["l"]["sole"]][2])
        self.ankle_over_sole = float(d.xpos[self.body["l"]["ankle"]][2] - d.site_xpos[self.site["l"]["sole"]][2])

    def _subtrees(self):
        """Per joint, the bodies beyond it (17, nbody) as 0/1; with the servo gains and joint groups."""
        if not hasattr(self, "_sub"):
            m = self.model
            child = [m.jnt_bodyid[_name_id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in JOINT_NAMES]
            inside = np.zeros((len(JOINT_NAMES), m.nbody), bool)
            for j, c in enumerate(child):
                for b in range(m.nbody):
                    x = b
                    while x > 0 and x != c:
                        x = m.body_parentid[x]
                    inside[j, b] = x == c
            self._sub = inside.astype(float)
            self._kp = m.actuator_gainprm[:, 0].copy()
            self._jid = [_name_id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINT_NAMES]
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

    def pose(self, q_deg, base=None):
        """Put the robot in a pose (degrees, base) and compute its kinematics and centre of mass in
        :attr:`data`; returns :attr:`data`."""
        d = self.data
        d.qpos[:] = self.qpos(q_deg, base)
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        return d

    def sole_corners(self, data, side):
        """The four bottom corners of a sole's collision box, world frame (4, 3)."""
        g = self.sole_geom[side]
        sx, sy, sz = self.model.geom_size[g]
        R = data.geom_xmat[g].reshape(3, 3)
        c = data.geom_xpos[g]
        loc = np.array([[sx, sy, -sz], [sx, -sy, -sz], [-sx, -sy, -sz], [-sx, sy, -sz]])
        return c + loc @ R.T
