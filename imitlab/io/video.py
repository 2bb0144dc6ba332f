"""A video file of one person → their 3D pose, frame by frame, on the CPU and offline → a motion clip.

The pose comes from MediaPipe Pose 0.10.14 (``mediapipe.solutions.pose``, the extra ``imitlab[video]``):
per frame, 33 landmarks in metres centred at the hips (``pose_world_landmarks``, camera-aligned axes:
x to the image's right, y down, z away from the camera), each with a visibility, and their place in
the image.  Its full landmark model (``model_complexity=1``) ships in the wheel; the lite and heavy
ones would be downloaded at first use, so imitlab uses only the full one (:data:`MODEL_COMPLEXITY`).
OpenCV reads the file (mp4, mov, webm, avi).  Neither is imported before a video is read: ``import
imitlab`` costs nothing, and without the extra the functions say in one line how to get it.

What :func:`read_pose` does with a file, in order, refusing with one line (a :class:`VideoError`)
and reading nothing more at the first problem:

1. **The file**: its suffix (:data:`VIDEO_SUFFIXES`), its size (:data:`~imitlab.io.mocap.MAX_MOCAP_BYTES`,
   the limit of every motion file), that OpenCV opens it and decodes a frame, its frame size
   (:data:`MAX_PIXELS`), and its length (:data:`~imitlab.motion.MAX_DURATION_S`).
2. **The frames**: every frame (of ``segment``, if given) through the pose model, at the time stamp
   the file gives it.  Every :data:`DETECTOR_STRIDE_S` the person detector alone counts the people.
3. **One person**: a second person in :data:`SECOND_PERSON_SHARE` of the counted frames refuses the
   video (the tracker would jump between them); no pose in any frame refuses it.
4. **In the frame**: a frame is *absent* when no pose is found or a shoulder or hip is not seen
   (visibility below :data:`VISIBILITY_MIN`, or outside the image).  A run of absent frames longer
   than :data:`MAX_GAP_S` is the person leaving the frame: refused, naming the times (cut the clip
   with ``segment``).  Shorter runs are filled inside the clip and dropped at its ends.
5. **Landmarks seen poorly** (one of :data:`~imitlab.io.positions.POINTS` below :data:`VISIBILITY_MIN`
   or outside the image) are filled from their neighbours in time over gaps up to :data:`MAX_GAP_S`;
   longer, MediaPipe's own estimate stays and the report says for how many frames.
6. **Upright**: the person's up (ankles → shoulders) within :data:`UPRIGHT_MAX_DEG` of the image's up
   in most frames (a phone held on its side, a person lying down are refused).
7. **Rate**: a file whose frame intervals vary by more than :data:`VARIABLE_RATE` is resampled onto
   even steps at its median rate (linear in time); the report says so.

:meth:`VideoPose.clip` gives the :class:`~imitlab.io.mocap.MocapClip` the retargeting takes
(:func:`imitlab.io.positions.clip_from_positions`): the same roles as the BVH and ASF readers, in
the person's own frame found from the landmarks.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataError, FormatError, ImitlabError
from ..motion import MAX_DURATION_S, MAX_FRAMES
from .mocap import MAX_MOCAP_BYTES
from .positions import POINTS, clip_from_positions

__all__ = ["VIDEO_SUFFIXES", "MODEL_COMPLEXITY", "LANDMARKS", "VISIBILITY_MIN", "MAX_GAP_S", "MAX_PIXELS",
           "SECOND_PERSON_SHARE", "DETECTOR_STRIDE_S", "UPRIGHT_MAX_DEG", "VARIABLE_RATE", "LANDMARK_CUTOFF_HZ",
           "TRUNCATED_SHARE", "VideoError",
           "VideoFormatError", "VideoDataError", "VideoUnavailableError", "video_available", "require_video",
           "probe", "read_pose", "VideoPose"]

#: The video files read, by suffix.
VIDEO_SUFFIXES = (".mp4", ".mov", ".webm", ".avi")
#: MediaPipe Pose's full landmark model, the one its wheel ships (0 and 2 are downloaded at first use).
MODEL_COMPLEXITY = 1
#: MediaPipe's 33 landmarks, by index.
LANDMARKS = ("nose", "l_eye_inner", "l_eye", "l_eye_outer", "r_eye_inner", "r_eye", "r_eye_outer", "l_ear", "r_ear",
             "mouth_l", "mouth_r", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist", "l_pinky",
             "r_pinky", "l_index", "r_index", "l_thumb", "r_thumb", "l_hip", "r_hip", "l_knee", "r_knee", "l_ankle",
             "r_ankle", "l_heel", "r_heel", "l_toe", "r_toe")
#: A landmark is seen where MediaPipe's visibility (the likelihood that it is in the image and not
#: hidden) reaches this, and it lies inside the image.
VISIBILITY_MIN = 0.5
#: The longest gap filled from the neighbours in time (s): a third of a jumping jack's 1.1 s cycle.
#: A person out of the frame for longer has left it.
MAX_GAP_S = 0.35
#: The largest frame read (4K UHD).
MAX_PIXELS = 3840 * 2160
#: A second person in this share of the counted frames refuses the video.
SECOND_PERSON_SHARE = 0.25
#: How often the person detector counts the people (s); at most :data:`MAX_COUNTS` frames per file.
DETECTOR_STRIDE_S = 0.25
MAX_COUNTS = 60
#: The person detector's score for a person (MediaPipe Pose's own detection threshold).
DETECTION_SCORE = 0.5
#: The person's up (ankles → shoulders) within this of the image's up, in most frames.
UPRIGHT_MAX_DEG = 45.0
#: The landmarks are low-passed (zero phase) at this before retargeting: MediaPipe's 3D points jitter
#: by centimetres from frame to frame, and a jog's 0.7 s cycle (1.4 Hz) with its second harmonic stays
#: below it.
LANDMARK_CUTOFF_HZ = 3.0
#: Frame intervals that differ from their median by more than this share make a variable rate.
VARIABLE_RATE = 0.02
#: A file that decodes fewer than this share of the frames it declares is truncated.
TRUNCATED_SHARE = 0.9
#: The torso's landmarks: a frame without them seen is absent.
TORSO = ("l_shoulder", "r_shoulder", "l_hip", "r_hip")
_INDEX = {n: i for i, n in enumerate(LANDMARKS)}
_NEEDED = [_INDEX[n] for n in POINTS]


class VideoError(ImitlabError):
    """Base of the video errors (one line naming the file)."""


class VideoFormatError(VideoError, FormatError):
    """The file is not a video imitlab reads: suffix, size, undecodable, too long or too large."""


class VideoDataError(VideoError, DataError):
    """The video does not hold one upright person in the frame: no person, two people, one who leaves."""


class VideoUnavailableError(VideoError):
    """The extra ``imitlab[video]`` (mediapipe, OpenCV) is not installed."""


def video_available() -> tuple[bool, str]:
    """(True, "") when mediapipe and OpenCV import, else (False, the one line that says how to get them)."""
    try:
        _modules()
    except VideoUnavailableError as exc:
        return False, str(exc)
    return True, ""


def require_video() -> None:
    """Raise :class:`VideoUnavailableError` (one line) unless the extra is installed."""
    _modules()


def _modules():
    """cv2 and mediapipe's pose solution, imported quietly (Python keeps a module once imported)."""
    py = f"{sys.version_info.major}.{sys.version_info.minor}"
    try:
        with _quiet(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import cv2
            from mediapipe.python.solutions import pose
    except ImportError as exc:
        where = ("mediapipe 0.10.14 has no wheel for this Python " + py + ": use Python 3.10-3.12"
                 if sys.version_info >= (3, 13) else "run `make setup` (it installs the extra imitlab[video])")
        missing = (exc.name or "mediapipe").split(".")[0]
        raise VideoUnavailableError(f"reading a video needs mediapipe 0.10.14 and OpenCV ({missing} is missing): "
                                    f"{where}") from None
    return cv2, pose


@contextlib.contextmanager
def _quiet():
    """Run with the process's stderr (file descriptor 2) sent to a temporary file: FFmpeg, TensorFlow
    Lite and absl print to it from C++, and an error must stay one line.  Yields a text stream on the
    real stderr, for a progress bar."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        real = os.fdopen(os.dup(saved), "w")
        try:
            yield real
        finally:
            real.flush()
            real.close()
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)


def _err(kind, msg, source):
    return kind(msg, source=source)


@dataclass
class VideoInfo:
    """What the file says of itself: frame size, nominal rate, frame count and duration."""

    source: str
    width: int
    height: int
    rate_hz: float
    n_frames: int
    duration_s: float


def probe(path) -> VideoInfo:
    """Check the file before reading its frames (suffix, size, that it decodes, frame size, length).

    Raises
    ------
    VideoFormatError, VideoUnavailableError
    """
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise _err(VideoFormatError, f"unknown video format {path.suffix or '(no suffix)'!r}: expected "
                   + ", ".join(VIDEO_SUFFIXES[:-1]) + f" or {VIDEO_SUFFIXES[-1]}", path)
    try:
        if path.is_dir():
            raise _err(VideoFormatError, "is a folder, not a file", path)
        size = path.stat().st_size
    except FileNotFoundError:
        raise _err(VideoFormatError, "file not found", path) from None
    except OSError as exc:
        raise _err(VideoFormatError, f"cannot read: {exc.strerror}", path) from None
    if size == 0:
        raise _err(VideoFormatError, "empty file (0 bytes)", path)
    if size > MAX_MOCAP_BYTES:
        raise _err(VideoFormatError, f"{size} bytes: larger than the {MAX_MOCAP_BYTES} a motion file may have", path)
    cv2, _ = _modules()
    with _quiet():
        cap = cv2.VideoCapture(str(path))
        try:
            ok = cap.isOpened()
            frame = cap.read()[1] if ok else None
            w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
            fps, n = float(cap.get(cv2.CAP_PROP_FPS) or 0.0), int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        finally:
            cap.release()
    if frame is None:
        raise _err(VideoFormatError, "not a readable video: OpenCV decodes no frame from it (corrupt, truncated, "
                   "or a codec it lacks)", path)
    h, w = frame.shape[:2]
    if w * h > MAX_PIXELS:
        raise _err(VideoFormatError, f"frames of {w}x{h}: larger than the {MAX_PIXELS} pixels (4K) read", path)
    if not (math.isfinite(fps) and 1.0 <= fps <= 1000.0):
        raise _err(VideoFormatError, f"a frame rate of {fps:g} fps: outside 1-1000 fps", path)
    if n > MAX_FRAMES or n / fps > MAX_DURATION_S:
        raise _err(VideoFormatError, f"{n} frames at {fps:g} fps ({n / fps:.0f} s): longer than the "
                   f"{MAX_DURATION_S:g} s a motion may last; cut it first", path)
    return VideoInfo(str(path), w, h, fps, n, n / fps if n else float("nan"))


@dataclass
class VideoPose:
    """The pose of the person in a video, after the checks of :func:`read_pose`.

    Attributes
    ----------
    name, source : str
    rate_hz : float
        Even frame rate of ``t`` (the file's, or its median rate if it varied).
    t : ndarray (T,)
        Seconds from the first kept frame (the segment's start in ``t0``).
    world : ndarray (T, 33, 3)
        :data:`LANDMARKS` in metres, MediaPipe's camera-aligned axes (x right, y down, z away),
        filled where seen poorly.
    image : ndarray (T, 33, 2)
        Where each landmark lies in the image (0-1 of width and height).
    visibility : ndarray (T, 33)
    frame_index : ndarray (T,) of int
        The file's frame nearest each time (for showing it).
    report : dict
        See :func:`read_pose`.
    frames : list of bytes or None
        JPEG thumbnails of the file's frames (``thumbnails`` wide), when asked for.
    """

    name: str
    source: str
    rate_hz: float
    t: np.ndarray
    t0: float
    world: np.ndarray
    image: np.ndarray
    visibility: np.ndarray
    frame_index: np.ndarray
    report: dict
    frames: list | None = field(default=None, repr=False)

    def points(self, cutoff_hz: float | None = LANDMARK_CUTOFF_HZ) -> dict:
        """The points :func:`imitlab.io.positions.clip_from_positions` takes: name → (T, 3), metres,
        low-passed at ``cutoff_hz`` (zero phase; None: as MediaPipe gave them)."""
        pts = {n: self.world[:, _INDEX[n]] for n in POINTS}
        if cutoff_hz is None or len(self.t) < 16 or cutoff_hz >= 0.45 * self.rate_hz:
            return pts
        from scipy.signal import butter, sosfiltfilt

        sos = butter(2, cutoff_hz, fs=self.rate_hz, output="sos")
        return {n: sosfiltfilt(sos, v, axis=0) for n, v in pts.items()}

    def clip(self, cutoff_hz: float | None = LANDMARK_CUTOFF_HZ):
        """The :class:`~imitlab.io.mocap.MocapClip` of the person (roles of :data:`~imitlab.io.mocap.ROLES`,
        the person's frame from the landmarks, the feet on the floor: MediaPipe's points are centred at
        the hips): retarget it with ``axes=numpy.eye(3)``."""
        return clip_from_positions(self.points(cutoff_hz), self.rate_hz, name=self.name, source=self.source,
                                   grounded=True)


def read_pose(path, *, segment=None, progress=None, thumbnails: int | None = None,
              name: str | None = None) -> VideoPose:
    """Read a video of one person and return their pose (the checks of the module's docstring).

    Parameters
    ----------
    path : path-like
        mp4, mov, webm or avi.
    segment : (float, float), optional
        Seconds of the file to read (start, end).
    progress : callable (done, total), optional
        Called after each frame.
    thumbnails : int, optional
        Keep a JPEG of every frame, this many pixels wide (for a notebook).

    Returns
    -------
    VideoPose
        ``report``: ``frames`` (read), ``duration_s``, ``file_rate_hz``, ``rate_hz``, ``variable_rate``,
        ``pose_found_share`` (frames with a pose), ``landmarks_seen_share`` (frames with every
        landmark the retargeting needs seen), ``filled`` (landmark values filled from their
        neighbours), ``dropped_frames`` (absent frames cut at the ends), ``estimated`` (landmark →
        frames left to MediaPipe's estimate), ``people`` (the most people counted in a frame and
        the share of counted frames with two or more), ``upright_share``, ``size``, ``segment``.

    Raises
    ------
    VideoFormatError, VideoDataError, VideoUnavailableError
    """
    info = probe(path)
    path = Path(path)
    a, b = _segment(segment, info, path)
    raw = _run_model(path, info, a, b, progress, thumbnails)
    return _checked_pose(raw, info, path, name or path.stem, (a, b) if segment is not None else None)


def _segment(segment, info, path):
    if segment is None:
        return 0.0, math.inf
    try:
        a, b = (float(x) for x in segment)
    except (TypeError, ValueError):
        raise _err(VideoFormatError, f"segment {segment!r}: two numbers of seconds (start, end)", path) from None
    if not (math.isfinite(a) and math.isfinite(b) and 0 <= a < b):
        raise _err(VideoFormatError, f"segment {a:g}-{b:g} s: needs 0 <= start < end", path)
    if a >= info.duration_s:
        raise _err(VideoFormatError, f"segment {a:g}-{b:g} s starts after the video ends ({info.duration_s:.2f} s)",
                   path)
    return a, b


def _detector(pose_module):
    """MediaPipe's person detector alone (the first stage of the pose graph): every person's box."""
    from google.protobuf import text_format
    from mediapipe.framework import calculator_pb2
    from mediapipe.python.solution_base import SolutionBase

    cfg = text_format.Parse('input_stream: "image" output_stream: "detections" node { calculator: "PoseDetectionCpu" '
                            'input_stream: "IMAGE:image" output_stream: "DETECTIONS:detections" }',
                            calculator_pb2.CalculatorGraphConfig())
    return SolutionBase(graph_config=cfg, outputs=["detections"])


def _run_model(path, info, a, b, progress, thumbnails):
    """Decode the frames in [a, b] s and run the pose model on each, the detector on some."""
    cv2, mp_pose = _modules()
    total = info.n_frames if math.isinf(b) else max(1, int(round((min(b, info.duration_s) - a) * info.rate_hz)) + 1)
    out = {"t": [], "world": [], "image": [], "vis": [], "found": [], "counts": [],
           "thumbs": [] if thumbnails else None}
    stride = max(DETECTOR_STRIDE_S, info.duration_s / MAX_COUNTS if math.isfinite(info.duration_s) else 0.0)
    next_count = a
    with _quiet(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cap = cv2.VideoCapture(str(path))
        pose = mp_pose.Pose(static_image_mode=False, model_complexity=MODEL_COMPLEXITY, smooth_landmarks=True,
                            enable_segmentation=False, min_detection_confidence=DETECTION_SCORE,
                            min_tracking_confidence=0.5)
        det = _detector(mp_pose)
        try:
            last_t = -math.inf
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                t = cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0  # the frame's time stamp
                if not (math.isfinite(t) and t > last_t):
                    t = last_t + 1.0 / info.rate_hz if math.isfinite(last_t) else 0.0
                last_t = t
                if t < a - 1e-9:
                    continue
                if t > b + 1e-9 or len(out["t"]) >= MAX_FRAMES:
                    break
                rgb = np.ascontiguousarray(frame[:, :, ::-1])
                _one_frame(pose, rgb, t, out)
                if t >= next_count - 1e-9:
                    dets = det.process({"image": rgb}).detections or []
                    out["counts"].append(sum(1 for d in dets if d.score and d.score[0] >= DETECTION_SCORE))
                    next_count = t + stride
                if thumbnails:
                    small = cv2.resize(frame, (thumbnails, max(1, round(thumbnails * frame.shape[0] / frame.shape[1]))))
                    out["thumbs"].append(cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, 80])[1].tobytes())
                if progress is not None:
                    progress(len(out["t"]), total)
        finally:
            cap.release()
            pose.close()
            det.close()
    return out


def _one_frame(pose, rgb, t, out):
    r = pose.process(rgb)
    out["t"].append(t)
    if r.pose_world_landmarks is None or r.pose_landmarks is None:
        out["found"].append(False)
        out["world"].append(np.full((33, 3), np.nan))
        out["image"].append(np.full((33, 2), np.nan))
        out["vis"].append(np.zeros(33))
        return
    out["found"].append(True)
    out["world"].append(np.array([(p.x, p.y, p.z) for p in r.pose_world_landmarks.landmark]))
    out["image"].append(np.array([(p.x, p.y) for p in r.pose_landmarks.landmark]))
    out["vis"].append(np.array([p.visibility for p in r.pose_world_landmarks.landmark]))


def _runs(mask):
    """(start, stop) of each run of True in a boolean array."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(d[::2], d[1::2], strict=True))


def _checked_pose(raw, info, path, name, segment):
    """The checks 3-7 of the module's docstring on the model's raw output."""
    t = np.asarray(raw["t"], float)
    if len(t) < 2:
        raise _err(VideoFormatError, f"only {len(t)} frame{'s' if len(t) != 1 else ''} to read"
                   + (f" in the segment {segment[0]:g}-{segment[1]:g} s" if segment else ""), path)
    if segment is None and info.n_frames > 0 and len(t) < TRUNCATED_SHARE * info.n_frames:
        raise _err(VideoFormatError, f"truncated or corrupt: the file declares {info.n_frames} frames, "
                   f"{len(t)} decode", path)
    found = np.asarray(raw["found"], bool)
    world, image, vis = np.stack(raw["world"]), np.stack(raw["image"]), np.stack(raw["vis"])
    counts = np.asarray(raw["counts"], int)
    crowd = float(np.mean(counts >= 2)) if len(counts) else 0.0
    if not found.any():
        raise _err(VideoDataError, f"no person: MediaPipe finds no pose in any of the {len(t)} frames", path)
    if crowd >= SECOND_PERSON_SHARE:
        raise _err(VideoDataError, f"{counts.max()} people: the person detector sees two or more in "
                   f"{100 * crowd:.0f}% of the frames it counted; imitlab follows one person (crop or cut the video)",
                   path)
    inside = np.all((image >= 0.0) & (image <= 1.0), axis=-1)
    seen = found[:, None] & (vis >= VISIBILITY_MIN) & inside
    absent = ~np.all(seen[:, [_INDEX[n] for n in TORSO]], axis=1)
    step = float(np.median(np.diff(t)))
    longest = int(math.floor(MAX_GAP_S / step + 1e-9))  # the most frames a gap may hold
    for s, e in _runs(absent):
        if e - s > longest or (s == 0 and e == len(t)):
            raise _err(VideoDataError, f"the person is out of the frame (or not found) from {t[s]:.2f} to "
                       f"{t[e - 1]:.2f} s ({e - s} frames); imitlab follows a person who stays in view: cut the "
                       "clip to where they are (--segment-seconds)", path)
    lead, trail = int(np.argmax(~absent)), int(np.argmax(~absent[::-1]))
    keep = np.arange(lead, len(t) - trail)
    seen_share = float(np.mean(np.all(seen[:, _NEEDED], axis=1)))
    t, world, image, vis, seen, found = (x[keep] for x in (t, world, image, vis, seen, found))
    upright = _upright_share(world, found)
    if upright < 0.5:
        raise _err(VideoDataError, f"the person is upright in only {100 * upright:.0f}% of the frames (feet below the "
                   f"shoulders within {UPRIGHT_MAX_DEG:g} deg of the image's up): lying, upside down, or a video "
                   "turned on its side (rotate it upright)", path)
    world, image, filled, estimated = _fill(t, world, image, seen, longest)
    rate = 1.0 / step
    if abs(rate - round(rate)) < 1e-6 * rate:  # 0.04 s steps are 25 Hz, not 24.999999999999982
        rate = float(round(rate))
    variable = bool(np.max(np.abs(np.diff(t) - step)) > VARIABLE_RATE * step)
    tf = t - t[0]
    tt = np.arange(int(math.floor(tf[-1] * rate + 1e-9)) + 1) / rate if variable else tf
    if variable:  # resampled onto even steps, linearly in time
        world, image, vis = (np.apply_along_axis(lambda y: np.interp(tt, tf, y), 0, x) for x in (world, image, vis))
    frame_index = keep[np.clip(np.searchsorted(tf, tt - 0.5 * step), 0, len(tf) - 1)]
    report = {"frames": int(len(raw["t"])), "duration_s": float(tt[-1] + step), "file_rate_hz": info.rate_hz,
              "rate_hz": rate, "variable_rate": variable, "pose_found_share": float(np.mean(raw["found"])),
              "landmarks_seen_share": seen_share, "filled": filled, "dropped_frames": int(len(raw["t"]) - len(keep)),
              "estimated": estimated, "people": {"most": int(counts.max()) if len(counts) else 0,
                                                 "two_or_more_share": crowd, "frames_counted": int(len(counts))},
              "upright_share": upright, "size": [info.width, info.height],
              "segment": list(segment) if segment else None, "model_complexity": MODEL_COMPLEXITY}
    return VideoPose(name, str(path), rate, tt, float(t[0]), world, image, vis, frame_index, report, raw["thumbs"])


def _upright_share(world, found):
    """Share of the frames whose ankles → shoulders line is within UPRIGHT_MAX_DEG of the image's up (−y)."""
    sh = 0.5 * (world[:, _INDEX["l_shoulder"]] + world[:, _INDEX["r_shoulder"]])
    an = 0.5 * (world[:, _INDEX["l_ankle"]] + world[:, _INDEX["r_ankle"]])
    v = sh - an
    n = np.linalg.norm(v, axis=1)
    ok = found & (n > 1e-6)
    cos = -v[ok, 1] / n[ok]
    return float(np.mean(cos >= math.cos(math.radians(UPRIGHT_MAX_DEG)))) if ok.any() else 0.0


def _fill(t, world, image, seen, longest):
    """Frames without a pose take every landmark from the frames on either side (linearly in time); a
    needed landmark's unseen runs inside the clip of at most ``longest`` frames are filled the same way;
    longer runs (and runs at the ends) keep MediaPipe's estimate.  Returns the filled copies, the
    number of needed landmark values filled, and landmark → frames left to the estimate."""
    world, image = world.copy(), image.copy()
    posed = ~np.isnan(world[:, 0, 0])
    for x in (world, image):
        if not posed.all():
            x[~posed] = np.apply_along_axis(lambda y: np.interp(t[~posed], t[posed], y[posed]), 0, x)
    filled, estimated = 0, {}
    for i in _NEEDED:
        left = 0
        for s, e in _runs(~seen[:, i]):
            if s > 0 and e < len(t) and e - s <= longest:
                for x in (world, image):
                    w = (t[s:e] - t[s - 1]) / (t[e] - t[s - 1])
                    x[s:e, i] = x[s - 1, i] + w[:, None] * (x[e, i] - x[s - 1, i])
                filled += e - s
            else:
                left += e - s
        if left:
            estimated[LANDMARKS[i]] = left
    return world, image, filled, estimated
