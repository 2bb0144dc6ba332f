"""Imports point down only: the algorithm core uses numpy and hmmlearn, MuJoCo stays in robot/sim
(and the data modules that perform in physics), meshcat/ipywidgets/matplotlib stay under viz, and the
course wing (imitlab/course: the notebooks' checks and helpers) sits on top: nothing imports it."""

import ast
import sys

import pytest

from imitlab.paths import REPO_ROOT

PKG = REPO_ROOT / "imitlab"
CORE = ["errors", "config", "paper", "ties", "memo", "reports", "elements", "baum_welch", "symbols", "dmp", "knowledge",
        "alignment",
        "modifying", "recognising", "imitator", "retarget", "rotations", "cycles", "bodyframe", "contacts"]
THIRD_PARTY_CORE = {"numpy", "scipy", "hmmlearn"}
VIZ_ONLY = {"meshcat", "ipywidgets", "matplotlib", "IPython"}
MUJOCO_OK = {"robot", "sim", "gymnastics", "joints", "balance"}


def imports(path):
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            out.add("." + (node.module or "") if node.level else node.module.split(".")[0])
    return out


@pytest.mark.parametrize("mod", CORE)
def test_core_imports_numpy_and_hmmlearn_only(mod):
    found = imports(PKG / f"{mod}.py")
    external = {m for m in found if not m.startswith(".")} - set(sys.stdlib_module_names)
    assert external <= THIRD_PARTY_CORE, f"imitlab.{mod} imports {sorted(external - THIRD_PARTY_CORE)}"
    upward = {m for m in found if m.startswith(".")} - {f".{c}" for c in CORE} - {".motion", ".joints", ".paths"}
    assert not upward, f"imitlab.{mod} imports upward: {sorted(upward)}"


def absolute_imports(path):
    """Every module ``path`` imports (anywhere in the file), relative imports resolved to imitlab.…"""
    package = ["imitlab", *path.relative_to(PKG).parts[:-1]]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            out.add(".".join(base + ([node.module] if node.module else [])))
    return out


def _course_imports(path):
    return sorted(m for m in absolute_imports(path) if m == "imitlab.course" or m.startswith("imitlab.course."))


def test_course_sits_above_the_core():
    """imitlab/course is a package above everything else: no module outside it imports it, the core
    included, and the course itself pulls widgets and plots only from imitlab.viz (lazily)."""
    course = PKG / "course"
    assert (course / "__init__.py").is_file()
    mods = sorted(p.stem for p in course.glob("*.py"))
    assert {f"nb{k:02d}" for k in range(11)} <= set(mods), mods
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        if rel.parts[0] == "course":
            assert not (imports(path) & VIZ_ONLY), f"{rel} imports {sorted(imports(path) & VIZ_ONLY)}"
            continue
        assert not _course_imports(path), f"{rel} imports the course wing: {_course_imports(path)}"
    for mod in CORE:  # the core in particular, by name
        assert not _course_imports(PKG / f"{mod}.py")


def test_mujoco_and_viz_packages_stay_in_their_layers():
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        found = imports(path)
        if rel.parts[0] != "viz":
            assert not (found & VIZ_ONLY), f"{rel} imports {sorted(found & VIZ_ONLY)}"
        in_balance = rel.parts[0] == "balance"  # the balance step, a package in the robot layer
        if "mujoco" in found:
            assert rel.parts[0] == "viz" or in_balance or path.stem in MUJOCO_OK, f"{rel} imports mujoco"
        if "mink" in found:
            assert in_balance, f"{rel} imports mink (the balance step's, robot layer)"


def test_the_balance_step_s_pure_parts_import_no_physics():
    """Its settings, the person it follows and the CoM's path are numpy only; MuJoCo and mink stay in
    the modules that solve and measure (supports, tasks, step, metrics) and in imitlab.robot."""
    for mod in ("settings", "person", "com"):
        found = absolute_imports(PKG / "balance" / f"{mod}.py")
        physics = {m.split(".")[0] for m in found} & {"mujoco", "mink"}
        assert not physics, f"imitlab.balance.{mod} imports {sorted(physics)}"
        solvers = {f"imitlab.balance.{m}" for m in ("supports", "tasks", "step", "metrics")}
        heavy = {"imitlab.robot", "imitlab.sim"} | solvers
        assert not found & heavy, f"imitlab.balance.{mod} imports {sorted(found & heavy)} (MuJoCo, mink)"
    assert (PKG / "balance" / "__init__.py").is_file() and not (PKG / "balance.py").exists()


def test_import_imitlab_opens_no_file(tmp_path):
    """``import imitlab`` parses no model and reads no data: every file it opens is Python's own."""
    import subprocess
    code = ("import sys\nopened = []\n"
            "sys.addaudithook(lambda ev, args: opened.append(str(args[0])) if ev == 'open' else None)\n"
            "import imitlab\n"
            "bad = [p for p in opened if not p.endswith(('.py', '.pyc', '.pth')) and '__pycache__' not in p\n"
            "       and not p.endswith(('/', '.so')) and 'site-packages' not in p and 'python3' not in p]\n"
            "print('\\n'.join(bad))\n"
            "imitlab.JOINT_LIMITS_DEG  # and the limits still load on first use\n"
            "assert any(p.endswith('khr2hv.xml') for p in opened), 'the model is read on first use'\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"import imitlab opened: {out.stdout}"
