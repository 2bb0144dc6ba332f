"""Does the robot follow the person?  A verdict from the balance step's metrics (pure Python).

The end-effector error (:func:`imitlab.balance.metrics`: the mean distance between the robot's hand
and foot vectors, shoulder → hand and hip → ankle, and the person's scaled to the robot) says whether
the robot does what the person did; "it stands" does not.  The bounds are scaled to the robot's limbs:

* each hand within :data:`HAND_BOUND` of the robot's arm length (1.0: 129 mm on the KHR-2HV; an error
  of one arm length is a hand pointing some 60° away from the person's);
* each foot within :data:`FOOT_BOUND` of its leg length (0.5: 59 mm; the feet stay under the hips);
* the torso's largest tilt within :data:`TILT_BOUND_DEG`;
* the share of frames with a joint held at a limit is reported beside them, not a reason to refuse: a
  limit is what the robot has (the CMU knee raises hold an elbow at its limit in most of their frames,
  docs/mocap.md), and a robot that does not follow shows it in its hands and feet.

``import-mocap`` refuses a motion that does not follow (exit 2, one line naming the worst end-effector
and its error; ``--accept-poor-following`` keeps it); ``human`` reports the verdict per exercise.
"""

from __future__ import annotations

__all__ = ["HAND_BOUND", "FOOT_BOUND", "TILT_BOUND_DEG", "following", "refusal"]

#: A hand's mean error, in the robot's arm lengths.
HAND_BOUND = 1.0
#: A foot's mean error, in the robot's leg lengths.
FOOT_BOUND = 0.5
#: The torso's largest tilt from the vertical (deg).
TILT_BOUND_DEG = 20.0


def following(metrics: dict, arm_len_m: float, leg_len_m: float) -> dict:
    """The verdict on one performance.

    Parameters
    ----------
    metrics : dict
        :func:`imitlab.balance.metrics` of the performance, with ``end_effector_error_mm``,
        ``max_tilt_deg`` and ``clipped_share``.
    arm_len_m, leg_len_m : float
        The robot's arm (shoulder to hand tip) and leg (hip to ankle) lengths.

    Returns
    -------
    dict
        ``follows`` (bool), ``bounds`` (``hand_mm``, ``foot_mm``, ``tilt_deg``),
        ``error_share`` (end-effector → its error over its bound), ``worst`` (the end-effector furthest
        over its bound, or the nearest to it), ``worst_error_mm``, ``tilt_deg``, ``limit_share`` and
        ``failed`` (the criteria that are over their bounds).
    """
    ee = metrics["end_effector_error_mm"]
    bounds = {"hand_mm": 1000 * HAND_BOUND * arm_len_m, "foot_mm": 1000 * FOOT_BOUND * leg_len_m,
              "tilt_deg": TILT_BOUND_DEG}
    share = {k: v / bounds["hand_mm" if k.endswith("hand") else "foot_mm"] for k, v in ee.items()}
    worst = max(share, key=share.get)
    failed = [k for k, v in share.items() if v > 1.0]
    if metrics["max_tilt_deg"] > TILT_BOUND_DEG:
        failed.append("tilt")
    return {"follows": not failed, "bounds": {k: round(v, 3) for k, v in bounds.items()},
            "error_share": {k: round(v, 4) for k, v in share.items()}, "worst": worst,
            "worst_error_mm": round(float(ee[worst]), 3), "tilt_deg": round(float(metrics["max_tilt_deg"]), 3),
            "limit_share": round(float(metrics["clipped_share"]), 4), "failed": failed}


def refusal(name: str, verdict: dict) -> str:
    """One line: why the robot does not follow, naming the worst end-effector and its error."""
    b = verdict["bounds"]
    part = verdict["worst"].replace("l_", "left ").replace("r_", "right ")
    bound = b["hand_mm"] if verdict["worst"].endswith("hand") else b["foot_mm"]
    extra = []
    if "tilt" in verdict["failed"]:
        extra.append(f"the torso tilts {verdict['tilt_deg']:.0f}° (bound {b['tilt_deg']:.0f}°)")
    return (f"{name}: the robot does not follow the person: its {part} is {verdict['worst_error_mm']:.0f} mm off "
            f"on average (bound {bound:.0f} mm)" + (f"; {'; '.join(extra)}" if extra else "")
            + "; check the file's axes (--up, --forward) and the skeleton map, or pass --accept-poor-following")
