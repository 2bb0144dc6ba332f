"""The typed reports: declared fields, read-only, to_json() as the command line prints it."""

import json

import numpy as np
import pytest

from imitlab.experiments import all_orders, experiment, table2
from imitlab.reports import OrdersReport, Table2Report


def test_a_report_checks_its_fields_and_is_read_only():
    with pytest.raises(TypeError, match="missing fields .*'rules'"):
        OrdersReport(motions="AB", orders=[], pareto=[], best_cost=[], top=[], seconds=0.0, seconds_pieces=0.0)
    with pytest.raises(TypeError, match="unknown fields .*'colour'"):
        OrdersReport(motions="AB", orders=[], pareto=[], best_cost=[], top=[], rules=[], seconds=0.0,
                     seconds_pieces=0.0, colour="red")
    r = OrdersReport(motions="AB", orders=[{"order": "AB", "cost": np.int64(3), "error": np.float64(1.5)}],
                     pareto=[], best_cost=["AB"], top=[], rules=(), seconds=0.0, seconds_pieces=0.0)
    with pytest.raises(TypeError):
        r["motions"] = "BA"
    with pytest.raises(AttributeError, match="read-only"):
        r.motions = "BA"
    assert r.replace(motions="BA").motions == "BA" and r.motions == "AB"
    out = r.to_json()
    assert type(out["orders"][0]["cost"]) is int and type(out["orders"][0]["error"]) is float
    assert out["rules"] == [] and json.loads(json.dumps(out)) == out


def test_table2_report_leaves_its_objects_out_of_json(M):
    t = table2(M, "ABG")
    assert isinstance(t, Table2Report) and t.total_cost == t["total_cost"] == sum(t.learning_cost.values())
    out = t.to_json()
    assert "results" not in out and "decisions" not in out and out["table"] == t.table
    json.dumps(out)  # nothing that is not JSON
    assert t.verification is None and "verification" not in t  # an optional field it does not have


def test_the_experiment_report_is_what_the_command_prints(M, capsys):
    from imitlab.cli import main

    rep = experiment("AB", M, physics=False)
    main(["experiment", "--order", "AB", "--no-physics", "--json"])
    printed = json.loads(capsys.readouterr().out)
    mine = rep.to_json()
    assert set(printed) == set(mine)
    for k in mine:
        if k != "seconds":
            assert printed[k] == mine[k], k
    assert mine["extra_cost"] == mine["total_cost"] - mine["unverified_cost"]
    assert all(v is None for v in mine["upright"].values())


def test_orders_report(M):
    r = all_orders(M, "ABD")
    assert isinstance(r, OrdersReport) and len(r.orders) == 6 and r.best_cost
    assert min(o["cost"] for o in r.orders) == min(o["cost"] for o in r.to_json()["pareto"])
