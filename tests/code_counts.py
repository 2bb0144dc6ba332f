"""``python -m tests.code_counts``: the shape of the code, counted (docs/developer.md, "The shape of the code").

* functions of 80 lines or more in imitlab/;
* module-level caches in imitlab/: ``functools.cache``/``lru_cache`` on a function, or a module-level
  container (``{}``, ``[]``, ``set()``, ``dict()``, ``OrderedDict()``…) that a function of the module
  fills or empties (a table built once at import is a constant), or a module-level ``threading.local``
  or ``ContextVar`` that a function sets.  Process state that is not a cache is listed apart
  (:data:`REGISTRIES`, with what it holds): the locks this process holds, which must be one per process,
  a thread's scratch arrays and the running owner's memo scope;
* bare ``raise ValueError`` in imitlab/ (every error a user can meet is an ``ImitlabError`` kind);
* "issue" followed by a number in imitlab/ and docs/ (a reader of the repository cannot look it up).

tests/test_code_shape.py asserts the bounds; this prints the places.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LONG_LINES = 80
#: Module-level state that is not a cache: what it holds and why it is one per process.
REGISTRIES = {
    ("imitlab/knowledge.py", "_HELD"): "the knowledge folders whose file lock this process holds (fcntl locks "
                                       "are per process: a second lock of the same folder must be counted)",
    ("imitlab/knowledge.py", "_THREAD_LOCKS"): "one thread lock per folder, so that threads of this process "
                                               "take turns as processes do",
    ("imitlab/paths.py", "_IN_FLIGHT"): "the temporary files this process is writing right now (an atomic "
                                        "save's, which a clean-up must not take for orphans)",
    ("imitlab/baum_welch.py", "_POOLS"): "each thread's scratch arrays of the batched Baum-Welch, reused by its "
                                         "next fit (no values: a fit writes them before it reads them, so no "
                                         "result depends on them; fresh memory costs a page fault per 4 kB)",
    ("imitlab/memo.py", "_CURRENT"): "which owner's memo the running call is in (a context variable: each "
                                     "thread and task has its own, set by memo.using)",
}
_MUTATORS = {"append", "add", "update", "setdefault", "pop", "popitem", "clear", "extend", "insert", "discard",
             "remove", "move_to_end"}
_CONTAINERS = {"dict", "list", "set", "OrderedDict", "defaultdict", "deque", "WeakValueDictionary",
               "WeakKeyDictionary"}
#: Module-level holders whose attributes or value a function sets (``_LOCAL.x = …``, ``_VAR.set(…)``).
_HOLDERS = {"local", "ContextVar"}
_ISSUE = re.compile(r"\bissues?\s*#?\d+", re.IGNORECASE)


def _py_files():
    return sorted((ROOT / "imitlab").rglob("*.py"))


def long_functions() -> list[tuple[str, str, int]]:
    out = []
    for p in _py_files():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n >= LONG_LINES:
                    out.append((str(p.relative_to(ROOT)), node.name, n))
    return out


def _is_container(v) -> bool:
    if isinstance(v, (ast.Dict, ast.List, ast.Set)):
        return True
    if isinstance(v, ast.Call):
        f = v.func
        name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
        return name in _CONTAINERS
    return False


def _root(node) -> str:
    """The name an expression such as ``x.a[k].b()`` starts from ("" if none)."""
    while isinstance(node, (ast.Attribute, ast.Subscript, ast.Call)):
        node = node.func if isinstance(node, ast.Call) else node.value
    return node.id if isinstance(node, ast.Name) else ""


def _is_holder(v) -> bool:
    if isinstance(v, ast.Call):
        f = v.func
        return (f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else "") in _HOLDERS
    return False


def module_state() -> tuple[list, list]:
    """(caches, registries): ``(file, name, line)`` of each."""
    caches, registries = [], []
    for p in _py_files():
        rel = str(p.relative_to(ROOT))
        tree = ast.parse(p.read_text())
        containers, holders = {}, {}
        for node in tree.body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target] \
                if isinstance(node, ast.AnnAssign) and node.value is not None else []
            for t in targets:
                if isinstance(t, ast.Name) and _is_container(node.value):
                    containers[t.id] = node.lineno
                if isinstance(t, ast.Name) and _is_holder(node.value):
                    holders[t.id] = node.lineno
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for d in node.decorator_list:
                    text = ast.unparse(d)
                    if re.search(r"\b(lru_cache|cache|cached_property)\b", text):
                        caches.append((rel, node.name, node.lineno))
        filled = set()  # containers a function fills or empties (a constant built at import is not a cache)
        inside = [n for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                  for n in ast.walk(f)]
        for node in inside:
            # x.append(…), x.a.setdefault(…)[k] = …, _VAR.set(…): a mutation of what x holds
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and node.func.attr in _MUTATORS | {"set"}:
                filled.add(_root(node.func.value))
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                    and node.func.id in ("setattr", "delattr") and node.args:
                filled.add(_root(node.args[0]))
            if isinstance(node, (ast.Assign, ast.AugAssign, ast.Delete)):  # x[k] = …, x.a = …, x.get()[k] = …
                for t in (node.targets if isinstance(node, (ast.Assign, ast.Delete)) else [node.target]):
                    if isinstance(t, (ast.Subscript, ast.Attribute)):
                        filled.add(_root(t.value))
            if isinstance(node, ast.Global):
                filled.update(node.names)
        for name, line in {**containers, **holders}.items():
            if name in filled:
                (registries if (rel, name) in REGISTRIES else caches).append((rel, name, line))
    return caches, registries


def bare_value_errors() -> list[tuple[str, int]]:
    out = []
    for p in _py_files():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Raise) and node.exc is not None:
                f = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(f, ast.Name) and f.id == "ValueError":
                    out.append((str(p.relative_to(ROOT)), node.lineno))
    return out


def issue_numbers() -> list[tuple[str, int, str]]:
    out = []
    for p in _py_files() + sorted((ROOT / "docs").rglob("*.md")):
        for i, line in enumerate(p.read_text().splitlines(), 1):
            if _ISSUE.search(line):
                out.append((str(p.relative_to(ROOT)), i, line.strip()[:100]))
    return out


def main() -> int:
    longs, (caches, registries) = long_functions(), module_state()
    bare, issues = bare_value_errors(), issue_numbers()
    print(f"functions of {LONG_LINES} lines or more: {len(longs)}")
    for f, name, n in longs:
        print(f"  {f} {name} ({n} lines)")
    print(f"module-level caches: {len(caches)}")
    for f, name, line in caches:
        print(f"  {f}:{line} {name}")
    print(f"process registries (not caches): {len(registries)}")
    for f, name, line in registries:
        print(f"  {f}:{line} {name}: {REGISTRIES[(f, name)]}")
    print(f"bare raise ValueError: {len(bare)}")
    for f, line in bare:
        print(f"  {f}:{line}")
    print(f"'issue' and a number in imitlab/ and docs/: {len(issues)}")
    for f, line, text in issues:
        print(f"  {f}:{line} {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
