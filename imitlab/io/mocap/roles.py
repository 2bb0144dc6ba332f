"""Skeleton maps: which bone of a capture plays which of the retargeter's roles, and the checks of a
map against the skeleton's own structure (numpy only).

A map (``imitlab/io/mocap/skeleton-maps/<name>.json``, or one of the user's) names bones; the roles
it gives are checked here against the skeleton's tree and rest geometry: one role per bone, the limbs
connected in the order the roles say (pelvis → thigh → shank → foot, chest → upper arm → forearm), no
role on a finger or on a bone too short to be a limb.  The sides (left roles on the person's left)
need the person's frame and are checked by :mod:`imitlab.bodyframe`.
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .reading import MocapFormatError, err

__all__ = ["ROLES", "BUILTIN_MAPS", "CMU_ROLES", "CMU_BVH_ROLES", "CMU_ASF_TO_BVH", "SkeletonMap", "builtin_map",
           "choose_roles", "bone_key", "bone_side", "is_finger", "missing_roles_message", "check_roles",
           "MAX_MAP_BYTES", "MAX_MAP_DEPTH", "MIN_LIMB_SHARE"]

#: The body parts the retargeter needs (imitlab.retarget), each played by one bone.
ROLES = ("pelvis", "chest", "head") + tuple(f"{s}_{p}" for s in "lr"
                                            for p in ("upper_arm", "forearm", "thigh", "shank", "foot"))
#: The built-in skeleton maps (``imitlab/io/mocap/skeleton-maps/<name>.json``), in the order tried.
BUILTIN_MAPS = ("cmu_bvh", "mixamo", "common", "cmu_asf")
_MAP_DIR = Path(__file__).with_name("skeleton-maps")
#: The largest skeleton map read (bytes), and its deepest nesting of JSON objects and lists (a map is 2).
MAX_MAP_BYTES = 1 << 20
MAX_MAP_DEPTH = 8
#: A limb role's bone (upper arm, forearm, thigh, shank) is at least this share of the skeleton's
#: height in the rest pose (a forearm is about 15%, a finger's bone 1–3%).
MIN_LIMB_SHARE = 0.06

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

# the limbs in order, each role a descendant of the one before
_CHAINS = [("pelvis", "l_thigh", "l_shank", "l_foot"), ("pelvis", "r_thigh", "r_shank", "r_foot"),
           ("pelvis", "chest", "l_upper_arm", "l_forearm"), ("pelvis", "chest", "r_upper_arm", "r_forearm"),
           ("pelvis", "chest", "head")]
_LIMBS = tuple(f"{s}_{p}" for s in "lr" for p in ("upper_arm", "forearm", "thigh", "shank"))
_FINGER = re.compile(r"thumb|index|middle|ring|pinky|pinkie|little|finger")
_ASF_PARTS = ("femur", "tibia", "foot", "toes", "humerus", "radius", "wrist", "hand", "fingers", "thumb",
              "clavicle", "hipjoint")


def bone_key(name: str) -> str:
    """How bone names are matched: without a namespace prefix (``mixamorig:``, ``mixamorig1:`` …),
    case and the separators ``_ - . space`` ignored (``mixamorig:Left_Arm`` → ``leftarm``)."""
    return re.sub(r"[\s_.\-]", "", name.rsplit(":", 1)[-1]).lower()


def _tokens(name: str) -> list:
    base = name.rsplit(":", 1)[-1]
    base = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", base)
    base = re.sub(r"([A-Z])([A-Z][a-z])", r"\1 \2", base)
    return [t for t in re.split(r"[\s_.\-]+", base.lower()) if t]


def bone_side(name: str) -> str | None:
    """``"l"``, ``"r"`` or None: the side a bone's name says (LeftArm, upperarm.L, foot_r, lfemur, LHipJoint)."""
    tok = _tokens(name)
    for side, words in (("l", ("left", "l", "lt", "lft")), ("r", ("right", "r", "rt", "rgt"))):
        if any(t in words for t in tok):
            return side
    if len(tok) == 1 and tok[0][:1] in "lr" and tok[0][1:] in _ASF_PARTS:
        return tok[0][0]
    return None


def is_finger(name: str) -> bool:
    """A bone named as a finger or thumb (LeftHandIndex1, RightThumb, lfingers …)."""
    return bool(_FINGER.search(bone_key(name)))


def _json_depth(text: str) -> int:
    """The deepest nesting of objects and lists in a JSON text (strings skipped), without parsing."""
    depth = best = 0
    in_str = esc = False
    for ch in text:
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            best = max(best, depth)
        elif ch in "]}":
            depth -= 1
    return best


def _no_duplicates(path):
    def hook(pairs):
        seen = set()
        for k, _ in pairs:
            if k in seen:
                raise err(f"the key {k!r} appears twice in one object (a JSON map names each bone once)", path)
            seen.add(k)
        return dict(pairs)
    return hook


def _read_map(path) -> dict:
    try:
        size = path.stat().st_size
        if size > MAX_MAP_BYTES:
            raise err(f"{size} bytes: larger than the {MAX_MAP_BYTES} a skeleton map may have", path)
        text = path.read_bytes().decode("utf-8-sig")
        if _json_depth(text) > MAX_MAP_DEPTH:
            raise err(f"nested deeper than the {MAX_MAP_DEPTH} levels a skeleton map may have (a map is "
                      '{"bones": {"<bone>": "<role>"}})', path)
        return json.loads(text, object_pairs_hook=_no_duplicates(path))
    except FileNotFoundError:
        raise err("skeleton map not found", path) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise err(f"not a JSON skeleton map ({' '.join(str(exc).split())})", path) from None
    except RecursionError:
        raise err(f"nested deeper than the {MAX_MAP_DEPTH} levels a skeleton map may have", path) from None
    except OSError as exc:
        raise err(f"cannot read: {exc.strerror}", path) from None


@dataclass(frozen=True)
class SkeletonMap:
    """A skeleton map: which bone plays which of the retargeter's :data:`ROLES`.

    A JSON file ``{"name": ..., "doc": ..., "bones": {"<bone>": "<role>", ...}}``; several bones may
    play one role, and the first of them (in file order) that the skeleton has is taken.  Bone names
    match by :func:`bone_key`.  ``imitlab/io/mocap/skeleton-maps/`` holds the built-in ones;
    ``import-mocap --skeleton-map FILE`` takes one of yours (docs/mocap.md).
    """

    name: str
    source: str
    bones: tuple  # ((bone key, role), ...) in priority order
    builtin: bool = False

    @classmethod
    def load(cls, path, *, builtin: bool = False) -> SkeletonMap:
        path = Path(path)
        doc = _read_map(path)
        bones = doc.get("bones") if isinstance(doc, dict) else None
        if not isinstance(bones, dict) or not bones:
            raise err('a skeleton map is a JSON object with "bones": {"<bone name>": "<role>", ...}', path)
        out, keys = [], {}
        for bone, role in bones.items():
            if not isinstance(role, str) or role not in ROLES:
                raise err(f"bone {bone!r}: unknown role {role!r}; roles are {', '.join(ROLES)}", path)
            key = bone_key(bone)
            if key in keys:
                raise err(f"bones {keys[key]!r} and {bone!r} are the same name (case, prefix and separators "
                          "do not count)", path)
            keys[key] = bone
            out.append((key, role))
        name = doc.get("name") if isinstance(doc.get("name"), str) else path.stem
        return cls(name, str(path), tuple(out), builtin)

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


def builtin_map(name: str) -> SkeletonMap:
    """One of :data:`BUILTIN_MAPS`, read from the package."""
    if name not in BUILTIN_MAPS:
        raise MocapFormatError(f"no built-in skeleton map {name!r}; they are {', '.join(BUILTIN_MAPS)}")
    return SkeletonMap.load(_MAP_DIR / f"{name}.json", builtin=True)


def choose_roles(bone_names, skeleton_map: SkeletonMap | str | Path | None = None, parents=None) -> tuple[dict, str]:
    """The roles of a skeleton's bones, and the name of the map that gave them.

    With ``skeleton_map`` None the built-in maps are tried (a ``mixamorig`` prefix puts Mixamo's
    first) and the first that finds every role is taken; if none does, the one that finds most.  With
    a built-in map and ``parents`` (the tree), the chest is the bone both upper arms hang from (their
    nearest common ancestor: CMU's Spine1, Mixamo's Spine2, MocapBank's Chest2), whatever it is named.
    """
    if skeleton_map is not None:
        m = skeleton_map if isinstance(skeleton_map, SkeletonMap) else SkeletonMap.load(skeleton_map)
        roles = m.roles_for(bone_names)
        return (_chest_from_arms(roles, bone_names, parents) if m.builtin else roles), m.name
    order = list(BUILTIN_MAPS)
    if any(b.lower().startswith("mixamorig") for b in bone_names):
        order.remove("mixamo")
        order.insert(0, "mixamo")
    best = None
    for name in order:
        roles = _chest_from_arms(builtin_map(name).roles_for(bone_names), bone_names, parents)
        if len(roles) == len(ROLES):
            return roles, name
        if best is None or len(roles) > len(best[0]):
            best = (roles, name)
    return best


def _ancestors(i, parents) -> list:
    out = []
    while i >= 0:
        out.append(i)
        i = parents[i]
    return out


def _chest_from_arms(roles, bone_names, parents) -> dict:
    names = list(bone_names)
    if parents is None or not all(r in roles for r in ("l_upper_arm", "r_upper_arm", "pelvis")):
        return roles
    la = _ancestors(parents[names.index(roles["l_upper_arm"])], parents)
    ra = set(_ancestors(parents[names.index(roles["r_upper_arm"])], parents))
    common = next((i for i in la if i in ra), None)
    pelvis = names.index(roles["pelvis"])
    taken = {b for r, b in roles.items() if r != "chest"}
    if common is not None and common != pelvis and pelvis in _ancestors(common, parents) \
            and names[common] not in taken:
        return {**roles, "chest": names[common]}
    return roles


def missing_roles_message(clip, missing) -> str:
    """One line: the roles no bone plays, with the bones nearest each in name (on the role's side,
    never a finger, never a bone that plays another role), and what to do."""
    roles = clip.roles
    free = [b for b in clip.bones if b not in roles.values() and not is_finger(b)]
    hints = []
    for role in missing:
        side = role[0] if role[1] == "_" else None
        cands = {k for n in BUILTIN_MAPS for k, r in builtin_map(n).bones if r == role}
        pool = [b for b in free if bone_side(b) == side]
        scored = sorted(((max(difflib.SequenceMatcher(None, bone_key(b), c).ratio() for c in cands), b)
                         for b in pool), reverse=True)
        near = [b for k, (sc, b) in enumerate(scored[:2]) if sc >= (0.5 if k == 0 else 0.7)]
        hints.append(f"{role} ~ {' or '.join(near)}" if near else f"{role} ~ none")
    return (f"the skeleton has no bones for the roles {', '.join(missing)} (skeleton map "
            f"{clip.skeleton_map or 'none'}); closest bones: {'; '.join(hints)}; pass --skeleton-map FILE "
            "(docs/mocap.md)")


def _height(clip) -> float:
    p = clip.rest_points()
    ends = p + clip.lengths[:, None] * clip.directions
    pts = np.vstack([p, ends])
    return float(np.max(np.ptp(pts, axis=0)))


def check_roles(clip) -> None:
    """The map's roles against the skeleton: one role per bone, each limb's roles in the tree's order,
    no role on a finger, no limb on a bone shorter than :data:`MIN_LIMB_SHARE` of the skeleton.  Raises
    :class:`MocapFormatError` with one line naming the bones."""
    roles, where = clip.roles, f"(skeleton map {clip.skeleton_map})"
    by_bone = {}
    for role, bone in roles.items():
        if bone in by_bone:
            raise err(f"bone {bone!r} plays two roles, {by_bone[bone]} and {role} {where}: one bone, one role",
                      clip.source)
        by_bone[bone] = role
    for role, bone in roles.items():
        if is_finger(bone):
            raise err(f"bone {bone!r} ({role}) is a finger {where}", clip.source)
    idx = {r: clip.index(b) for r, b in roles.items()}
    for chain in _CHAINS:
        have = [r for r in chain if r in idx]
        for up, down in zip(have, have[1:], strict=False):
            if idx[up] not in _ancestors(clip.parents[idx[down]], clip.parents):
                raise err(f"bone {roles[down]!r} ({down}) does not hang from {roles[up]!r} ({up}) in the skeleton's "
                          f"tree {where}: the roles of a limb follow its bones", clip.source)
    height = _height(clip)
    for role in _LIMBS:
        if role in idx and 0 < clip.lengths[idx[role]] < MIN_LIMB_SHARE * height:
            raise err(f"bone {roles[role]!r} ({role}) is {100 * clip.lengths[idx[role]] / height:.1f}% of the "
                      f"skeleton's height, too short for a limb (a finger or a helper bone?) {where}", clip.source)
