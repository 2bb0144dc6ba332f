"""The keyframe planner and writer: a motion as RCB-3 pose steps, and how the file plays it back."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ConfigError
from ...joints import JOINT_NAMES, limit_arrays
from ...motion import Motion
from ...paths import write_atomic
from .bounds import _envelopes, speed_bound, step_bound
from .format import (
    _SPEEDS,
    _VELOCITIES,
    CHANNELS,
    DEG_PER_VALUE,
    MAX_DURATION_S,
    TICK_S,
    UNUSED,
    V_MAX,
    V_MIN,
    VALUE_AT_ZERO,
    _walk,
    angles_to_values,
    parse_rcb_text,
    speed_to_velocity,
    values_to_angles,
)

__all__ = ["RCBExport", "plan_rcb", "motion_to_rcb", "write_rcb", "export_rcb"]


def _quantise(angles, lo, hi):
    """Servo values for ``angles``, each within its joint's range once read back."""
    v = angles_to_values(angles)
    a = values_to_angles(v)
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
        raise ConfigError(f"tol_deg must be a finite number > 0 degrees, got {tol_deg!r}")
    if not (isinstance(ctrl, (int, np.integer)) and 0 <= ctrl <= 65535):
        raise ConfigError(f"ctrl must be a button code in 0…65535, got {ctrl!r}")
    if motion.duration < TICK_S:
        raise ConfigError(f"motion {motion.name!r} lasts {motion.duration:.3g} s, less than one "
                         f"{TICK_S * 1000:.0f} ms RCB step")
    present = np.array([n in motion.joint_names for n in JOINT_NAMES])
    lo, hi = limit_arrays(JOINT_NAMES)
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
    ang = values_to_angles(vals).astype(np.float32)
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
    values = _refine_values([tau for tau, _ in keys], np.vstack([np.full(J, VALUE_AT_ZERO), values]), t, goal, lo, hi)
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
        return values_to_angles(_ref_values(t, ref, at, lo, hi))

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
    lo_v = angles_to_values(lo, np.ceil, -1e-9)
    hi_v = angles_to_values(hi, np.floor, 1e-9)
    for _ in range(sweeps):
        ang = values_to_angles(values)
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
            step = DEG_PER_VALUE
            err = np.abs(e[sel][None, :, :] + (offs * step)[:, None, None] * h[None, :, None]).max(axis=1)
            new_a = values_to_angles(cand)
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
                ang[k] = values_to_angles(values[k])
                changed = True
        if not changed:
            break
    return values


def _realise(keys, n_joints):
    """The items that reach each planned (time, servo values) keyframe on the player's own clock."""
    t_now = 0.0
    cur_v = np.full(n_joints, VALUE_AT_ZERO, dtype=np.int64)
    cur = np.zeros(n_joints)
    items = []
    for tau, v in keys:
        a = values_to_angles(v)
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
        raise ConfigError(f"the motion name {name!r} cannot be written in Shift-JIS") from None
    return write_atomic(path, data), plan
