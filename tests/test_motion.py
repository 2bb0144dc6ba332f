"""The Motion type and its CSV format: exact round trip, and every bad input named."""

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.motion import Motion, MotionFormatError, load_motion

HEADER = "time_s," + ",".join(JOINT_NAMES)


def sample(T=20, rate=50.0):
    t = np.arange(T) / rate
    q = np.zeros((T, 17))
    q[:, 1] = np.linspace(0, 90, T)
    q[:, 9] = -np.linspace(0, 30, T)
    return Motion("s", t, q)


def write(tmp_path, text, name="m.csv", encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding))
    return p


def rows(n=5, value="0.0"):
    return "\n".join(f"{k * 0.02!r}," + ",".join([value] * 17) for k in range(n))


def test_csv_round_trip_is_exact(tmp_path):
    m = sample()
    # arbitrary floats (not round numbers) must survive the shortest round-trip form exactly
    m2 = Motion("s", m.t, m.q + np.random.default_rng(0).normal(0, 1e-3, m.q.shape), clip=True)
    assert not np.array_equal(m2.q, m.q)
    for mot in (m, m2):
        p = mot.save_csv(tmp_path / "x.csv")
        back = load_motion(p, name="s")
        assert np.array_equal(back.q, mot.q) and np.array_equal(back.t, mot.t)
        assert back.joint_names == JOINT_NAMES


def test_attributes():
    m = sample()
    assert m.t.shape == (20,) and m.q.shape == (20, 17)
    assert m.rate_hz == pytest.approx(50.0)
    assert m.name == "s"


def test_bom_accepted(tmp_path):
    p = write(tmp_path, "\ufeff" + HEADER + "\n" + rows())
    assert len(load_motion(p)) == 5


@pytest.mark.parametrize("text, match", [
    ("", "empty file"),
    ("\n\n", "empty file"),
    (HEADER.replace(",", ";") + "\n" + rows().replace(",", ";"), "wrong delimiter ';'"),
    (HEADER.replace(",", "\t") + "\n" + rows().replace(",", "\t"), "wrong delimiter '\\\\t'"),
    (HEADER.replace(",r_ankle_roll", "") + "\n" + rows().replace(",0.0\n", "\n"), r"missing joint columns \['r_ankle_roll'\]"),
    (HEADER.replace("neck_yaw", "tail") + "\n" + rows(), r"line 1, column 2 \('tail'\): unknown joint 'tail'"),
    (HEADER.replace("l_knee", "l_elbow") + "\n" + rows(), r"column 11 \('l_elbow'\): duplicate joint column"),
    (HEADER + "\n" + rows().replace("0.0,0.0\n0.02", "0.0,0.0,0.0\n0.02", 1), "line 2: expected 18 cells, got 19"),
    (HEADER + "\n" + rows(2) + "\n0.04," + ",".join(["0.0"] * 16 + ["abc"]), r"line 4, column 18 \('r_ankle_roll'\): not a number: 'abc'"),
    (HEADER + "\n" + rows(2) + "\n0.04," + ",".join(["nan"] + ["0.0"] * 16), r"line 4, column 2 \('neck_yaw'\): nan is not a finite"),
    (HEADER + "\n" + rows(2) + "\n0.04," + ",".join(["0.0"] * 5 + ["inf"] + ["0.0"] * 11), "inf is not a finite"),
    (HEADER + "\n" + "0.0," + ",".join(["0.0"] * 17), "at least 2 frames"),
    (HEADER + "\n" + "0.0," + ",".join(["0"] * 17) + "\n0.0," + ",".join(["0"] * 17), "line 3, column time_s: times must increase"),
    (HEADER + "\n" + "\n".join(f"{t}," + ",".join(["0"] * 17) for t in (0.0, 0.02, 0.04, 0.07, 0.09)), "line 5, column time_s: irregular sampling"),
    (HEADER + "\n" + rows(2) + "\n0.04," + ",".join(["0.0"] * 9 + ["99.0"] + ["0.0"] * 7), r"line 4, column 11 \('l_knee'\): l_knee = 99 deg is outside"),
    ("time,neck_yaw\n0,0\n", "first column must be 'time_s'"),
])
def test_bad_csv_is_rejected_naming_file_line_column(tmp_path, text, match):
    p = write(tmp_path, text, name="bad.csv")
    with pytest.raises(MotionFormatError, match=match) as err:
        load_motion(p)
    assert "bad.csv" in str(err.value)


def test_extra_joint_column(tmp_path):
    text = "time_s," + ",".join(JOINT_NAMES[:5]) + "\n0.0,0,0,0,0,0\n0.02,0,0,0,0,0\n"
    p = write(tmp_path, text)
    with pytest.raises(MotionFormatError, match="missing joint columns"):
        load_motion(p)
    m = load_motion(p, joints=None)
    assert m.joint_names == JOINT_NAMES[:5]
    with pytest.raises(MotionFormatError, match=r"extra joint columns \['l_elbow', 'r_shoulder_pitch'\]"):
        load_motion(p, joints=JOINT_NAMES[:3])


def test_not_utf8_and_missing(tmp_path):
    p = tmp_path / "latin.csv"
    p.write_bytes(b"time_s,neck_yaw\n0,\xff\n")
    with pytest.raises(MotionFormatError, match="not UTF-8"):
        load_motion(p)
    with pytest.raises(MotionFormatError, match="cannot read"):
        load_motion(tmp_path / "nope.csv")


def test_clip_instead_of_error(tmp_path):
    p = write(tmp_path, HEADER + "\n" + rows(2) + "\n0.04," + ",".join(["0.0"] * 9 + ["99.0"] + ["0.0"] * 7))
    m = load_motion(p, clip=True)
    assert m.column("l_knee")[-1] == pytest.approx(54.2)


def test_constructor_validates():
    t = np.arange(5) / 50
    with pytest.raises(MotionFormatError, match="shape"):
        Motion("x", t, np.zeros((5, 16)))
    with pytest.raises(MotionFormatError, match="neck_yaw is nan"):
        Motion("x", t, np.full((5, 17), np.nan))
    with pytest.raises(MotionFormatError, match="unknown joint"):
        Motion("x", t, np.zeros((5, 1)), ["wrist"])
    with pytest.raises(MotionFormatError, match="at least 2"):
        Motion("x", t[:1], np.zeros((1, 17)))


def test_resample_select_slice_mirror():
    m = sample(T=51)
    r = m.resample(10.0)
    assert r.rate_hz == pytest.approx(10.0) and r.duration == pytest.approx(1.0)
    np.testing.assert_allclose(r.column("l_shoulder_pitch"), np.linspace(0, 90, 11))
    s = m.select(["l_knee", "l_shoulder_pitch"])
    assert s.joint_names == ("l_knee", "l_shoulder_pitch") and s.q.shape == (51, 2)
    sl = m.slice(0.2, 0.4)
    assert sl.t[0] == pytest.approx(0.2) and sl.t[-1] == pytest.approx(0.4)
    mm = m.mirror()
    np.testing.assert_allclose(mm.column("r_shoulder_pitch"), -m.column("l_shoulder_pitch"))
    np.testing.assert_allclose(mm.column("r_knee"), -m.column("l_knee"))
    np.testing.assert_allclose(mm.mirror().q, m.q)
    with pytest.raises(KeyError):
        m.select(["nope"])
    with pytest.raises(ValueError, match="positive"):
        m.resample(0)
