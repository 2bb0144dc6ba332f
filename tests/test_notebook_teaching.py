"""Notebooks 00-09 as a course unit: learning goals, enough prose, exercises with checks and
collapsed solutions, a summary, and the library call before each panel."""

import json
import re

import pytest

from imitlab import exercises
from imitlab.paths import REPO_ROOT

COURSE = sorted(p for p in (REPO_ROOT / "notebooks").glob("0[0-9]_*.ipynb"))


def _cells(path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def _text(cells, kind):
    return "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == kind)


def test_the_course_has_ten_notebooks():
    assert [p.name[:2] for p in COURSE] == [f"{k:02d}" for k in range(10)]


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_goals_prose_summary(path):
    cells = _cells(path)
    md = _text(cells, "markdown")
    assert "**Learning goals.**" in "".join(cells[0]["source"]), f"{path.name}: no learning goals at the top"
    words = len(re.findall(r"\w+", md))
    assert words >= 300, f"{path.name}: {words} words of explanation"
    assert "## Summary" in "".join(cells[-1]["source"]), f"{path.name}: no summary at the end"
    assert md.count("What to look for") >= 1, f"{path.name}: no 'what to look for'"
    assert "The call" in md, f"{path.name}: the library call is not shown before a panel"


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_exercises_with_checks_and_hidden_solutions(path):
    cells = _cells(path)
    checks = set(re.findall(r"\b(check_\w+)\(", _text(cells, "code")))
    assert len(checks) >= 2, f"{path.name}: {len(checks)} exercises with checks"
    for name in checks:
        assert hasattr(exercises, name), f"{path.name} calls imitlab.exercises.{name}, which does not exist"
    solutions = [c for c in cells if c["cell_type"] == "code" and c["metadata"].get("jupyter", {}).get("source_hidden")]
    assert len(solutions) >= 2, f"{path.name}: {len(solutions)} collapsed solution cells"
    for c in solutions:
        assert re.search(r"check_\w+\(", "".join(c["source"])), f"{path.name}: a solution that is not checked"
