"""Motion capture from any exporter: the same person written in each convention gives the same joint
angles, and the person's frame, calibration frames, contacts, map checks and the following verdict
behave as docs/mocap.md says.  Every file here is written by the test (tests/test_mocap.write_bvh)."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imitlab.bodyframe import person_frame
from imitlab.calibration import calibration_frames
from imitlab.cli import main
from imitlab.io.mocap import MocapFormatError, read_bvh
from imitlab.retarget import CMU_TO_ROBOT, retarget
from imitlab.rotations import axis_rotation
from tests.test_mocap import synth_motion, synth_skeleton, write_bvh

RATE = 120.0
#: Blender's BVH export: z up, the person facing −y (x stays the person's left): (x, y, z) → (x, −z, y).
BLENDER = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])


def _rotated(sk, L, root, C, *, offsets=True):
    """The same person in axes C (a rotation): the skeleton's offsets and every local rotation turned
    (L → C L Cᵀ), or with ``offsets=False`` only the root (a world rotation on a y-up skeleton)."""
    sk2 = dict(sk)
    L2 = L.copy()
    if offsets:
        sk2["offsets"] = sk["offsets"] @ C.T
        sk2["end_sites"] = {i: C @ e for i, e in sk["end_sites"].items()}
        L2 = np.einsum("ij,tbjk,lk->tbil", C, L, C)
    else:
        L2[:, 0] = C @ L[:, 0]
    return sk2, L2, root @ C.T


def _write(path, sk, L, root, **kw):
    return write_bvh(path, sk, L, root, RATE, digits=10, **kw)


@pytest.fixture(scope="module")
def person():
    return synth_skeleton(), *synth_motion(seconds=3.0)


def _angles(path, **kw):
    return retarget(read_bvh(path, **kw)).q


def test_every_convention_gives_the_y_up_angles(tmp_path, person):
    sk, L, root = person
    ref = _angles(_write(tmp_path / "y.bvh", sk, L, root))
    turn = axis_rotation("y", np.radians(90.0))  # the person facing +x instead of +z (y up)
    cases = {
        "blender_z_up": _rotated(sk, L, root, BLENDER),
        "y_up_facing_x": _rotated(sk, L, root, turn),
        "root_world_rotation": _rotated(sk, L, root, BLENDER, offsets=False),
        "x_up": _rotated(sk, L, root, axis_rotation("z", np.radians(-90.0))),
    }
    for name, (sk2, L2, root2) in cases.items():
        clip = read_bvh(_write(tmp_path / f"{name}.bvh", sk2, L2, root2))
        fr = person_frame(clip)
        q = retarget(clip, frame=fr).q
        assert np.abs(q - ref).max() < 1e-6, (name, float(np.abs(q - ref).max()), fr.to_dict())
    fr = person_frame(read_bvh(tmp_path / "blender_z_up.bvh"))
    assert (fr.up, fr.forward) == ("+z", "-y") and np.array_equal(fr.world, fr.rest)
    fr = person_frame(read_bvh(tmp_path / "root_world_rotation.bvh"))
    assert fr.up == "+z" and np.allclose(fr.rest, CMU_TO_ROBOT, rtol=0, atol=1e-12)  # the skeleton y-up, the world z-up


def test_units_give_the_same_angles(tmp_path, person):
    sk, L, root = person
    ref = _angles(_write(tmp_path / "y.bvh", sk, L, root))
    for scale in (2.54, 1 / 2.54, 100.0):  # inches → cm, cm → inches, metres → cm
        sk2 = {**sk, "offsets": sk["offsets"] * scale, "end_sites": {i: e * scale for i, e in sk["end_sites"].items()}}
        q = _angles(_write(tmp_path / f"s{scale:g}.bvh", sk2, L, root * scale))
        assert np.abs(q - ref).max() < 1e-6, scale


def test_a_t_pose_first_frame_is_dropped_and_reported(tmp_path, person, capsys):
    sk, L, root = person
    tpose = np.concatenate([np.tile(np.eye(3), (1, L.shape[1], 1, 1)), L])
    p = _write(tmp_path / "t.bvh", sk, tpose, np.vstack([root[:1], root]))
    clip = read_bvh(p)
    assert calibration_frames(clip, person_frame(clip)) == 1
    q = retarget(clip.frames(1)).q
    ref = _angles(_write(tmp_path / "y.bvh", sk, L, root))
    assert np.abs(q - ref).max() < 1e-6
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(p), "--out", str(out), "--no-balance", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["calibration_frames"] == 1 and rep["frame"]["up"] == "+y"
    assert max(rep["max_speed_deg_s"].values()) < 1000  # no snap from the T-pose (thousands of deg/s before)
    # a motion that starts in the T-pose and moves on smoothly keeps its frames
    w = np.linspace(0, 1, 60)[:, None, None, None]
    smooth = np.concatenate([np.tile(np.eye(3), (1, L.shape[1], 1, 1)), L])
    clip = read_bvh(_write(tmp_path / "s.bvh", sk, smooth[:1].repeat(2, 0) * (1 - w[:2]) + w[:2] * smooth[:1],
                           np.vstack([root[:1], root[:1]])))
    assert calibration_frames(clip, person_frame(clip)) == 0  # all frames in the pose: nothing dropped


def test_the_axes_options_and_their_errors(tmp_path, person, capsys):
    sk, L, root = person
    sk2, L2, root2 = _rotated(sk, L, root, BLENDER)
    p = _write(tmp_path / "z.bvh", sk2, L2, root2)
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(p), "--out", str(out), "--no-balance", "--json", "--up", "z",
                 "--forward", "-y"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["frame"]["up_from"] == "--up" and rep["frame"]["forward_from"] == "--forward"
    for opt, val, msg in (("--up", "-z", "--up must be x, y or z"), ("--up", "w", "--up must be"),
                          ("--forward", "q", "--forward must be an axis with a sign")):
        assert main(["import-mocap", str(p), "--out", str(out), opt, val]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and msg in err, err
    # the wrong vertical: the person is not upright along x
    assert main(["import-mocap", str(p), "--out", str(out), "--up", "x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "upright" in err and "0% of the frames along +x (--up)" in err, err


@pytest.mark.parametrize("axis,deg", [("x", -90.0), ("x", 180.0), ("z", 90.0)])
def test_a_person_lying_or_upside_down_is_refused(tmp_path, person, capsys, axis, deg):
    """A root rotation lays the person down (head along −z, or along +x on their side) or turns them
    upside down: no positive axis has the head above the feet, so one line and exit 2."""
    sk, L, root = person
    sk2, L2, root2 = _rotated(sk, L, root, axis_rotation(axis, np.radians(deg)), offsets=False)
    p = _write(tmp_path / "lying.bvh", sk2, L2, root2)
    assert main(["import-mocap", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "0% of the frames" in err and "lying, upside down" in err, err


def test_the_body_along_plus_z_reads_as_standing_in_a_z_up_world(tmp_path, person, capsys):
    """The same file is a person lying in a y-up world or standing in a z-up one; the data cannot say,
    and imitlab takes the standing reading (the rest pose's vertical first, then the axis the person
    stands along); --up y refuses it."""
    sk, L, root = person
    sk2, L2, root2 = _rotated(sk, L, root, axis_rotation("x", np.radians(90.0)), offsets=False)
    p = _write(tmp_path / "z.bvh", sk2, L2, root2)
    assert person_frame(read_bvh(p)).up == "+z"
    assert main(["import-mocap", str(p), "--out", str(tmp_path / "o.csv"), "--up", "y"]) == 2
    assert "0% of the frames along +y (--up)" in capsys.readouterr().err


def _walk(seconds=4.0, rate=RATE, period=1.2):
    """A walk in place on the synthetic skeleton: each leg swings forward, its knee bends and its foot
    lifts while the other stands; double support at each change (no flight)."""
    sk = synth_skeleton()
    names = sk["names"]
    T = int(round(seconds * rate))
    t = np.arange(T) / rate
    L = np.tile(np.eye(3), (T, len(names), 1, 1))
    for s, sg in (("Left", 1.0), ("Right", -1.0)):
        L[:, names.index(f"{s}Arm")] = axis_rotation("z", sg * np.radians(-75))
        ph = 2 * np.pi * t / period + (0.0 if s == "Left" else np.pi)
        swing = np.clip(np.sin(ph), 0.0, None) ** 2  # the swing half; the stance half is 0
        L[:, names.index(f"{s}UpLeg")] = axis_rotation("x", -np.radians(35 * swing))
        L[:, names.index(f"{s}Leg")] = axis_rotation("x", np.radians(60 * swing))
    root = np.column_stack([np.zeros(T), np.full(T, 15.0), np.zeros(T)])
    return sk, L, root


def test_a_walk_is_a_walk_and_the_report_says_what_the_robot_does(tmp_path, capsys):
    sk, L, root = _walk()
    sk2, L2, root2 = _rotated(sk, L, root, BLENDER)  # written z-up, as Blender would
    p = _write(tmp_path / "walk.bvh", sk2, L2, root2)
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(p), "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    g = rep["balance"]["gait"]
    assert g["person"] == "steps" and g["flight_share"] <= 0.05, g
    assert g["robot"] in ("steps", "in place")
    step = rep["balance"]["instructed"]["step"]
    if g["robot"] == "steps":
        assert step["lifts"]["l"] > 0 and step["lifts"]["r"] > 0
        assert {s for s, _ in step["lift_frames"]} == {"l", "r"}
    else:
        assert any("walks in place" in n for n in rep["balance"]["limits"])
    assert rep["following"]["follows"], rep["following"]


# -- maps checked against the skeleton -----------------------------------------------------------------
def _map(tmp_path, change):
    from pathlib import Path

    import imitlab.io.mocap as mocap

    bones = dict(json.loads((Path(mocap.__file__).parent / "skeleton-maps" / "cmu_bvh.json").read_text())["bones"])
    bones = change(bones)
    p = tmp_path / "m.json"
    p.write_text(json.dumps({"name": "mine", "bones": bones}))
    return p


@pytest.mark.parametrize("change,msg", [
    (lambda b: {**b, "LeftForeArm": "l_upper_arm", "LeftArm": "l_forearm"}, "does not hang from"),
    (lambda b: {**{k: v for k, v in b.items() if v != "l_forearm"}, "LeftHand": "l_forearm"}, "too short for a limb"),
    (lambda b: {**{k: v for k, v in b.items() if v != "l_shank"}, "LeftUpLeg": "l_shank", "LeftUpLeg ": "l_thigh"},
     "the same name"),
    (lambda b: {k: ({"l": "r", "r": "l"}[v[0]] + v[1:] if v[1:2] == "_" else v) for k, v in b.items()},
     "left and right are swapped"),
])
def test_inconsistent_maps_are_refused_with_one_line(tmp_path, person, capsys, change, msg):
    sk, L, root = person
    p = _write(tmp_path / "s.bvh", sk, L, root)
    m = _map(tmp_path, change)
    assert main(["import-mocap", str(p), "--skeleton-map", str(m), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and msg in err, err


def test_two_roles_on_one_bone_a_finger_a_duplicate_joint(tmp_path, person, capsys):
    sk, L, root = person
    p = _write(tmp_path / "s.bvh", sk, L, root)
    # one bone, two roles: a user's map may list a bone once only, so the same bone under two spellings
    m = _map(tmp_path, lambda b: {**b, "Left_ForeArm": "l_upper_arm"})
    assert main(["import-mocap", str(p), "--skeleton-map", str(m), "--out", str(tmp_path / "o.csv")]) == 2
    assert "the same name" in capsys.readouterr().err
    names = {"LeftHand": "LeftHandIndex1"}
    p2 = _write(tmp_path / "f.bvh", sk, L, root, names=names)
    m = _map(tmp_path, lambda b: {**{k: v for k, v in b.items() if v != "l_forearm"}, "LeftHandIndex1": "l_forearm"})
    assert main(["import-mocap", str(p2), "--skeleton-map", str(m), "--out", str(tmp_path / "o.csv")]) == 2
    assert "is a finger" in capsys.readouterr().err
    text = p.read_text().replace("JOINT RightArm", "JOINT LeftArm")
    (tmp_path / "d.bvh").write_text(text)
    with pytest.raises(MocapFormatError, match=r"d\.bvh, line \d+: joint 'LeftArm' is defined twice"):
        read_bvh(tmp_path / "d.bvh")
    text = p.read_text().replace("CHANNELS 3 Zrotation Yrotation Xrotation",
                                 "CHANNELS 3 Zrotation Zrotation Xrotation", 1)
    (tmp_path / "c.bvh").write_text(text)
    with pytest.raises(MocapFormatError, match="rotation channels x, z, z"):
        read_bvh(tmp_path / "c.bvh")


def test_json_maps_are_limited_and_duplicate_keys_refused(tmp_path, person, capsys):
    sk, L, root = person
    p = _write(tmp_path / "s.bvh", sk, L, root)
    m = tmp_path / "deep.json"
    m.write_text('{"bones": ' + "[" * 100000 + "]" * 100000 + "}")
    assert main(["import-mocap", str(p), "--skeleton-map", str(m), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nested deeper" in err
    m.write_text('{"bones": {"Hips": "pelvis", "Hips": "chest"}}')
    assert main(["import-mocap", str(p), "--skeleton-map", str(m), "--out", str(tmp_path / "o.csv")]) == 2
    assert "appears twice" in capsys.readouterr().err


def test_hints_stay_on_the_role_s_side_and_name_no_finger(tmp_path, person, capsys):
    sk, L, root = person
    names = {"LeftUpLeg": "LeftThighBone", "LeftForeArm": "LeftLowArm", "LeftHand": "LeftHandRing3"}
    p = _write(tmp_path / "odd.bvh", sk, L, root, names=names)
    assert main(["import-mocap", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    hints = err.split("closest bones: ", 1)[1].split("; pass", 1)[0]
    for h in hints.split("; "):
        role, _, near = h.partition(" ~ ")
        assert "Ring" not in near and "Right" not in near, h
    assert "l_forearm ~ LeftLowArm" in hints, hints


def test_the_common_map_chest_is_where_the_collarbones_hang(tmp_path, person):
    """Hips/Chest/Chest2/LeftCollar naming (MocapBank): the chest is Chest2, as CMU's Spine1."""
    sk, L, root = person
    names = {"Spine": "Chest", "Spine1": "Chest2", "LeftShoulder": "LeftCollar", "RightShoulder": "RightCollar",
             "LeftArm": "LeftShoulder", "RightArm": "RightShoulder", "LeftForeArm": "LeftElbow",
             "RightForeArm": "RightElbow", "LeftHand": "LeftWrist", "RightHand": "RightWrist",
             "LeftUpLeg": "LeftHip", "RightUpLeg": "RightHip", "LeftLeg": "LeftKnee", "RightLeg": "RightKnee",
             "LeftFoot": "LeftAnkle", "RightFoot": "RightAnkle"}
    clip = read_bvh(_write(tmp_path / "c.bvh", sk, L, root, names=names))
    assert clip.skeleton_map == "common" and clip.roles["chest"] == "Chest2"
    ref = _angles(_write(tmp_path / "y.bvh", sk, L, root))
    assert np.abs(retarget(clip).q - ref).max() < 1e-6


def test_poor_following_is_refused_with_the_worst_end_effector(tmp_path, person, capsys):
    """A capture world tilted by 40° (the person leans 40° all along, upright in 77% of the frames along
    +y): the robot cannot lean with them, its feet and torso are off; refused with one line naming the
    worst end-effector, kept with --accept-poor-following (the verdict in the JSON)."""
    sk, L, root = person
    sk2, L2, root2 = _rotated(sk, L, root, axis_rotation("x", np.radians(40.0)), offsets=False)
    p = _write(tmp_path / "lean.bvh", sk2, L2, root2)
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not follow the person" in err, err
    assert "mm off on average (bound 59 mm)" in err and "--accept-poor-following" in err and not out.exists()
    assert main(["import-mocap", str(p), "--out", str(out), "--accept-poor-following", "--json"]) == 0
    v = json.loads(capsys.readouterr().out)["following"]
    assert v["follows"] is False and v["worst"] in v["failed"] and v["bounds"]["hand_mm"] == 129.3
    ref = tmp_path / "y.bvh"
    assert main(["import-mocap", str(_write(ref, sk, L, root)), "--out", str(out), "--json"]) == 0
    v = json.loads(capsys.readouterr().out)["following"]
    assert v["follows"] and not v["failed"] and max(v["error_share"].values()) < 1.0


def test_rotation_helper_matches_scipy():
    a = np.radians(37.0)
    assert np.allclose(axis_rotation("z", a), Rotation.from_euler("z", a).as_matrix())
