"""Kondo RCB-3 files: the 16 real files import, timing and loops follow FACTS, bad files fail clearly."""

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.io.rcb import (
    CHANNELS,
    RCBFormatError,
    keyframe_walk,
    motion_to_rcb,
    parse_rcb,
    read_rcb,
    write_rcb,
)
from imitlab.motion import Motion

# FACTS §5 reference durations (s), 100 Hz, button held 10 s, AD3 = 380
REFERENCE = {
    "2HV001RC_Walk_Forward": 11.62, "2HV002RC_Step_Back": 11.28, "2HV003RC_Walk_Left_Diag": 10.75,
    "2HV004RC_Walk_Right_Diag": 10.75, "2HV005RC_Side_Step_Left": 10.40, "2HV006RC_Side_Step_Right": 10.40,
    "2HV007RC_Turn_Left": 11.05, "2HV008RC_Turn_Right": 11.05, "2HV011RC_Bow": 2.79,
    "2HV012RC_Kick_Left": 2.46, "2HV013RC_Kick_Right": 2.46, "2HV018RC_PushUps": 9.49,
    "2HV019RC_Punch_Right": 12.74, "2HV020RC_Punch_Left": 12.74, "2HV022RC_Happy": 8.58,
    "2HV023RC_Unhappy": 6.83,
}


@pytest.fixture(scope="module")
def rcb_dir(shared):
    return shared / "kondo" / "rcb"


@pytest.mark.shared
@pytest.mark.parametrize("stem", sorted(REFERENCE))
def test_kondo_files_import_with_facts_durations(rcb_dir, stem):
    path = rcb_dir / f"{stem}.RCB"
    assert b"\r\n" in path.read_bytes()  # CRLF as shipped
    m = read_rcb(path)
    assert m.joint_names == JOINT_NAMES
    assert m.rate_hz == pytest.approx(100.0)
    rcb, frames, trace = keyframe_walk(path)
    steps = sum(1 for i in trace if rcb.items[i].type == 0)
    assert abs(m.duration - REFERENCE[stem]) <= 0.02 * max(1, steps) / 10 + 0.02
    assert np.all(np.isfinite(m.q))


@pytest.mark.shared
def test_pushups_five_reps_and_exact_values(rcb_dir):
    path = rcb_dir / "2HV018RC_PushUps.RCB"
    rcb, frames, trace = keyframe_walk(path)
    body = [i for i, it in rcb.items.items() if it.name == "PushUps A"][0]
    assert trace.count(body) == 5
    m = read_rcb(path, clip=False)
    # every keyframe value appears exactly at its angle (v − 16384)·90/256 at the keyframe time
    for t_key, target in frames:
        k = int(round(t_key * 100))
        if abs(k / 100 - t_key) < 1e-9:
            np.testing.assert_allclose(m.q[k], target, atol=1e-9)
    # and every raw channel value of a step, turned into degrees by FACTS §5's formula written out here,
    # is an angle the imported motion takes at some frame
    for i in set(trace):
        it = rcb.items[i]
        if it.type == 0:
            for j, ch in enumerate(CHANNELS):
                v = it.prm[1 + ch]
                if v < 32768:
                    assert np.abs(m.q[:, j] - (v - 16384) * 90.0 / 256.0).min() < 1e-9, (it.name, j, v)


@pytest.mark.shared
def test_walk_loops_while_the_button_is_held(rcb_dir):
    path = rcb_dir / "2HV001RC_Walk_Forward.RCB"
    durations = {h: read_rcb(path, button_hold_s=h).duration for h in (0.0, 3.0, 10.0)}
    assert durations[0.0] < durations[3.0] < durations[10.0]
    _, _, trace_short = keyframe_walk(path, button_hold_s=0.0)
    _, _, trace_long = keyframe_walk(path, button_hold_s=10.0)
    assert len(trace_long) > 3 * len(trace_short)
    # another button than the motion's own does not keep it walking
    assert read_rcb(path, button=2).duration == pytest.approx(durations[0.0])


@pytest.mark.shared
def test_happy_and_unhappy_loop_counts(rcb_dir):
    rcb, _, trace = keyframe_walk(rcb_dir / "2HV022RC_Happy.RCB")
    a = [i for i, it in rcb.items.items() if it.name == "A"][0]
    assert trace.count(a) == 2
    rcb, _, trace = keyframe_walk(rcb_dir / "2HV023RC_Unhappy.RCB")
    a = [i for i, it in rcb.items.items() if it.name == "A"][0]
    assert trace.count(a) == 3


def _minimal(items, links, start=0):
    lines = ["[GraphicalEdit]", "Type=0", f"Items={len(items)}", f"Links={len(links)}", f"Start={start}",
             "Name=test", "Ctrl=1", ""]
    for i, (typ, prm) in enumerate(items):
        lines += [f"[Item{i}]", f"Name=item{i}", f"Type={typ}", "Prm=" + ",".join(map(str, prm)), ""]
    for k, (m, o, f) in enumerate(links):
        lines += [f"[Link{k}]", f"Main={m}", f"Origin={o}", f"Final={f}", ""]
    return "\r\n".join(lines)


POSE = (0, [30] + [16384] * 24)


@pytest.mark.parametrize("text, match", [
    ("[Item0]\r\nType=0\r\n", r"missing section \[GraphicalEdit\]"),
    (_minimal([POSE], []).replace("[Item0]", "[ItemX]"), r"missing section \[Item0\]"),
    (_minimal([(0, [30] + [16384] * 20)], []), r"\[Item0\] Prm has 21 values, expected 25"),
    (_minimal([POSE, POSE], [(0, 0, 5)]), r"\[Link0\] Final=5 links to an unknown item"),
    (_minimal([POSE], [], start=3), "Start=3 is not an item"),
    (_minimal([POSE, POSE], [(0, 0, 1), (0, 1, 0)]), "loop with no exit"),
    (_minimal([POSE], []).replace("Items=1", "Items=x"), "Items='x' is not an integer"),
])
def test_malformed_rcb_fails_clearly(tmp_path, text, match):
    p = tmp_path / "bad.RCB"
    p.write_bytes(text.encode())
    with pytest.raises(RCBFormatError, match=match) as err:
        read_rcb(p, button_hold_s=1.0)
    assert "bad.RCB" in str(err.value)


def test_button_loop_with_button_held_forever_stops(tmp_path):
    # SET[1], then branch-if-button back to the pose: held "forever" must not hang
    items = [POSE, (1, [1] + [40966] * 24), (2, [1] + [39430] * 24)]
    p = tmp_path / "held.RCB"
    p.write_bytes(_minimal(items, [(0, 1, 0), (0, 0, 2), (1, 2, 0)], start=1).encode())
    with pytest.raises(RCBFormatError, match="runs past 5 s"):
        read_rcb(p, button_hold_s=1e9, max_duration_s=5)
    assert read_rcb(p, button_hold_s=1.0).duration < 1.2


def test_shift_jis_names(tmp_path):
    text = _minimal([POSE], []).replace("Name=item0", "Name=ホームポジション")
    p = tmp_path / "sjis.RCB"
    p.write_bytes(text.encode("cp932"))
    rcb = parse_rcb(p)
    assert rcb.items[0].name == "ホームポジション"


def test_write_read_round_trip(tmp_path):
    t = np.arange(0, 4.0, 0.01)
    q = np.zeros((len(t), 17))
    q[:, 1] = 80 * (1 - np.cos(2 * np.pi * t / 2)) / 2
    q[:, 9] = -30 * np.sin(np.pi * t / 4) ** 2
    q[:, 14] = 30 * np.sin(np.pi * t / 4) ** 2
    m = Motion("wave", t, q)
    p = write_rcb(m, tmp_path / "wave.RCB", tol_deg=1.0)
    assert b"\r\n" in p.read_bytes()
    back = read_rcb(p)
    assert abs(back.duration - m.duration) < 0.1
    n = min(len(back), len(m))
    # every RCB pose step ends with a 32 ms hold, so on fast segments the played trajectory lags
    # by up to (speed × 32 ms); on top come the keyframe tolerance and the 0.35° value step.
    vmax = np.abs(np.diff(m.q, axis=0)).max() / 0.01
    err = np.abs(back.q[:n] - m.q[:n])
    assert err.max() < vmax * 0.032 + 1.0 + 0.4, err.max()
    assert err.mean() < 1.0
    assert "[Item0]" in motion_to_rcb(m)
