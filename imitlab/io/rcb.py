"""Kondo RCB-3 motion files (``.RCB``), the KHR-2HV's native format (FACTS §4–5).

An RCB file is INI-style text (CRLF, Shift-JIS names).  ``[GraphicalEdit]`` names the motion,
its ``Start`` item and ``Ctrl`` button; each ``[ItemN]`` is a pose (Type 0), a command or comment
(Type 1) or a condition (Type 2), with ``Prm`` = speed then the 24 servo channels; each
``[LinkN]`` goes from ``Origin`` to ``Final``, taken by default (``Main`` = 0) or only when the
item's condition fired (``Main`` ≠ 0).  A motion is a graph walk from ``Start`` until an item has
no outgoing link.

Timing follows the Webots simulator model (FACTS §4–5): in a pose step every changed joint moves
linearly so that all arrive together after max|Δ| / v(speed), then holds one 32 ms tick; command,
branch and comment items take one tick.  Every motion starts from the zero pose at t = 0.

Conditions are not in the file, so they are explicit options: the remote-control button is held
for the first ``button_hold_s`` seconds (default 10 s, as FACTS §5), with the motion's own
``Ctrl`` code unless ``button`` is given; the AD inputs read ``ad`` (gyro pitch/roll 276 at rest,
AD3 = 380: face up); sensor mixing is off.
"""

from __future__ import annotations

import configparser
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..joints import JOINT_LIMITS_DEG, JOINT_NAMES
from ..motion import Motion
from ..paths import write_atomic

__all__ = ["RCBFormatError", "RCBMotion", "parse_rcb", "read_rcb", "write_rcb", "motion_to_rcb",
           "speed_to_velocity", "velocity_to_speed", "value_to_angle", "angle_to_value", "TICK_S", "CHANNELS"]

TICK_S = 0.032
#: RCB-3 channel of each joint, in JOINT_NAMES order (channels 4, 8, 9, 15, 21–23 are unused).
CHANNELS = (0, 1, 2, 3, 5, 6, 7, 10, 11, 12, 13, 14, 16, 17, 18, 19, 20)
#: Measured speed table: step speed → joint velocity in deg/s (linear in between).
SPEED_TABLE = ((1, 275.14), (10, 234.38), (25, 226.0), (35, 168.75), (50, 105.47), (75, 84.38),
               (100, 69.16), (150, 43.05), (200, 31.64), (255, 24.91))
UNUSED = 32768
N_PRM = 25


class RCBFormatError(ValueError):
    """A malformed RCB file; the message names the file and the section."""


def speed_to_velocity(speed) -> float:
    """Step speed (1 fastest … 255 slowest) to joint velocity in deg/s."""
    s, v = zip(*SPEED_TABLE, strict=False)
    return float(np.interp(speed, s, v))


def velocity_to_speed(velocity: float) -> int:
    """The speed whose velocity is closest to ``velocity`` deg/s (inverse of the table)."""
    speeds = np.arange(1, 256)
    return int(speeds[np.argmin(np.abs([speed_to_velocity(s) - velocity for s in speeds]))])


def value_to_angle(v) -> float:
    """Servo value to degrees: (v − 16384) · 90 / 256."""
    return (float(v) - 16384.0) * 90.0 / 256.0


def angle_to_value(deg: float) -> int:
    return int(round(16384 + deg * 256.0 / 90.0))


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


def _int(section, key, path, sec):
    try:
        return int(section[key])
    except KeyError:
        raise RCBFormatError(f"{path}: [{sec}] has no {key}=") from None
    except ValueError:
        raise RCBFormatError(f"{path}: [{sec}] {key}={section[key]!r} is not an integer") from None


def parse_rcb(path) -> RCBMotion:
    """Parse an RCB file into its graph, checking its structure.

    Raises
    ------
    RCBFormatError
        A missing section or key, a ``Prm`` without 25 integers, a link to an unknown item, a
        ``Start`` that is not an item.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise RCBFormatError(f"{path}: cannot read: {exc.strerror}") from None
    text = _decode(raw, path)
    cp = configparser.ConfigParser(strict=False, interpolation=None, delimiters=("=",))
    cp.optionxform = str
    try:
        cp.read_string(text)
    except configparser.Error as exc:
        raise RCBFormatError(f"{path}: not INI-style RCB text: {exc}") from None
    if "GraphicalEdit" not in cp:
        raise RCBFormatError(f"{path}: missing section [GraphicalEdit]")
    g = cp["GraphicalEdit"]
    n_items = _int(g, "Items", path, "GraphicalEdit")
    n_links = _int(g, "Links", path, "GraphicalEdit")
    start = _int(g, "Start", path, "GraphicalEdit")
    ctrl = _int(g, "Ctrl", path, "GraphicalEdit") if "Ctrl" in g else 65535
    items = {}
    for i in range(n_items):
        sec = f"Item{i}"
        if sec not in cp:
            raise RCBFormatError(f"{path}: missing section [{sec}] (Items={n_items})")
        s = cp[sec]
        try:
            prm = tuple(int(x) for x in s.get("Prm", "").split(","))
        except ValueError:
            raise RCBFormatError(f"{path}: [{sec}] Prm is not a list of integers: {s.get('Prm')!r}") from None
        if len(prm) != N_PRM:
            raise RCBFormatError(f"{path}: [{sec}] Prm has {len(prm)} values, expected {N_PRM} (speed + 24 channels)")
        items[i] = Item(i, s.get("Name", ""), _int(s, "Type", path, sec), prm)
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
    return RCBMotion(str(path), g.get("Name", path.stem), start, ctrl, items, links)


def _walk(rcb: RCBMotion, *, button, button_hold_s, ad, max_duration_s):
    """Play the graph: returns the keyframes [(t_start, t_end, targets_deg (17,))] and the trace."""
    t = 0.0
    current = np.zeros(len(CHANNELS))
    frames = [(0.0, current.copy())]
    counter, register = 0, 0
    button_code = rcb.ctrl if button is None else button
    item = rcb.start
    seen_after_release = set()
    trace = []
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
        out = rcb.outgoing(item)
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


def read_rcb(path, *, rate_hz: float = 100.0, button: int | None = None, button_hold_s: float = 10.0,
             ad=(276, 276, 380), max_duration_s: float = 600.0, clip: bool = True) -> Motion:
    """Read an RCB-3 file as a Motion (degrees, 17 joints).

    Parameters
    ----------
    path : path-like
    rate_hz : float
        Sample rate of the piecewise-linear trajectory.
    button : int, optional
        Remote-control button code held at the start; default the motion's own ``Ctrl``.
    button_hold_s : float
        How long the button is held; button loops exit at the first branch after that.
    ad : (int, int, int)
        AD1, AD2 (gyro, 276 at rest) and AD3 (380: face up).
    max_duration_s : float
        Stop with an error past this time (a runaway loop).
    clip : bool
        Clip angles to the model's joint ranges (the Kondo files stay within them).
    """
    rcb = parse_rcb(path)
    frames, _ = _walk(rcb, button=button, button_hold_s=button_hold_s, ad=ad, max_duration_s=max_duration_s)
    kt = np.array([f[0] for f in frames])
    kq = np.array([f[1] for f in frames])
    # collapse equal times (keep the last value) so interpolation is well defined
    keep = np.r_[np.diff(kt) > 1e-12, True]
    kt, kq = kt[keep], kq[keep]
    t = np.arange(int(math.floor(kt[-1] * rate_hz + 1e-9)) + 1) / rate_hz
    if len(t) < 2:
        t = np.array([0.0, 1.0 / rate_hz])
    q = np.column_stack([np.interp(t, kt, kq[:, j]) for j in range(kq.shape[1])])
    return Motion(Path(path).stem, t, q, JOINT_NAMES, clip=clip)


def keyframe_walk(path, **kw):
    """The played item sequence and keyframe times of an RCB file (for inspection and tests)."""
    rcb = parse_rcb(path)
    opts = {"button": None, "button_hold_s": 10.0, "ad": (276, 276, 380), "max_duration_s": 600.0}
    opts.update(kw)
    frames, trace = _walk(rcb, **opts)
    return rcb, frames, trace


# -- writing -------------------------------------------------------------------------------------
def _select_keyframes(t, q, tol_deg):
    """Indices of keyframes such that linear interpolation between them stays within tol_deg."""
    keys = [0]
    i = 0
    n = len(t)
    while i < n - 1:
        j = i + 1
        # extend while the chord i→j+1 stays within tolerance of every sample in between
        while j + 1 < n:
            cand = j + 1
            seg = slice(i, cand + 1)
            w = ((t[seg] - t[i]) / (t[cand] - t[i]))[:, None]
            chord = q[i] * (1 - w) + q[cand] * w
            if np.abs(chord - q[seg]).max() > tol_deg:
                break
            j = cand
        keys.append(j)
        i = j
    return keys


def motion_to_rcb(motion: Motion, *, tol_deg: float = 1.0, name: str | None = None, ctrl: int = 65535) -> str:
    """An RCB-3 text (CRLF) that plays ``motion`` as keyframed pose steps.

    Keyframes are chosen so that linear interpolation stays within ``tol_deg``; each step's
    speed is the table entry whose velocity makes the step last as long as in the motion (the
    32 ms hold included).  Steps too slow for the slowest speed are split; holds become chains
    of one-tick steps.  Joints the motion lacks stay unused (32768).
    """
    full = motion.full()
    for j, n in enumerate(JOINT_NAMES):
        lo, hi = JOINT_LIMITS_DEG[n]
        full[:, j] = np.clip(full[:, j], lo, hi)
    present = [n in motion.joint_names for n in JOINT_NAMES]
    t = motion.t - motion.t[0]
    keys = _select_keyframes(t, full, tol_deg)
    vmin, vmax = SPEED_TABLE[-1][1], SPEED_TABLE[0][1]
    steps = []  # (speed, target)
    prev = np.zeros(len(JOINT_NAMES))
    t_prev = 0.0
    first = full[keys[0]]
    if np.abs(first).max() > 0:
        steps.append((1, first))
        t_prev = np.abs(first).max() / vmax + TICK_S
        prev = first
    for k in keys[1:]:
        target = full[k]
        dur = t[k] - t_prev  # t_prev is when the steps written so far actually end: no drift
        delta = float(np.abs(target - prev).max())
        if dur <= TICK_S * 1.5 or delta == 0:
            n_hold = max(1, int(round(dur / TICK_S)))
            steps += [(1, target)] * n_hold
            t_prev += n_hold * TICK_S + (delta / vmax if delta > 0 else 0.0)
        else:
            parts = 1
            while parts < 1000:
                move = dur / parts - TICK_S
                if move > 0 and (delta / parts) / move >= vmin:
                    break
                parts += 1
            v = (delta / parts) / max(move, 1e-9)
            for p in range(1, parts + 1):
                speed = velocity_to_speed(min(v, vmax))
                steps.append((speed, prev + (target - prev) * p / parts))
                t_prev += (delta / parts) / speed_to_velocity(speed) + TICK_S
        prev = target
    lines = ["[GraphicalEdit]", "Type=0", "Width=1276", "Height=960", f"Items={len(steps)}",
             f"Links={max(len(steps) - 1, 0)}", "Start=0", f"Name={name or motion.name}",
             "Port=16777215", f"Ctrl={ctrl}", ""]
    for i, (speed, target) in enumerate(steps):
        chans = [UNUSED] * 24
        for j, ch in enumerate(CHANNELS):
            if present[j]:
                chans[ch] = angle_to_value(target[j])
        lines += [f"[Item{i}]", f"Name=imitlab {i}", "Width=50", "Height=30", f"Left={20 + (i % 10) * 60}",
                  f"Top={20 + (i // 10) * 40}", "Color=16777215", "Type=0",
                  "Prm=" + ",".join(str(x) for x in [speed, *chans]), ""]
    for i in range(len(steps) - 1):
        lines += [f"[Link{i}]", "Main=0", f"Origin={i}", f"Final={i + 1}", "Point=0", ""]
    return "\r\n".join(lines) + "\r\n"


def write_rcb(motion: Motion, path, **kw) -> Path:
    """Write :func:`motion_to_rcb` to ``path`` atomically (Shift-JIS-compatible ASCII, CRLF)."""
    path = Path(path)
    data = motion_to_rcb(motion, **kw).encode("cp932")
    return write_atomic(path, data)
