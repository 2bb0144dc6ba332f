"""Notebooks 00-11 as a course unit: learning goals, enough prose, exercises with checks, solutions a
learner opens on purpose (Run All does not run them), a summary, the library call before each panel,
and code cells without the plumbing (fast-mode switch, widget guards, hand-parsed notation).

Every solution is also run against its checker here: the notebook's setup cells (tagged ``setup``)
run in a plain namespace, then each exercise cell as committed (its check must not pass: Run All
shows no "Correct" before the learner has written anything), then the solution in its place, on
the setup cells alone (its check passes).
"""

import ast
import json
import re

import pytest

from imitlab import course
from imitlab.course import Feedback
from imitlab.paths import REPO_ROOT

COURSE = sorted((REPO_ROOT / "notebooks").glob("[01][0-9]_*.ipynb"))
FENCE = re.compile(r"```python\n(.*?)```", re.S)


def _cells(path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def _src(cell):
    return "".join(cell["source"])


def _text(cells, kind):
    return "\n".join(_src(c) for c in cells if c["cell_type"] == kind)


def _tags(cell):
    return cell.get("metadata", {}).get("tags", [])


def _solutions(cells):
    """(index of the exercise code cell, solution code) for every solution cell."""
    out = []
    for i, c in enumerate(cells):
        if c["cell_type"] == "markdown" and "solution" in _tags(c):
            prev = max(k for k in range(i) if cells[k]["cell_type"] == "code")
            out.append((prev, "\n".join(FENCE.findall(_src(c)))))
    return out


def test_the_course_has_twelve_notebooks():
    assert [p.name[:2] for p in COURSE] == [f"{k:02d}" for k in range(12)]


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_goals_prose_summary(path):
    cells = _cells(path)
    md = _text(cells, "markdown")
    assert "**Learning goals.**" in _src(cells[0]), f"{path.name}: no learning goals at the top"
    words = len(re.findall(r"\w+", md))
    assert words >= 300, f"{path.name}: {words} words of explanation"
    assert "## Summary" in _src(cells[-1]), f"{path.name}: no summary at the end"
    assert md.count("What to look for") >= 1, f"{path.name}: no 'what to look for'"
    assert "The call" in md, f"{path.name}: the library call is not shown before a panel"


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_code_cells_show_no_plumbing(path):
    """What a learner reads: no test switch, no widget guards or output clearing, no hand-parsed
    decisions; the paper's numbers come from imitlab.paper, not literals."""
    for i, c in enumerate(cells := _cells(path)):
        if c["cell_type"] != "code":
            continue
        s = _src(c)
        for bad in ("fast_mode", "FAST", "clear_output", "@guarded", "guarded(", '.split("->")', "split('->')",
                    "IMITLAB_FAST", '"ABCDEFG"', "-100.0", "= -100", "<= 4.0", "* 120"):
            assert bad not in s, f"{path.name}: code cell {i} has {bad!r}"
    assert cells


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_exercises_with_checks_and_solutions_opened_on_purpose(path):
    cells = _cells(path)
    code = _text(cells, "code")
    checks = set(re.findall(r"\b(check_\w+)\(", code))
    assert len(checks) >= 2, f"{path.name}: {len(checks)} exercises with checks"
    for name in checks:
        assert hasattr(course, name), f"{path.name} calls imitlab.course.{name}, which does not exist"
    for c in cells:  # no solution is a code cell (Run All would run it)
        if c["cell_type"] == "code":
            assert "solution" not in _tags(c) and not c["metadata"].get("jupyter", {}).get("source_hidden"), \
                f"{path.name}: a solution in a code cell: {_src(c)[:60]!r}"
            assert not _src(c).lstrip().startswith("# Solution"), f"{path.name}: a solution in a code cell"
    sols = _solutions(cells)
    assert len(sols) >= 2, f"{path.name}: {len(sols)} solution cells"
    for _, sol in sols:
        assert re.search(r"check_\w+\(", sol), f"{path.name}: a solution that is not checked"
    for c in cells:
        if "solution" in _tags(c):
            s = _src(c)
            assert s.startswith("<details>") and s.rstrip().endswith("</details>"), f"{path.name}: not collapsed"


def _run(code, ns):
    """Run a cell's code; return the value of its last line if that is an expression (as Jupyter shows)."""
    tree = ast.parse(code)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    exec(compile(tree, "<cell>", "exec"), ns)  # noqa: S102 - the committed notebook's own code
    return eval(compile(ast.Expression(last.value), "<cell>", "eval"), ns) if last else None  # noqa: S307


@pytest.mark.parametrize("path", COURSE, ids=lambda p: p.stem)
def test_every_solution_passes_its_check_and_no_exercise_passes_as_committed(path, monkeypatch):
    monkeypatch.setenv("IMITLAB_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    import matplotlib
    matplotlib.use("Agg")
    cells = _cells(path)
    ns = {"__name__": "__notebook__"}
    sols = dict(_solutions(cells))
    for i, c in enumerate(cells):
        if c["cell_type"] != "code":
            continue
        if "setup" in _tags(c):
            _run(_src(c), ns)
        elif i in sols:
            setup_only = dict(ns)
            before = _run(_src(c), ns)
            assert isinstance(before, Feedback), f"{path.name}: exercise cell {i} does not end with its check"
            assert not before.passed, f"{path.name}: exercise cell {i} passes before the learner wrote anything"
            # the solution replaces the exercise cell (as in the teacher's edition): the setup cells must do
            after = _run(sols[i], setup_only)
            assert isinstance(after, Feedback) and after.passed, f"{path.name}: the solution after cell {i}: {after!r}"
    import matplotlib.pyplot as plt
    plt.close("all")
