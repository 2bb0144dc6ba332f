"""Every figure the panels and plots make: every visible axis labelled, heatmaps with colour bars,
integer ticks where the quantity is an integer."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from imitlab.experiments import decisions_at, precompute  # noqa: E402
from imitlab.viz import panels, plots  # noqa: E402


def _figures(make):
    plt.close("all")
    make()
    figs = [plt.figure(n) for n in plt.get_fignums()]
    assert figs, "nothing was drawn"
    return figs


def _assert_labelled(make, what):
    for fig in _figures(make):
        missing = plots.unlabelled_axes(fig)
        assert not missing, f"{what}: axes without x/y labels: {missing}"
    plt.close("all")


def test_unlabelled_axes_finds_a_missing_label():
    fig, ax = plt.subplots(1, 2)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("deg")
    ax[1].set_title("bare")
    assert plots.unlabelled_axes(fig) == ["bare"]
    plt.close(fig)


def test_panel_figures_are_labelled(M, T2):
    A = M["A"]
    p = panels.ElementsPanel(A)
    _assert_labelled(lambda: p.draw(p.update("l_shoulder_pitch", 10)), "ElementsPanel")
    s = panels.SymbolPanel(A)
    r = s.update("l_shoulder_pitch", 20, 10)
    _assert_labelled(lambda: s.draw(r), "SymbolPanel")
    d = panels.DMPPanel(A)
    _assert_labelled(lambda: d.draw(d.update("l_shoulder_pitch", 50, 1.0, 1.0, 0.0)), "DMPPanel")
    b = panels.MotionBrowser(M)
    _assert_labelled(lambda: b.draw(b.update("A")), "MotionBrowser")
    e = panels.ExperimentPanel(M)
    _assert_labelled(lambda: e.draw(T2), "ExperimentPanel")


def test_plot_figures_are_labelled(M, T2):
    from imitlab.experiments import all_orders
    _assert_labelled(lambda: plots.plot_kinematic_chain({"l_shoulder_pitch": 90}), "kinematic chain")
    _assert_labelled(lambda: plots.plot_joints(M["A"], ["l_knee", "l_shoulder_pitch"]), "joints")
    from imitlab.viz.panels import ModifyPanel
    mp = ModifyPanel(M, "B", "D", "l_shoulder_pitch")
    _assert_labelled(lambda: mp.draw(mp.update("B", "D", "l_shoulder_pitch")), "ModifyPanel")
    _assert_labelled(lambda: plots.plot_fig7(T2["fig7"]), "Fig. 7")
    _assert_labelled(lambda: plots.plot_fig1(), "Fig. 1")
    _assert_labelled(lambda: plots.plot_fig2(), "Fig. 2")
    pieces = precompute(M, "ABDG")
    res = all_orders(M, "ABDG", pieces=pieces)
    _assert_labelled(lambda: plots.plot_orders(res["orders"], res["pareto"]), "orders")
    rows = [{"order": o["order"], "cost": o["cost"], "error": o["error"]} for o in res["orders"]]
    _assert_labelled(lambda: plots.plot_table3(rows), "Table III")
    p = precompute(M, min_threshold=-300)
    d = decisions_at(p, "ABCDEFG", -100.0)
    _assert_labelled(lambda: plots.plot_logp_strip(d["scores"], d["decisions"], -100.0), "log P strip")


def test_heatmaps_have_colour_bars_and_integer_ticks(M):
    s = panels.SymbolPanel(M["A"])
    r = s.update("l_shoulder_pitch", 20, 10)
    fig = _figures(lambda: plots.plot_hmm(r["symbol"]))[0]
    images = [ax for ax in fig.axes if ax.images]
    assert len(images) == 2
    assert len(fig.axes) == 4  # two heatmaps, two colour bars
    for ax in images:
        for ticks in (ax.get_xticks(), ax.get_yticks()):
            assert np.allclose(ticks, np.round(ticks)), f"fractional ticks on {ax.get_title()}: {ticks}"
    plt.close("all")


def test_fig7_names_joints_and_shows_small_learned_bars(T2):
    ax = plots.plot_fig7(T2["fig7"])
    labels = [t.get_text() for t in ax.get_xticklabels()]
    # one bar pair per driving joint, in Fig. 7's order, each named as the paper names it ("D2") and by joint
    assert labels == [f"{f['motion']}{f['joint_number']} · {f['joint']}" for f in T2["fig7"]]
    assert len(ax.patches) == 2 * len(T2["fig7"])
    assert ax.get_yscale() == "log"
    heights = np.array([b.get_height() for b in ax.patches])
    lo, hi = np.log10(ax.get_ylim())
    # every bar, learned ones included, rises at least a tenth of the axis above its bottom
    assert np.all((np.log10(heights) - lo) / (hi - lo) > 0.1), heights.min()
    plt.close("all")
