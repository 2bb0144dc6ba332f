"""Run All, then solve: every notebook runs top to bottom in a kernel (fast mode), as a learner's Run
All does; then, on that same kernel, every solution box's code runs in its exercise's place, in order,
and its check must say Correct.  A cell that overwrote a name an exercise uses (notebook 10 once
rebound the autocorrelation ``r`` to an imitation result) fails here.

Beside it, without a kernel: a name a setup cell defines (what the exercises stand on) is bound by no
other cell, and no exercise cell rebinds a name another exercise reads.

Any notebook added to notebooks/ with the same structure is picked up.
"""

from __future__ import annotations

import ast
import os

import pytest

from imitlab.course.notebooks import course_notebooks, exercises, read_cells, source, tags

NOTEBOOKS = course_notebooks()


SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda, ast.GeneratorExp, ast.ListComp,
          ast.SetComp, ast.DictComp)


def _top_level(node):
    """The nodes of a cell's own scope (not inside a function, a class, a lambda or a comprehension)."""
    yield node
    for child in ast.iter_child_nodes(node):
        if not isinstance(child, SCOPES):
            yield from _top_level(child)
        elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            yield child


def _bound(code: str) -> set:
    """The names a cell binds in its own scope (assignments, defs, imports, for targets)."""
    names = set()
    for sub in _top_level(ast.parse(code)):
        if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Store):
            names.add(sub.id)
        elif isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(sub.name)
        elif isinstance(sub, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in sub.names}
    return names


def _loop_targets(code: str) -> set:
    return {n.id for f in _top_level(ast.parse(code)) if isinstance(f, ast.For)
            for n in ast.walk(f.target) if isinstance(n, ast.Name)}


def _read(code: str) -> set:
    return {n.id for n in ast.walk(ast.parse(code)) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_cell_rebinds_what_the_exercises_stand_on(path):
    cells = read_cells(path)
    code = [(i, source(c), "setup" in tags(c)) for i, c in enumerate(cells) if c["cell_type"] == "code"]
    setup_names = {}
    for i, s, is_setup in code:
        if is_setup:  # what a setup cell leaves for the exercises (its loop variables aside)
            for n in _bound(s) - _loop_targets(s):
                setup_names.setdefault(n, i)
    exs = exercises(path)
    used = set().union(*(_read(e.code) | _read(e.solution) for e in exs))
    for i, s, _ in code:
        for n in _bound(s) & set(setup_names):
            assert setup_names[n] == i, \
                f"{path.name}: cell {i} rebinds {n!r}, which setup cell {setup_names[n]} defines"
    own = {e.index: _bound(e.code) | _bound(e.solution) for e in exs}
    for e in exs:
        reads = (_read(e.code) | _read(e.solution)) - own[e.index]
        for k, bound in own.items():
            clash = bound & reads & used
            assert k == e.index or not clash, \
                f"{path.name}: exercise cell {k} rebinds {sorted(clash)}, read by cell {e.index}"


@pytest.fixture(scope="module")
def kernel_env():
    old = {k: os.environ.get(k) for k in ("IMITLAB_FAST", "MPLBACKEND")}
    os.environ.update(IMITLAB_FAST="1", MPLBACKEND="Agg")
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _text(outputs) -> str:
    out = []
    for o in outputs:
        if o["output_type"] == "error":
            out.append(f"ERROR {o['ename']}: {o['evalue']}")
        out.append("".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", "")))
    return "\n".join(out)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_run_all_then_every_solution_passes(path, kernel_env, tmp_path):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}},
                            allow_errors=False)
    with client.setup_kernel():
        for i, cell in enumerate(nb.cells):
            if cell.cell_type == "code":
                client.execute_cell(cell, i)
        for e in exercises(path):
            cell = nbformat.v4.new_code_cell(e.solution)
            client.execute_cell(cell, e.index)
            said = _text(cell.outputs)
            assert "✔" in said, f"{path.name}: after Run All, the solution of exercise {e.number} says: {said[-400:]}"
