"""Acclaim skeleton files (ASF): bones, their rest directions, axes and degrees of freedom.

A bone's ``axis a_x a_y a_z ORDER`` is the rotation C of its local frame, Euler angles taken
*extrinsic* in ORDER (``XYZ``: about x, then the fixed y, then the fixed z).  CMU's ``:units length
0.45`` means 1 unit = 0.0254 / 0.45 m.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .kinematics import extrinsic
from .reading import MAX_BONES, err, floats, read_lines

__all__ = ["AsfSkeleton", "read_asf"]

_SECTIONS = ("units", "documentation", "root", "bonedata", "hierarchy", "name", "version")
_DOFS = ("rx", "ry", "rz", "tx", "ty", "tz", "l")


@dataclass
class AsfSkeleton:
    """An Acclaim skeleton (ASF).

    Attributes
    ----------
    source : str
    names : tuple of str
        Bones, parents before children; ``names[0] == "root"``.
    parents : tuple of int
        Index of each bone's parent, −1 for the root.
    directions : ndarray (B, 3)
        Unit bone directions in the world frame of the rest pose (zero for the root).
    lengths : ndarray (B,)
        Bone lengths in file units.
    axes : ndarray (B, 3, 3)
        C of each bone (the ``axis`` line; the root's ``orientation``).
    dofs : tuple of tuple of str
        The AMC channels of each bone in file order (``rx`` …; the root's ``order`` as ``tx`` … ``rz``).
    limits : dict of str to list of (lo, hi)
        The ASF ``limits`` per bone, in the file's angle unit.
    root_position : ndarray (3,)
    unit_m : float or None
        Metres per length unit (from ``:units length``: 0.0254 / length), None if not given.
    degrees : bool
        Angles in degrees (``:units angle deg``) or radians.
    """

    source: str
    names: tuple
    parents: tuple
    directions: np.ndarray
    lengths: np.ndarray
    axes: np.ndarray
    dofs: tuple
    limits: dict
    root_position: np.ndarray
    unit_m: float | None
    degrees: bool = True

    def index(self, name: str) -> int:
        return self.names.index(name)


class _AsfParse:
    """The state of one ASF read: a handler per section, line by line."""

    def __init__(self, path):
        self.path = path
        self.unit_len, self.degrees = None, True
        self.root = {"order": ["tx", "ty", "tz", "rx", "ry", "rz"], "axis": "XYZ", "position": [0.0] * 3,
                     "orientation": [0.0] * 3}
        self.bones, self.cur, self.hier, self.order = {}, None, {}, []
        self.last_field = None

    def units(self, tok, s, ln):
        if tok[0] == "length" and len(tok) > 1:
            self.unit_len = floats(tok[1:2], self.path, ln, "units length")[0]
        elif tok[0] == "angle" and len(tok) > 1:
            self.degrees = tok[1].lower().startswith("deg")

    def root_line(self, tok, s, ln):
        if tok[0] == "order":
            self.root["order"] = [t.lower() for t in tok[1:]]
        elif tok[0] == "axis":
            self.root["axis"] = tok[1] if len(tok) > 1 else "XYZ"
        elif tok[0] in ("position", "orientation"):
            v = floats(tok[1:], self.path, ln, f"root {tok[0]}")
            if len(v) != 3:
                raise err(f"root {tok[0]} needs 3 numbers, got {len(v)}", self.path, ln)
            self.root[tok[0]] = v

    def bone_end(self, ln):
        cur = self.cur
        if cur is None:
            raise err("'end' without 'begin'", self.path, ln)
        for need in ("name", "direction", "length", "axis"):
            if need not in cur:
                raise err(f"bone block starting at line {cur['line']} has no {need!r}", self.path, ln)
        if cur["name"] in self.bones or cur["name"] == "root":
            raise err(f"bone {cur['name']!r} is defined twice", self.path, ln)
        self.bones[cur["name"]] = cur
        if len(self.bones) >= MAX_BONES:
            raise err(f"more than the {MAX_BONES} bones a skeleton may have", self.path, ln)
        self.cur = None

    def bonedata(self, tok, s, ln):
        if tok[0] == "begin":
            self.cur, self.last_field = {"line": ln, "dof": [], "limits": []}, None
        elif tok[0] == "end":
            self.bone_end(ln)
        elif self.cur is None:
            raise err(f"{tok[0]!r} outside a begin … end bone block", self.path, ln)
        else:
            self.bone_field(tok, s, ln)

    def bone_field(self, tok, s, ln):
        cur, path = self.cur, self.path
        if tok[0] == "name":
            cur["name"] = tok[1]
        elif tok[0] == "direction":
            v = floats(tok[1:], path, ln, "direction")
            if len(v) != 3:
                raise err(f"direction needs 3 numbers, got {len(v)}", path, ln)
            cur["direction"] = v
        elif tok[0] == "length":
            cur["length"] = floats(tok[1:2], path, ln, "length")[0]
        elif tok[0] == "axis":
            v = floats(tok[1:4], path, ln, "axis")
            if len(v) != 3:
                raise err("axis needs 3 angles and an order", path, ln)
            cur["axis"] = (v, tok[4] if len(tok) > 4 else "XYZ", ln)
        elif tok[0] == "dof":
            bad = [t for t in tok[1:] if t.lower() not in _DOFS]
            if bad:
                raise err(f"unknown dof {bad[0]!r} (expected rx, ry, rz, tx, ty, tz, l)", path, ln)
            cur["dof"] = [t.lower() for t in tok[1:]]
        elif tok[0] == "limits" or (self.last_field == "limits" and s.startswith("(")):
            nums = re.findall(r"[-+]?(?:inf|[0-9.]+(?:e[-+]?[0-9]+)?)", s.replace("limits", ""), re.I)
            cur["limits"].append(tuple(float(x) for x in nums[:2]))
        self.last_field = "limits" if tok[0] == "limits" or (self.last_field == "limits" and s.startswith("(")) \
            else ("dof" if tok[0] == "dof" else None)

    def hierarchy(self, tok, s, ln):
        if tok[0] in ("begin", "end"):
            return
        parent = tok[0]
        if parent != "root" and parent not in self.bones:
            raise err(f"unknown bone {parent!r} in the hierarchy", self.path, ln)
        for c in tok[1:]:
            if c not in self.bones:
                raise err(f"unknown bone {c!r} in the hierarchy", self.path, ln)
            if c in self.hier:
                raise err(f"bone {c!r} has two parents in the hierarchy", self.path, ln)
            self.hier[c] = parent
            self.order.append(c)


def _parse(path, lines) -> _AsfParse:
    st = _AsfParse(path)
    handlers = {"units": st.units, "root": st.root_line, "bonedata": st.bonedata, "hierarchy": st.hierarchy}
    section = None
    for ln, raw in enumerate(lines, start=1):
        s = raw.split("#", 1)[0].strip()
        if not s:
            continue
        if s.startswith(":"):
            key = s.split()[0]
            section = key[1:].lower()
            if section not in _SECTIONS:
                raise err(f"unknown section {key!r}", path, ln)
            continue
        if section in handlers:
            handlers[section](s.split(), s, ln)
    if st.cur is not None:
        raise err(f"file ends inside the bone block that starts at line {st.cur['line']} (truncated?)", path,
                  len(lines))
    if not st.bones:
        raise err("no :bonedata (not an ASF file?)", path, len(lines) or None)
    missing = [b for b in st.bones if b not in st.hier]
    if missing:
        raise err(f"bones {missing} are not in the :hierarchy (truncated?)", path, len(lines))
    return st


def _tree(st):
    """Bone names parents before children, and their parents' indices."""
    names, parents = ["root"], [-1]
    where = {"root": 0}
    pending = list(st.order)
    while pending:  # passes in file order, as many as the tree is deep (at most MAX_BONES)
        left = []
        for c in pending:
            if st.hier[c] in where:
                where[c] = len(names)
                names.append(c)
                parents.append(where[st.hier[c]])
            else:
                left.append(c)
        if len(left) == len(pending):
            raise err(f"the hierarchy has a cycle through {left}", st.path, None)
        pending = left
    return names, parents


def read_asf(path) -> AsfSkeleton:
    """Read an Acclaim skeleton file.

    Raises
    ------
    MocapFormatError
        On a missing section or field, a non-numeric value, an unknown bone in the hierarchy, or
        a bone the hierarchy does not reach.
    """
    path, lines = read_lines(path)
    st = _parse(path, lines)
    names, parents = _tree(st)
    B = len(names)
    dirs, lens, axes = np.zeros((B, 3)), np.zeros(B), np.zeros((B, 3, 3))
    dofs, limits = [tuple(st.root["order"])], {}
    axes[0] = extrinsic(st.root["axis"], st.root["orientation"], st.degrees, path, None)
    for i, n in enumerate(names[1:], start=1):
        b = st.bones[n]
        d = np.asarray(b["direction"], float)
        norm = np.linalg.norm(d)
        if norm == 0:
            raise err(f"bone {n!r} has a zero direction", path, b["line"])
        dirs[i] = d / norm
        lens[i] = b["length"]
        a, order, ln = b["axis"]
        axes[i] = extrinsic(order, a, st.degrees, path, ln)
        dofs.append(tuple(b["dof"]))
        limits[n] = b["limits"]
    unit_m = 0.0254 / st.unit_len if st.unit_len else None
    return AsfSkeleton(str(path), tuple(names), tuple(parents), dirs, lens, axes, tuple(dofs), limits,
                       np.asarray(st.root["position"], float), unit_m, st.degrees)
