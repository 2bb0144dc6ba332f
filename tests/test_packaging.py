"""The package installs: a wheel in a fresh virtualenv outside the checkout imports, loads the model
and imitates A; pyproject's requirements agree with environment.txt's pins."""

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
import tomllib
from packaging.requirements import Requirement

from imitlab.io.mocap import BUILTIN_MAPS
from imitlab.paths import REPO_ROOT


def pins() -> dict:
    out = {}
    for line in (REPO_ROOT / "environment.txt").read_text().splitlines():
        line = line.split("#")[0].split(";")[0].strip()  # a pin may carry an environment marker
        if line:
            name, _, version = line.partition("==")
            assert version, f"environment.txt: {line!r} is not an exact pin"
            out[name.strip().lower()] = version.strip()
    return out


def test_pyproject_requirements_are_pinned_in_environment_txt():
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    p = pins()
    groups = {"runtime": project["dependencies"], **project["optional-dependencies"]}
    assert set(groups) == {"runtime", "lab", "test", "video", "teach"}
    for group, reqs in groups.items():
        for text in reqs:
            r = Requirement(text)
            assert r.name.lower() in p, f"{group} requirement {r.name} is not pinned in environment.txt"
            assert r.specifier.contains(p[r.name.lower()]), f"{r.name}=={p[r.name.lower()]} is outside {text!r}"
    runtime = {Requirement(t).name.lower() for t in project["dependencies"]}
    assert not runtime & {"pytest", "playwright", "ruff", "jupyterlab", "nbval", "nbgrader", "voila"}, \
        "tools are not runtime needs"
    assert not runtime & {"mediapipe", "opencv-python-headless"}, "the video extra is not a runtime need"


def test_video_extra_is_installed_the_way_its_pins_say():
    """mediapipe carries a marker for the Pythons its wheels exist for, in pyproject and in
    environment.txt alike, and the Makefile installs it alone with --no-deps (its metadata asks for
    jax and opencv-contrib-python, which the pose path does not use)."""
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    video = {Requirement(t).name.lower(): Requirement(t) for t in project["optional-dependencies"]["video"]}
    env_lines = [ln for ln in (REPO_ROOT / "environment.txt").read_text().splitlines() if ln.startswith("mediapipe==")]
    assert len(env_lines) == 1
    pinned = Requirement(env_lines[0])
    for r in (video["mediapipe"], pinned):
        assert r.marker is not None and r.marker.evaluate({"python_version": "3.12"})
        assert not r.marker.evaluate({"python_version": "3.13"})
    assert str(video["mediapipe"].specifier) == str(pinned.specifier) == "==0.10.14"
    make = (REPO_ROOT / "Makefile").read_text()
    assert "NO_DEPS   := mediapipe" in make and "--no-deps -r $(VENV)/requirements-no-deps.txt" in make
    assert "grep -v -E '^($(NO_DEPS))==' environment.txt" in make


def clean_source(tmp_path) -> Path:
    """The files the wheel is built from, copied without a checkout's leftovers: a stale ``build/``
    (setuptools copies into it and never cleans it) would put modules and data files into the wheel
    that the package list and package-data no longer name."""
    src = tmp_path / "src"
    keep = ["pyproject.toml", "MANIFEST.in", "README.md", "LICENSE", "environment.txt"]
    src.mkdir()
    for name in keep:
        shutil.copy2(REPO_ROOT / name, src / name)
    junk = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("imitlab", "models", "data"):
        shutil.copytree(REPO_ROOT / name, src / name, ignore=junk)
    return src


@pytest.mark.slow
def test_wheel_installs_and_imitates_outside_the_checkout(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("IMITLAB_", "PYTHON", "VIRTUAL_ENV"))}
    dist = tmp_path / "dist"
    src = clean_source(tmp_path)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                   check=True, capture_output=True, cwd=tmp_path, env=env, timeout=600)
    wheel = next(dist.glob("imitlab-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    # The runtime dependencies come from the test environment, through a .pth line after the fresh
    # venv's own site-packages (installing numpy, scipy and mujoco afresh took a minute of `make
    # test`).  pip resolves the wheel's requirements against them, at environment.txt's pins, and
    # installs the wheel alone; imitlab itself can only come from the wheel (the test env's editable
    # imitlab is a finder that a .pth line does not load).
    site = next((venv / "lib").glob("python3*/site-packages"))
    (site / "test-env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    out = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", str(wheel),
                          "-c", str(REPO_ROOT / "environment.txt")],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    code = """
import imitlab, imitlab.paths as P
from imitlab.robot import load_model
from imitlab import Imitator, load_gymnastics
assert 'site-packages' in imitlab.__file__, imitlab.__file__
model = load_model()
assert model.nu == 17, model.nu
r = Imitator().imitate(load_gymnastics()['A'], 'A')
assert all(d.learned for d in r.decisions.values())
assert max(r.errors_deg.values()) < 0.5
print(P.model_dir(), r.learning_cost)
"""
    run = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    model_dir, cost = run.stdout.split()
    assert Path(model_dir).is_relative_to(venv) and int(cost) == 17
    # the command line works from the wheel as well
    cli = subprocess.run([str(venv / "bin" / "imitlab"), "experiment", "--no-physics", "--json"],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert cli.returncode == 0 and '"total_cost"' in cli.stdout, cli.stderr[-2000:]
    # motion capture from the wheel: the mocap package and its built-in skeleton maps are inside it (a
    # MocapBank file needs the `common` map, found by itself only if the maps' JSON files shipped), and
    # the balance step's package performs it
    bvh = REPO_ROOT / "tests" / "data" / "mocapbank.bvh"
    code = f"""
import json, imitlab.io.mocap as M, imitlab.io.mocap.roles as R
assert 'site-packages' in M.__file__, M.__file__
assert R._MAP_DIR.is_dir() and 'site-packages' in str(R._MAP_DIR), R._MAP_DIR
print(json.dumps(sorted(p.stem for p in R._MAP_DIR.glob('*.json'))))
print(M.read_bvh({str(bvh)!r}).skeleton_map)
"""
    run = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    maps, found = run.stdout.split("\n")[:2]
    assert json.loads(maps) == sorted(BUILTIN_MAPS), maps
    assert found == "common", run.stdout
    out_csv = tmp_path / "mb.csv"
    cli = subprocess.run([str(venv / "bin" / "imitlab"), "import-mocap", str(bvh), "--json", "--out", str(out_csv)],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert cli.returncode == 0, cli.stderr[-2000:]
    rep = json.loads(cli.stdout)
    assert rep["skeleton_map"] == "common" and rep["balance"]["instructed"]["upright"] and out_csv.is_file()
    # the course from the wheel: its exercises read their words (words.json shipped) and check an answer
    code = """
import numpy as np
import imitlab.course.words as W
from imitlab.course.catalog import checks
assert 'site-packages' in str(W.WORDS_FILE), W.WORDS_FILE
fb = checks()["check_quantise"](lambda q, lo, hi, n: np.zeros(len(q), dtype=int))
print(fb.passed, fb.message)
"""
    run = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.startswith("False ") and "Eq. 7" in run.stdout, run.stdout

