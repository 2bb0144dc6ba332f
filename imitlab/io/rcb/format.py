"""The RCB-3 file format and its player model (FACTS §4–5): parsing, the graph walk, reading.

See :mod:`imitlab.io.rcb` for the format.
"""
from __future__ import annotations

import configparser
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ConfigError, FormatError
from ...joints import JOINT_NAMES, limit_arrays
from ...motion import MAX_DURATION_S, MAX_FRAMES, Motion, MotionFormatError

__all__ = ["RCBFormatError", "RCBMotion", "parse_rcb", "parse_rcb_text", "read_rcb", "keyframe_walk",
           "speed_to_velocity", "velocity_to_speed", "value_to_angle", "angle_to_value", "values_to_angles",
           "angles_to_values", "TICK_S", "CHANNELS", "V_MAX", "V_MIN"]

TICK_S = 0.032
#: RCB-3 channel of each joint, in JOINT_NAMES order (channels 4, 8, 9, 15, 21–23 are unused).
CHANNELS = (0, 1, 2, 3, 5, 6, 7, 10, 11, 12, 13, 14, 16, 17, 18, 19, 20)
#: Measured speed table: step speed → joint velocity in deg/s (linear in between).
SPEED_TABLE = ((1, 275.14), (10, 234.38), (25, 226.0), (35, 168.75), (50, 105.47), (75, 84.38),
               (100, 69.16), (150, 43.05), (200, 31.64), (255, 24.91))
UNUSED = 32768
N_PRM = 25
#: Highest sample rate :func:`read_rcb` accepts, Hz.
MAX_RATE_HZ = 10_000.0
#: Largest RCB file accepted, bytes, and most items or links (the Kondo files have at most 60).
MAX_RCB_BYTES = 16 * 1024 * 1024
MAX_ITEMS = 100_000


class RCBFormatError(FormatError):
    """A malformed RCB file; the message names the file and the section."""


def speed_to_velocity(speed) -> float:
    """Step speed (1 fastest … 255 slowest) to joint velocity in deg/s."""
    s, v = zip(*SPEED_TABLE, strict=False)
    return float(np.interp(speed, s, v))


def velocity_to_speed(velocity: float) -> int:
    """The speed whose velocity is closest to ``velocity`` deg/s (inverse of the table)."""
    speeds = np.arange(1, 256)
    return int(speeds[np.argmin(np.abs([speed_to_velocity(s) - velocity for s in speeds]))])


#: The servo value of 0° (FACTS §4), and the degrees of one servo unit: angle = (v − 16384) · 90 / 256.
VALUE_AT_ZERO = 16384
DEG_PER_VALUE = 90.0 / 256.0


def values_to_angles(v) -> np.ndarray:
    """Servo values to degrees, elementwise: (v − 16384) · 90 / 256 (the one place of the formula)."""
    return (np.asarray(v, dtype=float) - VALUE_AT_ZERO) * DEG_PER_VALUE


def angles_to_values(deg, rounding=np.rint, slack: float = 0.0) -> np.ndarray:
    """Degrees to servo values (int64), elementwise; the inverse of :func:`values_to_angles`.

    ``rounding`` is applied to the exact value plus ``slack`` (servo units): ``np.rint`` the nearest
    value, ``np.ceil`` / ``np.floor`` the first value at or above / below.
    """
    return rounding(VALUE_AT_ZERO + np.asarray(deg, dtype=float) / DEG_PER_VALUE + slack).astype(np.int64)


def value_to_angle(v) -> float:
    """One servo value to degrees (:func:`values_to_angles`)."""
    return float(values_to_angles(float(v)))


def angle_to_value(deg: float) -> int:
    """One angle to the nearest servo value (:func:`angles_to_values`)."""
    return int(angles_to_values(deg))


@dataclass
class Item:
    index: int
    name: str
    type: int
    prm: tuple


@dataclass
class RCBMotion:
    """The parsed graph of an RCB file."""

    path: str
    name: str
    start: int
    ctrl: int
    items: dict
    links: list  # (main, origin, final)

    def outgoing(self, i):
        return [(m, f) for m, o, f in self.links if o == i]


def _decode(raw: bytes, path) -> str:
    for enc in ("utf-8", "cp932"):
        try:
            return raw.decode(enc)
        except UnicodeDecodeError:
            continue
    raise RCBFormatError(f"{path}: neither UTF-8 nor Shift-JIS text")


_INT = re.compile(r"[+-]?[0-9]+")


def _to_int(text: str) -> int:
    """A plain ASCII integer; ``int`` would also take ``1_0`` and full-width digits."""
    s = text.strip(" \t")
    if not _INT.fullmatch(s):
        raise ConfigError(text)
    return int(s)


def _short(text, n=60):
    text = str(text)
    return repr(text if len(text) <= n else text[:n] + "...")


def _int(section, key, path, sec):
    try:
        return _to_int(section[key])
    except KeyError:
        raise RCBFormatError(f"{path}: [{sec}] has no {key}=") from None
    except ValueError:
        raise RCBFormatError(f"{path}: [{sec}] {key}={_short(section[key])} is not an integer") from None


def _config_error(exc: configparser.Error, path) -> RCBFormatError:
    """configparser's several-line messages as one line naming the file and the line."""
    if isinstance(exc, configparser.MissingSectionHeaderError):
        return RCBFormatError(f"{path}: line {exc.lineno}: text before the first [section]: {_short(exc.line)}")
    if isinstance(exc, configparser.ParsingError) and exc.errors:
        lineno, line = exc.errors[0]
        more = f" (and {len(exc.errors) - 1} more lines)" if len(exc.errors) > 1 else ""
        return RCBFormatError(f"{path}: line {lineno}: not a [section] or key=value line: {_short(line)}{more}")
    msg = " ".join(str(exc).replace(repr(str(path)), "").replace("'<string>'", "").split())
    return RCBFormatError(f"{path}: not INI-style RCB text: {msg}")


def parse_rcb(path) -> RCBMotion:
    """Parse an RCB file into its graph, checking its structure.

    Raises
    ------
    RCBFormatError
        A missing section or key, a ``Prm`` without 25 integers in 0…65535, a pose speed outside
        1…255, an item type other than 0, 1 or 2 (type 7, "play motion", belongs to scenario files
        and is not supported), a link to an unknown item, a ``Start`` that is not an item.  The
        message is one line naming the file and the section or line.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_RCB_BYTES:
            raise RCBFormatError(f"{path}: {size} bytes: larger than the {MAX_RCB_BYTES} an RCB file may have")
        raw = path.read_bytes()
    except OSError as exc:
        raise RCBFormatError(f"{path}: cannot read: {exc.strerror}") from None
    return parse_rcb_text(_decode(raw, path), path)


def parse_rcb_text(text: str, path="<text>") -> RCBMotion:
    """:func:`parse_rcb` of text already read; ``path`` only names it in messages."""
    cp = configparser.ConfigParser(strict=False, interpolation=None, delimiters=("=",))
    cp.optionxform = str
    try:
        cp.read_string(text, source=str(path))
    except configparser.Error as exc:
        raise _config_error(exc, path) from None
    if "GraphicalEdit" not in cp:
        raise RCBFormatError(f"{path}: missing section [GraphicalEdit]")
    g = cp["GraphicalEdit"]
    n_items = _int(g, "Items", path, "GraphicalEdit")
    n_links = _int(g, "Links", path, "GraphicalEdit")
    start = _int(g, "Start", path, "GraphicalEdit")
    ctrl = _int(g, "Ctrl", path, "GraphicalEdit") if "Ctrl" in g else 65535
    for key, val in (("Items", n_items), ("Links", n_links)):
        if not 0 <= val <= MAX_ITEMS:
            raise RCBFormatError(f"{path}: [GraphicalEdit] {key}={val} is outside 0…{MAX_ITEMS}")
    items = {}
    for i in range(n_items):
        sec = f"Item{i}"
        if sec not in cp:
            raise RCBFormatError(f"{path}: missing section [{sec}] (Items={n_items})")
        s = cp[sec]
        try:
            prm = tuple(_to_int(x) for x in s.get("Prm", "").split(","))
        except ValueError:
            raise RCBFormatError(f"{path}: [{sec}] Prm is not a list of integers: {_short(s.get('Prm'))}") from None
        if len(prm) != N_PRM:
            raise RCBFormatError(f"{path}: [{sec}] Prm has {len(prm)} values, expected {N_PRM} (speed + 24 channels)")
        bad = [k for k, v in enumerate(prm) if not 0 <= v <= 65535]
        if bad:
            raise RCBFormatError(f"{path}: [{sec}] Prm value {bad[0] + 1} is {prm[bad[0]]}, outside 0…65535")
        typ = _int(s, "Type", path, sec)
        if typ == 7:
            raise RCBFormatError(f"{path}: [{sec}] Type=7 (play another motion, as in scenario files such as "
                                 "demo_all) is not supported: convert the motions it plays one by one")
        if typ not in (0, 1, 2):
            raise RCBFormatError(f"{path}: [{sec}] Type={typ} is not a pose (0), command (1) or condition (2)")
        if typ == 0 and not 1 <= prm[0] <= 255:
            raise RCBFormatError(f"{path}: [{sec}] speed {prm[0]} is outside 1 (fastest)…255 (slowest)")
        items[i] = Item(i, s.get("Name", ""), typ, prm)
    links = []
    for k in range(n_links):
        sec = f"Link{k}"
        if sec not in cp:
            raise RCBFormatError(f"{path}: missing section [{sec}] (Links={n_links})")
        s = cp[sec]
        m, o, f = (_int(s, key, path, sec) for key in ("Main", "Origin", "Final"))
        for end, val in (("Origin", o), ("Final", f)):
            if val not in items:
                raise RCBFormatError(
                    f"{path}: [{sec}] {end}={val} links to an unknown item (items are 0…{n_items - 1})")
        links.append((m, o, f))
    if start not in items:
        raise RCBFormatError(f"{path}: Start={start} is not an item (items are 0…{n_items - 1})")
    return RCBMotion(str(path), g.get("Name", Path(str(path)).stem), start, ctrl, items, links)


def _walk(rcb: RCBMotion, *, button, button_hold_s, ad, max_duration_s, clip=True):
    """Play the graph: returns the keyframes [(t, targets_deg (17,))] and the trace.

    With ``clip`` the targets are clipped to the joints' ranges before the move time is computed,
    so the timing is that of the angles the motion will hold.
    """
    if clip:
        lo, hi = limit_arrays(JOINT_NAMES)
    t = 0.0
    current = np.zeros(len(CHANNELS))
    frames = [(0.0, current.copy())]
    counter, register = 0, 0
    button_code = rcb.ctrl if button is None else button
    item = rcb.start
    seen_after_release = set()
    trace = []
    outgoing = {}
    for m, o, f in rcb.links:
        outgoing.setdefault(o, []).append((m, f))
    while True:
        it = rcb.items[item]
        trace.append(item)
        fired = False
        v0 = it.prm[1]
        if it.type == 0:
            target = current.copy()
            for j, ch in enumerate(CHANNELS):
                val = it.prm[1 + ch]
                if val < UNUSED:
                    target[j] = value_to_angle(val)
            if clip:
                target = np.clip(target, lo, hi)
            delta = np.abs(target - current).max()
            move = delta / speed_to_velocity(it.prm[0]) if delta > 0 else 0.0
            if move > 0:
                frames.append((t + move, target.copy()))
            t += move + TICK_S
            frames.append((t, target.copy()))
            current = target
        else:
            pressed = t < button_hold_s
            if 33287 <= v0 <= 33542:
                counter = v0 - 33287
            elif 33543 <= v0 <= 33798:
                counter -= v0 - 33542
                fired = counter != 0
            elif 39942 <= v0 <= 57348:
                register = v0 - 40965
            elif 39430 <= v0 <= 39685:
                fired = pressed and button_code == register
            elif 39686 <= v0 <= 39941:
                fired = pressed and (button_code & register) != 0
            elif 35846 <= v0 <= 36613:
                k = (v0 - 35846) // 256
                fired = ad[k] <= register
            elif 37382 <= v0 <= 38149:
                fired = 0 <= register  # (AD − origin) with the origin fixed at rest: 0
            t += TICK_S
            frames.append((t, current.copy()))
        out = outgoing.get(item, [])
        nxt = [f for m, f in out if m != 0] if fired else []
        nxt = nxt or [f for m, f in out if m == 0]
        if not nxt:
            break
        item = nxt[0]
        if t >= button_hold_s:
            state = (item, counter, register)
            if state in seen_after_release:
                raise RCBFormatError(f"{rcb.path}: a loop with no exit: item {item} "
                                     f"({rcb.items[item].name!r}) repeats forever after the button is released")
            seen_after_release.add(state)
        if t > max_duration_s:
            raise RCBFormatError(f"{rcb.path}: the motion runs past {max_duration_s:g} s: a loop with no exit?")
    return frames, trace


def _check_options(rate_hz, button, button_hold_s, ad, max_duration_s):
    def finite(x):
        return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) and math.isfinite(x)

    if not (finite(rate_hz) and 0 < rate_hz <= MAX_RATE_HZ):
        raise ConfigError(f"rate_hz must be a number in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz!r}")
    if not (finite(button_hold_s) and button_hold_s >= 0):
        raise ConfigError(f"button_hold_s must be a number >= 0 s, got {button_hold_s!r}")
    if not (finite(max_duration_s) and 0 < max_duration_s <= MAX_DURATION_S):
        raise ConfigError(f"max_duration_s must be a number in (0, {MAX_DURATION_S:g}] s, got {max_duration_s!r}")
    if button is not None and not (isinstance(button, (int, np.integer)) and 0 <= button <= 65535):
        raise ConfigError(f"button must be a button code in 0…65535, got {button!r}")
    try:
        ok = len(ad) == 3 and all(finite(x) for x in ad)
    except TypeError:
        ok = False
    if not ok:
        raise ConfigError(f"ad must be three numbers (AD1, AD2, AD3), got {ad!r}")


def _sample(frames, rate_hz, name, path, clip):
    """The piecewise-linear trajectory through the keyframes, sampled at ``rate_hz``."""
    kt = np.array([f[0] for f in frames])
    kq = np.array([f[1] for f in frames])
    # collapse equal times (keep the last value) so interpolation is well defined
    keep = np.r_[np.diff(kt) > 1e-12, True]
    kt, kq = kt[keep], kq[keep]
    n = math.floor(kt[-1] * rate_hz + 1e-9) + 1
    if n > MAX_FRAMES:
        raise RCBFormatError(f"{path}: {kt[-1]:.6g} s at {rate_hz:g} Hz is {n} frames, more than the "
                             f"{MAX_FRAMES} a motion may have")
    t = np.arange(n) / rate_hz
    if len(t) < 2:
        t = np.array([0.0, 1.0 / rate_hz])
    q = np.column_stack([np.interp(t, kt, kq[:, j]) for j in range(kq.shape[1])])
    try:
        return Motion(name, t, q, JOINT_NAMES, clip=clip, _source=path)
    except MotionFormatError as exc:
        raise RCBFormatError(str(exc)) from None


def read_rcb(path, *, rate_hz: float = 100.0, button: int | None = None, button_hold_s: float = 10.0,
             ad=(276, 276, 380), max_duration_s: float = 600.0, clip: bool = True) -> Motion:
    """Read an RCB-3 file as a Motion (degrees, 17 joints).

    Parameters
    ----------
    path : path-like
    rate_hz : float
        Sample rate of the piecewise-linear trajectory, in (0, :data:`MAX_RATE_HZ`].
    button : int, optional
        Remote-control button code held at the start; default the motion's own ``Ctrl``.
    button_hold_s : float
        How long the button is held (>= 0 s); button loops exit at the first branch after that.
    ad : (int, int, int)
        AD1, AD2 (gyro, 276 at rest) and AD3 (380: face up).
    max_duration_s : float
        Stop with an error past this time (a runaway loop); at most
        :data:`imitlab.motion.MAX_DURATION_S`.
    clip : bool
        Clip angles to the model's joint ranges (the Kondo files stay within them); the step
        timing uses the clipped angles.

    Raises
    ------
    RCBFormatError
        A malformed file, or a motion longer than the limits (one line naming the file).
    ValueError
        An option out of range (naming the option).
    """
    _check_options(rate_hz, button, button_hold_s, ad, max_duration_s)
    rcb = parse_rcb(path)
    frames, _ = _walk(rcb, button=button, button_hold_s=button_hold_s, ad=ad, max_duration_s=max_duration_s,
                      clip=clip)
    return _sample(frames, rate_hz, Path(path).stem, Path(path), clip)


def keyframe_walk(path, **kw):
    """The played item sequence and keyframe times of an RCB file (for inspection and tests)."""
    rcb = parse_rcb(path)
    opts = {"button": None, "button_hold_s": 10.0, "ad": (276, 276, 380), "max_duration_s": 600.0}
    opts.update(kw)
    frames, trace = _walk(rcb, **opts)
    return rcb, frames, trace



# -- the player's speeds ----------------------------------------------------------------------
#: Fastest joint velocity of an RCB step, deg/s (speed 1, FACTS §5).
V_MAX = SPEED_TABLE[0][1]
V_MIN = SPEED_TABLE[-1][1]
_SPEEDS = np.arange(1, 256)
_VELOCITIES = np.array([speed_to_velocity(s) for s in _SPEEDS])


