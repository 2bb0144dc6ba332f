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

from ..errors import ConfigError
from ..joints import JOINT_NAMES
from ..robot import hinge_qpos_adr, load_model, pose_vector, to_mujoco
from .server import MeshcatServer

#: Height of the torso origin when standing (FACTS: about 0.209 m above the sole).
STANDING_HEIGHT = 0.209
#: Height of the top of the head when standing, m; the camera frames 0 … this.
HEAD_TOP = 0.348
_VISUAL, _COLLISION = 2, 3
#: The scene's root is lowered by this much so that the camera's orbit target (the world origin)
#: sits at the robot's middle.
_CENTRE_Z = 0.18
#: Colour of the robots' name labels: orange, neither the robot's blue shell nor its dark servos.
_LABEL_RGB = "#c85a00"
#: Vertical field of view of the camera, degrees.
CAMERA_FOV_DEG = 40.0


def _label_png(text: str) -> bytes:
    """``text`` drawn in :data:`_LABEL_RGB` on a transparent 512 x 128 PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.12, 1.28), dpi=100)
    FigureCanvasAgg(fig)
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=44, color=_LABEL_RGB, weight="bold")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", transparent=True)
    return buf.getvalue()


class _Plane(g.Geometry):
    """three.js PlaneGeometry (width along x, height along y, facing +z)."""

    def __init__(self, width: float, height: float):
        super().__init__()
        self.width, self.height = width, height

    def lower(self, object_data):
        return {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width, "height": self.height,
                "widthSegments": 1, "heightSegments": 1}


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
    labels : bool
        Write each robot's name above its head.  Seen from the front, the first robot is on the
        left.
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
                 show_collision: bool = False, static: bool | None = None, model=None,
                 labels: bool = True):
        if isinstance(robots, str):
            robots = (robots,)
        robots = tuple(robots)
        if not robots or len(set(robots)) != len(robots):
            raise ConfigError(f"robots must be distinct names, got {robots!r}")
        if layout not in ("side", "overlay"):
            raise ConfigError(f"layout must be 'side' or 'overlay', got {layout!r}")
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
            r: np.array([0.0, (spacing * (i - (n - 1) / 2)) if layout == "side" else 0.0, 0.0])
            for i, r in enumerate(robots)
        }
        self._views = []  # the W.HTML views show() made: told when the viewer closes
        self._player = None
        self._setup_scene()
        self._build(_COLLISION if show_collision else _VISUAL)
        if labels:
            self._labels()
        for r in robots:
            self.set_pose({}, robot=r)

    # -- scene -----------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        """The page that shows the scene."""
        return self._server.web_url

    def _setup_scene(self) -> None:
        """Light background, a floor under the feet, a camera framing the robots at their height.

        The root ``/imitlab`` is lowered by :data:`_CENTRE_Z`, so meshcat's orbit target (the world
        origin) is the robots' middle; the camera looks at it from the front-right, a little above.
        """
        self.vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        self.vis["/Background"].set_property("bottom_color", [0.82, 0.84, 0.88])
        self.vis["/Axes"].set_property("visible", False)
        self.vis["/Grid"].set_property("visible", False)  # meshcat's 20 m grid reads as a horizon
        self.vis["/imitlab"].set_transform(tf.translation_matrix([0.0, 0.0, -_CENTRE_Z]))
        width = max(abs(o[1]) for o in self._offsets.values())
        # the floor: a 2 mm slab whose top is the sole plane (z = 0), with a 5 cm grid on it
        fx, fy = 0.6, 0.45 + width
        floor = self.vis["/imitlab/floor"]
        floor["slab"].set_object(g.Box([2 * fx, 2 * fy, 0.002]), g.MeshLambertMaterial(color=0xE4E0D6))
        floor["slab"].set_transform(tf.translation_matrix([0.0, 0.0, -0.001]))
        xs, ys = np.arange(-fx, fx + 1e-9, 0.05), np.arange(-fy, fy + 1e-9, 0.05)
        pts = []
        for x in xs:
            pts += [[x, -fy, 0.0005], [x, fy, 0.0005]]
        for y in ys:
            pts += [[-fx, y, 0.0005], [fx, y, 0.0005]]
        floor["grid"].set_object(g.LineSegments(g.PointsGeometry(np.array(pts, dtype=np.float32).T),
                                                g.LineBasicMaterial(color=0xB9B3A5)))
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.fit(HEAD_TOP)

    def fit(self, top: float) -> None:
        """Frame the scene from the floor up to ``top`` metres (a person's raised arms or a jump beside
        the robot, say): the view is first raised (the scene lowered under the camera's target) as far
        as the floor stays in view, and only then does the camera move back, so the robot keeps its
        size wherever it can."""
        width = max(abs(o[1]) for o in self._offsets.values())
        d = 0.75 + 0.2 * width
        # the camera sits 0.93 d in front of the target, 0.33 d to the side and 0.16 d above, looking at it:
        # on the vertical through the target it sees from down·d (down < 0) up to up·d
        level, height, half = np.hypot(0.93, 0.33), 0.16, np.radians(CAMERA_FOV_DEG / 2)
        tilt = np.arctan2(height, level)
        up, down = height + level * np.tan(half - tilt), height - level * np.tan(half + tilt)
        need = top + 0.03  # a little room above
        centre = min(max(_CENTRE_Z, need - up * d), -down * d - 0.02)  # the floor (z = 0) stays in view
        d = max(d, (need - centre) / up)
        self.vis["/imitlab"].set_transform(tf.translation_matrix([0.0, 0.0, -centre]))
        cam = self.vis["/Cameras/default/rotated/<object>"]
        # meshcat's camera frame is y-up: (x, z, -y) of the world
        cam.set_property("position", [0.93 * d, 0.16 * d, 0.33 * d])
        cam.set_property("fov", CAMERA_FOV_DEG)

    def _labels(self) -> None:
        """Each robot's name above its head, facing the camera (+x)."""
        face_x = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
        for r in self.robots:
            tex = g.ImageTexture(image=g.PngImage(_label_png(r)))
            node = self.vis[f"/imitlab/labels/{r}"]
            node.set_object(_Plane(0.2, 0.05), g.MeshBasicMaterial(map=tex, transparent=True))
            T = face_x.copy()
            T[:3, 3] = self._offsets[r] + [0.0, 0.0, HEAD_TOP + 0.05]
            node.set_transform(T)

    def _build(self, group: int) -> None:
        m = self.model
        for i, r in enumerate(self.robots):
            self.vis[f"/imitlab/{r}"].delete()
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

    def _frames(self, q_deg: np.ndarray, robot: str, base=None) -> list[np.ndarray]:
        d = self._data
        d.qpos[:] = 0
        d.qpos[:7] = [0, 0, STANDING_HEIGHT, 1, 0, 0, 0] if base is None else base
        d.qpos[self._adr] = to_mujoco(q_deg)
        mujoco.mj_kinematics(self.model, d)
        out = []
        for b in range(1, self.model.nbody):
            T = np.eye(4)
            T[:3, :3] = d.xmat[b].reshape(3, 3)
            T[:3, 3] = d.xpos[b] + self._offsets[robot]
            out.append(T)
        return out

    def _bodies_of(self, robot: str) -> list[str]:
        return [f"/imitlab/{robot}/{name}" for name in self._bodies]

    def _robot(self, robot: str | None) -> str:
        robot = self.robots[0] if robot is None else robot
        if robot not in self.robots:
            raise KeyError(f"unknown robot {robot!r}; this viewer has {list(self.robots)}")
        return robot

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this RobotViewer is closed: run the cell that creates it again")

    # -- public API ------------------------------------------------------------------------------
    def set_pose(self, pose, robot: str | None = None, base=None) -> None:
        """Pose a robot.

        Parameters
        ----------
        pose : dict or array_like
            ``{joint: degrees}`` (unnamed joints are 0) or a 17-vector in JOINT_NAMES order.
        robot : str, optional
            Which robot; default the first.
        base : array_like (7,), optional
            The floating base (x, y, z, qw, qx, qy, qz), relative to the robot's place in the scene;
            default standing straight.
        """
        self._check_open()
        robot = self._robot(robot)
        q = pose_vector(pose) if isinstance(pose, dict) else np.asarray(pose, dtype=float)
        if q.shape != (len(JOINT_NAMES),) or not np.all(np.isfinite(q)):
            raise ConfigError(f"a pose needs {len(JOINT_NAMES)} finite angles, got shape {q.shape}")
        for name, T in zip(self._bodies, self._frames(q, robot, base), strict=False):
            self.vis[f"/imitlab/{robot}/{name}"].set_transform(T)

    def animate(self, motion, robot: str | None = None, *, fps: float = 25.0, play: bool = False,
                repetitions: int = 1, base: dict | None = None) -> None:
        """Load motions into the viewer's player (Play, a time slider, loop), at true time.

        The player under :meth:`show`'s view drives the scene from the kernel; the same frames
        also go to meshcat's own Animation (for :meth:`static_html`), which does not start by
        itself unless ``play``.

        Parameters
        ----------
        motion : Motion or dict of str to Motion
            One motion for ``robot``, or ``{robot: motion}`` to play several robots together.
            Anything with ``.t`` (s), ``.q`` (deg, (T, n)) and ``.joint_names`` works; missing joints
            are held at 0.
        fps : float
            Frame rate; frames are sampled at the motion's true times.
        base : dict of str to array_like (T, 7), optional
            ``{robot: [x, y, z, qw, qx, qy, qz]}`` at the motion's times: the floating base (m, and
            a unit quaternion) recorded by physics (``SimResult.base``), so a fall is replayed.
            x and y are taken relative to the first frame, so the robot starts in its place in
            the scene.  Default: standing still.
        """
        self._check_open()
        motions = motion if isinstance(motion, dict) else {self._robot(robot): motion}
        if fps <= 0:
            raise ConfigError(f"fps must be positive, got {fps}")
        base = base or {}
        frames, n_frames, t0, t_end = {}, None, None, None
        for r, m in motions.items():
            r = self._robot(r)
            t = np.asarray(m.t, dtype=float)
            q = np.asarray(m.q, dtype=float)
            cols = [list(m.joint_names).index(n) if n in m.joint_names else -1 for n in JOINT_NAMES]
            n = int(np.ceil((t[-1] - t[0]) * fps - 1e-9)) + 1  # the last frame is the motion's last instant
            tk = np.minimum(t[0] + np.arange(n) / fps, t[-1])
            rows = np.column_stack([np.interp(tk, t, q[:, c]) if c >= 0 else np.zeros(n) for c in cols])
            b = None
            if r in base:
                b = np.asarray(base[r], dtype=float)
                if b.shape != (len(t), 7):
                    raise ConfigError(f"base[{r!r}] needs shape ({len(t)}, 7), got {b.shape}")
                k = np.clip(np.searchsorted(t, tk), 0, len(t) - 1)
                b = np.column_stack([*(np.interp(tk, t, b[:, i]) for i in range(3)), b[k, 3:]])
                b[:, :2] -= b[0, :2]  # start in the robot's place in the scene; keep how it moves from there
            frames[r] = [self._frames(rows[k], r, None if b is None else b[k]) for k in range(n)]
            n_frames = n if n_frames is None else max(n_frames, n)
            t0 = t[0] if t0 is None else min(t0, t[0])
            t_end = t[-1] if t_end is None else max(t_end, t[-1])
        anim = Animation(default_framerate=fps)
        for r, fr in frames.items():
            for k, Ts in enumerate(fr):
                with anim.at_frame(self.vis, k) as frame:
                    for path, T in zip(self._bodies_of(r), Ts, strict=False):
                        frame[path].set_transform(T)
        self.vis.set_animation(anim, play=play, repetitions=repetitions)
        self.player.load(frames, n_frames, fps, t0, t_end)

    @property
    def player(self) -> Player:
        """The in-notebook player of this viewer (created on first use)."""
        if self._player is None:
            self._player = Player(self)
        return self._player

    def _show_frame(self, frames: dict, k: int) -> None:
        self._check_open()
        for r, fr in frames.items():
            Ts = fr[min(k, len(fr) - 1)]
            for path, T in zip(self._bodies_of(r), Ts, strict=False):
                self.vis[path].set_transform(T)

    def static_html(self) -> str:
        """A self-contained HTML page of the current scene (works offline)."""
        self._check_open()
        return self.vis.static_html()

    def _iframe(self, height: int) -> str:
        return (f'<div style="height:{height}px;width:100%"><iframe src="{self.url}" '
                f'style="width:100%;height:100%;border:none"></iframe></div>')

    def show(self, height: int = 420, player: bool = True):
        """The viewer for a notebook cell: the 3D view and, under it, the player.

        Returns an ipywidgets VBox holding an iframe to :attr:`url` (which says so when the
        viewer is closed) and, unless ``player=False`` (a panel with its own time slider), the
        :attr:`player`; with ``static=True`` a self-contained snapshot.
        """
        self._check_open()
        if self.static:
            return self.vis.render_static(height=height)
        import ipywidgets as W

        view = W.HTML(self._iframe(height))
        view.add_class("imitlab-view")
        self._views.append(view)
        return W.VBox([view, self.player.widget] if player else [view])

    def close(self) -> None:
        """Stop the meshcat server; safe to call twice.  Every view shown says it is closed."""
        if self._closed:
            return
        self._closed = True
        for view in self._views:
            view.value = ('<div style="padding:1em;border:1px dashed #b00;color:#b00">This 3D view is '
                          "closed (its RobotViewer was closed). Run the cell that creates the viewer "
                          "again to see the robot.</div>")
        if self._player is not None:
            self._player.disable("closed")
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


class Player:
    """ipywidgets Play linked to a time slider, looping, driving a RobotViewer's frames.

    The Play button advances the slider in the browser (``jslink``); each slider value poses
    the robots from frames computed once by :meth:`RobotViewer.animate`.  A failure (a closed
    viewer, for one) shows in the player's status line.

    Attributes
    ----------
    play : ipywidgets.Play
    time : ipywidgets.IntSlider
        The frame index; its label shows the time in seconds.
    widget : ipywidgets.HBox
    """

    def __init__(self, viewer: RobotViewer):
        import ipywidgets as W

        from .widgets import guarded

        self.viewer = viewer
        self.frames, self.fps, self.t0, self.t_end = {}, 25.0, 0.0, 0.0
        self.play = W.Play(value=0, min=0, max=0, step=1, interval=40, repeat=True, description="play",
                           disabled=True)
        self.time = W.IntSlider(value=0, min=0, max=0, description="time", readout=False,
                                continuous_update=True, disabled=True, layout=W.Layout(width="420px"))
        self.time.add_class("imitlab-player")
        self.play.add_class("imitlab-player")
        self.status = W.HTML("<i>no motion loaded: the pose is set directly</i>")
        W.jslink((self.play, "value"), (self.time, "value"))
        self._callback = guarded(self.status)(self.seek)
        self.time.observe(lambda ch: self._callback(ch["new"]), names="value")
        self.widget = W.HBox([self.play, self.time, self.status])

    def load(self, frames: dict, n_frames: int, fps: float, t0: float = 0.0, t_end: float | None = None) -> None:
        """New frames ({robot: [per-body transforms] per frame}, ``fps`` apart from ``t0``, the last at
        ``t_end``); the player rewinds to 0."""
        self.frames, self.fps, self.t0 = frames, float(fps), float(t0)
        self.t_end = self.t0 + (max(1, n_frames) - 1) / self.fps if t_end is None else float(t_end)
        self.play.playing = False
        self.play.interval = max(10, int(round(1000 / fps)))
        self.time.unobserve_all("value")
        self.time.value = 0
        self.play.value = 0
        self.time.max = self.play.max = max(0, n_frames - 1)
        self.time.observe(lambda ch: self._callback(ch["new"]), names="value")
        self.play.disabled = self.time.disabled = n_frames < 2
        self._callback(0)

    def seek(self, k: int) -> float:
        """Show frame ``k``; returns its time in seconds."""
        if not self.frames:
            raise RuntimeError("no motion loaded: call viewer.animate(motion) first")
        self.viewer._show_frame(self.frames, int(k))
        t = min(self.t0 + int(k) / self.fps, self.t_end)
        self.status.value = f"t = {t:5.2f} s of {self.t_end:.2f} s (▶ loops)"
        return t

    def disable(self, why: str) -> None:
        self.play.playing = False
        self.play.disabled = self.time.disabled = True
        self.status.value = f'<span style="color:#b00">{why}</span>'
