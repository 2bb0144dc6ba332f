"""The seven instructed motions: present, long enough, performed upright, regenerated bit for bit."""

import filecmp

import pytest

from imitlab import JOINT_NAMES
from imitlab.gymnastics import EXERCISES, driving_joints, load_gymnastics, make_all
from imitlab.paths import data_dir
from imitlab.sim import physics_check

README = data_dir() / "README.md"


@pytest.fixture(scope="module")
def M():
    return load_gymnastics()


def test_seven_files_load(M):
    assert sorted(M) == list("ABCDEFG")
    for s, m in M.items():
        assert m.duration >= 4.0, s
        assert m.joint_names == JOINT_NAMES
        assert m.rate_hz == pytest.approx(50.0)


def test_driving_joints_listed_in_readme_move(M):
    text = README.read_text(encoding="utf-8")
    for s, m in M.items():
        dj = driving_joints(s)
        assert dj, s
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {s} |"))
        for j in dj:
            assert j in line, (s, j)
            assert m.column(j).max() - m.column(j).min() >= 8.0, (s, j)


@pytest.mark.parametrize("s", list("ABCDEFG"))
def test_performed_upright_in_physics(M, s):
    res = physics_check(M[s])
    assert res.torso_height.min() > 0.15
    assert res.tilt_deg.max() < 30.0
    assert res.upright


def test_regenerating_gives_identical_bytes(tmp_path):
    make_all(tmp_path)
    for s in EXERCISES:
        assert filecmp.cmp(tmp_path / f"{s}.csv", data_dir() / "radio_gymnastics" / f"{s}.csv", shallow=False), s
