"""The teacher's edition end to end, offline: `make teacher`'s command builds the nbgrader course from
the notebooks; the released notebooks hold no solution and no hidden test, and their exercise cells
are the committed ones; three learners hand in their 11 notebooks:

* ``right``: every exercise cell holds the code of its solution box: full marks;
* ``wrong``: every exercise holds a typical wrong answer (a known mistake of its check, or a wrong
  value): no point for any exercise, and each feedback page quotes the mistake the check names;
* ``empty``: the released notebooks as they are: 0.

Grading one learner's 11 notebooks (``right``, alone) must end within 5 minutes on the 2-core machine;
the time is printed.  Also: one notebook goes through nbgrader's exchange (release, fetch, submit,
collect) in a folder of the test's own.
"""

from __future__ import annotations

import html
import json
import re

import pytest

from imitlab.course import catalog
from imitlab.course.edition import SHOW_ONLY, build_course, grade
from imitlab.course.grading import points
from imitlab.course.notebooks import course_notebooks, exercises
from imitlab.paths import REPO_ROOT

pytestmark = pytest.mark.slow
NOTEBOOKS = course_notebooks()

#: typical wrong answers of the exercises whose answer is a value (the others take their check's mistakes)
WRONG_VALUES = {
    "check_t_pose": ('t_pose = {"l_shoulder_roll": -90.0, "r_shoulder_roll": 90.0}', "swapped in sign"),
    "check_threshold_cost": ("my_threshold = -50.0", "which way must Th move"),
    "check_period": ("my_period = find_period(x, jog.rate_hz)[0] / 2", "half a cycle"),
    # notebook 11's checks take a function but are not yet Exercise specs: typical wrong ones as a learner writes them
    "check_person_axes": ("from imitlab.course.nb11 import _reference_axes as _axes\n"
                          "def person_axes(points):\n    f, l, u = _axes(points)\n    return -f, -l, u",
                          "points to the person's right"),
    "check_fill_gap": ("import numpy as np\ndef fill_gap(t, x, seen):\n    y = np.array(x, float)\n"
                       "    for i in range(len(y)):\n        if not seen[i]:\n            y[i] = y[i - 1]\n"
                       "    return y",
                       "holds the last seen value"),
}


def _wrong_answer(e) -> tuple[str, str]:
    """A wrong answer for exercise ``e`` as a learner's cell, and a phrase its feedback must quote."""
    if e.check in WRONG_VALUES:
        code, phrase = WRONG_VALUES[e.check]
        return f"{code}\n{e.call}", phrase
    spec = getattr(catalog.checks()[e.check], "exercise", None)
    assert spec is not None, f"{e.check} takes a value: give it a typical wrong answer in WRONG_VALUES"
    mod = catalog.check_module(e.check)
    name = re.match(r"\w+\((\w+)", e.call).group(1)
    consts = {v: k for k, v in vars(__import__(mod, fromlist=["_"])).items() if v is spec}
    mistake = spec.mistakes[0]
    return (f"import {mod} as _course\n{name} = _course.{next(iter(consts.values()))}.mistakes[0].fn\n{e.call}",
            mistake.message)


def _submit(course, student, answer):
    """Hand in the released notebooks with each answer cell replaced by ``answer(exercise)`` (None: as
    released)."""
    for path in NOTEBOOKS:
        rel = course / "release" / path.stem / path.name
        nb = json.loads(rel.read_text(encoding="utf-8"))
        by_id = {e.grade_id: e for e in exercises(path)}
        for c in nb["cells"]:
            gid = c.get("metadata", {}).get("nbgrader", {}).get("grade_id")
            if gid in by_id and answer is not None:
                c["source"] = answer(by_id[gid])
        d = course / "submitted" / student / path.stem
        d.mkdir(parents=True, exist_ok=True)
        (d / path.name).write_text(json.dumps(nb, ensure_ascii=False), encoding="utf-8")


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    assert build_course(root) == [p.stem for p in NOTEBOOKS]
    return root


def test_make_teacher_runs_this_command():
    text = (REPO_ROOT / "Makefile").read_text()
    recipe = text[text.index("\nteacher:"):].split("\n\n", 1)[0]
    assert "-m imitlab.course teacher --out $(TEACHER_DIR)" in recipe


def test_the_release_holds_no_solution_and_the_committed_exercises(course):
    for path in NOTEBOOKS:
        rel = json.loads((course / "release" / path.stem / path.name).read_text(encoding="utf-8"))
        text = json.dumps(rel)
        assert "BEGIN SOLUTION" not in text and "HIDDEN TESTS" not in text and "require(" not in text, path.name
        assert "<summary><b>Solution" not in text, f"{path.name}: a solution box was released"
        cells = {c.get("metadata", {}).get("nbgrader", {}).get("grade_id"): "".join(c["source"]) for c in rel["cells"]}
        for e in exercises(path):
            assert cells[e.grade_id] == e.code, f"{path.name}: exercise {e.number} is not the committed cell"
            assert f"{e.grade_id}_check" in cells
        src = json.loads((course / "source" / path.stem / path.name).read_text(encoding="utf-8"))
        pts = {c["metadata"]["nbgrader"]["grade_id"]: c["metadata"]["nbgrader"]["points"]
               for c in src["cells"] if c.get("metadata", {}).get("nbgrader", {}).get("grade")}
        assert pts == {f"{e.grade_id}_check": points(e.grade_id) for e in exercises(path)}


@pytest.fixture(scope="module")
def graded(course):
    _submit(course, "right", lambda e: e.solution)
    _submit(course, "wrong", lambda e: _wrong_answer(e)[0])
    _submit(course, "empty", None)
    res = grade(course, ["right", "wrong", "empty"])
    seconds = res["right"]["seconds"]
    print(f"\ngrading one learner's {len(NOTEBOOKS)} notebooks took {seconds:.0f} s "
          f"(the others: {res['wrong']['seconds']:.0f} s, {res['empty']['seconds']:.0f} s)")
    return {**{s: r["notebooks"] for s, r in res.items()}, "seconds": seconds}


def test_every_right_answer_gets_full_marks(graded, course):
    for name, row in graded["right"].items():
        assert row["score"] is not None, f"{name}: not graded: {row.get('error')}"
        assert row["score"] == row["max_score"] > 0, f"{name}: {row['score']} of {row['max_score']}: {row['cells']}"
        done = json.loads((course / "autograded" / "right" / name / f"{name}.ipynb").read_text(encoding="utf-8"))
        errors = [(i, o.get("ename")) for i, c in enumerate(done["cells"]) for o in c.get("outputs", [])
                  if o.get("output_type") == "error"]
        assert not errors, f"{name}: the right answers raise when graded: {errors}"
    assert graded["seconds"] < 300, f"grading one learner took {graded['seconds']:.0f} s"


def test_typical_wrong_answers_get_nothing_and_the_feedback_names_the_mistake(graded):
    for path in NOTEBOOKS:
        row = graded["wrong"][path.stem]
        assert row["score"] == 0, f"{path.name}: {row['score']} points for wrong answers: {row['cells']}"
        page = html.unescape(re.sub(r"<[^>]+>", "", "".join(open(f, encoding="utf-8").read() for f in row["feedback"])))
        for e in exercises(path):
            phrase = _wrong_answer(e)[1]
            assert phrase in page, f"{path.name} exercise {e.number}: the feedback page does not quote {phrase!r}"
        assert SHOW_ONLY in page  # the cells that only show things did not run


def test_an_empty_submission_gets_zero(graded):
    for name, row in graded["empty"].items():
        assert row["score"] == 0 and row["max_score"] > 0, f"{name}: {row}"
        assert row["feedback"], f"{name}: no feedback page"


def test_the_exchange_releases_collects_and_grades_one_notebook(course, tmp_path, monkeypatch):
    """release_assignment → fetch_assignment (as the learner) → submit → collect, through the
    course's own exchange folder."""
    from imitlab.course.edition import _nbgrader

    name = NOTEBOOKS[0].stem
    monkeypatch.setenv("USER", "learner")
    assert _nbgrader(course, "release_assignment", name, "--force", timeout=120).returncode == 0
    home = tmp_path / "learner"
    home.mkdir()
    (home / "nbgrader_config.py").write_text(
        f"c = get_config()\nc.CourseDirectory.course_id = 'imitlab'\nc.Exchange.root = {str(course / 'exchange')!r}\n"
        "c.Exchange.path_includes_course = True\n")
    assert _nbgrader(home, "fetch_assignment", name, timeout=120).returncode == 0
    fetched = home / "imitlab" / name / NOTEBOOKS[0].name  # the exchange's paths include the course
    assert fetched.is_file()
    assert json.loads(fetched.read_text(encoding="utf-8")) == json.loads(
        (course / "release" / name / NOTEBOOKS[0].name).read_text(encoding="utf-8"))
    r = _nbgrader(home, "submit", name, timeout=120)
    assert r.returncode == 0, r.stdout[-500:]
    r = _nbgrader(course, "collect", name, "--update", timeout=120)
    assert r.returncode == 0, r.stdout[-500:]
    assert list((course / "submitted").glob(f"*/{name}/{NOTEBOOKS[0].name}"))


def test_a_cell_waiting_for_input_fails_instead_of_waiting(course):
    """A learner's cell that asks for input (nbgrader's tracker: such cells pass validation but hang or
    fail autograding) is graded: it fails at once, the rest of the notebook is graded."""
    path = NOTEBOOKS[0]
    rel = json.loads((course / "release" / path.stem / path.name).read_text(encoding="utf-8"))
    first, *rest = exercises(path)
    for c in rel["cells"]:
        gid = c.get("metadata", {}).get("nbgrader", {}).get("grade_id")
        if gid == first.grade_id:
            c["source"] = 'answer = input("your answer: ")\n' + first.call
        elif rest and gid == rest[0].grade_id:
            c["source"] = rest[0].solution
    d = course / "submitted" / "waits" / path.stem
    d.mkdir(parents=True)
    (d / path.name).write_text(json.dumps(rel, ensure_ascii=False), encoding="utf-8")
    row = grade(course, ["waits"])["waits"]["notebooks"][path.stem]
    assert row["cells"][f"{first.grade_id}_check"] == 0
    assert rest and row["cells"][f"{rest[0].grade_id}_check"] == points(rest[0].grade_id)


def test_a_notebook_that_runs_too_long_is_stopped_at_its_time_limit(course):
    """A cell that never ends: the notebook's time limit (lowered to 20 s here) stops it, the learner
    gets no point for that exercise, and grading goes on."""
    path = NOTEBOOKS[0]
    rel = json.loads((course / "release" / path.stem / path.name).read_text(encoding="utf-8"))
    first = exercises(path)[0]
    for c in rel["cells"]:
        if c.get("metadata", {}).get("nbgrader", {}).get("grade_id") == first.grade_id:
            c["source"] = "import time\nwhile True:\n    time.sleep(1)\n" + first.call
    d = course / "submitted" / "loops" / path.stem
    d.mkdir(parents=True)
    (d / path.name).write_text(json.dumps(rel, ensure_ascii=False), encoding="utf-8")
    res = grade(course, ["loops"], env={"IMITLAB_GRADE_NOTEBOOK_S": "20"})["loops"]
    row = res["notebooks"][path.stem]
    assert row["score"] == 0 and row["cells"][f"{first.grade_id}_check"] == 0
    assert res["seconds"] < 90, f"grading took {res['seconds']} s: the time limit did not stop the cell"
