"""The balance step: a retargeted motion the robot can perform standing (robot layer: MuJoCo, mink).

:func:`imitlab.retarget.retarget` copies the directions of a person's limbs.  A person squats by
bending the waist and pushing the hips back, jogs with flight phases and lifts a knee after shifting
their weight; a robot that copies the angles alone falls over (docs/mocap.md, "The balance step").
:func:`balance` turns the retargeted angles into angles the KHR-2HV can perform on the floor, frame
by frame, by differential inverse kinematics on ``mink`` (a QP per step, solved by DAQP), with the
robot's floating base free:

* **posture** — follow the retargeted joint angles (the motion the imitator sees);
* **hands and feet** — the person's hand (wrist − shoulder) and foot (ankle − hip) vectors, scaled
  by the robot's limb length over the person's, in a frame with the world's vertical and the
  pelvis' heading (:class:`Person`);
* **support** — a foot that the person has on the ground stays flat and still where it landed
  (a high-weight pose task on its sole); the robot's feet never both leave the floor (it cannot jump:
  position servos, 1.6 kg): through the person's flight phases the last support is kept;
* **centre of mass** — over the support polygon of the feet on the ground, shrunk by a margin
  (:class:`SupportPolygonLimit`, a linear inequality on the CoM Jacobian); before the person lifts a
  foot the CoM is pulled over the other one, and the foot lifts only once the CoM is there (the
  delay is reported);
* **limits** — the joint limits and the servos' 7.48 rad/s (``mink.ConfigurationLimit``,
  ``mink.VelocityLimit``).

What the robot cannot do is reported, not hidden: flight frames, delayed lifts, feet kept down.
:func:`metrics` measures a performance (end-effector error, foot skating, clipping, tilt, CoM
margin).  Degrees in and out (radians inside MuJoCo).

The package, one concept per module:

=====================  ===========================================================================
``settings``           :class:`BalanceSettings` (every parameter, frozen) and :data:`RUNGS`
``person``             :class:`Person`: what the step follows of a person (numpy only)
``supports``           the plan of supports, the support polygon and its CoM limit, each foot's state
``com``                the CoM's path between the feet
``tasks``              the mink tasks and limits and one frame's QP steps
``step``               :func:`balance` and :func:`balance_and_perform`
``metrics``            :func:`metrics`, :func:`support_track`, :func:`pose_geometry`
=====================  ===========================================================================

The robot is :class:`imitlab.robot.Robot`, imported here as ``Robot``.
"""

from ..robot import LIMB_SITES, Robot
from .metrics import metrics, pose_geometry, support_track
from .person import Person, person_from_clip, rhythmic_clip_times
from .settings import RUNGS, BalanceSettings
from .step import Balanced, balance, balance_and_perform
from .supports import SupportPolygonLimit, plan_supports, polygon_margin, support_polygon
from .tasks import HeightLimit

#: The plan of supports under its former name.
_plan_contacts = plan_supports

__all__ = ["Person", "person_from_clip", "rhythmic_clip_times", "Balanced", "balance", "balance_and_perform",
           "metrics", "support_track", "support_polygon", "polygon_margin", "SupportPolygonLimit", "HeightLimit",
           "Robot", "LIMB_SITES", "RUNGS", "pose_geometry", "BalanceSettings", "plan_supports"]
