"""Notebook 10 (a human instructor): the knee angle, the period, the person beside the robot, and the
balance step (the squat of a robot without a waist; the robot balanced and not)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .exercise import FLOAT, FLOAT_PAIR, Exercise, checker
from .feedback import Feedback, no, num, number, ok, vec
from .mode import fast_mode

__all__ = ["check_knee_angle", "check_period", "check_squat_pose", "KNEE_ANGLE", "SQUAT_POSE", "full_trials",
           "person_segments", "cross_person_grid", "balance_segments", "Exercises", "exercises",
           "reader_disagreement", "person_player", "balance_player", "familiarity_by_model"]


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _bones(rng):
    """(thigh, shank) unit directions: straight, 45°, 90°, beyond 90° (a deep squat bends the knee by
    more than 130°), folded back on itself (180°), in any plane, and two equal vectors whose dot
    product rounds to a little above 1 (an arccos without a clip returns nan there)."""
    h = np.sqrt(0.5)
    tilt = _unit([0.1, 0.0, -1.0])  # tilt · tilt = 1.0000000000000002
    out = [((0.0, 0.0, -1.0), (0.0, 0.0, -1.0)), ((0.0, 0.0, -1.0), (-h, 0.0, -h)), ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
           ((h, 0.0, -h), (-h, 0.0, -h)), ((0.0, 0.0, -1.0), (0.0, 0.0, 1.0)), (tuple(tilt), tuple(tilt)),
           ((0.0, 0.0, -1.0), (np.sin(np.radians(135.0)), 0.0, -np.cos(np.radians(135.0))))]
    out = [(np.array(a), np.array(b)) for a, b in out]
    for _ in range(40):
        a = _unit(rng.normal(size=3))
        axis = _unit(np.cross(a, rng.normal(size=3)))
        ang = np.radians(rng.uniform(0, 180))
        b = a * np.cos(ang) + np.cross(axis, a) * np.sin(ang)  # a turned by ang about an axis normal to it
        out.append((a, b / np.linalg.norm(b)))
    return out


def _angle(thigh, shank) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(thigh, shank), -1.0, 1.0))))


KNEE_ANGLE = Exercise(
    name="knee_angle", kind=FLOAT, reference=_angle, cases=_bones, atol=1e-6, rtol=0.0,
    show=lambda a: f"thigh {vec(a[0])} and shank {vec(a[1])}",
    mistakes=dict(radians=lambda a, b: float(np.radians(_angle(a, b))),
                  inner=lambda a, b: 180.0 - _angle(a, b),
                  nan=lambda a, b: float(np.degrees(np.arccos(np.dot(a, b)))),
                  sign=lambda a, b: float(np.degrees(np.arccos(np.clip(abs(np.dot(a, b)), -1.0, 1.0))))))

check_knee_angle = checker(KNEE_ANGLE)


def check_period(answer, q, rate_hz: float) -> Feedback:
    """The period, in seconds, of a rhythmic (T, J) trajectory sampled at ``rate_hz``, read from its
    autocorrelation; within 10 % of :func:`imitlab.retarget.find_period`."""
    from ..retarget import find_period

    if isinstance(answer, (bool, np.bool_, str)):
        return no(f"the period is a number of seconds, got {type(answer).__name__} {answer!r}")
    v, bad = number(answer, "the period")
    if bad is not None:
        return bad
    want, _ = find_period(q, rate_hz)
    if v <= 0:
        return no("a period is a positive time: read the lag of a peak on the x axis, in seconds.")
    if abs(v - want) <= 0.1 * want:
        return ok(f"the autocorrelation peaks at {want:.3f} s; you said {num(v)} s.")
    if abs(v / rate_hz - want) <= 0.1 * want:
        return no(f"{num(v)} looks like a lag in frames; divide by the rate ({num(rate_hz)} Hz) to get seconds.")
    if abs(2 * v - want) <= 0.1 * want:
        return no("that is half a cycle: the peak there is low, because the left and right alternate; one "
                  "whole cycle is both.")
    if abs(v - 2 * want) <= 0.1 * want:
        return no("that is two cycles: take the first peak that reaches nearly the highest one.")
    return no(f"not quite ({num(v)} s): find the first lag > 0 where the autocorrelation peaks nearly as high "
              "as its highest peak.")


@dataclass(frozen=True)
class Exercises:
    """The people's exercises, retargeted and cut (:func:`imitlab.human.load_exercises`), by name."""

    motions: dict
    infos: dict
    skipped: dict
    retargeted: dict


def exercises() -> Exercises:
    """Every labelled rhythmic exercise of the trials (the excerpt on a clone without ../shared)."""
    from ..human import load_exercises

    return Exercises(*load_exercises())


def reader_disagreement(amc, bvh):
    """Per bone and frame, the angle (degrees) between the bone's direction in its parent's frame as two
    readings of one capture give it: an AMC (with its ASF) and the BVH converted from it.

    The BVH's frame 0 is the T-pose the conversion put in front, so its frame k + 1 is the AMC's frame
    k; the root has no rest direction (it is the pelvis), so for it the image of the y axis is compared.
    """
    from ..io.mocap import CMU_ASF_TO_BVH

    errs = []
    for bone, joint in CMU_ASF_TO_BVH.items():
        i, j = amc.index(bone), bvh.index(joint)
        v = amc.directions[i] if i else np.array([0.0, 1.0, 0.0])
        x = amc.local[:, i] @ v
        y = bvh.local[1:, j] @ v
        errs.append(np.degrees(np.arccos(np.clip(np.sum(x * y, axis=1), -1, 1))))
    return np.concatenate(errs)


def person_player(ex: Exercises, *, height: int = 420):
    """The robot and the person in one 3D view with one player (a segment dropdown): returns
    ``(viewer, player)``; ``display(viewer.show(height=..., player=False), player.widget)`` shows them."""
    from ..viz import RobotViewer
    from ..viz.skeleton import HumanPlayer, SkeletonView, beside

    viewer = RobotViewer(("robot", "person"))
    place = beside(viewer, "person")  # the person stands where a second robot would
    segments = person_segments(ex.motions, ex.infos, place)
    viewer.fit(max(float(e[..., 2].max()) for _, _, e in segments.values()))  # the person's head and hands too
    _, starts, ends = next(iter(segments.values()))
    return viewer, HumanPlayer(segments, viewer, SkeletonView(viewer, starts, ends))


def balance_player(ex: Exercises):
    """Each exercise performed in physics as retargeted and balanced (:func:`balance_segments`), in one
    3D view with the person, the CoM and the support polygon: returns ``(viewer, player, segments)``."""
    from ..viz import RobotViewer
    from ..viz.balance_view import BalancePlayer, BalanceView
    from ..viz.skeleton import SkeletonView, beside

    viewer = RobotViewer(("robot", "person"))
    place = beside(viewer, "person")
    segs = balance_segments(ex.motions, ex.infos, place)
    viewer.fit(max(float(s["ends"][..., 2].max()) for s in segs.values()))
    first = next(iter(segs.values()))
    skeleton = SkeletonView(viewer, first["starts"], first["ends"])
    return viewer, BalancePlayer(segs, viewer, skeleton, BalanceView(viewer)), segs


def familiarity_by_model(ex: Exercises, learned: str, instructed: str, joints, models: dict) -> list[dict]:
    """For each recognition model (label → :class:`imitlab.imitator.Imitator` parameters), a fresh
    imitator learns ``learned`` and imitates ``instructed``: per joint, log P under the learned motion,
    the decision and the error (eq. 16).  Rows for :func:`imitlab.viz.tables.html_table`."""
    from ..imitator import Imitator

    rows = []
    for label, params in models.items():
        im = Imitator(**params)
        im.imitate(ex.motions[learned])
        scores = im.recognise(ex.motions[instructed])
        res = im.imitate(ex.motions[instructed])
        for j in joints:
            rows.append({"model": label, "joint": j, f"log P under {learned}": f"{scores[j][learned]:.1f}",
                         "decision": str(res.decisions[j]), "error (deg)": f"{res.errors_deg[j]:.1f}"})
    return rows


def full_trials():
    """The folder of the full CMU trials (``../shared/mocap/cmu``), or None on a clone without it."""
    from ..paths import shared_dir

    sh = shared_dir()
    d = None if sh is None else sh / "mocap" / "cmu"
    return d if d is not None and d.is_dir() else None


def _clip(info: dict):
    """The capture an exercise was cut from: the shipped excerpt's segment, or the full trial."""
    if "clip_file" in info:
        from ..io.cmu_excerpt import read_segment
        return read_segment(info["clip_file"])[0]
    from ..human import mocap_dir
    from ..io.mocap import read_amc, read_asf

    d = mocap_dir()
    return read_amc(d / f"{info['trial']}.amc", read_asf(d / "02_template.asf"))


def person_segments(motions: dict, infos: dict, offset, *, fast: bool | None = None) -> dict:
    """Each exercise's robot motion and the person's skeleton at the same instants, for
    :class:`imitlab.viz.skeleton.HumanPlayer`: name → (motion, starts, ends).

    Motion frame k is frame (k + phase_shift) mod n of the cut [t0, t1] of the trial (the cut was
    rotated so that it starts where its loop closes best), at time t0 + that·(t1 − t0)/n; the
    skeleton's frame is the capture frame nearest that time, at the capture's own rate. In fast mode
    (``IMITLAB_FAST``) only the first three exercises.
    """
    from ..viz.skeleton import skeleton_frames

    fast = fast_mode() if fast is None else fast
    names = list(motions)[:3] if fast else list(motions)
    frames, rates, out = {}, {}, {}
    for name in names:
        info, m = infos[name], motions[name]
        tr = info.get("clip_file", info["trial"])
        if tr not in frames:
            clip = _clip(info)
            frames[tr], rates[tr] = skeleton_frames(clip, offset=offset), clip.rate_hz
        s, e = frames[tr]
        n = len(m)
        t = info["t0"] + ((np.arange(n) + info["phase_shift_frames"]) % n) * (info["t1"] - info["t0"]) / n
        idx = np.clip(np.round(t * rates[tr]).astype(int), 0, len(s) - 1)
        out[name] = (m, s[idx], e[idx])
    return out


def cross_person_grid(motions: dict, *, fast: bool | None = None):
    """:func:`imitlab.human.cross_person` and its grid: returns (result, html). Physics runs except in
    fast mode (``IMITLAB_FAST``)."""
    from ..human import cross_person
    from ..joints import JOINT_NAMES
    from ..viz.panels import grid_html

    fast = fast_mode() if fast is None else fast
    res = cross_person(motions, physics=not fast)
    decisions = {r.name: [r.decisions[j] for j in JOINT_NAMES] for r in res["results"]}
    errors = {m: [res["errors_deg"][m][j] for j in JOINT_NAMES] for m in res["order"]}
    return res, grid_html(decisions, errors=errors)


# -- the balance step ------------------------------------------------------------------------------
def _squat_pose(knee, hip, ankle):
    """The 17 angles of a symmetric squat: flexions in degrees (the person's sense) → joint values."""
    from ..joints import JOINT_NAMES

    q = np.zeros(len(JOINT_NAMES))
    for side, sign in (("l", -1.0), ("r", 1.0)):
        q[JOINT_NAMES.index(f"{side}_hip_pitch")] = -sign * hip
        q[JOINT_NAMES.index(f"{side}_knee")] = sign * knee
        q[JOINT_NAMES.index(f"{side}_ankle_pitch")] = sign * ankle
    return q


def squat_geometry(knee, hip, ankle) -> dict:
    """Standing flat on both feet in a squat: the torso's tilt from upright (deg), and how far the
    centre of mass and the hips are in front of the middle of the feet (mm; negative: behind)."""
    from ..balance import pose_geometry

    return pose_geometry(_squat_pose(knee, hip, ankle))


def _squat_verdict(knee, hip, ankle) -> str | None:
    """None when the robot stands flat on both feet with its torso upright and its CoM over the middle
    of its feet; else what goes wrong, measured on the model."""
    geo = squat_geometry(knee, hip, ankle)  # imitlab.balance: the model's kinematics (robot layer)
    if geo["tilt_deg"] > 2.0:
        lean = "back" if hip + ankle < knee else "forward"
        return (f"knee {num(knee)}°, hip {num(hip)}°, ankle {num(ankle)}°: the torso leans {lean} by "
                f"{num(geo['tilt_deg'], 3)}°. The robot has no waist: with its feet flat, the torso's pitch is "
                "what the hip, knee and ankle leave over. What must they add up to?")
    if abs(geo["com_ahead_mm"]) > 10.0:
        where = "behind" if geo["com_ahead_mm"] < 0 else "in front of"
        return (f"knee {num(knee)}°, hip {num(hip)}°, ankle {num(ankle)}°: the torso is upright, but the hips "
                f"are {num(abs(geo['hip_ahead_mm']), 3)} mm {where} the ankles and the centre of mass "
                f"{num(abs(geo['com_ahead_mm']), 3)} mm {where} the middle of the feet (the soles reach 50 mm): "
                "the robot tips over. A person pushes the hips back and leans the trunk forward at the waist; "
                "the robot cannot. How must the thigh and the shin share the knee's bend?")
    return None


def _squat_hint(args, got) -> str:
    knee, (hip, ankle) = args[0], got
    if knee > 0 and (abs(hip - np.radians(knee / 2)) < 0.05 or abs(ankle - np.radians(knee / 2)) < 0.05):
        return "those look like radians; imitlab's angles are degrees."
    return _squat_verdict(knee, hip, ankle) or f"for a knee of {num(knee)}° your angles are not finite numbers"


SQUAT_POSE = Exercise(
    name="squat_pose", kind=FLOAT_PAIR, reference=lambda k: (k / 2, k / 2),
    cases=lambda rng: [(k,) for k in (40.0, 70.0, 100.0, 10.0, 120.0)] + [(float(rng.uniform(5, 120)),)
                                                                         for _ in range(5)],
    accept=lambda args, got, want: all(np.isfinite(got)) and _squat_verdict(args[0], *got) is None,
    show=lambda a: f"a knee of {num(a[0])}°", hint=_squat_hint,
    mistakes=dict(radians=lambda k: (np.radians(k / 2), np.radians(k / 2))))

check_squat_pose = checker(SQUAT_POSE)


def balance_segments(motions: dict, infos: dict, offset, *, names=None, fast: bool | None = None) -> dict:
    """For :class:`imitlab.viz.balance_view.BalancePlayer`: each exercise performed in physics twice,
    as retargeted and after the balance step, with its CoM and support polygon per frame, and the
    person's skeleton at the same instants.  In fast mode (``IMITLAB_FAST``) one squat and one knee
    raise; otherwise every exercise in ``names`` (default all of ``motions``)."""
    from ..balance import balance_and_perform, support_track
    from ..sim import perform_many
    from ..viz.balance_view import MODES

    fast = fast_mode() if fast is None else fast
    names = list(names or motions)
    if fast:
        names = [n for n in names if n.startswith(("Squat", "KneeRaise"))][:2] or names[:1]
    people = person_segments({n: motions[n] for n in names}, infos, offset, fast=False)
    balanced = balance_and_perform([(motions[n].t, motions[n].q, infos[n].get("person")) for n in names])
    plain = perform_many([(motions[n].t, motions[n].q) for n in names])
    out = {}
    for n, (b, sb), sp in zip(names, balanced, plain, strict=True):
        _, starts, ends = people[n]
        seg = {"starts": starts, "ends": ends}
        for mode, sim, q_cmd in ((MODES[0], sp, motions[n].q), (MODES[1], sb, b.q)):
            com, polys = support_track(sim.q, sim.base)
            seg[mode] = {"t": sim.t, "q": sim.q, "command": q_cmd, "base": sim.base, "com": com, "polygons": polys,
                         "upright": bool(sim.upright)}
        seg["report"] = b.report
        out[n] = seg
    return out
