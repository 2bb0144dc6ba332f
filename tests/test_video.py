"""A video of a person as the instructor: positions → the retargeter's clip, the video reader's checks,
the shipped sample end to end, the hostile files, and the landmarks against a rendered known motion."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from imitlab.cli import main
from imitlab.io import video
from imitlab.io.cmu_excerpt import excerpt_dir, read_segment
from imitlab.io.positions import POINTS, clip_from_positions, limb_errors_deg, person_frame
from imitlab.joints import JOINT_NAMES, limit_arrays, servo_max_speed_deg_s
from imitlab.paths import REPO_ROOT
from imitlab.retarget import CMU_TO_ROBOT, retarget
from imitlab.video_instructor import FOLLOW_FOOT_DEG, FOLLOW_HAND_DEG, KNOWLEDGE, following, limit_speed
from imitlab.viz.mannequin import truth_points

SAMPLE = REPO_ROOT / "data" / "video" / "squat.mp4"
AVAILABLE, WHY = video.video_available()
needs_video = pytest.mark.skipif(not AVAILABLE, reason=WHY or "the video extra is installed")


def one_line(capfd, args, *needles):
    """The CLI in-process: exit 2 and one line on the process's stderr (file descriptor 2, where
    FFmpeg and TensorFlow Lite would print) holding every needle."""
    capfd.readouterr()
    assert main(args) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and err.startswith("imitlab: error: "), err
    for n in needles:
        assert n in err, (n, err)
    return err


@pytest.fixture(scope="module")
def jumpjack():
    """The shipped excerpt's jumping jacks: the clip, and its joints' positions in metres, robot axes."""
    clip = read_segment(excerpt_dir() / "JumpJack_13_29.amc")[0]
    u = clip.unit_m
    starts, ends = clip.starts @ CMU_TO_ROBOT.T * u, clip.ends @ CMU_TO_ROBOT.T * u
    return clip, truth_points(clip, starts, ends)


# -- import cost -------------------------------------------------------------------------------------
def test_import_imitlab_imports_neither_mediapipe_nor_opencv():
    """``python -X importtime -c "import imitlab"`` (and the video modules and the CLI) load neither."""
    code = "import imitlab, imitlab.io.video, imitlab.video_instructor, imitlab.cli; imitlab.cli.build_parser()"
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    mods = {line.split("|")[-1].strip().split(".")[0] for line in out.stderr.splitlines() if "|" in line}
    assert "imitlab" in mods and not mods & {"mediapipe", "cv2"}, sorted(mods & {"mediapipe", "cv2"})


def test_the_model_is_the_one_the_wheel_ships():
    assert video.MODEL_COMPLEXITY == 1
    if AVAILABLE:
        import mediapipe

        root = os.path.dirname(mediapipe.__file__)
        assert os.path.isfile(os.path.join(root, "modules", "pose_landmark", "pose_landmark_full.tflite"))


def test_without_the_extra_the_video_functions_say_so_in_one_line(tmp_path):
    """A Python without mediapipe (3.13): one line naming the extra, exit 2, nothing written."""
    code = ("import sys; sys.modules['mediapipe'] = None\n"
            "from imitlab.cli import main\n"
            f"sys.exit(main(['import-video', {str(SAMPLE)!r}, '--out', {str(tmp_path / 'o.csv')!r}]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert "mediapipe 0.10.14" in out.stderr and "make setup" in out.stderr
    assert not list(tmp_path.iterdir())


# -- positions -> clip ---------------------------------------------------------------------------------
def test_positions_give_the_mocap_limbs_and_its_joint_angles(jumpjack):
    """The CMU clip's own joint positions, through clip_from_positions: each limb points where the
    positions say (to 1e-9), and the retargeted limbs agree with the mocap's retargeting (its bone
    rotations) within 4° on average — the pelvis is read from the trunk, the rest is the same."""
    clip, pts = jumpjack
    pc = clip_from_positions(pts, clip.rate_hz, name="jj", source="jj")
    assert pc.skeleton_map == "positions" and pc.missing_roles() is None and pc.unit_m == 1.0
    F = person_frame(pts)
    for limb, (a, b) in (("l_upper_arm", ("l_shoulder", "l_elbow")), ("r_shank", ("r_knee", "r_ankle"))):
        want = (pts[b] - pts[a]) @ F.T
        want /= np.linalg.norm(want, axis=1, keepdims=True)
        assert np.allclose(pc.direction(limb), want, atol=1e-9)
    a, b = retarget(clip), retarget(pc, axes=np.eye(3))
    for j in ("l_shoulder_roll", "r_shoulder_roll", "l_elbow", "r_elbow", "l_hip_roll", "r_hip_roll", "l_knee",
              "r_knee", "l_hip_pitch", "r_hip_pitch"):
        k = JOINT_NAMES.index(j)
        assert np.mean(np.abs(a.q[:, k] - b.q[:, k])) < 4.0, j


def test_the_persons_frame_comes_from_the_points_whatever_the_axes(jumpjack):
    """The same positions in another frame (turned, moved): the same joint angles to 1e-6°."""
    clip, pts = jumpjack
    c, s = math.cos(1.1), math.sin(1.1)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    turned = {k: v @ R.T + np.array([3.0, -2.0, 0.5]) for k, v in pts.items()}
    a = retarget(clip_from_positions(pts, clip.rate_hz, name="a", source="a"), axes=np.eye(3))
    b = retarget(clip_from_positions(turned, clip.rate_hz, name="b", source="b"), axes=np.eye(3))
    assert np.max(np.abs(a.q - b.q)) < 1e-6
    F = person_frame(turned)
    assert np.allclose(F @ F.T, np.eye(3)) and np.isclose(np.linalg.det(F), 1.0)
    assert np.allclose(F @ (R @ [0, 0, 1.0]), [0, 0, 1], atol=0.1)  # up is the data's turned up


def test_grounded_puts_the_lowest_foot_point_on_the_floor(jumpjack):
    """Points centred at the hips (as MediaPipe's are): the hips then stand as high above the lowest foot
    point as they are in the capture, frame by frame."""
    clip, pts = jumpjack
    hip_centred = {k: v - 0.5 * (pts["l_hip"] + pts["r_hip"]) for k, v in pts.items()}
    pc = clip_from_positions(hip_centred, clip.rate_hz, name="g", source="g", grounded=True)
    z = {k: (v @ person_frame(pts).T)[:, 2] for k, v in pts.items()}
    low = np.min([z[f"{s}_{p}"] for s in "lr" for p in ("ankle", "heel", "toe")], axis=0)
    assert np.allclose(pc.starts[:, pc.index("pelvis"), 2], 0.5 * (z["l_hip"] + z["r_hip"]) - low, atol=1e-9)
    assert np.min(pc.ends[:, pc.index("l_shank"), 2]) >= -1e-9


def test_limb_errors_measure_each_limb_alone(jumpjack):
    """The truth against itself: 0; a left forearm turned by 90° about the elbow: 90° there, 0 elsewhere."""
    _, pts = jumpjack
    assert max(e["max"] for e in limb_errors_deg(pts, pts).values()) < 1e-6
    fore = pts["l_wrist"] - pts["l_elbow"]
    side = np.cross(fore, pts["l_elbow"] - pts["l_shoulder"])
    side *= (np.linalg.norm(fore, axis=1) / np.linalg.norm(side, axis=1))[:, None]
    errs = limb_errors_deg({**pts, "l_wrist": pts["l_elbow"] + side}, pts)
    assert np.isclose(errs["l_forearm"]["mean"], 90.0, atol=1e-6) and np.isclose(errs["l_forearm"]["max"], 90.0)
    assert max(e["max"] for k, e in errs.items() if k != "l_forearm") < 1e-6


# -- the reader's checks, on landmarks made from a known motion (no model run) ---------------------------
def _raw(pts, fps=30.0, *, seconds=3.0):
    """What the pose model gives for a known motion: landmarks in MediaPipe's camera axes (x right,
    y down, z away; the person facing the camera), visibility 1, inside the image, one person."""
    n = int(seconds * fps)
    to_cam = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])  # robot x fwd,y left,z up -> camera
    world = np.zeros((n, 33, 3))
    for i, name in enumerate(video.LANDMARKS):
        src = pts.get(name, pts["l_ear"] if "l_" in name else pts["r_ear"] if "r_" in name else pts["l_ear"])
        world[:, i] = src[:n] @ to_cam.T
    world -= 0.5 * (world[:, [23]] + world[:, [24]])
    image = 0.5 + 0.25 * world[..., :2]
    return {"t": list(np.arange(n) / fps), "world": list(world), "image": list(image), "vis": list(np.ones((n, 33))),
            "found": [True] * n, "counts": [1] * (n // 8), "thumbs": None}


def _info(n, fps=30.0):
    return video.VideoInfo("x.mp4", 640, 480, fps, n, n / fps)


def _check(raw, fps=30.0):
    return video._checked_pose(raw, _info(len(raw["t"]), fps), "x.mp4", "x", None)


def test_short_gaps_are_filled_long_ones_refused_and_the_ends_dropped(jumpjack):
    _, pts = jumpjack
    raw = _raw(pts)
    ok = _check(raw)
    assert ok.report["filled"] == 0 and ok.report["dropped_frames"] == 0 and ok.report["landmarks_seen_share"] == 1.0
    wrist = video.LANDMARKS.index("l_wrist")
    gap = dict(raw, vis=[v.copy() for v in raw["vis"]])
    for k in range(40, 45):  # 5 frames (0.17 s) of a wrist seen poorly: filled from its neighbours
        gap["vis"][k][wrist] = 0.1
    got = _check(gap)
    assert got.report["filled"] == 5 and got.report["estimated"] == {}
    line = np.linspace(raw["world"][39][wrist], raw["world"][45][wrist], 7)[1:-1]
    assert np.allclose(got.world[40:45, wrist], line)
    for k in range(40, 60):  # 20 frames: too long to fill, MediaPipe's estimate stays, and the report says so
        gap["vis"][k][wrist] = 0.1
    assert _check(gap).report["estimated"] == {"l_wrist": 20}
    lost = dict(raw, found=list(raw["found"]))
    for k in range(30, 45):  # the person not found for 0.5 s in the middle: left the frame
        lost["found"][k] = False
    with pytest.raises(video.VideoDataError, match=r"out of the frame \(or not found\) from 1.00 to 1.47 s"):
        _check(lost)
    ends = dict(raw, found=list(raw["found"]))
    for k in [0, 1, 2, len(raw["t"]) - 1]:
        ends["found"][k] = False
    got = _check(ends)
    assert got.report["dropped_frames"] == 4 and len(got.t) == len(raw["t"]) - 4 and math.isclose(got.t0, 0.1)


def test_two_people_a_person_lying_and_no_person_are_refused(jumpjack):
    _, pts = jumpjack
    raw = _raw(pts)
    crowd = dict(raw, counts=[2, 1, 2, 1, 2, 1, 1, 1, 1, 1])
    with pytest.raises(video.VideoDataError, match="2 people"):
        _check(crowd)
    assert _check(dict(raw, counts=[2] + [1] * 9)).report["people"]["two_or_more_share"] == 0.1  # one glimpse
    lying = dict(raw, world=[w @ np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]).T for w in raw["world"]])
    with pytest.raises(video.VideoDataError, match="upright in only 0%"):
        _check(lying)
    with pytest.raises(video.VideoDataError, match="no person"):
        _check(dict(raw, found=[False] * len(raw["t"])))


def test_a_variable_frame_rate_is_resampled_onto_even_steps(jumpjack):
    _, pts = jumpjack
    raw = _raw(pts)
    t = np.array(raw["t"])
    t[10:] += 0.02  # one late frame, then on time again
    t[50:] += 0.05
    got = _check(dict(raw, t=list(t)))
    assert got.report["variable_rate"] and got.rate_hz == 30.0
    assert np.allclose(np.diff(got.t), 1 / 30) and math.isclose(got.t[-1], t[-1] - t[0], abs_tol=1 / 30)
    k = JOINT_NAMES.index("l_shoulder_roll")
    a, b = (retarget(p.clip(None), axes=np.eye(3)) for p in (_check(raw), got))
    assert abs(np.ptp(a.q[:, k]) - np.ptp(b.q[:, k])) < 5.0  # the same jumping jacks


# -- speed and following ---------------------------------------------------------------------------------
def test_limit_speed_slows_only_what_is_faster_than_the_servo():
    rate = 50.0
    t = np.arange(100) / rate
    q = np.zeros((100, len(JOINT_NAMES)))
    q[:, 0] = 30 * np.sin(2 * np.pi * t / 2.0)  # 94 deg/s: unchanged
    q[50:, 3] = 90.0  # a jump of 90 deg in one frame (and back at the loop's end)
    out, slowed = limit_speed(q, rate)
    assert np.array_equal(out[:, 0], q[:, 0]) and list(slowed) == ["l_elbow"]
    v = np.abs(np.diff(np.vstack([out, out[:1]]), axis=0)) * rate
    assert v.max() <= servo_max_speed_deg_s() + 1e-9
    assert out[49, 3] == 0.0 and out[60, 3] == 90.0 and 0 < out[50, 3] < 90


def test_following_bounds_are_chords_of_the_robots_limbs():
    from imitlab.balance import Robot

    rob = Robot()
    good = {"end_effector_error_mm": {"l_hand": 20.0, "r_hand": 20.0, "l_foot": 10.0, "r_foot": 10.0},
            "max_tilt_deg": 5.0, "clipped_share": 0.1}
    f = following(good, rob)
    assert f["follows"] and not f["why"]
    hand = 2000 * rob.arm_len["l"] * math.sin(math.radians(FOLLOW_HAND_DEG) / 2)
    foot = 2000 * rob.leg_len["r"] * math.sin(math.radians(FOLLOW_FOOT_DEG) / 2)
    assert math.isclose(f["bounds_mm"]["l_hand"], round(hand, 1))
    assert math.isclose(f["bounds_mm"]["r_foot"], round(foot, 1))
    bad = dict(good, end_effector_error_mm={**good["end_effector_error_mm"], "r_foot": foot + 1})
    f = following(bad, rob)
    assert not f["follows"] and f["worst"] == "r_foot" and "r_foot" in f["why"][0]


# -- files refused before any frame is read -----------------------------------------------------------------
@pytest.mark.parametrize("case", ["wrong suffix", "no suffix", "empty", "huge", "missing", "folder"])
def test_bad_files_are_one_line_and_exit_2_with_nothing_written(tmp_path, capfd, case):
    out = tmp_path / "out" / "m.csv"
    f = tmp_path / {"wrong suffix": "clip.gif", "no suffix": "clip", "empty": "clip.mp4", "huge": "clip.mov",
                    "missing": "none.webm", "folder": "dir.avi"}[case]
    if case in ("wrong suffix", "no suffix"):
        f.write_bytes(SAMPLE.read_bytes()[:1000])
    elif case == "empty":
        f.write_bytes(b"")
    elif case == "huge":
        with open(f, "wb") as fh:
            fh.truncate(300 * 1024 * 1024)  # sparse: no disk used
    elif case == "folder":
        f.mkdir()
    needle = {"wrong suffix": "unknown video format '.gif'", "no suffix": "(no suffix)", "empty": "empty file",
              "huge": "larger than the 268435456", "missing": "file not found", "folder": "is a folder"}[case]
    one_line(capfd, ["import-video", str(f), "--out", str(out)], str(f), needle)
    assert not out.parent.exists()


@pytest.mark.parametrize("args, needle", [(["--segment-seconds", "3", "1"], "needs 0 <= A < B"),
                                          (["--segment-seconds", "x", "2"], "--segment-seconds must be a number"),
                                          (["--segment-seconds", "1"], "expected 2 arguments")])
def test_bad_segments_are_one_line(tmp_path, capfd, args, needle):
    one_line(capfd, ["import-video", str(SAMPLE), "--out", str(tmp_path / "o.csv"), *args], needle)
    assert not list(tmp_path.iterdir())


# -- with the model ----------------------------------------------------------------------------------------
def _frames(seconds):
    import cv2

    cap = cv2.VideoCapture(str(SAMPLE))
    out = []
    while len(out) < seconds * 25:
        ok, f = cap.read()
        if not ok:
            break
        out.append(f)
    cap.release()
    return out


def _write(path, frames, fps=25.0):
    import cv2

    h, w = frames[0].shape[:2]
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*("MJPG" if path.suffix == ".avi" else "mp4v")), fps, (w, h))
    for f in frames:
        vw.write(np.ascontiguousarray(f))
    vw.release()
    return path


@pytest.fixture(scope="module")
def sample_json(tmp_path_factory):
    """``import-video`` on the sample clip, once: (the JSON, the CSV written)."""
    out = tmp_path_factory.mktemp("sample") / "squat.csv"
    r = subprocess.run([sys.executable, "-m", "imitlab", "import-video", str(SAMPLE), "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stderr == "", r.stderr  # not a line from FFmpeg, TensorFlow Lite or absl
    return json.loads(r.stdout), out


@needs_video
@pytest.mark.slow
def test_the_sample_clip_is_read_retargeted_balanced_and_imitated(sample_json):
    res, out = sample_json
    v = res["video"]
    assert v["frames"] == 149 and v["pose_found_share"] >= 0.9 and v["landmarks_seen_share"] >= 0.9
    assert v["people"]["most"] == 1 and v["model_complexity"] == 1
    assert res["retargeted"]["within_limits"] and res["retargeted"]["over_speed"] == []
    assert res["instructed"]["within_limits"] and res["instructed"]["upright"]
    assert 1.0 < res["period_s"] < 2.5 and res["cycles"] >= 2  # squats, each about 1.6 s
    assert res["knowledge"] == list(KNOWLEDGE)
    assert set(res["decisions"]) == set(JOINT_NAMES) and 0 <= res["learning_cost"] <= 17
    assert res["learning_cost"] == len(res["learned"]) == 17 - len(res["familiar"])
    assert all(res["decisions"][j] == f"{s}->squat" for j, s in res["familiar"].items())
    assert set(res["familiar"].values()) <= set(KNOWLEDGE)
    assert {"follows", "hands_mm", "feet_mm", "bounds_mm"} <= set(res["following"])
    from imitlab.motion import load_motion

    m = load_motion(out)
    lo, hi = limit_arrays(JOINT_NAMES)
    assert len(m) == res["frames"] and np.all(m.q >= lo - 1e-6) and np.all(m.q <= hi + 1e-6)


@needs_video
@pytest.mark.slow
@pytest.mark.parametrize("case", ["two people", "leaves the frame", "lying", "no person", "too short", "corrupt",
                                  "truncated"])
def test_hostile_videos_are_one_line_and_exit_2_with_nothing_written(tmp_path, capfd, case):
    frames = _frames(2.5) if case not in ("corrupt", "truncated", "no person") else None
    f = tmp_path / "clip.mp4"
    if case == "two people":
        _write(f, [np.hstack([x[:, 160:480], x[:, 160:480][:, ::-1]]) for x in frames])
    elif case == "leaves the frame":  # from 1 s the picture slides right, 600 px a second: the person goes out
        import cv2

        _write(f, [cv2.warpAffine(x, np.float32([[1, 0, max(0.0, k / 25 - 1.0) * 600], [0, 1, 0]]),
                                  (x.shape[1], x.shape[0])) for k, x in enumerate(frames)])
    elif case == "lying":
        _write(f, [np.rot90(x) for x in frames])
    elif case == "no person":
        _write(f, [np.full((180, 320, 3), 90 + k, np.uint8) for k in range(40)])
    elif case == "too short":
        _write(f, frames[:30])
    elif case == "corrupt":
        f.write_bytes(np.random.default_rng(1).integers(0, 256, 200_000, dtype=np.uint8).tobytes())
    else:
        f.write_bytes(SAMPLE.read_bytes()[:150_000])
    needle = {"two people": "2 people", "leaves the frame": "out of the frame", "lying": "upright in only",
              "no person": "no person", "too short": "shorter than the 2.0 s", "corrupt": "not a readable video",
              "truncated": "truncated or corrupt"}[case]
    out = tmp_path / "m.csv"
    one_line(capfd, ["import-video", str(f), "--out", str(out)], str(f), needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]


@needs_video
def test_avi_and_mov_and_a_segment_are_read(tmp_path):
    frames = _frames(1.2)
    for suffix in (".avi", ".mov"):
        p = video.read_pose(_write(tmp_path / f"c{suffix}", frames))
        assert len(p.t) >= 28 and p.report["pose_found_share"] == 1.0
    seg = video.read_pose(SAMPLE, segment=(2.0, 3.0))
    assert 1.9 < seg.t0 < 2.1 and 0.9 < seg.report["duration_s"] < 1.1 and seg.report["segment"] == [2.0, 3.0]
    again = video.read_pose(SAMPLE, segment=(2.0, 3.0))  # the same file twice: the same landmarks
    assert np.allclose(again.world, seg.world, rtol=0, atol=1e-9) and again.report == seg.report
    with pytest.raises(video.VideoFormatError, match="starts after the video ends"):
        video.read_pose(SAMPLE, segment=(7.0, 8.0))


# -- ground truth: a known motion filmed, read back -------------------------------------------------------
@needs_video
@pytest.mark.slow
def test_landmarks_against_a_filmed_known_motion(tmp_path):
    """The excerpt's jumping jacks filmed as a mannequin (MuJoCo's offscreen renderer, EGL), read back by
    MediaPipe: each limb's direction within 25° of the motion capture's on average (measured 9-18°,
    docs/video.md); reading left for right would be off by more than 30°."""
    clip = tmp_path / "jj.mp4"
    truth = tmp_path / "jj.npz"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    r = subprocess.run([sys.executable, "-m", "imitlab.viz.mannequin", str(excerpt_dir() / "JumpJack_13_29.amc"),
                        str(clip), "--fps", "20", "--seconds", "1.6", "--truth", str(truth)],
                       capture_output=True, text=True, env=env, timeout=600)
    if r.returncode != 0:
        last = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode
        pytest.skip(f"no offscreen OpenGL here ({last})")
    pose = video.read_pose(clip)
    assert pose.report["pose_found_share"] == 1.0
    z = np.load(truth)
    errs = limb_errors_deg(pose.points(None), {k: z[k][pose.frame_index] for k in POINTS})
    assert max(e["mean"] for e in errs.values()) < 25.0, errs


# -- the notebook's player and upload box ---------------------------------------------------------------------
def test_video_player_shows_film_skeleton_and_robot_at_one_instant():
    from imitlab.motion import Motion
    from imitlab.viz.video_view import VideoPlayer

    t = np.arange(5) / 50.0
    q = np.zeros((5, len(JOINT_NAMES)))
    q[:, JOINT_NAMES.index("l_knee")] = -10.0 * np.arange(5)
    starts, ends = np.zeros((5, 3, 3)), np.ones((5, 3, 3)) * np.arange(5)[:, None, None]
    frames = [bytes([k]) * 10 for k in range(5)]
    p = VideoPlayer({"a": (Motion("a", t, q), starts, ends, frames)})
    pose = p.show(3)
    assert pose["l_knee"] == -30.0 and p.image.value == frames[3] and "frame 3 of 5" in p.status.value
    p.add("b", (Motion("b", t, -q), starts, ends, frames[::-1]))
    assert p.dropdown.options == ("a", "b") and p.name == "b" and p.image.value == frames[4]
    with pytest.raises(ValueError, match="one of each per robot frame"):
        p.load((Motion("c", t, q), starts, ends, frames[:3]))


def test_upload_panel_saves_hands_over_and_reports_one_line(tmp_path):
    from imitlab.viz.video_view import UploadPanel

    seen = []

    def on_file(path):
        seen.append((path.name, path.read_bytes()))
        if path.suffix == ".gif":
            raise video.VideoFormatError("unknown video format '.gif'", source=path)
        return "read"

    panel = UploadPanel(on_file, max_bytes=100)
    assert panel.receive("my clip (1).mp4", b"abc") == "read" and "read" in panel.status.value
    assert seen[-1] == ("my_clip__1_.mp4", b"abc")
    assert not list(Path(panel._dir.name).iterdir())  # the copy is gone once read
    assert "unknown video format" in panel.receive("x.gif", b"abc") and "&#9888;" in panel.status.value
    with pytest.raises(ValueError, match="larger than the 100"):
        panel.receive("big.mp4", b"x" * 101)
    assert len(seen) == 2


@needs_video
@pytest.mark.slow
def test_an_uploaded_clip_is_imitated_on_the_same_knowledge_and_added_to_the_player():
    import ipywidgets as W

    from imitlab.course import nb11
    from imitlab.viz.video_view import VideoPlayer

    kb = nb11.knowledge()
    before = kb[0].knowledge.size
    res = nb11.imitate_clip(SAMPLE, kb, fast=True)
    player = VideoPlayer(nb11.player_segments(res, (0.0, 0.3, 0.0)))
    table = W.HTML()
    panel = nb11.upload_panel(player, kb, (0.0, 0.3, 0.0), table)
    clip = Path(str(_write(Path(panel._dir.name) / "src.mp4", _frames(4.0))))
    msg = panel.receive("me squatting.mp4", clip.read_bytes())
    assert "joints reused" in msg, msg
    assert len(player.dropdown.options) == 4 and player.name.startswith("me_squatting")
    assert "learning cost" in table.value
    assert kb[0].knowledge.size == before == sum(r.learning_cost for r in kb[1])  # each clip meets the same knowledge
    assert "no person" in panel.receive("empty.mp4", Path(_write(Path(panel._dir.name) / "e.mp4", [
        np.full((120, 160, 3), 100, np.uint8)] * 30)).read_bytes())
