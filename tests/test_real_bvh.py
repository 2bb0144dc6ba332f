"""Real BVH files written by other tools (tests/data/SOURCES.md): each imports, and the robot follows
the person within the bounds of imitlab.following, or the file is refused with one line."""

import json
from pathlib import Path

import pytest

from imitlab.cli import main

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("name,gait,dropped", [("cmu_01_01_hops", "jumps or runs", 1), ("pymo_walk", "steps", 0),
                                               ("mocapbank", "stands", 0)])
def test_real_files_import_and_the_robot_follows(tmp_path, capsys, name, gait, dropped):
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(DATA / f"{name}.bvh"), "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["frame"]["up"] == "+y" and rep["calibration_frames"] == dropped
    v = rep["following"]
    assert v["follows"] and max(v["error_share"].values()) < 1.0, v
    g = rep["balance"]["gait"]
    assert g["person"] == gait, g
    if gait == "steps":  # a walk: flight at most 5%, and the report says the robot walks in place or steps
        assert g["flight_share"] <= 0.05 and g["robot"] in ("steps", "in place")
        assert g["robot"] == "steps" or any("walks in place" in n for n in rep["balance"]["limits"])
    assert out.is_file()


def test_the_mocapbank_chest_is_chest2():
    from imitlab.io.mocap import read_bvh

    clip = read_bvh(DATA / "mocapbank.bvh")
    assert clip.skeleton_map == "common" and clip.roles["chest"] == "Chest2"
