"""Rhythmic segments: the period of a retargeted exercise and its cut to whole, closed cycles.

:func:`rhythmic_motion` cuts a labelled exercise to a whole number of cycles for the rhythmic DMP
(period by autocorrelation, :func:`find_period`; at least 2 s, the loop closed), giving an
:class:`imitlab.Motion`.  Degrees everywhere; arrays time-major (T, 17).  Numpy only.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import RetargetError
from .joints import JOINT_NAMES, limit_arrays, mirror_partner
from .motion import Motion
from .retarget import MIN_DURATION_S, motion_report

__all__ = ["rhythmic_motion", "find_period", "MAX_STRETCH", "CLOSURE_DEG", "MIN_DURATION_S"]


def find_period(q, rate_hz: float, *, min_s: float = 0.4, max_s: float = 4.0) -> tuple[float, float]:
    """The period of a multi-joint rhythmic signal by autocorrelation.

    r(k) = Σ_j Σ_t x_tj x_(t+k)j / sqrt(Σ x_tj² · Σ x_(t+k)j²) over the overlap, x = q − mean; the
    period is the first local maximum of r that reaches 85 % of the highest one, refined by a
    parabola through its neighbours.  Lags run from ``min_s`` to ``max_s`` and at most 2/3 of the
    signal.

    Returns
    -------
    period_s : float
    strength : float
        r at that lag (1 for a perfectly periodic signal).
    """
    x = np.asarray(q, float)
    x = x - x.mean(axis=0)
    n = len(x)
    k0 = max(1, int(math.floor(min_s * rate_hz)))
    k1 = min(int(math.ceil(max_s * rate_hz)), int(2 * n / 3))
    if k1 <= k0 + 2:
        raise RetargetError(f"{n / rate_hz:.2f} s is too short to find a period between {min_s} and {max_s} s")
    lags = np.arange(k0 - 1, k1 + 2)
    r = np.empty(len(lags))
    for i, k in enumerate(lags):
        a, b = x[: n - k], x[k:]
        den = math.sqrt(float(np.sum(a * a)) * float(np.sum(b * b)))
        r[i] = float(np.sum(a * b)) / den if den > 0 else 0.0
    peaks = [i for i in range(1, len(r) - 1) if r[i] >= r[i - 1] and r[i] > r[i + 1]]
    if not peaks:
        raise RetargetError(f"no period between {min_s} and {max_s} s (no autocorrelation peak)")
    best = max(r[i] for i in peaks)
    if best <= 0.1:
        raise RetargetError(f"no clear period between {min_s} and {max_s} s (autocorrelation peaks ≤ {best:.2f})")
    i = next(i for i in peaks if r[i] >= 0.85 * best)
    y0, y1, y2 = r[i - 1], r[i], r[i + 1]
    den = y0 - 2 * y1 + y2
    off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    return float((lags[i] + np.clip(off, -0.5, 0.5)) / rate_hz), float(y1)


#: The largest time stretch ``rhythmic_motion`` applies to whole cycles that fall just short of 2 s.
MAX_STRETCH = 0.10
#: A cut's loop "closes" when its end meets its start within this (deg, every joint).
CLOSURE_DEG = 15.0


def _one_cycle(t, q, min_duration: float, rate_hz: float, min_range_deg: float = 20.0, max_cycle_s: float = 8.0):
    """A slow exercise's single cycle: the window of ``min_duration`` to ``max_cycle_s`` whose end best
    meets its start (angles and one-output-frame velocities), if its loop closes (angles within
    :data:`CLOSURE_DEG`, velocities within a quarter of the window's fastest, or 1° per frame) and it
    moves (some joint ranges over ``min_range_deg``).  Returns (start time, length) or None."""
    n = len(t)
    if n < 3:
        return None
    fr = (n - 1) / (t[-1] - t[0])
    k_min = int(math.ceil(min_duration * fr - 1e-9))
    if k_min > n - 2:
        return None
    v = np.diff(q, axis=0) * (fr / rate_hz)  # per output frame
    best = (np.inf, None, None)
    for k in range(k_min, min(n - 1, int(max_cycle_s * fr) + 1)):
        d0 = q[k:n - 1] - q[: n - 1 - k]
        dv = v[k:] - v[: n - 1 - k]
        cost = np.sum(d0 ** 2, axis=1) + 4.0 * np.sum(dv ** 2, axis=1)
        i = int(np.argmin(cost))
        if cost[i] < best[0]:
            best = (float(cost[i]), i, k)
    _, i, k = best
    closure = float(np.max(np.abs(q[i + k] - q[i])))
    # the loop closes in angle and in velocity: no kink at the seam (a sine's half-cycle meets in angle)
    kink = float(np.max(np.abs(v[i + k] - v[i])))
    if closure > CLOSURE_DEG or kink > max(1.0, 0.25 * float(np.abs(v[i:i + k]).max())):
        return None
    if float(np.max(np.ptp(q[i:i + k + 1], axis=0))) < min_range_deg:
        return None
    return float(t[i]), k / fr


def _reference_joint(q) -> int:
    """The left joint of the mirror pair that moves most (largest summed range); the neck if none."""
    rng = np.ptp(q, axis=0)
    best, score = JOINT_NAMES.index("neck_yaw"), rng[JOINT_NAMES.index("neck_yaw")]
    for k, n in enumerate(JOINT_NAMES):
        if n.startswith("l_"):
            s = rng[k] + rng[JOINT_NAMES.index(mirror_partner(n))]
            if s > score:
                best, score = k, s
    return best


class _Segment:
    """The filtered angles of one segment [t0, t1] of a retarget, sampled over windows."""

    def __init__(self, ret, t0, t1):
        self.tf, self.qf, self.rate = ret.t_fine, ret.q_fine, ret.rate_hz
        self.t0, self.dur = t0, t1 - t0
        self.sel = (self.tf >= t0 - 1e-9) & (self.tf <= t1 + 1e-9)

    def sample(self, s0, L, nf):
        tt = s0 + np.arange(nf + 1) * (L / nf)
        return np.column_stack([np.interp(tt, self.tf, self.qf[:, k]) for k in range(self.qf.shape[1])])

    def window(self, n, L, nf):
        """The window of L s (n cycles, nf frames) whose end meets its start best (angle and one-frame
        velocity): (n, L, nf, start, samples, closure)."""
        starts = self.t0 + np.arange(int(math.floor((self.dur - L) * self.rate + 1e-9)) + 1) / self.rate
        best = (np.inf, None, None)
        for s0 in starts:
            x = self.sample(s0, L, nf)
            d0 = x[-1] - x[0]
            dv = (x[-1] - x[-2]) - (x[1] - x[0])
            cost = float(np.sum(d0 ** 2) + np.sum(dv ** 2) * 4.0)
            if cost < best[0]:
                best = (cost, s0, x)
        return n, L, nf, best[1], best[2], float(np.max(np.abs(best[2][-1] - best[2][0])))


def _period(seg, period, period_range):
    """(P, strength, why not) by autocorrelation, or the given period."""
    if period is not None:
        return float(period), float("nan"), None
    fine_rate = (len(seg.tf) - 1) / (seg.tf[-1] - seg.tf[0])
    try:
        P, strength = find_period(seg.qf[seg.sel], fine_rate, min_s=period_range[0],
                                  max_s=min(period_range[1], seg.dur))
    except RetargetError as exc:
        return None, float("nan"), str(exc)
    return P, strength, None


def _candidate_windows(seg, P, min_duration):
    """The most whole cycles reaching min_duration (each count down to the fewest); if they fall just short
    of it, n_max cycles stretched in time by at most MAX_STRETCH.  (windows, why none)."""
    dur, rate = seg.dur, seg.rate
    n_max = int(math.floor(dur / P + 1e-9))
    n_min = max(1, int(math.ceil(min_duration / P - 1e-9)))
    if n_max >= n_min:
        return [seg.window(n, n * P, int(round(n * P * rate))) for n in range(n_max, n_min - 1, -1)], None
    if n_max >= 1 and min_duration / (n_max * P) <= 1.0 + MAX_STRETCH:
        return [seg.window(n_max, n_max * P, int(math.ceil(min_duration * rate - 1e-9)))], None
    return [], (f"only {n_max} whole cycle{'s' if n_max != 1 else ''} of {P:.2f} s fit in {dur:.1f} s; "
                f"a rhythmic motion needs at least {min_duration:.1f} s (a time stretch of at most "
                f"{100 * MAX_STRETCH:g}% is allowed)")


def _choose(seg, wins, refusal, min_duration, name, source):
    """The most cycles whose loop closes within CLOSURE_DEG, else a slow exercise's one cycle that closes,
    else the best-closing cycles: (window, one-cycle length or None)."""
    good = [w for w in wins if w[5] <= CLOSURE_DEG]
    if good:
        return good[0], None
    one = _one_cycle(seg.tf[seg.sel], seg.qf[seg.sel], min_duration, seg.rate)
    if one is not None:
        s0, L = one
        nf = int(round(L * seg.rate))
        x = seg.sample(s0, L, nf)
        return (1, L, nf, s0, x, float(np.max(np.abs(x[-1] - x[0])))), L
    if wins:
        return min(wins, key=lambda w: w[5]), None
    raise RetargetError(f"{name}: {refusal}; nor does one cycle of at least {min_duration:.1f} s close its "
                        f"loop within {CLOSURE_DEG:g}°", source=source)


def _canonical_shift(q, n, nf) -> tuple:
    """The frames to roll by so that the reference joint's fundamental (n cycles per window) starts at its
    rest-most extreme, and that joint's index."""
    ref = _reference_joint(q)
    k = np.arange(nf)
    c = np.sum((q[:, ref] - q[:, ref].mean()) * np.exp(-2j * np.pi * n * k / nf))
    phi = float(np.angle(c))  # q ≈ mean + A cos(2π n k / nf + φ)
    mean, amp = float(q[:, ref].mean()), 2 * abs(c) / nf
    want = np.pi if abs(mean - amp) <= abs(mean + amp) else 0.0  # nearer zero: the minimum, or the maximum
    return int(round(((want - phi) / (2 * np.pi * n)) % (1.0 / n) * nf)) % nf, ref


def rhythmic_motion(ret, t0: float, t1: float, *, name: str | None = None,
                    min_duration: float = MIN_DURATION_S, period: float | None = None,
                    period_range=(0.4, 4.0)) -> tuple[Motion, dict]:
    """Cut a rhythmic exercise to whole cycles and close the loop: a Motion for the rhythmic DMP.

    1. The period P by autocorrelation (:func:`find_period`) of the filtered angles in [t0, t1].
    2. n = the most whole cycles that fit; n · P must reach ``min_duration`` (2 s: the HMM's
       N = 20 frames at 10 Hz), or fall short of it by at most :data:`MAX_STRETCH` (10 %), and then
       the n cycles are stretched in time to last ``min_duration`` (two cycles of 0.998 s are not
       refused).  Among the windows of n · P inside [t0, t1], the one whose end best meets its start
       (angles and velocities); the most cycles whose loop closes within :data:`CLOSURE_DEG`.  If none
       closes (or no period is found: a slow exercise whose one cycle lasts over 2 s has no second
       autocorrelation peak), one cycle: the window of at least ``min_duration`` that closes best
       (:func:`_one_cycle`), if it closes within :data:`CLOSURE_DEG`; else the best-closing cycles.
    3. Sampled at ``rate_hz`` with N_f = round(n · P · rate) frames over exactly n · P (a time
       stretch below half a frame), the end-start mismatch δ is removed by the ramp δ · k / N_f,
       so the motion repeats without a jump; then clipped at the joint limits.
    4. Rolled (it is periodic) to start where the most-moving joint pair's left joint is at the
       extreme of its fundamental nearest the zero pose (arms down, legs straight …), so that two
       people's performances start at the same phase.

    Parameters
    ----------
    ret : imitlab.retarget.Retargeted

    Returns
    -------
    motion : Motion
        17 joints at ``ret.rate_hz``, times from 0.
    info : dict
        ``period_s``, ``cycles``, ``stretch`` (output time / capture time, 1 but for the stretch),
        ``t0``, ``t1`` (window in the trial), ``strength`` (nan for a one-cycle cut),
        ``closure_deg`` (largest |δ|), ``reference_joint`` and the :func:`motion_report` of the cut.

    Raises
    ------
    RetargetError
        If [t0, t1] is shorter than ``min_duration``, or no whole number of cycles reaching it fits.
    """
    name = name or ret.name
    source = ret.info.get("source")
    dur = t1 - t0
    if dur < min_duration - 1e-9:
        raise RetargetError(f"{name}: the segment {t0:.1f}–{t1:.1f} s lasts only {dur:.1f} s, shorter than the "
                            f"{min_duration:.1f} s an observation needs (N = 20 HMM states at 10 Hz)", source=source)
    seg = _Segment(ret, t0, t1)
    P, strength, refusal = _period(seg, period, period_range)
    wins = []
    if P is not None:
        wins, refusal = _candidate_windows(seg, P, min_duration)
    chosen, one = _choose(seg, wins, refusal, min_duration, name, source)
    if one is not None:
        P, strength = one, float("nan")
    n, L, nf, best, best_q, _ = chosen
    delta = best_q[-1] - best_q[0]
    lo, hi = limit_arrays(JOINT_NAMES)
    q_raw = best_q[:-1] - np.outer(np.arange(nf) / nf, delta)
    q = np.clip(q_raw, lo, hi)
    shift, ref = _canonical_shift(q, n, nf)
    q, q_raw = np.roll(q, -shift, axis=0), np.roll(q_raw, -shift, axis=0)
    rate = ret.rate_hz
    t = np.arange(nf) / rate
    rep = motion_report(np.append(t, nf / rate), np.vstack([q, q[:1]]), np.vstack([q_raw, q_raw[:1]]))
    rep["frames"], rep["rate_hz"], rep["duration_s"] = nf, float(rate), nf / rate
    info = {"period_s": nf / rate / n, "period_autocorr_s": P, "cycles": n, "stretch": nf / rate / L,
            "t0": float(best), "t1": float(best + L),
            "strength": strength, "closure_deg": float(np.max(np.abs(delta))), "reference_joint": JOINT_NAMES[ref],
            "phase_shift_frames": shift, "report": rep}
    return Motion(name, t, q, JOINT_NAMES), info
