"""RobotViewer: the KHR-2HV in the browser through meshcat.

The scene is built from the compiled MuJoCo model's geoms, so what you see is what the physics
uses.  Poses and trajectories are given in degrees (``{joint: deg}`` or (T, 17) arrays in
:data:`imitlab.JOINT_NAMES` order) and posed by MuJoCo forward kinematics.
"""

from __future__ import annotations

import contextlib
import io
import os

import meshcat
import meshcat.geometry as g
import meshcat.transformations as tf
import mujoco
import numpy as np
from meshcat.animation import Animation

from ..joints import JOINT_NAMES
from ..robot import hinge_qpos_adr, load_model, pose_vector, to_mujoco
from .server import MeshcatServer

#: Height of the torso origin when standing (FACTS: about 0.209 m above the sole).
STANDING_HEIGHT = 0.209
_VISUAL, _COLLISION = 2, 3


def _rgba_hex(rgba) -> int:
    r, g_, b = (int(round(255 * float(c))) for c in rgba[:3])
    return (r << 16) | (g_ << 8) | b


def _geom_geometry(gtype: int, size) -> g.Geometry | None:
    size = [float(x) for x in size]
    if gtype == mujoco.mjtGeom.mjGEOM_BOX:
        return g.Box([2 * x for x in size])
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return g.Cylinder(height=2 * size[1], radius=size[0])
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return g.Cylinder(height=2 * size[1] + 2 * size[0], radius=size[0])
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return g.Sphere(size[0])
    if gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return g.Ellipsoid(size)
    return None


# three.js cylinders run along y; MuJoCo's along z.
_Y_TO_Z = tf.rotation_matrix(np.pi / 2, [1, 0, 0])


def _local_transform(pos, quat, gtype) -> np.ndarray:
    T = tf.quaternion_matrix(quat)  # (w, x, y, z), as MuJoCo stores it
    T[:3, 3] = pos
    if gtype in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
        T = T @ _Y_TO_Z
    return T


class RobotViewer:
    """One or two KHR-2HVs in a meshcat scene served on 127.0.0.1.

    Parameters
    ----------
    robots : sequence of str
        Names of the robots in the scene, e.g. ``("instructor", "imitator")``.  Every robot after
        the first is drawn translucent.
    layout : {"side", "overlay"}
        Side by side (``spacing`` apart along y) or at the same place.
    spacing : float
        Distance between robots in metres for ``layout="side"``.
    show_collision : bool
        Draw the collision boxes (group 3) instead of the visual geoms (group 2).
    static : bool, optional
        Make :meth:`show` embed a self-contained snapshot instead of an iframe to the server; for
        a remote kernel whose server the browser cannot reach.  Default from the environment
        variable ``IMITLAB_VIEWER_STATIC``.

    Attributes
    ----------
    url : str
        The viewer page to open (http://127.0.0.1:PORT/static/).
    """

    def __init__(self, robots=("robot",), *, layout: str = "side", spacing: float = 0.3,
                 show_collision: bool = False, static: bool | None = None, model=None):
        if isinstance(robots, str):
            robots = (robots,)
        robots = tuple(robots)
        if not robots or len(set(robots)) != len(robots):
            raise ValueError(f"robots must be distinct names, got {robots!r}")
        if layout not in ("side", "overlay"):
            raise ValueError(f"layout must be 'side' or 'overlay', got {layout!r}")
        self.robots = robots
        self.layout = layout
        self.static = (os.environ.get("IMITLAB_VIEWER_STATIC", "") not in ("", "0")) if static is None else static
        self.model = model or load_model(scene=False)
        self._data = mujoco.MjData(self.model)
        self._adr = hinge_qpos_adr(self.model)
        self._bodies = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, b)
                        for b in range(1, self.model.nbody)]
        self._server = MeshcatServer()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.vis = meshcat.Visualizer(zmq_url=self._server.zmq_url)
        except Exception:
            self._server.close()
            raise
        self._closed = False
        n = len(robots)
        self._offsets = {
            r: np.array([0.0, (spacing * ((n - 1) / 2 - i)) if layout == "side" else 0.0, 0.0])
            for i, r in enumerate(robots)
        }
        self._setup_scene()
        self._build(_COLLISION if show_collision else _VISUAL)
        for r in robots:
            self.set_pose({}, robot=r)

    # -- scene -----------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The page that shows the scene."""
        return self._server.web_url

    def _setup_scene(self) -> None:
        """Light background, no axes, a camera framing the robots at their height."""
        self.vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        self.vis["/Background"].set_property("bottom_color", [0.82, 0.84, 0.88])
        self.vis["/Axes"].set_property("visible", False)
        width = max(abs(o[1]) for o in self._offsets.values())
        self.vis["/Cameras/default"].set_transform(tf.translation_matrix([0.0, 0.0, 0.16]))
        # meshcat's camera frame is y-up: (forward, up, left) seen from the robot's front-left.
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.75 + 1.2 * width, 0.12, 0.3 + 0.6 * width])

    def _build(self, group: int) -> None:
        m = self.model
        self.vis["/imitlab"].delete()
        for i, r in enumerate(self.robots):
            opacity = 1.0 if i == 0 else 0.45
            for gid in range(m.ngeom):
                body = m.geom_bodyid[gid]
                if body == 0 or m.geom_group[gid] != group:
                    continue
                geom = _geom_geometry(m.geom_type[gid], m.geom_size[gid])
                if geom is None:
                    continue
                matid = m.geom_matid[gid]
                rgba = m.mat_rgba[matid] if matid >= 0 else m.geom_rgba[gid]
                alpha = opacity * float(rgba[3])
                mat = g.MeshLambertMaterial(color=_rgba_hex(rgba), opacity=alpha,
                                            transparent=bool(alpha < 1.0))
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, gid) or f"geom{gid}"
                node = self.vis[f"/imitlab/{r}/{self._bodies[body - 1]}/{name}"]
                node.set_object(geom, mat)
                node.set_transform(_local_transform(m.geom_pos[gid], m.geom_quat[gid], m.geom_type[gid]))

    def _frames(self, q_deg: np.ndarray, robot: str) -> list[np.ndarray]:
        d = self._data
        d.qpos[:] = 0
        d.qpos[:7] = [0, 0, STANDING_HEIGHT, 1, 0, 0, 0]
        d.qpos[self._adr] = to_mujoco(q_deg)
        mujoco.mj_kinematics(self.model, d)
        out = []
        for b in range(1, self.model.nbody):
            T = np.eye(4)
            T[:3, :3] = d.xmat[b].reshape(3, 3)
            T[:3, 3] = d.xpos[b] + self._offsets[robot]
            out.append(T)
        return out

    def _robot(self, robot: str | None) -> str:
        robot = self.robots[0] if robot is None else robot
        if robot not in self.robots:
            raise KeyError(f"unknown robot {robot!r}; this viewer has {list(self.robots)}")
        return robot

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this RobotViewer is closed")

    # -- public API ------------------------------------------------------------------------------
    def set_pose(self, pose, robot: str | None = None) -> None:
        """Pose a robot.

        Parameters
        ----------
        pose : dict or array_like
            ``{joint: degrees}`` (unnamed joints are 0) or a 17-vector in JOINT_NAMES order.
        robot : str, optional
            Which robot; default the first.
        """
        self._check_open()
        robot = self._robot(robot)
        q = pose_vector(pose) if isinstance(pose, dict) else np.asarray(pose, dtype=float)
        if q.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(q)):
            raise ValueError(f"a pose needs {len(JOINT_NAMES)} finite angles, got shape {q.shape}")
        for name, T in zip(self._bodies, self._frames(q, robot), strict=False):
            self.vis[f"/imitlab/{robot}/{name}"].set_transform(T)

    def animate(self, motion, robot: str | None = None, *, fps: float = 30.0, play: bool = True,
                repetitions: int = 1) -> None:
        """Play motions with meshcat's Animation at true time.

        Parameters
        ----------
        motion : Motion or dict of str to Motion
            One motion for ``robot``, or ``{robot: motion}`` to play several robots together.
            Anything with ``.t`` (s), ``.q`` (deg, (T, n)) and ``.joint_names`` works; missing joints
            are held at 0.
        fps : float
            Frame rate of the animation; frames are sampled at the motion's true times.
        """
        self._check_open()
        motions = motion if isinstance(motion, dict) else {self._robot(robot): motion}
        if fps <= 0:
            raise ValueError(f"fps must be positive, got {fps}")
        anim = Animation(default_framerate=fps)
        for r, m in motions.items():
            r = self._robot(r)
            t = np.asarray(m.t, dtype=float)
            q = np.asarray(m.q, dtype=float)
            cols = [list(m.joint_names).index(n) if n in m.joint_names else -1 for n in JOINT_NAMES]
            n_frames = int(np.floor((t[-1] - t[0]) * fps)) + 1
            for k in range(n_frames):
                tk = t[0] + k / fps
                row = np.array([np.interp(tk, t, q[:, c]) if c >= 0 else 0.0 for c in cols])
                with anim.at_frame(self.vis, k) as frame:
                    for name, T in zip(self._bodies, self._frames(row, r), strict=False):
                        frame[f"/imitlab/{r}/{name}"].set_transform(T)
        self.vis.set_animation(anim, play=play, repetitions=repetitions)

    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (works offline)."""
        self._check_open()
        return self.vis.static_html()

    def show(self, height: int = 420):
        """Display the viewer in a notebook cell.

        Returns an iframe to :attr:`url`, or with ``static=True`` a self-contained snapshot.
        """
        from IPython.display import HTML

        self._check_open()
        if self.static:
            return self.vis.render_static(height=height)
        return HTML(
            f'<div style="height:{height}px;width:100%"><iframe src="{self.url}" '
            f'style="width:100%;height:100%;border:none"></iframe></div>'
        )

    def close(self) -> None:
        """Stop the meshcat server; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        try:
            self.vis.window.zmq_socket.close(linger=0)
        finally:
            self._server.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        state = "closed" if self._closed else self.url
        return f"<RobotViewer {list(self.robots)} {state}>"
