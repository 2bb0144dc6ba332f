"""Biovision hierarchy files (BVH): the skeleton (``HIERARCHY``) and its channels per frame (``MOTION``).

A joint's rotation channels are *intrinsic* in channel order (``Zrotation Yrotation Xrotation``:
about z, then the new y, then the new x); R = R_parent · L; a joint sits at its parent's position
plus R_parent · OFFSET (plus its position channels).  A BVH joint is read as the bone from that
joint to its first child with a non-zero OFFSET (or its End Site).
"""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...motion import MAX_FRAMES
from .clip import MocapClip
from .kinematics import euler_matrices, forward_kinematics
from .reading import FRAME_TIME_RANGE_S, MAX_BONES, MAX_VALUE, check_frames, check_values, err, floats, read_lines
from .roles import check_roles, choose_roles

__all__ = ["read_bvh"]

_BVH_CH = {"xposition", "yposition", "zposition", "xrotation", "yrotation", "zrotation"}


class _Hierarchy:
    """The ``HIERARCHY`` section, line by line: joints, parents, offsets, channels and End Sites."""

    def __init__(self, path):
        self.path = path
        self.names, self.parents, self.offsets, self.channels, self.lines_of = [], [], [], [], {}
        self.end_sites = {}  # joint index -> End Site offset
        self.stack, self.pending = [], None  # ("joint", name, head, line) or ("end",)

    def joint(self, tok, head, ln):
        if len(tok) < 2:
            raise err(f"{tok[0]} without a name", self.path, ln)
        if head == "ROOT" and self.names:
            raise err("a second ROOT (only one skeleton per file is supported)", self.path, ln)
        if head == "JOINT" and not self.stack:
            raise err("JOINT outside the ROOT's braces", self.path, ln)
        if tok[1] in self.lines_of:
            raise err(f"joint {tok[1]!r} is defined twice (first on line {self.lines_of[tok[1]]}): each joint needs "
                      "its own name", self.path, ln)
        self.pending = ("joint", tok[1], head, ln)

    def open(self, ln):
        pending, stack = self.pending, self.stack
        if pending is None:
            raise err("'{' without ROOT, JOINT or End Site", self.path, ln)
        if not stack and not (pending[0] == "joint" and pending[2] == "ROOT"):
            raise err(f"'{{' of {'an End Site' if pending[0] == 'end' else 'a JOINT'} outside the ROOT's braces",
                      self.path, ln)
        if stack and isinstance(stack[-1], tuple):
            raise err("'{' inside an End Site", self.path, ln)
        if pending[0] == "joint":
            if len(self.names) >= MAX_BONES:
                raise err(f"more than the {MAX_BONES} joints a skeleton may have", self.path, ln)
            self.names.append(pending[1])
            self.lines_of[pending[1]] = pending[3]
            self.parents.append(stack[-1] if stack else -1)
            self.offsets.append(None)
            self.channels.append([])
            stack.append(len(self.names) - 1)
        else:
            stack.append(("end", stack[-1]))
        self.pending = None

    def offset(self, tok, ln):
        v = floats(tok[1:], self.path, ln, "OFFSET")
        if len(v) != 3:
            raise err(f"OFFSET needs 3 numbers, got {len(v)}", self.path, ln)
        if not self.stack:
            raise err("OFFSET outside a joint", self.path, ln)
        top = self.stack[-1]
        if isinstance(top, tuple):
            self.end_sites[top[1]] = np.array(v)
        else:
            self.offsets[top] = np.array(v)

    def channel_list(self, tok, ln):
        if not self.stack or isinstance(self.stack[-1], tuple):
            raise err("CHANNELS outside a joint", self.path, ln)
        try:
            n = int(tok[1])
        except (IndexError, ValueError):
            raise err("CHANNELS needs a count", self.path, ln) from None
        chs = tok[2:]
        if len(chs) != n:
            raise err(f"CHANNELS says {n} but lists {len(chs)}", self.path, ln)
        bad = [c for c in chs if c.lower() not in _BVH_CH]
        if bad:
            raise err(f"unknown channel {bad[0]!r}", self.path, ln)
        chs = [c.lower() for c in chs]
        for kind in ("rotation", "position"):
            axes = sorted(c[0] for c in chs if c.endswith(kind))
            if axes and axes != ["x", "y", "z"]:
                raise err(f"joint {self.names[self.stack[-1]]!r} has {kind} channels {', '.join(axes)}: a joint "
                          f"has none or one each of X, Y and Z", self.path, ln)
        self.channels[self.stack[-1]] = chs

    def line(self, tok, ln) -> bool:
        """Read one line; False at MOTION."""
        head = tok[0].upper()
        if head == "MOTION":
            return False
        if head in ("ROOT", "JOINT"):
            self.joint(tok, head, ln)
        elif head == "END":
            if not self.stack:
                raise err("End Site outside a joint", self.path, ln)
            self.pending = ("end",)
        elif head == "{":
            self.open(ln)
        elif head == "}":
            if not self.stack:
                raise err("unbalanced '}'", self.path, ln)
            self.stack.pop()
        elif head == "OFFSET":
            self.offset(tok, ln)
        elif head == "CHANNELS":
            self.channel_list(tok, ln)
        elif head != "HIERARCHY":
            raise err(f"unexpected {tok[0]!r} in the HIERARCHY", self.path, ln)
        return True


def _hierarchy(path, lines):
    """The parsed HIERARCHY and the index of the line after MOTION."""
    h = _Hierarchy(path)
    k, motion_line = 0, None
    while k < len(lines):
        s = lines[k].strip()
        k += 1
        if s and not h.line(s.split(), k):
            motion_line = k
            break
    if not h.names:
        raise err("no HIERARCHY ROOT (not a BVH file?)", path, 1)
    if motion_line is None:
        raise err("no MOTION section: the file ends after the HIERARCHY (truncated?)", path, len(lines))
    if h.stack:
        raise err("the HIERARCHY's braces are not closed before MOTION", path, motion_line)
    for i, o in enumerate(h.offsets):
        if o is None:
            raise err(f"joint {h.names[i]!r} has no OFFSET", path, motion_line)
    return h, k


def _field(path, lines, k, label):
    while k < len(lines) and not lines[k].strip():
        k += 1
    if k >= len(lines):
        raise err(f"no {label!r} line after MOTION (truncated?)", path, len(lines))
    s, ln = lines[k].strip(), k + 1
    if not s.lower().startswith(label.lower()):
        raise err(f"expected {label!r}, got {s[:40]!r}", path, ln)
    return s[len(label):].strip(), ln, k + 1


def _motion_header(path, lines, k, n_bones):
    """``Frames:`` and ``Frame Time:``: (frames, frame time, the Frames line, the index after them)."""
    txt, frames_line, k = _field(path, lines, k, "Frames:")
    try:
        n_frames = int(txt)
    except ValueError:
        raise err(f"Frames: {txt!r} is not a whole number", path, frames_line) from None
    if n_frames < 1:
        raise err(f"Frames: {n_frames}: a motion needs at least one frame", path, frames_line)
    if n_frames > MAX_FRAMES:
        raise err(f"Frames: {n_frames}: more than the {MAX_FRAMES} a motion may have", path, frames_line)
    txt, ln, k = _field(path, lines, k, "Frame Time:")
    dt = floats([txt], path, ln, "Frame Time")[0]
    lo, hi = FRAME_TIME_RANGE_S
    if not lo <= dt <= hi:
        raise err(f"Frame Time {txt} s is outside {lo:g}–{hi:g} s ({1 / hi:g}–{1 / lo:g} Hz)", path, ln)
    check_frames(n_frames, dt, path, frames_line, bones=n_bones)
    return n_frames, dt, frames_line, k


def _frame_data(path, lines, k, n_frames, n_ch, frames_line):
    """The frames' values (n_frames, n_ch), each line checked."""
    rows = [(j + 1, lines[j]) for j in range(k, len(lines)) if lines[j].strip()]
    data = np.empty((min(n_frames, len(rows)), n_ch))  # no larger than the file
    for f, (ln, text) in enumerate(rows[:n_frames]):
        tok = text.split()
        if len(tok) != n_ch:
            raise err(f"frame {f} has {len(tok)} values, the HIERARCHY has {n_ch} channels", path, ln)
        try:
            data[f] = list(map(float, tok))
        except ValueError:
            floats(tok, path, ln, f"frame {f}")
    if len(rows) > n_frames:
        raise err(f"Frames: says {n_frames} (line {frames_line}) but the file has {len(rows)} frames; "
                  f"frame {n_frames} starts here", path, rows[n_frames][0])
    if len(rows) < n_frames:
        raise err(f"Frames: says {n_frames} (line {frames_line}) but the file has {len(rows)} (truncated?)",
                  path, len(lines))
    bad = np.flatnonzero(~np.all(np.abs(data) <= MAX_VALUE, axis=1))  # also nan
    if bad.size:
        ln, text = rows[bad[0]]
        check_values(data[bad[0]].tolist(), text.split(), path, ln, f"frame {bad[0]}")
    return data


def _local(channels, data, n_frames, intrinsic):
    """Each joint's local rotation (T, B, 3, 3) and position channels (T, B, 3)."""
    B = len(channels)
    local = np.empty((n_frames, B, 3, 3))
    trans = np.zeros((n_frames, B, 3))
    col = 0
    for i, chs in enumerate(channels):
        vals = data[:, col:col + len(chs)]
        col += len(chs)
        rot = [j for j, c in enumerate(chs) if c.endswith("rotation")]
        for j, c in enumerate(chs):
            if c.endswith("position"):
                trans[:, i, "xyz".index(c[0])] = vals[:, j]
        if rot:
            order = "".join(chs[j][0].upper() for j in rot)  # intrinsic, in channel order
            local[:, i] = euler_matrices(order, vals[:, rot], intrinsic=intrinsic)
        else:
            local[:, i] = np.eye(3)
    return local, trans


def _bones(h, offs):
    """Each joint's bone: the direction and length to its first child with a non-zero OFFSET."""
    B = len(h.names)
    dirs, lens = np.zeros((B, 3)), np.zeros(B)
    children = {i: [] for i in range(B)}
    for j, p in enumerate(h.parents):
        if p >= 0:
            children[p].append(j)
    for i in range(B):
        cand = [offs[j] for j in children[i]] + ([h.end_sites[i]] if i in h.end_sites else [])
        cand = [c for c in cand if np.linalg.norm(c) > 1e-9]
        if cand:
            lens[i] = np.linalg.norm(cand[0])
            dirs[i] = cand[0] / lens[i]
    return dirs, lens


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
        Naming the line: a malformed HIERARCHY (a joint defined twice, a joint with two X rotations),
        no MOTION section, a bad Frames or Frame Time line, a frame with the wrong number of values, a
        non-numeric value, or fewer frames than declared (truncated); or a map whose roles do not fit
        the skeleton.
    """
    if euler not in ("intrinsic", "extrinsic"):
        raise ConfigError(f"euler must be 'intrinsic' or 'extrinsic', got {euler!r}")
    path, lines = read_lines(path)
    h, k = _hierarchy(path, lines)
    n_frames, dt, frames_line, k = _motion_header(path, lines, k, len(h.names))
    data = _frame_data(path, lines, k, n_frames, sum(len(c) for c in h.channels), frames_line)
    local, trans = _local(h.channels, data, n_frames, euler == "intrinsic")
    offs = np.array(h.offsets)
    dirs, lens = _bones(h, offs)
    R, starts, ends = forward_kinematics(local, h.parents, dirs, lens, offs[0] + trans[:, 0], offsets=offs,
                                         translations=trans)
    eye = np.broadcast_to(np.eye(3), (1, len(h.names), 3, 3))
    rest = forward_kinematics(eye, h.parents, dirs, lens, np.zeros((1, 3)), offsets=offs)[1][0]
    roles, map_name = choose_roles(h.names, skeleton_map, h.parents)
    rate = 1.0 / dt
    if abs(rate - round(rate)) < 1e-4 * rate:  # "Frame Time: .0083333" is 120 Hz written to 7 digits
        rate = float(round(rate))
    clip = MocapClip(name or path.stem, str(path), rate, tuple(h.names), tuple(h.parents), dirs, lens, local, R,
                     starts, ends, unit_m, roles, map_name, rest)
    check_roles(clip)
    return clip
