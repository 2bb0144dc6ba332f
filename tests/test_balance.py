"""The balance step (imitlab.balance): support polygon, the plan of supports, servo sag, and a robot
that shifts its weight, lifts a foot and stands in MuJoCo."""

import math

import mujoco
import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.balance import (
    Person,
    Robot,
    _plan_contacts,
    balance,
    metrics,
    polygon_margin,
    support_polygon,
)
from imitlab.robot import forward_kinematics
from imitlab.sim import perform_many

RATE = 50.0


@pytest.fixture(scope="module")
def robot():
    return Robot()


def standing_person(T, lift=None, foot_r=(0.15, 0.0, -0.7)):
    """Arms and legs straight down; the right foot up (ankle forward and raised) where ``lift``."""
    hand = {s: np.tile([0.0, 0.0, -1.0], (T, 1)) for s in "lr"}
    foot = {s: np.tile([0.0, 0.0, -1.0], (T, 1)) for s in "lr"}
    up = np.zeros(T, bool) if lift is None else lift
    foot["r"][up] = foot_r
    return Person(hand, foot, {s: np.zeros(T) for s in "lr"}, {"l": np.ones(T, bool), "r": ~up},
                  np.arange(T) / RATE)


def test_support_polygon_and_margin():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.9]], float)
    hull = support_polygon(sq)
    assert len(hull) == 4 and {tuple(p) for p in hull} == {(0, 0), (1, 0), (1, 1), (0, 1)}
    # counter-clockwise: positive area
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(1.0)
    assert polygon_margin([0.5, 0.5], hull) == pytest.approx(0.5)
    assert polygon_margin([0.9, 0.5], hull) == pytest.approx(0.1)
    assert polygon_margin([2.0, 0.5], hull) == pytest.approx(-1.0)
    assert polygon_margin([2.0, 2.0], hull) == pytest.approx(-math.sqrt(2))  # nearest a corner
    # two feet side by side: the hull spans both
    two = support_polygon(np.vstack([sq, sq + [0.0, 2.0]]))
    assert polygon_margin([0.5, 1.5], two) == pytest.approx(0.5)


def test_plan_of_supports_keeps_the_robot_on_the_floor():
    T, dt = 100, 1 / RATE
    l, r = np.ones(T, bool), np.ones(T, bool)
    r[10:40] = False  # a knee raise: 0.6 s on the left foot
    r[60:63] = False  # a stumble: 0.06 s
    l[75:80] = r[75:80] = False  # a jump ...
    r[80:90] = False  # ... landing on the left foot first
    want, flight = _plan_contacts({"l": l, "r": r}, T, dt, 0.15)
    assert flight == pytest.approx(5 / T)
    assert not want["r"][10:40].any() and want["r"][:10].all() and want["r"][40:60].all()
    assert want["r"][60:63].all()  # too short to be a step
    assert want["l"][75:80].all() and want["r"][75:90].all()  # no flight, no lift next to it
    assert all(want["l"] | want["r"])


def test_hand_tips_and_limbs_come_from_the_model(robot):
    fk = forward_kinematics(np.zeros(17))
    for s in "lr":
        arm = np.linalg.norm(fk[f"{s}_hand_tip"][0] - fk[f"{s}_upper_arm"][0])
        assert robot.arm_len[s] == pytest.approx(arm)
        leg = np.linalg.norm(fk[f"{s}_ankle"][0] - fk[f"{s}_thigh"][0])
        assert robot.leg_len[s] == pytest.approx(leg)
    assert 0.12 < robot.arm_len["l"] < 0.16 and 0.11 < robot.leg_len["l"] < 0.125


def test_sag_compensation_brings_a_raised_arm_to_its_angle(robot):
    """An arm held forward sags under its weight (kp = 12 N·m/rad); the sag added to the command
    brings the measured angle back."""
    q = np.zeros((100, 17))
    k = JOINT_NAMES.index("l_shoulder_pitch")
    q[:, k] = 90.0  # forward, horizontal
    d = robot.data
    d.qpos[:] = robot.qpos(q[0])
    mujoco.mj_kinematics(robot.model, d)
    sag = robot.sag_deg(d, {"l": 0.5, "r": 0.5})
    assert sag[k] > 0.2  # the arm's weight pulls the pitch down: command it higher
    assert abs(sag[JOINT_NAMES.index("r_shoulder_pitch")]) < 0.05  # the other arm hangs: no torque
    plain, comp = perform_many([(np.arange(100) / RATE, q), (np.arange(100) / RATE, q + sag)])
    err_plain = abs(plain.q[-1, k] - 90.0)
    err_comp = abs(comp.q[-1, k] - 90.0)
    assert err_plain > 0.2 and err_comp < 0.2 * err_plain, (err_plain, err_comp)
    # on both feet the legs' rolls close a loop through the floor: no roll sag is predicted
    assert all(sag[JOINT_NAMES.index(f"{s}_{j}")] == 0.0 for s in "lr" for j in ("hip_roll", "ankle_roll"))
    one = robot.sag_deg(d, {"l": 1.0})  # on the left foot alone its roll holds the robot
    assert abs(one[JOINT_NAMES.index("l_hip_roll")]) > 0.5


@pytest.fixture(scope="module")
def knee_raise(robot):
    """Standing, then the right foot up for 2 s, then down again, in a posture that asks for it."""
    T = 250
    t = np.arange(T) / RATE
    lift = (np.arange(T) >= 60) & (np.arange(T) < 160)
    q = np.zeros((T, 17))
    ramp = np.interp(np.arange(T), [50, 90, 150, 190], [0, 1, 1, 0])
    for j, v in (("r_hip_pitch", -80.0), ("r_knee", 100.0), ("r_ankle_pitch", 10.0)):
        q[:, JOINT_NAMES.index(j)] = v * ramp
    person = standing_person(T, lift)
    b = balance(t, q, person, robot=robot, periodic=False, warmup_s=0.2)
    sim = perform_many([(t, b.q)], bases=[b.base[0]])[0]
    return t, q, person, b, sim


def test_a_raised_knee_stands_on_the_other_foot(robot, knee_raise):
    t, q, person, b, sim = knee_raise
    assert sim.upright and sim.tilt_deg.max() < 15
    assert b.report["lifts"] == {"l": 0, "r": 1} and b.report["lift_frames"][0][0] == "r"
    m = metrics(sim.q, sim.base, person, robot=robot, q_command=b.q)
    assert m["foot_lift_mm"]["r"] > 20 and m["foot_lift_mm"]["l"] < 2
    assert m["com_margin_mm"]["min"] > 0  # the CoM never left the support in physics
    assert m["foot_skating_mm_s"]["mean"] < 10
    # the lift waited for the weight to move over the left foot: the CoM was over it when the foot rose
    k = b.report["lift_frames"][0][1]
    d = robot.data
    d.qpos[:] = robot.qpos(b.q[k], b.base[k])
    mujoco.mj_kinematics(robot.model, d)
    mujoco.mj_comPos(robot.model, d)
    left = support_polygon(robot.sole_corners(d, "l"))
    assert polygon_margin(d.subtree_com[1], left) > 0.01


def test_the_plan_keeps_the_support_still_the_limits_and_the_speed(robot, knee_raise):
    t, q, person, b, sim = knee_raise
    lo = np.array([robot.lo]).ravel()
    hi = np.array([robot.hi]).ravel()
    assert np.all(b.q >= lo - 1e-9) and np.all(b.q <= hi + 1e-9)
    assert b.com_margin_mm.min() >= 5.0  # 6 mm inside the support, to the solver's tolerance
    # the left sole never moves in the plan (the angles before sag compensation); its height stays 0
    plain = balance(t, q, person, robot=robot, periodic=False, warmup_s=0.2, compensate_sag=False)
    soles = []
    for k in range(len(t)):
        robot.data.qpos[:] = robot.qpos(plain.q[k], plain.base[k])
        mujoco.mj_kinematics(robot.model, robot.data)
        soles.append(robot.data.site_xpos[robot.site["l"]["sole"]].copy())
    soles = np.array(soles)
    assert np.ptp(soles[:, :2], axis=0).max() < 0.002 and np.abs(soles[:, 2]).max() < 0.002
    # within the servo's speed
    speed = np.abs(np.diff(np.radians(plain.q), axis=0)).max() * RATE
    assert speed <= robot.vmax * 1.001


def test_without_the_step_the_same_motion_falls(robot, knee_raise):
    t, q, *_ = knee_raise
    assert not perform_many([(t, q)])[0].upright  # the knee rises with both feet loaded: the robot tips


def test_torso_height_bound_limits_a_squat(robot):
    T = 100
    t = np.arange(T) / RATE
    q = np.zeros((T, 17))
    ramp = np.interp(np.arange(T), [0, 50, 100], [0, 1, 0])
    for s, sign in (("l", -1), ("r", 1)):  # knees forward: the right knee is +, the left −
        q[:, JOINT_NAMES.index(f"{s}_knee")] = sign * 130 * ramp
        q[:, JOINT_NAMES.index(f"{s}_hip_pitch")] = -sign * 65 * ramp
        q[:, JOINT_NAMES.index(f"{s}_ankle_pitch")] = -sign * 65 * ramp
    b = balance(t, q, None, robot=robot, torso_min_height=0.17, periodic=False, warmup_s=0.0)
    assert b.base[:, 2].min() >= 0.17 - 0.002
    assert np.ptp(b.q[:, JOINT_NAMES.index("r_knee")]) > 40  # it still squats, as deep as allowed


def test_balance_is_deterministic(robot, knee_raise):
    t, q, person, b, _ = knee_raise
    again = balance(t, q, person, robot=robot, periodic=False, warmup_s=0.2)
    assert np.array_equal(again.q, b.q)


def test_bad_person_length_is_an_error(robot):
    with pytest.raises(ValueError, match="frames"):
        balance(np.arange(10) / RATE, np.zeros((10, 17)), standing_person(12), robot=robot)


def test_balance_player_toggles_between_retargeted_and_balanced():
    """The notebook's view without a browser: the toggle switches the run, the CoM is drawn where the
    run's CoM is (relative to its first frame, at the robot's place), inside or outside the polygon."""
    from imitlab.viz.balance_view import MODES, BalancePlayer, BalanceView

    T = 5
    square = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])

    def run(com_x, upright):
        base = np.tile([0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0], (T, 1))
        com = np.column_stack([com_x, np.zeros(T), np.full(T, 0.15)])
        return {"t": np.arange(T) / RATE, "q": np.zeros((T, 17)), "base": base, "com": com,
                "polygons": [square] * T, "upright": upright}

    seg = {"starts": np.zeros((T, 2, 3)), "ends": np.ones((T, 2, 3)),
           MODES[0]: run(np.linspace(0.0, 0.2, T), False), MODES[1]: run(np.zeros(T), True)}
    view = BalanceView(None, (0.0, 0.3, 0.0))
    player = BalancePlayer({"Squat": seg}, None, None, view)
    assert player.mode == "balanced"
    out = player.show(4)
    assert out["inside"] and np.allclose(out["com"], [0.0, 0.3, 0.15])
    assert np.allclose(out["polygon"][:, 1].mean(), 0.3, atol=0.02) and len(out["polygon"]) == 5  # closed loop
    assert "stands" in player.status.value and "over the support" in player.status.value
    player.toggle.value = "retargeted only"
    out = player.show(4)
    assert not out["inside"] and out["com"][0] == pytest.approx(0.2)
    assert "falls" in player.status.value and "outside" in player.status.value
    player._select("nope")  # a bad choice shows in the status line, no traceback
    assert "unknown exercise" in player.status.value


def test_settings_are_one_frozen_type_and_the_rungs_are_its_values(robot, knee_raise):
    import dataclasses

    from imitlab.balance import RUNGS, BalanceSettings
    from imitlab.errors import ConfigError

    t, q, person, b, _ = knee_raise
    st = BalanceSettings(periodic=False, warmup_s=0.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.margin = 0.0
    # the same settings given as a value or by name give the same motion
    again = balance(t, q, person, robot=robot, settings=st)
    assert np.array_equal(again.q, b.q) and again.report == b.report
    assert st.changes() == {"periodic": False, "warmup_s": 0.2} and BalanceSettings().changes() == {}
    assert all(isinstance(r, BalanceSettings) for r in RUNGS) and RUNGS[1] == BalanceSettings()
    assert RUNGS[-1].keep_feet_down and RUNGS[0].swing_joint_speed > BalanceSettings().swing_joint_speed
    for bad, msg in (({"swing_speeed": 0.1}, "unknown balance setting swing_speeed"),
                     ({"com_accel": 0.0}, "com_accel must be positive"),
                     ({"margin": -0.001}, "margin must be at least 0"),
                     ({"iterations": 1.5}, "iterations must be a whole number"),
                     ({"periodic": "yes"}, "periodic must be true or false"),
                     ({"hand_cost": float("nan")}, "hand_cost must be a finite number")):
        with pytest.raises(ConfigError, match=msg) as err:
            balance(t[:3], q[:3], None, robot=robot, **bad)
        assert "\n" not in str(err.value)


def test_a_rung_s_settings_hold_over_the_caller_s(robot, monkeypatch):
    """balance_and_perform applies each rung's changes over the settings every rung shares; a motion
    that falls (here: made to, in the first round) goes on to the next rung, and the report names it."""
    import imitlab.balance.step as step
    import imitlab.sim as sim_module
    from imitlab.balance import BalanceSettings, balance_and_perform

    seen, rounds = [], []
    real_balance, real_perform = step.balance, sim_module.perform_many

    def spy(t, q, person, *, robot=None, settings=None):
        seen.append(settings)
        return real_balance(t, q, person, robot=robot, settings=settings)

    def first_round_falls(items, **kw):
        out = real_perform(items, **kw)
        rounds.append(len(items))
        return [_Fell(s) for s in out] if len(rounds) == 1 else out

    monkeypatch.setattr(step, "balance", spy)
    monkeypatch.setattr(sim_module, "perform_many", first_round_falls)
    T = 20
    rungs = [BalanceSettings(com_accel=0.5), BalanceSettings(keep_feet_down=True)]
    (b, sim), = balance_and_perform([(np.arange(T) / RATE, np.zeros((T, 17)), None)], robot=robot, rungs=rungs,
                                    periodic=False, warmup_s=0.1)
    assert seen == [BalanceSettings(periodic=False, warmup_s=0.1, com_accel=0.5),
                    BalanceSettings(periodic=False, warmup_s=0.1, keep_feet_down=True)]
    assert sim.upright and b.report["rung"] == 1 and b.report["settings"] == {"keep_feet_down": True}
    assert b.report["keep_feet_down"] is True


class _Fell:
    """A performance reported as fallen."""

    def __init__(self, sim):
        self.sim, self.upright = sim, False
