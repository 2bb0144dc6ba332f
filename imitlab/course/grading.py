"""Grading the course: the points of every exercise (one table) and what a hidden test calls.

A hidden test of the teacher's edition runs the exercise's own check on the learner's answer
(imported from the course wing, whatever the notebook redefined) and hands the verdict to
:func:`require`: a wrong answer raises :class:`NotYet` with the check's words, which the feedback page
quotes; a right one prints them.
"""

from __future__ import annotations

from .feedback import Feedback

__all__ = ["POINTS", "DEFAULT_POINTS", "points", "require", "NotYet"]

#: Points per exercise, by grade id (``NN_exercise_K``: notebook NN's K-th exercise).  The one place
#: a teacher changes them; an exercise of a notebook added later has DEFAULT_POINTS until it is listed.
POINTS = {
    "00_exercise_1": 1, "00_exercise_2": 1,
    "01_exercise_1": 1, "01_exercise_2": 1,
    "02_exercise_1": 1, "02_exercise_2": 1,
    "03_exercise_1": 2, "03_exercise_2": 2,
    "04_exercise_1": 2, "04_exercise_2": 3,
    "05_exercise_1": 1, "05_exercise_2": 1,
    "06_exercise_1": 1, "06_exercise_2": 2,
    "07_exercise_1": 2, "07_exercise_2": 1, "07_exercise_3": 1, "07_exercise_4": 3,
    "08_exercise_1": 1, "08_exercise_2": 1,
    "09_exercise_1": 1, "09_exercise_2": 3,
    "10_exercise_1": 2, "10_exercise_2": 1, "10_exercise_3": 2,
}
DEFAULT_POINTS = 1


def points(grade_id: str) -> int:
    return POINTS.get(grade_id, DEFAULT_POINTS)


class NotYet(AssertionError):
    """A hidden test's verdict on a wrong answer; its message is the check's."""


def require(feedback) -> None:
    """Pass on a right answer (printing the check's words), raise :class:`NotYet` on a wrong one."""
    if not isinstance(feedback, Feedback):
        raise NotYet(f"the check did not run on your answer (it returned {type(feedback).__name__})")
    if not feedback.passed:
        raise NotYet(feedback.message)
    print("✔ " + feedback.message)
