"""The course notebooks as the course wing reads them: their exercises, solutions and setup cells.

An exercise is a code cell followed by a markdown cell tagged ``solution`` (a collapsed box with the
solution's code in a ```` ```python ```` fence); the exercise cell ends with its check's call,
``check_…(…)``, which the solution ends with too.  Setup cells (tagged ``setup``) define what the
exercises use.  Everything here reads the committed ``.ipynb`` files as JSON; nothing runs them.
"""

from __future__ import annotations

import ast
import json
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import FormatError

__all__ = ["NotebookExercise", "course_notebooks", "read_cells", "source", "tags", "exercises", "solution_code",
           "FENCE"]

FENCE = re.compile(r"```python\n(.*?)```", re.S)


def course_notebooks(root: Path | None = None) -> list[Path]:
    """The course's notebooks, ``NN_name.ipynb`` in ``root`` (default: the repository's notebooks/)."""
    if root is None:
        from ..paths import REPO_ROOT
        root = REPO_ROOT / "notebooks"
    return sorted(Path(root).glob("[0-9][0-9]_*.ipynb"))


def read_cells(path) -> list[dict]:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))["cells"]
    except (OSError, ValueError, KeyError) as exc:
        raise FormatError(f"not a notebook: {exc}", source=path) from None


def source(cell: dict) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else s


def tags(cell: dict) -> list:
    return cell.get("metadata", {}).get("tags", [])


def solution_code(cell: dict) -> str:
    """The code of a solution box: its ```` ```python ```` fences, joined."""
    return "\n".join(c.rstrip("\n") for c in FENCE.findall(source(cell)))


@dataclass(frozen=True)
class NotebookExercise:
    """One exercise of a notebook: its code cell (``index``), its solution box (``solution_index``),
    the code of both, and the check it ends with (``check`` its name, ``call`` the whole call)."""

    notebook: str
    number: int
    index: int
    solution_index: int
    code: str
    solution: str
    check: str
    call: str

    @property
    def grade_id(self) -> str:
        return f"{self.notebook[:2]}_exercise_{self.number}"


def _last_check_call(code: str, where: str) -> tuple[str, str]:
    tree = ast.parse(code)
    last = tree.body[-1] if tree.body else None
    if not (isinstance(last, ast.Expr) and isinstance(last.value, ast.Call) and isinstance(last.value.func, ast.Name)
            and last.value.func.id.startswith("check_")):
        raise FormatError("an exercise cell must end with its check, check_…(…)", source=where)
    return last.value.func.id, ast.get_source_segment(code, last.value)


def exercises(path) -> list[NotebookExercise]:
    """The exercises of one notebook, in order."""
    path = Path(path)
    cells = read_cells(path)
    out = []
    for i, c in enumerate(cells):
        if c.get("cell_type") != "markdown" or "solution" not in tags(c):
            continue
        prev = max((k for k in range(i) if cells[k].get("cell_type") == "code"), default=None)
        if prev is None:
            raise FormatError(f"cell {i}: a solution box with no exercise cell before it", source=path)
        code, sol = source(cells[prev]), solution_code(c)
        check, call = _last_check_call(code, f"{path.name} cell {prev}")
        if _last_check_call(sol, f"{path.name} cell {i}")[0] != check:
            raise FormatError(f"cell {i}: the solution ends with another check than its exercise ({check})",
                              source=path)
        out.append(NotebookExercise(path.name, len(out) + 1, prev, i, code, sol, check, call))
    return out
