"""The course wing: what the teaching notebooks call that is not the imitation system itself.

One module per notebook (``nb00`` … ``nb11``) holds that notebook's exercise checks and the helpers
its cells would otherwise have to spell out (fast mode, frame bookkeeping, table layout).  A check
takes the learner's answer (mostly a function, a few values), holds it against the imitlab core's
answer over a seeded domain of inputs with strict types (:mod:`imitlab.course.exercise`), and returns
a :class:`Feedback` that says what is right, or names the mistake and where to look, never the
solution.  :mod:`~imitlab.course.catalog` finds every exercise, :mod:`~imitlab.course.facts` holds the
numbers the prose quotes, and :mod:`~imitlab.course.edition` builds the teacher's edition.  Widgets
stay under :mod:`imitlab.viz`; the course imports them lazily, so checking an exercise needs neither
ipywidgets nor matplotlib.

Layer: above the core (it imports the core, experiments, human and viz; nothing imports it).
"""

from __future__ import annotations

from .feedback import Feedback
from .mode import fast_mode
from .nb00 import check_learning_cost, check_total_cost
from .nb01 import check_joint_column, check_t_pose
from .nb02 import check_duration, check_range_of_motion
from .nb03 import check_element_angles, check_quantise
from .nb04 import check_left_to_right, check_log_likelihood
from .nb05 import check_decision, check_threshold_cost
from .nb06 import check_amplitude, check_phase
from .nb07 import check_expected_elements, check_offset, check_tau_scale, check_variant
from .nb08 import check_motion_error
from .nb09 import check_n_orders, check_pareto
from .nb10 import check_knee_angle, check_period, check_squat_pose
from .nb11 import check_fill_gap, check_person_axes

__all__ = ["Feedback", "fast_mode", "check_learning_cost", "check_total_cost", "check_joint_column", "check_t_pose",
           "check_duration", "check_range_of_motion", "check_element_angles", "check_quantise",
           "check_left_to_right", "check_log_likelihood", "check_decision", "check_threshold_cost",
           "check_phase", "check_amplitude", "check_tau_scale", "check_expected_elements", "check_offset",
           "check_variant", "check_motion_error", "check_n_orders", "check_pareto", "check_knee_angle",
           "check_period", "check_squat_pose", "check_person_axes", "check_fill_gap"]
