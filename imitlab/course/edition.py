"""The teacher's edition: the course as an nbgrader course, and the tour as app pages.

:func:`build_course` writes an nbgrader course folder from the committed notebooks, one assignment
per notebook.  Nothing in it is written twice: each exercise cell becomes a graded answer cell whose
solution region is the solution box's code (the box itself is left out), and whose released form is
the exercise cell as committed (:class:`ClearToStarter`); after it, a locked test cell with the
exercise's own check as a hidden test (:mod:`imitlab.course.grading`) and the points of
:data:`imitlab.course.grading.POINTS`.  Cells that only show things (viewers, panels, physics) are
marked and left out when grading (:class:`SkipShowCells`); setup cells and the learner's own cells
run, in fast mode, with a time limit per cell and per notebook, so grading cannot hang.

:func:`grade` autogrades every submission of a course and writes each learner's feedback pages (they
quote each check's words).  :func:`build_app` writes the notebooks of :data:`APP_NOTEBOOKS` without
their exercises, for Voilà (``make app``).
"""

from __future__ import annotations

import ast
import copy
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..errors import DataError
from .catalog import check_module
from .grading import points
from .notebooks import course_notebooks, exercises, read_cells, source, tags

__all__ = ["build_course", "grade", "build_app", "source_notebook", "app_notebook", "configure", "APP_NOTEBOOKS",
           "CELL_TIMEOUT_S", "NOTEBOOK_TIMEOUT_S", "ClearToStarter", "SkipShowCells", "TimedExecute", "COURSE_ID"]

COURSE_ID = "imitlab"
#: The notebooks a class is shown through Voilà (code hidden): the tour, the experiment, the order.
APP_NOTEBOOKS = ("00", "08", "09")
#: Grading's limits: no cell may run longer, and no notebook (all its cells); the environment variable
#: IMITLAB_GRADE_NOTEBOOK_S lowers the notebook's (a slow class machine may raise it).
CELL_TIMEOUT_S = 120
NOTEBOOK_TIMEOUT_S = 240
SHOW_ONLY = "# shown in class; not run while grading"


def _answer_cell(cell: dict, ex) -> dict:
    c = copy.deepcopy(cell)
    c["source"] = f"### BEGIN SOLUTION\n{ex.solution}\n### END SOLUTION"
    c["outputs"], c["execution_count"] = [], None
    c["metadata"]["nbgrader"] = {"solution": True, "grade": False, "locked": False, "task": False,
                                 "grade_id": ex.grade_id, "schema_version": 3}
    c["metadata"]["imitlab"] = {"starter": ex.code}
    return c


def _hidden_test(ex) -> str:
    """The test cell: the exercise's check, imported from the course wing, on the learner's names."""
    call = ast.parse(ex.call).body[0].value
    mod = check_module(ex.check)
    alias = "_" + mod.rsplit(".", 1)[-1]
    call.func = ast.Attribute(ast.Name(alias, ast.Load()), ex.check, ast.Load())
    return (f"# exercise {ex.number}: the teacher's check runs here when your work is graded\n"
            "### BEGIN HIDDEN TESTS\n"
            f"import {mod} as {alias}\nfrom imitlab.course.grading import require\n"
            f"require({ast.unparse(call)})\n"
            "### END HIDDEN TESTS")


def _test_cell(ex) -> dict:
    return {"cell_type": "code", "id": f"{ex.grade_id}-check", "execution_count": None, "outputs": [],
            "source": _hidden_test(ex),
            "metadata": {"nbgrader": {"solution": False, "grade": True, "locked": True, "task": False,
                                      "points": points(ex.grade_id), "grade_id": f"{ex.grade_id}_check",
                                      "schema_version": 3}}}


def source_notebook(path) -> dict:
    """The nbgrader source version of one course notebook (a notebook dict)."""
    path = Path(path)
    nb = json.loads(path.read_text(encoding="utf-8"))
    exs = {e.index: e for e in exercises(path)}
    boxes = {e.solution_index for e in exs.values()}
    cells = []
    for i, c in enumerate(nb["cells"]):
        if i in boxes:
            continue  # the solution is the answer cell's solution region
        if i in exs:
            cells += [_answer_cell(c, exs[i]), _test_cell(exs[i])]
            continue
        c = copy.deepcopy(c)
        if c["cell_type"] == "code":
            c["outputs"], c["execution_count"] = [], None
            if "setup" not in tags(c):
                c["metadata"]["imitlab"] = {"grading": "skip"}
        cells.append(c)
    nb["cells"] = cells
    nb["nbformat"], nb["nbformat_minor"] = 4, max(5, nb.get("nbformat_minor", 5))
    return nb


def configure(c, root) -> None:
    """The course's nbgrader settings (its nbgrader_config.py calls this with its own folder)."""
    from nbgrader.converters.autograde import Autograde
    from nbgrader.converters.generate_assignment import GenerateAssignment
    from nbgrader.preprocessors import ClearSolutions

    root = Path(root)
    c.CourseDirectory.course_id = COURSE_ID
    c.CourseDirectory.root = str(root)
    c.CourseDirectory.db_url = f"sqlite:///{root / 'gradebook.db'}"
    c.Exchange.root = str(root / "exchange")
    c.Exchange.path_includes_course = True
    c.GenerateAssignment.preprocessors = [ClearToStarter if p is ClearSolutions else p
                                          for p in GenerateAssignment.class_traits()["preprocessors"].default()]
    from nbgrader.preprocessors import Execute

    graders = Autograde.class_traits()["autograde_preprocessors"].default()
    c.Autograde.autograde_preprocessors = [SkipShowCells, *(TimedExecute if p is Execute else p for p in graders)]
    c.Execute.timeout = CELL_TIMEOUT_S
    c.Execute.interrupt_on_timeout = True
    c.Execute.allow_errors = True


def _nbgrader(root: Path, *args, timeout: float | None = None, env=None) -> subprocess.CompletedProcess:
    """``nbgrader ARGS`` in the course folder, its whole process group ended at the time limit.

    The environment's own bin/ comes first on PATH: nbgrader runs ``alembic`` from there.
    """
    path = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    proc = subprocess.Popen([sys.executable, "-m", "nbgrader", *args], cwd=root, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            env={**os.environ, "PATH": path, **(env or {})})
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return subprocess.CompletedProcess(proc.args, -9, f"{out}\nstopped after {timeout:.0f} s")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out)


def build_course(out, notebooks=None) -> list[str]:
    """Write the nbgrader course folder ``out`` (config, source/, release/) from the course's
    notebooks; returns the assignments (one per notebook, named after it)."""
    out = Path(out).resolve()
    paths = course_notebooks() if notebooks is None else [Path(p) for p in notebooks]
    if not paths:
        raise DataError("no course notebooks (NN_name.ipynb) to build from")
    out.mkdir(parents=True, exist_ok=True)
    (out / "nbgrader_config.py").write_text(
        "# The imitlab course (written by `make teacher`; its settings live in imitlab.course.edition).\n"
        "import os\n\nfrom imitlab.course.edition import configure\n\n"
        "configure(get_config(), os.path.dirname(os.path.abspath(__file__)))  # noqa: F821\n", encoding="utf-8")
    for p in paths:
        d = out / "source" / p.stem
        d.mkdir(parents=True, exist_ok=True)
        (d / p.name).write_text(json.dumps(source_notebook(p), indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    r = _nbgrader(out, "generate_assignment", "*", "--force", "--create", timeout=600)
    missing = [p.stem for p in paths if not (out / "release" / p.stem / p.name).is_file()]
    if r.returncode != 0 or missing:
        raise DataError(f"nbgrader could not release {missing or 'the course'}: "
                        f"{' '.join(r.stdout.strip().splitlines()[-2:])}", source=out / "source")
    return [p.stem for p in paths]


def grade(course, students=None, *, env=None) -> dict:
    """Autograde the submitted notebooks of the course (``submitted/STUDENT/ASSIGNMENT/``) and write
    each learner's feedback pages; kernels in fast mode.

    One nbgrader run per learner for all their notebooks (:class:`TimedExecute` ends a notebook at
    :data:`NOTEBOOK_TIMEOUT_S`, a cell at :data:`CELL_TIMEOUT_S`), then one for the feedback pages.
    Returns student → {"seconds": the grading's, "notebooks": assignment → {"score", "max_score",
    "feedback" (its pages), "cells" (grade id → score)}}, "error" where grading failed (score None).
    """
    course = Path(course).resolve()
    sub = course / "submitted"
    if not sub.is_dir():
        raise DataError("no submitted/ folder: collect the learners' work first", source=course)
    who = sorted(p.name for p in sub.iterdir() if p.is_dir()) if students is None else list(students)
    env = {"IMITLAB_FAST": "1", "MPLBACKEND": "Agg", **(env or {})}
    result = {}
    for s in who:
        names = sorted(p.name for p in (sub / s).iterdir() if p.is_dir())
        if not names:
            raise DataError(f"nothing submitted by {s}", source=sub / s)
        t0 = time.monotonic()
        r = _nbgrader(course, "autograde", "*", "--student", s, "--create", "--force",
                      timeout=NOTEBOOK_TIMEOUT_S * len(names) + 60, env=env)
        seconds = round(time.monotonic() - t0, 1)
        fb = _nbgrader(course, "generate_feedback", "*", "--student", s, "--force", timeout=30 * len(names) + 60)
        rows = {}
        for name in names:
            row = {**_scores(course, name, s),
                   "feedback": sorted(str(p) for p in (course / "feedback" / s / name).glob("*.html"))}
            if r.returncode == -9 or row["score"] is None:  # stopped at the time limit, or not graded
                row["score"], row["error"] = None, r.stdout.strip().splitlines()[-3:]
            elif fb.returncode != 0 and not row["feedback"]:
                row["error"] = fb.stdout.strip().splitlines()[-2:]
            rows[name] = row
        result[s] = {"seconds": seconds, "notebooks": rows}
    return result


def _scores(course: Path, assignment: str, student: str) -> dict:
    from nbgrader.api import Gradebook, MissingEntry

    with Gradebook(f"sqlite:///{course / 'gradebook.db'}") as gb:
        try:
            s = gb.find_submission(assignment, student)
        except MissingEntry:
            return {"score": None, "max_score": None, "cells": {}}
        cells = {g.name: g.score for nb in s.notebooks for g in nb.grades}
        return {"score": s.score, "max_score": s.max_score, "cells": cells}


def app_notebook(path) -> dict:
    """A notebook for the app pages: the course notebook without its exercises (their prose, cells
    and solution boxes) and without outputs."""
    path = Path(path)
    nb = json.loads(path.read_text(encoding="utf-8"))
    drop = {k for e in exercises(path) for k in (e.index, e.solution_index)}
    cells = read_cells(path)
    for i, c in enumerate(cells):
        if c["cell_type"] == "markdown" and source(c).lstrip().startswith(("## Exercise", "**Exercise")):
            drop.add(i)
    nb["cells"] = [dict(c, outputs=[], execution_count=None) if c["cell_type"] == "code" else c
                   for i, c in enumerate(nb["cells"]) if i not in drop]
    return nb


def build_app(out, notebooks=None) -> list[Path]:
    """Write the app notebooks (:data:`APP_NOTEBOOKS`) into ``out``; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = course_notebooks() if notebooks is None else [Path(p) for p in notebooks]
    paths = [p for p in paths if p.name[:2] in APP_NOTEBOOKS]
    written = []
    for p in paths:
        dst = out / p.name
        tmp = dst.with_suffix(".tmp")
        tmp.write_text(json.dumps(app_notebook(p), indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        tmp.replace(dst)
        written.append(dst)
    return written


# -- nbgrader preprocessors -----------------------------------------------------------------------------
def _clear_solutions_base():
    from nbgrader.preprocessors import ClearSolutions
    return ClearSolutions


def _preprocessor_base():
    from nbgrader.preprocessors.base import NbGraderPreprocessor
    return NbGraderPreprocessor


def _execute_base():
    from nbgrader.preprocessors import Execute
    return Execute


try:  # the classes need nbgrader (the ``teach`` extra); the rest of the module does not
    _ClearSolutions, _Preprocessor, _Execute = _clear_solutions_base(), _preprocessor_base(), _execute_base()
except ImportError:  # pragma: no cover - without nbgrader, only build_app works
    _ClearSolutions = _Preprocessor = _Execute = object


class ClearToStarter(_ClearSolutions):
    """nbgrader's ClearSolutions, with one change: an answer cell the course built is released as the
    exercise cell was committed (its starter code), not as nbgrader's stub."""

    def _replace_solution_region(self, cell, language):
        starter = cell.metadata.get("imitlab", {}).get("starter")
        if starter is None:
            return super()._replace_solution_region(cell, language)
        if self.begin_solution_delimeter not in cell.source:
            return False
        cell.source = starter
        return True


class SkipShowCells(_Preprocessor):
    """Empty the cells that only show things (marked by the course build) before a notebook is graded:
    no viewer, widget or physics server starts, and nothing waits for a browser."""

    def preprocess_cell(self, cell, resources, index):
        if cell.cell_type == "code" and cell.metadata.get("imitlab", {}).get("grading") == "skip":
            cell.source = SHOW_ONLY
        return cell, resources


class TimedExecute(_Execute):
    """nbgrader's Execute with a time limit for the whole notebook as well as for each cell: a cell
    gets what is left of :data:`NOTEBOOK_TIMEOUT_S` (at most :data:`CELL_TIMEOUT_S`), and is
    interrupted when that runs out, so one notebook that hangs costs its learner that notebook only."""

    def preprocess(self, nb, resources=None, km=None):
        deadline = time.monotonic() + float(os.environ.get("IMITLAB_GRADE_NOTEBOOK_S", NOTEBOOK_TIMEOUT_S))
        self.timeout_func = lambda cell: max(1, int(min(CELL_TIMEOUT_S, deadline - time.monotonic())))
        return super().preprocess(nb, resources, km=km)
