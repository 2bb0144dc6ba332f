"""What a learner's clone has: the CMU excerpt in data/mocap/cmu reads and retargets without ../shared,
and is exactly what imitlab writes from the full trials; and hmmlearn's one expected warning of a
left-to-right model is filtered where it arises, no other."""

import logging

import numpy as np

from imitlab.io.cmu_excerpt import SEGMENTS, excerpt_dir, segment_files, write_excerpt


def test_excerpt_is_what_imitlab_writes_from_the_full_trials(shared, tmp_path):
    written = write_excerpt(shared / "mocap" / "cmu", tmp_path)
    shipped = excerpt_dir()
    assert sorted(p.name for p in written) == sorted(p.name for p in shipped.glob("*.a[ms][cf]"))
    for p in written:
        assert p.read_bytes() == (shipped / p.name).read_bytes(), f"{p.name} differs from the shipped excerpt"
    assert sum(p.stat().st_size for p in written) < 1_200_000  # about a tenth of the three full trials


def test_a_clone_without_shared_reads_the_excerpt(monkeypatch):
    monkeypatch.setenv("IMITLAB_SHARED_DIR", "/nonexistent")
    from imitlab.human import STUDENT, TEACHER, load_exercises
    motions, infos, skipped, rets = load_exercises(cache=False)
    assert set(motions) == set(TEACHER) | set(STUDENT)
    assert list(skipped) == ["JumpJack_13_30"] and "shorter than" in skipped["JumpJack_13_30"]
    assert {p.stem for p in segment_files()} == set(SEGMENTS)
    for name, info in infos.items():
        assert info["clip_file"].endswith(f"{name}.amc")
        m = motions[name]
        assert m.q.shape[1] == 17 and m.duration >= 2.0
    # the periods are the known ones (jumping jacks ≈ 1.1 s, jog ≈ 0.7 s)
    assert abs(infos["JumpJack_14_14"]["period_s"] - 1.1) < 0.1
    assert abs(infos["Jog_14_14"]["period_s"] - 0.7) < 0.1


def test_the_person_beside_the_robot_without_shared(monkeypatch):
    monkeypatch.setenv("IMITLAB_SHARED_DIR", "/nonexistent")
    from imitlab.course.nb10 import person_segments
    from imitlab.human import load_exercises
    motions, infos, _, _ = load_exercises()
    segs = person_segments(motions, infos, (0.0, 0.3, 0.0), fast=True)
    assert len(segs) == 3
    for name, (m, s, e) in segs.items():
        assert s.shape == e.shape and s.shape[0] == len(m) and s.shape[2] == 3, name
        assert np.ptp(e[:, :, 2]) > 0.01  # the skeleton moves


def test_hmmlearn_zero_row_warning_is_filtered_only_in_fit(caplog):
    from imitlab.symbols import MotionSymbol, _ExpectedZeroRows
    # 25 frames for 20 states: Baum-Welch never leaves the last states, hmmlearn warns about their rows
    o = np.r_[np.zeros(20, int), np.full(5, 3)]
    with caplog.at_level(logging.WARNING, logger="hmmlearn"):
        s = MotionSymbol(n_states=20, n_levels=10).fit(o)
    assert not [r for r in caplog.records if "zero sum" in r.getMessage()], caplog.text
    assert np.allclose(s.transmat_.sum(axis=1), 1.0)
    f = _ExpectedZeroRows()
    keep = logging.LogRecord("hmmlearn.base", logging.WARNING, "", 0, "Model is not converging.", None, None)
    drop = logging.LogRecord("hmmlearn.base", logging.WARNING, "", 0, "Some rows of transmat_ have zero sum "
                             "because no transition from the state was ever observed.", None, None)
    assert f.filter(keep) and not f.filter(drop)
    assert not [x for x in logging.getLogger("hmmlearn.base").filters if isinstance(x, _ExpectedZeroRows)]  # removed


def test_a_grid_of_long_names_can_wrap_to_the_page():
    """10's cross-person grid: names like JumpJack_13_29 may break at '_' and '→'; Table II's stay whole."""
    from imitlab.imitator import Decision
    from imitlab.viz.panels import grid_html
    long = grid_html({"JumpJack_13_29": [Decision(True, "JumpJack_13_29", "JumpJack_13_29")] * 17,
                      "JumpJack_14_14": [Decision(False, "JumpJack_13_29", "JumpJack_14_14")] * 17})
    assert "JumpJack_<wbr>13_<wbr>29→<wbr>JumpJack_<wbr>14_<wbr>14" in long and "overflow-x:auto" in long
    short = grid_html({"A": [Decision(True, "A", "A")] * 17, "B": [Decision(False, "A", "B")] * 17})
    assert "<wbr>" not in short and short.count("A→B") == 17


def test_the_human_command_runs_on_a_clone_without_shared(monkeypatch, capsys):
    """``python -m imitlab human`` on a learner's clone: the excerpt serves, and reuse across people works."""
    monkeypatch.setenv("IMITLAB_SHARED_DIR", "/nonexistent")
    import json

    from imitlab.cli import main
    from imitlab.human import data_source
    assert data_source() == excerpt_dir()
    assert main(["human", "--no-physics", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["total_cost"] < res["scratch"]["total_cost"]
    assert any(res["familiar"]["JumpJack_14_14"].get(j) == "JumpJack_13_29" for j in ("l_shoulder_roll",
                                                                                     "r_shoulder_roll"))
