"""The KHR-2HV MuJoCo model against shared/khr2hv/FACTS.md."""

import os
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from imitlab import JOINT_LIMITS_DEG, JOINT_NAMES
from imitlab.joints import EXPECTED_JOINTS, ModelError, parse_joints
from imitlab.robot import (
    forward_kinematics,
    from_mujoco,
    load_model,
    model_joint_names,
    pose_vector,
    robot_path,
    scene_path,
    to_mujoco,
)

FACTS_ENVELOPE = {
    "neck_yaw": (-63.3, 63.3), "l_shoulder_pitch": (0.0, 185.6), "r_shoulder_pitch": (-185.6, 0.0),
    "l_shoulder_roll": (0.0, 183.5), "r_shoulder_roll": (-183.5, 0.0), "l_elbow": (-119.5, 91.8),
    "r_elbow": (-91.8, 119.5), "l_hip_roll": (-91.8, 14.1), "r_hip_roll": (-14.1, 91.8),
    "l_hip_pitch": (-107.6, 91.8), "r_hip_pitch": (-91.8, 107.6), "l_knee": (-126.6, 49.2),
    "r_knee": (-49.2, 126.6), "l_ankle_pitch": (-75.6, 94.9), "r_ankle_pitch": (-94.9, 75.6),
    "l_ankle_roll": (-21.1, 28.1), "r_ankle_roll": (-28.1, 21.1),
}


@pytest.fixture(scope="module")
def model():
    return load_model()


def test_compiles_without_warnings():
    # MuJoCo prints compiler and runtime warnings on stderr; run in a fresh process to see them all.
    code = textwrap.dedent(f"""
        import mujoco
        m = mujoco.MjModel.from_xml_path({str(scene_path())!r})
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        for _ in range(500):
            mujoco.mj_step(m, d)
        print(sum(w.number for w in d.warning))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "0"
    assert "warning" not in out.stderr.lower()


def test_seventeen_hinges_in_order(model):
    assert model_joint_names(model) == EXPECTED_JOINTS == JOINT_NAMES
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 17
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE


def test_actuators_in_joint_order_and_servo_like(model):
    assert model.nu == 17
    act_joints = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.actuator_trnid[i, 0])
                  for i in range(model.nu)]
    assert tuple(act_joints) == JOINT_NAMES
    np.testing.assert_allclose(model.actuator_forcerange, np.tile([-2.0, 2.0], (17, 1)))
    assert np.all(model.actuator_forcelimited)
    vmax = model.numeric("servo_max_velocity").data[0]
    assert vmax == pytest.approx(7.48)
    # position servos: ctrlrange is the joint range
    for i, name in enumerate(JOINT_NAMES):
        np.testing.assert_allclose(np.rad2deg(model.actuator_ctrlrange[i]), JOINT_LIMITS_DEG[name], atol=1e-3)


def test_sensors_are_joint_positions_in_order(model):
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i) for i in range(17)]
    assert names == [f"{n}_pos" for n in JOINT_NAMES]


def test_total_mass(model):
    assert float(np.sum(model.body_mass)) == pytest.approx(1.624, rel=0.03)


def _zero_pose_geom_extent(model, group=3):
    d = mujoco.MjData(model)
    d.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, d)
    zs = []
    for gid in range(model.ngeom):
        if model.geom_bodyid[gid] == 0 or model.geom_group[gid] != group:
            continue
        half = model.geom_size[gid]
        R = d.geom_xmat[gid].reshape(3, 3)
        ext = np.abs(R) @ half
        zs += [d.geom_xpos[gid][2] - ext[2], d.geom_xpos[gid][2] + ext[2]]
    return min(zs), max(zs)


def test_height_and_sole_at_zero_pose(model):
    lo, hi = _zero_pose_geom_extent(model)
    assert hi - lo == pytest.approx(0.347, abs=0.005)
    assert -lo == pytest.approx(0.209, abs=0.003)


def test_joint_ranges_cover_facts_envelope_with_small_margin():
    for name, (lo, hi) in FACTS_ENVELOPE.items():
        mlo, mhi = JOINT_LIMITS_DEG[name]
        assert mlo < lo and mhi > hi, name
        assert lo - mlo <= 10 and mhi - hi <= 10, name


def test_home_keyframe_stands_for_5_seconds(model):
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    assert d.qpos[2] == pytest.approx(0.209, abs=0.003)
    z0 = d.qpos[2]
    tilts, heights = [], []
    while d.time < 5.0:
        mujoco.mj_step(model, d)
        up = d.xmat[1].reshape(3, 3)[:, 2]
        tilts.append(np.degrees(np.arccos(np.clip(up[2], -1, 1))))
        heights.append(d.qpos[2])
    assert abs(heights[-1] - z0) < 0.005
    assert max(np.abs(np.array(heights) - z0)) < 0.005
    assert max(tilts) < 2.0


@pytest.mark.parametrize("pose, frame, expected", [
    ({}, "l_hand_tip", (0.0, 0.0823, 0.08 - 0.0593 - 0.07)),
    ({"l_shoulder_pitch": 180}, "l_hand_tip", (0.0, 0.0823, 0.08 + 0.0593 + 0.07)),
    ({"r_shoulder_pitch": -180}, "r_hand_tip", (0.0, -0.0823, 0.08 + 0.0593 + 0.07)),
    ({"l_shoulder_pitch": 90}, "l_hand_tip", (0.0593 + 0.07, 0.0823, 0.08)),
    ({"l_shoulder_roll": 90}, "l_hand_tip", (0.0, 0.0823 + 0.0593 + 0.07, 0.08)),
    ({}, "l_sole", (0.0128, 0.033, -0.2089)),
    # hip flexed 90 deg: the thigh points forward, shank and foot hang from the knee
    ({"l_hip_pitch": 90}, "l_shank", (0.0064 + 0.059, 0.023, 0.014 - 0.045)),
    # knee flexed 90 deg (negative on the left): the shank points backward
    ({"l_knee": -90}, "l_ankle", (0.0064 - 0.0583, 0.023, 0.014 - 0.045 - 0.059)),
    ({"r_knee": 90}, "r_ankle", (0.0064 - 0.0583, -0.023, 0.014 - 0.045 - 0.059)),
])
def test_forward_kinematics_matches_chain_lengths(pose, frame, expected):
    fk = forward_kinematics(pose_vector(pose))
    np.testing.assert_allclose(fk[frame][0], expected, atol=1e-4)


def test_forward_kinematics_whole_trajectory_shape():
    q = np.zeros((25, 17))
    q[:, JOINT_NAMES.index("neck_yaw")] = np.linspace(-60, 60, 25)
    fk = forward_kinematics(q)
    assert fk.pos.shape == (25, len(fk.body_names), 3)
    assert fk.rot.shape == (25, len(fk.body_names), 3, 3)
    # the head turns, so the eyes-forward head COM direction changes but its origin does not
    assert np.ptp(fk["head"][:, 0]) < 1e-12


def test_degree_radian_boundary_round_trip():
    q = np.linspace(-180, 180, 17)
    np.testing.assert_allclose(from_mujoco(to_mujoco(q)), q)
    assert to_mujoco(180.0) == pytest.approx(np.pi)


def test_forward_kinematics_rejects_bad_input():
    with pytest.raises(ValueError, match="17 columns"):
        forward_kinematics(np.zeros((3, 16)))
    with pytest.raises(ValueError, match="NaN"):
        forward_kinematics(np.full(17, np.nan))
    with pytest.raises(KeyError, match="unknown joint 'l_wrist'"):
        pose_vector({"l_wrist": 3})


def test_missing_model_file_names_the_file(tmp_path):
    missing = tmp_path / "nope.xml"
    with pytest.raises(ModelError, match="nope.xml.*not found"):
        load_model(missing)
    with pytest.raises(ModelError, match="nope.xml.*not found"):
        parse_joints(missing)


def test_malformed_model_file_names_the_file(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelError, match="broken.xml"):
        load_model(bad)
    with pytest.raises(ModelError, match="broken.xml.*malformed"):
        parse_joints(bad)


def test_model_with_other_joints_names_the_difference(tmp_path):
    text = robot_path().read_text().replace('name="l_elbow"', 'name="l_wrist"')
    text = text.replace('joint="l_elbow"', 'joint="l_wrist"')
    odd = tmp_path / "odd.xml"
    odd.write_text(text)
    with pytest.raises(ModelError, match=r"odd.xml.*missing \['l_elbow'\].*unexpected \['l_wrist'\]"):
        load_model(odd)


def test_model_loads_from_any_working_directory(tmp_path):
    code = "import imitlab.robot as r; print(r.load_model().nu)"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         env={**os.environ}, check=True)
    assert out.stdout.strip() == "17"
