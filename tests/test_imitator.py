"""The imitation system on the Radio Gymnastics motions and on bad input."""

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.gymnastics import driving_joints, load_gymnastics
from imitlab.imitator import Imitator, motion_error
from imitlab.joints import JOINT_LIMITS_DEG
from imitlab.knowledge import KnowledgeError, MotionKnowledge
from imitlab.motion import Motion


@pytest.fixture(scope="module")
def M():
    return load_gymnastics()


def stretched(m, k=1.3, amp=0.9, name="S"):
    t2 = np.arange(int(len(m) * k)) / m.rate_hz
    q2 = np.column_stack([np.interp(t2 / k, m.t, m.q[:, j]) for j in range(m.q.shape[1])])
    mean = q2.mean(0)
    return Motion(name, t2, mean + amp * (q2 - mean), m.joint_names, clip=True)


def test_learned_joints_recognise_their_own_motion(M):
    """Learning stores a λ that finds its own observation familiar (what makes a repeat cost 0) and a
    ξ that reproduces the joint (eq. 16 < 0.5°), for every joint of every motion."""
    for s in "ABCDEFG":
        im = Imitator()
        r = im.imitate(M[s])
        assert im.knowledge.size == sum(d.learned for d in r.decisions.values())
        _, O = im.observe(M[s])
        for k, j in enumerate(JOINT_NAMES):
            entry = im.knowledge.db_k[j][s]
            np.testing.assert_array_equal(entry.observations, O[:, k])
            assert entry.symbol.score(O[:, k]) >= im.config.threshold, (s, j)
            assert r.errors_deg[j] < 0.5, (s, j)
        assert r.motion.q.shape == M[s].q.shape


def test_judge_breaks_ties_by_learning_order():
    from imitlab.config import ImitatorConfig
    from imitlab.imitator import decide, judge
    c = ImitatorConfig.paper(threshold=-100)
    best, score, familiar = judge([[-50.0, -20.0, -20.0], [-150.0, -101.0, -np.inf], [np.nan, -100.0, -99.0]], c)
    assert best.tolist() == [1, 1, 2] and familiar.tolist() == [True, False, True]
    assert score.tolist() == [-20.0, -101.0, -99.0]
    assert decide(familiar, c).tolist() == [False, True, False]
    best, score, familiar = judge(np.empty((2, 0)), c)  # nothing known: learn
    assert familiar.tolist() == [False, False] and decide(familiar, c).all()


@pytest.mark.parametrize("s", list("ABCDEFG"))
def test_same_motion_twice_costs_nothing(M, s):
    im = Imitator()
    first = im.imitate(M[s])
    second = im.imitate(M[s], f"{s}2")
    assert second.learning_cost == 0
    assert all(d.source == s and d.target == f"{s}2" and not d.learned for d in second.decisions.values())
    for j in JOINT_NAMES:
        assert second.errors_deg[j] <= first.errors_deg[j] + 1.0, j


@pytest.mark.parametrize("preset", ["defaults", "paper"])
def test_unrelated_motion_then_driving_joints_learned(M, preset):
    """C's arm circles after A's stretch are learned; and, at the defaults, a made-up exercise after A–G
    (its driving joints resemble none).  The paper's HMM alone calls a small wiggle of a joint familiar to
    a still one (one element wide): the shape check is what refuses it."""
    from imitlab.config import ImitatorConfig
    from imitlab.variation import random_motion

    im = Imitator(ImitatorConfig.paper() if preset == "paper" else ImitatorConfig())
    for s in "ABCDEFG":
        im.imitate(M[s])
    for seed in (3, 4) if preset == "defaults" else ():
        m = random_motion(seed)
        r = im.imitate(m)
        driving = [j for j in m.joint_names if np.ptp(m.column(j)) >= 10]
        assert len(driving) >= 5
        assert all(r.joints[j].learned for j in driving), [(j, r.joints[j].score) for j in driving]
    im = Imitator(ImitatorConfig.paper() if preset == "paper" else ImitatorConfig())
    im.imitate(M["A"])
    r = im.imitate(M["C"])
    for j in ("l_shoulder_pitch", "r_shoulder_pitch", "l_shoulder_roll", "r_shoulder_roll"):
        assert r.joints[j].learned, (j, r.log_likelihoods[j])


def test_stretched_scaled_copy_is_recognised_and_modified(M):
    """1.3x slower, 0.9x the amplitude: most driving joints are recognised as the original and
    modified with a mean error within 4 deg.  (Big arm swings scaled by 0.9 move into other motion
    elements and score below Th; those are learned and counted here.)"""
    recognised, total, errs = 0, 0, []
    for s in "ABCDEFG":
        im = Imitator()
        im.imitate(M[s])
        r = im.imitate(stretched(M[s]))
        for j in driving_joints(s):
            total += 1
            if not r.joints[j].learned:
                recognised += 1
                assert r.notation[j] == f"{s}->S"
                errs.append(r.errors_deg[j])
    assert recognised / total > 0.5, (recognised, total)  # "most" (docs/results.md gives the share)
    assert np.mean(errs) <= 4.0


def test_modify_many_is_modify_joint_by_joint(M):
    """The batched modifying part (one rollout, one dense rollout per period, one decode) gives what
    :func:`modify` gives joint by joint, for every joint of a stretched copy modified from two
    different learned motions (two periods, sources interleaved), phase shifts and steps included."""
    from imitlab.imitator import modify, modify_many, observe

    learned = {x: Imitator() for x in "AB"}  # each alone: every joint learned
    for x, one in learned.items():
        one.imitate(M[x])
    im = learned["A"]
    m = stretched(M["A"])
    pos, O = observe(m, im.config, im.elements)
    entries = [learned["AB"[k % 2]].knowledge.db_k[j]["AB"[k % 2]] for k, j in enumerate(JOINT_NAMES)]
    paths = [e.symbol.decode(O[:, k])[1] for k, e in enumerate(entries)]
    duration = len(m) / m.rate_hz
    batch = modify_many(entries, paths, len(O), JOINT_NAMES, im.config, im.elements,
                        pos=[pos[:, k] for k in range(len(JOINT_NAMES))], duration_s=duration)
    assert len(batch) == len(JOINT_NAMES)
    shifted = 0
    for k, (e, j) in enumerate(zip(entries, JOINT_NAMES, strict=True)):
        xi, steps = modify(e, paths[k], len(O), j, im.config, im.elements, pos=pos[:, k], duration_s=duration)
        xb, sb = batch[k]
        # a rollout of many ξ may sum in another order: equal to the last float digits, same choices
        assert (xb.tau, xb.t0) == (xi.tau, xi.t0), j
        np.testing.assert_allclose(xb.r0, xi.r0, rtol=1e-9, err_msg=j)
        np.testing.assert_allclose(xb.y_m, xi.y_m, rtol=0, atol=1e-9, err_msg=j)
        np.testing.assert_array_equal(xb.weights, xi.weights)
        assert sb.keys() == steps.keys()
        np.testing.assert_array_equal(sb["states"], steps["states"])
        for key in ("pos_recog", "E", "D", "offset"):
            np.testing.assert_allclose(sb[key], steps[key], rtol=0, atol=1e-9, err_msg=f"{j} {key}")
        shifted += xi.t0 != 0
    assert shifted > 0  # the phase alignment moved some joints, so its batching is exercised
    assert modify_many([], [], len(O), [], im.config, im.elements) == []


def test_amplitude_through_r0_follows_the_copy(M):
    """Beyond eq. 12 (``amplitude="observed"``, the default): r0 follows A's spread against recog's.  A
    0.8× smaller copy of B gets r0 ≈ 0.8 and a 1.2× larger one r0 ≈ 1.2 on the modified driving
    joints that stay inside their range, and both are modified closer than with r0 kept (eq. 12 as
    printed) or from the quantised spread (``"spread"``)."""
    errs = {}
    for amp in (0.8, 1.2):
        for mode in ("keep", "spread", "observed"):
            im = Imitator(amplitude=mode)
            im.imitate(M["B"])
            S = stretched(M["B"], k=1.0, amp=amp)
            r = im.imitate(S)
            mods = [j for j in driving_joints("B") if not r.joints[j].learned]
            assert len(mods) >= 4, (amp, mode, mods)
            errs[amp, mode] = np.mean([r.errors_deg[j] for j in mods])
            if mode == "observed":
                lo = np.array([JOINT_LIMITS_DEG[j][0] for j in mods])
                hi = np.array([JOINT_LIMITS_DEG[j][1] for j in mods])
                q = S.q[:, [JOINT_NAMES.index(j) for j in mods]]
                inside = [j for j, a, b, c in zip(mods, q.min(0), lo, q.max(0) < hi, strict=True) if a > b and c]
                assert inside
                for j in inside:  # (the phase map may stay at rest a frame longer, which moves the ratio)
                    assert r.joints[j].primitive.r0 == pytest.approx(amp, abs=0.06), (amp, j)
                    assert r.joints[j].steps["amplitude_gain"] == r.joints[j].primitive.r0
    for amp in (0.8, 1.2):
        assert errs[amp, "observed"] < errs[amp, "keep"] and errs[amp, "observed"] < errs[amp, "spread"], errs
        assert errs[amp, "observed"] < 1.5, errs


def test_tau_from_seconds_not_frames(M):
    """Eq. 14 from the two durations in seconds: B at tempo ×1.25 (226 of 282 frames) is modified with
    τ scaled by exactly 226/282 (the frame counts at 10 Hz round it to 45/56: 1/1.244 for 1/1.249),
    and closer than with ``tau_from="frames"``."""
    S = stretched(M["B"], k=0.8, amp=1.0)
    assert len(S) == 225  # int(): 4.50 s
    ratio = (len(S) / S.rate_hz) / (len(M["B"]) / M["B"].rate_hz)
    out = {}
    for mode in ("seconds", "frames"):
        im = Imitator(tau_from=mode)
        im.imitate(M["B"])
        lp, xi, steps, traj = im.modify("l_shoulder_roll", "B", S)
        out[mode] = (steps["tau_scale"], motion_error(S.column("l_shoulder_roll"), traj))
        assert xi.tau == pytest.approx(im.knowledge.db_k["l_shoulder_roll"]["B"].primitive.tau * steps["tau_scale"])
    assert out["seconds"][0] == pytest.approx(ratio, rel=1e-12)
    assert out["frames"][0] == pytest.approx(45 / 56) and abs(out["frames"][0] - ratio) > 0.002
    assert out["seconds"][1] < out["frames"][1], out


def test_offset_median_drops_a_short_disagreement():
    from imitlab.imitator import median_periodic, smooth_periodic
    x = np.zeros(40)
    x[10] = 20.0  # one frame: one Viterbi path changed state a frame earlier than the other
    x[25:33] = 5.0  # eight frames: a lasting difference
    m = median_periodic(x, 4.2)
    assert m[10] == 0 and np.all(m[26:32] == 5.0)
    assert np.abs(smooth_periodic(x, 4.2)[9:12]).max() > 3  # the average alone keeps the spike
    np.testing.assert_array_equal(median_periodic(x, 1.0), x)
    rows = np.stack([x, np.roll(x, 7), -x])  # several sequences at once (modify_many): each row wraps alone
    for fn in (median_periodic, smooth_periodic):
        np.testing.assert_array_equal(fn(rows, 4.2), np.stack([fn(r, 4.2) for r in rows]))
    short = rows[:, :3]  # shorter than the window: each row's mean
    np.testing.assert_array_equal(smooth_periodic(short, 4.2), np.repeat(short.mean(1, keepdims=True), 3, 1))


def test_normalised_threshold_recognises_more_of_the_stretched_copy(M):
    plain, norm = Imitator(), Imitator(normalized_threshold=True)
    plain.imitate(M["A"])
    norm.imitate(M["A"])
    S = stretched(M["A"])
    assert norm.imitate(S).learning_cost <= plain.imitate(S).learning_cost


def test_knowledge_round_trip_gives_identical_results(M, tmp_path):
    im = Imitator()
    im.imitate(M["A"])
    im.imitate(M["B"])
    im.knowledge.save(tmp_path / "kb")
    again = Imitator(knowledge=MotionKnowledge.load(tmp_path / "kb"))
    r1 = im.imitate(M["G"])
    r2 = again.imitate(M["G"])
    assert r1.decisions == r2.decisions
    np.testing.assert_array_equal(r1.motion.q, r2.motion.q)
    assert r1.log_likelihoods == r2.log_likelihoods


def test_knowledge_refuses_other_parameters(M, tmp_path):
    im = Imitator()
    im.imitate(M["E"])
    with pytest.raises(ValueError, match="other parameters"):
        Imitator(n_levels=8, knowledge=im.knowledge)


def test_deterministic(M):
    a = Imitator(random_state=3)
    b = Imitator(random_state=3)
    for s in "ABD":
        ra, rb = a.imitate(M[s]), b.imitate(M[s])
        assert ra.decisions == rb.decisions
        np.testing.assert_array_equal(ra.motion.q, rb.motion.q)


def test_subset_of_joints_and_constant_joint():
    t = np.arange(300) / 50
    q = np.column_stack([60 + 50 * np.sin(2 * np.pi * t / 3), np.full(300, 12.0)])
    m = Motion("two", t, q, ["l_shoulder_pitch", "neck_yaw"])
    r = Imitator().imitate(m)
    assert set(r.decisions) == {"l_shoulder_pitch", "neck_yaw"}
    assert r.errors_deg["neck_yaw"] < 1e-6  # a still joint is reproduced exactly
    r2 = Imitator().imitate(m.select(["neck_yaw"]))
    assert r2.learning_cost == 1


def test_too_short_motion_is_rejected():
    m = Motion("short", np.arange(40) / 50, np.zeros((40, 17)))
    with pytest.raises(ValueError, match="fewer than the N = 20 HMM states.*at least 2.00 s"):
        Imitator().imitate(m)


def test_bad_parameters():
    with pytest.raises(ValueError, match="N_q"):
        Imitator(n_levels=1)
    with pytest.raises(ValueError, match="threshold"):
        Imitator(threshold=float("nan"))
    with pytest.raises(ValueError, match="offset"):
        Imitator(offset="multiplicative")
    with pytest.raises(TypeError, match="Motion"):
        Imitator().imitate(np.zeros((100, 17)))


def test_out_of_range_angles_need_clipping():
    t = np.arange(200) / 50
    q = np.zeros((200, 17))
    q[:, 0] = 80  # neck_yaw range is ±68.3
    with pytest.raises(ValueError, match="outside the joint's range"):
        Motion("far", t, q)
    r = Imitator().imitate(Motion("far", t, q, clip=True))
    assert r.errors_deg["neck_yaw"] < 1e-6


def test_literal_offset_reading_is_worse(M):
    errs = {}
    for mode in ("additive", "literal"):
        im = Imitator(offset=mode, verify=False)  # (the check would relearn the literal reading's joints)
        im.imitate(M["B"])
        r = im.imitate(stretched(M["B"]))
        mod = [j for j in JOINT_NAMES if not r.joints[j].learned]
        errs[mode] = np.mean([r.errors_deg[j] for j in mod])
    assert errs["literal"] > 3 * errs["additive"]


def test_motion_error_is_eq16():
    assert motion_error([0, 1, 2], [1, 1, 0]) == pytest.approx(1.0)


def test_knowledge_errors(tmp_path, M):
    with pytest.raises(KnowledgeError, match="manifest.json is missing"):
        MotionKnowledge.load(tmp_path / "none")
    im = Imitator()
    im.imitate(M["E"])
    d = im.knowledge.save(tmp_path / "kb")
    (d / "manifest.json").write_text("{not json")
    with pytest.raises(KnowledgeError, match="not valid JSON"):
        MotionKnowledge.load(d)
    im.knowledge.save(d)
    import json
    man = json.loads((d / "manifest.json").read_text())
    man["schema_version"] = 99
    (d / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(KnowledgeError, match="schema version 99"):
        MotionKnowledge.load(d)
    im.knowledge.save(d)
    npz = next(d.glob("arrays-*.npz"))
    npz.write_bytes(npz.read_bytes()[:-20])
    with pytest.raises(KnowledgeError, match="checksum"):
        MotionKnowledge.load(d)
    npz.unlink()
    with pytest.raises(KnowledgeError, match="arrays file missing"):
        MotionKnowledge.load(d)


def test_interrupted_save_keeps_previous_knowledge(tmp_path, M, monkeypatch):
    im = Imitator()
    im.imitate(M["E"])
    d = im.knowledge.save(tmp_path / "kb")
    before = MotionKnowledge.load(d).size
    im.imitate(M["A"])
    import imitlab.knowledge as K
    real = K._atomic_write

    def crash(path, data):
        if path.name == "manifest.json":
            raise KeyboardInterrupt("power cut")
        real(path, data)

    monkeypatch.setattr(K, "_atomic_write", crash)
    with pytest.raises(KeyboardInterrupt):
        im.knowledge.save(d)
    monkeypatch.setattr(K, "_atomic_write", real)
    assert MotionKnowledge.load(d).size == before
    assert not list(d.glob(".*.tmp"))


def test_learned_symbols_and_primitives_in_one_batch_equal_one_by_one(M):
    """Imitator.learn_symbols (Baum-Welch, then the soft M-step on the soft elements of Pos_A) for
    many joints at once gives each joint's λ as the soft M-step of that joint alone gives it, and
    Imitator.primitives (every motion of one length fitted and rolled out together) gives each
    motion's ξ and trajectory as fitting it alone does; results hold copies of the cached arrays."""
    from imitlab.dmp import fit_primitives, rollout
    from imitlab.imitator import emission_weights, within_range

    im = Imitator()
    names = ["A", "D"]
    obs = [im.observe(M[n]) for n in names]
    seqs = [O[:, j] for _, O in obs for j in range(O.shape[1])]
    pos = [p[:, j] for p, _ in obs for j in range(p.shape[1])]
    joints = [j for n in names for j in M[n].joint_names]
    batch = im.learn_symbols(seqs, pos, joints)
    for k in (0, 5, 17 + 3, 33):
        hard = im.fit_symbols([seqs[k]])[0]  # the batch's Baum-Welch (tests/test_baum_welch.py checks it)
        plain = hard.emissionprob_
        one = hard.soften(seqs[k], emission_weights(pos[k], joints[k], im.config, im.elements))
        assert np.array_equal(batch[k].emissionprob_, one.emissionprob_)  # to the bit
        assert not np.allclose(batch[k].emissionprob_, plain)  # the soft step did something
    assert im.learn_symbols(seqs[:3], pos[:3], joints[:3])[0] is not batch[0]  # copies of the cached λ
    both = im.primitives([M["A"], M["D"]])
    for (xis, traj), n in zip(both, names, strict=True):
        m = M[n]
        want = fit_primitives(m.q, 1.0 / m.rate_hz, im.config.n_kernels)
        for a, b in zip(xis, want, strict=True):
            np.testing.assert_allclose(a.weights, b.weights, rtol=0, atol=1e-9)
        np.testing.assert_allclose(traj, within_range(rollout(want, len(m), 1.0 / m.rate_hz), m.joint_names),
                                   atol=1e-9)
    r = im.imitate(M["A"], "A")
    r.joints["neck_yaw"].trajectory[:] = 1e6  # a learner scribbling on a result
    assert im.primitives([M["A"]])[0][1][:, 0].max() < 1e3


def test_prefit_changes_nothing_but_the_time(M):
    """Table II's prefit (every λ and ξ of A–G fitted in one batch) gives, to the bit, the results and
    the knowledge of imitating the motions one by one with nothing fitted before."""
    from imitlab.paper import MOTIONS

    a = Imitator()
    a.prefit([M[x] for x in MOTIONS])
    ra = [a.imitate(M[x], x) for x in MOTIONS]
    b = Imitator()
    rb = [b.imitate(M[x], x) for x in MOTIONS]
    for x, y in zip(ra, rb, strict=True):
        assert x.decisions == y.decisions
        assert np.array_equal(x.motion.q, y.motion.q)
        assert x.errors_deg == y.errors_deg
    for joint, known in a.knowledge.db_k.items():
        for label, ea in known.items():
            eb = b.knowledge.db_k[joint][label]
            assert np.array_equal(ea.symbol.emissionprob_, eb.symbol.emissionprob_)
            assert np.array_equal(ea.symbol.transmat_, eb.symbol.transmat_)
            assert np.array_equal(ea.primitive.weights, eb.primitive.weights)


@pytest.mark.parametrize("order, params", [("ABCDEFG", {}), ("GBADB", {}), ("CDE", {"n_states": 25, "n_levels": 8}),
                                           ("ABC", {"threshold": -300.0})])
def test_imitate_many_is_imitate_one_after_another(M, order, params):
    """imitate_many (decisions first, then every modification and rollout batched) gives, to the bit,
    what imitate() of each motion in turn gives: decisions, labels (a repeated motion gets 'B#2'),
    scores, trajectories, errors, steps and the knowledge — also on top of knowledge learned before."""
    def compare(a, b, ra, rb):
        for x, y in zip(ra, rb, strict=True):
            assert x.name == y.name
            for j in x.joints:
                u, v = x.joints[j], y.joints[j]
                assert u.decision == v.decision and u.log_likelihoods == v.log_likelihoods and u.score == v.score
                assert np.array_equal(u.trajectory, v.trajectory)
                assert u.error_deg == v.error_deg and u.learned_error_deg == v.learned_error_deg
                assert set(u.steps) == set(v.steps)
        assert {j: list(k) for j, k in a.knowledge.db_k.items()} == {j: list(k) for j, k in b.knowledge.db_k.items()}
        assert [(d.joint, d.source, d.target) for d in a.knowledge.db_m] == \
            [(d.joint, d.source, d.target) for d in b.knowledge.db_m]

    a, b = Imitator(**params), Imitator(**params)
    a.prefit([M[x] for x in dict.fromkeys(order)])
    compare(a, b, a.imitate_many([M[x] for x in order], list(order)), [b.imitate(M[x], x) for x in order])
    more = "FA"  # more motions on top of that knowledge
    compare(a, b, a.imitate_many([M[x] for x in more]), [b.imitate(M[x]) for x in more])


def test_interp_periodic_is_np_interp_row_by_row():
    from imitlab.imitator import interp_periodic

    rng = np.random.default_rng(0)
    for trial in range(40):
        T = int(rng.integers(5, 80))
        period = float(rng.uniform(1, 10))
        xp = np.sort(rng.uniform(0, period * 0.999, T)) if trial % 2 else np.arange(T) / 10.0
        fp = rng.normal(size=(3, T))
        x = rng.uniform(-20, 20, (3, 50))
        x[:, :3] = xp[:3]  # exactly on the grid
        want = np.stack([np.interp(x[k], xp, fp[k], period=period) for k in range(3)])
        assert np.array_equal(interp_periodic(x, xp, fp, period), want)
