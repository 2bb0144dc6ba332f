"""The balance step's settings: one frozen type, every parameter once, and the fallback rungs as values.

:class:`BalanceSettings` holds the task weights, the margins, the timings and the speeds of
:func:`imitlab.balance.balance`; :data:`RUNGS` are the settings :func:`imitlab.balance.balance_and_perform`
tries in turn until the robot stands in physics, each written as the settings that differ from the
defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import ConfigError

__all__ = ["BalanceSettings", "RUNGS"]

_POSITIVE = ("iterations", "com_accel", "swing_speed", "swing_joint_speed")
_NON_NEGATIVE = ("posture_cost", "hand_cost", "foot_cost", "stance_cost", "com_cost", "torso_cost", "margin",
                 "lift_margin", "preview_s", "min_single_s", "torso_min_height", "warmup_s")


@dataclass(frozen=True)
class BalanceSettings:
    """How the balance step follows a motion.

    Attributes
    ----------
    iterations : int
        QP steps per frame (each within its share of the servo speed).
    posture_cost, hand_cost, foot_cost, stance_cost, com_cost, torso_cost : float
        Task weights: the retargeted posture (per radian); the hands, a swinging foot, a supporting
        sole and the CoM (per metre); the torso upright (per radian).
    margin : float
        The CoM stays this far inside the support polygon (m).
    lift_margin : float
        A foot lifts only when the CoM is this far inside the other sole, at rest (m).
    preview_s : float
        How far ahead a coming single support sends the CoM over its foot (s).
    min_single_s : float
        The person's single supports shorter than this (an uneven landing) are planned as double (s).
    com_accel : float
        Peak acceleration of the CoM's reference as it moves between feet (m/s²): a weight shift of
        the robot's 46 mm between ankles takes 0.53 s at 0.8 m/s².
    torso_min_height : float
        The torso's origin stays this high (m); the physics check counts a robot below 0.15 m fallen.
    warmup_s : float
        The robot steps from standing straight for this long before the first recorded frame (s).
    periodic : bool
        The motion is a cycle (a rhythmic cut): the warm-up runs through the cycle's end, so that the
        first frame continues from the last.  Otherwise it holds the first frame.
    swing_speed : float
        The fastest a lifted foot follows the person's (m/s).
    swing_joint_speed : float
        The speed limit of a lifted leg's joints (rad/s, below the servo's 7.48): a lift that waited
        for the CoM does not catch up with a jerk that would tip the robot.
    compensate_sag : bool
        Add to each commanded angle the sag of its position servo under the weight it holds
        (:meth:`imitlab.robot.Robot.sag_deg`), so that the robot reaches the planned angles.
    keep_feet_down : bool
        Both feet stay on the ground throughout.
    """

    iterations: int = 1
    posture_cost: float = 1.0
    hand_cost: float = 2.0
    foot_cost: float = 20.0
    stance_cost: float = 400.0
    com_cost: float = 100.0
    torso_cost: float = 40.0
    margin: float = 0.006
    lift_margin: float = 0.012
    preview_s: float = 0.6
    min_single_s: float = 0.15
    com_accel: float = 0.8
    torso_min_height: float = 0.165
    warmup_s: float = 1.0
    periodic: bool = True
    swing_speed: float = 0.2
    swing_joint_speed: float = 1.5
    compensate_sag: bool = True
    keep_feet_down: bool = False

    def __post_init__(self):
        for name in _POSITIVE + _NON_NEGATIVE:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"balance setting {name} must be a finite number, got {v!r}")
            if v < 0 or (name in _POSITIVE and v == 0):
                want = "positive" if name in _POSITIVE else "at least 0"
                raise ConfigError(f"balance setting {name} must be {want}, got {v!r}")
        if not isinstance(self.iterations, int):
            raise ConfigError(f"balance setting iterations must be a whole number, got {self.iterations!r}")
        for name in ("periodic", "compensate_sag", "keep_feet_down"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"balance setting {name} must be true or false, got {getattr(self, name)!r}")

    @classmethod
    def make(cls, settings: BalanceSettings | None = None, **changes) -> BalanceSettings:
        """``settings`` (default: the defaults) with ``changes``; an unknown name is a ConfigError."""
        return (settings or cls()).replace(**changes)

    def replace(self, **changes) -> BalanceSettings:
        """A copy with some settings changed; an unknown name is a ConfigError naming the known ones."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ConfigError(f"unknown balance setting {', '.join(unknown)}; "
                              f"the settings are {', '.join(sorted(known))}")
        return replace(self, **changes) if changes else self

    def changes(self) -> dict:
        """The settings that differ from the defaults, by name (a rung's, in a report)."""
        base = BalanceSettings()
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) != getattr(base, f.name)}


#: The settings :func:`imitlab.balance.balance_and_perform` tries, in order, until the robot stands in
#: physics: faster lifted legs (higher knee raises); the defaults; slower legs and weight shifts; both
#: feet down.
RUNGS = (BalanceSettings(swing_joint_speed=2.5), BalanceSettings(),
         BalanceSettings(swing_joint_speed=1.0, com_accel=0.6), BalanceSettings(keep_feet_down=True))
