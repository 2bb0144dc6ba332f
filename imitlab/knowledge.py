"""Motion knowledge (paper §III, eq. 9 and 15).

* DB_K = {(λ_X, ξ_X), …}: for every joint, the motion symbol and primitive data of each motion it
  learned (eq. 9).
* DB_M = {ξ_X→Y, …}: the modifying primitive data made by reusing X to imitate Y (eq. 15).

The knowledge is per joint, as in the paper: a joint only recognises the motions it learned itself.

Storage: a directory with ``manifest.json`` (format name, schema version, parameters, and the
index of every entry) and one ``.npz`` file of arrays (no pickle).  A save writes a new ``.npz``
under a new name, then atomically replaces the manifest, then removes the old arrays; an
interrupted save leaves the previous knowledge loadable.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .dmp import PrimitiveData
from .paths import write_atomic
from .symbols import MotionSymbol

__all__ = ["KnowledgeError", "LearnedMotion", "ModifyingData", "MotionKnowledge", "SCHEMA_VERSION"]

FORMAT = "imitlab-motion-knowledge"
SCHEMA_VERSION = 1
MANIFEST = "manifest.json"


class KnowledgeError(ValueError):
    """A knowledge directory is missing, corrupt, or of another schema version."""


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
    def save(self, directory) -> Path:
        """Write the knowledge to ``directory`` atomically (see the module docstring)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        arrays, k_index, m_index = {}, [], []
        for joint, entries in self.db_k.items():
            for motion, e in entries.items():
                key = f"K{len(k_index)}"
                for a, v in e.symbol.to_arrays().items():
                    arrays[f"{key}/symbol/{a}"] = v
                for a, v in e.primitive.to_arrays().items():
                    arrays[f"{key}/xi/{a}"] = v
                arrays[f"{key}/observations"] = np.asarray(e.observations, dtype=np.int64)
                k_index.append({"key": key, "joint": joint, "motion": motion, "n_obs": e.n_obs,
                                "symbol_params": e.symbol.get_params(),
                                "xi_meta": e.primitive.meta})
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
        _atomic_write(d / npz_name, blob)
        manifest = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "params": self.params,
                    "arrays": npz_name, "sha256": digest, "db_k": k_index, "db_m": m_index}
        _atomic_write(d / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode())
        for old in d.glob("arrays-*.npz"):
            if old.name != npz_name:
                old.unlink(missing_ok=True)
        return d

    @classmethod
    def load(cls, directory) -> MotionKnowledge:
        """Read a knowledge directory written by :meth:`save`.

        Raises
        ------
        KnowledgeError
            Naming the file: missing, not JSON, another format or schema version, arrays missing
            or not matching their checksum, or entries that do not fit together.
        """
        d = Path(directory)
        mpath = d / MANIFEST
        if not mpath.is_file():
            raise KnowledgeError(f"{mpath}: no knowledge here ({MANIFEST} is missing)")
        try:
            manifest = json.loads(mpath.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise KnowledgeError(f"{mpath}: corrupt manifest, not valid JSON: {exc}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise KnowledgeError(f"{mpath}: not an imitlab knowledge manifest")
        if manifest.get("schema_version") != SCHEMA_VERSION:
            raise KnowledgeError(f"{mpath}: schema version {manifest.get('schema_version')!r}; "
                                 f"this imitlab reads version {SCHEMA_VERSION}")
        try:
            apath = d / manifest["arrays"]
            blob = apath.read_bytes()
        except KeyError:
            raise KnowledgeError(f"{mpath}: the manifest names no arrays file") from None
        except OSError:
            raise KnowledgeError(f"{apath}: arrays file missing") from None
        if hashlib.sha256(blob).hexdigest() != manifest.get("sha256"):
            raise KnowledgeError(f"{apath}: corrupt, its checksum does not match the manifest")
        try:
            with np.load(io.BytesIO(blob), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            kb = cls(params=manifest.get("params", {}))
            for e in manifest["db_k"]:
                key = e["key"]
                sym = MotionSymbol.from_arrays(e["symbol_params"], _sub(arrays, f"{key}/symbol/"))
                xi = PrimitiveData.from_arrays(_sub(arrays, f"{key}/xi/"), e.get("xi_meta"))
                obs = arrays[f"{key}/observations"]
                kb.learn(e["joint"], e["motion"], LearnedMotion(sym, xi, int(e["n_obs"]), obs))
            for e in manifest["db_m"]:
                xi = PrimitiveData.from_arrays(_sub(arrays, f"{e['key']}/xi/"), e.get("xi_meta"))
                kb.add_modifying(ModifyingData(e["joint"], e["source"], e["target"], xi))
        except (KeyError, ValueError, TypeError, zipfile.BadZipFile) as exc:
            raise KnowledgeError(f"{d}: corrupt knowledge entry: {exc}") from None
        return kb


def _sub(arrays, prefix):
    out = {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
    if not out:
        raise KeyError(f"no arrays under {prefix!r}")
    return out


def _atomic_write(path: Path, data: bytes) -> None:
    write_atomic(path, data)
