"""Retargeting onto the KHR-2HV: signs on hand-made poses, periods, and every CMU exercise segment."""

import numpy as np
import pytest

from imitlab import JOINT_LIMITS_DEG, JOINT_NAMES
from imitlab.io.mocap import MocapClip
from imitlab.joints import SERVO_MAX_SPEED_DEG_S
from imitlab.retarget import RetargetError, find_period, retarget, rhythmic_motion, whittaker

# A stick person in CMU axes (x = their left, y up, z forward), T-pose at rest like CMU's ASF.
BONES = ("root", "thorax", "head", "lhumerus", "lradius", "rhumerus", "rradius",
         "lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot")
PARENTS = (-1, 0, 1, 1, 3, 1, 5, 0, 7, 8, 0, 10, 11)
REST = {"root": (0, 1, 0), "thorax": (0, 1, 0), "head": (0, 1, 0), "lhumerus": (1, 0, 0), "lradius": (1, 0, 0),
        "rhumerus": (-1, 0, 0), "rradius": (-1, 0, 0), "lfemur": (0, -1, 0), "ltibia": (0, -1, 0),
        "lfoot": (0, 0, 1), "rfemur": (0, -1, 0), "rtibia": (0, -1, 0), "rfoot": (0, 0, 1)}
ROLES = {"pelvis": "root", "chest": "thorax", "head": "head"}
for s in "lr":
    ROLES.update({f"{s}_upper_arm": f"{s}humerus", f"{s}_forearm": f"{s}radius", f"{s}_thigh": f"{s}femur",
                  f"{s}_shank": f"{s}tibia", f"{s}_foot": f"{s}foot"})
# robot axes -> CMU axes
R2C = np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]])


def _align(a, b):
    """Smallest rotation taking unit a to unit b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v, c = np.cross(a, b), float(a @ b)
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return np.eye(3)
        p = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
        p /= np.linalg.norm(p)
        return 2 * np.outer(p, p) - np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def stick_clip(pose_fn, T=240, rate=120.0):
    """A MocapClip whose bones point, frame by frame, where ``pose_fn(t)`` says (robot axes)."""
    B = len(BONES)
    R = np.tile(np.eye(3), (T, B, 1, 1))
    for k in range(T):
        want = pose_fn(k / rate)
        for b, name in enumerate(BONES):
            if name in want:
                R[k, b] = _align(REST[name], R2C @ np.asarray(want[name], float))
    local = R.copy()
    for b, p in enumerate(PARENTS):
        if p >= 0:
            local[:, b] = np.swapaxes(R[:, p], 1, 2) @ R[:, b]
    dirs = np.array([REST[n] for n in BONES], float)
    lens = np.ones(B)
    from imitlab.io.mocap import forward_kinematics

    _, starts, ends = forward_kinematics(local, PARENTS, dirs, lens, np.zeros((T, 3)))
    return MocapClip("stick", "<stick>", rate, BONES, PARENTS, dirs, lens, local, R, starts, ends, None, dict(ROLES))


DOWN = (0, 0, -1)


def pose(**kw):
    base = {n: DOWN for n in ("lhumerus", "lradius", "rhumerus", "rradius", "lfemur", "ltibia", "rfemur", "rtibia")}
    base.update(kw)
    return base


def at(clip_pose, joint):
    r = retarget(stick_clip(lambda t: clip_pose, T=48))
    return float(np.median(r.q_raw[:, JOINT_NAMES.index(joint)]))


def test_zero_pose_is_zero():
    r = retarget(stick_clip(lambda t: pose()))
    assert np.abs(r.q_raw).max() < 1e-6


def test_signs_follow_the_joint_conventions():
    s45 = np.sqrt(0.5)
    # left arm sideways: l_shoulder_roll +90; right arm sideways: r_shoulder_roll -90
    assert at(pose(lhumerus=(0, 1, 0), lradius=(0, 1, 0)), "l_shoulder_roll") == pytest.approx(90, abs=0.5)
    assert at(pose(rhumerus=(0, -1, 0), rradius=(0, -1, 0)), "r_shoulder_roll") == pytest.approx(-90, abs=0.5)
    # arms forward: l_shoulder_pitch +90, r_shoulder_pitch -90
    assert at(pose(lhumerus=(1, 0, 0), lradius=(1, 0, 0)), "l_shoulder_pitch") == pytest.approx(90, abs=0.5)
    assert at(pose(rhumerus=(1, 0, 0), rradius=(1, 0, 0)), "r_shoulder_pitch") == pytest.approx(-90, abs=0.5)
    # thigh forward 45 deg, shank straight down: hip flexion 45 (l +, r -), knee flexion 45 (l -, r +)
    leg = {"lfemur": (s45, 0, -s45), "ltibia": DOWN, "rfemur": (s45, 0, -s45), "rtibia": DOWN}
    assert at(pose(**leg), "l_hip_pitch") == pytest.approx(45, abs=0.5)
    assert at(pose(**leg), "r_hip_pitch") == pytest.approx(-45, abs=0.5)
    assert at(pose(**leg), "l_knee") == pytest.approx(-45, abs=0.5)
    assert at(pose(**leg), "r_knee") == pytest.approx(45, abs=0.5)
    # legs apart 20 deg: abduction is l_hip_roll - and r_hip_roll + (FACTS: + = toward -y)
    s, c = np.sin(np.radians(20)), np.cos(np.radians(20))
    apart = {"lfemur": (0, s, -c), "ltibia": (0, s, -c), "rfemur": (0, -s, -c), "rtibia": (0, -s, -c)}
    assert at(pose(**apart), "l_hip_roll") == pytest.approx(-20, abs=0.5)
    assert at(pose(**apart), "r_hip_roll") == pytest.approx(20, abs=0.5)


def test_arm_overhead_through_the_side_stays_on_the_roll():
    """A jumping-jack arm, a little forward of the frontal plane: the roll does the work, no pitch swing."""
    fwd = np.radians(10)

    def jj(t):
        a = np.radians(90 - 85 * np.cos(2 * np.pi * t / 1.1))  # 5 .. 175 deg from hanging
        u = (np.sin(fwd) * np.sin(a), np.cos(fwd) * np.sin(a), -np.cos(a))
        return pose(lhumerus=u, lradius=u)

    r = retarget(stick_clip(jj, T=int(2.2 * 120)))
    roll, pitch = r.q[:, JOINT_NAMES.index("l_shoulder_roll")], r.q[:, JOINT_NAMES.index("l_shoulder_pitch")]
    assert np.ptp(roll) > 150 and np.ptp(pitch) < 30
    assert r.report["max_jump_deg"] < 20


def test_whittaker_interpolates_where_weights_vanish():
    x = np.linspace(0, 1, 101)
    y = 3 * x + 1
    y_noisy = y.copy()
    y_noisy[40:60] = 50.0
    w = np.ones(101)
    w[40:60] = 0.0
    assert np.allclose(whittaker(y_noisy, w, 10.0), y, atol=1e-6)


def test_find_period_and_rhythmic_cut():
    P = 1.1
    rate = 120.0

    def arm(t):
        a = np.radians(60 + 40 * np.sin(2 * np.pi * t / P))
        u = (0.0, np.sin(a), -np.cos(a))
        return pose(lhumerus=u, lradius=u)

    r = retarget(stick_clip(arm, T=int(4.0 * rate)))
    p, strength = find_period(r.q_fine, rate)
    assert p == pytest.approx(P, rel=0.01) and strength > 0.9
    m, info = rhythmic_motion(r, 0.0, 3.99)
    assert info["cycles"] == 3 and info["period_s"] == pytest.approx(P, rel=0.01)
    q = m.column("l_shoulder_roll")
    assert abs(q[0] - q[-1]) < 5 and m.rate_hz == pytest.approx(50.0)
    # it starts at the extreme nearest the zero pose: the arm at its lowest
    assert q[0] == pytest.approx(q.min(), abs=3)
    with pytest.raises(RetargetError, match="lasts only 1.8 s, shorter than the 2.0 s"):
        rhythmic_motion(r, 0.0, 1.8)


# -- the CMU trials ----------------------------------------------------------------------------
KNOWN = {"JumpJack": (1.1 * 0.9, 1.1 * 1.1), "Jog": (0.7 * 0.9, 0.7 * 1.1),
         "KneeRaise": (2.0 * 0.9, 3.0 * 1.1), "Squat": (2.0 * 0.9, 3.0 * 1.1)}


@pytest.fixture(scope="module")
def cmu(shared):
    from imitlab.human import load_exercises

    return load_exercises(shared / "mocap" / "cmu")


@pytest.mark.shared
def test_every_long_segment_imports(cmu):
    motions, infos, skipped, _ = cmu
    # 13_30's jumping jacks (1.8 s) are the only segment too short
    assert list(skipped) == ["JumpJack_13_30"]
    assert "lasts only 1.8 s" in skipped["JumpJack_13_30"] and "2.0 s" in skipped["JumpJack_13_30"]
    expected = {f"{e}_{t}" for e, t in [("JumpJack", "13_29"), ("KneeRaise", "13_29"), ("Squat", "13_29"),
                                         ("KneeRaise", "13_30"), ("Squat", "13_30"), ("Jog", "13_30"),
                                         ("JumpJack", "14_14"), ("Jog", "14_14"), ("Squat", "14_14"),
                                         ("KneeRaise", "14_14")]}
    assert set(motions) == expected
    for name, m in motions.items():
        lo = np.array([JOINT_LIMITS_DEG[j][0] for j in JOINT_NAMES])
        hi = np.array([JOINT_LIMITS_DEG[j][1] for j in JOINT_NAMES])
        assert np.all(m.q >= lo - 1e-9) and np.all(m.q <= hi + 1e-9), name
        assert m.rate_hz == pytest.approx(50.0) and m.duration + 1 / 50 >= 2.0, name
        loop = np.vstack([m.q, m.q[:1]])  # the motion repeats: the seam counts too
        assert np.abs(np.diff(loop, axis=0)).max() <= 20.0, name
        lo_p, hi_p = KNOWN[infos[name]["exercise"]]
        assert lo_p <= infos[name]["period_s"] <= hi_p, (name, infos[name]["period_s"])


@pytest.mark.shared
def test_knees_and_elbows_equal_the_humans_where_not_clipped(cmu):
    *_, rets = cmu
    for tr, r in rets.items():
        for j in ("l_knee", "r_knee", "l_elbow", "r_elbow"):
            k = JOINT_NAMES.index(j)
            lo, hi = JOINT_LIMITS_DEG[j]
            free = (r.q_raw[:, k] > lo) & (r.q_raw[:, k] < hi)
            assert free.mean() > 0.3
            dev = np.abs(np.abs(r.q[free, k]) - r.human[j][free])
            assert dev.max() < 2.0, (tr, j, float(dev.max()))


@pytest.mark.shared
def test_jumping_jacks_roll_and_knee_raises_pitch(cmu):
    motions = cmu[0]
    for tr in ("13_29", "14_14"):
        m = motions[f"JumpJack_{tr}"]
        for j in ("l_shoulder_roll", "r_shoulder_roll"):
            assert np.ptp(m.column(j)) >= 90, (tr, j)
    for tr in ("13_29", "13_30", "14_14"):
        m = motions[f"KneeRaise_{tr}"]
        for j in ("l_hip_pitch", "r_hip_pitch"):
            assert np.ptp(m.column(j)) >= 45, (tr, j)


@pytest.mark.shared
def test_report_lists_clipping_speed_and_trunk(cmu):
    *_, rets = cmu
    rep = rets["13_29"].report
    assert set(rep["clipped"]) == set(JOINT_NAMES)
    assert rep["servo_max_speed_deg_s"] == pytest.approx(SERVO_MAX_SPEED_DEG_S)
    assert rep["clipped"]["l_knee"] > 0  # the squats pass the knee's limit
    lo, hi = rep["trunk"]["trunk_bend"]
    assert hi > 30  # toe touches bend the trunk, which the robot cannot
    assert rep["max_jump_deg"] == pytest.approx(np.abs(np.diff(rets["13_29"].q, axis=0)).max())


# -- the knee that bent the wrong way ------------------------------------------------------------
def _flexion(r, side):
    """The robot's knee flexion (deg, positive bends like a person's knee) from the joint value."""
    k = JOINT_NAMES.index(f"{side}_knee")
    return -r.q[:, k] if side == "l" else r.q[:, k]


def test_knee_bends_the_persons_way_with_the_ankle_above_the_hip():
    """A high kick: the thigh rises to 125° and the knee bends only 45°, so the ankle passes above the hip.
    The old sign of the in-plane flexion flipped there and np.unwrap added 360°."""
    def kick(t):
        p = np.sin(np.pi * t / 2.0) ** 2
        f, kn = np.radians(125 * p), np.radians(45 * p)
        th = (np.sin(f), 0.0, -np.cos(f))
        sh = (np.sin(f - kn), 0.0, -np.cos(f - kn))
        return pose(lfemur=th, ltibia=sh, rfemur=th, rtibia=sh)

    r = retarget(stick_clip(kick, T=int(2.0 * 120)))
    for side in "lr":
        flex, person = _flexion(r, side), r.human[f"{side}_knee"]
        assert np.all(flex > -1.0), side
        assert np.abs(flex - person).max() < 3.0, (side, float(np.abs(flex - person).max()))
    assert r.report["over_speed"] == [] and r.report["bent_against"]["l_knee"] == 0.0
    hp = r.q[:, JOINT_NAMES.index("l_hip_pitch")]
    assert hp.max() == pytest.approx(JOINT_LIMITS_DEG["l_hip_pitch"][1], abs=0.1)  # 125° is past the limit


def test_bent_against_counts_a_knee_bent_backwards():
    """The check sees a robot knee bent the other way, whatever produced it."""
    from imitlab.retarget import bent_against

    T = 10
    q = np.zeros((T, len(JOINT_NAMES)))
    q[:, JOINT_NAMES.index("l_knee")] = -60.0  # bent like a person's
    q[5:, JOINT_NAMES.index("l_knee")] = 40.0  # bent backwards
    s45 = np.sqrt(0.5)
    thigh = np.tile([0.0, 0.0, -1.0], (T, 1))
    shank = np.tile([-s45, 0.0, -s45], (T, 1))  # the shank behind the thigh: a person's knee bent 45°
    share = bent_against(q, {"l_knee": (thigh, shank)})["l_knee"]
    assert share == pytest.approx(0.5)


def sit_down_bvh(shared, path, rate=120.0):
    """A person who sits down on a low seat and stands up, as a BVH on the CMU skeleton (13_29.bvh's
    hierarchy and its T-pose frame): over 4 s the pelvis tilts back by up to 45°, the thighs rise to
    140° from the pelvis' down axis (past horizontal) and the knees bend by up to 90°; then 2 s of
    standing with the knees at 16°."""
    from imitlab.io.mocap import read_bvh
    from imitlab.retarget import axis_rotation
    from tests.test_mocap import bvh_skeleton, write_bvh

    cmu = read_bvh(shared / "mocap" / "cmu" / "13_29.bvh")
    T = int(6 * rate)
    t = np.arange(T) / rate
    L = np.repeat(cmu.local[:1], T, axis=0).copy()
    root = np.repeat(cmu.starts[:1, 0], T, axis=0).copy()
    p = np.where(t < 4.0, np.sin(np.pi * t / 4.0) ** 2, 0.0)
    stand = np.clip((t - 4.0) / 0.5, 0, 1)
    ix = cmu.bones.index
    L[:, ix("Hips")] = axis_rotation("x", -np.radians(45) * p)
    for s, sg in (("Left", 1), ("Right", -1)):
        L[:, ix(f"{s}Arm")] = axis_rotation("z", -sg * np.radians(75))  # arms down from the T-pose
        L[:, ix(f"{s}UpLeg")] = axis_rotation("x", -np.radians(140) * p - np.radians(8) * stand)
        L[:, ix(f"{s}Leg")] = axis_rotation("x", np.radians(90) * p + np.radians(17) * stand)
    root[:, 1] -= 6 * p
    return write_bvh(path, bvh_skeleton(cmu), L, root, rate)


@pytest.mark.shared
def test_sitting_down_keeps_the_knees_bending_the_persons_way(shared, tmp_path, capsys):
    from imitlab.io.mocap import read_bvh

    bvh = sit_down_bvh(shared, tmp_path / "sit.bvh")
    r = retarget(read_bvh(bvh))
    for side in "lr":
        j = f"{side}_knee"
        k = JOINT_NAMES.index(j)
        flex, person = _flexion(r, side), r.human[j]
        assert person.max() > 80 and person[-50:].min() > 14  # the sit, and the last second's stand
        assert np.all(flex[person > 5] > 0), j  # every frame bends the person's way
        lo, hi = JOINT_LIMITS_DEG[j]
        free = (r.q_raw[:, k] > lo) & (r.q_raw[:, k] < hi)
        assert free.all() and np.abs(flex - person).max() < 10.0, (j, float(np.abs(flex - person).max()))
        assert r.report["bent_against"][j] == 0.0
    assert r.report["over_speed"] == [], r.report["max_speed_deg_s"]
    assert max(r.report["max_speed_deg_s"].values()) < SERVO_MAX_SPEED_DEG_S
    # and through the command line: exit 0, the check in the JSON
    import json

    from imitlab.cli import main

    assert main(["import-mocap", str(bvh), "--out", str(tmp_path / "sit.csv"), "--json", "--no-balance"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["bent_against"]["l_knee"] == rep["bent_against"]["r_knee"] == 0.0 and rep["skeleton_map"] == "cmu_bvh"


# -- segments that hold enough motion import --------------------------------------------------------
def _arm_clip(period, seconds, shape=None):
    def arm(t):
        a = np.radians(60 + 40 * np.sin(2 * np.pi * t / period)) if shape is None else np.radians(shape(t))
        u = (0.0, np.sin(a), -np.cos(a))
        return pose(lhumerus=u, lradius=u, rhumerus=(0.0, -np.sin(a), -np.cos(a)),
                    rradius=(0.0, -np.sin(a), -np.cos(a)))

    return retarget(stick_clip(arm, T=int(round(seconds * 120))))


def test_whole_cycles_just_short_of_two_seconds_are_stretched_not_refused():
    """Two cycles of 0.998 s (1.996 s) in a 2.3 s segment: the old cut refused them ("only 2 whole
    cycles of 1.00 s fit"); a 0.2% time stretch serves the HMM as well."""
    r = _arm_clip(0.998, 2.3)
    m, info = rhythmic_motion(r, 0.0, r.t[-1])
    assert info["cycles"] == 2 and info["period_autocorr_s"] == pytest.approx(0.998, abs=0.01)
    assert 1.0 < info["stretch"] <= 1.01 and m.duration + 1 / m.rate_hz >= 2.0
    assert info["closure_deg"] < 5
    # beyond a 10% stretch, and with no one cycle of 2 s that closes, it is still refused, saying why
    r = _arm_clip(1.5, 2.4)
    with pytest.raises(RetargetError, match=r"only 1 whole cycle of 1.5\d s fit in 2.4 s.*10% is allowed.*nor does "
                                            r"one cycle of at least 2.0 s close its loop"):
        rhythmic_motion(r, 0.0, r.t[-1])


def test_a_slow_exercise_with_one_cycle_over_two_seconds_imports_as_one_cycle():
    """A squat-like arm raise and lower over 2.6 s in a 3.0 s segment: one autocorrelation peak at most,
    the loop closes: one cycle."""
    def shape(t):
        return 5 + 80 * np.sin(np.pi * min(t, 2.6) / 2.6) ** 2

    r = _arm_clip(None, 3.0, shape=shape)
    m, info = rhythmic_motion(r, 0.0, r.t[-1])
    assert info["cycles"] == 1 and 2.5 <= info["period_s"] <= 3.0 and info["closure_deg"] < 3
    q = m.column("l_shoulder_roll")
    assert np.ptp(q) > 70
