"""A video as the instructor: the sample clip from file to imitated motion, and the landmarks against a
filmed known motion.

1. ``python -m imitlab import-video data/video/squat.mp4 --json`` in a fresh process (what a learner
   runs: imports, the landmarks of every frame, retargeting, the balance step and both performances
   in MuJoCo, the CMU excerpt's eight exercises learned, the imitation), wall time over the clip's
   own duration; the budget is 3× (issue 30).  The JSON's own split (the landmarks; the rest) beside it.
2. The shipped excerpt's jumping jacks and squats filmed as a mannequin (:mod:`imitlab.viz.mannequin`,
   MuJoCo's offscreen renderer through EGL), from the front and from 45° to the person's left, read
   back by MediaPipe: each limb's direction against the motion capture's, degrees (mean and 90th
   percentile over the frames, each in its own person's frame).  Skipped without offscreen OpenGL.
"""

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .timing import load, report_ratio

BUDGET_RATIO = 3.0


def _import_video(path, out):
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "imitlab", "import-video", str(path), "--json", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    return wall, json.loads(r.stdout)


def speed(repeats: int = 3):
    from imitlab.course.nb11 import sample_path

    sample = sample_path()
    with tempfile.TemporaryDirectory() as d:
        runs = [_import_video(sample, Path(d) / "m.csv") for _ in range(repeats)]
    res = runs[0][1]
    dur = res["video"]["duration_s"]
    walls = [w for w, _ in runs]
    ratios = [w / dur for w in walls]
    pose = ", ".join(f"{r['seconds']['pose']:.1f}" for _, r in runs)
    total = ", ".join(f"{r['seconds']['total']:.1f}" for _, r in runs)
    print(f"  sample: {sample.name}, {res['video']['frames']} frames, {dur:.2f} s; walls "
          f"{', '.join(f'{w:.1f}' for w in walls)} s; in the process: landmarks {pose} s, everything {total} s")
    report_ratio("sample clip file -> imitated motion, wall ÷ clip duration", statistics.median(ratios), BUDGET_RATIO)


def ground_truth(fps: float = 30.0):
    import numpy as np

    from imitlab.io.cmu_excerpt import excerpt_dir
    from imitlab.io.positions import POINTS, limb_errors_deg
    from imitlab.io.video import read_pose

    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    with tempfile.TemporaryDirectory() as d:
        for seg in ("JumpJack_13_29", "Squat_13_29"):
            for yaw in (0.0, 45.0):
                clip, truth = Path(d) / f"{seg}.mp4", Path(d) / f"{seg}.npz"
                r = subprocess.run([sys.executable, "-m", "imitlab.viz.mannequin", str(excerpt_dir() / f"{seg}.amc"),
                                    str(clip), "--fps", str(fps), "--yaw", str(yaw), "--truth", str(truth)],
                                   capture_output=True, text=True, env=env, timeout=900)
                if r.returncode != 0:
                    print(f"  no offscreen OpenGL here: {r.stderr.strip().splitlines()[-1:]}")
                    return
                pose = read_pose(clip)
                z = np.load(truth)
                errs = limb_errors_deg(pose.points(), {k: z[k][pose.frame_index] for k in POINTS})
                print(f"  {seg} filmed from {yaw:g} deg ({len(pose.t)} frames at {fps:g} fps, a pose in "
                      f"{100 * pose.report['pose_found_share']:.0f}%): limb direction error, deg (mean / p90)"
                      f"   [{load()}]")
                print("    " + ", ".join(f"{k} {e['mean']:.1f}/{e['p90']:.1f}" for k, e in errs.items()))


def main():
    from imitlab.io.video import video_available

    ok, why = video_available()
    if not ok:
        print(f"  {why}")
        return
    speed()
    ground_truth()
