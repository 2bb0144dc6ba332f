"""Imports point down only: the algorithm core uses numpy and hmmlearn, MuJoCo stays in robot/sim
(and the data modules that perform in physics), meshcat/ipywidgets/matplotlib stay under viz."""

import ast
import sys

import pytest

from imitlab.paths import REPO_ROOT

PKG = REPO_ROOT / "imitlab"
CORE = ["elements", "symbols", "dmp", "knowledge", "imitator"]
THIRD_PARTY_CORE = {"numpy", "hmmlearn"}
VIZ_ONLY = {"meshcat", "ipywidgets", "matplotlib", "IPython"}
MUJOCO_OK = {"robot", "sim", "gymnastics", "joints"}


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


def test_mujoco_and_viz_packages_stay_in_their_layers():
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG)
        found = imports(path)
        if rel.parts[0] != "viz":
            assert not (found & VIZ_ONLY), f"{rel} imports {sorted(found & VIZ_ONLY)}"
        if "mujoco" in found:
            assert rel.parts[0] == "viz" or path.stem in MUJOCO_OK, f"{rel} imports mujoco"
