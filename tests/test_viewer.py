"""The meshcat RobotViewer: loopback only, built from the model, cleaned up, seen in a browser."""

import urllib.request

import numpy as np
import psutil
import pytest

from imitlab.motion import Motion
from imitlab.viz import RobotViewer
from imitlab.viz.server import MeshcatServer

from .browser import robot_pixels, screenshot


def scene_commands(html):
    """Decode the meshcat commands embedded in a static page."""
    import base64
    import re

    import umsgpack
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


@pytest.fixture
def viewer():
    v = RobotViewer()
    yield v
    v.close()


def _listening_addresses(pid):
    return {c.laddr.ip for c in psutil.Process(pid).net_connections(kind="inet") if c.status == "LISTEN"}


def test_server_listens_on_loopback_only(viewer):
    addrs = _listening_addresses(viewer._server.pid)
    assert addrs == {"127.0.0.1"}
    assert viewer.url.startswith("http://127.0.0.1:")
    page = urllib.request.urlopen(viewer.url, timeout=10).read()
    assert b"<html" in page.lower()


def test_close_kills_the_server_and_is_idempotent():
    v = RobotViewer()
    pid = v._server.pid
    assert psutil.pid_exists(pid)
    v.close()
    v.close()
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    with pytest.raises(RuntimeError, match="closed"):
        v.set_pose({})


def test_server_is_killed_when_dropped():
    srv = MeshcatServer()
    proc = psutil.Process(srv.pid)
    del srv
    import gc
    gc.collect()
    proc.wait(timeout=5)


def test_scene_is_built_from_model_geoms(viewer):
    import mujoco
    m = viewer.model
    n_visual = sum(1 for g in range(m.ngeom) if m.geom_group[g] == 2 and m.geom_bodyid[g] > 0)
    cmds = scene_commands(viewer.static_html())
    objects = {c["path"].rsplit("/", 1)[-1] for c in cmds if c["type"] == "set_object"
               and not c["path"].startswith(("/imitlab/floor/", "/imitlab/labels/"))}
    expected = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom)
                if m.geom_group[g] == 2 and m.geom_bodyid[g] > 0}
    assert objects == expected
    assert n_visual >= 30


def test_bad_pose_and_robot_names(viewer):
    with pytest.raises(KeyError, match="unknown joint"):
        viewer.set_pose({"tail": 3})
    with pytest.raises(KeyError, match="unknown robot"):
        viewer.set_pose({}, robot="nobody")
    with pytest.raises(ValueError, match="17 finite"):
        viewer.set_pose(np.full(17, np.nan))
    with pytest.raises(ValueError, match="layout"):
        RobotViewer(layout="stacked")


def test_two_robots_and_animation():
    with RobotViewer(("instructor", "imitator"), layout="overlay") as v:
        t = np.arange(0, 1.0, 0.02)
        q = np.zeros((len(t), 17))
        q[:, 1] = 90 * np.sin(2 * np.pi * t) ** 2
        m = Motion("wave", t, q)
        v.animate({"instructor": m, "imitator": m})
        cmds = scene_commands(v.static_html())
        anims = [c for c in cmds if c["type"] == "set_animation"]
        assert len(anims) == 1
        clips = anims[0]["animations"]
        paths = {c["path"] for c in clips}
        assert any("/instructor/" in p for p in paths) and any("/imitator/" in p for p in paths)
        fps = clips[0]["clip"]["fps"]
        times = [k["time"] for k in clips[0]["clip"]["tracks"][0]["keys"]]
        # true time: the last frame sits at the motion's last time
        assert times[-1] / fps == pytest.approx(t[-1], abs=1 / fps)


def test_show_returns_iframe_or_static(viewer):
    view = viewer.show()
    assert viewer.url in view.children[0].value
    viewer.static = True
    assert "srcdoc" in viewer.show().data


def test_a_closed_viewer_says_so_in_its_view():
    v = RobotViewer()
    view = v.show().children[0]
    v.close()
    assert "closed" in view.value and v.url not in view.value
    assert v.player.play.disabled


def test_player_poses_the_frame_its_slider_shows():
    with RobotViewer(("instructor", "imitator")) as v:
        t = np.arange(0, 1.0, 0.02)
        q = np.zeros((len(t), 17))
        q[:, 1] = 90 * t
        v.animate({"instructor": Motion("ramp", t, q)}, fps=10)
        p = v.player
        # 0 … 0.9 s every 0.1 s, and the motion's last instant, 0.98 s (the player ends where the motion does)
        assert p.time.max == 10 and p.play.repeat and not p.play.playing
        p.time.value = 10
        assert "t =  0.98 s of 0.98 s" in p.status.value
        sent = []
        v.vis = _Recorder(v.vis, sent)
        p.time.value = 5
        assert "t =  0.50 s" in p.status.value
        frame5 = v.player.frames["instructor"][5]
        arm = v._bodies.index("l_upper_arm") if "l_upper_arm" in v._bodies else 1
        assert any(np.allclose(T, frame5[arm]) for path, T in sent if path.endswith("/" + v._bodies[arm]))
        v.close()
        p.time.value = 6  # a closed viewer: the message shows in the player, nothing raises
        assert "closed" in p.status.value


class _Recorder:
    """Stands in for meshcat's Visualizer: records set_transform calls."""

    def __init__(self, vis, sent):
        self._vis, self._sent, self._path = vis, sent, None

    def __getitem__(self, path):
        rec = _Recorder(self._vis, self._sent)
        rec._path = path
        return rec

    def set_transform(self, T):
        self._sent.append((self._path, np.asarray(T)))

    def __getattr__(self, name):
        return getattr(self._vis, name)


class _Camera(_Recorder):
    """Records set_transform and set_property calls."""

    def __getitem__(self, path):
        rec = _Camera(self._vis, self._sent)
        rec._path = path
        return rec

    def set_property(self, key, value):
        self._sent.append((self._path, key, value))


def _framing(v, top):
    sent = []
    v.vis = _Camera(v.vis, sent)
    v.fit(top)
    root = next(T for p, *rest in sent if p == "/imitlab" for T in rest)
    pos = next(val for p, *rest in sent if p.endswith("<object>") and rest[0] == "position" for val in rest[1:])
    return -root[2, 3], np.array(pos)


def test_the_view_fits_what_stands_above_the_robot():
    """A person's raised arms beside the robot: the view rises before the camera moves back (the robot
    keeps its size); the floor stays in view; only far above does the camera move back."""
    from imitlab.viz.viewer import HEAD_TOP
    with RobotViewer(("robot", "person")) as v:
        centre0, cam0 = _framing(v, HEAD_TOP)
        centre, cam = _framing(v, 0.485)  # a jog of CMU trial 13_30, scaled to the robot
        assert centre > centre0 and np.allclose(cam, cam0)
        high, far = _framing(v, 1.0)
        assert np.linalg.norm(far) > 1.5 * np.linalg.norm(cam0) and high >= centre
        level, height = np.hypot(far[0], far[2]), far[1]  # meshcat's frame is y-up
        bottom = height - level * np.tan(np.arctan2(height, level) + np.radians(20.0))
        assert high + bottom < 0, "the floor left the view"


def test_sole_on_the_floor_and_instructor_on_the_left():
    with RobotViewer(("instructor", "imitator")) as v:
        import mujoco
        v._frames(np.zeros(17), "instructor")
        soles = [v._data.site_xpos[mujoco.mj_name2id(v.model, mujoco.mjtObj.mjOBJ_SITE, s)][2]
                 for s in ("l_sole", "r_sole")]
        assert max(abs(z) for z in soles) < 2e-3  # the floor's top is z = 0
        # seen from the front (the camera is at +x), the robot's right (-y) is the viewer's left
        assert v._offsets["instructor"][1] < v._offsets["imitator"][1]


@pytest.mark.browser
def test_browser_shows_robot_and_changes_when_a_joint_moves(chromium, tmp_path):
    with RobotViewer() as v:
        before = screenshot(chromium, v.url, tmp_path / "before.png")
        mask = robot_pixels(before)
        h, w = mask.shape
        centre = mask[h // 6: 5 * h // 6, w // 3: 2 * w // 3]
        assert centre.mean() > 0.03, f"too few robot-coloured pixels: {centre.mean():.3f}"
        assert mask[:, : w // 6].mean() < 0.01  # the edges are background
        v.set_pose({"l_shoulder_roll": 90, "r_shoulder_roll": -90, "neck_yaw": 45})
        after = screenshot(chromium, v.url, tmp_path / "after.png")
    changed = np.any(np.abs(before.astype(int) - after.astype(int)) > 40, axis=-1)
    assert changed.mean() > 0.005, f"screenshot hardly changed: {changed.mean():.4f}"


def test_replay_with_a_floating_base_moves_the_torso():
    with RobotViewer(("imitator",)) as v:
        t = np.arange(0, 1.0, 0.1)
        q = np.zeros((len(t), 17))
        base = np.zeros((len(t), 7))
        base[:, 0] = 0.5 + 0.1 * t  # drifting forward from x = 0.5
        base[:, 2] = 0.209 - 0.1 * t  # and sinking
        base[:, 3] = 1.0
        v.animate({"imitator": Motion("fall", t, q)}, fps=10, base={"imitator": base})
        torso = v._bodies.index("torso") if "torso" in v._bodies else 0
        first, last = v.player.frames["imitator"][0][torso], v.player.frames["imitator"][-1][torso]
        assert first[0, 3] == pytest.approx(0.0, abs=1e-9)  # starts in its place
        assert last[0, 3] == pytest.approx(0.09, abs=1e-6) and last[2, 3] == pytest.approx(0.209 - 0.09, abs=1e-6)
        with pytest.raises(ValueError, match="shape"):
            v.animate({"imitator": Motion("fall", t, q)}, base={"imitator": base[:3]})
