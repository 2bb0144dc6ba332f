"""The KHR-2HV's joint order, limits and mirror signs, read from the MJCF model file.

This module parses ``models/khr2hv/khr2hv.xml`` with the standard library only, so the algorithm
core can know the joints without importing MuJoCo.  :data:`JOINT_NAMES` is the paper's joint order
(FACTS' order), which is also the CSV column order and the actuator order; the model file's hinge
joints must come in exactly this order.  The limits and axes come from the model file, which is
read the first time :data:`JOINT_LIMITS_DEG` or :data:`JOINT_AXES` is used (not at import, so
``import imitlab`` opens no file).  :mod:`imitlab.robot` checks that the compiled model agrees.

Units: degrees (see ``docs/conventions.md``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import FormatError
from .paths import model_dir

#: The 17 joints the paper's robot has, in FACTS' order (RCB channels 0-3, 5-7, 10-14, 16-20).
EXPECTED_JOINTS: tuple[str, ...] = (
    "neck_yaw",
    "l_shoulder_pitch", "l_shoulder_roll", "l_elbow",
    "r_shoulder_pitch", "r_shoulder_roll", "r_elbow",
    "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
    "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
)


class ModelError(FormatError):
    """The robot model file is missing, malformed, or has unexpected joints."""


def parse_joints(path: str | Path | None = None) -> list[dict]:
    """Read the hinge joints of an MJCF file in document order.

    Parameters
    ----------
    path : path-like, optional
        The MJCF file; default ``models/khr2hv/khr2hv.xml``.

    Returns
    -------
    joints : list of dict
        One dict per hinge joint with ``name``, ``axis`` (3 floats) and ``range_deg`` (lo, hi).

    Raises
    ------
    ModelError
        If the file is missing or is not well-formed XML, or a joint has no range.
    """
    path = Path(path) if path is not None else model_dir() / "khr2hv.xml"
    if not path.is_file():
        raise ModelError(f"{path}: robot model file not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"{path}: malformed XML: {exc}") from None
    compiler = root.find("compiler")
    in_degrees = compiler is None or compiler.get("angle", "degree") == "degree"
    out = []
    for el in root.iter("joint"):
        if el.get("name") is None or el.get("type", "hinge") != "hinge":
            continue
        rng = el.get("range")
        if rng is None:
            raise ModelError(f"{path}: joint {el.get('name')!r} has no range")
        lo, hi = (float(v) for v in rng.split())
        if not in_degrees:
            lo, hi = round(math.degrees(lo), 3), round(math.degrees(hi), 3)
        axis = tuple(float(v) for v in el.get("axis", "0 0 1").split())
        out.append({"name": el.get("name"), "axis": axis, "range_deg": (lo, hi)})
    return out


def parse_numeric(name: str, path: str | Path | None = None) -> float:
    """The value of the MJCF ``<numeric name=...>`` element ``name`` (the servo's speed and torque).

    Raises
    ------
    ModelError
        If the file has no such element, or its data is not one number.
    """
    path = Path(path) if path is not None else model_dir() / "khr2hv.xml"
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"{path}: cannot read the robot model: {exc}") from None
    for el in root.iter("numeric"):
        if el.get("name") == name:
            try:
                (value,) = (float(v) for v in el.get("data", "").split())
            except ValueError:
                raise ModelError(f"{path}: <numeric name={name!r}> must hold one number") from None
            return value
    raise ModelError(f"{path}: the model has no <numeric name={name!r}>")


def check_joint_names(names, path, expected=EXPECTED_JOINTS) -> None:
    """Raise :class:`ModelError` naming the file and the difference when ``names != expected``."""
    names = tuple(names)
    if names == tuple(expected):
        return
    missing = [n for n in expected if n not in names]
    extra = [n for n in names if n not in expected]
    parts = []
    if missing:
        parts.append(f"missing {missing}")
    if extra:
        parts.append(f"unexpected {extra}")
    if not parts:
        parts.append(f"order differs: got {list(names)}")
    raise ModelError(f"{path}: expected the 17 KHR-2HV hinge joints; {'; '.join(parts)}")


#: Joint names in the paper's order: the order of every (T, 17) array in imitlab.
JOINT_NAMES: tuple[str, ...] = EXPECTED_JOINTS
#: The prefixes of the left and the right joints (``l_knee``, ``r_knee``), the robot's sides in the order
#: every per-side table uses.
SIDES: tuple[str, str] = ("l", "r")


def other_side(side: str) -> str:
    """``"r"`` for ``"l"`` and ``"l"`` for ``"r"``."""
    return "r" if side == "l" else "l"

def _read_model() -> dict:
    """The model file's joint limits and axes and the servos' speed cap."""
    path = model_dir() / "khr2hv.xml"
    joints = parse_joints(path)
    check_joint_names([j["name"] for j in joints], path)
    return {"JOINT_LIMITS_DEG": {j["name"]: j["range_deg"] for j in joints},
            "JOINT_AXES": {j["name"]: j["axis"] for j in joints},
            # the servos' speed cap (KRS-788HV: 7.48 rad/s, FACTS §2), as the model states it, in deg/s
            "SERVO_MAX_SPEED_DEG_S": math.degrees(parse_numeric("servo_max_velocity", path))}


_FROM_MODEL = ("JOINT_LIMITS_DEG", "JOINT_AXES", "SERVO_MAX_SPEED_DEG_S")


def _from_model(name: str):
    """A constant of the model file, read on first use (``import imitlab`` opens no file) and from then
    on a module constant like any other."""
    if name not in globals():
        globals().update(_read_model())
    return globals()[name]


def __getattr__(name):
    # JOINT_LIMITS_DEG: {name: (lo, hi)} in degrees from the model's ``range``;
    # JOINT_AXES: {name: axis} in the parent frame; SERVO_MAX_SPEED_DEG_S: the model's
    # ``servo_max_velocity`` in deg/s.
    if name in _FROM_MODEL:
        return _from_model(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def limit_arrays(names=JOINT_NAMES) -> tuple[np.ndarray, np.ndarray]:
    """θ_min and θ_max of ``names`` (degrees, the model's ranges) as two arrays, in that order.

    The one place that turns :data:`JOINT_LIMITS_DEG` into the (J,) arrays every clip and range
    check uses.  An unknown name is a ``KeyError`` naming it.
    """
    limits = _from_model("JOINT_LIMITS_DEG")
    lo, hi = zip(*(limits[n] for n in names), strict=True) if len(names) else ((), ())
    return np.array(lo, dtype=float), np.array(hi, dtype=float)


def servo_max_speed_deg_s() -> float:
    """The servos' speed cap in deg/s, read from the model (``<numeric name="servo_max_velocity">``)."""
    return _from_model("SERVO_MAX_SPEED_DEG_S")


def mirror_partner(name: str) -> str:
    """The joint on the other side (``l_knee`` <-> ``r_knee``); the neck is its own partner."""
    if name.startswith("l_"):
        return "r_" + name[2:]
    if name.startswith("r_"):
        return "l_" + name[2:]
    return name


def mirror_sign(name: str) -> float:
    """Sign that maps an angle of ``name`` onto its partner in a left-right mirrored motion.

    Mirroring about the sagittal (x-z) plane maps a rotation by q about axis a to a rotation by
    -q about M a, with M = diag(1, -1, 1).  With FACTS' axes every KHR-2HV joint then flips sign:
    the pitch and arm joints have mirrored axes, and the hip and ankle rolls share the -x axis, so
    a roll toward the body's midline is + on the left and - on the right.
    """
    axes = _from_model("JOINT_AXES")
    a = axes[name]
    b = axes[mirror_partner(name)]
    # Reflection through the x-z plane: a rotation about axis a by q becomes a rotation about
    # M a by -q, with M = diag(1, -1, 1).  The partner angle is q' with b q' = -(M a) q.
    ma = (a[0], -a[1], a[2])
    dot = sum(x * y for x, y in zip(ma, b, strict=False))
    return -1.0 if dot > 0 else 1.0
