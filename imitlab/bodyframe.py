"""The person's frame: which way is up and which way the person faces, from the capture itself.

A motion-capture file's axes are the exporter's: CMU and Mixamo are y-up and face +z, Blender writes
z-up facing −y, a root rotation can stand a y-up skeleton in a z-up world.  Retargeting needs two
frames, both with the robot's axes (x forward, y left, z up):

* **the rest frame** (:attr:`PersonFrame.rest`): the skeleton's own axes.  The bones' directions
  are read in the pelvis's and the chest's frames, which in the rest pose (every local rotation the
  identity) are the rest frame's.  Up is from the feet to the head in the rest pose; forward is where
  the feet point (ankle → toes), else where the knees bend during the capture, else across the hips
  and shoulders from the map's right to its left (``--forward`` overrides); left is up × forward.
* **the world frame** (:attr:`PersonFrame.world`): the capture's vertical, for the floor, the
  contacts and the balance step.  It is +x, +y or +z (no exporter writes a negative up axis): the rest
  frame's up if the person stands along it in most frames, else the axis they do stand along
  (``--up`` overrides).  A person who stands along none of them in most frames (lying, upside down,
  on all fours) is refused (:class:`~imitlab.errors.RetargetError`).

An estimated axis within :data:`SNAP_DEG` of a file axis is that axis exactly, so the usual files
give exact permutations (CMU's is :data:`imitlab.retarget.CMU_TO_ROBOT`) and a file rotated by a
multiple of 90° gives the same joint angles to the last digits.  The map's sides are checked here:
its left bones must be on the person's left (:func:`check_sides`).  Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, RetargetError
from .rotations import angle_between, unit

__all__ = ["PersonFrame", "person_frame", "parse_axis", "upright_share", "check_sides", "SNAP_DEG",
           "UPRIGHT_SHARE", "UPRIGHT_HEIGHT", "AXIS_NAMES"]

#: An estimated direction within this angle (deg) of a file axis is taken as that axis.
SNAP_DEG = 25.0
#: A frame is upright where the head is above the ankles by at least this share of the rest height.
UPRIGHT_HEIGHT = 0.5
#: The share of frames a person must be upright in (most of the capture).
UPRIGHT_SHARE = 0.5
#: The axes ``--up`` takes and ``--forward`` takes (signed).
AXIS_NAMES = ("x", "y", "z")
_E = np.eye(3)


def parse_axis(text: str, *, signed: bool, option: str) -> np.ndarray:
    """``"y"`` (``--up``) or ``"-y"``, ``"+z"`` (``--forward``) as a unit vector; else a ConfigError
    naming the option."""
    t = str(text).strip().lower()
    sign = -1.0 if t.startswith("-") else 1.0
    base = t.lstrip("+-")
    if base not in AXIS_NAMES or (not signed and t.startswith("-")):
        want = "x, y or z (the file's vertical axis)" if not signed else "an axis with a sign: +x, -x, +y, -y, +z or -z"
        raise ConfigError(f"{option} must be {want}, got {text!r}")
    return sign * _E[AXIS_NAMES.index(base)]


def axis_name(v) -> str:
    """``"+y"``, ``"-z"``, or the vector's components where it is no file axis."""
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < 1e-12:
        return ("+" if v[k] > 0 else "-") + AXIS_NAMES[k]
    return "(" + ", ".join(f"{x:.2f}" for x in v) + ")"


def _snap(v) -> np.ndarray:
    """The unit vector v, or the signed file axis within SNAP_DEG of it."""
    v = unit(np.asarray(v, float))
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) >= math.cos(math.radians(SNAP_DEG)):
        return math.copysign(1.0, v[k]) * _E[k]
    return v


@dataclass(frozen=True)
class PersonFrame:
    """The person's frames (docs/mocap.md).

    Attributes
    ----------
    rest : ndarray (3, 3)
        Rest-pose (skeleton) axes → robot axes: rows forward, left, up.
    world : ndarray (3, 3)
        World axes → robot axes, the world's vertical → z.
    up, forward : str
        The world's vertical (``"+y"``) and the rest pose's facing (``"+z"``), as file axes.
    up_from, forward_from : str
        ``"data"`` or ``"--up"``; ``"feet"``, ``"knees"``, ``"names"`` or ``"--forward"``.
    upright_share : float
        The share of frames the person stands upright in along the world's vertical.
    """

    rest: np.ndarray
    world: np.ndarray
    up: str
    forward: str
    up_from: str
    forward_from: str
    upright_share: float

    def to_dict(self) -> dict:
        return {"up": self.up, "forward": self.forward, "up_from": self.up_from, "forward_from": self.forward_from,
                "rest_up": axis_name(self.rest[2]), "upright_share": round(float(self.upright_share), 4)}


def _points(clip, part, frames=None):
    """The start of a role's bone: rest pose (3,) or the frames (T, 3)."""
    i = clip.index(clip.roles[part])
    return clip.rest_points()[i] if frames is None else clip.starts[:, i]


def _rest_up(clip) -> np.ndarray:
    feet = 0.5 * (_points(clip, "l_foot") + _points(clip, "r_foot"))
    return _snap(_points(clip, "head") - feet)


def _horizontal(v, up):
    return v - np.dot(v, up) * up


def _names_left(clip, up):
    """Across the hips and the shoulders, from the map's right bones to its left ones, level."""
    v = sum(_points(clip, f"l_{p}") - _points(clip, f"r_{p}") for p in ("thigh", "upper_arm"))
    return _horizontal(v, up)


def _feet_forward(clip, up):
    """Where the feet point in the rest pose (ankle → toes), level; None if they do not say."""
    v = np.zeros(3)
    for s in "lr":
        i = clip.index(clip.roles[f"{s}_foot"])
        v = v + clip.lengths[i] * _horizontal(clip.directions[i], up)
    leg = sum(clip.lengths[clip.index(clip.roles[f"{s}_{p}"])] for s in "lr" for p in ("thigh", "shank"))
    return v if np.linalg.norm(v) > 0.05 * leg else None


def _knees_left(clip, up):
    """The person's knee axis (thigh × shank, the left of a knee that bends forward), in the rest frame
    (the pelvis's), over the frames where a knee bends by 20–160°; None if they never do."""
    Rp = clip.rotations[:, clip.index(clip.roles["pelvis"])]
    total = np.zeros(3)
    for s in "lr":
        t = clip.direction(clip.roles[f"{s}_thigh"])
        sh = clip.direction(clip.roles[f"{s}_shank"])
        bend = np.degrees(angle_between(unit(t), unit(sh)))
        k = np.einsum("tji,tj->ti", Rp, np.cross(t, sh))  # Rpᵀ (t × s)
        total = total + unit(k)[(bend > 20) & (bend < 160)].sum(axis=0)
    n = np.linalg.norm(total)
    return _horizontal(total / n, up) if n > 0.2 * max(1.0, 0.02 * clip.n_frames) else None


def _rest_forward(clip, up, forward):
    """The rest pose's facing and where it came from."""
    if forward is not None:
        f = _horizontal(np.asarray(forward, float), up)
        if np.linalg.norm(f) < 1e-6:
            raise ConfigError(f"--forward {axis_name(forward)} is the person's vertical in the rest pose; "
                              "forward is a level direction")
        return _snap(f), "--forward"
    feet = _feet_forward(clip, up)
    if feet is not None:
        return _snap(feet), "feet"
    knees = _knees_left(clip, up)
    if knees is not None:
        return _snap(np.cross(knees, up)), "knees"
    left = _names_left(clip, up)
    if np.linalg.norm(left) < 1e-9:
        raise RetargetError(f"{clip.name}: the rest pose says nothing of where the person faces (no feet, no "
                            "bent knee, hips and shoulders on one line); pass --forward", source=clip.source)
    return _snap(np.cross(left, up)), "names"


def check_sides(clip, up, forward, forward_from) -> None:
    """The map's left bones on the person's left (up × forward), else one line naming them."""
    if forward_from == "names":
        return
    left = np.cross(up, forward)
    for p in ("thigh", "upper_arm"):
        d = float(np.dot(_points(clip, f"l_{p}") - _points(clip, f"r_{p}"), left))
        if d < 0:
            raise RetargetError(
                f"{clip.name}: the skeleton map's left and right are swapped: {clip.roles[f'l_{p}']!r} (l_{p}) is "
                f"on the person's right and {clip.roles[f'r_{p}']!r} (r_{p}) on the left (the person faces "
                f"{axis_name(forward)}, from the {forward_from}; skeleton map {clip.skeleton_map}); fix the map, "
                "or pass --forward if the person faces the other way", source=clip.source)


def upright_share(clip, up) -> float:
    """The share of frames where the head is above the ankles by :data:`UPRIGHT_HEIGHT` of the rest
    pose's height, along ``up`` (world)."""
    feet0 = 0.5 * (_points(clip, "l_foot") + _points(clip, "r_foot"))
    height = float(np.linalg.norm(_points(clip, "head") - feet0))
    feet = 0.5 * (_points(clip, "l_foot", True) + _points(clip, "r_foot", True))
    rise = (_points(clip, "head", True) - feet) @ np.asarray(up, float)
    return float(np.mean(rise >= UPRIGHT_HEIGHT * height)) if height > 0 else 0.0


def _world_up(clip, rest_up, up):
    """The world's vertical, where it came from and the upright share along it."""
    if up is not None:
        u = np.asarray(up, float)
        return u, "--up", upright_share(clip, u)
    cands = [rest_up] + [e for e in _E if not np.allclose(e, rest_up)]
    shares = [upright_share(clip, c) for c in cands]
    if shares[0] >= UPRIGHT_SHARE:
        return cands[0], "data", shares[0]
    k = int(np.argmax(shares[1:])) + 1
    return cands[k], "data", shares[k]


def _world_matrix(clip, u, f_rest):
    """World → robot: the vertical to z, a level forward to x (the rest facing if level, else the pelvis's
    facing in the first frame), left = up × forward."""
    fw = _horizontal(f_rest, u)
    if np.linalg.norm(fw) < 0.5:
        fw = _horizontal(clip.rotations[0, clip.index(clip.roles["pelvis"])] @ f_rest, u)
    fw = _snap(_horizontal(_snap(fw), u))
    return np.array([fw, np.cross(u, fw), u])


def person_frame(clip, *, up=None, forward=None) -> PersonFrame:
    """The person's rest and world frames (module docstring).

    Parameters
    ----------
    clip : imitlab.io.mocap.MocapClip
        With its roles and rest pose.
    up : array_like (3,), optional
        The world's vertical (``--up``: a file axis), instead of the one found.
    forward : array_like (3,), optional
        The rest pose's facing (``--forward``), instead of the one found.

    Raises
    ------
    RetargetError
        If the person stands upright in fewer than :data:`UPRIGHT_SHARE` of the frames, or the map's
        sides are swapped.
    """
    rest_up = _rest_up(clip)
    f_rest, f_from = _rest_forward(clip, rest_up, forward)
    check_sides(clip, rest_up, f_rest, f_from)
    rest = np.array([f_rest, np.cross(rest_up, f_rest), rest_up])
    u, u_from, share = _world_up(clip, rest_up, up)
    if share < UPRIGHT_SHARE:
        along = f"along {axis_name(u)}" + (" (--up)" if up is not None else ", nor along any other axis")
        raise RetargetError(f"{clip.name}: the person stands upright (head above the feet by half their height) in "
                            f"only {100 * share:.0f}% of the frames {along}: imitlab imitates a standing person, "
                            "not one lying, upside down or on all fours; pass --up x|y|z if the file's vertical "
                            "is another axis", source=clip.source)
    world = _world_matrix(clip, u, f_rest)
    return PersonFrame(rest, world, axis_name(u), axis_name(f_rest), u_from, f_from, share)
