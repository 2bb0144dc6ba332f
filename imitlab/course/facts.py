"""The facts the notebooks' prose quotes, each worked out from the library where it lives.

A :class:`Fact` is a phrase of a notebook's prose that holds a number (``"recorded at 50 Hz"``),
written here as the library gives it: its ``phrase()`` builds the text from the constant, the model
or the data.  A test finds every phrase in its notebook, and every number with a unit in the prose
inside a phrase of this table, so a number that drifts from the library (a default changed, a
model measured anew) or that no one checks fails.  A :class:`Definition` is a number the prose uses
as mathematics or as an instruction (a right angle, a T-pose's 90°), not as a fact about imitlab.

Numbers of results (Table II's costs, errors) are not quoted in prose: cells print them.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

__all__ = ["Fact", "Definition", "FACTS", "DEFINITIONS"]


@dataclass(frozen=True)
class Fact:
    """``phrase()`` is the text of notebook ``notebook`` (its two digits) as the library says it;
    ``shared`` facts need the full data in ../shared."""

    notebook: str
    phrase: Callable[[], str]
    source: str
    shared: bool = False


@dataclass(frozen=True)
class Definition:
    """A number of notebook ``notebook``'s prose that is mathematics or an instruction, with why."""

    notebook: str
    phrase: str
    why: str


def _g(x, digits: int = 4) -> str:
    return f"{float(x):.{digits}g}"


@cache
def _motions():
    from ..gymnastics import load_gymnastics
    return load_gymnastics()


@cache
def _exercises():
    from ..human import load_exercises
    return load_exercises()


def _limits(joint):
    from ..joints import JOINT_LIMITS_DEG
    return JOINT_LIMITS_DEG[joint]


def _fk(pose):
    from ..robot import forward_kinematics, pose_vector
    fk = forward_kinematics(pose_vector(pose))
    return lambda body: fk[body][0]


def _length(a, b, pose=None) -> float:
    import numpy as np
    at = _fk(pose or {})
    return float(np.linalg.norm(at(b) - at(a)))


def _arm_up() -> str:
    at = _fk({"l_shoulder_pitch": 180})
    return (f"{_g(at('l_shoulder')[2] - at('torso')[2])} + {_g(_length('l_upper_arm', 'l_forearm'))} + "
            f"{_g(_length('l_forearm', 'l_hand_tip'))} m")


def _height_cm() -> str:
    at = _fk({})
    return f"about {round(100 * (at('head_top')[2] - at('l_sole')[2])):d} cm tall"


def _rate() -> float:
    rates = {round(m.rate_hz, 6) for m in _motions().values()}
    assert len(rates) == 1, rates
    return rates.pop()


def _duration(name="A") -> float:
    return _motions()[name].duration


def _obs_frames() -> int:
    from ..config import OBS_RATE_HZ
    return round(_duration() * OBS_RATE_HZ)


def _default(fn, name):
    return inspect.signature(fn).parameters[name].default


def _config(name):
    from ..config import ImitatorConfig
    return getattr(ImitatorConfig(), name)


def _servo() -> str:
    from ..joints import SERVO_MAX_SPEED_DEG_S
    return f"{math.radians(SERVO_MAX_SPEED_DEG_S):.2f} rad/s = {SERVO_MAX_SPEED_DEG_S:.1f} °/s"


def _min_duration() -> str:
    from ..retarget import MIN_DURATION_S
    return f"{MIN_DURATION_S:g} s"


def _period(prefix) -> float:
    _, infos, _, _ = _exercises()
    ps = [i["period_s"] for n, i in infos.items() if n.startswith(prefix)]
    return sum(ps) / len(ps)


def _period_span(prefixes) -> str:
    _, infos, _, _ = _exercises()
    ps = [i["period_s"] for n, i in infos.items() if n.startswith(prefixes)]
    return f"{math.floor(min(ps)):d}–{math.ceil(max(ps)):d} s"


def _full_trials():
    from .nb10 import full_trials
    d = full_trials()
    if d is None:
        raise FileNotFoundError("../shared/mocap/cmu")
    return d


@cache
def _readers():
    import numpy as np

    from ..io.mocap import read_amc, read_bvh
    from .nb10 import reader_disagreement
    d = _full_trials()
    amc = read_amc(d / "13_29.amc", d / "02_template.asf")
    right = reader_disagreement(amc, read_bvh(d / "13_29.bvh")).max()
    wrong = reader_disagreement(amc, read_bvh(d / "13_29.bvh", euler="extrinsic"))
    return float(right), float(np.sqrt(np.mean(wrong ** 2))), amc.rate_hz


def _excerpt_rate() -> float:
    from ..io.cmu_excerpt import read_segment, segment_files
    return read_segment(segment_files()[0])[0].rate_hz


def _paper(name):
    from .. import paper
    return getattr(paper, name)


def _upright(name):
    from .. import sim
    return getattr(sim, name)


def _rcb(name):
    from ..io.rcb import format as fmt
    from ..io.rcb import planner
    return {"V_MAX": fmt.V_MAX, "tol": _default(planner.plan_rcb, "tol_deg")}[name]


def _shoulder_range() -> str:
    lo, hi = _limits("l_shoulder_pitch")
    return f"a range of about {hi - lo:.0f}°, that is a step of about {(hi - lo) / (_config('n_levels') - 1):.0f}°"


def _skeleton_height() -> str:
    from ..viz.skeleton import skeleton_frames
    return f"{_default(skeleton_frames, 'height'):g} m"


def _obs_rate() -> str:
    from ..config import OBS_RATE_HZ
    return f"{OBS_RATE_HZ:g} Hz"


FACTS = (
    Fact("00", lambda: f"within {_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("01", _height_cm, "the model: head top above the soles at the zero pose"),
    Fact("01", lambda: f"stops at +{_limits('r_shoulder_roll')[1]:g}°", "joints.JOINT_LIMITS_DEG"),
    Fact("01", lambda: f"stops at {_limits('l_shoulder_roll')[0]:g}°".replace("-", "−"), "joints.JOINT_LIMITS_DEG"),
    Fact("01", _arm_up, "the model: shoulder offset, upper arm and forearm lengths (forward kinematics)"),
    Fact("02", lambda: f"at {_rate():g} Hz", "the recorded motions' rate"),
    Fact("02", lambda: f"at least {_driving():g}° (", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda: f"move ≥ {_driving():g}°", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda: f"at least {_driving():g}°; only", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda: f"within {_rcb('tol'):g}° of the fastest", "io.rcb.plan_rcb's tol_deg"),
    Fact("02", lambda: f"({_rcb('V_MAX'):.0f} °/s)", "io.rcb.format.V_MAX"),
    Fact("03", _shoulder_range, "l_shoulder_pitch's limits and the default N_q"),
    Fact("04", lambda: f"T = {_obs_frames()} frames", "A's duration at config.OBS_RATE_HZ"),
    Fact("04", lambda: f"A has\n{len(_motions()['A'])} frames", "A's frames"),
    Fact("04", lambda: f"recorded at {_rate():g} Hz", "the recorded motions' rate"),
    Fact("04", lambda: f"observe each joint at {_obs_rate()}", "config.OBS_RATE_HZ"),
    Fact("04", lambda: f"a {_duration():.1f} s motion", "A's duration"),
    Fact("04", lambda: f"why {_obs_rate()}); at {_rate():g} Hz", "config.OBS_RATE_HZ, the motions' rate"),
    Fact("07", lambda: f"motions' {_rate():g} Hz, or the HMMs' {_obs_rate()}", "the rates"),
    Fact("07", lambda: f"paper's {_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("07", lambda: f"last {_duration():.2f} s", "Motion.duration of A–G"),
    Fact("08", lambda: f"within\n{_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("08", lambda: f"move at least {_driving():g}°", "experiments.DRIVING_MIN_DEG"),
    Fact("08", lambda: f"up to {_paper('FIG7_MAX_LEARNED_DEG'):g}°", "paper.FIG7_MAX_LEARNED_DEG"),
    Fact("08", lambda: f"above {_upright('UPRIGHT_MIN_HEIGHT'):g} m", "sim.UPRIGHT_MIN_HEIGHT"),
    Fact("08", lambda: f"less than {_upright('UPRIGHT_MAX_TILT_DEG'):g}°", "sim.UPRIGHT_MAX_TILT_DEG"),
    Fact("08", lambda: f"dashed {_paper('FIG7_MAX_MODIFIED_DEG'):g}° line", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("08", lambda: f"above {_upright('UPRIGHT_MAX_TILT_DEG'):g}°", "sim.UPRIGHT_MAX_TILT_DEG"),
    Fact("10", lambda: f"filmed\nat {_readers()[2]:g} Hz", "the full trials' rate", shared=True),
    Fact("10", lambda: f"by {_readers()[1]:.1f}° RMS", "reader_disagreement, extrinsic BVH", shared=True),
    Fact("10", lambda: f"agree to {10 ** math.ceil(math.log10(_readers()[0])):g}°", "reader_disagreement",
         shared=True),
    Fact("10", lambda: f"about {10 ** math.ceil(math.log10(_readers()[0])):g}°", "reader_disagreement", shared=True),
    Fact("10", lambda: f"cut-off {_retarget('cutoff_hz'):g} Hz", "retarget's cutoff_hz"),
    Fact("10", lambda: f"resampled to {_retarget('rate_hz'):g} Hz", "retarget's rate_hz"),
    Fact("10", _servo, "joints.SERVO_MAX_SPEED_DEG_S (the model's servo_max_velocity)"),
    Fact("10", lambda: f"the servo's {_servo().split('= ')[1]}", "joints.SERVO_MAX_SPEED_DEG_S"),
    Fact("10", lambda: f"N = {_config('n_states')} observed frames at {_obs_rate()}, so a motion must last ≥ "
                       f"{_min_duration()}", "config: N and the observation rate; retarget.MIN_DURATION_S"),
    Fact("10", lambda: f"(shorter than {_min_duration()})", "retarget.MIN_DURATION_S"),
    Fact("10", lambda: f"jumping jacks ≈ {_period('JumpJack'):.1f} s, jog ≈ {_period('Jog'):.1f} s, knee raises "
                       f"and squats {_period_span(('KneeRaise', 'Squat'))}", "the exercises' periods (find_period)"),
    Fact("10", lambda: f"the robot's {_limits('r_knee')[1]:g}°", "joints.JOINT_LIMITS_DEG, the knees"),
    Fact("10", lambda: f"the robot's {_skeleton_height()}", "viz.skeleton.skeleton_frames' height"),
    Fact("10", lambda: f"{_readers()[2]:g} Hz for the full CMU trials, {_excerpt_rate():g} Hz for",
         "the trials' rate and the excerpt's", shared=True),
    Fact("10", lambda: f"phase of the {_obs_rate()}", "config.OBS_RATE_HZ"),
    Fact("10", lambda: f"blurred by {_config('emission_blur_deg'):g}°", "ImitatorConfig.emission_blur_deg"),
    Fact("10", lambda: f"{_mass():.1f} kg", "the model's mass"),
    Fact("10", lambda: f"thigh ({1000 * _length('l_thigh', 'l_shank'):.0f} mm) and shank "
                       f"({1000 * _length('l_shank', 'l_ankle'):.1f} mm)", "the model's legs"),
    Fact("10", lambda: f"period, ≥ {_min_duration()}", "retarget.MIN_DURATION_S"),
    Fact("11", lambda: f"longer than {_video('MAX_GAP_S'):g} s", "io.video.MAX_GAP_S"),
    Fact("11", lambda: f"low-passed at {_video('LANDMARK_CUTOFF_HZ'):g} Hz", "io.video.LANDMARK_CUTOFF_HZ"),
)


def _video(name):
    """A constant of the video reader, read from its source (importing it needs the video extra)."""
    import ast
    from pathlib import Path

    tree = ast.parse((Path(__file__).resolve().parents[1] / "io" / "video.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == name for t in node.targets):
            return float(ast.literal_eval(node.value))
    raise KeyError(name)


def _retarget(name):
    from ..retarget import retarget
    return _default(retarget, name)


def _driving() -> float:
    from ..experiments import DRIVING_MIN_DEG
    return DRIVING_MIN_DEG


def _mass() -> float:
    from ..robot import load_model
    return float(load_model().body_mass.sum())


DEFINITIONS = (
    Definition("01", "(towards +90°)", "the exercise's T-pose: an arm straight out sideways"),
    Definition("01", "(towards −90°)", "the same on the mirrored side"),
    Definition("01", "straight up (180°)", "a half turn of the shoulder"),
    Definition("07", "near 0°", "what eq. 13 read literally gives"),
    Definition("07", "towards 0°", "the same"),
    Definition("10", "(b₁ + 180°, 180° − b₂)", "the shoulder's second solution: a half turn"),
    Definition("10", "— 0° for", "a straight leg"),
)
