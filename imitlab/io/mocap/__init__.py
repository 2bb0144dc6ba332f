"""Human motion capture: Acclaim ASF/AMC and BVH readers with forward kinematics (numpy only).

Both formats describe a tree of bones and, per frame, each bone's rotation relative to its parent.
The readers turn them into one :class:`MocapClip`: per frame and bone the world rotation, and the
bone's start and end points; the skeleton maps say which bone plays which of the retargeter's roles.

* :mod:`~imitlab.io.mocap.asf`, :mod:`~imitlab.io.mocap.amc`, :mod:`~imitlab.io.mocap.bvh`: the formats;
* :mod:`~imitlab.io.mocap.roles`: the roles, the skeleton maps and their checks;
* :mod:`~imitlab.io.mocap.clip`: the clip; :mod:`~imitlab.io.mocap.labels`: CMU's exercise labels;
* :mod:`~imitlab.io.mocap.reading`, :mod:`~imitlab.io.mocap.kinematics`: what the readers share.

Lengths are in the file's units; :attr:`MocapClip.unit_m` converts them to metres when known.  The
file's axes do not matter: :mod:`imitlab.bodyframe` finds the person's vertical and facing from the
data (docs/mocap.md).  Bad input raises :class:`MocapFormatError`, whose message names the file and
the line.
"""

from __future__ import annotations

from pathlib import Path

from .amc import read_amc
from .asf import AsfSkeleton, read_asf
from .bvh import read_bvh
from .clip import MocapClip
from .kinematics import euler_matrices, forward_kinematics
from .labels import LABEL_NAMES, label_segments, read_labels
from .reading import FRAME_TIME_RANGE_S, MAX_BONES, MAX_FRAME_BONES, MAX_MOCAP_BYTES, MAX_VALUE, MocapFormatError, err
from .roles import (
    BUILTIN_MAPS,
    CMU_ASF_TO_BVH,
    CMU_BVH_ROLES,
    CMU_ROLES,
    ROLES,
    SkeletonMap,
    bone_key,
    bone_side,
    builtin_map,
    check_roles,
    choose_roles,
    is_finger,
    missing_roles_message,
)

__all__ = ["MAX_MOCAP_BYTES", "MAX_VALUE", "MAX_BONES", "MAX_FRAME_BONES", "FRAME_TIME_RANGE_S", "MocapFormatError",
           "AsfSkeleton", "MocapClip", "read_asf", "read_amc", "read_bvh", "read_labels", "label_segments",
           "load_mocap", "LABEL_NAMES", "CMU_ROLES", "CMU_BVH_ROLES", "CMU_ASF_TO_BVH", "ROLES", "BUILTIN_MAPS",
           "SkeletonMap", "builtin_map", "choose_roles", "bone_key", "bone_side", "is_finger", "check_roles",
           "missing_roles_message", "euler_matrices", "forward_kinematics"]


def load_mocap(path, asf=None, **kw) -> MocapClip:
    """Read ``.amc`` (needs ``asf``) or ``.bvh`` by the file's suffix."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf == ".bvh":
        return read_bvh(path, **kw)
    if suf == ".amc":
        if asf is None:
            raise err("an AMC file needs its skeleton: pass the .asf file", path)
        return read_amc(path, asf, **kw)
    raise err(f"unknown motion-capture format {path.suffix!r}: expected .amc or .bvh", path)
