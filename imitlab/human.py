"""A human as the instructor: CMU motion capture, retargeted, imitated and reused across people.

The paper's instructor is a robot.  Here it is a person: the CMU calisthenics trials (``../shared
/mocap/cmu``, read by :mod:`imitlab.io.mocap`) are retargeted onto the KHR-2HV
(:func:`imitlab.retarget.retarget`), cut to whole cycles (:func:`imitlab.cycles.rhythmic_motion`)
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

from .cycles import rhythmic_motion
from .errors import DataError
from .imitator import Imitator
from .io.mocap import label_segments, read_amc, read_asf, read_labels
from .joints import JOINT_NAMES
from .memo import lookup
from .motion import Motion
from .paths import shared_dir
from .reports import CrossPersonReport
from .retarget import RetargetError, retarget

__all__ = ["RHYTHMIC", "TRIALS", "TEACHER", "STUDENT", "mocap_dir", "load_exercises", "load_excerpt",
           "aligned_distance", "cross_person", "balance_summary", "balance_limits", "HumanDataError"]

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


def load_exercises(data=None, trials=TRIALS, exercises=RHYTHMIC, *, asf="02_template.asf", cache: bool = True):
    """Retarget every labelled rhythmic exercise of the trials and cut it to whole cycles.

    Within an owner's memo (:func:`imitlab.memo.using`) the result is kept per folder, file sizes and
    times; ``cache=False`` reads again.

    Returns
    -------
    motions : dict of str to Motion
        ``"<Exercise>_<trial>"`` → the rhythmic motion (17 joints, 50 Hz).
    infos : dict of str to dict
        The same keys → :func:`imitlab.cycles.rhythmic_motion`'s info, plus ``segment`` (label
        times), ``trial``, ``t_clip`` (the capture time of each frame) and ``person`` (the
        person's hand and foot vectors and foot contacts, :class:`imitlab.balance.Person`).
    skipped : dict of str to str
        Segments that could not be used → the reason (e.g. shorter than 2 s).
    retargeted : dict of str to Retargeted
        Trial → the whole retargeted trial.
    """

    if data is None and shared_dir() is None:  # a clone without ../shared: the excerpt imitlab ships
        return _load_excerpt(trials, exercises, cache=cache)
    d = mocap_dir(data)
    names = [asf] + [f"{t}{x}" for t in trials for x in (".amc", "_labels10fps.txt")]
    missing = [f for f in names if not (d / f).is_file()]
    if missing:
        raise HumanDataError(f"missing {missing[0]}", source=d)
    return _kept("trials", d, [d / f for f in names], trials, exercises, cache,
                 lambda: _read_trials(d, asf, trials, exercises))


def _read_trials(d, asf, trials, exercises):
    """:func:`load_exercises`' work: read, retarget and cut the trials of folder ``d``."""
    sk = read_asf(d / asf)

    def clips():
        for tr in trials:
            clip = read_amc(d / f"{tr}.amc", sk)
            segs = [(f"{seg['name']}_{tr}", seg["t0"], min(seg["t1"], clip.duration),
                     {"segment": (seg["t0"], min(seg["t1"], clip.duration)), "trial": tr, "exercise": seg["name"]})
                    for seg in label_segments(read_labels(d / f"{tr}_labels10fps.txt")) if seg["name"] in exercises]
            yield tr, clip, segs
    return _retarget_and_cut(clips())


def _retarget_and_cut(clips):
    """Each ``(key, clip, segments)`` retargeted (``retargeted[key]``) and each segment ``(name, t0, t1,
    meta)`` of it cut to whole cycles: ``(motions, infos, skipped, retargeted)``."""
    motions, infos, skipped, rets = {}, {}, {}, {}
    for key, clip, segs in clips:
        ret = rets[key] = retarget(clip)
        for name, t0, t1, meta in segs:
            _cut(clip, ret, name, t0, t1, meta, motions, infos, skipped)
    return motions, infos, skipped, rets


def _kept(kind, folder, files, trials, exercises, cache: bool, make):
    """``make()``, kept in the running memo (:mod:`imitlab.memo`) when ``cache``, under what the load
    depends on: where, which trials and exercises, and each file's size and modification time (a file
    changed on disk is read again)."""
    if not cache:
        return make()
    key = ("human." + kind, str(Path(folder).resolve()), tuple(trials), tuple(exercises),
           tuple((f.stat().st_size, f.stat().st_mtime_ns) for f in files))
    return lookup(key, make)


def _cut(clip, ret, name, t0, t1, meta, motions, infos, skipped):
    """One labelled segment (clip time t0 … t1) cut to whole cycles into ``motions``/``infos``, with the
    person's hands, feet and contacts for the balance step; a segment that cannot be cut goes to
    ``skipped`` with the reason."""
    from .balance import person_from_clip, rhythmic_clip_times

    try:
        m, info = rhythmic_motion(ret, t0, t1, name=name)
    except RetargetError as exc:
        skipped[name] = str(exc)
        return
    info.update(meta)
    info["t_clip"] = rhythmic_clip_times(info, len(m))
    info["person"] = person_from_clip(clip, info["t_clip"])
    motions[name], infos[name] = m, info


def data_source(data=None) -> Path:
    """The folder the exercises come from: ``data``, else ``../shared/mocap/cmu``, else (a clone
    without ../shared) the excerpt imitlab ships (:mod:`imitlab.io.cmu_excerpt`)."""
    if data is None and shared_dir() is None:
        from .io.cmu_excerpt import excerpt_dir

        return excerpt_dir()
    return mocap_dir(data)


def _load_excerpt(trials, exercises, *, cache: bool = True):
    """:func:`load_exercises` from the shipped excerpt (:mod:`imitlab.io.cmu_excerpt`): each segment is
    its own clip (with a margin of the trial), so ``retargeted`` is keyed by segment name, and each
    info's ``t0``/``t1`` are times in that clip (``clip_file`` names it; ``segment`` stays in trial time)."""
    from .io.cmu_excerpt import excerpt_dir, segment_files

    d = excerpt_dir()
    files = segment_files(d)
    if not files:
        raise HumanDataError("no motion-capture data: ../shared is absent and the excerpt is missing", source=d)
    return _kept("excerpt", d, files, trials, exercises, cache, lambda: _read_excerpt(d, files, trials, exercises))


def _read_excerpt(d, files, trials, exercises):
    """:func:`_load_excerpt`'s work: read, retarget and cut the excerpt's segments."""
    from .io.cmu_excerpt import SKELETON, read_segment

    sk = read_asf(d / SKELETON)

    def clips():
        for f in files:
            clip, meta = read_segment(f, sk)
            if meta["trial"] in trials and meta["exercise"] in exercises:
                name, (s0, s1) = f"{meta['exercise']}_{meta['trial']}", meta["segment"]
                yield name, clip, [(name, s0 - meta["t0"], min(s1 - meta["t0"], clip.duration),
                                    {"segment": meta["segment"], "trial": meta["trial"], "exercise": meta["exercise"],
                                     "clip_file": str(f)})]
    return _retarget_and_cut(clips())


def load_excerpt(trials=TRIALS, exercises=RHYTHMIC, *, cache: bool = True):
    """:func:`load_exercises` from the shipped excerpt, whether ``../shared`` is present or not (the
    same knowledge on every machine)."""
    return _load_excerpt(trials, exercises, cache=cache)


def aligned_distance(a, b, joint: str) -> float:
    """How far two performances of a joint are apart: mean |a − b| in degrees after resampling a's
    cycle onto b's length (aligning the periods) and the best circular shift."""
    x, y = a.column(joint), b.column(joint)
    xs = np.interp(np.arange(len(y)) / len(y), np.arange(len(x)) / len(x), x, period=1.0)
    return float(min(np.mean(np.abs(np.roll(xs, k) - y)) for k in range(len(y))))


def _exercise(name: str) -> str:
    return name.split("_", 1)[0]


def cross_person(motions=None, *, data=None, teacher=TEACHER, student=STUDENT, physics: bool = True,
                 balance: bool = True, infos=None, **params) -> CrossPersonReport:
    """Learn one person's exercises, then imitate another's: Table II across people.

    Parameters
    ----------
    motions : dict of str to Motion, optional
        From :func:`load_exercises` (read from ``data`` when None).
    teacher, student : sequence of str
        Motion names, imitated in this order (teacher first).
    physics : bool
        Perform every motion in MuJoCo (:func:`imitlab.sim.perform_many`).
    balance : bool
        Put the balance step (:mod:`imitlab.balance`) between retargeting and the imitator, and
        again between the imitator and the robot: the imitator watches the balanced motions, and
        the imitative motions are balanced before they are performed.
    infos : dict, optional
        :func:`load_exercises`' infos (the person of each motion); read from ``data`` when None.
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
        to the teacher's same exercise, :func:`aligned_distance`).  With ``physics``:
        ``upright_retargeted`` and ``max_tilt_retargeted_deg`` (the retargeted motion as it is),
        ``upright_arms_only`` (retargeted, the legs held straight), ``upright_instructed`` and
        ``max_tilt_deg`` (the motion the imitator watched: balanced), ``upright`` and
        ``tracking_error_deg`` (the imitative motion, balanced); with ``balance`` also ``balance``
        (motion → ``instructed`` and ``imitative``: the metrics of :func:`imitlab.balance.metrics`
        in physics and what the balance step did, ``knee_range_deg``, ``foot_lift_mm``; ``limits``:
        what the robot could not do, in words); ``seconds``; ``results`` (not JSON).
    """
    t0 = time.perf_counter()
    order = list(teacher) + list(student)
    motions, infos = _exercises(motions, infos, data, order, balance)
    person = {n: (infos or {}).get(n, {}).get("person") for n in order}
    bal_in = _balanced(motions, person, order, physics) if balance else {}
    shown = {n: Motion(n, motions[n].t, bal_in[n][0].q, JOINT_NAMES) for n in order} if balance else dict(motions)
    im = Imitator(**params)
    results = [im.imitate(shown[n], n) for n in order]
    out = {"order": order, "joints": list(JOINT_NAMES), "params": im.get_params(), "balance_step": bool(balance)}
    out.update(_reuse(results, student))
    out["aligned_distance_deg"] = _aligned(shown, teacher, student)
    if physics:
        out.update(_physics(motions, shown, results, order, person, bal_in))
    out["seconds"] = time.perf_counter() - t0
    out["results"] = results
    return CrossPersonReport(out)


def _exercises(motions, infos, data, order, balance):
    """The motions (read from ``data`` when None) and, for the balance step, their infos; a motion the
    experiment needs and does not have is a one-line DataError saying why."""
    skipped, source = {}, None
    if motions is None:
        motions, infos, skipped, _ = load_exercises(data)
        source = data_source(data)
    elif balance and infos is None:
        try:
            infos = load_exercises(data)[1]
        except DataError:
            infos = {}
    missing = [n for n in order if n not in motions]
    if missing:
        if source is None:
            raise HumanDataError(f"no motions {missing}; have {sorted(motions)}")
        why = [skipped[n].split(": ", 1)[-1] if n in skipped else
               f"no {_exercise(n)} segment in {n.split('_', 1)[1]}_labels10fps.txt" for n in missing]
        raise HumanDataError(f"cannot run the experiment without {', '.join(missing)}: {'; '.join(why)}",
                             source=source)
    return motions, infos


def _balanced(motions, person, order, physics) -> dict:
    """Each motion balanced (:mod:`imitlab.balance`): name → (Balanced, SimResult or None); with physics
    performed, balanced again where the robot fell."""
    from .balance import balance as balance_step
    from .balance import balance_and_perform

    if physics:
        runs = balance_and_perform([(motions[n].t, motions[n].q, person[n]) for n in order])
    else:
        runs = [(balance_step(motions[n].t, motions[n].q, person[n]), None) for n in order]
    return dict(zip(order, runs, strict=True))


def _reuse(results, student) -> dict:
    """Table II across people: decisions, errors, costs, from scratch, what the student reused."""
    out = {"table": {r.name: [str(r.decisions[j]) for j in JOINT_NAMES] for r in results},
           "errors_deg": {r.name: {j: round(float(r.errors_deg[j]), 6) for j in JOINT_NAMES} for r in results},
           "learning_cost": {r.name: int(r.learning_cost) for r in results}}
    out["total_cost"] = int(sum(out["learning_cost"].values()))
    out["scratch"] = {"total_cost": len(JOINT_NAMES) * len(results),
                      "errors_deg": {r.name: {j: round(float(r.learned_errors_deg[j]), 6) for j in JOINT_NAMES}
                                     for r in results}}
    out["summed_error"] = float(sum(sum(e.values()) for e in out["errors_deg"].values()))
    out["scratch"]["summed_error"] = float(sum(sum(e.values()) for e in out["scratch"]["errors_deg"].values()))
    out["familiar"] = {r.name: {j: str(r.joints[j].source) for j in JOINT_NAMES if not r.joints[j].learned}
                       for r in results if r.name in student}
    return out


def _aligned(shown, teacher, student) -> dict:
    """Student motion → the teacher's same exercise and, per joint, :func:`aligned_distance`."""
    dist = {}
    for s in student:
        mates = [t for t in teacher if _exercise(t) == _exercise(s)]
        if mates:
            dist[s] = {"teacher": mates[0],
                       **{j: round(aligned_distance(shown[mates[0]], shown[s], j), 6) for j in JOINT_NAMES}}
    return dist


def _arms_only(q):
    """The angles with the legs held straight."""
    q = np.array(q, dtype=float)
    q[:, [k for k, n in enumerate(JOINT_NAMES) if "hip" in n or "knee" in n or "ankle" in n]] = 0.0
    return q


def _physics(motions, shown, results, order, person, bal_in) -> dict:
    """Every motion performed in MuJoCo: retargeted as it is and arms only; the instructed (balanced)
    and the imitative ones (balanced again, when ``bal_in`` holds the balance step's runs)."""
    from .sim import perform_many

    k = len(order)
    plain = perform_many([(motions[n].t, motions[n].q) for n in order]
                         + [(motions[n].t, _arms_only(motions[n].q)) for n in order], record_hz=50.0)
    retargeted, arms = zip(order, plain[:k], strict=True), zip(order, plain[k:], strict=True)
    out = {"upright_retargeted": {n: bool(s.upright) for n, s in zip(order, plain[:k], strict=True)},
           "max_tilt_retargeted_deg": {n: round(float(s.tilt_deg.max()), 3) for n, s in retargeted},
           "upright_arms_only": {n: bool(s.upright) for n, s in arms}}
    if bal_in:
        from .balance import balance_and_perform

        for r in results:
            if len(r.motion) != len(motions[r.name]):
                raise DataError(f"{r.name}: the imitative motion has {len(r.motion)} frames, "
                                f"the instructed {len(motions[r.name])}")
        bal_out = dict(zip(order, balance_and_perform([(r.motion.t, r.motion.q, person[r.name]) for r in results]),
                           strict=True))
        sims_in = [bal_in[n][1] for n in order]
        sims_out = [bal_out[n][1] for n in order]
        out["balance"] = {n: balance_summary(motions[n], bal_in[n], bal_out[n], person[n]) for n in order}
    else:
        sims = perform_many([(shown[n].t, shown[n].q) for n in order]
                            + [(r.motion.t, r.motion.q) for r in results], record_hz=50.0)
        sims_in, sims_out = sims[:k], sims[k:]
    out["upright_instructed"] = {n: bool(s.upright) for n, s in zip(order, sims_in, strict=True)}
    out["max_tilt_deg"] = {n: round(float(s.tilt_deg.max()), 3) for n, s in zip(order, sims_in, strict=True)}
    out["upright"] = {n: bool(s.upright) for n, s in zip(order, sims_out, strict=True)}
    out["tracking_error_deg"] = {n: round(float(s.tracking_error_deg), 6) for n, s in zip(order, sims_out, strict=True)}
    return out


def _side_range(q, joint):
    return max(float(np.ptp(q[:, JOINT_NAMES.index(f"{s}_{joint}")])) for s in "lr")


def balance_summary(retargeted, instructed, imitative, person) -> dict:
    """What the balance step did to one exercise and what it cost, as JSON.

    Parameters
    ----------
    retargeted : Motion
        The retargeted motion.
    instructed, imitative : (Balanced, SimResult)
        The balanced instructed and imitative motions and their performances.
    person : Person or None
    """
    from .balance import metrics

    out = {}
    for key, (b, s) in (("instructed", instructed), ("imitative", imitative)):
        mt = metrics(s.q, s.base, person, q_command=b.q)
        mt["upright"] = bool(s.upright)
        mt["knee_range_deg"] = round(_side_range(s.q, "knee"), 3)
        mt["step"] = {k: v for k, v in b.report.items()}
        out[key] = _rounded(mt)
    out["retargeted_knee_range_deg"] = round(_side_range(retargeted.q, "knee"), 3)
    if person is not None:  # the retargeted angles' own hands and feet (kinematics, torso upright: it falls in physics)
        upright = np.tile([0.0, 0.0, 0.2089, 1.0, 0.0, 0.0, 0.0], (len(retargeted.q), 1))
        ee = metrics(retargeted.q, upright, person)["end_effector_error_mm"]
        out["retargeted_end_effector_error_mm"] = {k: round(v, 3) for k, v in ee.items()}
    out["gait"] = gait(instructed[0].report, person)
    out["limits"] = balance_limits(instructed[0].report, out, person)
    if person is not None:
        from .balance import Robot
        from .following import following

        rob = Robot()
        out["following"] = following(out["instructed"], rob.arm_len["l"], rob.leg_len["l"])
        out["following_imitative"] = following(out["imitative"], rob.arm_len["l"], rob.leg_len["l"])
    return out


def gait(report, person) -> dict:
    """What the person's feet do and what the robot's do: ``person`` ``"steps"`` (each foot leaves the
    floor, flight at most :data:`imitlab.contacts.WALK_FLIGHT`: a walk, a march, knee raises), ``"jumps
    or runs"`` (more flight) or ``"stands"``; ``robot`` ``"steps"`` (its feet lift and land in turn) or
    ``"in place"`` (both feet down: a walk in place where the person steps)."""
    from .contacts import WALK_FLIGHT

    robot = "steps" if all(report["lifts"][s] > 0 for s in ("l", "r")) else "in place"
    if person is None:
        return {"person": None, "flight_share": None, "robot": robot}
    fl = float(report["flight_share"])
    lifts = all((~person.contact[s]).any() for s in ("l", "r"))
    kind = "jumps or runs" if fl > WALK_FLIGHT else ("steps" if lifts else "stands")
    return {"person": kind, "flight_share": round(fl, 4), "robot": robot}


def balance_limits(report, summary, person) -> list:
    """What the robot could not do of the person's exercise, in sentences."""
    notes = ["no waist: the torso is kept upright; the person's trunk bend is not reproduced"]
    if person is None:
        notes.append("no capture of the person: the feet stay down, only the angles and the CoM are followed")
        return notes
    from .contacts import WALK_FLIGHT

    fl = report["flight_share"]
    if summary.get("gait", {}).get("person") == "steps" and summary["gait"]["robot"] == "in place":
        notes.append("the person steps; the robot walks in place (both feet down): with a lifted foot it fell, "
                     "or the single supports were too short to move its weight across")
    if fl > WALK_FLIGHT:
        notes.append(f"both of the person's feet are off the floor in {100 * fl:.0f}% of the frames (a jump or a "
                     "run): the robot cannot jump (position servos, 1.6 kg), so it keeps both feet down there "
                     "and in the steps that begin or end in the air")
        if sum(report["lifts"].values()) == 0:
            notes.append("so the feet do not spread or step: the person moves them while in the air")
    if report.get("keep_feet_down"):
        notes.append("the feet were kept down throughout: with them lifting, the robot fell in physics")
    for s, name in (("l", "left"), ("r", "right")):
        if report["lifts"][s] and report["lift_delay_s"][s] > 0.02:
            notes.append(f"the {name} foot lifts {report['lift_delay_s'][s]:.2f} s after the person's on average: "
                         "the robot first moves its weight over the other foot (about 0.5 s)")
    kr, kb = summary["retargeted_knee_range_deg"], summary["instructed"]["knee_range_deg"]
    if kb < 0.9 * kr:
        notes.append(f"the knees move {kb:.0f}° of the person's {kr:.0f}°: the feet stay flat where they are, the "
                     "torso upright above them and at least 0.165 m high (the physics check counts a robot below "
                     "0.15 m fallen)")
    return notes


def _rounded(x, nd=3):
    if isinstance(x, dict):
        return {k: _rounded(v, nd) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_rounded(v, nd) for v in x]
    if isinstance(x, float):
        return round(x, nd)
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return _rounded(x.item(), nd)
    return x
