"""Widget callbacks as plain functions: results, and messages instead of tracebacks."""

import numpy as np
import pytest

from imitlab.experiments import precompute
from imitlab.viz.panels import (
    DMPPanel,
    ElementsPanel,
    ExperimentPanel,
    MotionBrowser,
    RecognitionPanel,
    SymbolPanel,
    grid_html,
    quantisation_summary,
)
from imitlab.viz.widgets import JointSliders


@pytest.fixture(scope="module")
def pieces(M):
    return precompute(M, min_threshold=-300)


def test_quantisation_error_falls_with_levels():
    q = np.linspace(-5, 190, 500)
    errs = [quantisation_summary(q, -5, 190.6, n)["error_deg"] for n in (2, 5, 10, 20, 50)]
    assert all(a > b for a, b in zip(errs, errs[1:], strict=False))


def test_elements_panel(M):
    p = ElementsPanel(M["A"])
    p.levels.value = 4
    assert p.last["n_levels"] == 4 and "step" in p.status.value


def test_symbol_panel_and_bad_combination(M):
    p = SymbolPanel(M["A"])
    r = p.update("l_shoulder_pitch", 20, 10)
    assert r["length_scores"][0] > r["length_scores"][2]  # longer sequence, lower log P
    # the panel observes exactly what the imitation system observes (eq. 7)
    from imitlab.imitator import Imitator
    _, O = Imitator().observe(M["A"])
    np.testing.assert_array_equal(r["O"], O[:, M["A"].joint_names.index("l_shoulder_pitch")])
    p.states.value = 60  # more states than the observed frames
    assert "fewer than the N = 60 HMM states" in p.status.value and "Traceback" not in p.status.value


def test_recognition_panel_threshold_changes_decisions(pieces):
    p = RecognitionPanel(pieces)
    strict = p.update(-20.0)
    loose = p.update(-250.0)
    assert strict["total_cost"] > loose["total_cost"]
    assert "learning cost" in loose["html"]
    assert p.threshold.min == -300.0
    from imitlab.viz.widgets import guarded
    assert guarded(p.status)(p.update)(-400.0) is None  # below what was precomputed: a message
    assert "below" in p.status.value


def test_dmp_panel_scaling(M):
    p = DMPPanel(M["A"])
    base = p.update("l_shoulder_pitch", 200, 1.0, 1.0, 0.0)
    assert base["error_deg"] < 0.1
    slow = p.update("l_shoulder_pitch", 200, 1.0, 2.0, 0.0)
    assert len(slow["out"]) == 2 * len(base["out"])
    p.r0.value = 2.0  # the widget recomputes: the deviation from y_m doubles, and the status says so
    r = p.last
    y_m = r["xi"].y_m
    assert np.ptp(r["out"]) == pytest.approx(2 * np.ptp(base["out"]), rel=0.05)
    np.testing.assert_allclose(r["out"][100:] - y_m, 2 * (base["out"][100:] - y_m), atol=0.5)
    assert "amplitude ×2" in p.status.value


def test_motion_browser_pose_and_bad_time(M):
    b = MotionBrowser(M)
    pose = b.pose_at("A", 1.0)
    k = int(np.argmin(np.abs(M["A"].t - 1.0)))  # 1.0 s is a sample: the pose is that frame
    assert pose == pytest.approx(dict(zip(M["A"].joint_names, M["A"].q[k], strict=True)), abs=1e-9)
    b.choice.value = "C"  # the dropdown recomputes for C
    assert b.last["motion"] is M["C"] and b.status.value.find("C:") >= 0
    with pytest.raises(ValueError, match="outside"):
        b.pose_at("A", 99.0)


def test_experiment_panel_rejects_too_many_states(M):
    p = ExperimentPanel(M)
    with pytest.raises(ValueError, match="more than the 56 frames"):
        p.update(80, 10, -100.0)
    p.states.value = 30  # through the widget: Table II recomputed with N = 30
    assert p.last["params"]["n_states"] == 30 and "N = 30" in p.status.value
    assert sum(d.learned for row in p.last["decisions"].values() for d in row) == p.last["total_cost"]


def test_joint_sliders_message_not_traceback():
    s = JointSliders()
    s.sliders["l_knee"].value = -30.0
    assert s.pose["l_knee"] == -30.0
    s._callback("l_knee", 500.0)
    assert "outside its range" in s.status.value


def test_grid_html():
    from imitlab.imitator import Decision
    html = grid_html({"A": [Decision(True, "A", "A")] * 17,
                      "B": [Decision(False, "A", "B")] * 9 + [Decision(True, "B", "B")] * 8})
    assert html.count("A→B") == 9 and html.count("#a9cce3") == 9 and html.count("#f6c28b") == 17 + 8
    assert "<th>17</th><th>8</th>" in html  # the learning cost row


def test_variant_panel_answers_make_b_faster(M):
    """Notebook 07's sliders: B at tempo ×1.25 keeps its shoulder roll familiar, from B, within 4°;
    the status line says so.  The far corner (tempo ×1.6, amplitude ×0.7) is still reused within 4° at the
    defaults (the phase map and the relative blur); the paper's method learns it, and says that."""
    from imitlab.config import ImitatorConfig
    from imitlab.viz.panels import VariantPanel
    p = VariantPanel(M, motion="B", joint="l_shoulder_roll")
    r = p.refresh()
    assert r["familiar"] and r["source"] == "B" and r["error_deg"] <= 4.0, r["error_deg"]
    assert len(r["t"]) == round(len(M["B"]) / 1.25)
    assert "modified from B" in p.status.value and "driving joints familiar" in p.status.value
    assert len(r["familiar_driving"]) >= 0.9 * len(r["driving"])
    size = p.base.size
    p.tempo.value, p.amplitude.value = 1.6, 0.7
    far = p.last
    assert (far["tempo"], far["amplitude"]) == (1.6, 0.7)
    assert far["familiar"] and far["error_deg"] <= 4.0 and "modified from B" in p.status.value
    q = VariantPanel(M, motion="B", joint="l_shoulder_roll", config=ImitatorConfig.paper())
    q.refresh()
    q.tempo.value, q.amplitude.value = 1.6, 0.7
    assert not q.last["familiar"] and "learned" in q.status.value
    assert p.imitator.knowledge.size == size  # each variant is imitated on a copy


def test_live_parameters_panel_recomputes_and_caches(M):
    from imitlab.experiments import decisions_at
    from imitlab.viz.panels import LiveParametersPanel

    p = LiveParametersPanel(M)
    first = p.refresh()
    from imitlab.experiments import table2

    assert not first["cached"] and first["table2"]["total_cost"] == table2(M)["total_cost"]  # the defaults
    assert "orders" in p.timing.value and f"learning cost {table2(M)['total_cost']}" in p.status.value
    grid = p.grid.value
    p.states.value = 10  # other HMMs: other scores, other decisions
    fewer = p.last
    assert not fewer["cached"] and p.grid.value != grid
    assert fewer["table2"]["table"] == decisions_at(fewer["pieces"], "ABCDEFG")["table"]
    assert len(fewer["orders"]["orders"]) == 5040 and len(fewer["table3"]["rows"]) == 24
    p.states.value = 20  # back: the pieces come from the cache
    assert p.last["cached"] and p.grid.value == grid and "cached" in p.timing.value
    p.threshold.value = -250.0  # Th re-decides from the same pieces
    assert p.last["cached"] and p.last["table2"]["total_cost"] < first["table2"]["total_cost"]
    with pytest.raises(ValueError, match="finite"):
        p.update(20, 10, float("nan"))
    with pytest.raises(ValueError, match="more than the 56 frames"):
        p.update(60, 10, -100.0)


def test_threshold_curve_panel_reads_both_curves_at_the_slider():
    """Notebook 05's curve panel: the shares at the slider's Th are the curves' values there (linear
    between the measured thresholds); a Th that is not a number is refused in the status line."""
    from imitlab.viz.panels import ThresholdCurvePanel
    curves = {"paper": [{"threshold": -200.0, "variants": 0.9, "random": 0.4},
                        {"threshold": -100.0, "variants": 0.8, "random": 0.1}],
              "defaults": [{"threshold": -200.0, "variants": 0.99, "random": 0.02},
                           {"threshold": -100.0, "variants": 0.97, "random": 0.02}]}
    p = ThresholdCurvePanel(curves, threshold=-100.0)
    r = p.refresh()
    assert r["at"]["paper"] == {"variants": 0.8, "random": 0.1}
    p.threshold.value = -150.0
    assert p.last["at"]["paper"]["random"] == pytest.approx(0.25)
    assert "25.0%" in p.html.value and "98.0%" in p.html.value
    p.update(-120.0)
    with pytest.raises(ValueError, match="finite"):
        p.update(float("nan"))
