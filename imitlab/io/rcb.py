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
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..joints import JOINT_LIMITS_DEG, JOINT_NAMES
from ..motion import MAX_DURATION_S, MAX_FRAMES, Motion, MotionFormatError
from ..paths import write_atomic

__all__ = ["RCBFormatError", "RCBMotion", "RCBExport", "parse_rcb", "parse_rcb_text", "read_rcb", "write_rcb",
           "export_rcb", "plan_rcb", "speed_bound", "step_bound", "motion_to_rcb",
           "speed_to_velocity", "velocity_to_speed", "value_to_angle", "angle_to_value", "TICK_S", "CHANNELS"]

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


_INT = re.compile(r"[+-]?[0-9]+")


def _to_int(text: str) -> int:
    """A plain ASCII integer; ``int`` would also take ``1_0`` and full-width digits."""
    s = text.strip(" \t")
    if not _INT.fullmatch(s):
        raise ValueError(text)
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
        lo = np.array([JOINT_LIMITS_DEG[n][0] for n in JOINT_NAMES])
        hi = np.array([JOINT_LIMITS_DEG[n][1] for n in JOINT_NAMES])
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
        raise ValueError(f"rate_hz must be a number in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz!r}")
    if not (finite(button_hold_s) and button_hold_s >= 0):
        raise ValueError(f"button_hold_s must be a number >= 0 s, got {button_hold_s!r}")
    if not (finite(max_duration_s) and 0 < max_duration_s <= MAX_DURATION_S):
        raise ValueError(f"max_duration_s must be a number in (0, {MAX_DURATION_S:g}] s, got {max_duration_s!r}")
    if button is not None and not (isinstance(button, (int, np.integer)) and 0 <= button <= 65535):
        raise ValueError(f"button must be a button code in 0…65535, got {button!r}")
    try:
        ok = len(ad) == 3 and all(finite(x) for x in ad)
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"ad must be three numbers (AD1, AD2, AD3), got {ad!r}")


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


# -- writing -------------------------------------------------------------------------------------
#: Fastest joint velocity of an RCB step, deg/s (speed 1, FACTS §5).
V_MAX = SPEED_TABLE[0][1]
V_MIN = SPEED_TABLE[-1][1]
_SPEEDS = np.arange(1, 256)
_VELOCITIES = np.array([speed_to_velocity(s) for s in _SPEEDS])


def speed_bound(motion: Motion, v_max: float = V_MAX) -> tuple[float, str, float]:
    """The least largest error any speed-limited replay of ``motion`` can have, in degrees.

    A joint that moves at most ``v_max`` deg/s cannot follow a motion that moves ``Δq`` in ``Δt``
    with ``|Δq| > v_max·Δt``: its largest error is at least half the excess,
    ``max (|q(t + Δt) − q(t)| − v_max·Δt) / 2`` over every joint and interval (0 when the motion
    is slow enough).  Returns ``(bound_deg, joint, time_s)``, the time being where the worst
    interval starts.
    """
    t = motion.t - motion.t[0]
    lo, hi = _envelopes(motion.q, (np.diff(t) * v_max)[:, None])
    gap = hi - lo  # (T, J)
    best, where = 0.0, (motion.joint_names[0], 0.0)
    for j, name in enumerate(motion.joint_names):
        k = int(np.argmax(gap[:, j]))
        if gap[k, j] / 2 > best:
            best, where = float(gap[k, j]) / 2, (name, float(t[k]))
    return best, where[0], where[1]


#: Spacing of the hold positions :func:`step_bound` tries, seconds (wider for long motions, so that
#: it tries at most :data:`_MAX_HOLDS`).
_HOLD_GRID_S = 0.002
_MAX_HOLDS = 4000
#: At most this many of the motion's samples (every k-th) enter :func:`step_bound`.
_MAX_SAMPLES = 3000
#: At most this many peaks (and troughs) per joint enter it, the most prominent.
_MAX_PEAKS = 200


def _hold_gaps(t, X, v, holds):
    """Half the largest gap between the speed-limited envelopes of ``X`` (T, J), for each hold.

    The same as :func:`speed_bound` per joint, except that every joint stands still during
    ``[h, h + TICK_S]``: the distance a joint can move between samples s < t is
    ``v·(t − s − |[s, t] ∩ hold|)``.  Returns (H, J).
    """
    a, b = t[:-1], t[1:]
    h = np.asarray(holds, dtype=float)[:, None]
    overlap = np.clip(np.minimum(b, h + TICK_S) - np.maximum(a, h), 0.0, None)  # (H, T-1)
    reach = np.ascontiguousarray((v * ((b - a)[None, :] - overlap)).T)[:, :, None]  # (T-1, H, 1)
    X = np.asarray(X, dtype=float)
    lo, hi = _envelopes(np.repeat(X[:, None, :], len(h), axis=1), reach)  # (T, H, J)
    return (hi - lo).max(axis=0) / 2


def step_bound(motion: Motion, v_max: float = V_MAX) -> tuple[float, str, float]:
    """A lower bound on the largest error of any RCB-3 file that plays ``motion``, in degrees.

    :func:`speed_bound` knows only the 275 deg/s limit.  An RCB step also ends with every joint
    holding still for one 32 ms tick, and its joints all move on the same clock (FACTS §4–5).  So a
    joint that must turn (a peak of height G at a sample) forces a hold on every joint near its
    peak: the played curve is piecewise linear between holds, so for a largest error E it runs
    linearly from the peak to a hold whose value is at least G − E, and every sample from the
    peak through that hold has a goal of at least G − 2E.  Meanwhile a joint that is running flat
    out loses ``v_max · 32 ms`` during any hold.  For each joint's peak (and trough) this gives the
    least E over every hold position h (a hold after the motion's end included) that satisfies
    both: ``max((G − min goal from the peak through h) / 2, B(h))``, where B(h) is the speed bound
    with every joint held still during h.  The start (the zero pose at t = 0) can stand in for a hold,
    which caps each peak's bound at |G|.  The bound is the largest over peaks, and at least
    :func:`speed_bound`.  Hold positions are tried every 2 ms (at most 4,000 of them, spread wider
    for longer motions); for the positions in between, B is lowered by ``v_max`` times a quarter
    of that spacing and only the samples that every nearby hold covers count, so the bound stays a
    bound.

    Returns ``(bound_deg, joint, time_s)``: the joint whose peak forces the bound, and the peak's
    time (for :func:`speed_bound`'s own bound, its joint and time).
    """
    plain = speed_bound(motion, v_max)
    lo = np.array([JOINT_LIMITS_DEG[n][0] for n in motion.joint_names])
    hi = np.array([JOINT_LIMITS_DEG[n][1] for n in motion.joint_names])
    stride = max(1, int(math.ceil(len(motion.t) / _MAX_SAMPLES)))  # a subset of the samples bounds them all
    t = np.asarray(motion.t[::stride] - motion.t[0], dtype=float)
    X = np.clip(np.asarray(motion.q[::stride], dtype=float), lo, hi)
    moving = np.flatnonzero(np.ptp(X, axis=0) > 0.05)
    if len(t) < 3 or not len(moving):
        return plain
    spacing = max(_HOLD_GRID_S, t[-1] / (_MAX_HOLDS - 1))
    holds = np.linspace(0.0, t[-1], int(round(t[-1] / spacing)) + 1)
    chunk = 512
    B = np.concatenate([_hold_gaps(t, X[:, moving], v_max, holds[i:i + chunk]).max(axis=1)
                        for i in range(0, len(holds), chunk)])  # (H,)
    half = (holds[1] - holds[0]) / 2  # a hold anywhere is within half a spacing of a grid position
    B = np.maximum(B - v_max * half / 2, plain[0])
    # a hold after the motion's end (the file may play longer): no sample under it, B is the plain bound
    B = np.append(B, plain[0])
    # the samples every hold near a grid position covers: [h + half, h + tick − half]
    lo_i = np.searchsorted(t, holds + half, side="left")
    hi_i = np.searchsorted(t, holds + TICK_S - half, side="right") - 1
    lo_i = np.append(lo_i, len(t))  # the hold after the end
    hi_i = np.append(hi_i, len(t) - 1)
    best, where = plain[0], (plain[1], plain[2])
    for j in moving:
        for sign in (1.0, -1.0):
            g = sign * X[:, j]
            mid = g[1:-1]
            peaks = np.flatnonzero((mid >= g[:-2]) & (mid >= g[2:]) & ((mid > g[:-2]) | (mid > g[2:]))
                                   & (mid > 0)) + 1
            if len(peaks) > _MAX_PEAKS:  # any subset of the peaks gives a bound: keep the most prominent
                w = max(1, len(t) // 50)
                pad = np.pad(g, w, mode="edge")
                left = np.array([pad[i:i + w].min() for i in peaks])
                right = np.array([pad[i + w + 1:i + 2 * w + 1].min() for i in peaks])
                prom = g[peaks] - np.maximum(left, right)
                peaks = np.sort(peaks[np.argsort(-prom, kind="stable")[:_MAX_PEAKS]])
            for i in peaks:
                G = g[i]
                # The played curve is linear from the peak's sample to a hold whose value c is at
                # least G − E; every sample from the peak through that hold is then within E of a
                # value of at least G − E.  Its least goal, for each hold position:
                fwd = np.minimum.accumulate(g[i:])  # min of g[i..k]
                bwd = np.minimum.accumulate(g[i::-1])  # min of g[k..i]
                after = hi_i >= i
                under = np.where(after, fwd[np.clip(np.maximum(hi_i, i) - i, 0, len(fwd) - 1)],
                                 bwd[np.clip(i - np.minimum(lo_i, i), 0, len(bwd) - 1)])
                need = np.maximum((G - under) / 2, B)
                e = min(float(need.min()), float(G))  # the start (zero pose) may stand in for the hold
                if e > best:
                    best, where = e, (motion.joint_names[j], float(t[i]))
    return best, where[0], where[1]


def _envelopes(x, reach):
    """The largest speed-limited function below ``x`` and the smallest above it, at its samples.

    ``x`` is (T, ...), time first; ``reach`` (T − 1, ...), broadcast against ``x[1:]``, is how far a
    joint can move between consecutive samples (``v · Δt``, less under a hold).  With d(s, t) the
    summed reach between samples s and t, ``lo(t) = min_s x(s) + d(s, t)`` and
    ``hi(t) = max_s x(s) − d(s, t)``, by one forward and one backward pass; ``max (hi − lo) / 2`` is
    the speed bound of :func:`speed_bound`, and ``(lo + hi) / 2`` is a speed-limited curve that
    attains it.
    """
    lo = np.array(x, dtype=float)
    hi = lo.copy()
    reach = np.asarray(reach, dtype=float)
    for k in range(1, len(lo)):
        np.minimum(lo[k], lo[k - 1] + reach[k - 1], out=lo[k])
        np.maximum(hi[k], hi[k - 1] - reach[k - 1], out=hi[k])
    for k in range(len(lo) - 2, -1, -1):
        np.minimum(lo[k], lo[k + 1] + reach[k], out=lo[k])
        np.maximum(hi[k], hi[k + 1] - reach[k], out=hi[k])
    return lo, hi


def _quantise(angles, lo, hi):
    """Servo values for ``angles``, each within its joint's range once read back."""
    v = np.rint(16384 + angles * 256.0 / 90.0).astype(np.int64)
    a = (v - 16384.0) * 90.0 / 256.0
    v = np.where(a > hi, v - 1, v)
    v = np.where(a < lo, v + 1, v)
    return v


@dataclass
class RCBExport:
    """What :func:`plan_rcb` wrote and how well the file plays the motion back.

    Attributes
    ----------
    text : str
        The RCB-3 file (CRLF).
    steps : int
        Pose items.
    duration_s : float
        How long the file plays (the motion lasts ``motion.duration``).
    max_error_deg, mean_error_deg : float
        Largest and mean joint error of the file read back at the motion's own rate.
    worst_joint : str
    worst_time_s : float
        Where the largest error is.
    bound_deg : float
        :func:`step_bound`: no RCB file can play the motion with a smaller largest error.
    bound_joint : str
        The joint that forces it.
    too_fast : bool
        True when the motion is faster than an RCB step can move (:func:`speed_bound` > 0).
    speed_bound_deg : float
        :func:`speed_bound`: the least largest error of any replay at 275 deg/s, holds aside.
    """

    text: str
    steps: int
    duration_s: float
    max_error_deg: float
    mean_error_deg: float
    worst_joint: str
    worst_time_s: float
    bound_deg: float
    bound_joint: str
    too_fast: bool
    speed_bound_deg: float = 0.0

    def summary(self, name: str) -> str:
        """One line for the user: the round trip, and the speed limit when it was hit."""
        line = (f"{name}: {self.steps} steps, {self.duration_s:.2f} s, error mean {self.mean_error_deg:.2f} deg, "
                f"largest {self.max_error_deg:.2f} deg ({self.worst_joint} at {self.worst_time_s:.2f} s)")
        if self.too_fast:
            line += (f"; the motion is faster than an RCB step can move ({V_MAX:g} deg/s, then a "
                     f"{TICK_S * 1000:.0f} ms hold), so no RCB file can come closer than {self.bound_deg:.2f} deg "
                     f"({self.bound_joint})")
        return line


def plan_rcb(motion: Motion, *, tol_deg: float = 1.0, name: str | None = None, ctrl: int = 65535) -> RCBExport:
    """Keyframe ``motion`` as RCB-3 pose steps, and measure how the file plays it back.

    The player (FACTS §4–5, :func:`read_rcb`) moves every joint of a step linearly for
    ``max|Δ| / v(speed)`` then holds one 32 ms tick.  The planner follows the motion clipped to
    the joints' ranges and, where it is faster than ``V_MAX`` (275 deg/s), the speed-limited curve
    midway between its ``V_MAX``-Lipschitz envelopes (:func:`speed_bound`), which no slower player
    can beat by more than its own error.  Step by step it takes the longest step whose played
    trajectory stays within ``tol_deg`` of that curve (or, when none does, the step with the least
    error), with the keyframe value half a tick before the step ends so that the hold lags
    neither way.  Steps slower than the slowest speed start with one-tick holds.  The clock is the
    player's own, so timing errors do not accumulate: the file lasts as long as the motion.

    Parameters
    ----------
    motion : Motion
    tol_deg : float
        Keyframe tolerance in degrees, finite and > 0.
    name : str, optional
        The motion's name in the file (default ``motion.name``).
    ctrl : int
        Remote-control button code (65535: none).

    Raises
    ------
    ValueError
        ``tol_deg`` not a finite positive number, or a motion shorter than one tick.
    """
    if not (isinstance(tol_deg, (int, float, np.floating)) and math.isfinite(tol_deg) and tol_deg > 0):
        raise ValueError(f"tol_deg must be a finite number > 0 degrees, got {tol_deg!r}")
    if not (isinstance(ctrl, (int, np.integer)) and 0 <= ctrl <= 65535):
        raise ValueError(f"ctrl must be a button code in 0…65535, got {ctrl!r}")
    if motion.duration < TICK_S:
        raise ValueError(f"motion {motion.name!r} lasts {motion.duration:.3g} s, less than one "
                         f"{TICK_S * 1000:.0f} ms RCB step")
    present = np.array([n in motion.joint_names for n in JOINT_NAMES])
    lo = np.array([JOINT_LIMITS_DEG[n][0] for n in JOINT_NAMES])
    hi = np.array([JOINT_LIMITS_DEG[n][1] for n in JOINT_NAMES])
    full = np.clip(motion.full(), lo, hi)
    t = motion.t - motion.t[0]
    # the speed-limited curve to follow (equal to the motion wherever it is slow enough)
    ref = full.copy()
    cols = np.flatnonzero(present)
    e_lo, e_hi = _envelopes(full[:, cols], (np.diff(t) * V_MAX)[:, None])
    ref[:, cols] = (e_lo + e_hi) / 2
    values = _plan(t, ref[:, cols], full[:, cols], lo[cols], hi[cols], float(tol_deg))
    steps = []
    for speed, vals in values:
        chans = [UNUSED] * 24
        for k, j in enumerate(cols):
            chans[CHANNELS[j]] = int(vals[k])
        steps.append((speed, chans))
    text = _rcb_text(steps, name or motion.name, ctrl)
    # read back exactly as read_rcb does, at the motion's own rate
    rcb = parse_rcb_text(text, "<export>")
    frames, _ = _walk(rcb, button=None, button_hold_s=0.0, ad=(276, 276, 380), max_duration_s=MAX_DURATION_S)
    kt = np.array([f[0] for f in frames])
    kq = np.array([f[1] for f in frames])
    played = np.column_stack([np.interp(t, kt, kq[:, j]) for j in cols])
    err = np.abs(played - full[:, cols])
    r, c = np.unravel_index(int(np.argmax(err)), err.shape)
    plain = speed_bound(motion)[0]
    bound, bjoint, _ = step_bound(motion)
    return RCBExport(text, len(steps), float(kt[-1]), float(err.max()), float(err.mean()),
                     JOINT_NAMES[cols[c]], float(t[r]), bound, bjoint, plain > 0.05, plain)


#: Keyframe phases: a step's keyframe value is the curve this long before the step ends.
_PHASES = np.array([0.0, 0.5, 1.0]) * TICK_S
#: Longest single step the planner considers, seconds (longer holds are chains of steps).
_MAX_STEP_S = 0.6
#: Planning grid, Hz: keyframes fall on this grid (or on the motion's samples when it is coarser).
_PLAN_RATE_HZ = 50.0
#: Cost of a degree of error beyond the tolerance, in steps.
_EXCESS_COST = 20.0
#: How far beyond the least possible largest error a step may stray, degrees.
_SLACK_DEG = 0.25
_BATCH = 16


def _plan(t, ref, goal, lo, hi, tol):
    """[(speed, servo values)] of the pose steps that play ``goal`` (T, J) at the times ``t``.

    Keyframe values come from ``ref``, the speed-limited curve.  A dynamic programme over
    keyframes on the planning grid: a state is (grid time, phase), the player holding the curve's
    value ``phase`` before that time; a transition is one step (holds, a linear move, the 32 ms
    hold), and its error is the largest deviation of its played trajectory from ``goal``.  A first
    pass finds the least largest error E* of any path; the second, among steps within
    E* + :data:`_SLACK_DEG`, the path with the fewest items plus :data:`_EXCESS_COST` per degree
    any step strays beyond ``tol``.  The keyframe times are then refined off the grid
    (:func:`_refine`) and played on the player's own clock (:func:`_realise`).
    """
    rate = min(_PLAN_RATE_HZ, (len(t) - 1) / t[-1])
    n = int(math.floor(t[-1] * rate + 1e-9)) + 1
    g = np.arange(n) / rate
    if g[-1] < t[-1] - 1e-9:
        g = np.append(g, t[-1])
    goal_g = np.column_stack([np.interp(g, t, goal[:, j]) for j in range(goal.shape[1])]).astype(np.float32)
    P, J, T = len(_PHASES), ref.shape[1], len(g)
    vals = np.empty((T, P, J), dtype=np.int64)
    for p, ph in enumerate(_PHASES):
        vals[:, p] = _ref_values(t, ref, g - ph, lo, hi)
    ang = ((vals - 16384.0) * 90.0 / 256.0).astype(np.float32)
    K = max(2, int(math.ceil(_MAX_STEP_S * rate)))
    r = np.arange(K)
    tri = r[None, :] <= r[:, None]  # (K ends, M samples): the samples a step covers
    # every transition's error: from the start (zero pose at t = 0), then from each (i, p)
    err_start = _batch_errors(np.zeros((1, 1, J), np.float32), np.array([0.0]), np.array([0]),
                              g, ang, goal_g, r, tri)[0, 0]  # (K, P)
    err = np.empty((T, P, K, P), dtype=np.float32)
    for i0 in range(0, T, _BATCH):
        ii = np.arange(i0, min(T, i0 + _BATCH))
        err[ii] = _batch_errors(ang[ii], g[ii], ii, g, ang, goal_g, r, tri)
    end = T - 1
    # pass 1: the least largest error (bottleneck path)
    worst = np.full((T + K, P), np.inf, dtype=np.float32)
    worst[1:1 + K] = np.minimum(worst[1:1 + K], err_start)
    for i in range(1, T - 1):
        for p0 in range(P):
            w0 = worst[i, p0]
            if np.isfinite(w0):
                sl = slice(i + 1, i + 1 + K)
                worst[sl] = np.minimum(worst[sl], np.maximum(err[i, p0], w0))
    e_star = float(worst[end].min())
    if not math.isfinite(e_star):
        # too short to get from the zero pose to the motion at 275 deg/s: one step as fast as the
        # servos go, which plays longer than the motion
        return _realise([(float(g[-1]), vals[-1, 1])], J)
    cap = max(e_star + _SLACK_DEG, tol)
    # pass 2: fewest items (plus excess beyond tol) among steps within the cap
    cost = np.full((T + K, P), np.inf)
    back = np.full((T + K, P, 2), -1, dtype=np.int64)

    def relax(i, p0, c0, e):
        step = c0 + 1.0 + _EXCESS_COST * np.maximum(e.astype(float) - tol, 0.0)
        step[e > cap] = np.inf
        sl = slice(i + 1, i + 1 + K)
        better = step < cost[sl]
        cost[sl] = np.where(better, step, cost[sl])
        back[sl][better] = (i, p0)

    relax(0, -1, 0.0, err_start)
    for i in range(1, T - 1):
        for p0 in range(P):
            if np.isfinite(cost[i, p0]):
                relax(i, p0, cost[i, p0], err[i, p0])
    p = int(np.argmin(cost[end]))
    path, k = [], end
    while p >= 0:
        path.append((k, p))
        k, p = (int(x) for x in back[k, p])
    path.reverse()
    keys = [(float(g[k]), float(_PHASES[p])) for k, p in path]
    keys = _refine(keys, t, ref, goal, lo, hi)
    values = _ref_values(t, ref, np.array([tau - ph for tau, ph in keys]), lo, hi)
    values = _refine_values([tau for tau, _ in keys], np.vstack([np.full(J, 16384), values]), t, goal, lo, hi)
    return _realise(list(zip([tau for tau, _ in keys], values[1:], strict=True)), J)


def _ref_values(t, ref, at, lo, hi):
    """Servo values of the curve ``ref`` at the times ``at`` (clipped to the motion)."""
    return _quantise(_interp_rows(t, ref, at), lo, hi)


def _batch_errors(a, ti, ii, g, ang, goal_g, r, tri):
    """Largest deviation from the goal of every step from each source state.

    ``a`` (B, P0, J) are the sources' values at the grid times ``ti`` (B,) of indices ``ii``; the
    candidate ends are the K grid points after each, with the P phase values of ``ang``.  Returns
    (B, P0, K, P); steps that are infeasible (too fast for the fastest speed, shorter than a tick,
    or past the end) are inf.
    """
    T = len(g)
    idx = ii[:, None] + 1 + r[None, :]  # (B, K)
    inside = idx < T
    idx = np.minimum(idx, T - 1)
    tk = g[idx]  # (B, K)
    b = ang[idx]  # (B, K, P, J)
    gm = goal_g[idx]  # (B, M=K, J): the samples after each source
    tm = tk
    diff = b[:, None] - a[:, :, None, None]  # (B, P0, K, P, J)
    delta = np.abs(diff).max(axis=4).astype(float)
    room = (tk - ti[:, None] - TICK_S)[:, None, :, None]  # (B, 1, K, 1)
    span = (tk - ti[:, None])[:, None, :, None]
    moving = delta > 0
    feasible = (~moving & (span >= TICK_S * 0.999)) | (moving & (room > 0) & (delta <= V_MAX * room * 1.0001))
    feasible &= inside[:, None, :, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        n_hold = np.where(delta < V_MIN * room, np.ceil((room - delta / V_MIN) / TICK_S - 1e-9), 0.0)
        n_hold = np.clip(np.minimum(n_hold, np.floor((room - delta / V_MAX) / TICK_S + 1e-9)), 0, None)
        move = np.maximum(room - n_hold * TICK_S, delta / V_MAX)
        rs = (tk[:, None, :, None] - TICK_S) - move  # the move ends a tick before the step does
        w = np.clip((tm[:, None, None, None, :] - rs[..., None]) / move[..., None], 0.0, 1.0)
    w = np.where(moving[..., None], w, 1.0).astype(np.float32)  # (B, P0, K, P, M)
    dev = diff[:, :, :, :, None, :] * w[..., None]  # the played trajectory minus its start ...
    dev += (a[:, :, None, :] - gm[:, None])[:, :, None, None]  # ... minus the goal
    np.abs(dev, out=dev)
    dev = dev.max(axis=5)  # (B, P0, K, P, M)
    dev = np.where(tri[None, None, :, None, :], dev, 0.0)
    err = dev.max(axis=4)
    return np.where(feasible, err, np.inf).astype(np.float32)


def _played(keys, values, t_eval):
    """The ideal played trajectory through keyframes (times, angles) at ``t_eval``.

    The first keyframe is the state the player starts from; each later one is a step that ends
    (its 32 ms hold included) at its time.  None when a step is infeasible.
    """
    kt, kq = [keys[0]], [values[0]]
    for t0, t1, v0, v1 in zip(keys[:-1], keys[1:], values[:-1], values[1:], strict=True):
        delta = float(np.abs(v1 - v0).max())
        room = t1 - t0 - TICK_S
        if delta > 0:
            if room <= 0 or delta > V_MAX * room * 1.0001:
                return None
            n_hold = 0
            if delta < V_MIN * room:
                n_hold = max(0, min(math.ceil((room - delta / V_MIN) / TICK_S - 1e-9),
                                    math.floor((room - delta / V_MAX) / TICK_S + 1e-9)))
            move = max(room - n_hold * TICK_S, delta / V_MAX)
            kt += [t1 - TICK_S - move, t1 - TICK_S]
            kq += [v0, v1]
        elif t1 - t0 < TICK_S * 0.999:
            return None
        kt.append(t1)
        kq.append(v1)
    return _interp_rows(np.array(kt), np.array(kq), t_eval)


def _refine(keys, t, ref, goal, lo, hi, sweeps=2):
    """Move each keyframe off the grid (time and phase) where that lowers its two steps' largest error."""
    keys = list(keys)
    offsets = [(d * 1e-3, float(ph)) for d in (-10, -5, 0, 5, 10) for ph in np.linspace(0.0, TICK_S, 3)]
    start = np.zeros(ref.shape[1])

    def values(cands):
        at = np.array([tau - ph for tau, ph in cands])
        return (_ref_values(t, ref, at, lo, hi) - 16384.0) * 90.0 / 256.0

    kv = values(keys)
    for _ in range(sweeps):
        changed = False
        for k in range(len(keys) - 1):  # the last keyframe is the end of the motion
            t_prev = keys[k - 1][0] if k > 0 else 0.0
            v_prev = kv[k - 1] if k > 0 else start
            t_next, v_next = keys[k + 1][0], kv[k + 1]
            sel = (t > t_prev) & (t <= t_next)
            ts, gs = t[sel], goal[sel]
            cands = [keys[k]] + [(keys[k][0] + d, ph) for d, ph in offsets]
            cv = values(cands)
            best, best_e = 0, np.inf
            for c, (tau, _ph) in enumerate(cands):
                if not t_prev + TICK_S * 0.999 <= tau <= t_next - TICK_S * 0.999:
                    continue
                pl = _played([t_prev, tau, t_next], [v_prev, cv[c], v_next], ts)
                if pl is None:
                    continue
                e = float(np.abs(pl - gs).max()) if len(ts) else 0.0
                if e < best_e - (1e-3 if c else 0.0):
                    best, best_e = c, e
            if best:
                keys[k], kv[k] = cands[best], cv[best]
                changed = True
        if not changed:
            break
    return keys


def _interp_rows(t, Y, at):
    """Linear interpolation of every column of ``Y`` (T, J) at the times ``at`` (clipped to ``t``)."""
    at = np.clip(np.asarray(at, dtype=float), t[0], t[-1])
    k = np.clip(np.searchsorted(t, at, side="right"), 1, len(t) - 1)
    span = t[k] - t[k - 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(span > 0, (at - t[k - 1]) / span, 1.0)[:, None]
    return Y[k - 1] * (1 - w) + Y[k] * w


def _timeline(keys, values):
    """Each step's move start and end times, from keyframe times and angle vectors (the start first)."""
    rs, re = [], []
    for t0, t1, v0, v1 in zip(keys[:-1], keys[1:], values[:-1], values[1:], strict=True):
        delta = float(np.abs(v1 - v0).max())
        room = t1 - t0 - TICK_S
        if delta > 0 and room > 0:
            n_hold = 0
            if delta < V_MIN * room:
                n_hold = max(0, min(math.ceil((room - delta / V_MIN) / TICK_S - 1e-9),
                                    math.floor((room - delta / V_MAX) / TICK_S + 1e-9)))
            move = max(room - n_hold * TICK_S, delta / V_MAX)
        else:
            move = 0.0
        re.append(t1 - TICK_S if move > 0 else t1)
        rs.append(re[-1] - move)
    return np.array(rs), np.array(re)


def _refine_values(keys, values, t, goal, lo, hi, sweeps=3, reach=12):
    """Nudge each keyframe's servo values, joint by joint, where that lowers the largest error nearby.

    A step's move is linear whatever its end values (its duration is set by the keyframe times
    while its speed stays in the table), so raising keyframe k of joint j by o adds o·h(t) to the
    played trajectory, h rising from 0 to 1 over step k's move and falling back over step k+1's.
    Each value takes the offset (within ±``reach`` servo units) with the least largest error over
    the two steps, as long as both steps stay within the fastest speed.
    """
    values = np.array(values, dtype=np.int64)  # (N, J) servo values; row 0 is the start
    times = np.array([0.0] + [k for k in keys])
    offs = np.arange(-reach, reach + 1)
    lo_v = np.ceil(16384 + lo * 256.0 / 90.0 - 1e-9).astype(np.int64)
    hi_v = np.floor(16384 + hi * 256.0 / 90.0 + 1e-9).astype(np.int64)
    for _ in range(sweeps):
        ang = (values - 16384.0) * 90.0 / 256.0
        rs, re = _timeline(list(times), list(ang))
        kt = np.ravel(np.column_stack([rs, re, times[1:]]))
        kq = np.repeat(ang[1:], 3, axis=0)
        kq[0::3] = ang[:-1]
        kt = np.r_[0.0, kt]
        kq = np.vstack([ang[:1], kq])
        played = np.column_stack([np.interp(t, kt, kq[:, j]) for j in range(ang.shape[1])])
        e = played - goal
        changed = False
        for k in range(1, len(times) - 1):  # keep the start and the final keyframe
            sel = (t > times[k - 1]) & (t <= times[k + 1])
            if not sel.any():
                continue
            ts = t[sel]
            h = np.interp(ts, [rs[k - 1], re[k - 1], rs[k], re[k]], [0.0, 1.0, 1.0, 0.0])
            cand = values[k][None, :] + offs[:, None]  # (O, J)
            step = 90.0 / 256.0
            err = np.abs(e[sel][None, :, :] + (offs * step)[:, None, None] * h[None, :, None]).max(axis=1)
            new_a = (cand - 16384.0) * step
            room0 = times[k] - times[k - 1] - TICK_S
            room1 = times[k + 1] - times[k] - TICK_S
            ok = ((np.abs(new_a - ang[k - 1]) <= V_MAX * room0 * 0.999)
                  & (np.abs(ang[k + 1] - new_a) <= V_MAX * room1 * 0.999)
                  & (cand >= lo_v) & (cand <= hi_v))
            err = np.where(ok, err, np.inf)
            best = np.argmin(err, axis=0)  # (J,)
            cur = err[reach]
            with np.errstate(invalid="ignore"):
                gain = cur - err[best, np.arange(len(best))]
            upd = np.isfinite(cur) & (gain > 1e-3)
            if upd.any():
                o = np.where(upd, offs[best], 0)
                values[k] += o
                e[sel] += (o * step)[None, :] * h[:, None]
                ang[k] = (values[k] - 16384.0) * step
                changed = True
        if not changed:
            break
    return values


def _realise(keys, n_joints):
    """The items that reach each planned (time, servo values) keyframe on the player's own clock."""
    t_now = 0.0
    cur_v = np.full(n_joints, 16384, dtype=np.int64)
    cur = np.zeros(n_joints)
    items = []
    for tau, v in keys:
        a = (v - 16384.0) * 90.0 / 256.0
        delta = float(np.abs(a - cur).max()) if n_joints else 0.0
        dur = tau - t_now
        if delta == 0.0:
            n_hold = max(0, int(round(dur / TICK_S)))
            items += [(1, cur_v)] * n_hold
            t_now += n_hold * TICK_S
            continue
        room = dur - TICK_S
        n_hold = 0
        if room > 0 and delta / room < V_MIN:  # slower than the slowest speed: hold first
            n_hold = max(0, math.ceil((room - delta / V_MIN) / TICK_S - 1e-9))
            while n_hold > 0 and room - n_hold * TICK_S < delta / V_MAX:
                n_hold -= 1
        move = max(room - n_hold * TICK_S, delta / V_MAX)
        speed = int(_SPEEDS[np.argmin(np.abs(delta / _VELOCITIES - move))])
        items += [(1, cur_v)] * n_hold + [(speed, v)]
        t_now += n_hold * TICK_S + delta / speed_to_velocity(speed) + TICK_S
        cur_v, cur = v, a
    return items


def _rcb_text(steps, name, ctrl) -> str:
    lines = ["[GraphicalEdit]", "Type=0", "Width=1276", "Height=960", f"Items={len(steps)}",
             f"Links={max(len(steps) - 1, 0)}", "Start=0", f"Name={name}",
             "Port=16777215", f"Ctrl={ctrl}", ""]
    for i, (speed, chans) in enumerate(steps):
        lines += [f"[Item{i}]", f"Name=imitlab {i}", "Width=50", "Height=30", f"Left={20 + (i % 10) * 60}",
                  f"Top={20 + (i // 10) * 40}", "Color=16777215", "Type=0",
                  "Prm=" + ",".join(str(x) for x in [speed, *chans]), ""]
    for i in range(len(steps) - 1):
        lines += [f"[Link{i}]", "Main=0", f"Origin={i}", f"Final={i + 1}", "Point=0", ""]
    return "\r\n".join(lines) + "\r\n"


def motion_to_rcb(motion: Motion, *, tol_deg: float = 1.0, name: str | None = None, ctrl: int = 65535) -> str:
    """An RCB-3 text (CRLF) that plays ``motion`` as keyframed pose steps (see :func:`plan_rcb`).

    Joints the motion lacks stay unused (32768).
    """
    return plan_rcb(motion, tol_deg=tol_deg, name=name, ctrl=ctrl).text


def write_rcb(motion: Motion, path, **kw) -> Path:
    """Write :func:`motion_to_rcb` to ``path`` atomically (Shift-JIS-compatible ASCII, CRLF)."""
    return export_rcb(motion, path, **kw)[0]


def export_rcb(motion: Motion, path, **kw) -> tuple[Path, RCBExport]:
    """:func:`plan_rcb`, written to ``path`` atomically; returns the path and the report."""
    path = Path(path)
    plan = plan_rcb(motion, **kw)
    name = plan.text.split("Name=", 1)[1].split("\r\n", 1)[0]
    try:
        data = plan.text.encode("cp932")
    except UnicodeEncodeError:
        raise ValueError(f"the motion name {name!r} cannot be written in Shift-JIS") from None
    return write_atomic(path, data), plan
