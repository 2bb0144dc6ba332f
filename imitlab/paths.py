"""Where imitlab's model and data files live, independent of the working directory.

The repository keeps the robot model in ``models/khr2hv/`` and the motion data in ``data/motions/``
beside the ``imitlab`` package.  Set ``IMITLAB_MODEL_DIR`` or ``IMITLAB_DATA_DIR`` to use other
copies.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def model_dir() -> Path:
    """Folder that holds ``khr2hv.xml`` and ``scene.xml``."""
    return Path(os.environ.get("IMITLAB_MODEL_DIR", REPO_ROOT / "models" / "khr2hv"))


def data_dir() -> Path:
    """Folder that holds the motion data (``data/motions``)."""
    return Path(os.environ.get("IMITLAB_DATA_DIR", REPO_ROOT / "data" / "motions"))


def write_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, never a part.

    The bytes go to a temporary file beside ``path``, are flushed to disk, and replace ``path`` in
    one rename; if anything fails, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def shared_dir() -> Path | None:
    """The read-only ``../shared`` reference folder beside the checkout, or None when absent."""
    p = Path(os.environ.get("IMITLAB_SHARED_DIR", REPO_ROOT.parent / "shared"))
    return p if p.is_dir() else None
