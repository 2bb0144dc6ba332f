"""A motion-capture clip filmed as a mannequin by MuJoCo's offscreen renderer: videos of a known motion.

A video whose motion is known joint for joint is the ground truth for the video reader
(:mod:`imitlab.io.video`): :func:`render_clip` draws a :class:`~imitlab.io.mocap.MocapClip` as capsules
(limbs, trunk) and an ellipsoid head in skin, shirt, trousers and shoes, films it with a still camera
and writes the frames with OpenCV; it returns the clip's own joint positions at the filmed instants,
so that the landmarks MediaPipe reads from the video can be compared with them limb by limb
(:func:`imitlab.io.positions.limb_errors_deg`).  Options stage what a reader must refuse: a second
person, a person who walks out of the picture, an empty scene.

Rendering needs an OpenGL context without a display: set ``MUJOCO_GL=egl`` (or ``osmesa``) before
MuJoCo is first imported; ``python -m imitlab.viz.mannequin`` does so.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

__all__ = ["render_clip", "truth_points", "main"]

_CMU_TO_ROBOT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_SKIN, _SHIRT, _TROUSERS, _SHOES = (0.87, 0.67, 0.53, 1.0), (0.2, 0.32, 0.7, 1.0), (0.22, 0.22, 0.25, 1.0), \
    (0.08, 0.08, 0.08, 1.0)
#: Capsule radius (m) and colour of each body part (roles of imitlab.io.mocap.ROLES; other bones trunk).
_LOOK = {"upper_arm": (0.048, _SHIRT), "forearm": (0.04, _SKIN), "thigh": (0.075, _TROUSERS),
         "shank": (0.055, _TROUSERS), "foot": (0.04, _SHOES)}
_TRUNK = (0.13, _SHIRT)
_XML = """<mujoco><visual><global offwidth="{w}" offheight="{h}"/><headlight ambient=".45 .45 .45"
diffuse=".5 .5 .5"/></visual><asset><texture name="g" type="2d" builtin="checker" rgb1=".75 .75 .72"
rgb2=".65 .65 .62" width="64" height="64"/><material name="g" texture="g" texrepeat="10 10"/><texture
name="sky" type="skybox" builtin="gradient" rgb1=".75 .82 .9" rgb2=".95 .95 .95" width="64" height="64"/>
</asset><worldbody><light pos="2 1 4" dir="-0.5 -0.25 -1"/><geom type="plane" size="20 20 .1" material="g"/>
</worldbody></mujoco>"""


def _points(clip, frames, axes):
    """The clip's bone starts and ends at ``frames`` in robot axes and metres, feet on the floor (z = 0),
    the mean root over the frames at the origin."""
    P = np.asarray(axes, float)
    u = clip.unit_m or 1.0
    s = clip.starts[frames] @ P.T * u
    e = clip.ends[frames] @ P.T * u
    floor = min(s[..., 2].min(), e[..., 2].min())
    shift = np.array([s[:, 0, 0].mean(), s[:, 0, 1].mean(), floor])
    return s - shift, e - shift


def truth_points(clip, starts, ends) -> dict:
    """The points of :data:`imitlab.io.positions.POINTS` from bone starts and ends of a clip with roles
    (ears and heels placed from the head and the ankles)."""
    r, idx = clip.roles, {b: i for i, b in enumerate(clip.bones)}

    def at(part, end):
        return (ends if end else starts)[:, idx[r[part]]]

    out = {}
    for s in "lr":
        out.update({f"{s}_shoulder": at(f"{s}_upper_arm", False), f"{s}_elbow": at(f"{s}_upper_arm", True),
                    f"{s}_wrist": at(f"{s}_forearm", True), f"{s}_hip": at(f"{s}_thigh", False),
                    f"{s}_knee": at(f"{s}_thigh", True), f"{s}_ankle": at(f"{s}_shank", True),
                    f"{s}_toe": at(f"{s}_foot", True)})
        out[f"{s}_heel"] = out[f"{s}_ankle"] - 0.05 * (out[f"{s}_toe"] - out[f"{s}_ankle"])
    head = 0.5 * (at("head", False) + at("head", True))
    side = out["l_shoulder"] - out["r_shoulder"]
    side /= np.linalg.norm(side, axis=-1, keepdims=True)
    out["l_ear"], out["r_ear"] = head + 0.075 * side, head - 0.075 * side
    return out


def _look(clip, bone):
    for role, b in clip.roles.items():
        if b == bone:
            for part, look in _LOOK.items():
                if role.endswith(part):
                    return look
            return (0.0, _SKIN) if role == "head" else _TRUNK
    if "hip" in bone:
        return 0.08, _TROUSERS
    return (0.045, _SKIN) if "neck" in bone else (0.055, _SHIRT) if "clavicle" in bone else _TRUNK


def _geom(scene, kind, size, pos, mat, rgba):
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    mujoco.mjv_initGeom(g, kind, np.asarray(size, float), np.asarray(pos, float), np.asarray(mat, float).ravel(),
                        np.array(rgba, np.float32))
    return g


def _face(scene, centre, R):
    """Eyes, nose, mouth and hair on a head at ``centre`` whose frame (columns forward, left, up) is ``R``:
    without a face the pose model takes the front of a mannequin for its back."""
    import mujoco

    sph, ell = mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID
    f, left, up = R[:, 0], R[:, 1], R[:, 2]
    _geom(scene, ell, (0.1, 0.092, 0.08), centre - 0.018 * f + 0.045 * up, R, (0.25, 0.16, 0.1, 1.0))  # hair
    for side in (1.0, -1.0):
        _geom(scene, sph, (0.016, 0, 0), centre + 0.078 * f + 0.034 * side * left + 0.02 * up, np.eye(3),
              (0.97, 0.97, 0.97, 1.0))
        _geom(scene, sph, (0.009, 0, 0), centre + 0.09 * f + 0.034 * side * left + 0.02 * up, np.eye(3),
              (0.1, 0.07, 0.05, 1.0))
    _geom(scene, sph, (0.017, 0, 0), centre + 0.095 * f - 0.01 * up, np.eye(3), _SKIN)  # nose
    _geom(scene, ell, (0.01, 0.028, 0.007), centre + 0.083 * f - 0.045 * up, R, (0.6, 0.25, 0.25, 1.0))  # mouth


def _draw(scene, clip, s, e, shift, looks):
    import mujoco

    hi = clip.index(clip.roles["head"])
    for i, (rad, rgba) in enumerate(looks):
        if clip.lengths[i] <= 0:
            continue
        a, b = s[i] + shift, e[i] + shift
        if i == hi:
            left = s[clip.index(clip.roles["l_upper_arm"])] - s[clip.index(clip.roles["r_upper_arm"])]
            up = b - a
            up /= np.linalg.norm(up)
            left = left - np.dot(left, up) * up
            left /= np.linalg.norm(left)
            R = np.column_stack([np.cross(left, up), left, up])
            centre = 0.5 * (a + b)
            _geom(scene, mujoco.mjtGeom.mjGEOM_ELLIPSOID, (0.095, 0.082, 0.115), centre, R, _SKIN)
            _face(scene, centre, R)
        else:
            g = _geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, (0, 0, 0), (0, 0, 0), np.eye(3), rgba)
            if g is not None:
                mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, rad, a, b)


def render_clip(clip, path, *, fps: float = 30.0, size=(480, 640), yaw_deg: float = 0.0, distance: float = 3.4,
                seconds: float | None = None, people: int = 1, leave_at: float | None = None, empty: bool = False,
                axes=_CMU_TO_ROBOT) -> dict:
    """Film ``clip`` as a mannequin and write the video to ``path`` (``.mp4``: MPEG-4 part 2; ``.avi``: MJPEG).

    Parameters
    ----------
    fps : float
        Frames per second of the video (the clip is sampled at the nearest frame).
    size : (height, width)
    yaw_deg : float
        The camera's place around the person: 0 in front, 90 on their left.
    seconds : float, optional
        How much of the clip (default all of it).
    people : int
        1, or 2: a second mannequin 1 m to the first's right, doing the same half a cycle later.
    leave_at : float, optional
        From this time (s) the person walks out of the picture to their right at 1.5 m/s.
    empty : bool
        Film the floor alone.

    Returns
    -------
    dict
        ``t`` (the frames' times, s) and ``points`` (name → (T, 3), metres, robot axes: the first
        person's joints, :func:`truth_points`).
    """
    import cv2
    import mujoco

    dur = clip.duration if seconds is None else min(seconds, clip.duration)
    t = np.arange(int(math.floor(dur * fps + 1e-9)) + 1) / fps
    frames = np.clip(np.round(t * clip.rate_hz).astype(int), 0, clip.n_frames - 1)
    s, e = _points(clip, frames, axes)
    h, w = size
    model = mujoco.MjModel.from_xml_string(_XML.format(w=w, h=h))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.0, 0.0, 0.9)
    cam.distance, cam.azimuth, cam.elevation = distance, 180.0 + yaw_deg, -4.0
    looks = [_look(clip, b) for b in clip.bones]
    fourcc = "MJPG" if str(path).lower().endswith(".avi") else "mp4v"
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, (w, h))
    renderer = mujoco.Renderer(model, h, w)
    try:
        for k in range(len(t)):
            renderer.update_scene(data, camera=cam)
            if not empty:
                walk = 0.0 if leave_at is None else max(0.0, t[k] - leave_at) * 1.5
                _draw(renderer.scene, clip, s[k], e[k], np.array([0.0, -walk, 0.0]), looks)
                if people == 2:
                    j = (k + len(t) // 2) % len(t)
                    _draw(renderer.scene, clip, s[j], e[j], np.array([0.0, -1.0, 0.0]), looks)
            out.write(np.ascontiguousarray(renderer.render()[:, :, ::-1]))
    finally:
        renderer.close()
        out.release()
    return {"t": t, "points": truth_points(clip, s, e)}


def main(argv=None) -> int:
    """``python -m imitlab.viz.mannequin AMC OUT [--fps F] [--yaw D] [--seconds S] [--people 2] [--leave-at T]
    [--empty] [--truth OUT.npz]``: film a CMU AMC clip (read through the shipped excerpt's skeleton)."""
    import argparse

    os.environ.setdefault("MUJOCO_GL", "egl")
    p = argparse.ArgumentParser(prog="python -m imitlab.viz.mannequin")
    p.add_argument("amc")
    p.add_argument("out")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--yaw", type=float, default=0.0)
    p.add_argument("--seconds", type=float)
    p.add_argument("--people", type=int, default=1)
    p.add_argument("--leave-at", type=float)
    p.add_argument("--empty", action="store_true")
    p.add_argument("--truth", help="write the joints' positions (t and each point) to this .npz")
    a = p.parse_args(argv)
    from ..io.cmu_excerpt import read_segment

    clip = read_segment(a.amc)[0]
    res = render_clip(clip, a.out, fps=a.fps, yaw_deg=a.yaw, seconds=a.seconds, people=a.people,
                      leave_at=a.leave_at, empty=a.empty)
    if a.truth:
        np.savez(a.truth, t=res["t"], **res["points"])
    print(f"{a.out}: {len(res['t'])} frames at {a.fps:g} fps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
