"""matplotlib figures used by the notebooks."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..joints import JOINT_NAMES
from ..robot import forward_kinematics, pose_vector

#: Parent -> child links of the kinematic chain drawn as a stick figure (body and site names).
CHAIN = [
    ("torso", "head"), ("head", "head_top"),
    ("torso", "l_shoulder"), ("l_shoulder", "l_upper_arm"), ("l_upper_arm", "l_forearm"), ("l_forearm", "l_hand_tip"),
    ("torso", "r_shoulder"), ("r_shoulder", "r_upper_arm"), ("r_upper_arm", "r_forearm"), ("r_forearm", "r_hand_tip"),
    ("torso", "l_hip"), ("l_hip", "l_thigh"), ("l_thigh", "l_shank"), ("l_shank", "l_ankle"), ("l_ankle", "l_foot"),
    ("l_foot", "l_sole"),
    ("torso", "r_hip"), ("r_hip", "r_thigh"), ("r_thigh", "r_shank"), ("r_shank", "r_ankle"), ("r_ankle", "r_foot"),
    ("r_foot", "r_sole"),
]


def plot_kinematic_chain(pose=None, ax=None, *, title="KHR-2HV kinematic chain"):
    """Front (y-z) and side (x-z) stick figures of the chain at a pose.

    Parameters
    ----------
    pose : dict or array_like, optional
        ``{joint: degrees}`` or a 17-vector; default the zero pose.
    ax : pair of Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    q = pose_vector(pose) if (pose is None or isinstance(pose, dict)) else np.asarray(pose, float)
    fk = forward_kinematics(q)
    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(8, 4.5))
    else:
        fig = ax[0].figure
    for a, (i, label) in zip(ax, [(1, "y (m), robot's left"), (0, "x (m), forward")], strict=False):
        for parent, child in CHAIN:
            p, c = fk[parent][0], fk[child][0]
            colour = "tab:blue" if child.startswith("l_") else "tab:red" if child.startswith("r_") else "k"
            a.plot([p[i], c[i]], [p[2], c[2]], "-o", color=colour, ms=3, lw=2)
        a.set_xlabel(label)
        a.set_ylabel("z (m)")
        a.set_aspect("equal")
        a.grid(alpha=0.3)
    ax[0].invert_xaxis()  # seen from the front: the robot's left is on the right
    ax[0].set_title("front")
    ax[1].set_title("side")
    fig.suptitle(title)
    return fig


def plot_joints(motion, joints=None, ax=None, **kw):
    """Angles in degrees against time for some joints of a Motion."""
    joints = list(joints) if joints is not None else list(motion.joint_names)
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.5))
    for j in joints:
        ax.plot(motion.t, motion.column(j), label=j, **kw)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    return ax


__all__ = ["plot_kinematic_chain", "plot_joints", "plot_fig7", "plot_orders", "CHAIN", "JOINT_NAMES"]


def plot_fig7(fig7, ax=None):
    """Fig. 7: motion error of each driving joint, modified (or learned) beside learned."""
    if ax is None:
        _, ax = plt.subplots(figsize=(12, 3.4))
    labels = [f"{f['motion']}{f['joint_number']}" for f in fig7]
    x = np.arange(len(fig7))
    err = [f["error_deg"] for f in fig7]
    learned = [f["learned_error_deg"] for f in fig7]
    colours = ["tab:blue" if f["modified"] else "tab:orange" for f in fig7]
    ax.bar(x - 0.2, err, 0.4, color=colours, label="imitative (blue: modified, orange: learned)")
    ax.bar(x + 0.2, learned, 0.4, color="0.6", label="if learned")
    from ..paper import FIG7_MAX_MODIFIED_DEG
    ax.axhline(FIG7_MAX_MODIFIED_DEG, color="k", ls="--", lw=0.8, label=f"paper: modified ≤ {FIG7_MAX_MODIFIED_DEG:g}°")
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=90, fontsize=7)
    ax.set_ylabel("err (deg, eq. 16)")
    ax.legend(fontsize=8)
    return ax


def plot_orders(orders, pareto, ax=None):
    """Every learning order as a point of (cost, summed error), with the Pareto front."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    c = np.array([o["cost"] for o in orders])
    e = np.array([o["error"] for o in orders])
    jitter = np.random.default_rng(0).uniform(-0.25, 0.25, len(c))
    ax.scatter(c + jitter, e, s=4, alpha=0.3, label=f"{len(orders)} orders")
    ax.plot([p["cost"] for p in pareto], [p["error"] for p in pareto], "r.-", label="Pareto front")
    ax.set_xlabel("learning cost")
    ax.set_ylabel("summed error (deg)")
    ax.legend()
    return ax
