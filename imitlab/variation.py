"""How a real performance differs from a learned motion, and motions that resemble none.

An instructor, or the same robot performing again, never repeats a motion exactly.  Each function
here makes one kind of difference from a :class:`~imitlab.motion.Motion` (one period of a rhythmic
motion) and returns a new motion at the same rate; the natural-variation benchmark
(:func:`imitlab.experiments.natural_variants`) shows them to the imitator after it learned A–G:

==========================  ===================================================================
:func:`tempo_amplitude`     a uniform change of tempo and of amplitude about each joint's mean
:func:`rest_before`         the recording starts early: rest frames before the motion
:func:`rest_after`          the recording stops late: rest frames after it
:func:`cyclic_shift`        the motion starts at another point of its cycle
:func:`uneven_tempo`        a tempo that changes smoothly within the motion, t → t + a·T·sin(2πt/T)
:func:`offset`              every angle moved by a constant
:func:`sensor_noise`        Gaussian noise on every angle (seeded)
:func:`resample`            recorded at another rate
:func:`random_motion`       a made-up exercise (seeded): keyframes on counts, cosine easing
==========================  ===================================================================

A performance again in physics, with jittered keyframes, is
:func:`imitlab.gymnastics.make_motion` with ``jitter``.  Every function here is pure numpy.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError
from .joints import JOINT_NAMES, limit_arrays
from .motion import Motion

__all__ = ["tempo_amplitude", "rest_before", "rest_after", "cyclic_shift", "uneven_tempo", "offset",
           "sensor_noise", "resample", "random_motion", "RANDOM_COUNTS", "RANDOM_STILL_SHARE"]

#: Counts (beats) of a random motion: as the exercises, 6–12 beats at 96 a minute.
RANDOM_COUNTS = (6, 12)
#: Share of a random motion's joints that stand still (the exercises move 5–12 of 17).
RANDOM_STILL_SHARE = 0.5
#: Largest excursion of a random joint from rest, degrees (the exercises reach 10–186°).
RANDOM_MAX_EXCURSION_DEG = 90.0


def _number(name, v, lo=None, hi=None):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        raise ConfigError(f"{name} must be a finite number, got {v!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ConfigError(f"{name} must be in [{lo}, {hi}], got {v!r}")
    return float(v)


def _motion(like: Motion, q, name: str | None, rate_hz: float | None = None) -> Motion:
    rate = like.rate_hz if rate_hz is None else rate_hz
    return Motion(name or like.name + "v", np.arange(len(q)) / rate, q, like.joint_names, clip=True)


def _periodic_at(motion: Motion, t) -> np.ndarray:
    """``motion`` read at times ``t`` (s from its start), wrapping around its period, linearly."""
    T = len(motion) / motion.rate_hz
    t0 = np.arange(len(motion)) / motion.rate_hz
    te = np.append(t0, T)
    qe = np.vstack([motion.q, motion.q[:1]])
    tt = np.mod(t, T)
    return np.column_stack([np.interp(tt, te, qe[:, j]) for j in range(qe.shape[1])])


def tempo_amplitude(motion: Motion, tempo: float = 1.0, amplitude: float = 1.0, name: str | None = None) -> Motion:
    """A faster or slower, larger or smaller performance: ``round(T / tempo)`` frames at the same rate
    (linearly interpolated; > 1 is faster), every joint scaled about its own mean by ``amplitude`` and
    clipped to the joint's range."""
    for what, v in (("tempo", tempo), ("amplitude", amplitude)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise ConfigError(f"the {what} factor must be a positive number, got {v!r}")
    k = 1.0 / float(tempo)  # duration factor
    t2 = np.arange(int(round(len(motion.t) * k))) / motion.rate_hz
    if len(t2) < 4:
        raise ConfigError(f"tempo ×{tempo:g} leaves {len(t2)} frames of {motion.name!r}; too few")
    q2 = np.column_stack([np.interp(t2 / k, motion.t - motion.t[0], motion.q[:, j]) for j in range(motion.q.shape[1])])
    mean = q2.mean(axis=0)
    return Motion(name or motion.name + "v", t2, mean + float(amplitude) * (q2 - mean), motion.joint_names, clip=True)


def rest_before(motion: Motion, seconds: float, name: str | None = None) -> Motion:
    """The recording starts ``seconds`` early: the first pose held that long before the motion."""
    n = int(round(_number("seconds", seconds, 0, 60) * motion.rate_hz))
    return _motion(motion, np.vstack([np.repeat(motion.q[:1], n, axis=0), motion.q]), name)


def rest_after(motion: Motion, seconds: float, name: str | None = None) -> Motion:
    """The recording stops ``seconds`` late: the last pose held that long after the motion."""
    n = int(round(_number("seconds", seconds, 0, 60) * motion.rate_hz))
    return _motion(motion, np.vstack([motion.q, np.repeat(motion.q[-1:], n, axis=0)]), name)


def cyclic_shift(motion: Motion, fraction: float, name: str | None = None) -> Motion:
    """The same cycle started ``fraction`` of the way through it (0.25: a quarter later)."""
    k = int(round(_number("fraction", fraction, -1, 1) * len(motion)))
    return _motion(motion, np.roll(motion.q, -k, axis=0), name)


def uneven_tempo(motion: Motion, depth: float, name: str | None = None) -> Motion:
    """A tempo that changes smoothly within the motion: frame t shows the motion at
    t + depth · T · sin(2π t / T) (T its duration).  ``depth`` below 1/2π keeps time running forward;
    0.05 makes the tempo swing between 0.69 and 1.31 of the original."""
    a = _number("depth", depth, 0, 0.15)
    T = len(motion) / motion.rate_hz
    t = np.arange(len(motion)) / motion.rate_hz
    return _motion(motion, _periodic_at(motion, t + a * T * np.sin(2 * np.pi * t / T)), name)


def offset(motion: Motion, degrees: float, name: str | None = None) -> Motion:
    """Every angle moved by ``degrees`` (clipped to the joint's range)."""
    return _motion(motion, motion.q + _number("degrees", degrees, -90, 90), name)


def sensor_noise(motion: Motion, sd_deg: float, seed: int = 0, name: str | None = None) -> Motion:
    """Gaussian noise of ``sd_deg`` on every angle, from ``numpy.random.default_rng(seed)``."""
    sd = _number("sd_deg", sd_deg, 0, 30)
    return _motion(motion, motion.q + np.random.default_rng(seed).normal(0.0, sd, motion.q.shape), name)


def resample(motion: Motion, rate_hz: float, name: str | None = None) -> Motion:
    """The same period recorded at ``rate_hz`` (linear interpolation, wrapping around)."""
    rate = _number("rate_hz", rate_hz, 1, 2000)
    n = int(round(len(motion) / motion.rate_hz * rate))
    return _motion(motion, _periodic_at(motion, np.arange(n) / rate), name, rate_hz=rate)


def random_motion(seed: int, *, tempo_bpm: float = 96.0, rate_hz: float = 50.0, noise_deg: float = 0.1,
                  counts=RANDOM_COUNTS, still_share: float = RANDOM_STILL_SHARE,
                  max_excursion_deg: float = RANDOM_MAX_EXCURSION_DEG, name: str | None = None) -> Motion:
    """A made-up exercise that resembles no learned motion except by chance, from a seed.

    It is built as the Radio Gymnastics motions are (:mod:`imitlab.gymnastics`): a number of counts
    (``counts``, at ``tempo_bpm``), framed by rest; each joint stands still (share ``still_share``) or
    takes random poses on random counts, up to ``max_excursion_deg`` from rest and within its range,
    and eases between them along a half cosine; then sensor noise.  Kinematic only (not performed in
    physics)."""
    rng = np.random.default_rng(seed)
    lo, hi = limit_arrays(JOINT_NAMES)
    beat = 60.0 / tempo_bpm
    n_counts = int(rng.integers(counts[0], counts[1] + 1))
    duration = n_counts * beat
    t = np.arange(int(round(duration * rate_hz))) / rate_hz
    q = np.zeros((len(t), len(JOINT_NAMES)))
    for j in range(len(JOINT_NAMES)):
        if rng.random() < still_share:
            continue
        n = int(rng.integers(2, n_counts))
        kt = np.sort(rng.choice(np.arange(1, n_counts), size=n, replace=False)).astype(float) * beat
        amp = rng.uniform(10.0, max_excursion_deg)
        kq = np.clip(rng.uniform(-amp, amp, size=n), lo[j] + 1.0, hi[j] - 1.0)
        kt = np.concatenate([[0.0], kt, [duration]])
        kq = np.concatenate([[0.0], kq, [0.0]])
        seg = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, len(kt) - 2)
        u = (t - kt[seg]) / (kt[seg + 1] - kt[seg])
        w = 0.5 - 0.5 * np.cos(np.pi * u)
        q[:, j] = kq[seg] * (1 - w) + kq[seg + 1] * w
    q += rng.normal(0.0, noise_deg, q.shape)
    return Motion(name or f"random{seed}", t, q, JOINT_NAMES, clip=True)
