"""Notebook 11 (you as the instructor): the video's person's axes, a landmark's gap filled in time, the
sample clip imitated on top of the CMU excerpt's knowledge, the player of film, skeleton and robot,
and the upload of one's own clip."""

from __future__ import annotations

import html

import numpy as np

from ..errors import ConfigError
from .feedback import Feedback, call, no, num, ok, vec
from .mode import fast_mode

__all__ = ["video_status", "sample_path", "knowledge", "imitate_clip", "player_segments", "video_player",
           "reuse_table", "upload_panel", "check_person_axes", "check_fill_gap"]

#: In fast mode (``IMITLAB_FAST``) the sample is read over its first seconds only (two squats).
FAST_SEGMENT_S = (0.0, 4.0)
#: The film's thumbnails kept for the player (pixels wide).
THUMBNAIL_PX = 320


def video_status() -> str:
    """One line: whether this Python reads videos (the extra imitlab[video]), and how to get it if not."""
    from ..io.video import video_available

    ready, why = video_available()
    return "videos: MediaPipe Pose 0.10.14 and OpenCV are installed" if ready else f"videos: {why}"


def sample_path():
    """The clip that ships with imitlab (``data/video/squat.mp4``; data/video/SOURCES.md)."""
    from ..paths import PACKAGE_DIR, REPO_ROOT

    for d in (REPO_ROOT / "data" / "video", PACKAGE_DIR / "data" / "video"):
        if (d / "squat.mp4").is_file():
            return d / "squat.mp4"
    return REPO_ROOT / "data" / "video" / "squat.mp4"


def knowledge():
    """The imitator after learning the CMU excerpt's eight exercises
    (:func:`imitlab.video_instructor.knowledge_base`): ``(imitator, results)``."""
    from ..video_instructor import knowledge_base

    return knowledge_base()


def imitate_clip(path, kb, *, name=None, fast: bool | None = None):
    """:func:`imitlab.video_instructor.imitate_video` on ``path`` with the knowledge ``kb`` (each clip on
    a copy of it, so that every clip meets the same knowledge); prints what happened in a few lines.
    Returns the result, or None (and says why in one line) when the video cannot be read here.
    In fast mode the sample is read over :data:`FAST_SEGMENT_S`."""
    import copy

    from ..errors import ImitlabError
    from ..video_instructor import imitate_video

    fast = fast_mode() if fast is None else fast
    segment = FAST_SEGMENT_S if fast and str(path) == str(sample_path()) else None
    try:
        res = imitate_video(path, segment=segment, knowledge=(copy.deepcopy(kb[0]), kb[1]), thumbnails=THUMBNAIL_PX,
                            name=name)
    except ImitlabError as exc:
        print(" ".join(str(exc).split()))
        return None
    print(summary(res))
    return res


def summary(res) -> str:
    """What a learner reads of one imitation, in four lines."""
    v, f, ins = res["video"], res["following"], res["instructed"]
    return "\n".join([
        f"video: {v['frames']} frames at {v['file_rate_hz']:.3g} fps, a pose in {100 * v['pose_found_share']:.0f}% of "
        f"them, every landmark seen in {100 * v['landmarks_seen_share']:.0f}%",
        f"motion: {res['cycles']} cycles of {res['period_s']:.2f} s; balanced, the robot "
        f"{'stands' if ins['upright'] else 'falls'} (copied angle for angle it "
        f"{'stands' if ins['upright_retargeted'] else 'falls'})",
        f"follows the person: {'yes' if f['follows'] else 'no: ' + '; '.join(f['why'])} (hands {f['hands_mm']} mm, "
        f"feet {f['feet_mm']} mm off)",
        f"imitation after the CMU exercises: {len(res['familiar'])} joints reused, {res['learning_cost']} learned"])


def player_segments(res, offset, *, label: str = "sample") -> dict:
    """For :class:`imitlab.viz.video_view.VideoPlayer`: the motion the robot watched (balanced) and the
    one it made (imitative), each with the skeleton and the film's frame at every robot frame."""
    from ..viz.skeleton import skeleton_frames

    vm = res["objects"]["video"]
    clip, pose = vm.clip, vm.pose
    k = vm.clip_frames
    starts, ends = skeleton_frames(clip, offset=offset, axes=np.eye(3))
    frames = [pose.frames[int(pose.frame_index[i])] for i in k]
    shown, imitative = res["objects"]["shown"], res["objects"]["result"].motion
    return {f"{label}: what the robot watched": (shown, starts[k], ends[k], frames),
            f"{label}: what it made of it": (imitative, starts[k], ends[k], frames)}


def video_player(res, viewer, offset):
    """The player of film, skeleton and robot for ``res`` (or a line saying there is nothing to play)."""
    from ..viz.skeleton import SkeletonView
    from ..viz.video_view import Message, VideoPlayer

    if res is None:
        return Message(video_status())
    segs = player_segments(res, offset)
    _, starts, ends, _ = next(iter(segs.values()))
    return VideoPlayer(segs, viewer, SkeletonView(viewer, starts, ends))


def reuse_table(res) -> str:
    """The video's Table II column: each joint learned (orange) or modified from a CMU exercise (blue),
    with its error (eq. 16)."""
    from ..imitator import Decision
    from ..joints import JOINT_NAMES
    from ..viz.panels import grid_html

    if res is None:
        return f"<p>{html.escape(video_status())}</p>"
    r = res["objects"]["result"]
    return grid_html({r.name: [Decision.parse(res["decisions"][j]) for j in JOINT_NAMES]},
                     errors={r.name: [res["errors_deg"][j] for j in JOINT_NAMES]})


def upload_panel(player, kb, offset, table=None):
    """The upload box: a clip of one's own is imitated on the same knowledge and added to ``player``
    (its skeleton at ``offset``, beside the robot), and its column shown in ``table`` (an ``ipywidgets.HTML``)."""
    from ..errors import ImitlabError
    from ..video_instructor import imitate_video
    from ..viz.video_view import UploadPanel

    def on_file(path):
        import copy

        from ..io.video import require_video

        require_video()
        try:
            res = imitate_video(path, knowledge=(copy.deepcopy(kb[0]), kb[1]), thumbnails=THUMBNAIL_PX)
        except ImitlabError as exc:
            raise ConfigError(" ".join(str(exc).split())) from None
        if hasattr(player, "add"):
            for name, seg in player_segments(res, offset, label=path.stem).items():
                player.add(name, seg)
        if table is not None:
            table.value = reuse_table(res)
        return summary(res).replace("\n", "; ")

    return UploadPanel(on_file)


# -- exercises ----------------------------------------------------------------------------------------------
def _axes_cases():
    """(points, note) in MediaPipe's camera axes (x right, y down, z away): a person facing the camera,
    then one turned 40° and filmed by a camera pitched 20° down, then one squatting and leaning, the
    pelvis tilted (its left-right line not square to the trunk)."""
    base = {"l_hip": (0.1, 0.0, 0.0), "r_hip": (-0.1, 0.0, 0.0), "l_shoulder": (0.18, -0.5, 0.0),
            "r_shoulder": (-0.18, -0.5, 0.0), "l_ankle": (0.12, 0.85, 0.0), "r_ankle": (-0.12, 0.85, 0.0)}
    base = {k: np.array(v) for k, v in base.items()}
    a, b = np.radians(40.0), np.radians(20.0)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    pitch = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    squat = dict(base, l_shoulder=np.array([0.18, -0.45, -0.25]), r_shoulder=np.array([-0.18, -0.45, -0.25]),
                 l_ankle=np.array([0.14, 0.55, 0.2]), r_ankle=np.array([-0.14, 0.55, 0.2]),
                 l_hip=np.array([0.1, -0.04, 0.02]), r_hip=np.array([-0.1, 0.04, -0.02]))
    turned = {k: pitch @ turn @ v for k, v in base.items()}
    return [(base, "facing the camera"), (turned, "turned 40° under a camera pitched 20° down"),
            (squat, "squatting, the trunk leaning forward, the pelvis tilted")]


def _reference_axes(p):
    from ..io.positions import person_frame

    F = person_frame({k: np.asarray(v, float)[None] for k, v in p.items()})
    return F[0], F[1], F[2]


def check_person_axes(fn) -> Feedback:
    """``fn(points)`` → (forward, left, up): the person's own axes, unit vectors in the camera's axes.
    ``points`` maps ``l_hip``, ``r_hip``, ``l_shoulder``, ``r_shoulder``, ``l_ankle``, ``r_ankle`` to
    (3,) positions in MediaPipe's camera axes (x right, y down, z away from the camera).  Up is from
    the mid-ankle to the mid-shoulder, left from the right hip to the left made square to up, and
    forward = left × up; checked on a person facing the camera, one turned under a pitched camera,
    and a squat (:func:`imitlab.io.positions.person_frame`)."""
    for p, note in _axes_cases():
        got, bad = call(fn, {k: v.copy() for k, v in p.items()}, returns="forward, left, up")
        if bad is not None:
            return bad
        try:
            f, lft, up = (np.asarray(x, float).reshape(3) for x in got)
        except (TypeError, ValueError):
            return no(f"return three vectors (forward, left, up), each of 3 numbers; got {got!r}")
        want = _reference_axes(p)
        if not all(np.all(np.isfinite(x)) for x in (f, lft, up)):
            return no(f"{note}: your axes are not finite numbers")
        norms = [float(np.linalg.norm(x)) for x in (f, lft, up)]
        if max(abs(n - 1.0) for n in norms) > 1e-6:
            return no(f"{note}: your axes have lengths {vec(norms)}; an axis is a unit vector (divide by its norm).")
        if np.allclose(up, [0, -1, 0], atol=1e-6) and not np.allclose(want[2], up, atol=1e-3):
            return no(f"{note}: that is the image's up (−y), not the person's: a tilted camera or a leaning "
                      "person has another one. Take it from their points: ankles to shoulders.")
        if abs(float(np.dot(lft, up))) > 1e-6:
            return no(f"{note}: left and up are not square to each other (left · up = {num(float(np.dot(lft, up)))}):"
                      " take out of left its part along up.")
        if np.allclose(lft, -want[1], atol=1e-6):
            return no(f"{note}: your left points to the person's right: from the right hip to the left one.")
        if np.allclose(f, -want[0], atol=1e-6):
            return no(f"{note}: your forward points behind the person: in a right-handed frame x = y × z, "
                      "forward = left × up.")
        for x, w, what in ((up, want[2], "up"), (lft, want[1], "left"), (f, want[0], "forward")):
            if not np.allclose(x, w, atol=1e-6):
                return no(f"{note}: your {what} is {vec(x)}, off by "
                          f"{num(np.degrees(np.arccos(np.clip(np.dot(x, w), -1, 1))), 3)}°. Which points give it?")
    return ok("the person's axes come from their own points: the camera's axes, tilted or not, do not matter.")


def _gap_case():
    """A landmark's x over uneven frame times (a variable frame rate): two gaps, a seen start and end."""
    t = np.array([0.0, 0.04, 0.08, 0.16, 0.20, 0.32, 0.36, 0.40, 0.52, 0.56, 0.60])
    x = np.sin(2 * np.pi * t / 0.8) + 0.3 * t
    seen = np.array([True, True, False, False, True, False, False, True, False, True, True])
    return t, x, seen


def check_fill_gap(fn) -> Feedback:
    """``fn(t, x, seen)`` → x with every unseen run filled on the straight line, in time, between the
    seen frames on either side (what :func:`imitlab.io.video.read_pose` does for gaps up to 0.35 s);
    seen frames unchanged.  The frame times are uneven, as in a video of variable frame rate."""
    t, x, seen = _gap_case()
    messy = np.where(seen, x, np.array([9.0, -9.0] * 6)[:len(x)])  # what the model gave where it saw poorly
    got, bad = call(fn, t.copy(), messy.copy(), seen.copy(), returns="the filled values")
    if bad is not None:
        return bad
    try:
        y = np.asarray(got, float).reshape(len(t))
    except (TypeError, ValueError):
        return no(f"return one value per frame ({len(t)}), got {got!r}")
    want = messy.copy()
    want[~seen] = np.interp(t[~seen], t[seen], x[seen])
    if not np.allclose(y[seen], messy[seen]):
        return no("you changed frames that were seen: only the unseen ones are filled.")
    if np.allclose(y, want, atol=1e-9):
        return ok("each gap is filled on the line between its seen neighbours, by time: an uneven frame rate "
                  "does not bend it.")
    by_index = messy.copy()
    k = np.arange(len(t))
    by_index[~seen] = np.interp(k[~seen], k[seen], x[seen])
    if np.allclose(y, by_index, atol=1e-9):
        return no("that interpolates by frame number; these frames are not evenly spaced in time (look at t): "
                  "interpolate over t.")
    hold = messy.copy()
    for i in range(len(t)):
        if not seen[i]:
            hold[i] = hold[i - 1]
    if np.allclose(y, hold, atol=1e-9):
        return no("that holds the last seen value: the landmark would stop, then jump. Draw the line to the "
                  "next seen value.")
    if np.allclose(y[~seen], 0.0):
        return no("zeros are not a position: fill from the seen neighbours.")
    i = int(np.flatnonzero(~seen & ~np.isclose(y, want))[0]) if np.any(~np.isclose(y, want)) else 0
    return no(f"at t = {num(t[i])} s the filled value should lie on the line between the seen values around it; "
              f"you gave {num(y[i])}.")
