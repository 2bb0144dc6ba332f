"""Issue 13, defect 1: ``export-rcb`` then ``import-rcb`` keeps every motion A–G.

The file is written and read back with the real reader at the motion's own rate, and the errors
and the speed bound are computed here again, independently of the exporter's own report.
"""

import numpy as np
import pytest

from imitlab.cli import main
from imitlab.io.rcb import TICK_S, V_MAX, export_rcb, read_rcb, speed_bound, step_bound
from imitlab.joints import JOINT_LIMITS_DEG
from imitlab.motion import Motion, load_motion
from imitlab.paths import data_dir

M = data_dir() / "radio_gymnastics"


def brute_bound(m: Motion, v=V_MAX) -> float:
    """max over joints and pairs of samples of (|Δq| − v·Δt) / 2, by enumeration."""
    t = m.t
    best = 0.0
    for j in range(m.q.shape[1]):
        x = m.q[:, j]
        best = max(best, float((np.abs(x[None] - x[:, None]) - v * np.abs(t[None] - t[:, None])).max()) / 2)
    return best


@pytest.fixture(scope="module")
def round_trips(tmp_path_factory):
    d = tmp_path_factory.mktemp("rcb")
    out = {}
    for s in "ABCDEFG":
        m = load_motion(M / f"{s}.csv")
        path, plan = export_rcb(m, d / f"{s}.RCB")
        back = read_rcb(path, rate_hz=m.rate_hz)
        n = min(len(back), len(m))
        lo = np.array([JOINT_LIMITS_DEG[j][0] for j in m.joint_names])
        hi = np.array([JOINT_LIMITS_DEG[j][1] for j in m.joint_names])
        err = np.abs(back.select(m.joint_names).q[:n] - np.clip(m.q[:n], lo, hi))
        out[s] = (m, back, plan, err)
    return out


@pytest.mark.parametrize("s", "ABCDEFG")
def test_duration_within_one_percent_and_mean_error_at_most_2_deg(round_trips, s):
    m, back, plan, err = round_trips[s]
    assert abs(back.duration - m.duration) <= 0.01 * m.duration
    assert err.mean() <= 2.0
    # the report is what the file plays
    assert plan.max_error_deg == pytest.approx(err.max(), abs=1e-6)
    assert plan.mean_error_deg == pytest.approx(err.mean(), abs=0.01)  # the last frame may be cut


@pytest.mark.parametrize("s", "ABCDEFG")
def test_speed_bound_matches_the_definition(round_trips, s):
    m = round_trips[s][0]
    assert speed_bound(m)[0] == pytest.approx(brute_bound(m), abs=1e-9)


@pytest.mark.parametrize("s", "ABCDEFG")
def test_largest_error_within_3_deg_of_the_bound(round_trips, s):
    m, _, plan, err = round_trips[s]
    bound = brute_bound(m)
    assert err.max() >= bound - 1e-6  # no player at 275 deg/s can do better: the bound is a bound
    # An RCB step moves every joint on one clock and then holds them all for a tick, so a joint that
    # turns forces a hold on a joint that may still be running flat out (C: the elbows bend while the
    # shoulder rolls sweep at 339 deg/s).  step_bound adds that hold to the speed limit.
    step, joint = plan.bound_deg, plan.bound_joint  # step_bound(m), as the exporter reports it
    assert step >= bound - 1e-9 and plan.speed_bound_deg == pytest.approx(bound, abs=1e-9)
    assert err.max() >= step - 1e-6, (s, err.max(), step)
    assert err.max() <= step + 3.0, (s, err.max(), step, joint)


def test_step_bound_of_a_turn_during_a_flat_out_sweep(tmp_path):
    """One joint sweeps 145 deg in 0.5 s (290 deg/s); another peaks in the middle of the sweep.

    The speed bound is (145 − 275·0.5) / 2.  But the peak needs a keyframe, and every joint holds
    still for 32 ms there, so the sweep has only 0.468 s to move in: (145 − 275·0.468) / 2.
    """
    t = np.arange(0, 2.0 + 1e-9, 0.01)
    q = np.zeros((len(t), 2))
    q[:, 0] = np.interp(t, [0, 0.5, 1.0, 2.0], [0, 0, 145, 145])
    q[:, 1] = np.interp(t, [0, 0.65, 0.75, 0.85, 2.0], [0, 0, 20, 0, 0])  # 200 deg/s: slow enough
    m = Motion("turn", t, q, ["l_shoulder_roll", "l_elbow"])
    assert brute_bound(m) == pytest.approx((145 - V_MAX * 0.5) / 2, abs=1e-6)
    step, joint, at = step_bound(m)
    expected = (145 - V_MAX * (0.5 - TICK_S)) / 2
    assert joint == "l_elbow" and at == pytest.approx(0.75)
    assert expected - 0.5 <= step <= expected + 1e-6
    path, plan = export_rcb(m, tmp_path / "turn.RCB")
    back = read_rcb(path, rate_hz=100).select(m.joint_names)
    n = min(len(back), len(m))
    err = np.abs(back.q[:n] - m.q[:n]).max()
    assert step - 1e-6 <= err <= step + 3.0
    # alone, the sweep has no turn to make: its bound is the speed bound
    alone = m.select(["l_shoulder_roll"])
    assert step_bound(alone)[0] == pytest.approx(brute_bound(alone), abs=1e-6)


@pytest.mark.parametrize("s", "BE")
def test_export_says_so_on_one_line(round_trips, s, capsys, tmp_path):
    m, _, plan, err = round_trips[s]
    assert main(["export-rcb", str(M / f"{s}.csv"), "--out", str(tmp_path / "x.RCB")]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    assert f"largest {err.max():.2f} deg" in out
    assert ("faster than an RCB step can move" in out) == (brute_bound(m) > 0.05)


def test_a_ramp_faster_than_the_servo_comes_back_within_3_deg_of_its_bound(tmp_path):
    # one joint sweeps 120 deg in 0.25 s (480 deg/s) and holds: bound (120 − 275·0.25)/2 = 25.6 deg
    t = np.arange(0, 2.0 + 1e-9, 0.01)
    q = np.zeros((len(t), 1))
    q[:, 0] = np.interp(t, [0, 0.5, 0.75, 2.0], [0, 0, 120, 120])
    m = Motion("ramp", t, q, ["l_shoulder_pitch"])
    bound = brute_bound(m)
    assert bound == pytest.approx((120 - V_MAX * 0.25) / 2, abs=0.5)
    path, plan = export_rcb(m, tmp_path / "ramp.RCB")
    back = read_rcb(path, rate_hz=100).select(["l_shoulder_pitch"])
    n = min(len(back), len(m))
    err = np.abs(back.q[:n] - m.q[:n])
    assert bound - 1e-6 <= err.max() <= bound + 3.0
    assert plan.too_fast and abs(back.duration - 2.0) <= 0.02


def test_slow_motion_comes_back_within_the_tolerance(tmp_path):
    # well below the servo's speed, every sample stays within the keyframe tolerance (+ a servo unit)
    t = np.arange(0, 4.0 + 1e-9, 0.02)
    q = np.zeros((len(t), 3))
    q[:, 0] = 40 * np.sin(2 * np.pi * t / 4)
    q[:, 1] = 20 * (1 - np.cos(2 * np.pi * t / 2))
    q[:, 2] = -25 * np.sin(np.pi * t / 4) ** 2
    m = Motion("slow", t, q, ["l_elbow", "l_shoulder_pitch", "r_knee"])
    path, plan = export_rcb(m, tmp_path / "slow.RCB", tol_deg=1.0)
    back = read_rcb(path, rate_hz=50).select(m.joint_names)
    n = min(len(back), len(m))
    assert np.abs(back.q[:n] - m.q[:n]).max() <= 1.0 + 90 / 256
    assert not plan.too_fast and abs(back.duration - 4.0) <= 0.04 + TICK_S / 2
