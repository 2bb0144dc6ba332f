"""The learner as the instructor: a short video of a person exercising, imitated by the KHR-2HV on top of
what it learned from the CMU excerpt (beyond the paper).

:mod:`imitlab.human` puts a person from the CMU database in the instructor's place.  Here the person
is whoever filmed themselves: the video becomes a 3D skeleton on the CPU (:func:`imitlab.io.video.read_pose`,
MediaPipe Pose), the skeleton a clip of the same roles as the BVH and ASF readers give
(:func:`imitlab.io.positions.clip_from_positions`), and from there the path is the mocap path's:

1. :func:`imitlab.retarget.retarget` (the person's limb directions onto the 17 joints; the landmarks
   are low-passed first, :data:`imitlab.io.video.LANDMARK_CUTOFF_HZ`) and
   :func:`imitlab.retarget.rhythmic_motion` (whole cycles, the period by autocorrelation);
2. the balance step (:func:`imitlab.balance.balance_and_perform`), performed in MuJoCo: does it stand?
3. the imitator, after it has learned the CMU excerpt's exercises (:data:`KNOWLEDGE`, balanced the
   same way): each joint familiar and modified from a known exercise, or learned;
4. the imitative motion balanced and performed.

:func:`following` says whether the balanced robot follows the person: hands and feet within
:data:`FOLLOW_HAND_DEG` and :data:`FOLLOW_FOOT_DEG` of the person's (as chords of the robot's limbs), the
torso within :data:`FOLLOW_TILT_DEG`; the share of frames at a joint limit is reported.  (The mocap
path's verdict, when it has one, should be this one: one rule for every instructor.)
"""

from __future__ import annotations

import math
import time

import numpy as np

from .joints import JOINT_NAMES
from .motion import Motion

__all__ = ["KNOWLEDGE", "VIDEO_CUTOFF_HZ", "FOLLOW_HAND_DEG", "FOLLOW_FOOT_DEG", "FOLLOW_TILT_DEG",
           "limit_speed",
           "VideoMotion", "video_motion", "knowledge_base", "imitate_video", "following"]

#: The CMU excerpt's exercises the robot learns before it watches the video (:mod:`imitlab.human`):
#: subject 13's and subject 14's jumping jacks, knee raises, squats and jog.
KNOWLEDGE = ("JumpJack_13_29", "KneeRaise_13_29", "Squat_13_29", "Jog_13_30",
             "JumpJack_14_14", "KneeRaise_14_14", "Squat_14_14", "Jog_14_14")
#: The joint angles' low-pass for a video (Hz): the landmarks are already filtered at 3 Hz; this is the
#: retargeting's own filter (8 Hz for motion capture), kept below half of a 15 fps video's rate.
VIDEO_CUTOFF_HZ = 6.0
#: Following: the robot's hand vector (wrist − shoulder) within the chord of this angle of its arm's
#: length from the person's, scaled (99 mm on the KHR-2HV), and its foot vector (ankle − hip) within the
#: chord of :data:`FOLLOW_FOOT_DEG` of its leg's (61 mm): a limb pointing that far off does not follow.
FOLLOW_HAND_DEG = 45.0
FOLLOW_FOOT_DEG = 30.0
#: Following: the torso's largest tilt from upright in physics (deg).
FOLLOW_TILT_DEG = 30.0


class VideoMotion:
    """A video turned into a motion: the pose, its clip, the retargeting, the rhythmic cut and the
    person's hands and feet at each of the cut's frames (for the balance step)."""

    def __init__(self, pose, clip, retargeted, motion, info, person):
        self.pose, self.clip, self.retargeted = pose, clip, retargeted
        self.motion, self.info, self.person = motion, info, person

    @property
    def clip_frames(self) -> np.ndarray:
        """The clip's frame (= the pose's frame) shown at each frame of the cut motion."""
        k = np.round(np.asarray(self.person.t_clip) * self.clip.rate_hz).astype(int)
        return np.clip(k, 0, self.clip.n_frames - 1)


def limit_speed(q, rate_hz: float, *, periodic: bool = True) -> tuple[np.ndarray, dict]:
    """Joint angles no faster than the servo (:func:`imitlab.joints.servo_max_speed_deg_s`): each frame
    moves at most that far from the one before (around the loop, twice, when ``periodic``).  A joint
    within the speed is unchanged.  Returns the angles and joint → frames slowed."""
    from .joints import servo_max_speed_deg_s

    step = servo_max_speed_deg_s() / rate_hz * (1.0 - 1e-9)  # strictly within: the report's check is q' > limit
    x = np.array(q, dtype=float)
    slowed = np.zeros(x.shape, bool)
    for _ in range(2 if periodic else 1):
        for k in range(0 if periodic else 1, len(x)):
            prev = x[k - 1]
            y = np.clip(x[k], prev - step, prev + step)
            slowed[k] |= y != x[k]
            x[k] = y
    return x, {j: int(n) for j, n in zip(JOINT_NAMES, slowed.sum(axis=0), strict=True) if n}


def video_motion(path, *, segment=None, progress=None, thumbnails=None, name=None) -> VideoMotion:
    """A video file → its rhythmic motion on the robot (steps 1 of the module's docstring).

    Raises
    ------
    imitlab.io.video.VideoError
        The file, or what it shows (no person, two people, one who leaves the frame).
    imitlab.errors.RetargetError
        Too short, or no period.
    """
    from .balance import person_from_clip, rhythmic_clip_times
    from .io.video import read_pose
    from .retarget import retarget, rhythmic_motion

    pose = read_pose(path, segment=segment, progress=progress, thumbnails=thumbnails, name=name)
    clip = pose.clip()
    ret = retarget(clip, axes=np.eye(3), cutoff_hz=min(VIDEO_CUTOFF_HZ, 0.4 * clip.rate_hz))
    motion, info = rhythmic_motion(ret, 0.0, clip.duration, name=pose.name)
    q, info["slowed"] = limit_speed(motion.q, motion.rate_hz)
    motion = Motion(motion.name, motion.t, q, JOINT_NAMES)
    person = person_from_clip(clip, rhythmic_clip_times(info, len(motion)))  # (the frame: found from the points)
    return VideoMotion(pose, clip, ret, motion, info, person)


def knowledge_base(names=KNOWLEDGE, **params):
    """The imitator after learning the CMU excerpt's exercises (the excerpt that ships, with or without
    ``../shared``), each balanced and performed as :func:`imitlab.human.cross_person` does:
    ``(imitator, results)``."""
    from .balance import balance_and_perform
    from .human import load_excerpt
    from .imitator import Imitator

    motions, infos, _, _ = load_excerpt()
    names = [n for n in names if n in motions]
    runs = balance_and_perform([(motions[n].t, motions[n].q, infos[n]["person"]) for n in names])
    im = Imitator(**params)
    results = [im.imitate(Motion(n, motions[n].t, b.q, JOINT_NAMES), n) for n, (b, _) in zip(names, runs, strict=True)]
    return im, results


def following(metrics: dict, robot=None) -> dict:
    """Whether the balanced robot follows the person: ``{"follows", "worst", "hands_mm", "feet_mm",
    "bounds_mm", "max_tilt_deg", "at_limit_share", "why"}`` from :func:`imitlab.balance.metrics`."""
    from .balance import Robot

    rob = robot or Robot()
    ee = metrics["end_effector_error_mm"]

    def chord(length, deg):
        return 2000 * length * math.sin(math.radians(deg) / 2)

    bounds = {f"{s}_hand": chord(rob.arm_len[s], FOLLOW_HAND_DEG) for s in "lr"}
    bounds.update({f"{s}_foot": chord(rob.leg_len[s], FOLLOW_FOOT_DEG) for s in "lr"})
    share = {k: ee[k] / bounds[k] for k in bounds}
    worst = max(share, key=share.get)
    why = [f"{k} {ee[k]:.0f} mm off (bound {bounds[k]:.0f} mm)" for k in bounds if ee[k] > bounds[k]]
    if metrics["max_tilt_deg"] > FOLLOW_TILT_DEG:
        why.append(f"the torso tilts {metrics['max_tilt_deg']:.0f} deg (bound {FOLLOW_TILT_DEG:g})")
    return {"follows": not why, "worst": worst, "worst_mm": round(ee[worst], 1), "hands_mm":
            {k: round(ee[k], 1) for k in ee if k.endswith("hand")}, "feet_mm": {k: round(ee[k], 1) for k in ee
                                                                                 if k.endswith("foot")},
            "bounds_mm": {k: round(v, 1) for k, v in bounds.items()}, "max_tilt_deg": round(metrics["max_tilt_deg"], 2),
            "at_limit_share": round(metrics["clipped_share"], 3), "why": why}


def imitate_video(path, *, segment=None, progress=None, knowledge=None, thumbnails=None, name=None) -> dict:
    """A video file → the robot's imitation of it, on top of the CMU excerpt's knowledge.

    Parameters
    ----------
    knowledge : (Imitator, results), optional
        From :func:`knowledge_base` (built when None).  The imitator learns the video's motion: pass
        a fresh one for each video to compare them against the same knowledge.

    Returns
    -------
    dict
        JSON-able: ``video`` (the pose's report), ``period_s``, ``cycles``, ``frames``, ``rate_hz``,
        ``retargeted`` (``clipped``, ``max_speed_deg_s``, ``over_speed``, ``max_jump_deg``,
        ``bent_against``), ``instructed`` (the balanced motion: ``max_speed_deg_s``, ``within_limits``,
        ``within_speed``, ``upright_retargeted``, ``upright``, ``metrics``, ``limits``), ``following``,
        ``knowledge`` (the exercises learned first), ``decisions`` (joint → notation), ``familiar``
        (joint → the exercise it was modified from), ``learned`` (joints), ``learning_cost``,
        ``errors_deg``, ``imitative`` (``upright``, ``tracking_error_deg``), ``seconds``; and, not
        JSON, ``objects``: the :class:`VideoMotion`, the balanced motions, their performances and the
        imitation result.
    """
    from .balance import balance_and_perform, metrics
    from .human import balance_limits, balance_summary
    from .sim import perform_many

    t0 = time.perf_counter()
    vm = video_motion(path, segment=segment, progress=progress, thumbnails=thumbnails, name=name)
    t_pose = time.perf_counter() - t0
    im, known = knowledge if knowledge is not None else knowledge_base()
    m = vm.motion
    (b, sim), = balance_and_perform([(m.t, m.q, vm.person)], periodic=True)
    plain = perform_many([(m.t, m.q)], record_hz=m.rate_hz)[0]
    shown = Motion(m.name, m.t, b.q, JOINT_NAMES)
    r = im.imitate(shown, m.name)
    (bi, simi), = balance_and_perform([(r.motion.t, r.motion.q, vm.person)], periodic=True)
    summary = balance_summary(m, (b, sim), (bi, simi), vm.person)
    inst = metrics(sim.q, sim.base, vm.person, q_command=b.q)
    rep, brep = _loop_report(m.t, m.q), _loop_report(m.t, b.q)
    out = {"video": vm.pose.report, "frames": len(m), "rate_hz": float(m.rate_hz), "period_s": vm.info["period_s"],
           "cycles": vm.info["cycles"], "segment_s": [vm.pose.t0 + vm.info["t0"], vm.pose.t0 + vm.info["t1"]],
           "retargeted": {"clipped": vm.info["report"]["clipped"], "max_speed_deg_s": rep["max_speed_deg_s"],
                          "over_speed": rep["over_speed"], "over_speed_before": vm.info["report"]["over_speed"],
                          "slowed_frames": vm.info["slowed"], "max_jump_deg": rep["max_jump_deg"],
                          "within_limits": _within_limits(m.q), "bent_against": vm.retargeted.report["bent_against"]},
           "instructed": {"max_speed_deg_s": brep["max_speed_deg_s"], "over_speed": brep["over_speed"],
                          "within_limits": _within_limits(b.q),
                          "within_speed": not brep["over_speed"], "upright_retargeted": bool(plain.upright),
                          "upright": bool(sim.upright), "metrics": summary["instructed"],
                          "limits": balance_limits(b.report, summary, vm.person)},
           "following": following(inst), "knowledge": [k.name for k in known],
           "decisions": r.notation, "familiar": {j: r.joints[j].source for j in JOINT_NAMES if not r.joints[j].learned},
           "learned": [j for j in JOINT_NAMES if r.joints[j].learned], "learning_cost": int(r.learning_cost),
           "errors_deg": {j: round(float(e), 6) for j, e in r.errors_deg.items()},
           "imitative": {"upright": bool(simi.upright), "tracking_error_deg": round(float(simi.tracking_error_deg), 6)}}
    out["seconds"] = {"pose": t_pose, "total": time.perf_counter() - t0}
    out["objects"] = {"video": vm, "instructed": (b, sim), "imitative": (bi, simi), "result": r, "shown": shown}
    return out


def _within_limits(q) -> bool:
    from .joints import limit_arrays

    lo, hi = limit_arrays(JOINT_NAMES)
    return bool(np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9))


def _loop_report(t, q) -> dict:
    """:func:`imitlab.retarget.motion_report` of a periodic motion, the last frame → the first included."""
    from .retarget import motion_report

    return motion_report(np.append(t, t[-1] + (t[1] - t[0])), np.vstack([q, q[:1]]))
