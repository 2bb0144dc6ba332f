"""The human instructor in meshcat: a motion-capture skeleton as lines and spheres beside the robot.

:func:`skeleton_frames` turns a :class:`imitlab.io.mocap.MocapClip` into bone segments in the
robot's world frame (x forward, y left, z up), scaled to the robot's height and standing on the
floor; :class:`SkeletonView` draws them in a :class:`imitlab.viz.RobotViewer`'s scene;
:class:`HumanPlayer` is one player (segment dropdown, play button, frame slider) for the skeleton
and the robot together; :func:`plot_report` draws a retargeting report.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import meshcat.geometry as g
import numpy as np

from ..errors import ConfigError
from ..joints import JOINT_NAMES
from .widgets import FramePlayer, show_ok

#: CMU axes (x = subject's left, y up, z forward) to robot axes (x forward, y left, z up).
_CMU_TO_ROBOT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def skeleton_frames(clip, start: int = 0, stop: int | None = None, *, height: float = 0.34,
                    offset=(0.0, 0.3, 0.0), axes=_CMU_TO_ROBOT):
    """Bone segments of clip frames ``start:stop`` in the robot's world, metres.

    The skeleton is scaled so that its first frame is ``height`` tall (the KHR-2HV is 0.347 m),
    its lowest point over the frames touches z = 0, and its mean horizontal root position is at
    ``offset``.  Zero-length bones are dropped.

    Returns
    -------
    starts, ends : ndarray (T, B, 3)
    """
    P = np.asarray(axes, float)
    s = np.einsum("ij,tbj->tbi", P, clip.starts[start:stop])
    e = np.einsum("ij,tbj->tbi", P, clip.ends[start:stop])
    keep = clip.lengths > 0
    s, e = s[:, keep], e[:, keep]
    pts = np.concatenate([s[0], e[0]])
    tall = float(pts[:, 2].max() - pts[:, 2].min()) or 1.0
    k = height / tall
    root = s[:, 0].copy()
    shift = np.array([root[:, 0].mean(), root[:, 1].mean(), min(s[..., 2].min(), e[..., 2].min())])
    s = (s - shift) * k + np.asarray(offset, float)
    e = (e - shift) * k + np.asarray(offset, float)
    return s, e


def beside(viewer, name: str = "person") -> tuple:
    """Make room for a skeleton in a RobotViewer made with a second robot named ``name``: that
    robot's geometry is removed (its label stays) and its place is returned, for
    :func:`skeleton_frames`'s ``offset``."""
    if name not in viewer.robots:
        raise KeyError(f"the viewer has no place {name!r}; make it with RobotViewer((robot, {name!r}))")
    viewer.vis[f"/imitlab/{name}"].delete()
    return tuple(float(x) for x in viewer._offsets[name])


def _segment_matrix(a, b) -> np.ndarray:
    """A transform taking the unit segment (0,0,0)–(0,0,1) to a–b."""
    d = b - a
    n = np.linalg.norm(d)
    z = d / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = x, y, d if n > 1e-12 else 1e-6 * z, a
    return M


class SkeletonView:
    """A skeleton of lines (bones) and spheres (joints) in a RobotViewer's scene.

    Parameters
    ----------
    viewer : RobotViewer or None
        None draws nothing (for tests); :meth:`set_frame` still returns the transforms.
    starts, ends : ndarray (T, B, 3)
        From :func:`skeleton_frames`.
    path : str
        The scene node.
    """

    def __init__(self, viewer, starts, ends, *, path: str = "/imitlab/skeleton", color: int = 0xC85A00,
                 radius: float = 0.005):
        self.viewer, self.path = viewer, path
        self.set_data(starts, ends)
        if viewer is not None:
            vis = viewer.vis
            unit = g.PointsGeometry(np.array([[0, 0, 0], [0, 0, 1]], dtype=np.float32).T)
            for b in range(self.starts.shape[1]):
                vis[f"{path}/bone{b}"].set_object(g.LineSegments(unit, g.LineBasicMaterial(color=color, linewidth=3)))
                vis[f"{path}/joint{b}"].set_object(g.Sphere(radius), g.MeshLambertMaterial(color=0x333333))
            self.set_frame(0)

    def set_data(self, starts, ends) -> None:
        self.starts, self.ends = np.asarray(starts, float), np.asarray(ends, float)
        if self.starts.shape != self.ends.shape or self.starts.ndim != 3:
            raise ConfigError(f"starts and ends must be (T, B, 3), got {self.starts.shape}, {self.ends.shape}")

    @property
    def n_frames(self) -> int:
        return self.starts.shape[0]

    def transforms(self, k: int) -> dict:
        """Node path → 4x4 transform for frame ``k``."""
        k = int(np.clip(k, 0, self.n_frames - 1))
        out = {}
        for b in range(self.starts.shape[1]):
            a, e = self.starts[k, b], self.ends[k, b]
            out[f"{self.path}/bone{b}"] = _segment_matrix(a, e)
            T = np.eye(4)
            T[:3, 3] = e
            out[f"{self.path}/joint{b}"] = T
        return out

    def set_frame(self, k: int) -> dict:
        tr = self.transforms(k)
        if self.viewer is not None:
            for p, T in tr.items():
                self.viewer.vis[p].set_transform(T)
        return tr


class HumanPlayer(FramePlayer):
    """One player for the human skeleton and the robot: segment dropdown, play button, frame slider.

    Parameters
    ----------
    segments : dict of str to (Motion, starts, ends)
        Per segment the robot's motion (50 Hz) and the skeleton's frames at the same times.
    viewer : RobotViewer or None
    skeleton : SkeletonView or None
    """

    def __init__(self, segments: dict, viewer=None, skeleton=None, *, fps: float = 25.0, kind: str = "segment"):
        self.viewer, self.skeleton = viewer, skeleton
        super().__init__(segments, kind=kind, fps=fps)

    def load(self, segment) -> int:
        motion, starts, ends = segment[:3]
        if self.skeleton is not None:
            self.skeleton.set_data(starts, ends)
        return len(motion)

    def show(self, k: int) -> dict:
        """Pose the robot and the skeleton at frame ``k``; returns the robot's pose (deg)."""
        motion = self.segments[self.name][0]
        k = int(np.clip(k, 0, len(motion) - 1))
        q = motion.full()[k]
        if self.viewer is not None:
            self.viewer.set_pose(q)
        if self.skeleton is not None:
            self.skeleton.set_frame(k)
        show_ok(self.status, f"{self.name}: t = {motion.t[k]:.2f} s (frame {k} of {len(motion)})")
        return dict(zip(JOINT_NAMES, q, strict=True))


def plot_report(report: dict, *, title: str = "", axes=None):
    """Two panels: the share of frames clipped at each joint's limits, and each joint's peak speed
    against the servo's 7.48 rad/s."""
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(11, 3.4))
    ax1, ax2 = axes
    x = np.arange(len(JOINT_NAMES))
    ax1.bar(x, [100 * report["clipped"][j] for j in JOINT_NAMES], color="#c85a00")
    ax1.set_ylabel("clipped frames (%)")
    ax1.set_title(f"{title} frames outside the joint limits".strip())
    sp = [report["max_speed_deg_s"][j] for j in JOINT_NAMES]
    vmax = report["servo_max_speed_deg_s"]
    ax2.bar(x, sp, color=["#b00" if v > vmax else "#1f77b4" for v in sp])
    ax2.axhline(vmax, color="k", ls="--", lw=1, label=f"servo limit {vmax:.0f} deg/s")
    ax2.set_ylabel("peak speed (deg/s)")
    ax2.set_title(f"{title} peak joint speed".strip())
    ax2.legend(loc="upper right", fontsize=8)
    for ax in axes:
        ax.set_xticks(x)
        ax.set_xticklabels(JOINT_NAMES, rotation=75, fontsize=7)
        ax.set_xlabel("joint")
    plt.tight_layout()
    return axes


def show_figure(fig=None):
    """Display a matplotlib figure (default the current one) as a PNG image and close it, so the
    cell shows the picture and no ``<Figure …>`` text."""
    import io

    from IPython.display import Image, display

    fig = fig or plt.gcf()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    display(Image(data=buf.getvalue(), format="png"))
