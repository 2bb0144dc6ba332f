"""The seven instructed motions: present, within the servos' speed, performed upright, regenerated
bit for bit, and consistent with the paper's Table II under the faithful recognition settings."""

import filecmp
import math

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.gymnastics import EXERCISES, driving_joints, load_gymnastics, make_all, targets
from imitlab.paper import TABLE2
from imitlab.paths import data_dir
from imitlab.robot import load_model
from imitlab.sim import UPRIGHT_MAX_TILT_DEG, UPRIGHT_MIN_HEIGHT, physics_check

README = data_dir() / "README.md"
#: The KRS-788HV's speed cap as the model states it (7.48 rad/s = 428.6 deg/s).
SERVO_MAX_DEG_S = math.degrees(float(load_model().numeric("servo_max_velocity").data[0]))

#: The paper's Table II (imitlab.JOINT_NAMES order), motions A-G.
PAPER_TABLE2 = TABLE2
#: The recognition settings the reconstruction is made for: imitlab's defaults (the Viterbi path ends
#: in S_N and the emission floor is only a numerical guard; N = 20, N_q = 10, Th = -100).
FAITHFUL = {}


@pytest.fixture(scope="module")
def M():
    return load_gymnastics()


def test_seven_files_load(M):
    assert sorted(M) == list("ABCDEFG")
    for s, m in M.items():
        assert m.duration >= 4.0, s
        assert m.joint_names == JOINT_NAMES
        assert m.rate_hz == pytest.approx(50.0)


def test_servo_speed_cap_is_the_facts_value():
    assert SERVO_MAX_DEG_S == pytest.approx(428.6, abs=0.1)


@pytest.mark.parametrize("s", list("ABCDEFG"))
def test_every_joint_within_the_servo_speed(M, s):
    m = M[s]
    speed = np.abs(np.diff(m.q, axis=0)) * m.rate_hz  # frame differences at 50 Hz, deg/s
    worst = speed.max(axis=0)
    too_fast = {j: round(float(v), 1) for j, v in zip(m.joint_names, worst, strict=True) if v > SERVO_MAX_DEG_S}
    assert not too_fast, f"{s} moves faster than {SERVO_MAX_DEG_S:.1f} deg/s: {too_fast}"
    # the choreography itself, not only the lagging servos, keeps within the cap
    tgt = targets(s, rate_hz=m.rate_hz)
    assert (np.abs(np.diff(tgt.q, axis=0)) * m.rate_hz).max() < SERVO_MAX_DEG_S, s


@pytest.mark.parametrize("s", list("ABCDEFG"))
def test_targets_pass_through_the_keyframes_and_start_and_end_at_rest(s):
    ex = EXERCISES[s]
    beat = 60.0 / 96.0
    rate = 1600.0  # every keyframe (quarter counts at 96 bpm) falls on a sample
    tgt = targets(s, rate_hz=rate)
    for count, pose in ex.keyframes:
        k = int(round(count * beat * rate))
        assert tgt.t[k] == pytest.approx(count * beat)
        want = np.array([pose.get(j, 0.0) for j in JOINT_NAMES])
        np.testing.assert_allclose(tgt.q[k], want, atol=1e-9, err_msg=f"{s} count {count}")
    v = np.diff(tgt.q, axis=0) * rate
    assert np.abs(v[0]).max() < 5.0 and np.abs(v[-1]).max() < 5.0, s  # no jump in speed at either end


def test_unknown_easing_is_rejected():
    with pytest.raises(ValueError, match="easing"):
        type(EXERCISES["A"])("X", "", "", "", EXERCISES["A"].keyframes, easing="linear")


def test_driving_joints_listed_in_readme_move(M):
    text = README.read_text(encoding="utf-8")
    for s, m in M.items():
        dj = driving_joints(s)
        assert dj, s
        row = f"| {s} | {EXERCISES[s].japanese} |"
        line = next(ln for ln in text.splitlines() if ln.startswith(row))
        for j in dj:
            assert j in line, (s, j)
            assert m.column(j).max() - m.column(j).min() >= 8.0, (s, j)
        for j in set(JOINT_NAMES) - set(dj):
            assert j not in line.split("|")[6], (s, j)


def test_readme_keyframe_tables_match_the_choreography():
    text = README.read_text(encoding="utf-8")
    for s, ex in EXERCISES.items():
        section = text.split(f"**{s}** ({ex.japanese}")[1].split("\n\n", 2)[1]
        rows = [ln for ln in section.splitlines() if ln.startswith("| ") and not ln.startswith("| count")]
        assert len(rows) == len(ex.keyframes), s
        for (count, pose), row in zip(ex.keyframes, rows, strict=True):
            assert float(row.split("|")[1]) == pytest.approx(count), (s, row)
            for j, v in pose.items():
                if abs(v) > 1e-9:
                    assert f"{j} {round(v, 2):g}" in row, (s, count, j)


@pytest.mark.parametrize("s", list("ABCDEFG"))
def test_performed_upright_in_physics(M, s):
    res = physics_check(M[s])
    assert res.torso_height.min() > UPRIGHT_MIN_HEIGHT, s
    assert res.tilt_deg.max() < UPRIGHT_MAX_TILT_DEG, s
    assert res.tracking_error_deg < 2.0, s  # the servos follow the recording


@pytest.mark.slow
@pytest.mark.precision
def test_regenerating_gives_identical_bytes(tmp_path):
    """Two regenerations on this machine give the same bytes; against the committed files (made on
    another machine, whose vector units may change the last bits of a sine or a product) every angle
    agrees within two units of the last written digit (0.001°)."""
    from imitlab.motion import load_motion

    for run in ("first", "second"):
        report = make_all(tmp_path / run)
        for s in EXERCISES:
            assert report[s]["upright"], (run, s)
    for s in EXERCISES:
        assert filecmp.cmp(tmp_path / "first" / f"{s}.csv", tmp_path / "second" / f"{s}.csv", shallow=False), s
        made = load_motion(tmp_path / "first" / f"{s}.csv")
        kept = load_motion(data_dir() / "radio_gymnastics" / f"{s}.csv")
        assert made.q.shape == kept.q.shape and made.joint_names == kept.joint_names, s
        np.testing.assert_allclose(made.t, kept.t, rtol=0, atol=1e-9, err_msg=s)
        np.testing.assert_allclose(made.q, kept.q, rtol=0, atol=0.002, err_msg=s)


@pytest.fixture(scope="module")
def faithful_table2(M):
    from imitlab.experiments import table2

    return table2(M, **FAITHFUL)


@pytest.mark.slow
@pytest.mark.precision
def test_table2_pattern_under_faithful_recognition(faithful_table2):
    t = faithful_table2
    assert t["learning_cost"]["A"] == 17
    assert 50 <= t["total_cost"] <= 64
    agree = sum(t["table"][m][j] == PAPER_TABLE2[m][j] for m in "ABCDEFG" for j in range(17))
    assert agree >= 100, agree
    cell = {(m, j + 1): t["table"][m][j] for m in "ABCDEFG" for j in range(17)}
    # C's legs are A's; D learns 3, 6, 8, 9, 12, 13, 14, 17 (G's feet and arms sit near the shape check's
    # tolerance against D's and A's: data/motions/README.md)
    assert all(cell["C", j] == "A->C" for j in range(8, 18))
    assert all(cell["D", j] == "D" for j in (3, 6, 8, 9, 12, 13, 14, 17))
    assert all(cell["G", j] in ("G", "A->G", "D->G") for j in (2, 5, 8, 12, 13, 17))


@pytest.mark.slow
@pytest.mark.precision
def test_modified_driving_joints_within_fig7s_bound(faithful_table2):
    modified = [f for f in faithful_table2["fig7"] if f["modified"]]
    assert modified
    worst = max(modified, key=lambda f: f["error_deg"])
    assert worst["error_deg"] <= 4.0, worst


@pytest.mark.slow
def test_imitative_motions_stand_and_keep_the_servo_speed(faithful_table2):
    from imitlab.experiments import physics_column

    col = physics_column(faithful_table2["results"])
    assert sorted(col) == list("ABCDEFG")
    for s, r in col.items():
        assert r["min_height_m"] > UPRIGHT_MIN_HEIGHT and r["max_tilt_deg"] < UPRIGHT_MAX_TILT_DEG, (s, r)
    for r in faithful_table2["results"]:
        assert (np.abs(np.diff(r.motion.q, axis=0)) * r.motion.rate_hz).max() < SERVO_MAX_DEG_S, r.name


@pytest.mark.slow
def test_a_motion_imitated_twice_costs_nothing_the_second_time(M):
    from imitlab.imitator import Imitator

    im = Imitator(**FAITHFUL)
    for s in "ABCDEFG":
        im.imitate(M[s], s)
    assert {s: im.imitate(M[s], f"{s}_again").learning_cost for s in "ABCDEFG"} == dict.fromkeys("ABCDEFG", 0)


def time_aligned_rms(src, dst, joint):
    """RMS of dst − src after resampling src's period onto dst's frames (both are one period)."""
    x, y = src.column(joint), dst.column(joint)
    xs = np.interp(np.arange(len(y)) / len(y), np.arange(len(x)) / len(x), x, period=1.0)
    return float(np.sqrt(np.mean((xs - y) ** 2)))


@pytest.mark.slow
def test_reused_moving_joints_are_similar_motions_not_copies(M, faithful_table2):
    """Issue 17: wherever Table II reuses a joint that moves (choreographed range >= 1 deg), the
    instructed trajectory differs from its source's by at least 1 deg RMS, time-aligned: a similar
    motion that needs real modification, not a copy of earlier choreography."""
    from imitlab.imitator import Decision
    reuses = []
    for m, cells in faithful_table2["table"].items():
        tgt = targets(m, rate_hz=50.0)
        for k, cell in enumerate(cells):
            d = Decision.parse(cell)
            j = JOINT_NAMES[k]
            if d.learned or np.ptp(tgt.column(j)) < 1.0:
                continue
            reuses.append((m, j, d.source, time_aligned_rms(M[d.source], M[m], j)))
    assert len(reuses) >= 8, reuses
    copies = [r for r in reuses if r[3] < 1.0]
    assert not copies, copies


@pytest.mark.precision
def test_pchip_targets_equal_scipys_pchip():
    """gymnastics' own PCHIP (so that the CLI need not import scipy.interpolate) is scipy's, with
    the end slopes at rest, on C's keyframes and on random ones with flat stretches."""
    import numpy as np
    from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

    from imitlab import gymnastics as g
    from imitlab.joints import JOINT_NAMES

    ex = g.EXERCISES["C"]
    beat = 60.0 / g.TEMPO_BPM
    kt = np.array([c * beat for c, _ in ex.keyframes])
    kq = np.array([[pose.get(n, 0.0) for n in JOINT_NAMES] for _, pose in ex.keyframes])
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.random(12) + 0.1)
    y = rng.normal(size=(12, 5))
    y[4] = y[5]
    for xs, ys in ((kt, kq), (x, y)):
        t = np.linspace(xs[0], xs[-1], 777)
        slopes = PchipInterpolator(xs, ys, axis=0).derivative()(xs)
        slopes[[0, -1]] = 0.0
        np.testing.assert_allclose(g._pchip_at_rest(xs, ys, t), CubicHermiteSpline(xs, ys, slopes, axis=0)(t),
                                   rtol=0, atol=1e-9)
