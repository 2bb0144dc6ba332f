"""Command line: ``python -m imitlab COMMAND``.

Commands: ``make-motions``, ``import-rcb``, ``export-rcb``, ``import-mocap``, ``import-video``, ``human``, ``imitate``,
``experiment``, ``orders``, ``sweep``, ``variants``.  Tables by default, one JSON object with ``--json``.
A bad option prints one line to stderr and exits with code 2.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from .errors import ImitlabError
from .joints import JOINT_NAMES
from .paper import MOTIONS


class CLIError(ImitlabError):
    """A bad option or input: printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CLIError(message)


def _order(text: str, universe=MOTIONS, what="--order") -> str:
    text = text.strip().upper()
    if not text:
        raise CLIError(f"{what} is empty")
    bad = [c for c in text if c not in universe]
    if bad:
        raise CLIError(f"unknown motion letter {bad[0]!r} in {text!r}: motions are {universe}")
    dup = [c for c in universe if text.count(c) > 1]
    if dup:
        raise CLIError(f"motion {dup[0]!r} is repeated in {text!r}")
    return text


def _number(text: str, what: str) -> float:
    from .motion import parse_number

    try:
        v = parse_number(text)
    except ValueError:
        raise CLIError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise CLIError(f"{what} must be a finite number, got {text!r}")
    return v


def _params(a, skip=()) -> dict:
    """The configuration the command line asks for: ``--preset`` (imitlab's defaults, or the paper's
    method as printed, :meth:`~imitlab.config.ImitatorConfig.paper`), then the fields given (``--states``
    …, see ``config.CLI_OPTIONS``), validated by :class:`~imitlab.config.ImitatorConfig`; a bad value
    names its option.  Returns every field."""
    from dataclasses import fields

    from .config import CLI_OPTIONS, ImitatorConfig

    base = ImitatorConfig.paper() if getattr(a, "preset", "defaults") == "paper" else ImitatorConfig()
    kinds = {f.name: type(f.default) for f in fields(ImitatorConfig)}
    out = base.to_dict()
    for opt, name in CLI_OPTIONS.items():
        text = getattr(a, opt.replace("-", "_"), None)
        if opt in skip or text is None:
            continue
        if kinds[name] is bool:
            out[name] = bool(text)
            continue
        v = _number(text, f"--{opt}")
        if kinds[name] is int:
            if v != int(v):
                raise CLIError(f"--{opt} must be an integer, got {text!r}")
            v = int(v)
        try:
            ImitatorConfig(**{name: v})
        except ValueError as exc:
            raise CLIError(f"--{opt}: {exc}") from None
        out[name] = v
    try:
        ImitatorConfig.from_dict(out)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    return out


def _model_args(p):
    from dataclasses import fields

    from .config import CLI_OPTIONS, ImitatorConfig

    p.add_argument("--preset", choices=("defaults", "paper"), default="defaults",
                   help="imitlab's defaults, or the paper's method as printed (ImitatorConfig.paper())")
    by_name = {f.name: f for f in fields(ImitatorConfig)}
    for opt, name in CLI_OPTIONS.items():
        f = by_name[name]
        if isinstance(f.default, bool):
            p.add_argument(f"--{opt}", action=argparse.BooleanOptionalAction, default=None,
                           help=f"{f.metadata['doc']} (default: the preset's)")
        else:
            p.add_argument(f"--{opt}", default=None, help=f"{f.metadata['doc']} (defaults {f.default:g})")


def _print_table2(t):
    order = t["order"]
    w = max(len(j) for j in JOINT_NAMES) + 4
    print("Table II: motion knowledge learning and reuse (order " + order + ")")
    print(" " * w + "".join(f"{m:>8}" for m in order))
    for k, j in enumerate(JOINT_NAMES):
        print(f"{k + 1:>2} {j:<{w - 3}}" + "".join(f"{t['table'][m][k]:>8}" for m in order))
    print(f"{'learning cost':<{w}}" + "".join(f"{t['learning_cost'][m]:>8}" for m in order)
          + f"   total {t['total_cost']}")
    print("\nFig. 7: motion error of the driving joints (deg)")
    for f in t["table2"]["fig7"]:
        kind = "modified" if f["modified"] else "learned "
        print(f"  {f['motion']}{f['joint_number']:<3} {f['joint']:<18} {f['decision']:<6} {kind} "
              f"{f['error_deg']:6.2f}   (learned: {f['learned_error_deg']:.2f})")
    if "upright" in t and all(u is not None for u in t["upright"].values()):
        print("\nPhysics check (imitative motions in MuJoCo): "
              + ", ".join(f"{m} {'upright' if u else 'FELL'}" for m, u in t["upright"].items()))


def cmd_experiment(a):
    """``experiment``: the paper's experiment (§IV-A) in one run: Table II, Fig. 7 and the physics check.

    Imitates the motions in ``--order`` with the configuration given by the model options
    (``--states`` …); with ``--verify``, verified reuse and its extra cost.  Prints the tables, or
    with ``--json`` one object (keys in docs/developer.md).
    """
    from . import experiments

    order = _order(a.order)
    params = _params(a)
    if a.stand and not params.get("verify"):
        raise CLIError("--stand relearns modified joints until the motion stands: it needs the check (--verify)")
    t0 = time.perf_counter()
    report = experiments.experiment(order, stand=bool(a.stand), physics=not a.no_physics, **params)
    out = report.replace(seconds=time.perf_counter() - t0)  # the whole command, as before
    if a.json:
        print(json.dumps(out.to_json(), sort_keys=True))
    else:
        _print_table2(out)
        print(f"\n{out['paper_agreement']} of {17 * len(order)} cells equal the paper's Table II")
        if "extra_cost" in out:
            print(f"verified reuse (tolerance {params['tolerance_deg']:g} deg): cost {out['total_cost']}, "
                  f"{out['extra_cost']} more than without verification ({out['unverified_cost']}); largest "
                  f"modified error {out['max_modified_error_deg']:.2f} deg")
        print(f"\n({out['seconds']:.2f} s)")


def cmd_orders(a):
    """``orders``: every learning order of ``--motions`` (Table III for ABDG, all 5040 for A–G), the
    cost–error Pareto front, the least-cost orders and the precedence rules they all obey."""
    from . import experiments

    motions = MOTIONS if a.motions.lower() == "all" else _order(a.motions, what="--motions")
    if len(motions) < 2:
        raise CLIError("--motions needs at least two motions")
    if a.top < 1:
        raise CLIError(f"--top must be at least 1, got {a.top}")
    res = experiments.all_orders(names=motions, **_params(a))
    if a.json:  # (the JSON leaves out the ranking ``top``, which the table below prints)
        print(json.dumps({k: v for k, v in res.to_json().items() if k != "top"}, sort_keys=True))
        return
    print(f"{len(res['orders'])} orders of {motions}: cost and summed error")
    for o in sorted(res["orders"], key=lambda o: (o["cost"], o["error"]))[: a.top]:
        print(f"  {o['order']}  cost {o['cost']:>3}  error {o['error']:8.1f}")
    print("Pareto front: " + ", ".join(f"{o['order']} ({o['cost']}, {o['error']:.0f})" for o in res["pareto"]))
    print(f"least cost {min(o['cost'] for o in res['orders'])}: {len(res['best_cost'])} orders; "
          "they all have " + (", ".join(res["rules"]) or "no precedence in common"))
    print(f"(search {res['seconds'] * 1000:.0f} ms, pieces {res['seconds_pieces']:.2f} s)")


def cmd_sweep(a):
    """``sweep``: Table II's cost and errors for each value of one numeric parameter (``--param``,
    ``--values``), optionally in ``--jobs`` processes."""
    from . import experiments

    if a.param not in experiments.PARAM_NAMES:
        raise CLIError(f"--param must be one of {', '.join(sorted(experiments.PARAM_NAMES))}, got {a.param!r}")
    vals = []
    for v in a.values.split(","):
        x = _number(v, "--values")
        if a.param in ("states", "levels"):
            if x != int(x) or x < (2 if a.param == "levels" else 1):
                least = 2 if a.param == "levels" else 1
                raise CLIError(f"--values for {a.param} must be integers >= {least}, got {v!r}")
            x = int(x)
        vals.append(x)
    if a.jobs < 1:
        raise CLIError(f"--jobs must be at least 1, got {a.jobs}")
    params = _params(a, skip=(a.param,))
    t0 = time.perf_counter()
    rows = experiments.sweep(a.param, vals, n_jobs=a.jobs, progress=not a.json, **params)
    if a.json:
        print(json.dumps({"param": a.param, "rows": rows, "seconds": time.perf_counter() - t0}, sort_keys=True))
        return
    print(f"{a.param:>10} {'cost':>6} {'summed err':>11} {'mean modified err':>18}")
    for r in rows:
        print(f"{r['value']:>10} {r['total_cost']:>6} {r['summed_error']:>11.1f} {r['mean_modified_error_deg']:>18.2f}")


def cmd_imitate(a):
    """``imitate``: imitate one motion CSV, optionally against a knowledge directory (read, imitate,
    merge and save under the directory's lock); writes the imitative motion with ``--out``."""
    from .imitator import Imitator
    from .knowledge import KnowledgeError, MotionKnowledge, knowledge_lock
    from .motion import MotionFormatError, load_motion

    _check_out(a.out, "--out")
    if a.knowledge and Path(a.knowledge).exists() and not Path(a.knowledge).is_dir():
        raise CLIError(f"--knowledge {a.knowledge}: not a directory")
    try:
        m = load_motion(a.motion, joints=None)
    except MotionFormatError as exc:
        raise CLIError(str(exc)) from None
    params = _params(a)
    # one step for other processes: read, imitate, merge and write under the directory's lock
    with knowledge_lock(a.knowledge) if a.knowledge else _no_lock():
        kb = None
        if a.knowledge and (Path(a.knowledge) / "manifest.json").exists():
            try:
                kb = MotionKnowledge.load(a.knowledge)
            except KnowledgeError as exc:
                raise CLIError(str(exc)) from None
        try:
            im = Imitator(**params, knowledge=kb)
            r = im.imitate(m, a.name or m.name)
        except ValueError as exc:
            raise CLIError(f"{a.motion}: {exc}") from None
        if a.knowledge:
            im.knowledge.save(a.knowledge)
    if a.out:
        r.motion.save_csv(a.out)
    out = {"motion": r.name, "decisions": r.notation, "errors_deg": r.errors_deg,
           "log_likelihoods": r.log_likelihoods, "learning_cost": r.learning_cost}
    if a.json:
        print(json.dumps(out, sort_keys=True))
    else:
        for j in r.joints:
            print(f"{j:<18} {r.notation[j]:<10} err {r.errors_deg[j]:6.2f} deg")
        print(f"learning cost {r.learning_cost}")


def cmd_make_motions(a):
    """``make-motions``: perform the Radio Gymnastics choreography in physics and record A–G as CSV,
    bit for bit as shipped (seeded)."""
    from .gymnastics import make_all

    if a.out and Path(a.out).exists() and not Path(a.out).is_dir():
        raise CLIError(f"--out {a.out}: not a folder")
    rep = make_all(a.out)
    for s, v in rep.items():
        print(f"{s}: {v['duration_s']:.2f} s, {v['frames']} frames, upright {v['upright']}, "
              f"tilt max {v['max_tilt_deg']:.1f} deg, tracking {v['tracking_error_deg']:.2f} deg")


def cmd_import_rcb(a):
    """``import-rcb``: play a Kondo RCB-3 file with the player model and write its joint angles as a
    motion CSV at ``--rate``."""
    from .io.rcb import MAX_RATE_HZ, RCBFormatError, read_rcb

    rate = _number(a.rate, "--rate")
    if not 0 < rate <= MAX_RATE_HZ:
        raise CLIError(f"--rate must be in (0, {MAX_RATE_HZ:g}] Hz, got {a.rate!r}")
    hold = _number(a.button_hold, "--button-hold")
    if hold < 0:
        raise CLIError(f"--button-hold must be >= 0 s, got {a.button_hold!r}")
    out = Path(a.out) if a.out else Path(a.file).with_suffix(".csv")
    _check_out(out, "--out")
    try:
        m = read_rcb(a.file, rate_hz=rate, button_hold_s=hold)
    except RCBFormatError as exc:
        raise CLIError(str(exc)) from None
    m.save_csv(out)
    print(f"{a.file} -> {out}: {len(m)} frames, {m.duration:.2f} s")


def _check_writable(path, option):
    """:func:`_check_out`, and a file can be made in the folder it goes into (or in the nearest one
    that exists, where the missing ones will be made): tried with a temporary file."""
    import tempfile

    _check_out(path, option)
    p = Path(path).absolute()
    folder = next((q for q in p.parents if q.exists()), None)
    if folder is None:
        return
    try:
        tempfile.TemporaryFile(dir=folder).close()
    except OSError as exc:
        raise CLIError(f"{option} {path}: cannot write into {folder}: {exc.strerror or exc}") from None


def _mocap_options(a):
    """import-mocap's options, checked before anything is read: (cutoff, up, forward)."""
    from .bodyframe import parse_axis
    from .io.mocap import LABEL_NAMES

    suffix = Path(a.file).suffix.lower()
    if suffix == ".amc" and not a.asf:
        raise CLIError(f"{a.file}: an AMC file needs its skeleton: pass --asf FILE.asf")
    if suffix != ".amc" and a.asf:
        raise CLIError(f"--asf {a.asf}: only an AMC file takes a skeleton; {a.file} is not one")
    if bool(a.labels) != bool(a.segment):
        raise CLIError("--labels and --segment go together")
    if a.segment and a.segment not in LABEL_NAMES.values():
        raise CLIError(f"--segment must be one of {', '.join(LABEL_NAMES.values())}, got {a.segment!r}")
    cutoff = _number(a.cutoff, "--cutoff")
    if not 0 < cutoff < 25:
        raise CLIError(f"--cutoff must be in (0, 25) Hz (below half the 50 Hz output), got {a.cutoff!r}")
    if a.skeleton_map and not Path(a.skeleton_map).is_file():
        raise CLIError(f"--skeleton-map {a.skeleton_map}: no such file")
    try:
        up = parse_axis(a.up, signed=False, option="--up") if a.up else None
        forward = parse_axis(a.forward, signed=True, option="--forward") if a.forward else None
    except ImitlabError as exc:
        raise CLIError(str(exc)) from None
    return cutoff, up, forward


def _segment(a, clip):
    """The longest run of ``--segment`` inside the motion, or None without ``--labels``."""
    from .io.mocap import label_segments, read_labels

    if not a.segment:
        return None
    segs = [s for s in label_segments(read_labels(a.labels)) if s["name"] == a.segment]
    inside = [{**s, "t1": min(s["t1"], clip.duration)} for s in segs if s["t0"] < clip.duration]
    if not inside:
        runs = "its run starts" if len(segs) == 1 else f"its {len(segs)} runs start"
        where = f"; {runs} after the motion ends ({clip.duration:.1f} s)" if segs else ""
        raise CLIError(f"{a.labels}: no {a.segment} segment inside the motion{where}")
    return max(inside, key=lambda s: s["t1"] - s["t0"])


def _read_person(a, cutoff, up, forward):
    """Read, find the person's frame, drop the calibration frames, retarget and cut:
    (clip, frame, dropped, retargeted, motion, report, info)."""
    from .bodyframe import person_frame
    from .calibration import calibration_frames
    from .cycles import rhythmic_motion
    from .io.mocap import SkeletonMap, load_mocap
    from .retarget import retarget

    smap = SkeletonMap.load(a.skeleton_map) if a.skeleton_map else None
    clip = load_mocap(a.file, a.asf, skeleton_map=smap)
    if clip.missing_roles() is None:
        frame = person_frame(clip, up=up, forward=forward)
        dropped = calibration_frames(clip, frame)
        clip = clip.frames(dropped) if dropped else clip
    else:
        frame, dropped = None, 0  # retarget names the missing roles
    seg = _segment(a, clip)
    ret = retarget(clip, cutoff_hz=cutoff, frame=frame)
    if seg is None:
        return clip, ret.info["frame"], dropped, ret, ret.motion, ret.report, None
    m, info = rhythmic_motion(ret, seg["t0"], seg["t1"], name=f"{clip.name}_{a.segment}")
    return clip, ret.info["frame"], dropped, ret, m, info["report"], info


def cmd_import_mocap(a):
    """``import-mocap``: retarget human motion capture (AMC with ``--asf``, or BVH) onto the robot and
    write a motion CSV; with ``--labels`` and ``--segment``, the labelled exercise as a rhythmic motion.
    A motion the robot does not follow is refused (``--accept-poor-following`` keeps it)."""
    cutoff, up, forward = _mocap_options(a)
    name = Path(a.file).stem + (f"_{a.segment}" if a.segment else "")
    out = Path(a.out) if a.out else Path(f"{name}.csv")
    _check_writable(out, "--out")
    try:
        clip, frame, dropped, ret, m, rep, info = _read_person(a, cutoff, up, forward)
    except ImitlabError as exc:
        raise CLIError(str(exc)) from None
    m, bal, verdict = _balance_import(clip, m, info, frame, balanced=not a.no_balance)
    if not verdict["follows"] and not a.accept_poor_following:
        from .following import refusal

        raise CLIError(refusal(str(a.file), verdict))
    try:
        m.save_csv(out)
    except OSError as exc:
        raise CLIError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    report = {"frames": len(m), "rate_hz": float(m.rate_hz), "period_s": info and info["period_s"],
              "cycles": info and info["cycles"], "skeleton_map": clip.skeleton_map, "clipped": rep["clipped"],
              "max_speed_deg_s": rep["max_speed_deg_s"], "max_jump_deg": rep["max_jump_deg"],
              "bent_against": ret.report["bent_against"], "out": str(out), "balance": bal,
              "frame": frame.to_dict(), "calibration_frames": dropped, "following": verdict}
    if a.json:
        print(json.dumps(report, sort_keys=True))
        return
    _print_import(a, out, m, info, rep, ret.report["bent_against"], bal, report)


def _print_import(a, out, m, info, rep, against, bal, report):
    cycles = info and info["cycles"]
    print(f"{a.file} -> {out}: {len(m)} frames at {m.rate_hz:.4g} Hz ({m.duration:.2f} s)"
          + (f", {cycles} cycles of {info['period_s']:.3f} s" if cycles else ""))
    fr = report["frame"]
    print(f"the person's frame: up {fr['up']} ({fr['up_from']}), facing {fr['forward']} at rest "
          f"({fr['forward_from']}), "
          f"upright in {100 * fr['upright_share']:.0f}% of the frames; calibration frames dropped: "
          f"{report['calibration_frames']}")
    clipped = {j: v for j, v in rep["clipped"].items() if v > 0}
    print("clipped at the limits: " + (", ".join(f"{j} {100 * v:.0f}%" for j, v in clipped.items()) or "none"))
    fast = [j for j, v in rep["max_speed_deg_s"].items() if v > rep["servo_max_speed_deg_s"]]
    print(f"faster than the servo ({rep['servo_max_speed_deg_s']:.0f} deg/s): " + (", ".join(fast) or "none"))
    print(f"largest frame-to-frame jump {rep['max_jump_deg']:.2f} deg ({rep['max_jump_joint']})")
    bent = {j: v for j, v in against.items() if v > 0}
    print("bent against the person's side (the robot has no upper-arm rotation): "
          + (", ".join(f"{j} {100 * v:.1f}%" for j, v in bent.items()) or "none"))
    v = report["following"]
    print(f"following: {'yes' if v['follows'] else 'NO'} (worst {v['worst']} {v['worst_error_mm']:.0f} mm; bounds "
          f"hands {v['bounds']['hand_mm']:.0f} mm, feet {v['bounds']['foot_mm']:.0f} mm, tilt "
          f"{v['bounds']['tilt_deg']:.0f} deg)")
    if bal:
        print(f"retargeted only: {'upright' if bal['upright_retargeted'] else 'FELL'} "
              f"(tilt {bal['max_tilt_retargeted_deg']:.0f} deg); balanced (the CSV):")
        _print_balance({m.name: bal})


def cmd_import_video(a):
    """``import-video``: a video of a person exercising → landmarks → the robot's rhythmic motion, balanced
    and performed, then imitated on top of the CMU excerpt's knowledge; writes the balanced motion CSV."""
    import os

    from .io.video import VideoError
    from .retarget import RetargetError
    from .video_instructor import imitate_video

    seg = None
    if a.segment_seconds:
        seg = tuple(_number(x, "--segment-seconds") for x in a.segment_seconds)
        if not 0 <= seg[0] < seg[1]:
            raise CLIError(f"--segment-seconds {a.segment_seconds[0]} {a.segment_seconds[1]}: needs 0 <= A < B")
    out = Path(a.out) if a.out else Path(f"{Path(a.file).stem}.csv")
    _check_writable(out, "--out")
    from tqdm.auto import tqdm

    stream = os.fdopen(os.dup(sys.stderr.fileno()), "w")  # the real stderr: the reader quiets file descriptor 2
    with stream, tqdm(total=None, desc="landmarks", unit="frame", file=stream, disable=None, leave=False) as bar:
        def progress(done, total):
            bar.total = total
            bar.update(done - bar.n)

        try:
            res = imitate_video(a.file, segment=seg, progress=progress)
        except (VideoError, RetargetError) as exc:
            raise CLIError(str(exc)) from None
    objs = res.pop("objects")
    try:
        objs["shown"].save_csv(out)
    except OSError as exc:
        raise CLIError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    res["out"] = str(out)
    if a.json:
        print(json.dumps(res, sort_keys=True))
        return
    v, f, ins = res["video"], res["following"], res["instructed"]
    print(f"{a.file} -> {out}: {res['frames']} frames at {res['rate_hz']:g} Hz, {res['cycles']} cycles of "
          f"{res['period_s']:.3f} s (video {v['frames']} frames, a pose in {100 * v['pose_found_share']:.0f}%, "
          f"every landmark seen in {100 * v['landmarks_seen_share']:.0f}%)")
    print("retargeted: within the joint limits; slowed to the servo's speed: "
          + (", ".join(f"{j} {n} frames" for j, n in res["retargeted"]["slowed_frames"].items()) or "none"))
    print(f"balanced: {'stands' if ins['upright'] else 'FELL'} (retargeted only: "
          f"{'stands' if ins['upright_retargeted'] else 'falls'}); follows the person: "
          + ("yes" if f["follows"] else "NO, " + "; ".join(f["why"])) + f" (worst {f['worst']} {f['worst_mm']} mm)")
    print(f"imitated after learning {len(res['knowledge'])} CMU exercises: learning cost {res['learning_cost']} of "
          f"{len(JOINT_NAMES)}; familiar: " + (", ".join(f"{j} <- {s}" for j, s in res["familiar"].items()) or "none"))
    print(f"imitative motion {'stands' if res['imitative']['upright'] else 'FELL'}; "
          f"{res['seconds']['total']:.1f} s ({res['seconds']['pose']:.1f} s for the landmarks)")


def _balance_import(clip, m, info, frame, *, balanced=True):
    """The balance step on an imported motion, performed in MuJoCo, and the following verdict:
    (the balanced Motion, its report, the verdict).  Without the balance step the verdict is on the
    retargeted angles' kinematics (the torso upright)."""
    from . import human
    from .balance import Robot, balance_and_perform, metrics, person_from_clip, rhythmic_clip_times
    from .following import following
    from .motion import Motion
    from .sim import perform_many

    periodic = info is not None
    t_clip = rhythmic_clip_times(info, len(m)) if periodic else m.t
    person = person_from_clip(clip, t_clip, frame=frame)
    rob = Robot()
    if not balanced:
        upright = np.tile([0.0, 0.0, rob.sole_height, 1.0, 0.0, 0.0, 0.0], (len(m.q), 1))
        return m, None, following(metrics(m.q, upright, person, robot=rob), rob.arm_len["l"], rob.leg_len["l"])
    (b, s), = balance_and_perform([(m.t, m.q, person)], robot=rob, periodic=periodic)
    plain = perform_many([(m.t, m.q)], record_hz=m.rate_hz)[0]
    summary = human.balance_summary(m, (b, s), (b, s), person)
    out = {"upright_retargeted": bool(plain.upright), "max_tilt_retargeted_deg": round(float(plain.tilt_deg.max()), 3),
           "instructed": summary["instructed"], "retargeted_knee_range_deg": summary["retargeted_knee_range_deg"],
           "limits": summary["limits"], "gait": summary["gait"]}
    return Motion(m.name, m.t, b.q, m.joint_names), out, summary["following"]


def cmd_human(a):
    """``human``: a person as the instructor: learn subject 13's exercises, imitate subject 14's, and
    report reuse across people (docs/mocap.md)."""
    from . import human
    from .imitator import Decision

    try:
        res = human.cross_person(data=a.data, physics=not a.no_physics)
    except ImitlabError as exc:  # a missing folder or segment (DataError), a malformed file (FormatError)
        raise CLIError(str(exc)) from None
    if a.json:
        print(json.dumps(res.to_json(), sort_keys=True))
        return
    order = res["order"]

    def short(name):
        ex, tr = name.split("_", 1)
        return {"JumpJack": "JJ", "KneeRaise": "KR", "Squat": "SQ", "Jog": "JG"}.get(ex, ex[:2]) + tr

    print("Reuse across people: 'learn', or '<' the motion the joint was modified from")
    print(" " * 18 + "".join(f"{short(m):>10}" for m in order))
    for k, j in enumerate(res["joints"]):
        row = [res["table"][m][k] for m in order]
        cells = [("learn" if dec.learned else "<" + short(dec.source)) for dec in map(Decision.parse, row)]
        print(f"{j:<18}" + "".join(f"{c:>10}" for c in cells))
    print(f"{'learning cost':<18}" + "".join(f"{res['learning_cost'][m]:>10}" for m in order))
    print(f"{'summed error':<18}" + "".join(f"{sum(res['errors_deg'][m].values()):>10.1f}" for m in order))
    print(f"total cost {res['total_cost']} (from scratch {res['scratch']['total_cost']})")
    if "upright" in res:
        print("physics (retargeted only): "
              + ", ".join(f"{short(m)} {'upright' if u else 'FELL'}" for m, u in res["upright_retargeted"].items()))
        print("physics (instructed): "
              + ", ".join(f"{short(m)} {'upright' if u else 'FELL'}" for m, u in res["upright_instructed"].items()))
        print("physics (imitative): "
              + ", ".join(f"{short(m)} {'upright' if u else 'FELL'}" for m, u in res["upright"].items()))
    if "balance" in res:
        _print_balance(res["balance"])


def _print_balance(bal):
    """The balance step's metrics, one row per exercise (instructed, in physics), and its limits."""
    print(f"\nbalance step (instructed motion, physics): {'exercise':<16} end-effector error mm (hands, feet) | "
          "skating mm/s | clipped | tilt deg | CoM margin mm | knee range deg | foot lift mm")
    for n, b in bal.items():
        m = b["instructed"]
        ee = m.get("end_effector_error_mm")
        hands = f"{(ee['l_hand'] + ee['r_hand']) / 2:5.0f}" if ee else "    -"
        feet = f"{(ee['l_foot'] + ee['r_foot']) / 2:4.0f}" if ee else "   -"
        print(f"  {n:<16} {'upright' if m['upright'] else 'FELL':<7} {hands} {feet} | "
              f"{m['foot_skating_mm_s']['mean']:5.1f} | {100 * m['clipped_share']:4.0f}% | {m['max_tilt_deg']:5.1f} | "
              f"{m['com_margin_mm']['min']:5.1f} | {m['knee_range_deg']:4.0f} of "
              f"{b['retargeted_knee_range_deg']:4.0f} | "
              f"{max(m['foot_lift_mm'].values()):5.1f}")
        for note in b["limits"]:
            print(f"      - {note}")


def _factors(text, what):
    """A comma-separated list of positive factors (``--tempo 0.8,1.25``)."""
    parts = [p.strip() for p in str(text).split(",")]
    if not parts or not all(parts):
        raise CLIError(f"{what} takes comma-separated factors such as 0.8,1.25, got {text!r}")
    out = []
    for p in parts:
        v = _number(p, what)
        if not 0.25 <= v <= 4:
            raise CLIError(f"{what} factors must be between 0.25 and 4, got {p!r}")
        out.append(v)
    return out


def cmd_variants(a):
    """Learn A–G in order, then imitate faster, slower, larger or smaller performances of each.

    Without ``--tempo`` and ``--amplitude``: the four default variants (tempo ×0.8 and ×1.25,
    amplitude ×0.9 and ×1.1).  With one of them: those factors, the other at 1.  With both: every
    combination.  Per variant the driving joints still familiar, the modified errors (eq. 16) and
    the motion each joint was modified from."""
    from . import experiments

    params = _params(a)
    if a.natural:
        if a.tempo is not None or a.amplitude is not None:
            raise CLIError("--natural runs its own variants; give it without --tempo and --amplitude")
        return _natural(experiments.natural_variants(**params), a.json)
    tempos = _factors(a.tempo, "--tempo") if a.tempo is not None else None
    amps = _factors(a.amplitude, "--amplitude") if a.amplitude is not None else None
    if tempos is None and amps is None:
        variants = list(experiments.DEFAULT_VARIANTS)
    else:
        variants = [(t, m) for t in (tempos or [1.0]) for m in (amps or [1.0])]
    res = experiments.reuse_variants(variants=variants, **params)
    if a.json:
        print(json.dumps(res, sort_keys=True))
        return
    print(f"Variants of the motions after learning {res['order']}: driving joints familiar, modified error (eq. 16)")
    for v in res["variants"]:
        worst = sorted(v["modified_errors_deg"].items(), key=lambda kv: -kv[1])[:3]
        print(f"  {v['label']:<34} familiar {v['familiar']:>2}/{v['driving']:<2} "
              f"max {v['max_error_deg']:5.2f} deg  median {v['median_error_deg']:5.2f}  over 4: {v['over_4']}"
              + ("   worst: " + ", ".join(f"{k} {e:.2f} (from {v['sources'][k]})" for k, e in worst) if worst else ""))


def _natural(res, as_json: bool):
    if as_json:
        print(json.dumps(res, sort_keys=True))
        return
    print(f"Natural variation after learning {res['order']}: driving joints recognised (familiar), reused "
          "(kept after the check) and the largest reused error (eq. 16, deg)")
    for v in res["variants"] + [{"label": f"{len(res['random']['seeds'])} random motions (should be unfamiliar)",
                                 **res["random"]}]:
        print(f"  {v['label']:<38} familiar {v['familiar']:>3}/{v['driving']:<3} reused {v['reused']:>3} "
              f"({v['reused_fraction']:6.1%})  max {v['max_reused_error_deg']:5.2f}  relearned by the check "
              f"{v['rejected']}")
    t = res["totals"]
    print(f"  all variants: familiar {t['familiar_fraction']:.1%}, reused {t['reused_fraction']:.1%}, largest reused "
          f"error {t['max_reused_error_deg']:.2f} deg; random motions familiar {t['random_familiar_fraction']:.1%}")
    for s, v in res["leave_one_out"].items():
        print(f"  {s} after the others: familiar {v['familiar']}/{v['driving']}, reused {v['reused']}, "
              f"largest modified error {v['max_modified_error_deg']:.2f} deg")


def cmd_export_rcb(a):
    """``export-rcb``: keyframe a motion CSV into an RCB-3 file and report how closely the file plays
    it back, against the bounds no RCB file can beat."""
    from .io.rcb import export_rcb
    from .motion import MotionFormatError, load_motion

    tol = _number(a.tolerance, "--tolerance")
    if tol <= 0:
        raise CLIError(f"--tolerance must be > 0 deg, got {a.tolerance!r}")
    out = Path(a.out) if a.out else Path(a.motion).with_suffix(".RCB")
    _check_out(out, "--out")
    try:
        m = load_motion(a.motion, joints=None)
    except MotionFormatError as exc:
        raise CLIError(str(exc)) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        _, plan = export_rcb(m, out, tol_deg=tol)
    except ValueError as exc:
        raise CLIError(f"{a.motion}: {exc}") from None
    print(f"{a.motion} -> {out}: {plan.summary(m.name)}")


MODEL = "the model's options"
JSON = ("--json", {"action": "store_true"})

#: Every command of ``python -m imitlab``: its name, help, the function that runs it and its arguments, each
#: ``(flags..., add_argument keywords)``; :data:`MODEL` stands for the model's options (:func:`_model_args`),
#: :data:`JSON` for ``--json``.
COMMANDS = (
    ("experiment", "Table II / Fig. 7 for one order, with the physics check", cmd_experiment, (
        ("--order", dict(default=MOTIONS)),
        MODEL,
        ("--no-physics", dict(action="store_true", help="skip the MuJoCo check")),
        ("--stand", dict(action="store_true", help="with the check: perform each imitative motion in physics and "
                         "relearn its modified joints, largest error first, until it stands")),
        JSON,
    )),
    ("orders", "every learning order: cost, error, Pareto front", cmd_orders, (
        ("--motions", dict(default="ABDG", help="letters, or 'all' (default ABDG, Table III)")),
        MODEL,
        ("--top", dict(type=int, default=10)),
        JSON,
    )),
    ("sweep", "cost and error as functions of N, N_q or Th", cmd_sweep, (
        ("--param", dict(required=True, help="states, levels or threshold")),
        ("--values", dict(required=True, help="comma-separated values")),
        MODEL,
        ("--jobs", dict(type=int, default=2)),
        JSON,
    )),
    ("imitate", "imitate one motion CSV, learning into or reusing --knowledge DIR", cmd_imitate, (
        ("motion",),
        ("--knowledge", dict(help="knowledge directory (created if missing)")),
        ("--out", dict(help="write the imitative motion CSV here")),
        ("--name", dict(help="the motion's label (default: file stem)")),
        MODEL,
        JSON,
    )),
    ("make-motions", "regenerate data/motions/radio_gymnastics (seeded)", cmd_make_motions, (
        ("--out", dict(help="folder (default data/motions/radio_gymnastics)")),
    )),
    ("import-rcb", "convert a Kondo RCB-3 file to CSV", cmd_import_rcb, (
        ("file",),
        ("--out",),
        ("--rate", dict(default="100", help="sample rate, Hz (100)")),
        ("--button-hold", dict(default="10", help="seconds the RC button is held (10)")),
    )),
    ("import-mocap", "retarget human motion capture (AMC + ASF, or BVH) to a motion CSV", cmd_import_mocap, (
        ("file", dict(help="FILE.amc or FILE.bvh")),
        ("--asf", dict(help="the skeleton of an AMC file")),
        ("--labels", dict(help="exercise labels at 10 fps (CMU mocap6dataset format)")),
        ("--segment", dict(help="exercise to cut: JumpJack, Jog, Squat, KneeRaise, ArmCircle, Twist, ...")),
        ("--out", dict(help="motion CSV (default ./<name>.csv)")),
        ("--no-balance", dict(action="store_true", help="write the retargeted angles as they are (no balance step, no "
                              "physics)")),
        ("--skeleton-map", dict(help="JSON bone name -> role map (default: the built-in CMU, Mixamo and "
                                "Hips/Chest/LeftShoulder/... maps, chosen automatically; docs/mocap.md)")),
        ("--cutoff", dict(default="8", help="low-pass cut-off, Hz (8); below half the capture rate")),
        ("--up", dict(help="the file's vertical axis, x, y or z (default: found from the person)")),
        ("--forward", dict(help="where the person faces in the rest pose, +x, -y, ... (default: from the feet)")),
        ("--accept-poor-following", dict(action="store_true", help="write the motion even where the robot does not "
                                         "follow the person (docs/mocap.md)")),
        JSON,
    )),
    ("import-video", "a video of one person exercising -> the robot imitates it (CPU, offline)", cmd_import_video, (
        ("file", dict(help="FILE.mp4, .mov, .webm or .avi")),
        ("--segment-seconds", dict(nargs=2, metavar=("A", "B"), help="read only seconds A to B of the video")),
        ("--out", dict(help="the balanced motion CSV (default ./<name>.csv)")),
        JSON,
    )),
    ("human", "reuse across people: learn subject 13's exercises, imitate subject 14's", cmd_human, (
        ("--data", dict(help="CMU folder (default ../shared/mocap/cmu, else the excerpt in data/mocap/cmu)")),
        ("--no-physics", dict(action="store_true", help="skip the MuJoCo check")),
        JSON,
    )),
    ("variants", "faster, slower, larger, smaller A-G: still familiar, and how close?", cmd_variants, (
        ("--tempo", dict(help="comma-separated tempo factors (>1 faster), e.g. 0.8,1.25")),
        ("--amplitude", dict(help="comma-separated amplitude factors about each joint's mean, e.g. 0.9,1.1")),
        ("--natural", dict(action="store_true", help="natural variation: late starts, cyclic shifts, uneven tempo, "
                           "performances again, noise; random motions; each motion against knowledge that lacks it")),
        MODEL,
        JSON,
    )),
    ("export-rcb", "write a motion CSV as a keyframed RCB-3 file", cmd_export_rcb, (
        ("motion",),
        ("--out",),
        ("--tolerance", dict(default="1", help="keyframe angle tolerance, deg (1)")),
    )),
)


def build_parser():
    """The command line, built from :data:`COMMANDS`."""
    p = _Parser(prog="python -m imitlab", description="imitlab: imitation by motion knowledge learning and reuse")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    for name, help_text, fn, arguments in COMMANDS:
        c = sub.add_parser(name, help=help_text)
        for arg in arguments:
            if arg is MODEL:
                _model_args(c)
            else:
                flags, kw = (arg[:-1], arg[-1]) if isinstance(arg[-1], dict) else (arg, {})
                c.add_argument(*flags, **kw)
        c.set_defaults(fn=fn)
    return p


_NEGATIVE = re.compile(r"-(?:[0-9]|\.[0-9]|inf|nan|[xyz]$)", re.IGNORECASE)


def _join_negative(argv):
    """``--opt -1e2`` as ``--opt=-1e2``: argparse takes a value that starts with '-' for an option."""
    out, k = [], 0
    while k < len(argv):
        tok = argv[k]
        if (tok.startswith("--") and "=" not in tok and k + 1 < len(argv)
                and _NEGATIVE.match(argv[k + 1])):
            out.append(f"{tok}={argv[k + 1]}")
            k += 2
            continue
        out.append(tok)
        k += 1
    return out


def _check_out(path, option):
    """An output file path that can be written: not a folder, in a folder (made if missing)."""
    if not path:
        return
    p = Path(path)
    if p.is_dir():
        raise CLIError(f"{option} {path}: is a folder, not a file")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise CLIError(f"{option} {path}: {parent} is a file, not a folder")
            break


@contextlib.contextmanager
def _no_lock():
    yield None


def main(argv=None) -> int:
    try:
        a = build_parser().parse_args(_join_negative(sys.argv[1:] if argv is None else list(argv)))
        a.fn(a)
    except CLIError as exc:
        print(f"imitlab: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except ValueError as exc:  # the library's errors (MotionFormatError, KnowledgeError, ...) name the input
        print(f"imitlab: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0
