"""A video beside the robot: the film's frame, the landmarks' skeleton and the KHR-2HV, scrubbed together,
and an upload box for a clip of one's own.

:class:`VideoPlayer` is the human player (:class:`~imitlab.viz.skeleton.HumanPlayer`) whose segments are (motion,
skeleton starts, ends, JPEG frames), one entry per robot frame; :class:`UploadPanel` saves an
uploaded file to a private temporary folder and hands its path to a callback, whose message (or
error, one line) it shows.
"""

from __future__ import annotations

import html
import re
import tempfile
from pathlib import Path

import ipywidgets as W
import numpy as np

from ..errors import ConfigError
from .skeleton import HumanPlayer
from .widgets import guarded, show_error, show_ok

__all__ = ["VideoPlayer", "UploadPanel", "Message"]


class Message:
    """A line in place of a panel that cannot be shown (no video here): ``widget`` to display."""

    def __init__(self, text: str):
        self.widget = W.HTML(html.escape(text))


class VideoPlayer(HumanPlayer):
    """The video's frame, the skeleton and the robot at the same instant: dropdown, play, frame slider
    (:class:`~imitlab.viz.skeleton.HumanPlayer` with the film above it).

    Parameters
    ----------
    segments : dict of str to (Motion, starts, ends, frames)
        The robot's motion, the skeleton's bones (T, B, 3) and a JPEG (bytes) per motion frame.
    viewer : RobotViewer or None
    skeleton : SkeletonView or None
    width : int
        The frame's width on the page (pixels).
    """

    def __init__(self, segments: dict, viewer=None, skeleton=None, *, width: int = 320, fps: float = 25.0):
        self.image = W.Image(format="jpeg", layout=W.Layout(width=f"{width}px"))
        super().__init__(segments, viewer, skeleton, fps=fps, kind="clip")
        self.widget = W.VBox([self.image, self.widget])

    def add(self, name: str, segment) -> None:
        """A new segment in the dropdown, shown at once."""
        self.segments[name] = segment
        self.dropdown.options = list(self.segments)
        self.dropdown.value = name

    def load(self, segment) -> int:
        motion, starts, ends, frames = segment
        if not (len(motion) == len(starts) == len(ends) == len(frames)):
            raise ConfigError(f"{len(motion)} robot frames, {len(starts)} skeleton frames and {len(frames)} video "
                             "frames: one of each per robot frame")
        return super().load(segment)

    def show(self, k: int) -> dict:
        """Pose the robot and the skeleton and show the film at frame ``k``; returns the robot's pose (deg)."""
        motion, frames = self.segments[self.name][0], self.segments[self.name][3]
        self.image.value = frames[int(np.clip(k, 0, len(motion) - 1))]
        return super().show(k)


class UploadPanel:
    """An upload box for a video file; ``on_file(path)`` gets the saved copy and returns a message.

    Parameters
    ----------
    on_file : callable (Path) -> str
    accept : str
        The suffixes the box offers.
    max_bytes : int
        Larger uploads are refused before they are written.
    """

    def __init__(self, on_file, *, accept: str = ".mp4,.mov,.webm,.avi", max_bytes: int = 256 * 1024 * 1024):
        self.on_file, self.max_bytes = on_file, max_bytes
        self.upload = W.FileUpload(accept=accept, multiple=False, description="your clip")
        self.status = W.HTML("choose a short video of one person exercising (mp4, mov, webm or avi)")
        self._dir = tempfile.TemporaryDirectory(prefix="imitlab-upload-")
        self.upload.observe(guarded(self.status)(self._changed), names="value")
        self.widget = W.VBox([self.upload, self.status])

    def _changed(self, change) -> None:
        files = change["new"]
        if files:
            f = files[0]
            self.receive(f["name"], f["content"])

    def receive(self, name: str, content) -> str:
        """Save an upload and run the callback; the message (or the error) goes to the status line."""
        data = bytes(content)
        if len(data) > self.max_bytes:
            raise ConfigError(f"{name}: {len(data)} bytes: larger than the {self.max_bytes} a motion file may have")
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(str(name)).name) or "clip"
        path = Path(self._dir.name) / safe
        path.write_bytes(data)
        show_ok(self.status, f"{safe}: reading the video ...")
        try:
            msg = self.on_file(path)
        except Exception as exc:  # noqa: BLE001 - one line in the panel, never a traceback
            show_error(self.status, exc)
            return str(exc)
        finally:
            path.unlink(missing_ok=True)
        show_ok(self.status, msg)
        return msg
