"""A human as the instructor: CMU motion capture, retargeted, imitated and reused across people.

The paper's instructor is a robot.  Here it is a person: the CMU calisthenics trials (``../shared
/mocap/cmu``, read by :mod:`imitlab.io.mocap`) are retargeted onto the KHR-2HV
(:func:`imitlab.retarget.retarget`), cut to whole cycles (:func:`imitlab.retarget.rhythmic_motion`)
and given to the :class:`imitlab.imitator.Imitator` with its default parameters: the same recognition
model as for the robot instructor (one emission model for every instructor, docs/readings.md).

The experiment the paper could not run (:func:`cross_person`): learn subject 13's rhythmic exercises
(trial 13_29's jumping jacks, knee raises and squats, 13_30's jog), then imitate subject 14's
(trial 14_14): which joints are recognised as familiar and modified, which must be learned, and how
large the errors are, against learning everything from scratch.  :func:`aligned_distance` measures
how far two people's curves are apart once their periods are aligned — the error a reuse of the
other person's shape cannot be expected to beat.  The physics check performs every retargeted and
every imitative motion on the simulated robot (feet stay on the floor: jumping jacks without the
jump).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .errors import DataError
from .imitator import Imitator
from .io.mocap import label_segments, read_amc, read_asf, read_labels
from .joints import JOINT_NAMES
from .paths import shared_dir
from .retarget import RetargetError, retarget, rhythmic_motion

__all__ = ["RHYTHMIC", "TRIALS", "TEACHER", "STUDENT", "mocap_dir", "load_exercises", "aligned_distance",
           "cross_person", "HumanDataError"]

#: The rhythmic exercises the robot can perform (no waist: twists and toe touches are left out).
RHYTHMIC = ("JumpJack", "KneeRaise", "Squat", "Jog")
#: The CMU trials in ``../shared/mocap/cmu``.
TRIALS = ("13_29", "13_30", "14_14")
#: Subject 13's exercises (13_30's jumping jacks last 1.8 s, too short; 13_29 has no jog).
TEACHER = ("JumpJack_13_29", "KneeRaise_13_29", "Squat_13_29", "Jog_13_30")
#: Subject 14's.
STUDENT = ("JumpJack_14_14", "KneeRaise_14_14", "Squat_14_14", "Jog_14_14")
#: Rough known periods (SOURCES.md), s: jumping jacks ≈ 1.1, jog ≈ 0.7, knee raises and squats 2–3.
KNOWN_PERIOD_S = {"JumpJack": (1.1, 1.1), "Jog": (0.7, 0.7), "KneeRaise": (2.0, 3.0), "Squat": (2.0, 3.0)}


class HumanDataError(DataError):
    """The motion-capture folder is missing or lacks a file."""


def mocap_dir(data=None) -> Path:
    """The CMU folder: ``data`` if given, else ``../shared/mocap/cmu``."""
    if data is not None:
        d = Path(data)
    else:
        sh = shared_dir()
        if sh is None:
            raise HumanDataError("no motion-capture data: ../shared is absent; pass --data DIR", source="../shared")
        d = sh / "mocap" / "cmu"
    if not d.is_dir():
        raise HumanDataError("not a folder", source=d)
    return d


_CACHE: dict = {}


def load_exercises(data=None, trials=TRIALS, exercises=RHYTHMIC, *, asf="02_template.asf", cache: bool = True):
    """Retarget every labelled rhythmic exercise of the trials and cut it to whole cycles.

    The result is kept per folder, file sizes and times (``cache=False`` reads again).

    Returns
    -------
    motions : dict of str to Motion
        ``"<Exercise>_<trial>"`` → the rhythmic motion (17 joints, 50 Hz).
    infos : dict of str to dict
        The same keys → :func:`imitlab.retarget.rhythmic_motion`'s info, plus ``segment`` (label
        times) and ``trial``.
    skipped : dict of str to str
        Segments that could not be used → the reason (e.g. shorter than 2 s).
    retargeted : dict of str to Retargeted
        Trial → the whole retargeted trial.
    """
    if data is None and shared_dir() is None:  # a clone without ../shared: the excerpt imitlab ships
        return _load_excerpt(trials, exercises, cache=cache)
    d = mocap_dir(data)
    for f in [asf] + [f"{t}.amc" for t in trials] + [f"{t}_labels10fps.txt" for t in trials]:
        if not (d / f).is_file():
            raise HumanDataError(f"missing {f}", source=d)
    files = [d / asf] + [d / f"{t}{x}" for t in trials for x in (".amc", "_labels10fps.txt")]
    key = (str(d.resolve()), tuple(trials), tuple(exercises),
           tuple((f.stat().st_size, f.stat().st_mtime_ns) for f in files))
    if cache and key in _CACHE:
        return _CACHE[key]
    sk = read_asf(d / asf)
    motions, infos, skipped, rets = {}, {}, {}, {}
    for tr in trials:
        clip = read_amc(d / f"{tr}.amc", sk)
        ret = retarget(clip)
        rets[tr] = ret
        for seg in label_segments(read_labels(d / f"{tr}_labels10fps.txt")):
            if seg["name"] not in exercises:
                continue
            name = f"{seg['name']}_{tr}"
            t1 = min(seg["t1"], clip.duration)
            try:
                m, info = rhythmic_motion(ret, seg["t0"], t1, name=name)
            except RetargetError as exc:
                skipped[name] = str(exc)
                continue
            info.update({"segment": (seg["t0"], t1), "trial": tr, "exercise": seg["name"]})
            motions[name], infos[name] = m, info
    out = (motions, infos, skipped, rets)
    if cache:
        _CACHE[key] = out
    return out


def _load_excerpt(trials, exercises, *, cache: bool = True):
    """:func:`load_exercises` from the shipped excerpt (:mod:`imitlab.io.cmu_excerpt`): each segment is
    its own clip, so ``retargeted`` is keyed by segment name, and each info's ``t0``/``t1`` are
    times in that clip (``clip_file`` names it; ``segment`` stays in trial time)."""
    from .io.cmu_excerpt import SKELETON, excerpt_dir, read_segment, segment_files

    d = excerpt_dir()
    files = segment_files(d)
    if not files:
        raise HumanDataError("no motion-capture data: ../shared is absent and the excerpt is missing", source=d)
    key = ("excerpt", str(d.resolve()), tuple(trials), tuple(exercises),
           tuple((f.stat().st_size, f.stat().st_mtime_ns) for f in files))
    if cache and key in _CACHE:
        return _CACHE[key]
    sk = read_asf(d / SKELETON)
    motions, infos, skipped, rets = {}, {}, {}, {}
    for f in files:
        clip, meta = read_segment(f, sk)
        if meta["trial"] not in trials or meta["exercise"] not in exercises:
            continue
        name = f"{meta['exercise']}_{meta['trial']}"
        ret = retarget(clip)
        rets[name] = ret
        try:
            m, info = rhythmic_motion(ret, 0.0, clip.duration, name=name)
        except RetargetError as exc:
            skipped[name] = str(exc)
            continue
        info.update({"segment": (meta["t0"], meta["t0"] + clip.duration), "trial": meta["trial"],
                     "exercise": meta["exercise"], "clip_file": str(f)})
        motions[name], infos[name] = m, info
    out = (motions, infos, skipped, rets)
    if cache:
        _CACHE[key] = out
    return out


def aligned_distance(a, b, joint: str) -> float:
    """How far two performances of a joint are apart: mean |a − b| in degrees after resampling a's
    cycle onto b's length (aligning the periods) and the best circular shift."""
    x, y = a.column(joint), b.column(joint)
    xs = np.interp(np.arange(len(y)) / len(y), np.arange(len(x)) / len(x), x, period=1.0)
    return float(min(np.mean(np.abs(np.roll(xs, k) - y)) for k in range(len(y))))


def _exercise(name: str) -> str:
    return name.split("_", 1)[0]


def cross_person(motions=None, *, data=None, teacher=TEACHER, student=STUDENT, physics: bool = True,
                 **params) -> dict:
    """Learn one person's exercises, then imitate another's: Table II across people.

    Parameters
    ----------
    motions : dict of str to Motion, optional
        From :func:`load_exercises` (read from ``data`` when None).
    teacher, student : sequence of str
        Motion names, imitated in this order (teacher first).
    physics : bool
        Perform every retargeted and imitative motion in MuJoCo (:func:`imitlab.sim.perform_many`).
    **params
        Imitator parameters.  Default: the Imitator's, the same as for the robot instructor (the
        paper's N = 20, N_q = 10, Th = −100 and imitlab's one emission model).

    Returns
    -------
    dict
        ``order``, ``joints``, ``table`` (motion → 17 decisions, paper notation), ``errors_deg``
        (motion → joint → err, eq. 16), ``learning_cost``, ``total_cost``; ``scratch`` (every motion
        learned alone: ``total_cost`` and ``errors_deg``); ``familiar`` (student motion → the joints
        modified, with their source); ``aligned_distance_deg`` (student motion → joint → the distance
        to the teacher's same exercise, :func:`aligned_distance`); ``upright`` and
        ``upright_instructed`` (motion → the robot stayed up), ``upright_arms_only`` (the retargeted
        motion with the legs held straight: the exercise without the jump or the steps),
        ``tracking_error_deg``, ``max_tilt_deg``; ``seconds``;
        ``results`` (the ImitationResults, not JSON).
    """
    t0 = time.perf_counter()
    if motions is None:
        motions = load_exercises(data)[0]
    order = [n for n in list(teacher) + list(student)]
    missing = [n for n in order if n not in motions]
    if missing:
        raise KeyError(f"no motions {missing}; have {sorted(motions)}")
    im = Imitator(**params)
    results = [im.imitate(motions[n], n) for n in order]
    out = {"order": order, "joints": list(JOINT_NAMES), "params": im.get_params()}
    out["table"] = {r.name: [str(r.decisions[j]) for j in JOINT_NAMES] for r in results}
    out["errors_deg"] = {r.name: {j: round(float(r.errors_deg[j]), 6) for j in JOINT_NAMES} for r in results}
    out["learning_cost"] = {r.name: int(r.learning_cost) for r in results}
    out["total_cost"] = int(sum(out["learning_cost"].values()))
    out["scratch"] = {"total_cost": len(JOINT_NAMES) * len(order),
                      "errors_deg": {r.name: {j: round(float(r.learned_errors_deg[j]), 6) for j in JOINT_NAMES}
                                     for r in results}}
    out["summed_error"] = float(sum(sum(e.values()) for e in out["errors_deg"].values()))
    out["scratch"]["summed_error"] = float(sum(sum(e.values()) for e in out["scratch"]["errors_deg"].values()))
    out["familiar"] = {r.name: {j: str(r.joints[j].source) for j in JOINT_NAMES if not r.joints[j].learned}
                       for r in results if r.name in student}
    dist = {}
    for s in student:
        mates = [t for t in teacher if _exercise(t) == _exercise(s)]
        if mates:
            dist[s] = {"teacher": mates[0],
                       **{j: round(aligned_distance(motions[mates[0]], motions[s], j), 6) for j in JOINT_NAMES}}
    out["aligned_distance_deg"] = dist
    if physics:
        from .sim import perform_many

        legs = [k for k, n in enumerate(JOINT_NAMES) if "hip" in n or "knee" in n or "ankle" in n]

        def arms_only(q):
            q = np.array(q, dtype=float)
            q[:, legs] = 0.0
            return q

        runs = perform_many([(motions[n].t, motions[n].q) for n in order]
                            + [(r.motion.t, r.motion.q) for r in results]
                            + [(motions[n].t, arms_only(motions[n].q)) for n in order], record_hz=50.0)
        k = len(order)
        out["upright_arms_only"] = {n: bool(s.upright) for n, s in zip(order, runs[2 * k:], strict=True)}
        out["upright_instructed"] = {n: bool(s.upright) for n, s in zip(order, runs[:k], strict=True)}
        out["upright"] = {r.name: bool(s.upright) for r, s in zip(results, runs[k:2 * k], strict=True)}
        out["tracking_error_deg"] = {r.name: round(float(s.tracking_error_deg), 6)
                                     for r, s in zip(results, runs[k:2 * k], strict=True)}
        out["max_tilt_deg"] = {n: round(float(s.tilt_deg.max()), 3) for n, s in zip(order, runs[:k], strict=True)}
    out["seconds"] = time.perf_counter() - t0
    out["results"] = results
    return out
