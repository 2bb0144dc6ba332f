"""No feedback gives a solution away: every message a check can say (its known mistakes, its hints,
its verdict on a right answer, and what it says to the committed starter code and to variants of the
solutions) is scanned for the expressions of every solution box, written as code or with the
paper's symbols (τ for tau, θ for theta, …)."""

import ast
import re

import numpy as np
import pytest

from imitlab.course import catalog
from imitlab.course.notebooks import course_notebooks, exercises

from .test_exercise_mutants import REFERENCES, _apply, _compile

SYMBOLS = {"τ": "tau", "θ": "theta", "μ": "mu", "φ": "phi", "−": "-", "·": "*", "×": "*", "⊙": "*", " ": "",
           "_": ""}


def _normal(text: str) -> str:
    for a, b in SYMBOLS.items():
        text = text.replace(a, b)
    return text.replace("np.", "").lower()


def _expressions(code: str) -> set:
    """The solution's expressions that say something: operations and calls (not the check or print)."""
    out = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Call) and getattr(node.func, "id", "").startswith(("check_", "print")):
            continue
        if isinstance(node, (ast.BinOp, ast.Call, ast.Compare, ast.Subscript, ast.IfExp)):
            s = _normal(ast.unparse(node))
            if len(s) >= 3 and not re.fullmatch(r"[\w.]+\(\)", s):
                out.add(s)
    return out


def _messages() -> list[str]:
    msgs = []
    for spec in catalog.function_exercises().values():
        msgs += [m.message for m in spec.mistakes] + [spec.passed] + ([spec.hint] if isinstance(spec.hint, str) else [])
        check = catalog.checks()[f"check_{spec.name}"]
        fn_def, ns = REFERENCES[spec.name]
        for k in range(0, 400, 7):  # a spread of single variants of the solution
            try:
                msgs.append(check(_compile(_apply(fn_def, [k])[0], ns)).message)
            except (SyntaxError, TypeError, ValueError):
                pass
        msgs += [check(m.fn).message for m in spec.mistakes]
    jog_t = np.arange(0, 6, 1 / 50.0)
    jog = np.column_stack([np.sin(2 * np.pi * jog_t / 0.7), np.sin(2 * np.pi * jog_t / 0.7 + np.pi)])
    checks = catalog.checks()
    for v in (0.0, 0.35, 1.4, 35.0, 0.7, "0.7", None):
        msgs.append(checks["check_period"](v, jog, 50.0).message)
    for pose in ({}, {"l_shoulder_roll": -90, "r_shoulder_roll": 90},
                 {"l_shoulder_roll": 1.57, "r_shoulder_roll": -1.57},
                 {"l_shoulder_pitch": 90}, {"l_shoulder_roll": 90, "r_shoulder_roll": -90}):
        msgs.append(checks["check_t_pose"](pose).message)
    for th in (-100.0, -300.0, 5.0, "x"):
        msgs.append(checks["check_threshold_cost"](th, lambda t: 40 if t <= -150 else 57, 45).message)
    return msgs


SOLUTIONS = [(p.name, e) for p in course_notebooks() for e in exercises(p)]
MESSAGES = _messages()


def test_the_scan_reads_many_messages():
    assert len(MESSAGES) > 500 and len({*MESSAGES}) > 150


@pytest.mark.parametrize(("notebook", "exercise"), SOLUTIONS, ids=[e.grade_id for _, e in SOLUTIONS])
def test_no_feedback_holds_a_solution_expression(notebook, exercise):
    found = [(expr, m) for expr in _expressions(exercise.solution) for m in MESSAGES if expr in _normal(m)]
    assert not found, f"{notebook} exercise {exercise.number}: feedback gives away {found[0][0]!r}: {found[0][1]}"
    assert _expressions(exercise.solution) or exercise.check in ("check_t_pose",), "nothing to scan for"
