"""Random wrong variants of every exercise's reference are rejected, unless they equal it on the
exercise's whole domain (hypothesis).

The reference is the solution in the notebook's solution box.  A variant changes it at one or two
places of its syntax tree: a constant perturbed (±1, ×1.1, its sign, 0), two arguments or operands
swapped, an operator changed (+ and −, · and /, < and ≤), a numpy function swapped for its sibling
(argmin/argmax, mean/sum, degrees/radians, …) or dropped (a clip), an expression wrapped in an absolute
value or a transpose, an index moved by one, the result given the wrong type (str, int, float, bool).

The verdict is judged against the domain, not against the check: a variant "equals the reference"
when it gives a right answer on the inputs of two other seeds of the exercise's domain as well as on
the check's own.  A check that passes a variant that is wrong there fails this test.  The counts
(tried, rejected, equal on the domain) go to test-artifacts/exercise_mutants.json and are printed.
"""

from __future__ import annotations

import ast
import copy
import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imitlab.course import catalog
from imitlab.course.exercise import SEED, run
from imitlab.course.notebooks import course_notebooks, exercises, read_cells, source, tags
from imitlab.paths import REPO_ROOT

EXAMPLES = int(os.environ.get("IMITLAB_MUTANTS", "100"))
COUNTS: dict = {}

SIBLINGS = {"argmin": "argmax", "argmax": "argmin", "mean": "sum", "sum": "mean", "max": "min", "min": "max",
            "degrees": "radians", "radians": "degrees", "arccos": "arcsin", "arcsin": "arccos", "exp": "log",
            "log": "exp", "diag": "eye", "floor": "ceil", "ceil": "floor", "append": "insert", "index": "count",
            "values": "keys", "keys": "values", "factorial": "abs", "prod": "sum", "arange": "ones", "ptp": "max"}
DROPPABLE = {"clip", "asarray", "float", "abs", "sort", "append", "sum", "np.asarray"}
SWAP_OPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult, ast.Lt: ast.LtE,
            ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt, ast.Eq: ast.NotEq, ast.NotEq: ast.Eq,
            ast.In: ast.NotIn, ast.NotIn: ast.In, ast.Pow: ast.Mult, ast.MatMult: ast.Mult}
NON_COMMUTATIVE = (ast.Sub, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.MatMult)


def _wrap(fn: str, node):
    mod, _, name = fn.rpartition(".")
    func = ast.Attribute(ast.Name(mod, ast.Load()), name, ast.Load()) if mod else ast.Name(name, ast.Load())
    return ast.Call(func, [node], [])


def _mutations(fn_def: ast.FunctionDef) -> list:
    """Every single mutation of the function: (label, path to the node, replacement builder)."""
    out = []
    args = {a.arg for a in fn_def.args.args}
    for node in ast.walk(fn_def):
        for field, value in ast.iter_fields(node):
            children = value if isinstance(value, list) else [value]
            for k, child in enumerate(children):
                if not isinstance(child, ast.expr) or isinstance(child, ast.Starred):
                    continue
                spot = (node, field, k if isinstance(value, list) else None)
                out += [(label, spot, make) for label, make in _expr_mutations(child, args, node)]
    return out


def _expr_mutations(e, args, parent):
    m = []
    if isinstance(e, ast.Constant) and isinstance(e.value, (int, float)) and not isinstance(e.value, bool):
        v = e.value
        for w, label in ((v + 1, "+1"), (v - 1, "-1"), (-v, "negated"), (v * 1.1, "×1.1"), (0, "0")):
            if w != v:
                m.append((f"constant {v!r} {label}", lambda w=w: ast.Constant(w)))
    if isinstance(e, ast.BinOp):
        if isinstance(e.op, NON_COMMUTATIVE):
            m.append(("operands swapped", lambda e=e: ast.BinOp(e.right, e.op, e.left)))
        if type(e.op) in SWAP_OPS:
            m.append((f"{type(e.op).__name__} changed", lambda e=e: ast.BinOp(e.left, SWAP_OPS[type(e.op)](), e.right)))
        m.append(("left operand only", lambda e=e: e.left))
    if isinstance(e, ast.Compare) and len(e.ops) == 1:
        if type(e.ops[0]) in SWAP_OPS:
            m.append(("comparison changed",
                      lambda e=e: ast.Compare(e.left, [SWAP_OPS[type(e.ops[0])]()], e.comparators)))
        m.append(("comparison swapped", lambda e=e: ast.Compare(e.comparators[0], e.ops, [e.left])))
    if isinstance(e, ast.Call):
        if len(e.args) >= 2:
            m.append(("arguments swapped",
                      lambda e=e: ast.Call(e.func, [e.args[1], e.args[0], *e.args[2:]], e.keywords)))
        name = e.func.attr if isinstance(e.func, ast.Attribute) else getattr(e.func, "id", "")
        if name in SIBLINGS:
            sib = SIBLINGS[name]
            func = (ast.Attribute(e.func.value, sib, ast.Load()) if isinstance(e.func, ast.Attribute)
                    else ast.Name(sib, ast.Load()))
            m.append((f"{name} → {sib}", lambda e=e, func=func: ast.Call(func, e.args, e.keywords)))
        if name in DROPPABLE and e.args:
            m.append((f"{name} dropped", lambda e=e: e.args[0]))
    if isinstance(e, ast.Subscript) and isinstance(e.slice, ast.expr) and not isinstance(e.slice, ast.Slice):
        for d, label in ((1, "+1"), (-1, "-1")):
            m.append((f"index {label}", lambda e=e, d=d: ast.Subscript(
                e.value, ast.BinOp(e.slice, ast.Add(), ast.Constant(d)), e.ctx)))
    if isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.USub):
        m.append(("minus dropped", lambda e=e: e.operand))
    if isinstance(e, (ast.Call, ast.BinOp, ast.Name, ast.Subscript)) and not isinstance(parent, ast.Call) or \
            (isinstance(e, ast.Name) and e.id in args):
        m.append(("absolute value", lambda e=e: _wrap("np.abs", e)))
        m.append(("transposed", lambda e=e: _wrap("np.transpose", e)))
    if isinstance(parent, ast.Return):
        for t in ("str", "int", "float", "bool", "list", "tuple"):
            m.append((f"returned as {t}", lambda e=e, t=t: _wrap(t, e)))
    return m


def _apply(fn_def, picks: list[int]):
    """A copy of ``fn_def`` with the mutations ``picks`` (indices into its mutation list, re-listed
    after each one) applied; the labels."""
    tree, labels = copy.deepcopy(fn_def), []
    for p in picks:
        muts = _mutations(tree)
        if not muts:
            break
        label, (node, field, k), make = muts[p % len(muts)]
        new = make()
        if k is None:
            setattr(node, field, new)
        else:
            getattr(node, field)[k] = new
        labels.append(label)
    return ast.fix_missing_locations(tree), labels


def _references():
    """exercise name → (the solution's function definition, the namespace it runs in)."""
    out = {}
    for path in course_notebooks():
        cells = read_cells(path)
        imports = [n for c in cells if c["cell_type"] == "code" and "setup" in tags(c)
                   for n in ast.parse(source(c)).body if isinstance(n, (ast.Import, ast.ImportFrom))]
        for e in exercises(path):
            name = e.check[len("check_"):]
            if name not in catalog.function_exercises() or name in out:
                continue
            sol = ast.parse(e.solution)
            fn_name = ast.parse(e.call).body[0].value.args[0].id
            fn_def = next(n for n in sol.body if isinstance(n, ast.FunctionDef) and n.name == fn_name)
            ns = {"np": np, "__name__": "__exercise__"}
            own = [n for n in sol.body if isinstance(n, (ast.Import, ast.ImportFrom))]
            exec(compile(ast.Module([*imports, *own], []), path.name, "exec"), ns)  # noqa: S102 - the notebook's imports
            out[name] = (fn_def, ns)
    return out


REFERENCES = _references()
FUNCTIONS = sorted(catalog.function_exercises())


def _compile(fn_def, ns):
    ns = dict(ns)
    exec(compile(ast.Module([fn_def], []), "<variant>", "exec"), ns)  # noqa: S102 - a variant of a solution
    return ns[fn_def.name]


def _right_on(fn, spec, seed) -> bool:
    for args, want in zip(spec.inputs(seed), [spec.reference(*a) for a in spec.inputs(seed)], strict=True):
        v, bad = run(fn, args, spec)
        if bad is not None or not spec.right(args, v, want):
            return False
    return True


def test_every_function_exercise_has_a_solution_to_vary():
    assert sorted(REFERENCES) == FUNCTIONS


@pytest.mark.parametrize("name", FUNCTIONS)
def test_the_solution_box_passes(name):
    fn_def, ns = REFERENCES[name]
    assert catalog.checks()[f"check_{name}"](_compile(fn_def, ns)).passed


@pytest.mark.parametrize("name", FUNCTIONS)
@settings(max_examples=EXAMPLES, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large])
@given(picks=st.lists(st.integers(0, 10_000), min_size=1, max_size=2))
def test_a_wrong_variant_of_the_solution_is_rejected(name, picks):
    fn_def, ns = REFERENCES[name]
    spec = catalog.function_exercises()[name]
    mutant, labels = _apply(fn_def, picks)
    try:
        fn = _compile(mutant, ns)
    except (SyntaxError, TypeError, ValueError):
        return
    passed = catalog.checks()[f"check_{name}"](fn).passed
    c = COUNTS.setdefault(name, {"tried": 0, "rejected": 0, "equal_on_the_domain": 0})
    c["tried"] += 1
    c["rejected"] += not passed
    if passed:
        equal = all(_right_on(fn, spec, SEED + k) for k in (1, 2))
        c["equal_on_the_domain"] += 1
        assert equal, f"{name}: a wrong variant passes ({', '.join(labels)}): {ast.unparse(mutant)}"


def test_zz_report_the_counts():
    if not COUNTS:
        pytest.skip("no variant tried in this run")
    total = {k: sum(c[k] for c in COUNTS.values()) for k in ("tried", "rejected", "equal_on_the_domain")}
    out = Path(os.environ.get("IMITLAB_SCREENSHOT_DIR", REPO_ROOT / "test-artifacts"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "exercise_mutants.json").write_text(json.dumps({"total": total, "per_exercise": COUNTS}, indent=1))
    print(f"\nwrong variants of the solutions: {total['tried']} tried, {total['rejected']} rejected, "
          f"{total['equal_on_the_domain']} passed and equal to the reference on the domain")
    for name, c in sorted(COUNTS.items()):
        print(f"  {name:18s} {c['tried']:4d} tried, {c['rejected']:4d} rejected")
    assert total["rejected"] > 0.7 * total["tried"]
