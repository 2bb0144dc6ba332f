"""The facts the notebooks' prose quotes, each worked out from the library where it lives.

A :class:`Fact` is a phrase of a notebook's prose that holds a number (``"recorded at 50 Hz"``),
written here as the library gives it: its ``phrase()`` builds the text from the constant, the model
or the data.  A test finds every phrase in its notebook, and every number with a unit in the prose
inside a phrase of this table, so a number that drifts from the library (a default changed, a
model measured anew) or that no one checks fails.  A :class:`Definition` is a number the prose uses
as mathematics or as an instruction (a right angle, a T-pose's 90°), not as a fact about imitlab.

Numbers of results (Table II's costs, errors) are not quoted in prose: cells print them.

The data a phrase reads (the motions, the exercises, the full trials) comes through a
:class:`Sources` that the caller makes and owns: it loads each once and forgets them on ``clear()``.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Fact", "Definition", "Sources", "FACTS", "DEFINITIONS"]


@dataclass(frozen=True)
class Fact:
    """``phrase(sources)`` is the text of notebook ``notebook`` (its two digits) as the library says
    it, reading data through ``sources`` (a :class:`Sources`); ``shared`` facts need the full data in
    ../shared."""

    notebook: str
    phrase: Callable[[Sources], str]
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


class Sources:
    """The data the phrases read, each loaded on first use and kept until :meth:`clear`: whoever
    checks the facts makes one and passes it to every ``phrase``."""

    def __init__(self):
        self._loaded: dict[str, object] = {}

    def _get(self, name: str, load: Callable):
        if name not in self._loaded:
            self._loaded[name] = load()
        return self._loaded[name]

    def motions(self) -> dict:
        """The seven instructed motions A–G (:func:`imitlab.gymnastics.load_gymnastics`)."""
        from ..gymnastics import load_gymnastics
        return self._get("motions", load_gymnastics)

    def exercises(self) -> tuple:
        """The CMU exercises as :func:`imitlab.human.load_exercises` gives them."""
        from ..human import load_exercises
        return self._get("exercises", load_exercises)

    def model(self):
        """The robot's MuJoCo model, without the scene (:func:`imitlab.robot.load_model`)."""
        from ..robot import load_model
        return self._get("model", lambda: load_model(scene=False))

    def readers(self) -> tuple:
        """What the two readers of trial 13_29 say (needs ../shared): see :func:`_readers`."""
        return self._get("readers", _readers)

    def clear(self) -> None:
        """Forget what was loaded (the next phrase reads the data again)."""
        self._loaded.clear()


def _limits(joint):
    from ..joints import JOINT_LIMITS_DEG
    return JOINT_LIMITS_DEG[joint]


def _fk(src, pose):
    from ..robot import forward_kinematics, pose_vector
    fk = forward_kinematics(pose_vector(pose), src.model())
    return lambda body: fk[body][0]


def _length(src, a, b, pose=None) -> float:
    import numpy as np
    at = _fk(src, pose or {})
    return float(np.linalg.norm(at(b) - at(a)))


def _arm_up(src) -> str:
    at = _fk(src, {"l_shoulder_pitch": 180})
    return (f"{_g(at('l_shoulder')[2] - at('torso')[2])} + {_g(_length(src, 'l_upper_arm', 'l_forearm'))} + "
            f"{_g(_length(src, 'l_forearm', 'l_hand_tip'))} m")


def _height_cm(src) -> str:
    at = _fk(src, {})
    return f"about {round(100 * (at('head_top')[2] - at('l_sole')[2])):d} cm tall"


def _rate(src) -> float:
    rates = {round(m.rate_hz, 6) for m in src.motions().values()}
    assert len(rates) == 1, rates
    return rates.pop()


def _duration(src, name="A") -> float:
    return src.motions()[name].duration


def _obs_frames(src) -> int:
    from ..config import OBS_RATE_HZ
    return round(_duration(src) * OBS_RATE_HZ)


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


def _periods(src, prefixes) -> list[float]:
    """The periods (s) of the exercises whose names start with ``prefixes`` (a str or a tuple of them)."""
    _, infos, _, _ = src.exercises()
    return [i["period_s"] for n, i in infos.items() if n.startswith(prefixes)]


def _period(src, prefix) -> float:
    ps = _periods(src, prefix)
    return sum(ps) / len(ps)


def _period_span(src, prefixes) -> str:
    ps = _periods(src, prefixes)
    return f"{math.floor(min(ps)):d}–{math.ceil(max(ps)):d} s"


def _full_trials():
    from .nb10 import full_trials
    d = full_trials()
    if d is None:
        raise FileNotFoundError("../shared/mocap/cmu")
    return d


def _readers():
    """(the largest disagreement of the AMC and the BVH reader on trial 13_29, the RMS one when the
    BVH is read with extrinsic Euler angles, the trials' rate)."""
    import numpy as np

    from ..io.mocap import read_amc, read_bvh
    from .nb10 import reader_disagreement
    d = _full_trials()
    amc = read_amc(d / "13_29.amc", d / "02_template.asf")
    right = reader_disagreement(amc, read_bvh(d / "13_29.bvh")).max()
    wrong = reader_disagreement(amc, read_bvh(d / "13_29.bvh", euler="extrinsic"))
    return float(right), float(np.sqrt(np.mean(wrong ** 2))), amc.rate_hz


def _agreement(src) -> float:
    """The power of ten the two readers agree within on trial 13_29, in degrees."""
    return 10 ** math.ceil(math.log10(src.readers()[0]))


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
    Fact("00", lambda src: f"within {_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("01", _height_cm, "the model: head top above the soles at the zero pose"),
    Fact("01", lambda src: f"stops at +{_limits('r_shoulder_roll')[1]:g}°", "joints.JOINT_LIMITS_DEG"),
    Fact("01", lambda src: f"stops at {_limits('l_shoulder_roll')[0]:g}°".replace("-", "−"), "joints.JOINT_LIMITS_DEG"),
    Fact("01", _arm_up, "the model: shoulder offset, upper arm and forearm lengths (forward kinematics)"),
    Fact("02", lambda src: f"at {_rate(src):g} Hz", "the recorded motions' rate"),
    Fact("02", lambda src: f"at least {_driving():g}° (", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda src: f"move ≥ {_driving():g}°", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda src: f"at least {_driving():g}°; only", "experiments.DRIVING_MIN_DEG"),
    Fact("02", lambda src: f"within {_rcb('tol'):g}° of the fastest", "io.rcb.plan_rcb's tol_deg"),
    Fact("02", lambda src: f"({_rcb('V_MAX'):.0f} °/s)", "io.rcb.format.V_MAX"),
    Fact("03", lambda src: _shoulder_range(), "l_shoulder_pitch's limits and the default N_q"),
    Fact("04", lambda src: f"T = {_obs_frames(src)} frames", "A's duration at config.OBS_RATE_HZ"),
    Fact("04", lambda src: f"A has\n{len(src.motions()['A'])} frames", "A's frames"),
    Fact("04", lambda src: f"recorded at {_rate(src):g} Hz", "the recorded motions' rate"),
    Fact("04", lambda src: f"observe each joint at {_obs_rate()}", "config.OBS_RATE_HZ"),
    Fact("04", lambda src: f"a {_duration(src):.1f} s motion", "A's duration"),
    Fact("04", lambda src: f"why {_obs_rate()}); at {_rate(src):g} Hz", "config.OBS_RATE_HZ, the motions' rate"),
    Fact("07", lambda src: f"motions' {_rate(src):g} Hz, or the HMMs' {_obs_rate()}", "the rates"),
    Fact("07", lambda src: f"paper's {_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("07", lambda src: f"last {_duration(src):.2f} s", "Motion.duration of A–G"),
    Fact("08", lambda src: f"within\n{_paper('FIG7_MAX_MODIFIED_DEG'):g}°", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("08", lambda src: f"move at least {_driving():g}°", "experiments.DRIVING_MIN_DEG"),
    Fact("08", lambda src: f"up to {_paper('FIG7_MAX_LEARNED_DEG'):g}°", "paper.FIG7_MAX_LEARNED_DEG"),
    Fact("08", lambda src: f"above {_upright('UPRIGHT_MIN_HEIGHT'):g} m", "sim.UPRIGHT_MIN_HEIGHT"),
    Fact("08", lambda src: f"less than {_upright('UPRIGHT_MAX_TILT_DEG'):g}°", "sim.UPRIGHT_MAX_TILT_DEG"),
    Fact("08", lambda src: f"dashed {_paper('FIG7_MAX_MODIFIED_DEG'):g}° line", "paper.FIG7_MAX_MODIFIED_DEG"),
    Fact("08", lambda src: f"above {_upright('UPRIGHT_MAX_TILT_DEG'):g}°", "sim.UPRIGHT_MAX_TILT_DEG"),
    Fact("10", lambda src: f"filmed\nat {src.readers()[2]:g} Hz", "the full trials' rate", shared=True),
    Fact("10", lambda src: f"by {src.readers()[1]:.1f}° RMS", "reader_disagreement, extrinsic BVH", shared=True),
    Fact("10", lambda src: f"agree to {_agreement(src):g}°", "reader_disagreement", shared=True),
    Fact("10", lambda src: f"about {_agreement(src):g}°", "reader_disagreement", shared=True),
    Fact("10", lambda src: f"cut-off {_retarget('cutoff_hz'):g} Hz", "retarget's cutoff_hz"),
    Fact("10", lambda src: f"resampled to {_retarget('rate_hz'):g} Hz", "retarget's rate_hz"),
    Fact("10", lambda src: _servo(), "joints.SERVO_MAX_SPEED_DEG_S (the model's servo_max_velocity)"),
    Fact("10", lambda src: f"the servo's {_servo().split('= ')[1]}", "joints.SERVO_MAX_SPEED_DEG_S"),
    Fact("10", lambda src: f"N = {_config('n_states')} observed frames at {_obs_rate()}, so a motion must last ≥ "
                           f"{_min_duration()}", "config: N and the observation rate; retarget.MIN_DURATION_S"),
    Fact("10", lambda src: f"(shorter than {_min_duration()})", "retarget.MIN_DURATION_S"),
    Fact("10", lambda src: f"jumping jacks ≈ {_period(src, 'JumpJack'):.1f} s, jog ≈ {_period(src, 'Jog'):.1f} s, "
                           f"knee raises and squats {_period_span(src, ('KneeRaise', 'Squat'))}",
         "the exercises' periods (find_period)"),
    Fact("10", lambda src: f"the robot's {_limits('r_knee')[1]:g}°", "joints.JOINT_LIMITS_DEG, the knees"),
    Fact("10", lambda src: f"the robot's {_skeleton_height()}", "viz.skeleton.skeleton_frames' height"),
    Fact("10", lambda src: f"{src.readers()[2]:g} Hz for the full CMU trials, {_excerpt_rate():g} Hz for",
         "the trials' rate and the excerpt's", shared=True),
    Fact("10", lambda src: f"phase of the {_obs_rate()}", "config.OBS_RATE_HZ"),
    Fact("10", lambda src: f"blurred by {_config('emission_blur_deg'):g}°", "ImitatorConfig.emission_blur_deg"),
    Fact("10", lambda src: f"{_mass(src):.1f} kg", "the model's mass"),
    Fact("10", lambda src: f"thigh ({1000 * _length(src, 'l_thigh', 'l_shank'):.0f} mm) and shank "
                           f"({1000 * _length(src, 'l_shank', 'l_ankle'):.1f} mm)", "the model's legs"),
    Fact("10", lambda src: f"period, ≥ {_min_duration()}", "retarget.MIN_DURATION_S"),
    Fact("11", lambda src: f"longer than {_video('MAX_GAP_S'):g} s", "io.video.MAX_GAP_S"),
    Fact("11", lambda src: f"low-passed at {_video('LANDMARK_CUTOFF_HZ'):g} Hz", "io.video.LANDMARK_CUTOFF_HZ"),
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


def _mass(src) -> float:
    return float(src.model().body_mass.sum())


DEFINITIONS = (
    Definition("01", "(towards +90°)", "the exercise's T-pose: an arm straight out sideways"),
    Definition("01", "(towards −90°)", "the same on the mirrored side"),
    Definition("01", "straight up (180°)", "a half turn of the shoulder"),
    Definition("07", "near 0°", "what eq. 13 read literally gives"),
    Definition("07", "towards 0°", "the same"),
    Definition("10", "(b₁ + 180°, 180° − b₂)", "the shoulder's second solution: a half turn"),
    Definition("10", "— 0° for", "a straight leg"),
)
