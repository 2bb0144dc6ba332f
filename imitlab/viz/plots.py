"""matplotlib figures used by the notebooks."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..joints import JOINT_NAMES
from ..paper import THRESHOLD
from ..robot import forward_kinematics, pose_vector

#: Parent -> child links of the kinematic chain drawn as a stick figure (body and site names).
CHAIN = [
    ("torso", "head"), ("head", "head_top"),
    ("torso", "l_shoulder"), ("l_shoulder", "l_upper_arm"), ("l_upper_arm", "l_forearm"), ("l_forearm", "l_hand_tip"),
    ("torso", "r_shoulder"), ("r_shoulder", "r_upper_arm"), ("r_upper_arm", "r_forearm"), ("r_forearm", "r_hand_tip"),
    ("torso", "l_hip"), ("l_hip", "l_thigh"), ("l_thigh", "l_shank"), ("l_shank", "l_ankle"), ("l_ankle", "l_foot"),
    ("l_foot", "l_sole"),
    ("torso", "r_hip"), ("r_hip", "r_thigh"), ("r_thigh", "r_shank"), ("r_shank", "r_ankle"), ("r_ankle", "r_foot"),
    ("r_foot", "r_sole"),
]


def plot_kinematic_chain(pose=None, ax=None, *, title="KHR-2HV kinematic chain"):
    """Front (y-z) and side (x-z) stick figures of the chain at a pose.

    Parameters
    ----------
    pose : dict or array_like, optional
        ``{joint: degrees}`` or a 17-vector; default the zero pose.
    ax : pair of Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    q = pose_vector(pose) if (pose is None or isinstance(pose, dict)) else np.asarray(pose, float)
    fk = forward_kinematics(q)
    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(8, 4.8), sharey=True)
    else:
        fig = ax[0].figure
    for a, (i, label) in zip(ax, [(1, "y (m), robot's left"), (0, "x (m), forward")], strict=False):
        for parent, child in CHAIN:
            p, c = fk[parent][0], fk[child][0]
            colour = "tab:blue" if child.startswith("l_") else "tab:red" if child.startswith("r_") else "k"
            a.plot([p[i], c[i]], [p[2], c[2]], "-o", color=colour, ms=3, lw=2)
        a.set_xlabel(label)
        a.set_ylabel("z (m), up from the torso origin")
        a.set_xlim(-0.22, 0.22)  # the same scale in both views, so neither is squashed
        a.set_aspect("equal", adjustable="box")
        a.grid(alpha=0.3)
    # seen from the front (facing the robot), the robot's left (+y) is on the viewer's right
    ax[0].set_title("front (facing the robot)")
    ax[1].set_title("side (from the robot's right)")
    fig.suptitle(title)
    return fig


def plot_joints(motion, joints=None, ax=None, **kw):
    """Angles in degrees against time for some joints of a Motion.

    Every joint has a colour of its own (tab20, by its place in JOINT_NAMES, the same in every
    plot), and the right side's joints are dashed, so that up to 17 curves stay apart; the legend
    sits beside the plot, not over it."""
    joints = list(joints) if joints is not None else list(motion.joint_names)
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.5), layout="constrained")
    colours = plt.get_cmap("tab20").colors
    for j in joints:
        k = JOINT_NAMES.index(j) if j in JOINT_NAMES else len(colours) - 1
        style = {"color": colours[k % len(colours)], "ls": "--" if j.startswith("r_") else "-", **kw}
        ax.plot(motion.t, motion.column(j), label=j, **style)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize=7, ncol=1 if len(joints) <= 9 else 2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    return ax


__all__ = ["plot_kinematic_chain", "plot_joints", "plot_fig7", "plot_orders", "plot_fig1", "plot_fig2",
           "plot_threshold_curves",
           "plot_hmm", "plot_symbol_panel", "plot_logp_strip", "plot_table3", "CHAIN", "JOINT_NAMES",
           "unlabelled_axes"]


def unlabelled_axes(fig) -> list[str]:
    """Titles (or indices) of the visible axes of ``fig`` missing an x or a y label.

    Colour bars count as labelled when their long axis is; diagrams drawn with the axis off
    (``ax.axis("off")``) have no axes to label.
    """
    out = []
    for k, ax in enumerate(fig.axes):
        if not ax.axison:
            continue
        is_cbar = hasattr(ax, "_colorbar") or ax.get_label() == "<colorbar>"
        x, y = ax.get_xlabel().strip(), ax.get_ylabel().strip()
        if not x:  # a twin (twinx) shares its x axis, and its label, with the axes it twins
            x = next((o.get_xlabel() for o in ax.get_shared_x_axes().get_siblings(ax) if o is not ax
                      and o.get_xlabel()), "")
        if is_cbar:
            ok = bool(x or y)
        else:
            ok = bool(x) and (bool(y) or not ax.yaxis.get_visible() or not ax.get_yticklabels())
        if not ok:
            out.append(ax.get_title() or f"axes {k}")
    return out


def plot_fig7(fig7, ax=None):
    """Fig. 7: motion error (eq. 16) of each driving joint, imitative beside learned.

    Bars are labelled ``motion · joint name`` (the paper's "D2" is D's joint 2); the y axis is
    logarithmic so that the learned errors (hundredths of a degree) are as visible as the
    modified ones (degrees).
    """
    from ..paper import FIG7_MAX_MODIFIED_DEG

    if ax is None:
        _, ax = plt.subplots(figsize=(12, 4.2))
    labels = [f"{f['motion']}{f['joint_number']} · {f['joint']}" for f in fig7]
    x = np.arange(len(fig7))
    floor = 1e-3
    err = np.maximum([f["error_deg"] for f in fig7], floor)
    learned = np.maximum([f["learned_error_deg"] for f in fig7], floor)
    colours = ["tab:blue" if f["modified"] else "tab:orange" for f in fig7]
    ax.bar(x - 0.2, err, 0.4, color=colours, label="imitative (blue: modified, orange: learned)")
    ax.bar(x + 0.2, learned, 0.4, color="0.45", label="had it been learned")
    ax.axhline(FIG7_MAX_MODIFIED_DEG, color="k", ls="--", lw=0.8, label=f"paper: modified ≤ {FIG7_MAX_MODIFIED_DEG:g}°")
    ax.set_yscale("log")
    ax.set_ylim(floor, max(10.0, float(np.max(err)) * 2))
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=90, fontsize=7)
    ax.set_xlabel("motion and driving joint (paper's joint number · imitlab name)")
    ax.set_ylabel("motion error err (deg, eq. 16, log scale)")
    ax.legend(fontsize=8, loc="upper left")
    ax.figure.tight_layout()
    return ax


def plot_orders(orders, pareto, ax=None):
    """Every learning order as a point of (cost, summed error), with the Pareto front."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    c = np.array([o["cost"] for o in orders])
    e = np.array([o["error"] for o in orders])
    jitter = np.random.default_rng(0).uniform(-0.25, 0.25, len(c))
    ax.scatter(c + jitter, e, s=4, alpha=0.3, label=f"{len(orders)} orders")
    ax.plot([p["cost"] for p in pareto], [p["error"] for p in pareto], "r.-", label="Pareto front")
    ax.set_xlabel("learning cost (joints learned, jittered ±0.25)")
    ax.set_ylabel("summed motion error (deg)")
    ax.legend()
    return ax


def plot_fig1(n_states: int = 5, ax=None):
    """The paper's Fig. 1: a left-to-right HMM; each state S_i stays (a_ii) or moves on (a_i,i+1)
    and emits a motion element u_j with probability b_Si(u_j)."""
    from matplotlib.patches import Circle, FancyArrowPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(10, 2.6))
    xs = np.arange(n_states) * 1.6
    for i, x in enumerate(xs):
        ax.add_patch(Circle((x, 0), 0.38, fc="#dbe9f6", ec="tab:blue", lw=1.5))
        ax.text(x, 0, f"$S_{{{i + 1}}}$", ha="center", va="center", fontsize=13)
        ax.add_patch(FancyArrowPatch((x - 0.2, 0.36), (x + 0.2, 0.36), connectionstyle="arc3,rad=-1.8",
                                     arrowstyle="-|>", mutation_scale=12, color="k"))
        ax.text(x, 0.98, f"$a_{{{i + 1}{i + 1}}}$", ha="center", fontsize=10)
        ax.add_patch(FancyArrowPatch((x, -0.4), (x, -0.95), arrowstyle="-|>", mutation_scale=10, color="tab:orange"))
        ax.text(x + 0.08, -0.72, f"$b_{{S_{{{i + 1}}}}}(u_j)$", fontsize=9, color="tab:orange")
        if i + 1 < n_states:
            ax.add_patch(FancyArrowPatch((x + 0.4, 0), (xs[i + 1] - 0.4, 0), arrowstyle="-|>", mutation_scale=12))
            ax.text((x + xs[i + 1]) / 2, 0.1, f"$a_{{{i + 1}{i + 2}}}$", ha="center", fontsize=10)
    ax.text(xs[0] - 0.9, 0, "start", ha="right", va="center")
    ax.add_patch(FancyArrowPatch((xs[0] - 0.85, 0), (xs[0] - 0.4, 0), arrowstyle="-|>", mutation_scale=12))
    ax.text(xs[-1] / 2, -1.25, "motion elements $u_1 … u_{N_q}$ (the quantised joint angle)", ha="center",
            color="tab:orange")
    ax.set_xlim(xs[0] - 1.6, xs[-1] + 0.8)
    ax.set_ylim(-1.45, 1.25)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"Fig. 1: a left-to-right HMM with N = {n_states} states")
    return ax


#: The boxes of the paper's Fig. 2 and the imitlab modules that implement them.
FIG2_BOXES = [
    ("instructed motion\nPos_A (T_A frames)", "imitlab.motion · gymnastics · io.rcb", (0.0, 2.0), "#eeeeee"),
    ("motion elements\nO_A (eq. 1, 7)", "imitlab.elements", (2.3, 2.0), "#dbe9f6"),
    ("recognise: λ_recog,\nlog P(O_A|λ) (eq. 8)", "imitlab.symbols · imitator.familiarity", (4.6, 2.0), "#dbe9f6"),
    ("log P < Th?", "imitlab.imitator.judge", (6.9, 2.0), "#fff3c4"),
    ("learn: λ_A (Baum-Welch)\nξ_A (DMP, eq. 3–6)", "imitlab.symbols · imitlab.dmp", (6.9, 3.6), "#f6c28b"),
    ("modify: E_A, D_recog,\nξ_recog→A (eq. 10–14)", "imitlab.imitator.modify", (6.9, 0.4), "#a9cce3"),
    ("motion knowledge\nDB_K, DB_M (eq. 9, 15)", "imitlab.knowledge", (4.6, 0.4), "#e3f1df"),
    ("imitative motion\nPos_A^imit → robot", "imitlab.dmp.rollout · sim · viz", (9.2, 2.0), "#eeeeee"),
]


def plot_fig2(ax=None):
    """The paper's Fig. 2 (the system: recognising, learning and modifying parts), each box with
    the imitlab module that implements it."""
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    if ax is None:
        _, ax = plt.subplots(figsize=(13, 5))
    centres = {}
    for title, module, (x, y), colour in FIG2_BOXES:
        ax.add_patch(FancyBboxPatch((x - 1.0, y - 0.55), 2.0, 1.1, boxstyle="round,pad=0.05", fc=colour, ec="0.3"))
        ax.text(x, y + 0.15, title, ha="center", va="center", fontsize=9)
        ax.text(x, y - 0.4, module, ha="center", va="center", fontsize=7, family="monospace", color="#444")
        centres[title.split("\n")[0]] = (x, y)

    def arrow(a, b, text=""):
        (x0, y0), (x1, y1) = centres[a], centres[b]
        dx, dy = x1 - x0, y1 - y0
        sx = 1.0 if abs(dx) > abs(dy) else 0.0
        p0 = (x0 + np.sign(dx) * 1.05 * sx, y0 + np.sign(dy) * 0.6 * (1 - sx))
        p1 = (x1 - np.sign(dx) * 1.05 * sx, y1 - np.sign(dy) * 0.6 * (1 - sx))
        ax.add_patch(FancyArrowPatch(p0, p1, arrowstyle="-|>", mutation_scale=12, color="0.2"))
        if text:
            ax.text((p0[0] + p1[0]) / 2 + 0.08, (p0[1] + p1[1]) / 2, text, fontsize=8, color="#b35900")

    arrow("instructed motion", "motion elements")
    arrow("motion elements", "recognise: λ_recog,")
    arrow("recognise: λ_recog,", "log P < Th?")
    arrow("log P < Th?", "learn: λ_A (Baum-Welch)", "yes: unfamiliar")
    arrow("log P < Th?", "modify: E_A, D_recog,", "no: familiar")
    arrow("modify: E_A, D_recog,", "motion knowledge")
    arrow("motion knowledge", "recognise: λ_recog,")
    for src in ("learn: λ_A (Baum-Welch)", "modify: E_A, D_recog,"):
        (x0, y0), (x1, y1) = centres[src], centres["imitative motion"]
        ax.add_patch(FancyArrowPatch((x0 + 1.05, y0), (x1 - 0.6, y1 + np.sign(y0 - y1) * 0.6),
                                     arrowstyle="-|>", mutation_scale=12, color="0.2"))
    (x0, y0), (x1, y1) = centres["learn: λ_A (Baum-Welch)"], centres["motion knowledge"]
    ax.add_patch(FancyArrowPatch((x0 - 1.05, y0 - 0.2), (x1 - 0.4, y1 + 0.6), arrowstyle="-|>",
                                 mutation_scale=12, color="0.2", connectionstyle="arc3,rad=0.35"))
    ax.text(3.2, 3.6, "DB_K ∪ {(λ_A, ξ_A)}", fontsize=8, color="#b35900")
    ax.set_xlim(-1.2, 10.4)
    ax.set_ylim(-0.4, 4.4)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("Fig. 2: the imitation system, one joint at a time (grey: the imitlab module of each box)")
    return ax


def plot_hmm(symbol, axes=None):
    """A motion symbol λ = {A, B} (eq. 2) as two heatmaps with colour bars and integer ticks."""
    from matplotlib.ticker import MaxNLocator

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    fig = axes[0].figure
    A, B = symbol.transmat_, symbol.emissionprob_
    n, k = B.shape
    # states are S_1 … S_N, as in the paper, in every plot; elements u_0 … u_(N_q−1), as in notebook 03
    im = axes[0].imshow(A, cmap="viridis", vmin=0, vmax=1, extent=(0.5, n + 0.5, n + 0.5, 0.5))
    axes[0].set_title("A: a_ij = P(S_j next | S_i)")
    axes[0].set_xlabel("next state S_j")
    axes[0].set_ylabel("state S_i")
    fig.colorbar(im, ax=axes[0], label="probability")
    im = axes[1].imshow(B, cmap="magma", aspect="auto", vmin=0, vmax=1, extent=(-0.5, k - 0.5, n + 0.5, 0.5))
    axes[1].set_title("B: b_Si(u_j) = P(u_j | S_i)")
    axes[1].set_xlabel("motion element u_j (0 = θ_min … N_q−1 = θ_max)")
    axes[1].set_ylabel("state S_i")
    fig.colorbar(im, ax=axes[1], label="probability")
    for a in axes[:2]:
        a.xaxis.set_major_locator(MaxNLocator(integer=True))
        a.yaxis.set_major_locator(MaxNLocator(integer=True))
    return axes


def plot_symbol_panel(r):
    """Notebook 04's panel: λ's A and B, the Viterbi path over O, and log P against T."""
    from matplotlib.ticker import MaxNLocator

    fig, ax = plt.subplots(2, 2, figsize=(11, 7.2), layout="constrained")
    ax = ax.ravel()
    plot_hmm(r["symbol"], ax[:2])
    a2 = ax[2]
    l1 = a2.plot(r["t"], r["O"], ".", color="tab:blue", label="O: motion element (left axis)")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("motion element o_t")
    a2.yaxis.set_major_locator(MaxNLocator(integer=True))
    tw = a2.twinx()
    l2 = tw.step(r["t"], np.asarray(r["states"]) + 1, "r", where="mid", label="Viterbi state S_i (right axis)")
    tw.set_ylabel("Viterbi state S_i", color="r")
    tw.yaxis.set_major_locator(MaxNLocator(integer=True))
    a2.legend(l1 + l2, [x.get_label() for x in l1 + l2], fontsize=7, loc="upper left")
    a2.set_title("Viterbi path over the trajectory")
    ax[3].plot(r["lengths"], r["length_scores"], "o-", label="log P(O | λ) of O repeated 1, 2, 3×")
    ax[3].axhline(r.get("threshold", THRESHOLD), color="k", ls="--", lw=0.8,
                  label=f"Th_familiar = {r.get('threshold', THRESHOLD):g}")
    ax[3].set_xlabel("T (frames)")
    ax[3].set_ylabel("log P(O | λ)")
    ax[3].xaxis.set_major_locator(MaxNLocator(integer=True))
    ax[3].legend(fontsize=7)
    ax[3].set_title("log P falls with length")
    return fig


def plot_logp_strip(scores: dict, decisions: dict, threshold: float, ax=None):
    """Notebook 05: every joint's best log P (what Th is compared with), one strip per motion.

    ``scores`` and ``decisions`` are ``decisions_at()["scores"]`` and ``["decisions"]``; orange
    points were learned (below Th), blue ones modified.  Joints with nothing learned before
    (the first motion) have no score and are not drawn.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 3.8))
    rng = np.random.default_rng(0)
    motions = list(scores)
    lo = threshold
    for k, m in enumerate(motions):
        s = np.asarray(scores[m], float)
        learned = np.array([d.learned for d in decisions[m]])
        ok = np.isfinite(s)
        x = k + rng.uniform(-0.18, 0.18, len(s))
        ax.scatter(x[ok & learned], s[ok & learned], s=18, color="tab:orange",
                   label="learned (log P < Th)" if k == 1 else None)
        ax.scatter(x[ok & ~learned], s[ok & ~learned], s=18, color="tab:blue",
                   label="modified (log P ≥ Th)" if k == 1 else None)
        if ok.any():
            lo = min(lo, float(np.min(s[ok])))
    ax.axhline(threshold, color="k", ls="--", lw=1, label=f"Th_familiar = {threshold:g}")
    ax.set_xticks(range(len(motions)))
    ax.set_xticklabels(motions)
    ax.set_xlabel("instructed motion (in learning order)")
    ax.set_ylabel("best log P(O | λ) of a joint")
    ax.set_ylim(lo - 0.04 * (5 - lo), 5)  # every point in view, the lowest too
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title("one point per joint: below the line it is learned")
    return ax


def plot_table3(rows, axes=None):
    """Table III as a picture: learning cost against summed error of the 24 orders, the paper's and
    imitlab's side by side, each on its own error axis (the paper's errors are ten times imitlab's: one
    axis would flatten imitlab's).  The least-cost orders are ringed, labelled with their pattern."""
    from ..paper import TABLE3

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharex=True, layout="constrained")
    pattern = {o: k for k, (o, _, _) in TABLE3.items()}
    sets = (("the paper (Table III)", "tab:gray", "s", {o: (c, e) for o, c, e in TABLE3.values()}),
            ("imitlab", "tab:red", "o", {r["order"]: (r["cost"], r["error"]) for r in rows}))
    for ax, (title, colour, marker, pts) in zip(axes, sets, strict=True):
        cost, err = (np.array(v, float) for v in zip(*pts.values(), strict=True))
        ax.scatter(cost, err, marker=marker, color=colour, s=22)
        best = cost == cost.min()
        ax.scatter(cost[best], err[best], s=110, facecolors="none", edgecolors="black", lw=1.0,
                   label=f"least cost ({int(cost.min())})")
        labels = {}  # orders at one point share one label
        for o, c, e in zip(pts, cost, err, strict=True):
            if c == cost.min() and o in pattern:
                labels.setdefault((c, e), []).append(pattern[o])
        for (c, e), ks in labels.items():
            ax.annotate(", ".join(map(str, sorted(ks))), (c, e), textcoords="offset points", xytext=(8, 3), fontsize=7)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("learning cost (joints learned)")
        ax.set_ylabel("summed motion error (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].figure.suptitle("the 24 orders of A, B, D, G (numbers: Table III's patterns)", fontsize=10)
    return axes


def plot_threshold_curves(curves: dict, threshold: float | None = None, ax=None):
    """The threshold curves of :func:`imitlab.experiments.threshold_curve`, one colour per preset: the
    share of natural variants (solid: should be familiar) and of random motions (dashed: should not)
    whose score reaches Th, over Th; a vertical line at ``threshold``."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 3.6))
    for k, (name, rows) in enumerate(curves.items()):
        x = [r["threshold"] for r in rows]
        colour = f"C{k}"
        ax.plot(x, [100 * r["variants"] for r in rows], "-o", color=colour, ms=3, label=f"{name}: natural variants")
        ax.plot(x, [100 * r["random"] for r in rows], "--s", color=colour, ms=3, label=f"{name}: random motions")
    if threshold is not None:
        ax.axvline(threshold, color="k", lw=1)
    ax.set_xlabel("Th_familiar (score of the best learned motion)")
    ax.set_ylabel("driving joints familiar (%)")
    ax.set_ylim(-2, 102)
    ax.legend(fontsize=8, loc="center left")
    ax.grid(alpha=0.3)
    return ax
