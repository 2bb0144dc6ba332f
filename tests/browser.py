"""Helpers for the headless-chromium tests (Debian's chromium, WebGL through SwiftShader)."""

from __future__ import annotations

import subprocess
import tempfile

import numpy as np

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--no-first-run",
    "--disable-sync", "--disable-quic",
]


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


def robot_height_fraction(img: np.ndarray) -> float:
    """Height of the robot-coloured region as a fraction of the view's height.

    meshcat's dark "Open Controls" bar (top right, about 20 px) is not the robot and is ignored;
    rows with fewer than 3 robot pixels count as empty.
    """
    mask = robot_pixels(img).copy()
    mask[:24, -320:] = False
    rows = np.where(mask.sum(axis=1) >= 3)[0]
    return float((rows.max() - rows.min() + 1) / mask.shape[0]) if len(rows) else 0.0
