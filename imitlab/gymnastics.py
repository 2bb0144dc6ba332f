"""The seven instructed motions of the paper's Table I, after Radio Taiso No. 1 (ラジオ体操第一).

Each exercise is a keyframe table: at a count (one count per beat of the music, at
:data:`TEMPO_BPM`) the body takes a pose, and between keyframes the servo targets ease along a
cosine.  The simulated KHR-2HV performs the targets in MuJoCo physics (:func:`imitlab.sim.perform`)
and what its joint sensors read, at 50 Hz with potentiometer noise, is the instructed motion.

Poses are written with a few helpers that apply FACTS' signs, so the tables read as a choreographer
would write them:

* ``arms(pitch, roll, elbow)``: both arms, left-handed numbers (the right arm gets the mirrored
  signs).  pitch 0 = hanging, 90 = forward, 180 = straight up; roll 90 = sideways horizontal,
  180 = overhead through the side; elbow + bends the forearm outward/up.
* ``left_arm`` / ``right_arm``: one arm, still in left-handed numbers.
* ``squat(theta)``: knees bend with hip θ, knee −2θ, ankle −θ, feet flat, hips over the ankles.
* ``arch(phi)``: hips extend by φ: the torso leans back (the robot has no waist).
* ``sway(psi)``: both legs tilt sideways by ψ with the feet flat (ψ > 0: the body moves to its
  right); the lean of the whole body line, done with hip and ankle roll.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .joints import JOINT_NAMES, mirror_partner, mirror_sign
from .motion import Motion
from .paths import data_dir

__all__ = ["TEMPO_BPM", "EXERCISES", "Exercise", "targets", "driving_joints", "make_motion", "make_all",
           "load_gymnastics", "RATE_HZ", "NOISE_DEG", "SEEDS"]

#: Radio Taiso No. 1 is played at about 90–100 beats a minute; one count is one beat.
TEMPO_BPM = 96.0
#: Recording rate of the joint sensors.
RATE_HZ = 50.0
#: Potentiometer noise, standard deviation in degrees (peaks about ±0.3°).
NOISE_DEG = 0.1
#: Seed of each motion's sensor noise.
SEEDS = {k: i + 1 for i, k in enumerate("ABCDEFG")}


def _pose(**kw):
    out = {}
    for k, v in kw.items():
        out[k] = out.get(k, 0.0) + v
    return out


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


def sway(psi):
    return {"l_hip_roll": -psi, "r_hip_roll": -psi, "l_ankle_roll": psi, "r_ankle_roll": psi}


def combine(*parts):
    out = {}
    for p in parts:
        for k, v in p.items():
            out[k] = out.get(k, 0.0) + v
    return out


@dataclass(frozen=True)
class Exercise:
    """One instructed motion: its Table I symbol, names, and keyframes ``(count, pose)``."""

    symbol: str
    japanese: str
    english: str
    description: str
    keyframes: tuple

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


REST = {}

# A 背伸びの運動: arms swing forward and up overhead, stretch, lower sideways; 4 counts, 4 times.
_A = [(0.0, REST)] + _repeat([
    (1.0, arms(pitch=100)),
    (2.0, arms(pitch=180)),
    (2.5, arms(pitch=186)),
    (3.0, arms(pitch=90, roll=90)),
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

# C 腕を回す運動: big arm circles through the sides and overhead, a knee bounce on every count.
_C = [(0.0, REST)] + _repeat([
    (0.5, combine(arms(pitch=25, roll=60), squat(12))),
    (1.0, combine(arms(pitch=10, roll=175), squat(2))),
    (1.5, combine(arms(pitch=0, roll=95), squat(12))),
    (2.0, combine(arms(pitch=15, roll=5), squat(2))),
], 4, 2.0, start=0.0) + [(9.0, REST)]

# D 胸をそらす運動: arms swing sideways twice, then up and back with the chest arched, and down.
_D = [(0.0, REST)] + _repeat([
    (1.0, arms(pitch=0, roll=80)),
    (2.0, arms(pitch=20, roll=10)),
    (3.0, arms(pitch=0, roll=80)),
    (4.0, arms(pitch=20, roll=10)),
    (5.5, combine(arms(pitch=186, roll=20), arch(12))),
    (6.5, combine(arms(pitch=186, roll=20), arch(12))),
    (8.0, REST),
], 1, 8.0, start=0.0) + [(9.0, REST)]

# E 体を横にまげる運動 (right): the left arm swings up overhead while the body leans to the right;
# bounce twice, come back; 4 counts, twice.
_E = [(0.0, REST)] + _repeat([
    (1.0, combine(left_arm(roll=150), sway(6))),
    (2.0, combine(left_arm(roll=176, elbow=10), sway(10))),
    (2.5, combine(left_arm(roll=160), sway(6))),
    (3.0, combine(left_arm(roll=176, elbow=10), sway(10))),
    (4.0, REST),
], 2, 4.0, start=0.0) + [(9.0, REST)]


def _mirror_pose(pose):
    return {mirror_partner(k): mirror_sign(k) * v for k, v in pose.items()}


# F: the same to the left, the mirror image of E.
_F = [(c, _mirror_pose(p)) for c, p in _E]

# G 腕を上下にのばす運動: hands to the shoulders, arms up overhead, back to the shoulders, down.
_G = [(0.0, REST)] + _repeat([
    (1.0, arms(roll=90, elbow=90)),
    (2.0, arms(roll=178)),
    (3.0, arms(roll=90, elbow=90)),
    (4.0, REST),
], 2, 4.0, start=0.0) + [(9.0, REST)]

EXERCISES = {
    "A": Exercise("A", "背伸びの運動", "overstretch oneself",
                  "arms swing from the front up overhead, stretch, and lower sideways (4 counts, twice)", tuple(_A)),
    "B": Exercise("B", "腕と脚の運動", "flexural elongation of legs and arms",
                  "arms cross in front while the knees bend, swing out to the sides while they stretch "
                  "(2 counts, 4 times)", tuple(_B)),
    "C": Exercise("C", "腕を回す運動", "swing one's arms",
                  "big arm circles through the sides and overhead with a knee bounce (2 counts, 4 times)", tuple(_C)),
    "D": Exercise("D", "胸をそらす運動", "arch one's back",
                  "arms swing sideways twice, then up and back with the body arched by the hips "
                  "(8 counts)", tuple(_D)),
    "E": Exercise("E", "体を横にまげる運動 (右)", "lean to the right",
                  "left arm overhead, the body leans right with hip and ankle roll, two bounces "
                  "(4 counts, twice)", tuple(_E)),
    "F": Exercise("F", "体を横にまげる運動 (左)", "lean to the left",
                  "the mirror image of E: right arm overhead, leaning left (4 counts, twice)", tuple(_F)),
    "G": Exercise("G", "腕を上下にのばす運動", "extend one's arms above and below",
                  "hands to the shoulders, arms up overhead, back to the shoulders, arms down "
                  "(4 counts, twice)", tuple(_G)),
}


def targets(symbol: str, rate_hz: float = 200.0, tempo_bpm: float = TEMPO_BPM) -> Motion:
    """The choreographed servo targets of one exercise (cosine easing between keyframes)."""
    ex = EXERCISES[symbol]
    beat = 60.0 / tempo_bpm
    key_t = np.array([c * beat for c, _ in ex.keyframes])
    key_q = np.array([[pose.get(n, 0.0) for n in JOINT_NAMES] for _, pose in ex.keyframes])
    t = np.arange(int(np.floor(key_t[-1] * rate_hz + 1e-9)) + 1) / rate_hz
    seg = np.clip(np.searchsorted(key_t, t, side="right") - 1, 0, len(key_t) - 2)
    u = (t - key_t[seg]) / (key_t[seg + 1] - key_t[seg])
    w = (0.5 - 0.5 * np.cos(np.pi * np.clip(u, 0, 1)))[:, None]
    q = key_q[seg] * (1 - w) + key_q[seg + 1] * w
    return Motion(f"{symbol}_targets", t, q)


def driving_joints(symbol: str, min_range_deg: float = 10.0) -> list[str]:
    """Joints whose choreographed angle moves by at least ``min_range_deg``."""
    m = targets(symbol, rate_hz=50.0)
    return [n for i, n in enumerate(m.joint_names) if np.ptp(m.q[:, i]) >= min_range_deg]


def make_motion(symbol: str, *, rate_hz: float = RATE_HZ, noise_deg: float = NOISE_DEG):
    """Perform one exercise in physics and record it.  Returns ``(Motion, SimResult)``."""
    from .sim import perform

    tgt = targets(symbol)
    res = perform(tgt.t, tgt.q, record_hz=rate_hz, noise_deg=noise_deg, seed=SEEDS[symbol])
    q = np.round(res.q, 3) + 0.0  # potentiometer readings, to a thousandth of a degree (no -0.0)
    t = np.round(res.t, 6)
    return Motion(symbol, t, q, clip=True), res


def make_all(out_dir=None, symbols="ABCDEFG") -> dict:
    """Regenerate ``data/motions/radio_gymnastics/{A..G}.csv`` (seeded: byte-identical)."""
    from pathlib import Path

    out = Path(out_dir) if out_dir is not None else data_dir() / "radio_gymnastics"
    report = {}
    for s in symbols:
        m, res = make_motion(s)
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
    return {s: load_motion(d / f"{s}.csv", name=s) for s in "ABCDEFG"}
