"""The balance step in meshcat: the centre of mass on the floor and the support polygon, beside the
person's skeleton, with a before/after toggle ("retargeted only" against "balanced").

:class:`BalanceView` draws, under the robot, its support polygon (the soles on the floor, a green
loop) and its centre of mass projected on the floor (a red disc, with a line down from the CoM).
:class:`BalancePlayer` is one player for the robot, the skeleton and the view: an exercise dropdown,
the toggle, play and a frame slider.  The data come from :func:`imitlab.course.nb10.balance_segments`
(performances in physics, :func:`imitlab.balance.support_track`).
"""

from __future__ import annotations

import ipywidgets as W
import meshcat.geometry as g
import numpy as np

from ..joints import JOINT_NAMES
from .widgets import guarded, show_ok

__all__ = ["BalanceView", "BalancePlayer", "MODES"]

_LIFT = 0.009

#: The toggle's two positions.
MODES = ("retargeted only", "balanced")


class BalanceView:
    """The support polygon and the CoM's projection on the floor, in a RobotViewer's scene.

    Parameters
    ----------
    viewer : RobotViewer or None
        None draws nothing (for tests); :meth:`set` still returns what it would draw.
    offset : array_like (3,), optional
        The robot's place in the scene; default the viewer's first robot's.
    """

    def __init__(self, viewer, offset=None, *, path: str = "/imitlab/balance"):
        self.viewer, self.path = viewer, path
        if offset is None:
            offset = viewer._offsets[viewer.robots[0]] if viewer is not None else (0.0, 0.0, 0.0)
        self.offset = np.asarray(offset, float)
        if viewer is not None:
            vis = viewer.vis
            vis[f"{path}/com"].set_object(g.Cylinder(0.002, 0.011), g.MeshLambertMaterial(color=0xD62728))
            vis[f"{path}/com_line"].set_object(
                g.LineSegments(g.PointsGeometry(np.array([[0, 0, 0], [0, 0, 1]], dtype=np.float32).T),
                               g.LineBasicMaterial(color=0xD62728)))

    def set(self, com_xyz, polygon) -> dict:
        """Show the CoM (x, y, z in the scene) and the polygon ((n, 2) on the floor, in the scene).

        Returns the drawn points: ``com`` (3,), ``polygon`` (n + 1, 3, closed), ``inside`` (bool).
        """
        com = np.asarray(com_xyz, float)
        poly = np.asarray(polygon, float).reshape(-1, 2)
        # drawn just above the soles (7.8 mm thick), so that the feet do not hide it
        loop = np.column_stack([poly, np.full(len(poly), _LIFT)]) if len(poly) else np.zeros((0, 3))
        if len(loop):
            loop = np.vstack([loop, loop[:1]])
        inside = bool(len(poly) >= 3 and _inside(com[:2], poly))
        if self.viewer is not None:
            vis = self.viewer.vis
            T = np.eye(4)
            T[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # meshcat's cylinder is along y: stand it up
            T[:3, 3] = [com[0], com[1], _LIFT + 0.001]
            vis[f"{self.path}/com"].set_transform(T)
            L = np.eye(4)
            L[2, 2] = max(com[2], 1e-6)
            L[:3, 3] = [com[0], com[1], 0.0]
            vis[f"{self.path}/com_line"].set_transform(L)
            node = vis[f"{self.path}/polygon"]
            if len(loop) >= 2:
                node.set_object(g.Line(g.PointsGeometry(loop.T.astype(np.float32)),
                                       g.LineBasicMaterial(color=0x2CA02C if inside else 0xFF7F0E, linewidth=3)))
            else:
                node.delete()
        return {"com": com, "polygon": loop, "inside": inside}


def _inside(p, poly) -> bool:
    a, b = poly, np.roll(poly, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
    return bool(np.all(cross >= 0) or np.all(cross <= 0))


class BalancePlayer:
    """One player for the robot (in physics), the person's skeleton and the balance view.

    Parameters
    ----------
    segments : dict
        Exercise → ``{"starts", "ends"`` (the skeleton, (T, B, 3)), and per mode of :data:`MODES`
        ``{"t", "q", "base", "com" ((T, 3)), "polygons", "upright"}``} (see
        :func:`imitlab.course.nb10.balance_segments`).
    viewer : RobotViewer or None
    skeleton : SkeletonView or None
    view : BalanceView or None
    """

    def __init__(self, segments: dict, viewer=None, skeleton=None, view=None, *, fps: float = 25.0):
        if not segments:
            raise ValueError("no exercises to play")
        self.segments, self.viewer, self.skeleton, self.view = segments, viewer, skeleton, view
        self.status = W.HTML()
        first = next(iter(segments))
        self.dropdown = W.Dropdown(options=list(segments), value=first, description="exercise")
        self.toggle = W.ToggleButtons(options=list(MODES), value=MODES[1], description="robot")
        self.slider = W.IntSlider(value=0, min=0, max=1, description="frame", continuous_update=True)
        self.play = W.Play(value=0, min=0, max=1, interval=int(1000 / fps), step=max(1, int(round(50 / fps))))
        W.jslink((self.play, "value"), (self.slider, "value"))
        self._select = guarded(self.status)(self.select)
        self._show = guarded(self.status)(self.show)
        self.dropdown.observe(lambda ch: self._select(ch["new"]), names="value")
        self.toggle.observe(lambda ch: self._show(self.slider.value), names="value")
        self.slider.observe(lambda ch: self._show(ch["new"]), names="value")
        self.widget = W.VBox([W.HBox([self.dropdown, self.toggle]), W.HBox([self.play, self.slider]), self.status])
        self.select(first)

    @property
    def mode(self) -> str:
        return self.toggle.value

    def select(self, name: str) -> str:
        """Switch to an exercise; returns its name."""
        if name not in self.segments:
            raise KeyError(f"unknown exercise {name!r}; exercises are {list(self.segments)}")
        self.name = name
        seg = self.segments[name]
        if self.skeleton is not None:
            self.skeleton.set_data(seg["starts"], seg["ends"])
        n = len(seg[MODES[1]]["q"])
        self.slider.max = self.play.max = n - 1
        self.slider.value = 0
        self.show(0)
        return name

    def show(self, k: int) -> dict:
        """Pose everything at frame ``k`` in the current mode; returns what the view drew."""
        seg = self.segments[self.name]
        run = seg[self.mode]
        k = int(np.clip(k, 0, len(run["q"]) - 1))
        base = np.array(run["base"][k], float)
        origin = np.asarray(run["base"][0][:2], float)
        base[:2] -= origin  # start in the robot's place; keep how it moves (or falls) from there
        if self.viewer is not None:
            self.viewer.set_pose(run["q"][k], base=base)
        if self.skeleton is not None:
            self.skeleton.set_frame(min(k, self.skeleton.n_frames - 1))
        off = self.view.offset[:2] if self.view is not None else np.zeros(2)
        com = np.array([*(run["com"][k][:2] - origin + off), run["com"][k][2]])
        poly = np.asarray(run["polygons"][k], float).reshape(-1, 2) - origin + off
        drawn = self.view.set(com, poly) if self.view is not None else {"inside": None}
        state = "CoM over the support" if drawn["inside"] else "CoM outside the support"
        verdict = "stands" if run["upright"] else "falls"
        show_ok(self.status, f"{self.name}, {self.mode} ({verdict} in physics): t = {run['t'][k]:.2f} s, "
                             f"frame {k}; {state}")
        return {"pose": dict(zip(JOINT_NAMES, run["q"][k], strict=True)), **drawn}
