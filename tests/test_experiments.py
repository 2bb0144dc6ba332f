"""The paper's experiments on our data, and the order search against the Imitator run from scratch."""

import dataclasses
import random
import zlib

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.config import PAPER_PRESET, ImitatorConfig
from imitlab.experiments import (
    all_orders,
    decisions_at,
    evaluate_orders,
    order_rules,
    pareto_front,
    precompute,
    run_order,
    table2,
    table3,
    variants,
)
from imitlab.gymnastics import load_gymnastics
from imitlab.imitator import Imitator, motion_error
from imitlab.joints import JOINT_LIMITS_DEG
from imitlab.paper import TABLE3


@pytest.fixture(scope="module")
def pieces(M):
    return precompute(M)


def test_table2_decisions_are_consistent(T2):
    """Every modified joint is modified from a motion that *that joint* learned earlier; the learning
    cost is the number of learned cells; the knowledge holds exactly the learned cells."""
    learned_by = {j: [] for j in JOINT_NAMES}
    for m, row in T2["decisions"].items():
        assert T2["learning_cost"][m] == sum(d.learned for d in row)
        assert [d.notation for d in row] == T2["table"][m]
        for j, d in zip(JOINT_NAMES, row, strict=True):
            assert d.target == m
            if d.learned:
                learned_by[j].append(m)
            else:
                assert d.source in learned_by[j], (m, j, d, learned_by[j])
    assert T2["total_cost"] == sum(T2["learning_cost"].values())
    kb_size = sum(len(v) for v in learned_by.values())
    assert kb_size == T2["total_cost"]
    assert 0 < T2["total_cost"] < 7 * 17  # knowledge is reused, and not everything is


def test_table2_errors_are_eq16_of_the_imitative_motion(T2):
    """The reported error is eq. 16 between the instructed and the generated imitative motion."""
    for r in T2["results"]:
        for k, j in enumerate(r.instructed.joint_names):
            traj = r.joints[j].trajectory
            assert T2["errors_deg"][r.name][j] == pytest.approx(motion_error(r.instructed.q[:, k], traj), abs=1e-5)
            assert np.allclose(r.motion.q[:, k], np.clip(traj, *JOINT_LIMITS_DEG[j]))
    for f in T2["fig7"]:
        assert f["learned_error_deg"] <= 0.5, f


def test_table3_rows_are_the_papers_patterns(M, pieces):
    t = table3(M, pieces=pieces)
    assert [r["order"] for r in t["rows"]] == [TABLE3[k][0] for k in range(1, 25)]
    by = {r["order"]: r for r in t["rows"]}
    for order in ("BDGA", "GADB"):  # two rows against the Imitator from scratch
        assert by[order]["cost"] == sum(r.learning_cost for r in run_order(order, M))


def test_pareto_front_and_rules():
    cost = np.array([3, 2, 2, 4, 1])
    err = np.array([1.0, 5.0, 4.0, 0.5, 9.0])
    assert list(pareto_front(cost, err)) == [4, 2, 0, 3]
    assert order_rules(["BAC", "BCA"], "ABC") == ["B before A", "B before C"]


def test_all_orders_least_cost_and_front(M, pieces):
    res = all_orders(M, pieces=pieces)
    costs = {o["order"]: o["cost"] for o in res["orders"]}
    assert len(costs) == 5040
    least = min(costs.values())
    assert sorted(res["best_cost"]) == sorted(o for o, c in costs.items() if c == least)
    errs = {o["order"]: o["error"] for o in res["orders"]}
    for p in res["pareto"]:  # nothing beats a front member in both cost and error
        assert not any(costs[o] <= p["cost"] and errs[o] < p["error"] - 1e-9 for o in costs)


OPTIONS = {
    "default": {},
    "path ends anywhere": {"complete_pass": False},
    "emission_floor 1e-3": {"emission_floor": 1e-3},
    "normalized_threshold off": {"normalized_threshold": False},
    "reference nearest": {"reference": "nearest"},
    "offset literal": {"offset": "literal"},
    "offset_mode attractor": {"offset_mode": "attractor", "phase": "tempo", "cyclic_start": False},
    "the paper's method": dict(PAPER_PRESET),
}


@pytest.mark.slow
@pytest.mark.parametrize("option", list(OPTIONS))
def test_order_search_equals_imitator_from_scratch(M, option):
    """The one decision rule: the order search (from precomputed pieces) and the Imitator run from
    scratch make the same decisions, costs and errors, at Th −40, −100 and −200: on 21 orders with
    the defaults, and on 6 with each other option (the paths they change are the same code)."""
    base = precompute(M, min_threshold=-200.0, **OPTIONS[option])
    rng = random.Random(zlib.crc32(option.encode()))
    names = "ABCDEFG"
    for k, th in enumerate((-40.0, -100.0, -200.0)):
        p = dataclasses.replace(base, config=base.config.replace(threshold=th))
        n = (3, 3, 4)[k]
        orders = ["".join(rng.sample(names, n)) for _ in range(7 if option == "default" else 2)]
        cost, error = evaluate_orders(p, [[names.index(c) for c in o] for o in orders])
        for i, order in enumerate(orders):
            d = decisions_at(p, order)
            rs = run_order(order, M, ImitatorConfig(**OPTIONS[option], threshold=th))
            for r in rs:
                assert d["table"][r.name] == [r.notation[j] for j in JOINT_NAMES], (option, th, order, r.name)
                np.testing.assert_allclose(d["errors_deg"][r.name], [r.errors_deg[j] for j in JOINT_NAMES],
                                           atol=1e-6)
            assert cost[i] == sum(r.learning_cost for r in rs) == d["total_cost"], (option, th, order)
            assert error[i] == pytest.approx(sum(r.summed_error for r in rs), abs=1e-4)


def test_variants_differ_and_are_explained(M):
    pick = ["defaults without the check (verify off)", "path may end in any state", "eq. 13 literal",
            "30 kernels (paper-like learned error)"]
    rows = {r["variant"]: r for r in variants(M, physics=False, names=pick)}
    default = rows[pick[0]]
    # a path that may stop in any state makes more joints look familiar: cheaper, more reuse, fewer cells
    # like the paper's (the shape check keeps those reuses close)
    anywhere = rows["path may end in any state"]
    assert anywhere["total_cost"] < default["total_cost"]
    assert anywhere["modified_driving"] > default["modified_driving"]
    assert anywhere["paper_agreement"] < default["paper_agreement"]
    assert rows["eq. 13 literal"]["mean_modified_error_deg"] > default["mean_modified_error_deg"]
    few = rows["30 kernels (paper-like learned error)"]
    assert few["max_learned_error_deg"] > 10 * default["max_learned_error_deg"]


def test_fig7_bound_physics_and_paper_agreement_with_the_defaults(T2):
    """Issue 10's claims on the defaults: every modified driving joint within Fig. 7's 4°, all seven
    imitative motions stand, A costs 17, the total lies in 50–64, and ≥ 100 cells equal the paper's."""
    from imitlab.experiments import physics_column
    from imitlab.paper import FIG7_MAX_MODIFIED_DEG, TABLE2
    mods = [f for f in T2["fig7"] if f["modified"]]
    assert mods and max(f["error_deg"] for f in mods) <= FIG7_MAX_MODIFIED_DEG
    # the reuses are similar motions that need real modification, not copies
    assert len(mods) >= 8, [f["decision"] for f in mods]
    assert (np.median([f["error_deg"] for f in mods]) >= 2 * np.median([f["learned_error_deg"] for f in mods])), \
        [(f["motion"], f["joint"], f["error_deg"], f["learned_error_deg"]) for f in mods]
    assert T2["learning_cost"]["A"] == 17 and 50 <= T2["total_cost"] <= 64
    assert T2["paper_table"] == TABLE2
    agree = sum(a == b for m in TABLE2 for a, b in zip(T2["table"][m], TABLE2[m], strict=True))
    assert T2["paper_agreement"] == agree >= 100
    assert all(v["upright"] for v in physics_column(T2["results"]).values())


@pytest.mark.slow
def test_verified_reuse_bounds_every_modified_joint(M):
    """The check with the physics step (``stand``): every modified joint (all 17, not only the driving
    ones) within the tolerance, and all seven stand; a tight tolerance makes the robot learn more."""
    from imitlab.experiments import physics_column
    for tol in (4.0, 0.25):
        t = table2(M, verify=True, tolerance_deg=tol, stand=True)
        for r in t["results"]:
            assert r.verification["stands"], r.name
            for j, jr in r.joints.items():
                if not jr.learned:
                    assert jr.error_deg <= tol, (tol, r.name, j, jr.error_deg)
                elif "rejected_modification" in jr.steps:  # learned because the modification was off
                    assert jr.steps["rejected_modification"]["error_deg"] > tol
        assert all(v["upright"] for v in physics_column(t["results"]).values())
        if tol == 0.25:
            assert t["total_cost"] > table2(M)["total_cost"]


def test_deterministic_table2(M, T2):
    again = table2(M)
    assert again["table"] == T2["table"]
    assert again["errors_deg"] == T2["errors_deg"]
    assert list(T2["errors_deg"]["A"]) == list(JOINT_NAMES)


def test_verified_reuse_relearns_by_error_until_the_motion_stands(M, monkeypatch):
    """The physics step: while the imitative motion falls, the modified joints are learned one more each
    round, largest error first, from rolled-back knowledge (a stand-in physics that falls twice)."""
    import imitlab.sim as sim
    from imitlab.experiments import imitate_verified
    from imitlab.imitator import Imitator

    real = sim.perform_many
    calls = []

    def falls_twice(perf, **kw):
        out = real(perf, **kw)
        calls.append(1)
        if len(calls) <= 2:
            for r in out:
                r.torso_height[:] = 0.0  # lying on the floor
        return out

    monkeypatch.setattr(sim, "perform_many", falls_twice)
    im = Imitator(verify=True, tolerance_deg=20.0)
    im.imitate(M["B"], "B")
    size = im.knowledge.size
    plain = Imitator(tolerance_deg=20.0)
    plain.imitate(M["B"], "B")
    first = plain.imitate(M["D"], "D")
    by_error = sorted((j for j, jr in first.joints.items() if not jr.learned), key=lambda j: -first.joints[j].error_deg)
    r = imitate_verified(im, M["D"], "D")
    assert r.verification["rounds"] == 3 and r.verification["stands"]
    assert r.verification["relearned"] == by_error[:2]
    assert all(r.joints[j].learned for j in by_error[:2]) and not r.joints[by_error[2]].learned
    assert im.knowledge.size == size + r.learning_cost  # the failed rounds left nothing behind


def hook_variant(m, k=1.0, amp=1.0):
    """The variant exactly as the reuse variants measure it (k: duration factor, amp about each joint's mean)."""
    from imitlab.motion import Motion
    t2 = np.arange(int(round(len(m.t) * k))) / m.rate_hz
    q2 = np.column_stack([np.interp(t2 / k, m.t - m.t[0], m.q[:, j]) for j in range(m.q.shape[1])])
    mean = q2.mean(0)
    return Motion(m.name + "v", t2, mean + amp * (q2 - mean), m.joint_names, clip=True)


def test_variant_motion_is_the_issues_variant(M):
    from imitlab.experiments import variant_motion
    for tempo, amp in ((0.8, 1.0), (1.25, 1.0), (1.0, 0.9), (1.1, 1.05)):
        v, h = variant_motion(M["C"], tempo, amp), hook_variant(M["C"], 1 / tempo, amp)
        np.testing.assert_array_equal(v.t, h.t)
        np.testing.assert_allclose(v.q, h.q, atol=1e-9)
    assert len(variant_motion(M["C"], 0.8)) == 352  # 7.0 s: tempo ×0.8 lasts 1.25 times as long
    for bad in (0, -1.0, float("nan"), float("inf"), True, "1"):
        with pytest.raises(ValueError, match="factor"):
            variant_motion(M["C"], bad)


def _check_variants(res, motions):
    """Issue 17's must-show on each variant: >= 90 % of the driving joints familiar, every modified
    driving joint within 4 deg (eq. 16 of the trajectory the robot performs)."""
    for row in res["variants"]:
        assert row["driving"] >= 48, row["label"]
        assert row["familiar"] >= 0.9 * row["driving"], (row["label"], row["familiar"], row["sources"])
        assert row["max_error_deg"] <= 4.0, (row["label"], sorted(row["modified_errors_deg"].items(),
                                                                   key=lambda kv: -kv[1])[:4])
        # the figures are the ones an independent run of the issue's definition gives
    im = Imitator()
    for s in motions:
        im.imitate(motions[s], s)
    base = im.knowledge.copy()
    row = res["variants"][0]
    k = 1 / row["tempo"]
    for s in ("B", "G"):
        im.knowledge = base.copy()
        r = im.imitate(hook_variant(motions[s], k, row["amplitude"]), s + "v")
        for j in motions[s].joint_names:
            key = f"{s} {j}"
            if key in row["sources"]:
                assert row["sources"][key] == ("learned" if r.joints[j].learned else r.joints[j].source)
                if not r.joints[j].learned:
                    assert row["modified_errors_deg"][key] == pytest.approx(r.errors_deg[j], abs=1e-5)


def test_variants_of_the_learned_motions_are_familiar_and_close(M):
    """Issue 17: tempo ×0.8 and ×1.25, amplitude ×0.9 and ×1.1 of A–G after learning A–G."""
    from imitlab.experiments import DEFAULT_VARIANTS, reuse_variants
    res = reuse_variants(M)
    assert [(r["tempo"], r["amplitude"]) for r in res["variants"]] == list(DEFAULT_VARIANTS)
    _check_variants(res, M)
    # a modified joint is modified from the motion it varies (B's shoulder roll from B)
    assert res["variants"][1]["sources"]["B l_shoulder_roll"] == "B"


@pytest.mark.slow
def test_variants_hold_on_another_draw_of_the_sensor_noise(tmp_path):
    """The same must-show with every noise seed shifted by +100: the motions are recorded again in
    physics (make_all(seed_offset=100)), so nothing hangs on one draw of the noise.  About 25 s."""
    from imitlab.experiments import reuse_variants
    from imitlab.gymnastics import make_all
    report = make_all(tmp_path, seed_offset=100)
    assert all(r["upright"] for r in report.values())
    M2 = load_gymnastics(tmp_path)
    assert np.abs(M2["B"].q - load_gymnastics()["B"].q).max() > 0.05  # another draw of the noise (σ = 0.1°)
    _check_variants(reuse_variants(M2), M2)


def test_variants_the_issue_does_not_name(M):
    """Tempo ×0.9 and ×1.1, amplitude ×0.95, and tempo with amplitude: the same bounds."""
    from imitlab.experiments import reuse_variants
    res = reuse_variants(M, variants=((0.9, 1.0), (1.1, 1.0), (1.0, 0.95), (0.8, 1.1), (1.25, 0.9)))
    for row in res["variants"]:
        assert row["max_error_deg"] <= 4.0, row["label"]
        assert row["familiar"] >= 0.85 * row["driving"], (row["label"], row["familiar"])


def test_table3_is_reported_beside_the_papers(pieces, M):
    """Table III beside the paper's: the rows in the paper's pattern order with its costs, the rank
    correlation and whether each of the paper's rules holds in every least-cost order — reported, not
    asserted (docs/results.md).  Under the paper's method the cost depends on the order; under the
    defaults it is measured whatever it is."""
    from imitlab.config import ImitatorConfig
    from imitlab.paper import TABLE3

    for t in (table3(pieces=pieces), table3(M, **ImitatorConfig.paper().to_dict())):
        assert [r["order"] for r in t["rows"]] == [o for o, _, _ in TABLE3.values()]
        assert [r["paper_cost"] for r in t["rows"]] == [c for _, c, _ in TABLE3.values()]
        assert t["rank_correlation"] is None or -1 <= t["rank_correlation"] <= 1
        assert set(t["paper_rules"]) == {"B before A", "B before G", "D before G"}
        for rule, holds in t["paper_rules"].items():
            x, y = rule.split(" before ")
            assert holds == all(o.index(x) < o.index(y) for o in t["best_cost"])
    assert len({r["cost"] for r in t["rows"]}) >= 2  # the paper's method: the order matters


@pytest.mark.parametrize("threshold", [None, -60.0, -300.0])
def test_subset_tables_judge_every_order_as_the_direct_loop(M, threshold):
    """evaluate_orders' tables over every set of known motions give the costs and errors, to the bit,
    of judging every order position by position: all 5040 orders, a subset's, orders with repeats
    and ties of equal scores (constant joints), and verified reuse."""
    import itertools

    from imitlab.experiments import _evaluate_orders_by_subsets, _evaluate_orders_direct, at_threshold

    for params in ({}, {"verify": True}):
        base = precompute(M, min_threshold=-300, **params)
        p = base if threshold is None else at_threshold(base, threshold)
        for orders in (np.array(list(itertools.permutations(range(7)))),
                       np.array(list(itertools.permutations([0, 1, 3, 6]))), np.array([[0, 1, 0, 2], [1, 1, 1, 1]])):
            a, b = _evaluate_orders_by_subsets(p, orders), _evaluate_orders_direct(p, orders)
            assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
