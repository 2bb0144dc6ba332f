"""The reuse of real performances, mechanism by mechanism, on motions of the tests' own making: where a
rhythmic motion starts, the phase map, the shape check, the check of the imitator's own work, the
primitive's warp, the variation generators and the natural-variation report."""

import numpy as np
import pytest

from imitlab import JOINT_NAMES, Imitator
from imitlab import variation as V
from imitlab.alignment import aligned_residual, banded_dtw, cyclic_lag, moving_average, refine, state_bounds, state_map
from imitlab.config import ImitatorConfig
from imitlab.dmp import PrimitiveData, fit_primitives, rollout
from imitlab.errors import ConfigError
from imitlab.motion import Motion

RATE = 50.0
MOVING = ("l_shoulder_pitch", "r_shoulder_roll", "l_elbow")


def _shape(u):
    """A swing with a pause and a double beat: one period over u in [0, 1) (and no shorter one)."""
    return 40 * np.sin(np.pi * u) ** 2 + 25 * np.clip(np.sin(4 * np.pi * u), 0, None)


def made_up(name="X", seconds=5.6, warp=None, scale=1.0):
    """A motion of the tests' own: three joints swing (each its own shape), the rest stand still."""
    t = np.arange(int(round(seconds * RATE))) / RATE
    u = t / seconds if warp is None else warp(t / seconds)
    q = np.zeros((len(t), len(JOINT_NAMES)))
    q[:, JOINT_NAMES.index("l_shoulder_pitch")] = 20 + scale * _shape(u)
    q[:, JOINT_NAMES.index("r_shoulder_roll")] = -(10 + scale * 60 * np.sin(np.pi * u) ** 4)
    q[:, JOINT_NAMES.index("l_elbow")] = -(5 + scale * 30 * (1 - np.cos(2 * np.pi * u)) / 2)
    q += np.random.default_rng(abs(hash(name)) % 2**32).normal(0, 0.1, q.shape)
    return Motion(name, t, q, clip=True)


@pytest.fixture(scope="module")
def learned():
    """The defaults and the paper's method, each having learned the made-up motion."""
    out = {}
    for preset, cfg in (("defaults", ImitatorConfig()), ("paper", ImitatorConfig.paper())):
        im = Imitator(cfg)
        im.imitate(made_up(), "X")
        out[preset] = im
    return out


def _reuse(im, motion):
    """Imitate on a copy of the knowledge: per moving joint, (reused, error, source)."""
    base = im.knowledge.copy()
    try:
        r = im.imitate(motion, "Y")
        return {j: (not r.joints[j].learned, r.joints[j].error_deg, r.joints[j]) for j in MOVING}
    finally:
        im.knowledge = base


# -- alignment (pure functions) --------------------------------------------------------------------
def test_cyclic_lag_finds_where_a_rolled_signal_starts():
    u = np.arange(100) / 100
    r = _shape(u)[None]
    for k in (0, 7, 25, 73):
        a = np.roll(r, -k, axis=1)  # a_t = r_(t + k)
        assert cyclic_lag(a, r).tolist() == [k]
    flat = np.zeros((1, 100))
    assert cyclic_lag(flat, r).tolist() == [0]  # nothing to correlate: no lag


def test_state_bounds_and_map_follow_a_left_to_right_path():
    path_a = np.array([[0, 0, 1, 1, 1, 2, 2, 2]])
    path_r = np.array([[0, 1, 1, 2]])
    assert state_bounds(path_a, 3).tolist() == [[0, 2, 5, 8]]
    assert state_bounds(np.array([[0, 0, 2, 2]]), 3).tolist() == [[0, 2, 2, 4]]  # a skipped state starts with the next
    m = state_map(path_a, path_r, 3, [0, 2, 5, 8, 3.5])
    np.testing.assert_allclose(m, [[0, 1, 3, 4, 2]])


def test_moving_average_keeps_a_line_straight():
    x = np.linspace(-3, 7, 41)[None]
    np.testing.assert_allclose(moving_average(x, 7), x, atol=1e-12)


def test_the_phase_map_recovers_a_known_warp():
    """A made-up swing shown with a smooth uneven tempo: refined from a rough map, the phase map finds
    the warp within two and a half frames (0.05 s) wherever the swing moves (where it rests any frame fits), and
    the residual of the aligned copy is small."""
    L = 280
    u = np.arange(L) / L
    w = u + 0.04 * np.sin(2 * np.pi * u)  # recog's phase each frame of A shows
    r = _shape(u)[None]
    a = 0.8 * _shape(w)[None] + 3.0  # smaller, moved, and warped
    rough = (np.round(w * 20) / 20 * L)[None]  # the recogniser's map: state resolution (20 states)
    phase = refine(a, r, rough, RATE)
    moving = np.abs(np.gradient(_shape(w))) > 0.1 * np.abs(np.gradient(_shape(w))).max()
    assert moving.mean() > 0.6 and np.abs(phase - w * L)[0, moving].max() < 2.5
    res, err, gain = aligned_residual(a, r, phase)
    assert res[0] < 0.05 and gain[0] == pytest.approx(0.8, abs=0.03)
    res_u, _, _ = aligned_residual(a, r, (u * L)[None])  # the constant tempo: much worse
    assert res_u[0] > 3 * res[0]


def test_aligned_residual_refuses_an_unrelated_shape_and_ignores_noise():
    L = 280
    u = np.arange(L) / L
    r = _shape(u)[None]
    other = (30 * np.sign(np.sin(6 * np.pi * u)))[None]
    assert aligned_residual(other, r, (u * L)[None])[0][0] > 0.5
    noisy = r + np.random.default_rng(0).normal(0, 1.0, r.shape)
    assert aligned_residual(noisy, r, (u * L)[None], smooth=5)[0][0] < aligned_residual(noisy, r, (u * L)[None])[0][0]


def test_banded_dtw_stays_in_its_band_and_prefers_small_steps_on_ties():
    r = np.zeros((1, 50))  # every path costs the same: the smallest steps win, from the band's centre
    a = np.zeros((1, 20))
    centre = np.arange(20, dtype=float)[None] * 2
    path = banded_dtw(a, r, centre, half=3)
    assert np.all(np.abs(path - centre) <= 3) and np.all(np.diff(path) >= 0)


# -- the primitive's warp --------------------------------------------------------------------------
def test_a_warp_of_zero_is_no_warp_and_a_constant_warp_is_a_phase_shift(tmp_path):
    y = _shape(np.arange(282) / 282)[:, None]
    xi = fit_primitives(y, 1 / RATE, 100)[0]
    plain = rollout([xi.replace(t0=1e-12)], 282, 1 / RATE)  # (the shifted path with no shift)
    zero = rollout([xi.replace(warp=np.zeros(56))], 282, 1 / RATE)
    np.testing.assert_allclose(zero, plain, atol=1e-9)
    shifted = rollout([xi.replace(t0=0.3)], 282, 1 / RATE)
    const = rollout([xi.replace(warp=np.full(56, 0.3))], 282, 1 / RATE)
    np.testing.assert_allclose(const, shifted, atol=1e-9)
    back = PrimitiveData.from_arrays(xi.replace(warp=np.linspace(0, 0.1, 56)).to_arrays())
    np.testing.assert_array_equal(back.warp, np.linspace(0, 0.1, 56))
    assert PrimitiveData.from_arrays(xi.to_arrays()).warp is None


# -- the imitator on motions of the tests' own making ----------------------------------------------
def test_a_cycle_started_elsewhere_is_reused_from_any_start_and_not_by_the_papers_method(learned):
    shifted = V.cyclic_shift(made_up("S"), 0.3)
    got = _reuse(learned["defaults"], shifted)
    assert all(r and e <= 4.0 for r, e, _ in got.values()), got
    assert any(jr.steps.get("start_lag") for _, _, jr in got.values())
    paper = _reuse(learned["paper"], shifted)
    assert not all(r for r, _, _ in paper.values())


@pytest.mark.parametrize("make", [lambda m: V.rest_before(m, 0.2), lambda m: V.uneven_tempo(m, 0.05),
                                  lambda m: V.tempo_amplitude(m, 1.3, 0.8)],
                         ids=["late start", "uneven", "faster smaller"])
def test_the_phase_follows_the_alignment(learned, make):
    """A late start, an uneven tempo, a faster and smaller copy: reused within 4°; where time does not run
    uniformly, closer with the phase along the alignment than with the constant tempo of eq. 14 (which is
    exact for a uniform change)."""
    m = make(made_up("V"))
    got = _reuse(learned["defaults"], m)
    assert all(r and e <= 4.0 for r, e, _ in got.values()), {j: (r, e) for j, (r, e, _) in got.items()}
    im = learned["defaults"]
    tempo = Imitator(im.config.replace(phase="tempo", verify=False), knowledge=im.knowledge.copy())
    const = _reuse(tempo, m)
    if len(m) != round(len(made_up("V")) / 1.3):
        assert sum(e for _, e, _ in got.values()) < sum(e for _, e, _ in const.values())


def test_an_unrelated_motion_is_refused_by_the_shape_check(learned):
    """Each joint of another made-up motion visits the learned joints' elements in their order, in
    another shape: the shape check refuses it where Th alone would not."""
    def other(t, u):
        two_pulses = (np.abs(u - 0.2) < 0.07) | (np.abs(u - 0.75) < 0.07)
        return np.column_stack([20 + 60 * (u > 0.5), -(10 + 60 * two_pulses), -(5 + 30 * ((3 * u) % 1))])
    base = made_up("W")
    t = base.t
    q = base.q.copy()
    q[:, [JOINT_NAMES.index(j) for j in MOVING]] = moving_average(other(t, t / t[-1]).T, 9).T
    m = Motion("W", t, q, clip=True)
    im = learned["defaults"]
    got = _reuse(im, m)
    assert not any(r for r, _, _ in got.values())
    refused = [jr for _, _, jr in got.values() if jr.steps.get("shape_residual", 0) > im.config.shape_tolerance]
    assert refused  # (a joint may also fail Th outright)


def test_the_imitator_checks_its_own_work():
    """With a tolerance below what a modification achieves, familiar joints are learned instead and the
    result says so; without the check they are modified."""
    im = Imitator(tolerance_deg=0.01)
    im.imitate(made_up(), "X")
    r = im.imitate(V.tempo_amplitude(made_up("Z"), 1.2, 0.9), "Z")
    for j in MOVING:
        jr = r.joints[j]
        assert jr.learned and jr.steps["rejected_modification"]["error_deg"] > 0.01
    im = Imitator(tolerance_deg=0.01, verify=False)
    im.imitate(made_up(), "X")
    r = im.imitate(V.tempo_amplitude(made_up("Z"), 1.2, 0.9), "Z")
    assert all(not r.joints[j].learned for j in MOVING)


def test_alignment_of_any_pair_changes_nothing(learned):
    im = learned["defaults"]
    size = im.knowledge.size
    al = im.alignment(V.cyclic_shift(made_up("S"), 0.25), "l_shoulder_pitch", "X")
    assert {"log_p", "lag", "phase", "shape_residual"} <= set(al) and al["lag"] != 0
    assert al["shape_residual"] < 0.2 and im.knowledge.size == size


# -- the variation generators ----------------------------------------------------------------------
def test_variations_do_what_they_say():
    m = made_up()
    late = V.rest_before(m, 0.2)
    assert len(late) == len(m) + 10 and np.array_equal(late.q[:10], np.repeat(m.q[:1], 10, 0))
    assert len(V.rest_after(m, 0.1)) == len(m) + 5
    np.testing.assert_array_equal(V.cyclic_shift(m, 0.25).q, np.roll(m.q, -round(0.25 * len(m)), axis=0))
    np.testing.assert_allclose(V.uneven_tempo(m, 0.0).q, m.q, atol=1e-9)
    assert len(V.resample(m, 25)) == round(len(m) / 2) and V.resample(m, 25).rate_hz == pytest.approx(25)
    np.testing.assert_allclose(V.offset(m, 5).q[:, 0], np.clip(m.q[:, 0] + 5, -68.3, 68.3), atol=1e-9)
    a, b = V.sensor_noise(m, 1.0, seed=3), V.sensor_noise(m, 1.0, seed=3)
    assert np.array_equal(a.q, b.q) and 0.8 < np.std(a.q - m.q) < 1.2
    r1, r2, r3 = V.random_motion(5), V.random_motion(5), V.random_motion(6)
    n = min(len(r1), len(r3))
    assert np.array_equal(r1.q, r2.q) and not np.array_equal(r1.q[:n], r3.q[:n])
    moving = [j for j in JOINT_NAMES if np.ptp(r1.column(j)) >= 10]
    assert 2 <= len(moving) <= 15
    for bad in (lambda: V.rest_before(m, -1), lambda: V.uneven_tempo(m, 0.5), lambda: V.resample(m, float("nan")),
                lambda: V.tempo_amplitude(m, 0, 1), lambda: V.sensor_noise(m, "x")):
        with pytest.raises(ConfigError):
            bad()


# -- the report ------------------------------------------------------------------------------------
def test_natural_variants_counts_and_the_threshold_curve():
    from imitlab.experiments import natural_variants, threshold_curve

    M = {"X": made_up("X"), "Q": made_up("Q", scale=0.5)}
    rep = natural_variants(M, order="XQ", variants=[("late", "rest_before", {"seconds": 0.2})], n_random=2,
                           leave_one_out=False)
    row = rep["variants"][0]
    assert row["driving"] == 6 and row["familiar"] == row["reused"] + row["rejected"]
    assert row["familiar"] + row["missed"] == row["driving"]
    assert all(e <= 4.0 for e in row["reused_errors_deg"].values())
    assert rep["random"]["driving"] >= 2
    curve = threshold_curve(rep, [-1000, -100, -10])
    shares = [c["variants"] for c in curve]
    assert shares == sorted(shares, reverse=True)  # a higher Th accepts less
    assert curve[1]["variants"] == pytest.approx(row["familiar"] / row["driving"])


def test_rolled_rows_is_np_roll_row_by_row():
    from imitlab.alignment import rolled_rows

    rng = np.random.default_rng(3)
    for _ in range(100):
        K, n = int(rng.integers(1, 5)), int(rng.integers(1, 40))
        X = rng.integers(0, 10, (K, n))
        shifts = rng.integers(-3 * n, 3 * n + 1, K)
        want = np.stack([np.roll(x, k) for x, k in zip(X, shifts, strict=True)])
        np.testing.assert_array_equal(rolled_rows(X, shifts), want)
