"""Human motion capture: Acclaim ASF/AMC and BVH readers with forward kinematics.

Both formats describe a tree of bones and, per frame, each bone's rotation relative to its parent.
The readers turn them into one :class:`MocapClip`: per frame and bone the world rotation, and the
bone's start and end points.  Only numpy is used (so that reading, and refusing, a file is quick).

Conventions (checked on CMU trial 13_29, read both ways; ``docs/mocap.md``)
-------------------------------------------------------------------------
* **ASF/AMC.**  A bone's ASF ``axis a_x a_y a_z ORDER`` is the rotation C of its local frame,
  Euler angles taken *extrinsic* in ORDER (``XYZ``: about x, then the fixed y, then the fixed z).
  An AMC line gives the bone's motion M in its own frame, extrinsic in the order of the bone's
  ``dof`` list.  The local rotation is L = C · M · C⁻¹, the world rotation R = R_parent · L, and the
  bone ends at the parent's end plus length · R · direction.  The root takes C from ``:root``
  ``orientation`` with its ``axis`` order, M from the AMC root line in ``order``.
* **BVH.**  A joint's rotation channels are *intrinsic* in channel order (``Zrotation Yrotation
  Xrotation``: about z, then the new y, then the new x); R = R_parent · L; a joint sits at its
  parent's position plus R_parent · OFFSET (plus its position channels).  A BVH joint is read as the
  bone from that joint to its first child with a non-zero OFFSET (or its End Site).
* Lengths are in the file's units; :attr:`MocapClip.unit_m` converts them to metres when known
  (CMU ASF: ``:units length 0.45`` means 1 unit = 0.0254 / 0.45 m).  CMU data is y-up with the
  subject facing +z at rest and their left along +x.

Bad input raises :class:`MocapFormatError`, whose message names the file and the line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..motion import MAX_DURATION_S, MAX_FRAMES
from ..retarget import axis_rotation

__all__ = ["MAX_MOCAP_BYTES", "MAX_VALUE", "MAX_BONES", "MAX_FRAME_BONES", "FRAME_TIME_RANGE_S", "MocapFormatError",
           "AsfSkeleton", "MocapClip", "read_asf", "read_amc", "read_bvh", "read_labels", "label_segments",
           "load_mocap", "LABEL_NAMES", "CMU_ROLES", "CMU_BVH_ROLES", "CMU_ASF_TO_BVH", "ROLES", "BUILTIN_MAPS",
           "SkeletonMap", "builtin_map", "choose_roles", "bone_key"]

#: The exercise labels of the CMU calisthenics trials (one integer per 0.1 s).
LABEL_NAMES = {1: "JumpJack", 2: "Jog", 3: "Squat", 4: "KneeRaise", 5: "ArmCircle", 6: "Twist", 7: "SideReach",
               8: "Box", 9: "UpDown", 10: "ToeTouchOneHand", 11: "SideBend", 12: "ToeTouchTwoHands"}

_SIDES = {"l_": ("l", "Left"), "r_": ("r", "Right")}
#: Body parts the retargeting needs, named in CMU ASF bones.
CMU_ROLES = {"pelvis": "root", "chest": "thorax", "head": "head"}
#: The same parts in the CMU BVH conversions' joint names.
CMU_BVH_ROLES = {"pelvis": "Hips", "chest": "Spine1", "head": "Head"}
for _p, (_a, _b) in _SIDES.items():
    CMU_ROLES.update({f"{_p}upper_arm": f"{_a}humerus", f"{_p}forearm": f"{_a}radius", f"{_p}thigh": f"{_a}femur",
                      f"{_p}shank": f"{_a}tibia", f"{_p}foot": f"{_a}foot"})
    CMU_BVH_ROLES.update({f"{_p}upper_arm": f"{_b}Arm", f"{_p}forearm": f"{_b}ForeArm",
                          f"{_p}thigh": f"{_b}UpLeg", f"{_p}shank": f"{_b}Leg", f"{_p}foot": f"{_b}Foot"})
#: CMU ASF bone → the BVH joint that carries the same rotation (cgspeed-style conversions).
CMU_ASF_TO_BVH = {"root": "Hips", "lowerback": "LowerBack", "upperback": "Spine", "thorax": "Spine1",
                  "lowerneck": "Neck", "upperneck": "Neck1", "head": "Head"}
for _a, _b in (("l", "Left"), ("r", "Right")):
    _c = _a.upper()
    CMU_ASF_TO_BVH.update({f"{_a}hipjoint": f"{_c}HipJoint", f"{_a}femur": f"{_b}UpLeg", f"{_a}tibia": f"{_b}Leg",
                           f"{_a}foot": f"{_b}Foot", f"{_a}toes": f"{_b}ToeBase", f"{_a}clavicle": f"{_b}Shoulder",
                           f"{_a}humerus": f"{_b}Arm", f"{_a}radius": f"{_b}ForeArm", f"{_a}wrist": f"{_b}Hand",
                           f"{_a}hand": f"{_b}FingerBase", f"{_a}fingers": f"{_b}HandIndex1",
                           f"{_a}thumb": f"{_c}Thumb"})


#: The largest motion-capture file read (ASF, AMC, BVH, labels), checked before reading: 600 s of a
#: 240 Hz capture fit (a CMU AMC takes about 0.1 MB per second at 120 Hz).
MAX_MOCAP_BYTES = 256 * 1024 * 1024
#: The largest magnitude of any number in a file (angles in degrees or radians, lengths, positions):
#: beyond it a rotation's sine has no correct digit left (1e308° read as a knee angle was off by 31°).
MAX_VALUE = 1e6
#: BVH ``Frame Time`` range (s), and the AMC ``rate_hz`` range as its inverse: 1 Hz to 10 kHz.
FRAME_TIME_RANGE_S = (1e-4, 1.0)
#: The most bones (ASF) or joints (BVH) a skeleton may have (CMU's have 31, Mixamo's 65 with fingers).
MAX_BONES = 1000
#: The most frames × bones read at once: each costs about 220 bytes of arrays (rotations, positions),
#: so this is about 0.9 GB; 600 s of a 31-bone CMU skeleton at 120 Hz is 2.2 million.
MAX_FRAME_BONES = 4_000_000
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


class MocapFormatError(FormatError):
    """A malformed ASF, AMC, BVH or labels file; the message names the file and the line."""


def _err(msg, source, line=None):
    return MocapFormatError(msg, source=source, line=line)


def _floats(tokens, source, line, what):
    out = []
    for tok in tokens:
        try:
            v = float(tok)
        except ValueError:
            raise _err(f"{what}: {tok!r} is not a number", source, line) from None
        if not math.isfinite(v):
            raise _err(f"{what}: {tok!r} is not a finite number", source, line)
        if abs(v) > MAX_VALUE:
            raise _err(f"{what}: {tok!r} is beyond ±{MAX_VALUE:,.0f}", source, line)
        out.append(v)
    return out


def _check_values(vals, tokens, source, line, what):
    """``vals`` (floats of ``tokens``) finite and within ±MAX_VALUE, else the error naming the token."""
    for v, tok in zip(vals, tokens, strict=True):
        if not (-MAX_VALUE <= v <= MAX_VALUE):
            _floats([tok], source, line, what)


def _read_lines(path):
    """The file's lines, split at LF, CRLF or CR only (``\\v``, ``\\f``, ``\\x85``, ``\\u2028`` … are
    not line breaks, so a line number is the one a text editor shows); the size is checked first."""
    path = Path(path)
    try:
        if path.is_dir():
            raise _err("is a folder, not a file", path)
        size = path.stat().st_size
        if size > MAX_MOCAP_BYTES:
            raise _err(f"{size} bytes: larger than the {MAX_MOCAP_BYTES} a motion-capture file may have", path)
        text = path.read_bytes().decode("utf-8-sig", errors="strict")
    except FileNotFoundError:
        raise _err("file not found", path) from None
    except UnicodeDecodeError as exc:
        raise _err(f"not a text file ({exc.reason} at byte {exc.start})", path) from None
    except OSError as exc:
        raise _err(f"cannot read: {exc.strerror}", path) from None
    if "\x00" in text:
        raise _err(f"not a text file (a NUL byte on line {text.count(chr(10), 0, text.index(chr(0))) + 1})", path)
    lines = _LINE_BREAK.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return path, lines


def _check_rate(rate_hz, source, line=None, what="rate"):
    lo, hi = FRAME_TIME_RANGE_S
    if not (1.0 / hi <= rate_hz <= 1.0 / lo):
        raise _err(f"{what} {rate_hz:g} Hz is outside {1 / hi:g}–{1 / lo:g} Hz", source, line)


def _check_frames(n, dt, source, line, bones=1):
    """The frame count and duration within a motion's limits (imitlab.motion), and frames × bones
    within :data:`MAX_FRAME_BONES`."""
    if n > MAX_FRAMES:
        raise _err(f"{n} frames: more than the {MAX_FRAMES} a motion may have", source, line)
    if n * bones > MAX_FRAME_BONES:
        raise _err(f"{n} frames of {bones} bones: more than the {MAX_FRAME_BONES:,} frame-bones read at once "
                   f"(about 0.9 GB)", source, line)
    if (n - 1) * dt > MAX_DURATION_S:
        raise _err(f"{n} frames of {dt:g} s last {(n - 1) * dt:g} s: longer than the {MAX_DURATION_S:g} s a "
                   f"motion may last", source, line)


# -- skeleton maps: bone names -> the retargeter's roles --------------------------------------------
#: The body parts the retargeter needs (imitlab.retarget), each played by one bone.
ROLES = ("pelvis", "chest", "head") + tuple(f"{s}_{p}" for s in "lr"
                                            for p in ("upper_arm", "forearm", "thigh", "shank", "foot"))
#: The built-in skeleton maps (``imitlab/io/skeleton-maps/<name>.json``), in the order tried.
BUILTIN_MAPS = ("cmu_bvh", "mixamo", "common", "cmu_asf")
_MAP_DIR = Path(__file__).with_name("skeleton-maps")
_MAX_MAP_BYTES = 1 << 20


def bone_key(name: str) -> str:
    """How bone names are matched: without a namespace prefix (``mixamorig:``, ``mixamorig1:`` …),
    case and the separators ``_ - . space`` ignored (``mixamorig:Left_Arm`` → ``leftarm``)."""
    return re.sub(r"[\s_.\-]", "", name.rsplit(":", 1)[-1]).lower()


@dataclass(frozen=True)
class SkeletonMap:
    """A skeleton map: which bone plays which of the retargeter's :data:`ROLES`.

    A JSON file ``{"name": ..., "doc": ..., "bones": {"<bone>": "<role>", ...}}``; several bones may
    play one role, and the first of them (in file order) that the skeleton has is taken.  Bone names
    match by :func:`bone_key`.  ``imitlab/io/skeleton-maps/`` holds the built-in ones; ``import-mocap
    --skeleton-map FILE`` takes one of yours (docs/mocap.md).
    """

    name: str
    source: str
    bones: tuple  # ((bone key, role), ...) in priority order

    @classmethod
    def load(cls, path) -> SkeletonMap:
        path = Path(path)
        import json

        try:
            size = path.stat().st_size
            if size > _MAX_MAP_BYTES:
                raise _err(f"{size} bytes: larger than the {_MAX_MAP_BYTES} a skeleton map may have", path)
            doc = json.loads(path.read_bytes().decode("utf-8-sig"))
        except FileNotFoundError:
            raise _err("skeleton map not found", path) from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise _err(f"not a JSON skeleton map ({' '.join(str(exc).split())})", path) from None
        except OSError as exc:
            raise _err(f"cannot read: {exc.strerror}", path) from None
        bones = doc.get("bones") if isinstance(doc, dict) else None
        if not isinstance(bones, dict) or not bones:
            raise _err('a skeleton map is a JSON object with "bones": {"<bone name>": "<role>", ...}', path)
        out = []
        for bone, role in bones.items():
            if role not in ROLES:
                raise _err(f"bone {bone!r}: unknown role {role!r}; roles are {', '.join(ROLES)}", path)
            out.append((bone_key(bone), role))
        name = doc.get("name") if isinstance(doc.get("name"), str) else path.stem
        return cls(name, str(path), tuple(out))

    def roles_for(self, bone_names) -> dict:
        """Role → the skeleton's bone that plays it, for the roles this map finds."""
        by_key = {}
        for b in bone_names:
            by_key.setdefault(bone_key(b), b)
        out = {}
        for key, role in self.bones:
            if role not in out and key in by_key:
                out[role] = by_key[key]
        return out


_BUILTIN: dict = {}


def builtin_map(name: str) -> SkeletonMap:
    """One of :data:`BUILTIN_MAPS`, read from the package."""
    if name not in BUILTIN_MAPS:
        raise ValueError(f"no built-in skeleton map {name!r}; they are {', '.join(BUILTIN_MAPS)}")
    if name not in _BUILTIN:
        _BUILTIN[name] = SkeletonMap.load(_MAP_DIR / f"{name}.json")
    return _BUILTIN[name]


def choose_roles(bone_names, skeleton_map: SkeletonMap | str | Path | None = None) -> tuple[dict, str]:
    """The roles of a skeleton's bones, and the name of the map that gave them.

    With ``skeleton_map`` None the built-in maps are tried (a ``mixamorig`` prefix puts Mixamo's
    first) and the first that finds every role is taken; if none does, the one that finds most.
    """
    if skeleton_map is not None:
        m = skeleton_map if isinstance(skeleton_map, SkeletonMap) else SkeletonMap.load(skeleton_map)
        return m.roles_for(bone_names), m.name
    order = list(BUILTIN_MAPS)
    if any(b.lower().startswith("mixamorig") for b in bone_names):
        order.remove("mixamo")
        order.insert(0, "mixamo")
    best = None
    for name in order:
        roles = builtin_map(name).roles_for(bone_names)
        if len(roles) == len(ROLES):
            return roles, name
        if best is None or len(roles) > len(best[0]):
            best = (roles, name)
    return best


def missing_roles_message(bone_names, roles, map_name, missing) -> str:
    """One line: the roles no bone plays, with the bones nearest each in name, and what to do."""
    import difflib

    keys = {bone_key(b): b for b in bone_names if b not in roles.values()}
    hints = []
    for role in missing:
        cands = {k for n in BUILTIN_MAPS for k, r in builtin_map(n).bones if r == role}
        scored = sorted(((max(difflib.SequenceMatcher(None, k, c).ratio() for c in cands), b)
                         for k, b in keys.items()), reverse=True)
        near = [b for k, (sc, b) in enumerate(scored[:2]) if sc >= (0.5 if k == 0 else 0.7)]
        hints.append(f"{role} ~ {' or '.join(near)}" if near else f"{role} ~ none")
    return (f"the skeleton has no bones for the roles {', '.join(missing)} (skeleton map {map_name}); "
            f"closest bones: {'; '.join(hints)}; pass --skeleton-map FILE (docs/mocap.md)")


# -- ASF ---------------------------------------------------------------------------------------
_AXES = {"rx": "x", "ry": "y", "rz": "z"}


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


def euler_matrices(axes: str, angles, *, intrinsic: bool, degrees: bool = True) -> np.ndarray:
    """Rotation matrices from Euler angles, (..., 3, 3); the same as
    ``scipy.spatial.transform.Rotation.from_euler`` (``axes`` upper case for intrinsic, lower case
    for extrinsic), without its per-call overhead.

    Intrinsic "ZYX" (about z, then the new y, then the new x) is Rz · Ry · Rx; extrinsic "xyz"
    (about x, then the fixed y, then the fixed z) is also Rz · Ry · Rx.
    """
    a = np.asarray(angles, dtype=float)
    if a.shape[-1] != len(axes):
        raise ValueError(f"{len(axes)} axes {axes!r} need as many angles, got shape {a.shape}")
    if degrees:
        a = np.radians(a)
    out = None
    seq = range(len(axes)) if intrinsic else range(len(axes) - 1, -1, -1)
    for k in seq:
        m = axis_rotation(axes[k].lower(), a[..., k])
        out = m if out is None else out @ m
    return out


def _euler(order: str, angles, degrees: bool, source, line) -> np.ndarray:
    order = order.strip()
    if sorted(order.upper()) != ["X", "Y", "Z"]:
        raise _err(f"rotation order {order!r} must be a permutation of XYZ", source, line)
    return euler_matrices(order.lower(), angles, intrinsic=False, degrees=degrees)


def read_asf(path) -> AsfSkeleton:
    """Read an Acclaim skeleton file.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    AsfSkeleton

    Raises
    ------
    MocapFormatError
        On a missing section or field, a non-numeric value, an unknown bone in the hierarchy, or
        a bone the hierarchy does not reach.
    """
    path, lines = _read_lines(path)
    section = None
    unit_len, degrees = None, True
    root = {"order": ["tx", "ty", "tz", "rx", "ry", "rz"], "axis": "XYZ", "position": [0.0] * 3,
            "orientation": [0.0] * 3}
    bones, cur, hier = {}, None, {}
    children_order = []
    last_field = None
    for ln, raw in enumerate(lines, start=1):
        s = raw.split("#", 1)[0].strip()
        if not s:
            continue
        if s.startswith(":"):
            key, *rest = s.split()
            section = key[1:].lower()
            if section == "version" or section == "name":
                continue
            if section in ("units", "documentation", "root", "bonedata", "hierarchy", "name", "version"):
                continue
            raise _err(f"unknown section {key!r}", path, ln)
        tok = s.split()
        if section == "units":
            if tok[0] == "length" and len(tok) > 1:
                unit_len = _floats(tok[1:2], path, ln, "units length")[0]
            elif tok[0] == "angle" and len(tok) > 1:
                degrees = tok[1].lower().startswith("deg")
        elif section == "root":
            if tok[0] == "order":
                root["order"] = [t.lower() for t in tok[1:]]
            elif tok[0] == "axis":
                root["axis"] = tok[1] if len(tok) > 1 else "XYZ"
            elif tok[0] in ("position", "orientation"):
                v = _floats(tok[1:], path, ln, f"root {tok[0]}")
                if len(v) != 3:
                    raise _err(f"root {tok[0]} needs 3 numbers, got {len(v)}", path, ln)
                root[tok[0]] = v
        elif section == "bonedata":
            if tok[0] == "begin":
                cur = {"line": ln, "dof": [], "limits": []}
                last_field = None
            elif tok[0] == "end":
                if cur is None:
                    raise _err("'end' without 'begin'", path, ln)
                for need in ("name", "direction", "length", "axis"):
                    if need not in cur:
                        raise _err(f"bone block starting at line {cur['line']} has no {need!r}", path, ln)
                if cur["name"] in bones or cur["name"] == "root":
                    raise _err(f"bone {cur['name']!r} is defined twice", path, ln)
                bones[cur["name"]] = cur
                if len(bones) >= MAX_BONES:
                    raise _err(f"more than the {MAX_BONES} bones a skeleton may have", path, ln)
                cur = None
            elif cur is None:
                raise _err(f"{tok[0]!r} outside a begin … end bone block", path, ln)
            elif tok[0] == "id":
                pass
            elif tok[0] == "name":
                cur["name"] = tok[1]
            elif tok[0] == "direction":
                v = _floats(tok[1:], path, ln, "direction")
                if len(v) != 3:
                    raise _err(f"direction needs 3 numbers, got {len(v)}", path, ln)
                cur["direction"] = v
            elif tok[0] == "length":
                cur["length"] = _floats(tok[1:2], path, ln, "length")[0]
            elif tok[0] == "axis":
                v = _floats(tok[1:4], path, ln, "axis")
                if len(v) != 3:
                    raise _err("axis needs 3 angles and an order", path, ln)
                cur["axis"] = (v, tok[4] if len(tok) > 4 else "XYZ", ln)
            elif tok[0] == "dof":
                bad = [t for t in tok[1:] if t.lower() not in ("rx", "ry", "rz", "tx", "ty", "tz", "l")]
                if bad:
                    raise _err(f"unknown dof {bad[0]!r} (expected rx, ry, rz, tx, ty, tz, l)", path, ln)
                cur["dof"] = [t.lower() for t in tok[1:]]
                last_field = "dof"
            elif tok[0] == "limits" or (last_field == "limits" and s.startswith("(")):
                nums = re.findall(r"[-+]?(?:inf|[0-9.]+(?:e[-+]?[0-9]+)?)", s.replace("limits", ""), re.I)
                cur["limits"].append(tuple(float(x) for x in nums[:2]))
                last_field = "limits"
            else:
                last_field = None
        elif section == "hierarchy":
            if tok[0] in ("begin", "end"):
                continue
            parent = tok[0]
            if parent != "root" and parent not in bones:
                raise _err(f"unknown bone {parent!r} in the hierarchy", path, ln)
            for c in tok[1:]:
                if c not in bones:
                    raise _err(f"unknown bone {c!r} in the hierarchy", path, ln)
                if c in hier:
                    raise _err(f"bone {c!r} has two parents in the hierarchy", path, ln)
                hier[c] = parent
                children_order.append(c)
    if cur is not None:
        raise _err(f"file ends inside the bone block that starts at line {cur['line']} (truncated?)", path,
                   len(lines))
    if not bones:
        raise _err("no :bonedata (not an ASF file?)", path, len(lines) or None)
    missing = [b for b in bones if b not in hier]
    if missing:
        raise _err(f"bones {missing} are not in the :hierarchy (truncated?)", path, len(lines))
    # parents before children
    names, parents = ["root"], [-1]
    where = {"root": 0}
    pending = list(children_order)
    while pending:  # passes in file order, as many as the tree is deep (at most MAX_BONES)
        left = []
        for c in pending:
            if hier[c] in where:
                where[c] = len(names)
                names.append(c)
                parents.append(where[hier[c]])
            else:
                left.append(c)
        if len(left) == len(pending):
            raise _err(f"the hierarchy has a cycle through {left}", path, None)
        pending = left
    B = len(names)
    dirs, lens, axes = np.zeros((B, 3)), np.zeros(B), np.zeros((B, 3, 3))
    dofs, limits = [], {}
    axes[0] = _euler(root["axis"], root["orientation"], degrees, path, None)
    dofs.append(tuple(root["order"]))
    for i, n in enumerate(names[1:], start=1):
        b = bones[n]
        d = np.asarray(b["direction"], float)
        norm = np.linalg.norm(d)
        if norm == 0:
            raise _err(f"bone {n!r} has a zero direction", path, b["line"])
        dirs[i] = d / norm
        lens[i] = b["length"]
        a, order, ln = b["axis"]
        axes[i] = _euler(order, a, degrees, path, ln)
        dofs.append(tuple(b["dof"]))
        limits[n] = b["limits"]
    unit_m = 0.0254 / unit_len if unit_len else None
    return AsfSkeleton(str(path), tuple(names), tuple(parents), dirs, lens, axes, tuple(dofs), limits,
                       np.asarray(root["position"], float), unit_m, degrees)


# -- the clip ------------------------------------------------------------------------------------
@dataclass
class MocapClip:
    """A motion-capture trial after forward kinematics.

    Attributes
    ----------
    name : str
    source : str
    rate_hz : float
    bones : tuple of str
        Parents before children; ``bones[0]`` is the root.
    parents : tuple of int
    directions : ndarray (B, 3)
        Unit rest direction of each bone in the rest pose's world frame (zero for zero-length bones).
    lengths : ndarray (B,)
    local : ndarray (T, B, 3, 3)
        Rotation of each bone relative to its parent (L).
    rotations : ndarray (T, B, 3, 3)
        World rotation of each bone (R = R_parent · L).
    starts, ends : ndarray (T, B, 3)
        Where each bone starts and ends, in file units.
    unit_m : float or None
        Metres per file unit.
    roles : dict of str to str
        Body parts (:data:`ROLES`: pelvis, chest, head, l_upper_arm, …) → bone name, for retargeting.
    skeleton_map : str
        The name of the skeleton map that gave ``roles``.
    """

    name: str
    source: str
    rate_hz: float
    bones: tuple
    parents: tuple
    directions: np.ndarray
    lengths: np.ndarray
    local: np.ndarray
    rotations: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    unit_m: float | None = None
    roles: dict = field(default_factory=dict)
    skeleton_map: str = ""

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    def __len__(self) -> int:
        return self.n_frames

    @property
    def t(self) -> np.ndarray:
        """Frame times in seconds, from 0."""
        return np.arange(self.n_frames) / self.rate_hz

    @property
    def duration(self) -> float:
        return (self.n_frames - 1) / self.rate_hz

    def index(self, bone: str) -> int:
        try:
            return self.bones.index(bone)
        except ValueError:
            raise KeyError(f"{self.name}: no bone {bone!r}; bones are {list(self.bones)}") from None

    def direction(self, bone: str) -> np.ndarray:
        """World direction of a bone, (T, 3): R · direction."""
        i = self.index(bone)
        return self.rotations[:, i] @ self.directions[i]

    def direction_in_parent(self, bone: str, rest_direction=None) -> np.ndarray:
        """The bone's direction in its parent's frame, (T, 3): L · direction."""
        i = self.index(bone)
        d = self.directions[i] if rest_direction is None else np.asarray(rest_direction, float)
        return self.local[:, i] @ d

    def role(self, part: str) -> str:
        """The bone that plays a body part (``"l_thigh"`` → ``"lfemur"``)."""
        if part not in self.roles:
            raise KeyError(f"{self.name}: no bone for {part!r}; known parts {sorted(self.roles)}")
        return self.roles[part]

    def frames(self, start: int = 0, stop: int | None = None) -> MocapClip:
        """Frames ``start:stop`` as a new clip."""
        sl = slice(start, stop)
        return MocapClip(self.name, self.source, self.rate_hz, self.bones, self.parents, self.directions,
                         self.lengths, self.local[sl], self.rotations[sl], self.starts[sl], self.ends[sl],
                         self.unit_m, dict(self.roles), self.skeleton_map)

    def missing_roles(self, need=ROLES) -> str | None:
        """None if a bone plays every role in ``need``, else the one-line reason (the missing roles,
        the nearest bone names, ``--skeleton-map``)."""
        missing = [r for r in need if r not in self.roles]
        if not missing:
            return None
        return missing_roles_message(self.bones, self.roles, self.skeleton_map or "none", missing)

    def __repr__(self):
        return (f"MocapClip({self.name!r}, {self.n_frames} frames at {self.rate_hz:g} Hz, "
                f"{len(self.bones)} bones)")


def _chain(local, parents, directions, lengths, root_pos, offsets=None, translations=None):
    """World rotations and bone ends by forward kinematics.

    ASF (``offsets`` None): a bone starts at its parent's end and ends at start + length · R · d.
    BVH: a joint starts at parent start + R_parent · offset (+ its own position channels,
    ``translations`` (T, B, 3)) and ends at start + length · R · d."""
    T, B = local.shape[:2]
    R = np.empty_like(local)
    starts = np.empty((T, B, 3))
    ends = np.empty((T, B, 3))
    for i in range(B):
        p = parents[i]
        if p < 0:
            R[:, i] = local[:, i]
            starts[:, i] = root_pos
        else:
            R[:, i] = R[:, p] @ local[:, i]
            starts[:, i] = ends[:, p] if offsets is None else starts[:, p] + R[:, p] @ offsets[i]
            if translations is not None:
                starts[:, i] += translations[:, i]
        ends[:, i] = starts[:, i] + lengths[i] * (R[:, i] @ directions[i])
    return R, starts, ends


def read_amc(path, skeleton: AsfSkeleton | str | Path, *, rate_hz: float = 120.0, name: str | None = None,
             skeleton_map=None) -> MocapClip:
    """Read an AMC motion through its skeleton and run forward kinematics.

    Parameters
    ----------
    path : path-like
        The ``.amc`` file.
    skeleton : AsfSkeleton or path-like
        The skeleton (or its ``.asf`` file).  CMU's ASFs share bone directions and axes, so any
        CMU ASF reads any CMU AMC up to bone lengths.
    rate_hz : float
        Frame rate (CMU: 120 Hz; AMC files do not store it).
    skeleton_map : SkeletonMap or path-like, optional
        Which bone plays which role (:func:`choose_roles`); default: the built-in maps.

    Returns
    -------
    MocapClip

    Raises
    ------
    MocapFormatError
        Naming the line: a bone the skeleton does not have, a wrong number of values for a bone's
        DOF, a non-numeric value, frames out of sequence, a bone missing from a frame, or a file
        that ends in the middle of a frame.
    """
    sk = skeleton if isinstance(skeleton, AsfSkeleton) else read_asf(skeleton)
    try:
        rate_hz = float(rate_hz)
    except (TypeError, ValueError):
        raise _err(f"rate_hz must be a number, got {rate_hz!r}", path) from None
    if not math.isfinite(rate_hz):
        raise _err(f"rate_hz must be a finite number, got {rate_hz!r}", path)
    _check_rate(rate_hz, path, what="the AMC's rate_hz")
    path, lines = _read_lines(path)
    degrees = sk.degrees
    idx = {n: i for i, n in enumerate(sk.names)}
    ndof = [len(d) for d in sk.dofs]
    need = {n for n, k in zip(sk.names, ndof, strict=True) if k > 0}
    frames, cur, cur_seen, cur_line, cur_no = [], None, set(), None, None

    def close(ln_next):
        miss = sorted(need - cur_seen, key=idx.get)
        if miss:
            end = "the file ends" if ln_next is None else "the next frame starts"
            raise _err(f"frame {cur_no} (from line {cur_line}) lacks bones {miss}: {end} (truncated?)", path,
                       len(lines) if ln_next is None else ln_next)
        frames.append(cur)

    for ln, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        if s.startswith(":"):
            if frames or cur is not None:
                raise _err(f"header line {s!r} after the first frame", path, ln)
            if s.upper() == ":RADIANS":
                degrees = False
            elif s.upper() == ":DEGREES":
                degrees = True
            continue
        tok = s.split()
        if len(tok) == 1 and tok[0].isdigit():
            no = int(tok[0])
            if cur is not None:
                close(ln)
                if no != cur_no + 1:
                    raise _err(f"frame number {no} follows frame {cur_no}; expected {cur_no + 1}", path, ln)
                if len(frames) >= MAX_FRAMES or len(frames) * len(sk.names) >= MAX_FRAME_BONES:
                    _check_frames(len(frames) + 1, 1.0 / float(rate_hz), path, ln, bones=len(sk.names))
            cur, cur_seen, cur_line, cur_no = [None] * len(sk.names), set(), ln, no
            continue
        if cur is None:
            raise _err(f"{tok[0]!r} before the first frame number", path, ln)
        bone = tok[0]
        if bone not in idx:
            raise _err(f"unknown bone {bone!r}: the skeleton {Path(sk.source).name} has no such bone", path, ln)
        i = idx[bone]
        try:
            vals = list(map(float, tok[1:]))
        except ValueError:
            vals = _floats(tok[1:], path, ln, f"bone {bone!r}")
        _check_values(vals, tok[1:], path, ln, f"bone {bone!r}")
        if len(vals) != ndof[i]:
            raise _err(f"bone {bone!r} has {ndof[i]} DOF ({' '.join(sk.dofs[i]) or 'none'}) in the skeleton, "
                       f"the line gives {len(vals)} values", path, ln)
        if bone in cur_seen:
            raise _err(f"bone {bone!r} appears twice in frame {cur_no}", path, ln)
        cur_seen.add(bone)
        cur[i] = vals
    if cur is None:
        raise _err("no frames (empty or not an AMC file)", path, len(lines) or None)
    close(None)
    _check_frames(len(frames), 1.0 / float(rate_hz), path, None, bones=len(sk.names))
    T, B = len(frames), len(sk.names)
    local = np.empty((T, B, 3, 3))
    root_pos = np.zeros((T, 3))
    for i in range(B):
        dof = sk.dofs[i]
        C = sk.axes[i]
        if not dof:
            local[:, i] = np.eye(3)
            continue
        vals = np.array([f[i] for f in frames], dtype=float)  # (T, ndof)
        rot = [k for k, d in enumerate(dof) if d in _AXES]
        if i == 0:
            for k, axis in enumerate("xyz"):
                if f"t{axis}" in dof:
                    root_pos[:, k] = vals[:, dof.index(f"t{axis}")]
            root_pos += sk.root_position
        if rot:
            M = euler_matrices("".join(_AXES[dof[k]] for k in rot), vals[:, rot], intrinsic=False, degrees=degrees)
        else:
            M = np.broadcast_to(np.eye(3), (T, 3, 3))
        local[:, i] = C @ M @ C.T
    R, starts, ends = _chain(local, sk.parents, sk.directions, sk.lengths, root_pos)
    roles, map_name = choose_roles(sk.names, skeleton_map)
    return MocapClip(name or path.stem, str(path), float(rate_hz), sk.names, sk.parents, sk.directions.copy(),
                     sk.lengths.copy(), local, R, starts, ends, sk.unit_m, roles, map_name)


# -- BVH ---------------------------------------------------------------------------------------
_BVH_CH = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"}


def read_bvh(path, *, name: str | None = None, unit_m: float | None = None, euler: str = "intrinsic",
             skeleton_map=None) -> MocapClip:
    """Read a BVH file and run forward kinematics.

    Parameters
    ----------
    path : path-like
    unit_m : float, optional
        Metres per file unit, if known.
    euler : {"intrinsic", "extrinsic"}
        How the rotation channels compose.  BVH is intrinsic in channel order (any order: ZYX,
        ZXY, YXZ …); "extrinsic" is there only to measure what the wrong reading costs (docs/mocap.md).
    skeleton_map : SkeletonMap or path-like, optional
        Which joint plays which role (:func:`choose_roles`); default: the built-in maps (CMU,
        Mixamo, Hips/Chest/LeftShoulder/LeftElbow/…).

    Returns
    -------
    MocapClip
        One bone per BVH joint (End Sites are not bones), rate 1 / Frame Time.

    Raises
    ------
    MocapFormatError
        Naming the line: a malformed HIERARCHY, no MOTION section, a bad Frames or Frame Time
        line, a frame with the wrong number of values, a non-numeric value, or fewer frames than
        declared (truncated).
    """
    if euler not in ("intrinsic", "extrinsic"):
        raise ValueError(f"euler must be 'intrinsic' or 'extrinsic', got {euler!r}")
    path, lines = _read_lines(path)
    names, parents, offsets, channels = [], [], [], []
    end_sites = {}  # joint index -> End Site offset
    stack = []
    pending = None  # ("joint", name) or ("end",)
    k = 0
    motion_line = None
    while k < len(lines):
        ln = k + 1
        s = lines[k].strip()
        k += 1
        if not s:
            continue
        tok = s.split()
        head = tok[0].upper()
        if head == "HIERARCHY":
            continue
        if head == "MOTION":
            motion_line = ln
            break
        if head in ("ROOT", "JOINT"):
            if len(tok) < 2:
                raise _err(f"{tok[0]} without a name", path, ln)
            if head == "ROOT" and names:
                raise _err("a second ROOT (only one skeleton per file is supported)", path, ln)
            if head == "JOINT" and not stack:
                raise _err("JOINT outside the ROOT's braces", path, ln)
            pending = ("joint", tok[1], head)
        elif head == "END":
            if not stack:
                raise _err("End Site outside a joint", path, ln)
            pending = ("end",)
        elif head == "{":
            if pending is None:
                raise _err("'{' without ROOT, JOINT or End Site", path, ln)
            if not stack and not (pending[0] == "joint" and pending[2] == "ROOT"):
                raise _err(f"'{{' of {'an End Site' if pending[0] == 'end' else 'a JOINT'} outside the ROOT's braces",
                           path, ln)
            if stack and isinstance(stack[-1], tuple):
                raise _err("'{' inside an End Site", path, ln)
            if pending[0] == "joint":
                if len(names) >= MAX_BONES:
                    raise _err(f"more than the {MAX_BONES} joints a skeleton may have", path, ln)
                names.append(pending[1])
                parents.append(stack[-1] if stack else -1)
                offsets.append(None)
                channels.append([])
                stack.append(len(names) - 1)
            else:
                stack.append(("end", stack[-1]))
            pending = None
        elif head == "}":
            if not stack:
                raise _err("unbalanced '}'", path, ln)
            stack.pop()
        elif head == "OFFSET":
            v = _floats(tok[1:], path, ln, "OFFSET")
            if len(v) != 3:
                raise _err(f"OFFSET needs 3 numbers, got {len(v)}", path, ln)
            if not stack:
                raise _err("OFFSET outside a joint", path, ln)
            top = stack[-1]
            if isinstance(top, tuple):
                end_sites[top[1]] = np.array(v)
            else:
                offsets[top] = np.array(v)
        elif head == "CHANNELS":
            if not stack or isinstance(stack[-1], tuple):
                raise _err("CHANNELS outside a joint", path, ln)
            try:
                n = int(tok[1])
            except (IndexError, ValueError):
                raise _err("CHANNELS needs a count", path, ln) from None
            chs = tok[2:]
            if len(chs) != n:
                raise _err(f"CHANNELS says {n} but lists {len(chs)}", path, ln)
            bad = [c for c in chs if c.lower() not in _BVH_CH]
            if bad:
                raise _err(f"unknown channel {bad[0]!r}", path, ln)
            channels[stack[-1]] = [c.lower() for c in chs]
        else:
            raise _err(f"unexpected {tok[0]!r} in the HIERARCHY", path, ln)
    if not names:
        raise _err("no HIERARCHY ROOT (not a BVH file?)", path, 1)
    if motion_line is None:
        raise _err("no MOTION section: the file ends after the HIERARCHY (truncated?)", path, len(lines))
    if stack:
        raise _err("the HIERARCHY's braces are not closed before MOTION", path, motion_line)
    for i, o in enumerate(offsets):
        if o is None:
            raise _err(f"joint {names[i]!r} has no OFFSET", path, motion_line)

    def field(label):
        nonlocal k
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines):
            raise _err(f"no {label!r} line after MOTION (truncated?)", path, len(lines))
        s, ln = lines[k].strip(), k + 1
        k += 1
        if not s.lower().startswith(label.lower()):
            raise _err(f"expected {label!r}, got {s[:40]!r}", path, ln)
        return s[len(label):].strip(), ln

    txt, frames_line = field("Frames:")
    try:
        n_frames = int(txt)
    except ValueError:
        raise _err(f"Frames: {txt!r} is not a whole number", path, frames_line) from None
    if n_frames < 1:
        raise _err(f"Frames: {n_frames}: a motion needs at least one frame", path, frames_line)
    if n_frames > MAX_FRAMES:
        raise _err(f"Frames: {n_frames}: more than the {MAX_FRAMES} a motion may have", path, frames_line)
    txt, ln = field("Frame Time:")
    dt = _floats([txt], path, ln, "Frame Time")[0]
    lo, hi = FRAME_TIME_RANGE_S
    if not lo <= dt <= hi:
        raise _err(f"Frame Time {txt} s is outside {lo:g}–{hi:g} s ({1 / hi:g}–{1 / lo:g} Hz)", path, ln)
    _check_frames(n_frames, dt, path, frames_line, bones=len(names))
    n_ch = sum(len(c) for c in channels)
    rows = [(j + 1, lines[j]) for j in range(k, len(lines)) if lines[j].strip()]  # the frames' lines
    data = np.empty((min(n_frames, len(rows)), n_ch))  # no larger than the file
    for f, (ln, text) in enumerate(rows[:n_frames]):
        tok = text.split()
        if len(tok) != n_ch:
            raise _err(f"frame {f} has {len(tok)} values, the HIERARCHY has {n_ch} channels", path, ln)
        try:
            data[f] = list(map(float, tok))
        except ValueError:
            _floats(tok, path, ln, f"frame {f}")
    if len(rows) > n_frames:
        raise _err(f"Frames: says {n_frames} (line {frames_line}) but the file has {len(rows)} frames; "
                   f"frame {n_frames} starts here", path, rows[n_frames][0])
    if len(rows) < n_frames:
        raise _err(f"Frames: says {n_frames} (line {frames_line}) but the file has {len(rows)} (truncated?)",
                   path, len(lines))
    bad = np.flatnonzero(~np.all(np.abs(data) <= MAX_VALUE, axis=1))  # also nan
    if bad.size:
        ln, text = rows[bad[0]]
        _check_values(data[bad[0]].tolist(), text.split(), path, ln, f"frame {bad[0]}")
    B = len(names)
    local = np.empty((n_frames, B, 3, 3))
    root_pos = np.zeros((n_frames, 3))
    col = 0
    trans = np.zeros((n_frames, B, 3))
    for i, chs in enumerate(channels):
        vals = data[:, col:col + len(chs)]
        col += len(chs)
        rot = [j for j, c in enumerate(chs) if c.endswith("rotation")]
        for j, c in enumerate(chs):
            if c.endswith("position"):
                trans[:, i, "xyz".index(c[0])] = vals[:, j]
        if rot:
            order = "".join(chs[j][0].upper() for j in rot)  # intrinsic, in channel order
            local[:, i] = euler_matrices(order, vals[:, rot], intrinsic=euler == "intrinsic")
        else:
            local[:, i] = np.eye(3)
    offs = np.array(offsets)
    root_pos = offs[0] + trans[:, 0]
    dirs, lens = np.zeros((B, 3)), np.zeros(B)
    children = {i: [] for i in range(B)}
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    for i in range(B):
        cand = [offs[j] for j in children[i]] + ([end_sites[i]] if i in end_sites else [])
        cand = [c for c in cand if np.linalg.norm(c) > 1e-9]
        if cand:
            lens[i] = np.linalg.norm(cand[0])
            dirs[i] = cand[0] / lens[i]
    # BVH: a joint starts at the parent's start + R_parent · offset (+ its own position channels)
    R, starts, ends = _chain(local, parents, dirs, lens, root_pos, offsets=offs, translations=trans)
    roles, map_name = choose_roles(names, skeleton_map)
    rate = 1.0 / dt
    if abs(rate - round(rate)) < 1e-4 * rate:  # "Frame Time: .0083333" is 120 Hz written to 7 digits
        rate = float(round(rate))
    return MocapClip(name or path.stem, str(path), rate, tuple(names), tuple(parents), dirs, lens, local, R,
                     starts, ends, unit_m, roles, map_name)


# -- labels ------------------------------------------------------------------------------------
def read_labels(path, *, rate_hz: float = 10.0) -> np.ndarray:
    """Read an exercise-label file: whitespace-separated integers, one per 1 / ``rate_hz`` s."""
    path, lines = _read_lines(path)
    out = []
    for ln, raw in enumerate(lines, start=1):
        for tok in raw.split():
            try:
                v = int(tok)
            except ValueError:
                raise _err(f"label {tok!r} is not a whole number", path, ln) from None
            if v not in LABEL_NAMES:
                raise _err(f"unknown label {v}; labels are {LABEL_NAMES}", path, ln)
            out.append(v)
    if not out:
        raise _err("no labels", path, None)
    return np.array(out, dtype=int)


def label_segments(labels, *, rate_hz: float = 10.0) -> list[dict]:
    """Runs of equal labels: ``[{"name", "label", "t0", "t1", "duration"}, …]`` in seconds."""
    labels = np.asarray(labels)
    edges = np.flatnonzero(np.diff(labels)) + 1
    starts = np.r_[0, edges]
    stops = np.r_[edges, len(labels)]
    return [{"name": LABEL_NAMES[int(labels[a])], "label": int(labels[a]), "t0": a / rate_hz, "t1": b / rate_hz,
             "duration": (b - a) / rate_hz} for a, b in zip(starts, stops, strict=True)]


def load_mocap(path, asf=None, **kw) -> MocapClip:
    """Read ``.amc`` (needs ``asf``) or ``.bvh`` by the file's suffix."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".bvh":
        return read_bvh(path, **kw)
    if suf == ".amc":
        if asf is None:
            raise _err("an AMC file needs its skeleton: pass the .asf file", path)
        return read_amc(path, asf, **kw)
    raise _err(f"unknown motion-capture format {path.suffix!r}: expected .amc or .bvh", path)
