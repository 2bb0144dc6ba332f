"""Where imitlab's model and data files live, independent of the working directory.

The repository keeps the robot model in ``models/khr2hv/`` and the motion data in ``data/motions/``
beside the ``imitlab`` package.  Set ``IMITLAB_MODEL_DIR`` or ``IMITLAB_DATA_DIR`` to use other
copies.

Every file imitlab saves goes through :func:`write_atomic` (see ``docs/promises.md``).
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
import socket
import threading
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent

#: A temporary file older than this (seconds) is an orphan whatever its writer's process id says.
ORPHAN_AGE_S = 3600.0

_HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]
# .<name>.imitlab-<host>-<pid>-<random>.tmp
_TMP_RE = re.compile(r"^\..+\.imitlab-(?P<host>[0-9a-f]{8})-(?P<pid>[0-9]+)-[0-9a-f]{16}\.tmp$")
# what tempfile.mkstemp made for earlier imitlab versions: .<name>.<8 chars>.tmp
_LEGACY_TMP_RE = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")
_IN_FLIGHT: set[str] = set()
_IN_FLIGHT_LOCK = threading.Lock()


#: Where an installed wheel keeps the model and the data (pyproject's package-dir).
PACKAGE_DIR = Path(__file__).resolve().parent


def _first_dir(*candidates: Path) -> Path:
    for c in candidates:
        if c.is_dir():
            return c
    return candidates[0]


def model_dir() -> Path:
    """Folder that holds ``khr2hv.xml`` and ``scene.xml``: ``IMITLAB_MODEL_DIR``, else the checkout's
    ``models/khr2hv``, else the installed package's copy."""
    env = os.environ.get("IMITLAB_MODEL_DIR")
    if env:
        return Path(env)
    return _first_dir(REPO_ROOT / "models" / "khr2hv", PACKAGE_DIR / "models" / "khr2hv")


def data_dir() -> Path:
    """Folder that holds the motion data (``data/motions``)."""
    env = os.environ.get("IMITLAB_DATA_DIR")
    if env:
        return Path(env)
    return _first_dir(REPO_ROOT / "data" / "motions", PACKAGE_DIR / "data" / "motions")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except OSError:
        return False
    return True


def remove_orphans(directory) -> list[Path]:
    """Remove the temporary files that interrupted :func:`write_atomic` calls left in ``directory``.

    A temporary file is an orphan when the process that made it (on this host) is gone, when it
    is this process's own but no write of ours is using it, or when it is older than
    :data:`ORPHAN_AGE_S`.  Files that do not match imitlab's temporary-file names are never
    touched.  Returns the removed paths.
    """
    d = Path(directory)
    removed = []
    try:
        names = os.listdir(d)
    except OSError:
        return removed
    now = time.time()
    me = os.getpid()
    for name in names:
        m = _TMP_RE.match(name)
        legacy = m is None and _LEGACY_TMP_RE.match(name) is not None
        if m is None and not legacy:
            continue
        p = d / name
        try:
            age = now - p.lstat().st_mtime
        except OSError:
            continue
        orphan = age > ORPHAN_AGE_S
        if m is not None and not orphan and m["host"] == _HOST:
            pid = int(m["pid"])
            if pid == me:
                with _IN_FLIGHT_LOCK:
                    orphan = str(p) not in _IN_FLIGHT
            else:
                orphan = not _pid_alive(pid)
        if orphan:
            try:
                p.unlink()
                removed.append(p)
            except FileNotFoundError:
                pass
            except OSError:
                pass
    return removed


def write_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, never a part.

    The bytes go to a temporary file beside ``path`` (``.<name>.imitlab-<host>-<pid>-<random>.tmp``),
    are flushed to disk, and replace ``path`` in one rename; if anything fails, the temporary file
    is removed and ``path`` is untouched.  Temporary files that killed writers left in the same
    folder are removed first (:func:`remove_orphans`), so none survives the next save.
    """
    path = Path(path)
    remove_orphans(path.parent)
    tmp = path.parent / f".{path.name}.imitlab-{_HOST}-{os.getpid()}-{secrets.token_hex(8)}.tmp"
    with _IN_FLIGHT_LOCK:
        _IN_FLIGHT.add(str(tmp))
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o644)
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
    finally:
        with _IN_FLIGHT_LOCK:
            _IN_FLIGHT.discard(str(tmp))
    _fsync_dir(path.parent)
    return path


def _fsync_dir(d: Path) -> None:
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def shared_dir() -> Path | None:
    """The read-only ``../shared`` reference folder beside the checkout, or None when absent."""
    p = Path(os.environ.get("IMITLAB_SHARED_DIR", REPO_ROOT.parent / "shared"))
    return p if p.is_dir() else None
