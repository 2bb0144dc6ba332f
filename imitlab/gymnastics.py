"""The seven instructed motions of the paper's Table I, after Radio Taiso No. 1 (ラジオ体操第一).

Each exercise is a keyframe table: at a count (one count per beat of the music, at
:data:`TEMPO_BPM`) the body takes a pose, and between keyframes the servo targets ease along a
cosine (or, for the continuous arm circles of C, along a shape-preserving cubic; see
:func:`targets`).  The simulated KHR-2HV performs the targets in MuJoCo physics
(:func:`imitlab.sim.perform`) and what its joint sensors read, at 50 Hz with potentiometer noise,
is the instructed motion.  Every keyframe step is small enough for the servos' 7.48 rad/s
(428.6°/s): a cosine ease over Δ degrees in s seconds peaks at (π/2)·Δ/s.

The paper's own A–G were never published.  The choreography follows Table I's names, the Radio
Taiso exercises, and the pattern of Table II (which joints each motion learns and which it reuses
from which earlier motion); data/motions/README.md gives the evidence for each motion and where
it departs from it.

Poses are written with a few helpers that apply FACTS' signs, so the tables read as a choreographer
would write them:

* ``arms(pitch, roll, elbow)``: both arms, left-handed numbers (the right arm gets the mirrored
  signs).  pitch 0 = hanging, 90 = forward, 180 = straight up; roll 90 = sideways horizontal,
  180 = overhead through the side; elbow + bends the forearm outward/up.
* ``left_arm`` / ``right_arm``: one arm, still in left-handed numbers.
* ``squat(theta)``: knees bend with hip θ, knee −2θ, ankle −θ, feet flat, hips over the ankles.
* ``arch(phi)``: hips extend by φ: the torso leans back (the robot has no waist).
* ``spread(alpha)``: feet apart: both legs open sideways by α (hip roll), the ankle rolls keep the
  feet flat; the feet slide apart on the floor (the robot has no step in these exercises).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .errors import ConfigError
from .joints import JOINT_NAMES, mirror_partner, mirror_sign
from .motion import Motion
from .paper import MOTIONS
from .paths import data_dir

__all__ = ["TEMPO_BPM", "EXERCISES", "Exercise", "targets", "jittered_keyframes", "driving_joints", "make_motion",
           "make_all",
           "load_gymnastics", "RATE_HZ", "NOISE_DEG", "SEEDS"]

#: Radio Taiso No. 1 is played at about 90–100 beats a minute; one count is one beat.
TEMPO_BPM = 96.0
#: Recording rate of the joint sensors.
RATE_HZ = 50.0
#: Potentiometer noise, standard deviation in degrees (peaks about ±0.3°).
NOISE_DEG = 0.1
#: Seed of each motion's sensor noise.
SEEDS = {k: i + 1 for i, k in enumerate(MOTIONS)}


def left_arm(pitch=0.0, roll=0.0, elbow=0.0):
    return {"l_shoulder_pitch": pitch, "l_shoulder_roll": roll, "l_elbow": elbow}


def right_arm(pitch=0.0, roll=0.0, elbow=0.0):
    """Right arm, in left-handed numbers (mirrored here)."""
    return {mirror_partner(k): mirror_sign(k) * v for k, v in left_arm(pitch, roll, elbow).items()}


def arms(pitch=0.0, roll=0.0, elbow=0.0):
    return {**left_arm(pitch, roll, elbow), **right_arm(pitch, roll, elbow)}


def squat(theta):
    left = {"l_hip_pitch": theta, "l_knee": -2 * theta, "l_ankle_pitch": -theta}
    return {**left, **{mirror_partner(k): mirror_sign(k) * v for k, v in left.items()}}


def arch(phi):
    return {"l_hip_pitch": -phi, "r_hip_pitch": phi}


def spread(alpha):
    """Feet apart: both legs open sideways by α (hip roll), the ankles keep the feet flat."""
    return {"l_hip_roll": -alpha, "r_hip_roll": alpha, "l_ankle_roll": alpha, "r_ankle_roll": -alpha}


#: How far D opens the legs, degrees of hip roll (at least 10: the hip and ankle rolls are driving joints).
SPREAD_DEG = 12.0
#: How far G opens them: like D's, a little narrower (Table II reuses G's hip and ankle rolls from D).
SPREAD_G_DEG = 10.5


def combine(*parts):
    out = {}
    for p in parts:
        for k, v in p.items():
            out[k] = out.get(k, 0.0) + v
    return out


@dataclass(frozen=True)
class Exercise:
    """One instructed motion: its Table I symbol, names, keyframes ``(count, pose)`` and easing.

    ``easing`` is how the servo targets move between keyframes (see :func:`targets`):
    ``"cosine"`` (stop at every keyframe) or ``"pchip"`` (pass through them).
    """

    symbol: str
    japanese: str
    english: str
    description: str
    keyframes: tuple
    easing: str = "cosine"

    def __post_init__(self):
        if self.easing not in ("cosine", "pchip"):
            raise ConfigError(f"exercise {self.symbol}: easing must be 'cosine' or 'pchip', got {self.easing!r}")

    @property
    def counts(self) -> float:
        return self.keyframes[-1][0]


def _repeat(cycle, n, length, start=1.0):
    """Keyframes of ``cycle`` (list of (offset, pose)) repeated ``n`` times every ``length`` counts."""
    out = []
    for i in range(n):
        for off, pose in cycle:
            out.append((start + i * length + off, pose))
    return out


REST = MappingProxyType({})

# A 背伸びの運動: arms swing forward and up overhead, stretch, lower sideways; 4 counts, twice.
# The legs stand still (the paper's B reuses A's hip and ankle roll, and C all of A's legs).
_A = [(0.0, REST)] + _repeat([
    (1.0, arms(pitch=95)),
    (2.0, arms(pitch=186)),
    (2.5, arms(pitch=186)),
    (3.25, arms(pitch=90, roll=90)),
    (4.0, REST),
], 2, 4.0, start=0.0) + [(9.0, REST)]

# Each motion is one 8-count phrase of the exercise, framed by a count of standing still.  The
# real exercise plays its phrase twice (and E/F alternate sides); a second identical phrase adds
# nothing for the robot to learn, but it doubles the motion's length and so its log-likelihood
# (see imitlab.symbols), which Th = −100 was set for.

# B 腕と脚の運動: arms cross in front (knees bend) and swing out to the sides (knees stretch).
_B = [(0.0, REST)] + _repeat([
    (1.0, combine(arms(pitch=50, roll=0, elbow=-20), squat(22))),
    (2.0, combine(arms(pitch=0, roll=95), squat(4))),
], 4, 2.0, start=0.0) + [(9.0, REST)]

# C 腕を回す運動: big arm circles, forward and up, out over the sides and down; 2 counts a
# circle.  The legs stand still (the paper's C reuses all its leg joints from A).
_C = [(0.0, REST)] + _repeat([
    (0.5, arms(pitch=70, roll=75)),
    (1.0, arms(pitch=80, roll=150)),
    (1.5, arms(pitch=20, roll=80, elbow=30)),
    (2.0, arms(pitch=0, roll=5)),
], 4, 2.0, start=0.0) + [(9.0, REST)]

# D 胸をそらす運動: the feet open, the arms cross in front and swing out to the sides, cross again
# and swing up and back while the chest arches (by the hips: the robot has no waist); 4 counts,
# twice; the feet close at the end.  The arms cross in front on B's counts, a little lower and
# less bent than in B (Table II reuses D's shoulder pitch and elbow from B: a similar motion, not
# a copy); knees and ankle pitch stay still (reused from A).
_D = [(0.0, REST)] + _repeat([
    (1.0, combine(arms(pitch=45, roll=0, elbow=-17), spread(SPREAD_DEG))),
    (2.0, combine(arms(pitch=0, roll=80), spread(SPREAD_DEG))),
    (3.0, combine(arms(pitch=40, roll=0, elbow=-22), spread(SPREAD_DEG))),
    (4.0, combine(arms(pitch=0, roll=140), arch(13), spread(SPREAD_DEG))),
], 2, 4.0, start=0.0) + [(9.0, REST)]

# E 体を横にまげる運動 (right): the left arm swings up over the head, the right hand goes to the
# hip; the left arm presses over to the right twice and comes back; 4 counts, twice.  The legs
# stand still (Table II reuses E's legs from A): the lean is the arms'.
_HIP = right_arm(pitch=40, roll=35, elbow=-70)
_E = [(0.0, REST)] + _repeat([
    (1.0, combine(left_arm(pitch=12, roll=150), _HIP)),
    (1.5, combine(left_arm(pitch=15, roll=182, elbow=-45), _HIP)),
    (2.0, combine(left_arm(pitch=12, roll=158), _HIP)),
    (2.5, combine(left_arm(pitch=15, roll=182, elbow=-45), _HIP)),
    (3.0, combine(left_arm(pitch=12, roll=150), _HIP)),
    (4.0, REST),
], 2, 4.0, start=0.0) + [(9.0, REST)]


def _mirror_pose(pose):
    return {mirror_partner(k): mirror_sign(k) * v for k, v in pose.items()}


# F: the same to the left, the mirror image of E.
_F = [(c, _mirror_pose(p)) for c, p in _E]

# G 腕を上下にのばす運動: hands to the shoulders, arms up overhead, back to the shoulders, down;
# 4 counts, twice, from the phrase's first beat as every exercise.  "Hands to the shoulders" raises
# the upper arms sideways (roll 88° the first time, 93° the second, elbow 90°) and "up" goes by
# shoulder pitch to vertical (180°).  The feet open with the first count and close at the end, as in D.
_SHOULDERS = arms(pitch=30, roll=88, elbow=90)
_SHOULDERS_2 = arms(pitch=30, roll=93, elbow=90)
_G = [(0.0, REST)] + _repeat([
    (1.0, combine(_SHOULDERS, spread(SPREAD_G_DEG))),
    (2.0, combine(arms(pitch=180), spread(SPREAD_G_DEG))),
    (3.0, combine(_SHOULDERS_2, spread(SPREAD_G_DEG))),
    (4.0, spread(SPREAD_G_DEG)),
], 2, 4.0, start=0.0) + [(9.0, REST)]

EXERCISES = {
    "A": Exercise("A", "背伸びの運動", "overstretch oneself",
                  "arms swing from the front up overhead, stretch, and lower sideways (4 counts, twice)", tuple(_A)),
    "B": Exercise("B", "腕と脚の運動", "flexural elongation of legs and arms",
                  "arms cross in front while the knees bend, swing out to the sides while they stretch "
                  "(2 counts, 4 times)", tuple(_B)),
    "C": Exercise("C", "腕を回す運動", "swing one's arms",
                  "big arm circles, forward and up, out over the sides and down; legs still "
                  "(2 counts, 4 times)", tuple(_C), easing="pchip"),
    "D": Exercise("D", "胸をそらす運動", "arch one's back",
                  "feet apart; arms cross in front and swing out sideways, cross again and swing up and back "
                  "with the body arched by the hips (4 counts, twice)", tuple(_D)),
    "E": Exercise("E", "体を横にまげる運動 (右)", "lean to the right",
                  "left arm up over the head, right hand to the hip; the left arm presses over to the right "
                  "twice (4 counts, twice)", tuple(_E)),
    "F": Exercise("F", "体を横にまげる運動 (左)", "lean to the left",
                  "the mirror image of E: right arm over the head, leaning left (4 counts, twice)", tuple(_F)),
    "G": Exercise("G", "腕を上下にのばす運動", "extend one's arms above and below",
                  "feet apart; hands to the shoulders, arms up overhead, back to the shoulders, arms down "
                  "(4 counts, twice)", tuple(_G)),
}


def jittered_keyframes(symbol: str, seed: int, pose: float = 0.1, counts: float = 0.1) -> tuple:
    """The keyframes of one exercise as a person (or the robot) performs it again: every angle of
    every keyframe scaled by U(1 − ``pose``, 1 + ``pose``) and every keyframe moved by
    U(−``counts``, ``counts``) counts (the first and the last stay), from
    ``numpy.random.default_rng(seed)``; angles kept within the joints' ranges."""
    from .joints import limit_arrays

    rng = np.random.default_rng(seed)
    lo, hi = limit_arrays(JOINT_NAMES)
    lim = {n: (a + 0.01, b - 0.01) for n, a, b in zip(JOINT_NAMES, lo, hi, strict=True)}
    keys = EXERCISES[symbol].keyframes
    out = []
    for i, (c, p) in enumerate(keys):
        c2 = c if i in (0, len(keys) - 1) else c + rng.uniform(-counts, counts)
        out.append((c2, {k: float(np.clip(v * rng.uniform(1 - pose, 1 + pose), *lim[k])) for k, v in p.items()}))
    return tuple(sorted(out, key=lambda kf: kf[0]))


def targets(symbol: str, rate_hz: float = 200.0, tempo_bpm: float = TEMPO_BPM, keyframes=None) -> Motion:
    """The choreographed servo targets of one exercise.

    ``easing="cosine"``: every joint eases along a half cosine from one keyframe to the next and
    stops at each (a pose on every beat).  ``easing="pchip"``: a shape-preserving cubic through
    the keyframes (scipy's PCHIP), which stops only where a joint turns and passes through the
    keyframes of a continuous swing (an arm circle, arms raised through a middle pose).
    ``keyframes`` replaces the exercise's own (e.g. :func:`jittered_keyframes`).
    """
    ex = EXERCISES[symbol]
    keyframes = ex.keyframes if keyframes is None else keyframes
    beat = 60.0 / tempo_bpm
    key_t = np.array([c * beat for c, _ in keyframes])
    key_q = np.array([[pose.get(n, 0.0) for n in JOINT_NAMES] for _, pose in keyframes])
    t = np.arange(int(np.floor(key_t[-1] * rate_hz + 1e-9)) + 1) / rate_hz
    if ex.easing == "pchip":
        return Motion(f"{symbol}_targets", t, _pchip_at_rest(key_t, key_q, t))
    seg = np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(key_t) - 2)
    u = (t - key_t[seg]) / (key_t[seg + 1] - key_t[seg])
    w = (0.5 - 0.5 * np.cos(np.pi * np.clip(u, 0, 1)))[:, None]
    q = key_q[seg] * (1 - w) + key_q[seg + 1] * w
    return Motion(f"{symbol}_targets", t, q)


def _pchip_slopes(x, y) -> np.ndarray:
    """The interior slopes of scipy's PCHIP (Fritsch–Butland: a weighted harmonic mean of the two
    secants, 0 where they differ in sign or one is 0); both end slopes 0.  ``y`` is (K, J)."""
    h = np.diff(x)[:, None]
    m = np.diff(y, axis=0) / h
    d = np.zeros_like(y, dtype=float)
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    same = (np.sign(m[1:]) == np.sign(m[:-1])) & (m[1:] != 0) & (m[:-1] != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(same, harmonic, 0.0)
    return d


def _pchip_at_rest(x, y, t) -> np.ndarray:
    """The cubic Hermite through keyframes (x, y) with :func:`_pchip_slopes`, at times ``t``: what
    scipy's ``CubicHermiteSpline(x, y, PchipInterpolator(x, y).derivative()(x))`` gives with the end
    slopes set to 0 (tests/test_gymnastics.py compares them), without importing scipy.interpolate."""
    d = _pchip_slopes(x, y)
    k = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
    h = (x[k + 1] - x[k])[:, None]
    u = ((t - x[k]) / (x[k + 1] - x[k]))[:, None]
    h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
    return h00 * y[k] + h10 * h * d[k] + h01 * y[k + 1] + h11 * h * d[k + 1]


def driving_joints(symbol: str, min_range_deg: float = 10.0) -> list[str]:
    """Joints whose choreographed angle moves by at least ``min_range_deg``."""
    m = targets(symbol, rate_hz=50.0)  # the choreography (about a millisecond)
    return [n for i, n in enumerate(m.joint_names) if np.ptp(m.q[:, i]) >= float(min_range_deg)]


def make_motion(symbol: str, *, rate_hz: float = RATE_HZ, noise_deg: float = NOISE_DEG, seed_offset: int = 0,
                jitter: int | None = None):
    """Perform one exercise in physics and record it.  Returns ``(Motion, SimResult)``.

    ``seed_offset`` shifts the sensor-noise seed (:data:`SEEDS`): another recording of the same
    performance, for checking that a result does not hang on one draw of the noise.  ``jitter``
    (a seed) performs it again as a person would: :func:`jittered_keyframes` with its defaults."""
    from .sim import perform

    tgt = targets(symbol, keyframes=None if jitter is None else jittered_keyframes(symbol, jitter))
    res = perform(tgt.t, tgt.q, record_hz=rate_hz, noise_deg=noise_deg, seed=SEEDS[symbol] + int(seed_offset))
    q = np.round(res.q, 3) + 0.0  # potentiometer readings, to a thousandth of a degree (no -0.0)
    t = np.round(res.t, 6)
    return Motion(symbol, t, q, clip=True), res


def make_all(out_dir=None, symbols=MOTIONS, *, seed_offset: int = 0) -> dict:
    """Regenerate ``data/motions/radio_gymnastics/{A..G}.csv`` (seeded: byte-identical).

    ``seed_offset`` shifts every noise seed (:func:`make_motion`)."""
    from pathlib import Path

    out = Path(out_dir) if out_dir is not None else data_dir() / "radio_gymnastics"
    report = {}
    for s in symbols:
        m, res = make_motion(s, seed_offset=seed_offset)
        m.save_csv(out / f"{s}.csv")
        report[s] = {"duration_s": m.duration, "frames": len(m), "upright": res.upright,
                     "min_height_m": float(res.torso_height.min()), "max_tilt_deg": float(res.tilt_deg.max()),
                     "tracking_error_deg": res.tracking_error_deg}
    return report


def load_gymnastics(directory=None) -> dict:
    """The seven instructed motions, ``{'A': Motion, …, 'G': Motion}``."""
    from pathlib import Path

    from .motion import load_motion

    d = Path(directory) if directory is not None else data_dir() / "radio_gymnastics"
    return {s: load_motion(d / f"{s}.csv", name=s) for s in MOTIONS}
