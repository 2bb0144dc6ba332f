"""Run-time switches read from the environment."""

import os


def fast_mode() -> bool:
    """True when ``IMITLAB_FAST`` is set to something other than '' or '0' (CI shrinks its work)."""
    return os.environ.get("IMITLAB_FAST", "") not in ("", "0")
