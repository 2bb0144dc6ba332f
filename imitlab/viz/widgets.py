"""ipywidgets panels for the notebooks.

Every callback is a plain function or method here, unit-tested without a browser.  A callback
that fails shows its message in the panel's status line, never a traceback.
"""

from __future__ import annotations

import html
import math

import ipywidgets as W

from ..errors import ConfigError
from ..joints import JOINT_LIMITS_DEG, JOINT_NAMES


def show_error(status: W.HTML, exc: BaseException) -> None:
    """Put a readable message in a status widget."""
    status.value = f'<span style="color:#b00">&#9888; {html.escape(str(exc))}</span>'


def show_ok(status: W.HTML, text: str) -> None:
    status.value = f'<span style="color:#333">{html.escape(text)}</span>'


def draw_into(out: W.Output, draw, *args, **kwargs) -> None:
    """Run ``draw(*args, **kwargs)`` and put every figure it leaves open into ``out`` as PNG images,
    in one update of the widget's state.

    Not through ``with out: plt.show()``: that capture happens in the browser, which routes the
    figure to the widget only once the widget's view exists, so a figure drawn while the page is
    still building (Run All) can land nowhere and the area stays blank.
    """
    import base64
    import io

    import matplotlib.pyplot as plt

    try:
        draw(*args, **kwargs)
        images = []
        for n in plt.get_fignums():
            buf = io.BytesIO()
            plt.figure(n).savefig(buf, format="png", dpi=100, bbox_inches="tight")
            images.append({"output_type": "display_data", "metadata": {},
                           "data": {"image/png": base64.b64encode(buf.getvalue()).decode("ascii"),
                                    "text/plain": "a figure"}})
    finally:
        plt.close("all")
    out.outputs = tuple(images)


def anchored_range(lo: float, hi: float, step: float) -> tuple[float, float]:
    """The largest [min, max] inside [lo, hi] on multiples of ``step``, so 0 reads 0.0.

    A slider's positions are ``min + k * step``; with ``min`` a multiple of the step, the value
    0 (and every round angle) is a position, and the browser does not nudge it and fire a
    callback.
    """
    if step <= 0:
        raise ConfigError(f"step must be positive, got {step}")
    a, b = math.ceil(lo / step - 1e-9) * step, math.floor(hi / step + 1e-9) * step
    if a > b:
        raise ConfigError(f"no multiple of {step} lies in [{lo}, {hi}]")
    return float(a), float(b)


def anchored_slider(description: str, value: float, lo: float, hi: float, step: float, **kw) -> W.FloatSlider:
    """A FloatSlider over :func:`anchored_range` (``lo``, ``hi``, ``step``)."""
    a, b = anchored_range(lo, hi, step)
    return W.FloatSlider(value=min(max(value, a), b), min=a, max=b, step=step, description=description, **kw)


def guarded(status: W.HTML):
    """Decorator: run a callback, and show any exception in ``status`` instead of raising."""
    def wrap(fn):
        def inner(*args, **kwargs):
            try:
                return fn(*args, **kwargs)
            except Exception as exc:  # noqa: BLE001 - a widget must never show a traceback
                show_error(status, exc)
                return None
        inner.__wrapped__ = fn
        inner.__name__ = getattr(fn, "__name__", "callback")
        return inner
    return wrap


class JointSliders:
    """One slider per joint, in degrees over the joint's range, posing a RobotViewer.

    Parameters
    ----------
    viewer : RobotViewer or None
        Receives every pose; ``None`` only records it (for tests and plots).
    on_pose : callable, optional
        Also called with the pose dict after each change.

    Attributes
    ----------
    sliders : dict of str to FloatSlider
    pose : dict of str to float
        The current pose in degrees.
    widget : ipywidgets.VBox
        The panel to display.
    """

    def __init__(self, viewer=None, on_pose=None):
        self.viewer = viewer
        self.on_pose = on_pose
        self.status = W.HTML()
        self.sliders = {}
        self._syncing = False
        for name in JOINT_NAMES:
            lo, hi = JOINT_LIMITS_DEG[name]
            s = anchored_slider(name, 0.0, lo, hi, 0.5, continuous_update=True, readout_format=".1f",
                                style={"description_width": "120px"}, layout=W.Layout(width="420px"))
            s.observe(self._observer, names="value")
            self.sliders[name] = s
        reset = W.Button(description="zero pose")
        reset.on_click(lambda _b: self.reset())
        self._callback = guarded(self.status)(self.apply)
        self.widget = W.VBox([W.HTML("<b>Joint angles (deg)</b>"), *self.sliders.values(), reset, self.status])
        self.pose = {n: 0.0 for n in JOINT_NAMES}

    def _observer(self, change):
        if not self._syncing:
            self._callback(change["owner"].description, change["new"])

    def apply(self, joint: str, degrees: float) -> dict:
        """Set one joint and pose the robot; returns the whole pose.

        The joint's slider moves to the new angle too, so the widgets always show the pose.
        """
        if joint not in self.sliders:
            raise KeyError(f"unknown joint {joint!r}")
        lo, hi = JOINT_LIMITS_DEG[joint]
        if not (lo <= float(degrees) <= hi):
            raise ConfigError(f"{joint} = {degrees} deg is outside its range [{lo:.1f}, {hi:.1f}]")
        s = self.sliders[joint]
        if s.value != float(degrees):
            self._syncing = True
            try:
                s.value = min(max(float(degrees), s.min), s.max)
            finally:
                self._syncing = False
        self.pose[joint] = float(degrees)
        if self.viewer is not None:
            self.viewer.set_pose(self.pose)
        if self.on_pose is not None:
            self.on_pose(dict(self.pose))
        show_ok(self.status, f"{joint} = {degrees:.1f} deg")
        return dict(self.pose)

    def reset(self) -> None:
        """All joints to 0 deg."""
        for s in self.sliders.values():
            s.value = 0.0


class Choice:
    """A dropdown whose choice runs ``show(value)``; the text it returns goes to the status line.

    The callback is guarded: an error shows in the status line, never as a traceback.

    Attributes
    ----------
    dropdown : Dropdown
    status : HTML
    widget : VBox
        The dropdown over the status line, to display.
    """

    def __init__(self, options, show, value=None, description: str = "", **kw):
        options = list(options)
        self.dropdown = W.Dropdown(options=options, value=options[0] if value is None else value,
                                   description=description, **kw)
        self.status = W.HTML()
        self.show = show
        self._callback = guarded(self.status)(self.select)
        self.dropdown.observe(lambda change: self._callback(change["new"]), names="value")
        self.widget = W.VBox([self.dropdown, self.status])
        self._callback(self.dropdown.value)

    def select(self, value):
        """Run ``show(value)`` and put its text in the status line; returns that text."""
        text = self.show(value)
        if text is not None:
            show_ok(self.status, str(text))
        return text


class LivePlot:
    """An output area redrawn by ``draw(*args)`` on every :meth:`update` (a matplotlib figure).

    ``update`` is guarded: an error shows in the status line under the plot.
    """

    def __init__(self, draw):
        self.draw = draw
        self.out = W.Output()
        self.status = W.HTML()
        self.widget = W.VBox([self.out, self.status])
        self.update = guarded(self.status)(self._update)

    def _update(self, *args, **kwargs):
        draw_into(self.out, self.draw, *args, **kwargs)
        self.status.value = ""


class FramePlayer:
    """A player over named segments: a dropdown, a play button linked to a frame slider, and a
    status line.  A subclass says how many frames a segment has (:meth:`load`) and what frame ``k``
    shows (:meth:`show`); every callback reports its errors in the status line.

    Parameters
    ----------
    segments : dict
        Name → whatever :meth:`load` and :meth:`show` read.
    kind : str
        What a segment is called in the dropdown and the messages ("segment", "exercise").
    extra : sequence of widgets
        Shown beside the dropdown (a mode toggle, say).
    fps : float
        Frames the play button shows a second (it steps through 50 Hz frames).
    """

    def __init__(self, segments: dict, *, kind: str = "segment", extra=(), fps: float = 25.0):
        if not segments:
            raise ConfigError(f"no {kind}s to play")
        self.segments, self.kind = segments, kind
        self.status = W.HTML()
        first = next(iter(segments))
        self.dropdown = W.Dropdown(options=list(segments), value=first, description=kind)
        self.slider = W.IntSlider(value=0, min=0, max=1, description="frame", continuous_update=True)
        self.play = W.Play(value=0, min=0, max=1, interval=int(1000 / fps), step=max(1, int(round(50 / fps))))
        W.jslink((self.play, "value"), (self.slider, "value"))
        self._select = guarded(self.status)(self.select)
        self._show = guarded(self.status)(self.show)
        self.dropdown.observe(lambda ch: self._select(ch["new"]), names="value")
        self.slider.observe(lambda ch: self._show(ch["new"]), names="value")
        self.widget = W.VBox([W.HBox([self.dropdown, *extra]), W.HBox([self.play, self.slider]), self.status])
        self.select(first)

    def load(self, segment) -> int:
        """Prepare the views for ``segment``; returns its number of frames."""
        raise NotImplementedError

    def show(self, k: int):
        """Show frame ``k`` of the current segment."""
        raise NotImplementedError

    def select(self, name: str) -> str:
        """Switch to a segment; returns its name."""
        if name not in self.segments:
            raise KeyError(f"unknown {self.kind} {name!r}; {self.kind}s are {list(self.segments)}")
        self.name = name
        n = self.load(self.segments[name])
        self.slider.max = self.play.max = n - 1
        self.slider.value = 0
        self.show(0)
        return name
