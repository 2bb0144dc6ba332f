"""What a performance achieved: end-effector error, foot skating, limits, tilt, the CoM's margin, foot
lift; the CoM and the support polygon frame by frame; a standing pose's geometry (robot layer: MuJoCo).

Measured on the robot's kinematics from joint angles and a floating base, e.g. a performance in physics
(:class:`imitlab.sim.SimResult`'s ``q`` and ``base``).
"""

from __future__ import annotations

import math

import numpy as np

from ..joints import SIDES
from ..robot import Robot
from .person import Person
from .supports import polygon_margin, support_polygon
from .tasks import flat

__all__ = ["metrics", "support_track", "pose_geometry", "ON_FLOOR_M", "AT_LIMIT_DEG"]

#: A sole whose lowest corner is below this (m) is on the floor.
ON_FLOOR_M = 0.004
#: A commanded joint within this (deg) of a limit is at the limit.
AT_LIMIT_DEG = 0.05


def _tilt_deg(Rt) -> float:
    return math.degrees(math.acos(float(np.clip(Rt[2, 2], -1, 1))))


def _skating(sole_xy, on, rate_hz) -> dict:
    """The horizontal speed of each sole between two frames it is on the floor in (mm/s): mean, max."""
    speeds = []
    for s in SIDES:
        v = np.linalg.norm(np.diff(sole_xy[s], axis=0), axis=1) * rate_hz
        speeds.append(v[on[s][1:] & on[s][:-1]])
    sp = np.concatenate(speeds) * 1000
    return {"mean": float(sp.mean()) if len(sp) else 0.0, "max": float(sp.max()) if len(sp) else 0.0}


def _limb_errors(rob, d, H, person, k, ee):
    """The frame's hand and foot errors (m): robot's vector against the person's, scaled, heading frame."""
    for s in SIDES:
        hv = H.T @ (d.site_xpos[rob.site[s]["hand"]] - d.xpos[rob.body[s]["shoulder"]])
        fv = H.T @ (d.xpos[rob.body[s]["ankle"]] - d.xpos[rob.body[s]["hip"]])
        ee[f"{s}_hand"].append(np.linalg.norm(hv - rob.arm_len[s] * person.hand[s][k]))
        ee[f"{s}_foot"].append(np.linalg.norm(fv - rob.leg_len[s] * person.foot[s][k]))


def metrics(q_deg, base, person: Person | None = None, *, robot: Robot | None = None, rate_hz: float = 50.0,
            contact_height: float = ON_FLOOR_M, q_command=None) -> dict:
    """What a performance achieved, from its joint angles and floating base (e.g. from physics).

    Parameters
    ----------
    q_deg : array_like (T, 17)
        Joint angles reached (e.g. ``SimResult.q``), degrees.
    base : array_like (T, 7)
        The floating base (``SimResult.base``).
    person : Person, optional
        For the end-effector error.
    contact_height : float
        A sole whose lowest corner is below this (m) is on the floor.
    q_command : array_like (T, 17), optional
        The commanded angles, for ``clipped_share`` (default ``q_deg``).

    Returns
    -------
    dict
        ``end_effector_error_mm`` (``l_hand``, ``r_hand``, ``l_foot``, ``r_foot``: mean |robot − scaled
        person| of the hand − shoulder and ankle − hip vectors in the heading frame, robot scale),
        ``foot_skating_mm_s`` (mean and max horizontal speed of a sole on the floor),
        ``clipped_share`` (frames with a commanded joint at a limit), ``max_tilt_deg``,
        ``com_margin_mm`` (min and mean distance of the CoM inside the support polygon of the soles
        on the floor; negative outside), ``feet_on_floor_share`` and ``foot_lift_mm`` (per side, the
        highest its sole's lowest corner rose).
    """
    rob = robot or Robot()
    q = np.atleast_2d(np.asarray(q_deg, float))
    T = len(q)
    ee = {f"{s}_{p}": [] for s in SIDES for p in ("hand", "foot")}
    sole_xy = {s: np.empty((T, 2)) for s in SIDES}
    on = {s: np.empty(T, bool) for s in SIDES}
    lift = {s: np.empty(T) for s in SIDES}
    margin, tilt = np.empty(T), np.empty(T)
    for k in range(T):
        d = rob.pose(q[k], base[k])
        Rt = d.xmat[rob.torso].reshape(3, 3)
        tilt[k] = _tilt_deg(Rt)
        if person is not None:
            _limb_errors(rob, d, flat(Rt), person, k, ee)
        for s in SIDES:
            corners = rob.sole_corners(d, s)
            sole_xy[s][k] = d.site_xpos[rob.site[s]["sole"]][:2]
            on[s][k] = corners[:, 2].min() < contact_height
            lift[s][k] = corners[:, 2].min()
        pts = [rob.sole_corners(d, s) for s in SIDES if on[s][k]]
        margin[k] = 1000 * polygon_margin(d.subtree_com[1], support_polygon(np.vstack(pts))) if pts else np.nan
    qc = q if q_command is None else np.asarray(q_command, float)
    at_limit = (qc <= rob.lo + AT_LIMIT_DEG) | (qc >= rob.hi - AT_LIMIT_DEG)
    seen = np.isfinite(margin).any()
    out = {"foot_skating_mm_s": _skating(sole_xy, on, rate_hz),
           "clipped_share": float(at_limit.any(axis=1).mean()),
           "max_tilt_deg": float(tilt.max()),
           "com_margin_mm": {"min": float(np.nanmin(margin)) if seen else None,
                             "mean": float(np.nanmean(margin)) if seen else None},
           "feet_on_floor_share": {s: float(on[s].mean()) for s in SIDES},
           "foot_lift_mm": {s: 1000 * float(lift[s].max()) for s in SIDES}}
    if person is not None:
        out["end_effector_error_mm"] = {k: 1000 * float(np.mean(v)) for k, v in ee.items()}
    return out


def support_track(q_deg, base, *, robot: Robot | None = None, contact_height: float = ON_FLOOR_M):
    """The centre of mass on the floor and the support polygon, frame by frame, of a performance.

    Returns
    -------
    com : ndarray (T, 3)
        The CoM (world); its projection on the floor is its x, y.
    polygons : list of ndarray (n, 2)
        The convex hull of the soles on the floor (empty (0, 2) with both feet up).
    """
    rob = robot or Robot()
    q = np.atleast_2d(np.asarray(q_deg, float))
    com = np.empty((len(q), 3))
    polys = []
    for k in range(len(q)):
        d = rob.pose(q[k], base[k])
        com[k] = d.subtree_com[1]
        pts = [c for s in SIDES for c in [rob.sole_corners(d, s)] if c[:, 2].min() < contact_height]
        polys.append(support_polygon(np.vstack(pts)) if pts else np.zeros((0, 2)))
    return com, polys


def pose_geometry(q_deg, *, robot: Robot | None = None) -> dict:
    """A pose standing flat on both soles: ``tilt_deg`` (the torso's z axis from the soles' normal),
    ``com_ahead_mm`` (the CoM ahead of the middle of the soles; negative: behind) and
    ``hip_ahead_mm`` (the right hip ahead of the right ankle), in the soles' frame."""
    rob = robot or Robot()
    d = rob.pose(q_deg)
    R = d.site_xmat[rob.site["r"]["sole"]].reshape(3, 3)
    up = d.xmat[rob.torso].reshape(3, 3)[:, 2]
    mid = 0.5 * (d.site_xpos[rob.site["l"]["sole"]] + d.site_xpos[rob.site["r"]["sole"]])
    return {"tilt_deg": math.degrees(math.acos(float(np.clip(R[:, 2] @ up, -1.0, 1.0)))),
            "com_ahead_mm": 1000 * float((R.T @ (d.subtree_com[1] - mid))[0]),
            "hip_ahead_mm": 1000 * float((R.T @ (d.xpos[rob.body["r"]["hip"]] - d.xpos[rob.body["r"]["ankle"]]))[0])}
