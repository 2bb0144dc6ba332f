"""Reuse across people: subject 13's jumping jacks, knee raises, squats and jog, then subject 14's."""

import json

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.cli import main
from imitlab.course.nb10 import check_knee_angle, check_period
from imitlab.imitator import Imitator

LEGS = ("l_hip_pitch", "l_knee", "r_hip_pitch", "r_knee")
# One recognition model for every instructor: the Imitator's defaults, as for the robot.


@pytest.fixture(scope="module")
def cmu(shared):
    from imitlab.human import load_exercises

    return load_exercises(shared / "mocap" / "cmu")




@pytest.mark.shared
def test_jumping_jack_shoulder_rolls_are_reused_across_people(cmu):
    """With the robot's defaults, 14_14's jumping-jack shoulder rolls are familiar under 13_29's
    knowledge, modified from it within 6 deg, though the two people are 2-8 deg apart."""
    from imitlab.human import aligned_distance

    motions = cmu[0]
    a, b = motions["JumpJack_13_29"], motions["JumpJack_14_14"]
    im = Imitator()
    assert im.get_params() == Imitator().get_params()  # nothing human-specific
    im.imitate(a)
    scores = im.recognise(b)
    r = im.imitate(b)
    for j in ("l_shoulder_roll", "r_shoulder_roll"):
        dist = aligned_distance(a, b, j)
        assert 2.0 < dist < 8.0, (j, dist)  # two people, alike but not the same (docs/results.md)
        assert scores[j]["JumpJack_13_29"] >= im.get_params()["threshold"], (j, scores[j])
        assert not r.joints[j].learned and str(r.joints[j].source) == "JumpJack_13_29", (j, str(r.decisions[j]))
        assert r.errors_deg[j] <= 6.0, (j, r.errors_deg[j], dist)


@pytest.mark.shared
def test_the_former_human_floor_is_only_an_option(cmu):
    """HUMAN_READINGS is kept as an option nothing uses by default: the defaults' floor is the robot's."""
    from imitlab.config import EMISSION_FLOOR, HUMAN_READINGS
    from imitlab.human import cross_person

    assert Imitator().get_params()["emission_floor"] == EMISSION_FLOOR != HUMAN_READINGS["emission_floor"]
    res = cross_person(cmu[0], teacher=("JumpJack_13_29",), student=("JumpJack_14_14",), physics=False)
    assert res["params"] == Imitator().get_params()


@pytest.mark.shared
def test_knee_raise_legs_are_not_familiar_to_jumping_jacks(cmu):
    motions = cmu[0]
    im = Imitator()
    im.imitate(motions["JumpJack_13_29"])
    for kr in ("KneeRaise_13_29", "KneeRaise_14_14"):
        scores = im.recognise(motions[kr])
        r = Imitator(knowledge=im.knowledge.copy()).imitate(motions[kr])
        for j in LEGS:
            assert scores[j]["JumpJack_13_29"] < im.get_params()["threshold"], (kr, j, scores[j])
            assert r.joints[j].learned, (kr, j)


@pytest.mark.shared
def test_cross_person_grid(cmu):
    from imitlab.human import STUDENT, TEACHER, cross_person

    res = cross_person(cmu[0], physics=False)
    assert res["params"] == Imitator().get_params()  # the robot's defaults
    assert res["order"] == list(TEACHER) + list(STUDENT)
    assert res["learning_cost"]["JumpJack_13_29"] == 17  # nothing known yet
    assert res["total_cost"] < res["scratch"]["total_cost"] == 17 * 8
    # every decision is the motion itself (learned) or source->motion with a source imitated before
    for k, m in enumerate(res["order"]):
        for d in res["table"][m]:
            assert d == m or (d.endswith(f"->{m}") and d.split("->")[0] in res["order"][:k])
    jj = res["familiar"]["JumpJack_14_14"]
    # subject 14's jumping-jack shoulder rolls are subject 13's: reused within the check's 4°, or relearned
    # where the check or the shape check refuses the other person's (their rolls are 5–6° apart, aligned)
    rolls = [j for j in ("l_shoulder_roll", "r_shoulder_roll") if jj.get(j) == "JumpJack_13_29"]
    assert rolls and all(res["errors_deg"]["JumpJack_14_14"][j] <= 4.0 for j in rolls), rolls
    # the two people's own distance, for every student exercise and joint: finite, and small where it is reused
    assert set(res["aligned_distance_deg"]) == set(STUDENT)
    for m, dist in res["aligned_distance_deg"].items():
        teacher = dist.pop("teacher")
        assert teacher in TEACHER and teacher.split("_")[0] == m.split("_")[0], m  # the same exercise
        assert set(dist) == set(res["joints"]) and all(0 <= v < 180 for v in dist.values()), m
    json.dumps({k: v for k, v in res.items() if k != "results"})


@pytest.mark.shared
def test_physics_check_runs_the_robot(cmu):
    from imitlab.human import cross_person

    res = cross_person(cmu[0], teacher=("Squat_13_29",), student=("Squat_14_14",), physics=True, balance=False)
    assert set(res["upright"]) == set(res["upright_instructed"]) == set(res["upright_arms_only"]) == \
        {"Squat_13_29", "Squat_14_14"}
    # "upright" is the physics check's verdict on the tilt it reports (sim.UPRIGHT_MAX_TILT_DEG)
    from imitlab.sim import UPRIGHT_MAX_TILT_DEG
    assert all(0 <= v < 180 for v in res["max_tilt_deg"].values())
    for m, tilt in res["max_tilt_deg"].items():  # the instructed motion's tilt and its verdict agree
        assert not res["upright_instructed"][m] or tilt < UPRIGHT_MAX_TILT_DEG, m
    assert res["upright_retargeted"] == res["upright_instructed"]  # without the balance step: the same motion
    assert "balance" not in res


# -- the balance step on all eight exercises (one cross_person run, ~25 s, shared by the tests below) ----
@pytest.fixture(scope="module")
def balanced(cmu):
    from imitlab.human import cross_person

    return cross_person(cmu[0], infos=cmu[1])


@pytest.mark.shared
@pytest.mark.slow
def test_every_exercise_stands_instructed_and_imitative(balanced):
    order = balanced["order"]
    assert len(order) == 8
    assert not any(balanced["upright_retargeted"].values())  # retargeted only, every one falls ...
    assert all(balanced["upright_instructed"][n] for n in order), balanced["upright_instructed"]
    assert all(balanced["upright"][n] for n in order), balanced["upright"]  # ... balanced, every one stands
    for n in order:
        for kind in ("instructed", "imitative"):
            m = balanced["balance"][n][kind]
            assert m["upright"] and m["max_tilt_deg"] < 15, (n, kind, m["max_tilt_deg"])
            # the plan keeps the CoM over the feet on the floor in every frame, and so does physics
            assert m["step"]["min_com_margin_mm"] > 0 and m["com_margin_mm"]["min"] > 0, (n, kind)


@pytest.mark.shared
@pytest.mark.slow
def test_the_legs_still_move(balanced):
    bal = balanced["balance"]
    for n in ("Squat_13_29", "Squat_14_14"):
        for kind in ("instructed", "imitative"):  # the robot's knees (measured) against the retargeted ones
            assert bal[n][kind]["knee_range_deg"] >= 0.6 * bal[n]["retargeted_knee_range_deg"], (n, kind)
    for n in ("KneeRaise_13_29", "KneeRaise_14_14"):
        for kind in ("instructed", "imitative"):
            m = bal[n][kind]
            # each foot 2 cm (the imitative motion, within the check's 4° of each instructed joint, 1.5 cm)
            assert min(m["foot_lift_mm"].values()) >= (20 if kind == "instructed" else 15), (n, kind, m["foot_lift_mm"])
            sides = [s for s, _ in m["step"]["lift_frames"]]
            assert len(sides) >= 2 and all(a != b for a, b in zip(sides, sides[1:], strict=False)), (n, sides)
    for n in ("JumpJack_13_29", "JumpJack_14_14"):  # the feet do not spread, and the report says why
        m = bal[n]["instructed"]
        assert max(m["foot_lift_mm"].values()) < 2
        text = " ".join(bal[n]["limits"])
        assert "cannot jump" in text and "do not spread" in text, text


@pytest.mark.shared
@pytest.mark.slow
def test_metrics_for_every_exercise(balanced):
    for n, b in balanced["balance"].items():
        for kind in ("instructed", "imitative"):
            m = b[kind]
            ee = m["end_effector_error_mm"]
            assert set(ee) == {"l_hand", "r_hand", "l_foot", "r_foot"}
            assert all(0 < v < 150 for v in ee.values()), (n, kind, ee)
            assert 0 <= m["foot_skating_mm_s"]["mean"] <= m["foot_skating_mm_s"]["max"]
            assert 0 <= m["clipped_share"] <= 1 and 0 <= m["max_tilt_deg"] < 30
            assert m["com_margin_mm"]["min"] <= m["com_margin_mm"]["mean"]
        assert b["limits"][0].startswith("no waist")
    json.dumps({k: v for k, v in balanced.items() if k != "results"})


@pytest.mark.shared
@pytest.mark.slow
def test_shoulder_rolls_are_still_reused_after_the_balance_step(balanced):
    jj = balanced["familiar"]["JumpJack_14_14"]
    rolls = [j for j in ("l_shoulder_roll", "r_shoulder_roll") if jj.get(j) == "JumpJack_13_29"]
    assert rolls, jj
    for j in rolls:
        assert balanced["errors_deg"]["JumpJack_14_14"][j] <= 4.0, (j, balanced["errors_deg"]["JumpJack_14_14"][j])


def test_human_cli_bad_data_is_one_line(tmp_path, capsys):
    assert main(["human", "--data", str(tmp_path / "nowhere"), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nowhere" in err
    assert main(["human", "--data", str(tmp_path), "--json"]) == 2
    assert "missing 02_template.asf" in capsys.readouterr().err


@pytest.mark.shared
def test_import_mocap_cli_json(shared, tmp_path, capsys):
    d = shared / "mocap" / "cmu"
    out = tmp_path / "jog.csv"
    assert main(["import-mocap", str(d / "13_30.amc"), "--asf", str(d / "02_template.asf"), "--labels",
                 str(d / "13_30_labels10fps.txt"), "--segment", "Jog", "--out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert {"frames", "rate_hz", "period_s", "cycles", "clipped", "max_speed_deg_s", "max_jump_deg"} <= set(rep)
    bal = rep["balance"]  # the balance step: the CSV stands in physics, the retargeted angles do not
    assert bal["instructed"]["upright"] and not bal["upright_retargeted"]
    assert {"end_effector_error_mm", "foot_skating_mm_s", "clipped_share", "max_tilt_deg",
            "com_margin_mm"} <= set(bal["instructed"])
    assert any("cannot jump" in note for note in bal["limits"])  # a jog has flight phases
    assert rep["rate_hz"] == pytest.approx(50.0) and 0.63 <= rep["period_s"] <= 0.77 and rep["cycles"] >= 3
    assert set(rep["clipped"]) == set(JOINT_NAMES) and rep["max_jump_deg"] <= 20
    from imitlab import load_motion

    m = load_motion(out)
    assert len(m) == rep["frames"]
    plain = tmp_path / "plain.csv"  # without the balance step: the retargeted angles, no physics
    assert main(["import-mocap", str(d / "13_30.amc"), "--asf", str(d / "02_template.asf"), "--labels",
                 str(d / "13_30_labels10fps.txt"), "--segment", "Jog", "--out", str(plain), "--no-balance",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["balance"] is None
    r = load_motion(plain)
    assert len(r) == len(m) and not np.allclose(r.q, m.q)  # the balanced CSV differs from the retargeted one
    knees = [JOINT_NAMES.index(j) for j in ("l_knee", "r_knee")]
    assert np.ptp(m.q[:, knees], axis=0).max() < np.ptp(r.q[:, knees], axis=0).max()  # both feet down: less knee
    assert main(["import-mocap", str(d / "13_30.amc"), "--asf", str(d / "02_template.asf"), "--labels",
                 str(d / "13_30_labels10fps.txt"), "--segment", "JumpJack", "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1.8 s" in err and "13_30.amc" in err


# -- notebook 10's exercise checks ---------------------------------------------------------------
def test_check_knee_angle_recognises_mistakes():
    right = lambda a, b: np.degrees(np.arccos(np.clip(a @ b, -1, 1)))  # noqa: E731
    assert check_knee_angle(right)
    radians = check_knee_angle(lambda a, b: np.arccos(np.clip(a @ b, -1, 1)))
    assert not radians and "radians" in radians.message
    inner = check_knee_angle(lambda a, b: 180 - right(a, b))
    assert not inner and "inner angle" in inner.message
    assert not check_knee_angle(lambda a, b: 1 / 0)


def test_check_period_recognises_mistakes():
    rate = 50.0
    t = np.arange(200) / rate
    q = np.column_stack([30 * np.sin(2 * np.pi * t / 1.1), 10 * np.cos(2 * np.pi * t / 1.1)])
    assert check_period(1.1, q, rate)
    assert "frames" in check_period(55, q, rate).message
    assert "half a cycle" in check_period(0.55, q, rate).message
    assert not check_period(1.6, q, rate)


# -- the notebook's viewer pieces, without a browser ----------------------------------------------
def test_skeleton_view_and_player_callbacks(tmp_path):
    from imitlab import JOINT_NAMES, Motion
    from imitlab.io.mocap import read_amc
    from imitlab.viz.skeleton import HumanPlayer, SkeletonView, skeleton_frames
    from tests.test_mocap import AMC, ASF

    (tmp_path / "t.asf").write_text(ASF)
    (tmp_path / "t.amc").write_text(AMC)
    clip = read_amc(tmp_path / "t.amc", tmp_path / "t.asf")
    s, e = skeleton_frames(clip, height=0.34, offset=(0.0, 0.3, 0.0))
    assert s.shape == e.shape == (2, 2, 3)  # the root (no length) is dropped
    pts = np.concatenate([s[0], e[0]])
    assert np.ptp(pts[:, 2]) == pytest.approx(0.34) and min(s[..., 2].min(), e[..., 2].min()) == pytest.approx(0)
    view = SkeletonView(None, s, e)
    tr = view.set_frame(1)
    for b in range(2):  # the unit segment (0,0,0)-(0,0,1) lands on the bone
        M = tr[f"/imitlab/skeleton/bone{b}"]
        assert np.allclose(M @ [0, 0, 0, 1], [*s[1, b], 1]) and np.allclose(M @ [0, 0, 1, 1], [*e[1, b], 1])
    q = np.zeros((2, 17))
    q[:, JOINT_NAMES.index("l_knee")] = [-10.0, -20.0]
    m = Motion("m", [0.0, 0.02], q)
    player = HumanPlayer({"one": (m, s, e), "two": (m, s[::-1], e[::-1])}, None, view)
    assert player.show(1)["l_knee"] == -20.0 and "frame 1" in player.status.value
    player.dropdown.value = "two"
    assert player.name == "two" and np.allclose(view.starts, s[::-1]) and player.slider.max == 1
    player._select("nope")  # a bad choice shows in the status line, no traceback
    assert "unknown segment" in player.status.value
