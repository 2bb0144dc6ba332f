"""The package installs: a wheel in a fresh virtualenv outside the checkout imports, loads the model
and imitates A; pyproject's requirements agree with environment.txt's pins."""

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
import tomllib
from packaging.requirements import Requirement

from imitlab.paths import REPO_ROOT


def pins() -> dict:
    out = {}
    for line in (REPO_ROOT / "environment.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"environment.txt: {line!r} is not an exact pin"
            out[name.lower()] = version
    return out


def test_pyproject_requirements_are_pinned_in_environment_txt():
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    p = pins()
    groups = {"runtime": project["dependencies"], **project["optional-dependencies"]}
    assert set(groups) == {"runtime", "lab", "test", "teach"}
    for group, reqs in groups.items():
        for text in reqs:
            r = Requirement(text)
            assert r.name.lower() in p, f"{group} requirement {r.name} is not pinned in environment.txt"
            assert r.specifier.contains(p[r.name.lower()]), f"{r.name}=={p[r.name.lower()]} is outside {text!r}"
    runtime = {Requirement(t).name.lower() for t in project["dependencies"]}
    assert not runtime & {"pytest", "playwright", "ruff", "jupyterlab", "nbval", "nbgrader", "voila"}, \
        "tools are not runtime needs"


@pytest.mark.slow
def test_wheel_installs_and_imitates_outside_the_checkout(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("IMITLAB_", "PYTHON", "VIRTUAL_ENV"))}
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(REPO_ROOT)],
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
