"""The notebooks' one switch: fast mode, set from outside (``IMITLAB_FAST=1``, as ``make test`` does).

A notebook cell never reads it; the course helpers that do less work in fast mode read it here.
"""

from __future__ import annotations

import os

__all__ = ["fast_mode"]


def fast_mode() -> bool:
    """True when ``IMITLAB_FAST`` is set to something other than '' or '0': the notebooks shrink their
    work (CI and ``make test`` set it)."""
    return os.environ.get("IMITLAB_FAST", "") not in ("", "0")
