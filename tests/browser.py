"""Helpers for the headless-chromium tests (Debian's chromium, WebGL through SwiftShader)."""

from __future__ import annotations

import subprocess
import tempfile
import time
from contextlib import contextmanager

import numpy as np

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--no-first-run",
    "--disable-sync", "--disable-quic", "--disable-gpu-compositing",
]


@contextmanager
def chromium_context(chromium: str, size=(1200, 900)):
    """A playwright browser context of ``size`` (width, height) in headless ``chromium``; the
    browser closes when the block ends."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS[1:])
        try:
            yield b.new_context(viewport={"width": size[0], "height": size[1]})
        finally:
            b.close()


def screenshot(chromium: str, url: str, out_png, size=(800, 600), budget_ms: int = 8000) -> np.ndarray:
    """Load ``url`` in headless chromium, save a PNG and return it as an (H, W, 3) uint8 array."""
    from matplotlib.image import imread

    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
             f"--window-size={size[0]},{size[1]}", f"--virtual-time-budget={budget_ms}",
             f"--screenshot={out_png}", url],
            capture_output=True, timeout=120, check=True,
        )
    img = imread(str(out_png))
    return (img[..., :3] * 255).astype(np.uint8) if img.dtype != np.uint8 else img[..., :3]


def robot_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of pixels in the robot's colours: its blue shell or dark servos, not the light background."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    blue_shell = (b > 100) & (b - r > 60)
    dark = (r < 60) & (g < 60) & (b < 70)
    return blue_shell | dark


def has_robot(img: np.ndarray) -> bool:
    """Whether a view shows the robot: over 1% of its pixels in the robot's colours."""
    return bool(robot_pixels(img).mean() > 0.01)


def shoot_view(view, shot, timeout_s: float) -> np.ndarray:
    """Screenshots of a page's 3D view (a playwright locator) into ``shot``, every 0.7 s, until the
    robot is in it or ``timeout_s`` has passed (the scene streams in over the websocket, then WebGL
    draws it); the last one as an (H, W, 3) uint8 array."""
    from matplotlib.image import imread

    view.scroll_into_view_if_needed()
    deadline = time.monotonic() + timeout_s
    while True:
        time.sleep(0.7)
        view.screenshot(path=str(shot))
        img = (imread(str(shot))[..., :3] * 255).astype(np.uint8)
        if has_robot(img) or time.monotonic() > deadline:
            return img


def robot_height_fraction(img: np.ndarray) -> float:
    """Height of the robot-coloured region as a fraction of the view's height.

    meshcat's dark "Open Controls" bar (top right, about 20 px) is not the robot and is ignored;
    rows with fewer than 3 robot pixels count as empty.
    """
    mask = robot_pixels(img).copy()
    mask[:24, -320:] = False
    rows = np.where(mask.sum(axis=1) >= 3)[0]
    return float((rows.max() - rows.min() + 1) / mask.shape[0]) if len(rows) else 0.0


def make_lab_args() -> list[str]:
    """The flags ``make lab`` gives JupyterLab, read from the Makefile's ``lab`` recipe."""
    import re

    from imitlab.paths import REPO_ROOT

    text = (REPO_ROOT / "Makefile").read_text()
    recipe = text[text.index("\nlab:"):].split("\n\n", 1)[0].replace("\\\n", " ")
    return re.findall(r"--[A-Za-z_.-]+(?:=\S+)?", recipe.split("jupyter lab", 1)[1])


class JupyterLab:
    """JupyterLab as ``make lab`` starts it (loopback, no browser, no port retries), on a copy.

    The copy of ``notebooks/`` is what JupyterLab serves and autosaves into, so the committed
    notebooks stay stripped.  Port, token and root are the test's own; a fresh settings dir renders
    every cell (no windowing) and shows no news pop-up.  :meth:`stop` shuts the kernels down
    (their meshcat servers with them) and then the server's whole process group.
    """

    def __init__(self, tmp, notebooks):
        import json
        import os
        import secrets
        import shutil
        import sys

        from imitlab.viz.server import free_port

        self.tmp = tmp
        self.port, self.token = free_port(), secrets.token_hex(16)
        settings = tmp / "settings"
        for plugin, values in {"notebook-extension/tracker": {"windowingMode": "none"},
                               "apputils-extension/notification": {"fetchNews": "false"}}.items():
            f = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps(values))
        env = {**os.environ, "IMITLAB_FAST": "1", "JUPYTER_RUNTIME_DIR": str(tmp / "rt"),
               "JUPYTERLAB_SETTINGS_DIR": str(settings), "JUPYTERLAB_WORKSPACES_DIR": str(tmp / "ws")}
        self.root = tmp / "notebooks"
        shutil.copytree(notebooks, self.root)
        ours = {"--ServerApp.port", "--ServerApp.root_dir"}
        args = [a for a in make_lab_args() if a.split("=")[0] not in ours]
        self.args = [*args, f"--ServerApp.port={self.port}", f"--ServerApp.root_dir={self.root}",
                     f"--IdentityProvider.token={self.token}"]
        if os.geteuid() == 0 and "--allow-root" not in self.args:
            self.args.append("--allow-root")
        self._log = open(tmp / "lab.log", "w")
        self.proc = subprocess.Popen([sys.executable, "-m", "jupyterlab", *self.args], stdout=self._log,
                                     stderr=subprocess.STDOUT, env=env, start_new_session=True)
        self.url = f"http://127.0.0.1:{self.port}"

    def wait_ready(self, timeout: float = 90.0) -> None:
        import time
        import urllib.request

        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                break
            try:
                urllib.request.urlopen(f"{self.url}/api/status?token={self.token}", timeout=2)
                return
            except OSError:
                time.sleep(0.5)
        self.stop()
        raise RuntimeError("JupyterLab did not start: " + (self.tmp / "lab.log").read_text()[-2000:])

    def api(self, method: str, path: str):
        import json
        import urllib.request

        req = urllib.request.Request(f"{self.url}/api/{path}?token={self.token}", method=method)
        with urllib.request.urlopen(req, timeout=30) as r:
            body = r.read()
        return json.loads(body) if body else None

    def shutdown_kernels(self) -> None:
        try:
            for k in self.api("GET", "kernels"):
                self.api("DELETE", f"kernels/{k['id']}")
        except OSError:
            pass

    def stop(self) -> None:
        import os
        import signal

        if self.proc.poll() is None:
            self.shutdown_kernels()
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._log.close()
