"""Motion knowledge (paper §III, eq. 9 and 15).

* DB_K = {(λ_X, ξ_X), …}: for every joint, the motion symbol and primitive data of each motion it
  learned (eq. 9).
* DB_M = {ξ_X→Y, …}: the modifying primitive data made by reusing X to imitate Y (eq. 15).

The knowledge is per joint, as in the paper: a joint only recognises the motions it learned itself.

Storage: a directory with ``manifest.json`` (format name, schema version, parameters, and the
index of every entry) and one ``arrays-<sha256>.npz`` file of arrays (no pickle), named by its
content.  Promises (``docs/promises.md``):

* **Atomic.**  A save writes the new arrays file, then replaces the manifest in one rename, then
  removes the arrays files the manifest does not name; a reader sees the old knowledge or the new
  one.  A reader that catches a save between reading the manifest and the arrays reads again.
* **Locked and merged.**  A save holds the directory's lock (``fcntl.flock`` on ``.lock``), reads
  what is there and keeps every entry another process added (:meth:`MotionKnowledge.save`).  Hold
  :func:`knowledge_lock` around load, imitate and save to make the whole cycle one step, as
  ``python -m imitlab imitate --knowledge DIR`` does.
* **Clean.**  Temporary files of killed saves, and arrays files no manifest names, are removed by
  the next save.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import threading
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dmp import PrimitiveData
from .errors import FormatError
from .paths import remove_orphans, write_atomic
from .symbols import MotionSymbol

try:  # POSIX; elsewhere saves stay atomic but are not locked
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None

__all__ = ["KnowledgeError", "LearnedMotion", "ModifyingData", "MotionKnowledge", "SCHEMA_VERSION",
           "knowledge_lock", "MAX_ARRAYS_BYTES"]

FORMAT = "imitlab-motion-knowledge"
SCHEMA_VERSION = 1
MANIFEST = "manifest.json"
LOCK = ".lock"
#: Largest arrays file (as stored, or unpacked) a load accepts, bytes.
MAX_ARRAYS_BYTES = 1 << 30
#: Largest manifest a load accepts, bytes.
MAX_MANIFEST_BYTES = 64 << 20
_ARRAYS_RE = re.compile(r"arrays-[0-9a-f]{16}\.npz")
_SHA_RE = re.compile(r"[0-9a-f]{64}")
#: How often a load reads again when a save replaced the files under it.
_LOAD_ATTEMPTS = 50


class KnowledgeError(FormatError):
    """A knowledge directory is missing, corrupt, of another schema version, or cannot be merged."""


# -- the directory lock ------------------------------------------------------------------------------
_HELD: dict[str, list] = {}  # realpath -> [fd, depth]
_HELD_GUARD = threading.Lock()
_THREAD_LOCKS: dict[str, threading.RLock] = {}


def _after_fork_in_child() -> None:
    """A forked child holds none of its parent's locks (it must take them itself)."""
    global _HELD_GUARD
    for fd, _depth in list(_HELD.values()):
        if fd is not None:
            try:
                os.close(fd)  # the parent's descriptor still holds the parent's lock
            except OSError:
                pass
    _HELD.clear()
    _THREAD_LOCKS.clear()
    _HELD_GUARD = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


@contextlib.contextmanager
def knowledge_lock(directory, *, timeout: float | None = None):
    """Hold the knowledge directory's exclusive lock (``fcntl.flock`` on ``DIR/.lock``).

    The directory is created if missing.  The lock is re-entrant within a thread, so
    :meth:`MotionKnowledge.save` inside the block does not wait for itself; other processes and
    threads wait.

    Parameters
    ----------
    directory : path-like
    timeout : float, optional
        Seconds to wait; default forever.

    Raises
    ------
    KnowledgeError
        The directory is a file or cannot be created, or the lock was not had within ``timeout``.
    """
    d = Path(directory)
    if d.exists() and not d.is_dir():
        raise KnowledgeError(f"{d}: not a directory")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise KnowledgeError(f"{d}: cannot create the knowledge directory: {exc.strerror}") from None
    key = os.path.realpath(d)
    with _HELD_GUARD:
        tlock = _THREAD_LOCKS.setdefault(key, threading.RLock())
    deadline = None if timeout is None else time.monotonic() + timeout
    if not tlock.acquire(timeout=-1 if timeout is None else max(0.0, timeout)):
        raise KnowledgeError(f"{d}: the knowledge is locked by another thread (waited {timeout:g} s)")
    try:
        held = _HELD.get(key)
        if held is not None:
            held[1] += 1
        else:
            fd = _flock(d / LOCK, deadline, d, timeout)
            _HELD[key] = held = [fd, 1]
        try:
            yield d
        finally:
            held[1] -= 1
            if held[1] == 0:
                del _HELD[key]
                if held[0] is not None:
                    os.close(held[0])  # closing the descriptor releases the flock
    finally:
        tlock.release()


def _flock(path, deadline, d, timeout):
    if fcntl is None:  # pragma: no cover
        return None
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise KnowledgeError(f"{path}: cannot open the lock file: {exc.strerror}") from None
    try:
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | (fcntl.LOCK_NB if deadline is not None else 0))
                return fd
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise KnowledgeError(f"{d}: the knowledge is locked by another process "
                                         f"(waited {timeout:g} s)") from None
                time.sleep(0.02)
    except BaseException:
        os.close(fd)
        raise


@dataclass
class LearnedMotion:
    """(λ_X, ξ_X) of one joint and one motion X, plus what modifying needs to know about X."""

    symbol: MotionSymbol
    primitive: PrimitiveData
    n_obs: int  # T_X, frames at the observation rate
    observations: np.ndarray  # O_X, the motion element vector λ_X was trained on


@dataclass
class ModifyingData:
    """ξ_X→Y: primitive data that modifies learned motion X to fit motion Y for one joint."""

    joint: str
    source: str
    target: str
    primitive: PrimitiveData


@dataclass
class MotionKnowledge:
    """DB_K and DB_M.

    Attributes
    ----------
    db_k : dict of str to dict of str to LearnedMotion
        ``db_k[joint][motion]``.
    db_m : list of ModifyingData
    params : dict
        The imitation parameters the knowledge was made with (N, N_q, limits, rate, …); a loaded
        knowledge base refuses an Imitator with other ones.
    """

    db_k: dict = field(default_factory=dict)
    db_m: list = field(default_factory=list)
    params: dict = field(default_factory=dict)

    def learn(self, joint: str, motion: str, entry: LearnedMotion) -> None:
        """Eq. 9: DB_K = DB_K ∪ {(λ, ξ)}."""
        if motion in self.db_k.get(joint, {}):
            raise KeyError(f"joint {joint!r} has already learned a motion named {motion!r}")
        self.db_k.setdefault(joint, {})[motion] = entry

    def add_modifying(self, data: ModifyingData) -> None:
        """Eq. 15: DB_M = DB_M ∪ {ξ_X→Y}."""
        self.db_m.append(data)

    @property
    def size(self) -> int:
        """Number of (λ, ξ) pairs over all joints: the total learning cost so far."""
        return sum(len(v) for v in self.db_k.values())

    def copy(self) -> MotionKnowledge:
        """A shallow structural copy (entries are shared; they are never mutated)."""
        return MotionKnowledge({j: dict(d) for j, d in self.db_k.items()}, list(self.db_m), dict(self.params))

    # -- persistence -----------------------------------------------------------------------------
    def save(self, directory, *, merge: bool = True) -> Path:
        """Write the knowledge to ``directory`` atomically, keeping what others added.

        Under the directory's lock (:func:`knowledge_lock`), the knowledge already there is read
        and, with ``merge``, every entry this one lacks is kept: learned motions (joint, name) it
        does not have, and modifying data it does not hold.  Where both hold a learned motion of
        the same joint and name, this one's is written.  This knowledge then holds the merged
        entries too.  The arrays file is named by its content and written first; the manifest
        replaces the old one in one rename; arrays files it does not name, and temporary files of
        interrupted saves, are removed.  A directory whose manifest cannot be read is replaced.

        Raises
        ------
        KnowledgeError
            ``directory`` is a file, or (with ``merge``) the knowledge there was made with other
            parameters.
        """
        with knowledge_lock(directory) as d:
            if merge and (d / MANIFEST).is_file():
                try:
                    there = MotionKnowledge.load(d)
                except KnowledgeError:
                    there = None  # unreadable: nothing to keep
                if there is not None:
                    self._merge_from(there, d)
            arrays, k_index, m_index = {}, [], []
            for joint, entries in self.db_k.items():
                for motion, e in entries.items():
                    key = f"K{len(k_index)}"
                    for a, v in _learned_arrays(e).items():
                        arrays[f"{key}/{a}"] = v
                    k_index.append({"key": key, "joint": joint, "motion": motion, "n_obs": int(e.n_obs),
                                    "symbol_params": e.symbol.get_params(), "xi_meta": e.primitive.meta})
            for m in self.db_m:
                key = f"M{len(m_index)}"
                for a, v in m.primitive.to_arrays().items():
                    arrays[f"{key}/xi/{a}"] = v
                m_index.append({"key": key, "joint": m.joint, "source": m.source, "target": m.target,
                                "xi_meta": m.primitive.meta})
            buf = io.BytesIO()
            np.savez(buf, **arrays)
            blob = buf.getvalue()
            digest = hashlib.sha256(blob).hexdigest()
            npz_name = f"arrays-{digest[:16]}.npz"
            remove_orphans(d)
            _atomic_write(d / npz_name, blob)
            manifest = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "params": self.params,
                        "arrays": npz_name, "sha256": digest, "db_k": k_index, "db_m": m_index}
            _atomic_write(d / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode())
            for old in d.glob("arrays-*.npz"):  # under the lock: only the manifest just written counts
                if old.name != npz_name:
                    old.unlink(missing_ok=True)
        return d

    def _merge_from(self, other: MotionKnowledge, d: Path) -> None:
        if other.params and self.params and other.params != self.params:
            diff = sorted(k for k in set(other.params) | set(self.params) if other.params.get(k) != self.params.get(k))
            raise KnowledgeError(f"{d}: the knowledge there was made with other parameters ({', '.join(diff)}); "
                                 "save to another directory, or with merge=False to replace it")
        if not self.params:
            self.params = dict(other.params)
        for joint, entries in other.db_k.items():
            mine = self.db_k.setdefault(joint, {})
            for motion, e in entries.items():
                if motion not in mine:
                    mine[motion] = e
        have = {_modifying_digest(m) for m in self.db_m}
        for m in other.db_m:
            h = _modifying_digest(m)
            if h not in have:
                self.db_m.append(m)
                have.add(h)

    @classmethod
    def load(cls, directory) -> MotionKnowledge:
        """Read a knowledge directory written by :meth:`save`.

        Takes no lock: a save that replaces the files while they are read makes the load read
        them again, so it returns the old knowledge or the new one.

        Raises
        ------
        KnowledgeError
            Naming the file: missing, not JSON, another format or schema version, a manifest
            without parameters or with entries of the wrong types, arrays missing, too large or
            not matching their checksum, or entries that do not fit together.
        """
        d = Path(directory)
        mpath = d / MANIFEST
        last = None
        for _attempt in range(_LOAD_ATTEMPTS):
            raw = _read_manifest_bytes(mpath)
            manifest = _parse_manifest(raw, mpath)
            apath = d / manifest["arrays"]
            try:
                if apath.stat().st_size > MAX_ARRAYS_BYTES:
                    raise KnowledgeError(f"{apath}: larger than the {MAX_ARRAYS_BYTES} bytes a knowledge may have")
                blob = apath.read_bytes()
                problem = None if hashlib.sha256(blob).hexdigest() == manifest["sha256"] else "checksum"
            except OSError:
                problem = "missing"
            if problem is None:
                return cls._from_parts(manifest, blob, d)
            # a save may have replaced the manifest under us: read again if it changed
            try:
                changed = mpath.read_bytes() != raw
            except OSError:
                changed = True
            last = problem
            if not changed:
                break
            time.sleep(0.005)
        if last == "missing":
            raise KnowledgeError(f"{apath}: arrays file missing")
        raise KnowledgeError(f"{apath}: corrupt, its checksum does not match the manifest")

    @classmethod
    def _from_parts(cls, manifest, blob, d) -> MotionKnowledge:
        try:
            with zipfile.ZipFile(io.BytesIO(blob)) as zf:
                unpacked = sum(i.file_size for i in zf.infolist())
            if unpacked > MAX_ARRAYS_BYTES:
                raise KnowledgeError(f"{d}: the arrays unpack to {unpacked} bytes, more than {MAX_ARRAYS_BYTES}")
            with np.load(io.BytesIO(blob), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            kb = cls(params=manifest["params"])
            for e in manifest["db_k"]:
                key = e["key"]
                sym = MotionSymbol.from_arrays(e["symbol_params"], _sub(arrays, f"{key}/symbol/"))
                xi = PrimitiveData.from_arrays(_sub(arrays, f"{key}/xi/"), e.get("xi_meta"))
                obs = arrays[f"{key}/observations"]
                if obs.ndim != 1 or not np.issubdtype(obs.dtype, np.integer):
                    raise KnowledgeError(f"{d}: {key}/observations must be a vector of integers")
                kb.learn(e["joint"], e["motion"], LearnedMotion(sym, xi, int(e["n_obs"]), obs))
            for e in manifest["db_m"]:
                xi = PrimitiveData.from_arrays(_sub(arrays, f"{e['key']}/xi/"), e.get("xi_meta"))
                kb.add_modifying(ModifyingData(e["joint"], e["source"], e["target"], xi))
        except KnowledgeError:
            raise
        except (KeyError, ValueError, TypeError, IndexError, AttributeError, OverflowError, EOFError, OSError,
                zipfile.BadZipFile, zipfile.LargeZipFile) as exc:
            raise KnowledgeError(f"{d}: corrupt knowledge entry: {' '.join(str(exc).split())[:300]}") from None
        return kb


def _read_manifest_bytes(mpath: Path) -> bytes:
    if not mpath.is_file():
        raise KnowledgeError(f"{mpath}: no knowledge here ({MANIFEST} is missing)")
    try:
        if mpath.stat().st_size > MAX_MANIFEST_BYTES:
            raise KnowledgeError(f"{mpath}: larger than the {MAX_MANIFEST_BYTES} bytes a manifest may have")
        return mpath.read_bytes()
    except OSError as exc:
        raise KnowledgeError(f"{mpath}: cannot read: {exc.strerror}") from None


def _parse_manifest(raw: bytes, mpath: Path) -> dict:
    """The manifest, with every field the load uses checked for its type."""
    try:
        manifest = json.loads(raw.decode("utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise KnowledgeError(f"{mpath}: corrupt manifest, not valid JSON: {' '.join(str(exc).split())[:200]}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise KnowledgeError(f"{mpath}: not an imitlab knowledge manifest")
    if manifest.get("schema_version") != SCHEMA_VERSION or isinstance(manifest.get("schema_version"), bool):
        raise KnowledgeError(f"{mpath}: schema version {manifest.get('schema_version')!r}; "
                             f"this imitlab reads version {SCHEMA_VERSION}")

    def bad(what):
        return KnowledgeError(f"{mpath}: {what}")

    if "params" not in manifest:
        raise bad("the manifest has no params: the parameters the knowledge was made with are unknown")
    if not isinstance(manifest["params"], dict):
        raise bad(f"params must be an object, got {type(manifest['params']).__name__}")
    if not manifest["params"] and (manifest.get("db_k") or manifest.get("db_m")):
        raise bad("params is empty: the parameters the knowledge was made with are unknown")
    if "arrays" not in manifest:
        raise bad("the manifest names no arrays file")
    if not isinstance(manifest["arrays"], str) or not _ARRAYS_RE.fullmatch(manifest["arrays"]):
        raise bad(f"arrays must name a file 'arrays-<16 hex digits>.npz' in the directory, got {manifest['arrays']!r}")
    if not isinstance(manifest.get("sha256"), str) or not _SHA_RE.fullmatch(manifest["sha256"]):
        raise bad("sha256 must be 64 lowercase hex digits")
    if not manifest["sha256"].startswith(manifest["arrays"][7:23]):
        raise bad("the arrays file name does not match its sha256")
    strings = {"db_k": ("key", "joint", "motion"), "db_m": ("key", "joint", "source", "target")}
    keys = set()
    for part, fields in strings.items():
        entries = manifest.get(part)
        if not isinstance(entries, list):
            raise bad(f"{part} must be a list, got {type(entries).__name__}")
        for n, e in enumerate(entries):
            if not isinstance(e, dict):
                raise bad(f"{part}[{n}] must be an object")
            for f in fields:
                if not isinstance(e.get(f), str):
                    raise bad(f"{part}[{n}].{f} must be a string, got {e.get(f)!r:.60}")
            if e["key"] in keys or "/" in e["key"]:
                raise bad(f"{part}[{n}].key {e['key']!r} is repeated or has a '/'")
            keys.add(e["key"])
            if not isinstance(e.get("xi_meta"), (dict, type(None))):
                raise bad(f"{part}[{n}].xi_meta must be an object")
            if part == "db_k":
                if not isinstance(e.get("symbol_params"), dict):
                    raise bad(f"db_k[{n}].symbol_params must be an object")
                n_obs = e.get("n_obs")
                if not (isinstance(n_obs, int) and not isinstance(n_obs, bool) and n_obs > 0):
                    raise bad(f"db_k[{n}].n_obs must be a positive integer, got {n_obs!r:.60}")
    return manifest


def _learned_arrays(e: LearnedMotion) -> dict:
    out = {f"symbol/{a}": v for a, v in e.symbol.to_arrays().items()}
    out.update({f"xi/{a}": v for a, v in e.primitive.to_arrays().items()})
    out["observations"] = np.asarray(e.observations, dtype=np.int64)
    return out


def _modifying_digest(m: ModifyingData) -> str:
    """What makes two modifying data the same: joints, motions, arrays and meta."""
    h = hashlib.sha256(json.dumps([m.joint, m.source, m.target, m.primitive.meta], sort_keys=True,
                                  default=str).encode())
    for a, v in sorted(m.primitive.to_arrays().items()):
        v = np.ascontiguousarray(v)
        h.update(f"{a}:{v.dtype.str}:{v.shape}".encode())
        h.update(v.tobytes())
    return h.hexdigest()


def _sub(arrays, prefix):
    out = {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
    if not out:
        raise KeyError(f"no arrays under {prefix!r}")
    return out


def _atomic_write(path: Path, data: bytes) -> None:
    write_atomic(path, data)
