"""Acclaim motion files (AMC), read through their skeleton (ASF).

An AMC line gives a bone's motion M in its own frame, extrinsic in the order of the bone's ``dof``
list; the local rotation is L = C · M · C⁻¹ (C the bone's ASF axis), the world rotation R = R_parent
· L, and the bone ends at its parent's end plus length · R · direction.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...motion import MAX_FRAMES
from .asf import AsfSkeleton, read_asf
from .clip import MocapClip
from .kinematics import euler_matrices, forward_kinematics
from .reading import MAX_FRAME_BONES, check_frames, check_rate, check_values, err, floats, read_lines
from .roles import check_roles, choose_roles

__all__ = ["read_amc"]

_AXES = {"rx": "x", "ry": "y", "rz": "z"}


def _rate(rate_hz, path) -> float:
    try:
        rate_hz = float(rate_hz)
    except (TypeError, ValueError):
        raise err(f"rate_hz must be a number, got {rate_hz!r}", path) from None
    if not math.isfinite(rate_hz):
        raise err(f"rate_hz must be a finite number, got {rate_hz!r}", path)
    check_rate(rate_hz, path, what="the AMC's rate_hz")
    return rate_hz


class _Frames:
    """The frames of an AMC file, one bone line at a time: per frame, each bone's values."""

    def __init__(self, sk, path, lines, rate_hz):
        self.sk, self.path, self.lines, self.rate = sk, path, lines, rate_hz
        self.idx = {n: i for i, n in enumerate(sk.names)}
        self.ndof = [len(d) for d in sk.dofs]
        self.need = {n for n, k in zip(sk.names, self.ndof, strict=True) if k > 0}
        self.frames, self.cur, self.seen, self.cur_line, self.cur_no = [], None, set(), None, None
        self.degrees = sk.degrees

    def close(self, ln_next):
        miss = sorted(self.need - self.seen, key=self.idx.get)
        if miss:
            end = "the file ends" if ln_next is None else "the next frame starts"
            raise err(f"frame {self.cur_no} (from line {self.cur_line}) lacks bones {miss}: {end} (truncated?)",
                      self.path, len(self.lines) if ln_next is None else ln_next)
        self.frames.append(self.cur)

    def header(self, s, ln):
        if self.frames or self.cur is not None:
            raise err(f"header line {s!r} after the first frame", self.path, ln)
        if s.upper() == ":RADIANS":
            self.degrees = False
        elif s.upper() == ":DEGREES":
            self.degrees = True

    def frame_number(self, no, ln):
        if self.cur is not None:
            self.close(ln)
            if no != self.cur_no + 1:
                raise err(f"frame number {no} follows frame {self.cur_no}; expected {self.cur_no + 1}", self.path, ln)
            B = len(self.sk.names)
            if len(self.frames) >= MAX_FRAMES or len(self.frames) * B >= MAX_FRAME_BONES:
                check_frames(len(self.frames) + 1, 1.0 / self.rate, self.path, ln, bones=B)
        self.cur, self.seen, self.cur_line, self.cur_no = [None] * len(self.sk.names), set(), ln, no

    def bone_line(self, tok, ln):
        path = self.path
        if self.cur is None:
            raise err(f"{tok[0]!r} before the first frame number", path, ln)
        bone = tok[0]
        if bone not in self.idx:
            raise err(f"unknown bone {bone!r}: the skeleton {Path(self.sk.source).name} has no such bone", path, ln)
        i = self.idx[bone]
        try:
            vals = list(map(float, tok[1:]))
        except ValueError:
            vals = floats(tok[1:], path, ln, f"bone {bone!r}")
        check_values(vals, tok[1:], path, ln, f"bone {bone!r}")
        if len(vals) != self.ndof[i]:
            raise err(f"bone {bone!r} has {self.ndof[i]} DOF ({' '.join(self.sk.dofs[i]) or 'none'}) in the "
                      f"skeleton, the line gives {len(vals)} values", path, ln)
        if bone in self.seen:
            raise err(f"bone {bone!r} appears twice in frame {self.cur_no}", path, ln)
        self.seen.add(bone)
        self.cur[i] = vals

    def read(self) -> list:
        for ln, raw in enumerate(self.lines, start=1):
            s = raw.strip()
            if not s or s.startswith("#"):
                continue
            if s.startswith(":"):
                self.header(s, ln)
                continue
            tok = s.split()
            if len(tok) == 1 and tok[0].isdigit():
                self.frame_number(int(tok[0]), ln)
            else:
                self.bone_line(tok, ln)
        if self.cur is None:
            raise err("no frames (empty or not an AMC file)", self.path, len(self.lines) or None)
        self.close(None)
        check_frames(len(self.frames), 1.0 / self.rate, self.path, None, bones=len(self.sk.names))
        return self.frames


def _local(sk, frames, degrees):
    """L = C · M · C⁻¹ of every bone and frame, and the root's positions."""
    T, B = len(frames), len(sk.names)
    local = np.empty((T, B, 3, 3))
    root_pos = np.zeros((T, 3))
    for i in range(B):
        dof = sk.dofs[i]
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
        local[:, i] = sk.axes[i] @ M @ sk.axes[i].T
    return local, root_pos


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

    Raises
    ------
    MocapFormatError
        Naming the line: a bone the skeleton does not have, a wrong number of values for a bone's
        DOF, a non-numeric value, frames out of sequence, a bone missing from a frame, or a file
        that ends in the middle of a frame; or a map whose roles do not fit the skeleton.
    """
    sk = skeleton if isinstance(skeleton, AsfSkeleton) else read_asf(skeleton)
    rate_hz = _rate(rate_hz, path)
    path, lines = read_lines(path)
    reader = _Frames(sk, path, lines, rate_hz)
    frames = reader.read()
    local, root_pos = _local(sk, frames, reader.degrees)
    R, starts, ends = forward_kinematics(local, sk.parents, sk.directions, sk.lengths, root_pos)
    eye = np.broadcast_to(np.eye(3), (1, len(sk.names), 3, 3))
    rest = forward_kinematics(eye, sk.parents, sk.directions, sk.lengths, np.zeros((1, 3)))[1][0]
    roles, map_name = choose_roles(sk.names, skeleton_map, sk.parents)
    clip = MocapClip(name or path.stem, str(path), float(rate_hz), sk.names, sk.parents, sk.directions.copy(),
                     sk.lengths.copy(), local, R, starts, ends, sk.unit_m, roles, map_name, rest)
    check_roles(clip)
    return clip
