"""python -m imitlab: JSON keys, determinism, one-line errors with exit code 2."""

import json
import subprocess
import sys

import pytest

from imitlab.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "imitlab", *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def experiment_json():
    out = run("experiment", "--json")
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_experiment_json_keys(experiment_json):
    d = json.loads(experiment_json)
    for k in ("order", "params", "joints", "table", "learning_cost", "total_cost", "errors_deg", "upright", "seconds",
              "driving", "paper_table", "paper_agreement"):
        assert k in d
    from imitlab.paper import TABLE2
    assert d["paper_table"] == TABLE2
    assert d["paper_agreement"] == sum(a == b for m in TABLE2 for a, b in zip(d["table"][m], TABLE2[m], strict=True))
    assert set(d["driving"]) == set("ABCDEFG") and all(set(v) <= set(d["joints"]) for v in d["driving"].values())
    assert d["order"] == "ABCDEFG" and list(d["table"]) == list("ABCDEFG")
    # the cost row counts the learned cells of the table, and the params are the whole configuration
    assert d["learning_cost"] == {m: sum("->" not in c for c in row) for m, row in d["table"].items()}
    from imitlab.config import ImitatorConfig
    assert ImitatorConfig.from_dict(d["params"]) == ImitatorConfig()
    assert set(d["upright"]) == set("ABCDEFG")


def test_experiment_twice_identical(experiment_json):
    again = json.loads(run("experiment", "--json").stdout)
    first = json.loads(experiment_json)
    first.pop("seconds"), again.pop("seconds")
    assert first == again


def test_orders_json(capsys):
    assert main(["orders", "--motions", "ABDG", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["motions"] == "ABDG" and len(d["orders"]) == 24
    assert {"order", "cost", "error"} <= set(d["orders"][0]) and d["pareto"] and "seconds" in d


def test_sweep_json(capsys):
    assert main(["sweep", "--param", "levels", "--values", "6,10", "--jobs", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["value"] for r in d["rows"]] == [6, 10]


@pytest.mark.parametrize("args, msg", [
    (["experiment", "--order", "ABZ"], "unknown motion letter 'Z'"),
    (["experiment", "--order", "ABA"], "motion 'A' is repeated"),
    (["experiment", "--levels", "1"], "--levels: n_levels (N_q, motion elements) must be an integer from 2 to 1000"),
    (["experiment", "--verify", "--tolerance", "0"], "--tolerance: tolerance_deg"),
    (["experiment", "--threshold", "minus"], "--threshold must be a number"),
    (["experiment", "--threshold", "nan"], "finite number"),
    (["orders", "--motions", "AQ"], "unknown motion letter 'Q'"),
    (["sweep", "--param", "colour", "--values", "1"], "--param must be one of"),
    (["sweep", "--param", "levels", "--values", "4,x"], "--values must be a number"),
    (["bogus"], "invalid choice"),
])
def test_bad_options_one_line_exit_2(capsys, args, msg):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1


def test_imitate_with_knowledge_dir(tmp_path, capsys):
    from imitlab.paths import data_dir
    a = str(data_dir() / "radio_gymnastics" / "A.csv")
    kb = tmp_path / "kb"
    assert main(["imitate", a, "--knowledge", str(kb), "--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert (kb / "manifest.json").exists()
    manifest = json.loads((kb / "manifest.json").read_text())
    from imitlab.config import ImitatorConfig
    from imitlab.joints import JOINT_LIMITS_DEG
    stored = ImitatorConfig.from_dict(manifest["params"])  # the whole configuration, serialised
    assert stored.replace(limits=None) == ImitatorConfig()
    assert stored.limits_dict == {j: tuple(v) for j, v in JOINT_LIMITS_DEG.items()}  # the limits used
    assert first["learning_cost"] == len(manifest["db_k"])
    assert main(["imitate", a, "--knowledge", str(kb), "--name", "A2", "--out", str(tmp_path / "o.csv"), "--json"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["learning_cost"] == 0 and (tmp_path / "o.csv").exists()
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s;neck_yaw\n")
    assert main(["imitate", str(bad)]) == 2
    assert "wrong delimiter" in capsys.readouterr().err


@pytest.mark.shared
def test_import_rcb_cli(tmp_path, capsys, shared):
    src = shared / "kondo" / "rcb" / "2HV011RC_Bow.RCB"
    assert main(["import-rcb", str(src), "--out", str(tmp_path / "bow.csv")]) == 0
    assert (tmp_path / "bow.csv").exists()
    bad = tmp_path / "x.RCB"
    bad.write_text("hello")
    assert main(["import-rcb", str(bad)]) == 2


def test_experiment_verify_reports_the_extra_cost(capsys):
    assert main(["experiment", "--verify", "--tolerance", "0.25", "--stand", "--no-physics", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["params"]["verify"] is True and d["params"]["tolerance_deg"] == 0.25
    assert d["extra_cost"] == d["total_cost"] - d["unverified_cost"] > 0
    assert d["max_modified_error_deg"] <= 0.25
    assert d["upright"] == dict.fromkeys("ABCDEFG")  # --no-physics: the key is there, the check was not run
    assert all(v["stands"] for v in d["verification"].values())  # --stand: the physics step ran
    assert main(["experiment", "--tolerance", "0.25"]) == 0  # the check is on by default
    out = capsys.readouterr().out
    assert "verified reuse (tolerance 0.25 deg)" in out and f"{d['extra_cost']} more than without" in out
    assert main(["experiment", "--no-verify", "--stand", "--no-physics"]) == 2  # --stand needs the check
    assert main(["experiment", "--preset", "paper", "--no-physics", "--json"]) == 0
    p = json.loads(capsys.readouterr().out)
    assert p["params"]["verify"] is False and p["params"]["shape_tolerance"] == 0 and "extra_cost" not in p


def test_variants_json_is_issue_17s_table(capsys):
    """``variants --json``: the four variants by default, per variant the familiar count, the errors and
    the sources; the same figures as experiments.reuse_variants."""
    from imitlab.experiments import DEFAULT_VARIANTS
    assert main(["variants", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert [(v["tempo"], v["amplitude"]) for v in res["variants"]] == list(DEFAULT_VARIANTS)
    for v in res["variants"]:
        assert set(v) >= {"familiar", "driving", "modified_errors_deg", "sources", "max_error_deg", "over_4"}
        assert v["familiar"] == len(v["modified_errors_deg"]) == sum(s != "learned" for s in v["sources"].values())
        assert v["familiar"] >= 0.9 * v["driving"] and v["max_error_deg"] <= 4.0, v["label"]
    assert main(["variants", "--tempo", "1.1", "--amplitude", "0.95", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert [(v["tempo"], v["amplitude"]) for v in res["variants"]] == [(1.1, 0.95)]


@pytest.mark.parametrize("args, msg", [(["--tempo", "fast"], "--tempo must be a number"),
                                       (["--tempo", "0"], "between 0.25 and 4"),
                                       (["--amplitude", "1,,2"], "comma-separated"),
                                       (["--amplitude", "-1"], "between 0.25 and 4"),
                                       (["--tempo", "nan"], "finite")])
def test_variants_bad_factors_one_line_exit_2(capsys, args, msg):
    assert main(["variants", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and msg in err, err
