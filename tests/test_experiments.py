"""The paper's experiments on our data, and the exhaustive order search against from-scratch runs."""

import random

import numpy as np
import pytest

from imitlab import JOINT_NAMES
from imitlab.experiments import (
    all_orders,
    order_rules,
    pareto_front,
    precompute,
    run_order,
    table2,
    table3,
    variants,
)
from imitlab.gymnastics import load_gymnastics


@pytest.fixture(scope="module")
def M():
    return load_gymnastics()


@pytest.fixture(scope="module")
def T2(M):
    return table2(M)


@pytest.fixture(scope="module")
def pieces(M):
    return precompute(M)


def test_table2_costs(T2):
    assert T2["learning_cost"]["A"] == 17
    assert T2["total_cost"] < 7 * 17 * 0.6
    assert list(T2["table"]) == list("ABCDEFG")
    assert all(len(v) == 17 for v in T2["table"].values())
    assert T2["table"]["A"] == ["A"] * 17


def test_table2_learned_errors_small(T2):
    for f in T2["fig7"]:
        assert f["learned_error_deg"] <= 0.5, f
        if not f["modified"]:
            assert f["error_deg"] == f["learned_error_deg"]


def test_table2_modified_errors_reported(T2):
    mods = [f for f in T2["fig7"] if f["modified"]]
    assert mods, "some driving joints are modified"
    assert all(np.isfinite(f["error_deg"]) for f in mods)
    # the decision names the source it was modified from, which was learned earlier
    for f in mods:
        src, dst = f["decision"].split("->")
        assert dst == f["motion"] and "ABCDEFG".index(src) < "ABCDEFG".index(dst)


def test_table3_has_24_rows(M, pieces):
    t = table3(M, pieces=pieces)
    assert len(t["rows"]) == 24
    assert t["rows"][0]["order"] == "ABDG" and t["rows"][-1]["order"] == "GDBA"
    assert all(r["cost"] >= 17 for r in t["rows"])


def test_exhaustive_orders_equal_from_scratch(M, pieces):
    res = all_orders(M, pieces=pieces)
    assert len(res["orders"]) == 5040
    by = {o["order"]: o for o in res["orders"]}
    rng = random.Random(1)
    for order in rng.sample(sorted(by), 20):
        rs = run_order(order, M)
        assert sum(r.learning_cost for r in rs) == by[order]["cost"], order
        assert sum(r.summed_error for r in rs) == pytest.approx(by[order]["error"], abs=1e-4), order


def test_pareto_front_and_rules():
    cost = np.array([3, 2, 2, 4, 1])
    err = np.array([1.0, 5.0, 4.0, 0.5, 9.0])
    assert list(pareto_front(cost, err)) == [4, 2, 0, 3]
    assert order_rules(["BAC", "BCA"], "ABC") == ["B before A", "B before C"]


def test_variants_differ_and_are_explained(M):
    rows = variants(M)
    names = [r["variant"] for r in rows]
    assert names[0] == "paper (default)"
    complete = rows[names.index("complete-pass Viterbi")]
    assert complete["total_cost"] >= rows[0]["total_cost"]  # still joints no longer look familiar
    literal = rows[names.index("eq. 13 literal")]
    assert literal["mean_modified_error_deg"] > rows[0]["mean_modified_error_deg"]


def test_deterministic_table2(M, T2):
    again = table2(M)
    assert again["table"] == T2["table"]
    assert again["errors_deg"] == T2["errors_deg"]
    assert list(T2["errors_deg"]["A"]) == list(JOINT_NAMES)
