"""Lower bounds on how closely any RCB file can play a motion: the servo speed and the step hold."""

from __future__ import annotations

import math

import numpy as np

from ...joints import limit_arrays
from ...motion import Motion
from .format import TICK_S, V_MAX

__all__ = ["speed_bound", "step_bound"]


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
    lo, hi = limit_arrays(motion.joint_names)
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
