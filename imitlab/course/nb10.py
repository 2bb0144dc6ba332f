"""Notebook 10 (a human instructor): the knee angle, the period, the person beside the robot, and the
balance step (the squat of a robot without a waist; the robot balanced and not)."""

from __future__ import annotations

import numpy as np

from .feedback import Feedback, call, call_float, no, num, number, ok, vec
from .mode import fast_mode

__all__ = ["check_knee_angle", "check_period", "check_squat_pose", "full_trials", "person_segments",
           "cross_person_grid", "balance_segments"]


def check_knee_angle(fn) -> Feedback:
    """``fn(thigh, shank)`` -> the knee angle in degrees: ∠(thigh, shank) of two unit directions,
    0 for a straight leg (what :func:`imitlab.retarget.retarget` gives the robot's knee).

    The last case is two unit vectors whose dot product, rounded, is a little above 1: an arccos
    without a clip returns nan there.
    """
    h = np.sqrt(0.5)
    tilt = np.array([0.1, 0.0, -1.0]) / np.linalg.norm([0.1, 0.0, -1.0])  # tilt · tilt = 1.0000000000000002
    cases = [((0.0, 0.0, -1.0), (0.0, 0.0, -1.0), 0.0),
             ((0.0, 0.0, -1.0), (-h, 0.0, -h), 45.0),
             ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), 90.0),
             ((h, 0.0, -h), (-h, 0.0, -h), 90.0),
             ((0.6, 0.0, -0.8), (0.6, 0.0, -0.8), 0.0),
             (tuple(tilt), tuple(tilt), 0.0)]
    for thigh, shank, want in cases:
        thigh, shank = np.array(thigh), np.array(shank)
        with np.errstate(invalid="ignore"):
            v, bad = call_float(fn, thigh.copy(), shank.copy(), what="the angle", returns="angle")
        if bad is not None:
            return bad
        if np.isnan(v):
            d = float(np.dot(thigh, shank))
            return no(f"nan for thigh {vec(thigh)}, shank {vec(shank)}: their dot product is {d!r} after rounding, "
                      "just outside arccos's domain [−1, 1]. Clip it first.")
        if abs(v - want) <= 1e-6:
            continue
        if abs(v - np.radians(want)) <= 1e-6:
            return no("that is in radians; imitlab's angles are degrees (np.degrees).")
        if abs(v - (180.0 - want)) <= 1e-6:
            return no("that is the inner angle at the knee (180° for a straight leg); the joint angle is "
                      "the angle between the two bone directions, 0° when straight.")
        return no(f"thigh {vec(thigh)}, shank {vec(shank)}: the angle between them is not {num(v)}°. "
                  "How does the dot product of two unit vectors relate to their angle?")
    return ok("the knee angle is the angle between the bone directions: 0° straight, 90° for a right angle.")


def check_period(answer, q, rate_hz: float) -> Feedback:
    """The period, in seconds, of a rhythmic (T, J) trajectory sampled at ``rate_hz``, read from its
    autocorrelation; within 10 % of :func:`imitlab.retarget.find_period`."""
    from ..retarget import find_period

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


def check_squat_pose(fn) -> Feedback:
    """``fn(knee)`` → ``(hip, ankle)``: for a knee bent by ``knee`` degrees, how far the hip and the
    ankle must fold (degrees, the person's sense: the thigh forward, the shin forward over the foot)
    so that the robot, standing flat on both feet, keeps its torso upright and its centre of mass over
    the middle of its feet.  Checked on the KHR-2HV model (thigh 59 mm, shank 58.3 mm)."""

    for knee in (40.0, 70.0, 100.0):
        got, bad = call(fn, knee, returns="hip, ankle")
        if bad is not None:
            return bad
        try:
            hip, ankle = (float(x) for x in got)
        except (TypeError, ValueError):
            return no(f"return two numbers, the hip's and the ankle's fold in degrees; got {got!r}")
        if not (np.isfinite(hip) and np.isfinite(ankle)):
            return no(f"for a knee of {num(knee)}° your angles are not finite numbers")
        if abs(hip - np.radians(knee / 2)) < 0.05 or abs(ankle - np.radians(knee / 2)) < 0.05:
            return no("those look like radians; imitlab's angles are degrees.")
        geo = squat_geometry(knee, hip, ankle)  # imitlab.balance: the model's kinematics (robot layer)
        if geo["tilt_deg"] > 2.0:
            lean = "back" if hip + ankle < knee else "forward"
            return no(f"knee {num(knee)}°, hip {num(hip)}°, ankle {num(ankle)}°: the torso leans {lean} by "
                      f"{num(geo['tilt_deg'], 3)}°. The robot has no waist: with its feet flat, the torso's pitch is "
                      "what the hip, knee and ankle leave over. Which sum must be zero?")
        if abs(geo["com_ahead_mm"]) > 10.0:
            where = "behind" if geo["com_ahead_mm"] < 0 else "in front of"
            return no(f"knee {num(knee)}°, hip {num(hip)}°, ankle {num(ankle)}°: the torso is upright, but the hips "
                      f"are {num(abs(geo['hip_ahead_mm']), 3)} mm {where} the ankles and the centre of mass "
                      f"{num(abs(geo['com_ahead_mm']), 3)} mm {where} the middle of the feet (the soles reach 50 mm): "
                      "the robot tips over. A person pushes the hips back and leans the trunk forward at the waist; "
                      "the robot cannot. How must the thigh and the shin share the knee's bend?")
    return ok("the hip and the ankle each fold half the knee: thigh and shin lean alike, so the hips stay above "
              "the ankles and the torso upright. A person squats by leaning the trunk forward at the waist over "
              "hips pushed back; without a waist the robot must do it with its hips and ankles.")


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
