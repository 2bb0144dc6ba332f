"""Kondo RCB-3 motion files (``.RCB``), the KHR-2HV's native format (FACTS §4–5).

An RCB file is INI-style text (CRLF, Shift-JIS names).  ``[GraphicalEdit]`` names the motion,
its ``Start`` item and ``Ctrl`` button; each ``[ItemN]`` is a pose (Type 0), a command or comment
(Type 1) or a condition (Type 2), with ``Prm`` = speed then the 24 servo channels; each
``[LinkN]`` goes from ``Origin`` to ``Final``, taken by default (``Main`` = 0) or only when the
item's condition fired (``Main`` ≠ 0).  A motion is a graph walk from ``Start`` until an item has
no outgoing link.

Timing follows the Webots simulator model (FACTS §4–5): in a pose step every changed joint moves
linearly so that all arrive together after max|Δ| / v(speed), then holds one 32 ms tick; command,
branch and comment items take one tick.  Every motion starts from the zero pose at t = 0.

Conditions are not in the file, so they are explicit options: the remote-control button is held
for the first ``button_hold_s`` seconds (default 10 s, as FACTS §5), with the motion's own
``Ctrl`` code unless ``button`` is given; the AD inputs read ``ad`` (gyro pitch/roll 276 at rest,
AD3 = 380: face up); sensor mixing is off.

The package has three parts: :mod:`~imitlab.io.rcb.format` (the file format and the player model,
reading), :mod:`~imitlab.io.rcb.bounds` (how closely any RCB file can play a motion) and
:mod:`~imitlab.io.rcb.planner` (keyframing a motion into an RCB file, writing).
"""

from .bounds import speed_bound, step_bound
from .format import (
    CHANNELS,
    MAX_ITEMS,
    MAX_RATE_HZ,
    MAX_RCB_BYTES,
    TICK_S,
    V_MAX,
    V_MIN,
    RCBFormatError,
    RCBMotion,
    angle_to_value,
    angles_to_values,
    keyframe_walk,
    parse_rcb,
    parse_rcb_text,
    read_rcb,
    speed_to_velocity,
    value_to_angle,
    values_to_angles,
    velocity_to_speed,
)
from .planner import RCBExport, export_rcb, motion_to_rcb, plan_rcb, write_rcb

__all__ = ["RCBFormatError", "RCBMotion", "RCBExport", "parse_rcb", "parse_rcb_text", "read_rcb", "write_rcb",
           "motion_to_rcb", "export_rcb", "plan_rcb", "keyframe_walk", "speed_bound", "step_bound",
           "speed_to_velocity", "velocity_to_speed", "value_to_angle", "angle_to_value", "values_to_angles",
           "angles_to_values", "TICK_S", "CHANNELS", "V_MAX", "V_MIN", "MAX_RATE_HZ", "MAX_RCB_BYTES", "MAX_ITEMS"]
