"""Interactive panels of the teaching notebooks.

Each panel is a thin ipywidgets layout over plain methods that compute and return their
results (``update(...)``), so the callbacks are unit-tested without a browser.  A combination
that makes no sense shows a message in the panel's status line, never a traceback.
"""

from __future__ import annotations

import time

import ipywidgets as W
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML, display

from ..elements import element_angles, quantise, quantised_angles
from ..errors import ConfigError
from ..joints import JOINT_LIMITS_DEG, JOINT_NAMES
from ..memo import Memo, using
from ..paper import MOTIONS
from .widgets import draw_into, guarded, show_error, show_ok


def _slider(cls, description, value, lo, hi, step, **kw):
    return cls(value=value, min=lo, max=hi, step=step, description=description, continuous_update=False,
               style={"description_width": "110px"}, layout=W.Layout(width="380px"), **kw)


class _Panel:
    """Common machinery: a status line, an output area, and guarded callbacks."""

    def __init__(self):
        self.status = W.HTML()
        self.out = W.Output()
        self.last = None

    def _wire(self, controls):
        cb = guarded(self.status)(self._refresh)
        for c in controls:
            c.observe(lambda _change: cb(), names="value")
        self._callback = cb

    def _refresh(self):
        res = self.update(**self.values())
        self.last = res
        self.show(res)
        draw_into(self.out, self.draw, res)
        return res

    def show(self, res):
        """Put the non-figure parts of a result (tables, timing lines) into their widgets; the
        figure is :meth:`draw`'s."""

    def refresh(self):
        """Recompute and redraw with the current widget values (guarded)."""
        return self._callback()


# -- 02: motions -------------------------------------------------------------------------------
class MotionBrowser(_Panel):
    """Browse motions: a dropdown, joint plots, and meshcat playback with a time slider and play."""

    def __init__(self, motions: dict, viewer=None):
        super().__init__()
        if not motions:
            raise ConfigError("MotionBrowser needs at least one motion")
        self.motions = motions
        self.viewer = viewer
        self.choice = W.Dropdown(options=list(motions), description="motion")
        first = motions[self.choice.value]
        self.time = W.FloatSlider(value=0.0, min=0.0, max=first.duration, step=0.02, description="time (s)",
                                  continuous_update=True, layout=W.Layout(width="500px"))
        self.play = W.Play(value=0, min=0, max=int(first.duration * 25), interval=40, description="play",
                           repeat=True)
        self.play.observe(lambda ch: setattr(self.time, "value", min(ch["new"] / 25, self.time.max)), names="value")
        pose_cb = guarded(self.status)(lambda: self.pose_at(self.choice.value, self.time.value))
        self.time.observe(lambda _ch: pose_cb(), names="value")

        def on_choice(_ch):
            m = self.motions[self.choice.value]
            self.time.max = m.duration
            self.time.value = 0.0
            self.play.max = int(m.duration * 25)
            self._callback()

        self.choice.observe(on_choice, names="value")
        self._callback = guarded(self.status)(self._refresh)
        self.widget = W.VBox([self.choice, W.HBox([self.play, self.time]), self.status, self.out])

    def values(self):
        return {"name": self.choice.value}

    def update(self, name):
        if name not in self.motions:
            raise KeyError(f"no motion {name!r}")
        from ..experiments import DRIVING_MIN_DEG

        m = self.motions[name]
        moving = [j for j in m.joint_names if np.ptp(m.column(j)) >= DRIVING_MIN_DEG]
        show_ok(self.status, f"{name}: {m.duration:.2f} s, {len(m)} frames at {m.rate_hz:g} Hz; "
                             f"{len(moving)} joints move ≥ {DRIVING_MIN_DEG:g}° (driving joints)")
        return {"motion": m, "moving": moving}

    def draw(self, res):
        from .plots import plot_joints
        m = res["motion"]
        plot_joints(m, res["moving"] or m.joint_names[:3])
        plt.title(m.name)

    def pose_at(self, name, t):
        """The pose (joint → degrees) of a motion at time t, sent to the viewer."""
        m = self.motions[name]
        if not (m.t[0] - 1e-9 <= t <= m.t[-1] + 1e-9):
            raise ConfigError(f"t = {t:.2f} s is outside {name}'s {m.t[0]:.2f}…{m.t[-1]:.2f} s")
        pose = {j: float(np.interp(t, m.t, m.column(j))) for j in m.joint_names}
        if self.viewer is not None:
            self.viewer.set_pose(pose)
        return pose


# -- 03: motion elements ------------------------------------------------------------------------
def quantisation_summary(q, lo, hi, n_levels):
    """Eq. 1, 7, 11 for one joint: element angles, symbols, quantised angles and the error."""
    levels = element_angles(lo, hi, n_levels)
    sym = quantise(q, lo, hi, n_levels)
    qa = quantised_angles(q, lo, hi, n_levels)
    return {"levels": levels, "symbols": sym, "quantised": qa, "error_deg": float(np.mean(np.abs(q - qa))),
            "max_error_deg": float(np.max(np.abs(q - qa))), "step_deg": float(levels[1] - levels[0])}


class ElementsPanel(_Panel):
    """An N_q slider: the continuous and the quantised trajectory, and the quantisation error."""

    def __init__(self, motion, joint="l_shoulder_pitch"):
        super().__init__()
        self.motion = motion
        self.joint = W.Dropdown(options=list(motion.joint_names), value=joint, description="joint")
        self.levels = _slider(W.IntSlider, "N_q", 10, 2, 50, 1)
        self._wire([self.joint, self.levels])
        self.widget = W.VBox([W.HBox([self.joint, self.levels]), self.status, self.out])

    def values(self):
        return {"joint": self.joint.value, "n_levels": self.levels.value}

    def update(self, joint, n_levels):
        lo, hi = JOINT_LIMITS_DEG[joint]
        res = quantisation_summary(self.motion.column(joint), lo, hi, n_levels)
        show_ok(self.status, f"N_q = {n_levels}: step {res['step_deg']:.1f}°, mean error {res['error_deg']:.2f}°, "
                             f"max {res['max_error_deg']:.2f}°")
        return {**res, "joint": joint, "n_levels": n_levels}

    def draw(self, res):
        fig, ax = plt.subplots(figsize=(9, 3.2))
        ax.plot(self.motion.t, self.motion.column(res["joint"]), label="joint angle")
        ax.step(self.motion.t, res["quantised"], where="mid", label=f"nearest element (N_q={res['n_levels']})")
        for lv in res["levels"]:
            ax.axhline(lv, color="0.85", lw=0.6, zorder=0)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{res['joint']} angle (deg)")
        ax.legend(fontsize=8)


# -- 04: motion symbols ------------------------------------------------------------------------
class SymbolPanel(_Panel):
    """N and N_q sliders: Baum-Welch, A and B as heatmaps, the Viterbi path, log P against length."""

    def __init__(self, motion, joint="l_shoulder_pitch", config=None):
        from ..config import ImitatorConfig
        super().__init__()
        self.motion, self.config = motion, ImitatorConfig.make(config)
        self.joint = W.Dropdown(options=list(motion.joint_names), value=joint, description="joint")
        self.states = _slider(W.IntSlider, "N (states)", self.config.n_states, 2, 60, 1)
        self.levels = _slider(W.IntSlider, "N_q", self.config.n_levels, 2, 30, 1)
        self._wire([self.joint, self.states, self.levels])
        self.widget = W.VBox([self.joint, W.HBox([self.states, self.levels]), self.status, self.out])

    def values(self):
        return {"joint": self.joint.value, "n_states": self.states.value, "n_levels": self.levels.value}

    def update(self, joint, n_states, n_levels):
        from ..elements import MotionElements
        from ..imitator import fit_symbol, observe
        cfg = self.config.replace(n_states=n_states, n_levels=n_levels)
        m = self.motion.select([joint])
        lo, hi = JOINT_LIMITS_DEG[joint]
        elements = MotionElements(n_levels, cfg.limits_dict)
        pos, O = observe(m, cfg, elements)  # what the Imitator observes
        O, pos = O[:, 0], pos[:, 0]
        t_obs = m.t[0] + np.arange(len(O)) / cfg.obs_rate_hz
        sym = fit_symbol(O, pos, joint, cfg, elements)  # the Imitator's emission model
        lp, states = sym.decode(O, complete_pass=cfg.complete_pass)
        E = sym.expected_elements(states, element_angles(lo, hi, n_levels))
        # log P against length: the motion repeated 1, 2, 3 times scored under a model of each
        lengths, scores = [], []
        for k in (1, 2, 3):
            Ok = np.tile(O, k)
            sk = fit_symbol(Ok, np.tile(pos, k), joint, cfg, elements)
            lengths.append(len(Ok))
            scores.append(sk.score(Ok, complete_pass=cfg.complete_pass))
        show_ok(self.status, f"log P(O | λ) = {lp:.1f} over T = {len(O)} frames ({lp / len(O):.2f} per frame); "
                             f"Baum-Welch: {sym.n_iter_} iterations")
        return {"symbol": sym, "O": O, "t": t_obs, "log_p": lp, "states": states, "E": E,
                "lengths": lengths, "length_scores": scores, "threshold": cfg.threshold}

    def draw(self, r):
        from .plots import plot_symbol_panel
        plot_symbol_panel(r)


# -- 05: recognition ----------------------------------------------------------------------------
def grid_html(decisions: dict, joints=JOINT_NAMES, errors: dict | None = None, scores: dict | None = None) -> str:
    """Table II as a coloured HTML grid: learned cells orange, modified cells blue.

    ``decisions``: motion → one :class:`~imitlab.imitator.Decision` per joint (``table2()["decisions"]``
    or ``decisions_at()["decisions"]``); ``errors`` and ``scores``: motion → one number per joint."""
    motions = list(decisions)

    long = any("_" in str(m) for m in motions)

    def brk(name):  # long names (a person's "JumpJack_13_29") may wrap at "_" and "→": the grid fits the page
        return str(name).replace("_", "_<wbr>").replace("→", "→<wbr>") if long else str(name)

    head = "".join(f"<th>{brk(m)}</th>" for m in motions)
    rows = []
    for k, j in enumerate(joints):
        cells = []
        for m in motions:
            d = decisions[m][k]
            colour = "#f6c28b" if d.learned else "#a9cce3"
            extra = ""
            if errors is not None:
                e = errors[m][k]
                extra = f"<br><small>{e:.1f}°</small>" if np.isfinite(e) else ""
            if scores is not None and scores.get(m) is not None and np.isfinite(scores[m][k]):
                extra += f"<br><small>{scores[m][k]:.0f}</small>"
            cells.append(f'<td style="background:{colour};text-align:center;padding:1px 5px">'
                         f"{brk(d.target) if d.learned else brk(d.source) + brk('→') + brk(d.target)}{extra}</td>")
        rows.append(f"<tr><th style='text-align:left'>{k + 1} {j}</th>{''.join(cells)}</tr>")
    cost = {m: sum(d.learned for d in decisions[m]) for m in motions}
    rows.append("<tr><th>learning cost</th>" + "".join(f"<th>{cost[m]}</th>" for m in motions) + "</tr>")
    return (f"<div style='max-width:100%;overflow-x:auto'><table style='border-collapse:collapse;font-size:11px'>"
            f"<tr><th></th>{head}</tr>" + "".join(rows) + "</table></div>")


class RecognitionPanel(_Panel):
    """A Th slider over precomputed log-likelihoods: familiar and unfamiliar, decisions live.

    With ``strip=True`` the panel also draws every joint's best log P against Th
    (:func:`~imitlab.viz.plots.plot_logp_strip`) from the same decisions: one ``decisions_at`` per move.
    """

    def __init__(self, pieces, order=MOTIONS, *, strip: bool = False):
        super().__init__()
        self.pieces, self.order, self.strip = pieces, order, strip
        lowest = max(-400.0, float(np.ceil(pieces.min_threshold / 5.0) * 5.0))  # on the 5-step grid: -100 reads -100
        self.threshold = W.FloatSlider(value=pieces.threshold, min=lowest, max=0.0, step=5.0, description="Th_familiar",
                                       continuous_update=True, layout=W.Layout(width="500px"))
        self.html = W.HTML()
        self._wire([self.threshold])
        self.widget = W.VBox([self.threshold, self.status, self.html] + ([self.out] if strip else []))

    def values(self):
        return {"threshold": self.threshold.value}

    def show(self, res):
        self.html.value = res["html"]

    def draw(self, res):
        if self.strip:
            from .plots import plot_logp_strip
            plot_logp_strip(res["scores"], res["decisions"], res["threshold"])

    def update(self, threshold):
        from ..experiments import decisions_at
        if not np.isfinite(threshold):
            raise ConfigError("Th must be a finite number")
        if threshold < self.pieces_min:
            raise ConfigError(f"Th = {threshold:g} is below {self.pieces_min:g}, the lowest threshold the "
                             "precomputed modifications cover")
        d = decisions_at(self.pieces, self.order, threshold)
        show_ok(self.status, f"Th = {threshold:g}: total learning cost {d['total_cost']} "
                             f"({', '.join(f'{m} {c}' for m, c in d['learning_cost'].items())})")
        return {**d, "threshold": threshold,
                "html": grid_html(d["decisions"], errors=d["errors_deg"], scores=d["scores"])}

    @property
    def pieces_min(self):
        return self.pieces.min_threshold



class ThresholdCurvePanel(_Panel):
    """A Th slider over the threshold curves of :func:`imitlab.experiments.threshold_curve`: for each
    preset, the share of natural variants' driving joints (should be familiar) and of random motions'
    (should not) whose score reaches Th, and where the slider's Th falls on them.

    ``curves`` maps a preset's name to its ``threshold_curve`` rows (one per Th, increasing)."""

    def __init__(self, curves: dict, threshold: float = -100.0):
        super().__init__()
        self.curves = {k: sorted(v, key=lambda r: r["threshold"]) for k, v in curves.items()}
        ths = [r["threshold"] for v in self.curves.values() for r in v]
        self.threshold = W.FloatSlider(value=threshold, min=min(ths), max=max(ths), step=5.0, description="Th_familiar",
                                       continuous_update=True, layout=W.Layout(width="500px"))
        self.html = W.HTML()
        self._wire([self.threshold])
        self.widget = W.VBox([self.threshold, self.status, self.html, self.out])

    def values(self):
        return {"threshold": self.threshold.value}

    def show(self, res):
        self.html.value = res["html"]

    def draw(self, res):
        from .plots import plot_threshold_curves
        plot_threshold_curves(self.curves, res["threshold"])

    def update(self, threshold):
        if not np.isfinite(threshold):
            raise ConfigError("Th must be a finite number")
        at = {}
        for name, rows in self.curves.items():
            x = [r["threshold"] for r in rows]
            at[name] = {k: float(np.interp(threshold, x, [r[k] for r in rows])) for k in ("variants", "random")}
        cells = "".join(f"<tr><td>{n}</td><td>{v['variants']:.1%}</td><td>{v['random']:.1%}</td></tr>"
                        for n, v in at.items())
        show_ok(self.status, f"Th = {threshold:g}")
        return {"threshold": threshold, "at": at,
                "html": "<table><tr><th></th><th>natural variants familiar</th><th>random motions familiar</th></tr>"
                        f"{cells}</table>"}


# -- 09: live N, N_q and Th ---------------------------------------------------------------------
class LiveParametersPanel(_Panel):
    """N, N_q and Th sliders over Table II, Table III and all 5040 orders, recomputed live.

    Moving N or N_q recomputes the pieces (:func:`imitlab.experiments.recompute`: every λ_X by one
    batched Baum-Welch, every score and modification), unless that (N, N_q) was seen before: the
    pieces are cached per (N, N_q).  Moving Th only re-decides from the pieces.  A timing line says
    how long each part took, so the learner sees that it is live.
    """

    #: (min, max, step) of the sliders (benchmarks/bench_experiments.py times every combination).
    N_RANGE = (10, 30, 5)
    NQ_RANGE = (6, 14, 2)
    TH_RANGE = (-300.0, 0.0, 5.0)

    def __init__(self, motions, config=None):
        from ..config import ImitatorConfig
        super().__init__()
        self.motions, self.config = motions, ImitatorConfig.make(config)
        self.cache = Memo(maxsize=64)  # the pieces of each (N, N_q) seen, and the order tables
        self.states = _slider(W.IntSlider, "N (states)", self.config.n_states, *self.N_RANGE)
        self.levels = _slider(W.IntSlider, "N_q (elements)", self.config.n_levels, *self.NQ_RANGE)
        self.threshold = _slider(W.FloatSlider, "Th_familiar", self.config.threshold, *self.TH_RANGE)
        self.states.add_class("imitlab-live-states")
        self.levels.add_class("imitlab-live-levels")
        self.timing = W.HTML()
        self.timing.add_class("imitlab-live-timing")
        self.grid = W.HTML()
        self.grid.add_class("imitlab-live-grid")
        self.table3 = W.HTML()
        self._wire([self.states, self.levels, self.threshold])
        self.widget = W.VBox([W.HBox([self.states, self.levels, self.threshold]), self.status, self.timing,
                              W.HBox([self.grid, self.table3]), self.out])

    def values(self):
        return {"n_states": self.states.value, "n_levels": self.levels.value, "threshold": self.threshold.value}

    def update(self, n_states, n_levels, threshold):
        from ..experiments import recompute
        from ..imitator import n_observed
        from ..paper import TABLE2_COST
        if not np.isfinite(threshold):
            raise ConfigError("Th must be a finite number")
        cfg = self.config.replace(n_states=int(n_states), n_levels=int(n_levels))
        shortest = min(n_observed(m, cfg) for m in self.motions.values())
        if n_states > shortest:
            raise ConfigError(f"N = {n_states} states is more than the {shortest} frames of the shortest motion "
                             f"at {cfg.obs_rate_hz:g} Hz")
        with using(self.cache):
            r = dict(recompute(self.motions, cfg, threshold=threshold, min_threshold=self.TH_RANGE[0],
                               cache=self.cache))  # the report, with what the panel shows of it
        t2, t3, orders, sec = r["table2"], r["table3"], r["orders"], r["seconds"]
        r["html"] = grid_html(t2["decisions"], errors=t2["errors_deg"])
        rows = "".join(f"<tr><td>{row['pattern']}</td><td>{row['order']}</td><td>{row['cost']}</td>"
                       f"<td>{row['error']:.1f}</td></tr>" for row in t3["rows"])
        r["table3_html"] = ("<table style='font-size:11px'><tr><th>pattern</th><th>order</th><th>cost</th>"
                            f"<th>error</th></tr>{rows}</table>")
        pieces = "cached" if r["cached"] else f"{1000 * sec['pieces']:.0f} ms"
        r["timing"] = (f"N = {n_states}, N_q = {n_levels}, Th = {threshold:g}: pieces {pieces}, Table II "
                       f"{1000 * sec['table2']:.0f} ms, Table III {1000 * sec['table3']:.0f} ms, "
                       f"{len(orders['orders'])} orders {1000 * sec['orders']:.0f} ms; "
                       f"total {1000 * sec['total']:.0f} ms")
        show_ok(self.status, f"Table II's learning cost {t2['total_cost']} (paper {sum(TABLE2_COST.values())}); "
                             f"least cost over all orders {min(o['cost'] for o in orders['orders'])}, Pareto front of "
                             f"{len(orders['pareto'])} orders")
        return r

    def show(self, res):
        self.grid.value, self.table3.value, self.timing.value = res["html"], res["table3_html"], res["timing"]

    def draw(self, r):
        from .plots import plot_orders
        ax = plot_orders(r["orders"]["orders"], r["orders"]["pareto"])
        ax.set_title(f"all {len(r['orders']['orders'])} orders of A–G")


# -- 06: DMP ------------------------------------------------------------------------------------
class DMPPanel(_Panel):
    """Kernel count, r0, τ and y_m sliders: the rollout, its phase portrait, and meshcat."""

    def __init__(self, motion, joint="l_shoulder_pitch", viewer=None):
        super().__init__()
        self.motion, self.viewer = motion, viewer
        self.joint = W.Dropdown(options=list(motion.joint_names), value=joint, description="joint")
        from ..dmp import DEFAULT_N_KERNELS
        self.kernels = _slider(W.IntSlider, "kernels N", DEFAULT_N_KERNELS, 2, 2 * DEFAULT_N_KERNELS, 1)
        self.r0 = _slider(W.FloatSlider, "r0 (amplitude)", 1.0, 0.0, 2.0, 0.05)
        self.tau = _slider(W.FloatSlider, "τ scale", 1.0, 0.25, 3.0, 0.05)
        self.offset = _slider(W.FloatSlider, "y_m shift (deg)", 0.0, -90.0, 90.0, 1.0)
        for s in (self.r0, self.tau, self.offset):
            s.continuous_update = True
        self._wire([self.joint, self.kernels, self.r0, self.tau, self.offset])
        self.widget = W.VBox([self.joint, W.HBox([self.kernels, self.r0]), W.HBox([self.tau, self.offset]),
                              self.status, self.out])

    def values(self):
        return {"joint": self.joint.value, "n_kernels": self.kernels.value, "r0": self.r0.value,
                "tau_scale": self.tau.value, "y_m_shift": self.offset.value}

    def update(self, joint, n_kernels, r0, tau_scale, y_m_shift):
        from ..dmp import fit_primitives, rollout
        from ..motion import Motion
        if tau_scale <= 0:
            raise ConfigError("τ must be positive")
        m = self.motion
        dt = 1.0 / m.rate_hz
        y = m.column(joint)
        xi = fit_primitives(y[:, None], dt, n_kernels)[0]
        fit = rollout([xi], len(y), dt)[:, 0]
        n = int(round(len(y) * tau_scale))
        out = rollout([xi], n, dt, tau_scale=tau_scale, r0=r0, y_m_shift=y_m_shift)[:, 0]
        lo, hi = JOINT_LIMITS_DEG[joint]
        clipped = bool(out.min() < lo or out.max() > hi)
        err = float(np.mean(np.abs(fit - y)))
        msg = (f"N = {n_kernels}: reproduction error {err:.3f}°; rollout {n * dt:.2f} s, amplitude ×{r0:g}, "
               f"offset {y_m_shift:+g}°")
        if clipped:
            msg += f" — beyond the joint's range [{lo:.0f}, {hi:.0f}]°, clipped for the robot"
        show_ok(self.status, msg)
        t_out = np.arange(n) * dt
        if self.viewer is not None and n >= 2:
            q = np.zeros((n, len(JOINT_NAMES)))
            q[:, JOINT_NAMES.index(joint)] = np.clip(out, lo, hi)
            self.viewer.animate(Motion("dmp", t_out, q))
        return {"t": m.t, "y": y, "fit": fit, "t_out": t_out, "out": out, "error_deg": err, "xi": xi,
                "clipped": clipped}

    def draw(self, r):
        fig, ax = plt.subplots(1, 2, figsize=(12, 3.4), gridspec_kw={"width_ratios": [2, 1]})
        ax[0].plot(r["t"], r["y"], label="instructed")
        ax[0].plot(r["t"], r["fit"], "--", label="DMP (learned ξ)")
        ax[0].plot(r["t_out"], r["out"], label="DMP (r0, τ, y_m changed)")
        ax[0].legend(fontsize=8)
        ax[0].set_xlabel("time (s)")
        ax[0].set_ylabel("joint angle y (deg)")
        dy = np.gradient(r["out"], r["t_out"][1] - r["t_out"][0]) if len(r["out"]) > 1 else r["out"] * 0
        ax[1].plot(r["out"], dy)
        ax[1].set_xlabel("y (deg)")
        ax[1].set_ylabel("dy/dt (deg/s)")
        ax[1].set_title("phase portrait")
        fig.tight_layout()


# -- 08: experiment -----------------------------------------------------------------------------
class ExperimentPanel(_Panel):
    """Table II as a coloured grid and Fig. 7 as bars; N, N_q, Th sliders recompute."""

    def __init__(self, motions, order=MOTIONS, config=None):
        from ..config import ImitatorConfig
        super().__init__()
        self.motions, self.order, self.config = motions, order, ImitatorConfig.make(config)
        self.states = _slider(W.IntSlider, "N (states)", self.config.n_states, 2, 40, 1)
        self.levels = _slider(W.IntSlider, "N_q", self.config.n_levels, 2, 30, 1)
        self.threshold = _slider(W.FloatSlider, "Th_familiar", self.config.threshold, -400.0, 0.0, 5.0)
        self.html = W.HTML()
        self._wire([self.states, self.levels, self.threshold])
        self.widget = W.VBox([W.HBox([self.states, self.levels, self.threshold]), self.status, self.html, self.out])

    def values(self):
        return {"n_states": self.states.value, "n_levels": self.levels.value, "threshold": self.threshold.value}

    def update(self, n_states, n_levels, threshold):
        from ..config import ImitatorConfig
        from ..experiments import table2
        from ..imitator import n_observed
        from ..paper import TABLE2_COST
        cfg = ImitatorConfig.make(self.config, n_states=n_states, n_levels=n_levels, threshold=threshold)
        shortest = min(n_observed(m, cfg) for m in self.motions.values())
        if n_states > shortest:
            raise ConfigError(f"N = {n_states} states is more than the {shortest} frames of the shortest motion "
                             f"at {cfg.obs_rate_hz:g} Hz")
        t0 = time.perf_counter()
        t = dict(table2(self.motions, self.order, cfg))  # the report, with the grid the panel shows
        errs = {m: [t["errors_deg"][m][j] for j in JOINT_NAMES] for m in t["table"]}
        t["html"] = grid_html(t["decisions"], errors=errs)
        show_ok(self.status, f"N = {n_states}, N_q = {n_levels}, Th = {threshold:g}: total cost {t['total_cost']} "
                             f"(paper {sum(TABLE2_COST.values())}); {time.perf_counter() - t0:.1f} s")
        return t

    def show(self, res):
        self.html.value = res["html"]

    def draw(self, t):
        from .plots import plot_fig7
        plot_fig7(t["fig7"])


# -- 07: modifying ------------------------------------------------------------------------------
class ModifyPanel(_Panel):
    """Notebook 07: dropdowns for the source (learned) motion, the target motion and the joint.

    Each choice forces the modification source → target of that joint (eq. 10–14, through
    ``experiments.fig6``) and plots the instructed, the modified and the learned source trajectory
    with E_A and D_recog; the status line gives log P, whether the system's decision rule
    (:func:`imitlab.imitator.judge`) calls it familiar, and the motion error (eq. 16).  Errors show in
    the status line.

    Parameters
    ----------
    motions : dict of str to Motion
    source, target, joint : str
        The first choice.
    config : ImitatorConfig or dict, optional
        The imitation system's configuration (its Th decides "familiar"); keywords override fields.
    """

    def __init__(self, motions, source="B", target="D", joint="l_shoulder_pitch", config=None, **params):
        from ..config import ImitatorConfig
        super().__init__()
        self.motions, self.config = motions, ImitatorConfig.make(config, **params)
        names = list(motions)
        self.source = W.Dropdown(options=names, value=source, description="learned")
        self.target = W.Dropdown(options=names, value=target, description="instructed")
        self.joint = W.Dropdown(options=list(JOINT_NAMES), value=joint, description="joint")
        self._wire([self.source, self.target, self.joint])
        self.widget = W.VBox([W.HBox([self.source, self.target, self.joint]), self.status, self.out])

    @property
    def threshold(self) -> float:
        return self.config.threshold

    def values(self) -> dict:
        return {"source": self.source.value, "target": self.target.value, "joint": self.joint.value}

    def update(self, source: str, target: str, joint: str) -> dict:
        """The forced modification source → target of ``joint``; also sets the status line."""
        from ..experiments import fig6
        from ..imitator import familiarity, judge

        if source == target:
            raise ConfigError(f"pick two different motions (both are {source})")
        if joint not in self.motions[target].joint_names:
            raise KeyError(f"{target} has no joint {joint!r}")
        cfg = self.config
        f = fig6(source, target, joint, self.motions, config=cfg)
        familiar = bool(judge([familiarity(f["log_p"], len(f["E"]), cfg)], cfg)[2])
        show_ok(self.status, f"{source}→{target}, {joint}: log P(O_{target} | λ_{source}) = {f['log_p']:.1f} "
                             f"({'familiar' if familiar else 'unfamiliar'} at Th = {cfg.threshold:g}); "
                             f"τ = {f['tau_scale']:.2f}; motion error {f['error_deg']:.2f}°")
        return {**f, "familiar": familiar, "source": source, "target": target, "joint": joint}

    @staticmethod
    def draw(f):
        fig, ax = plt.subplots(figsize=(11, 3.8))
        ax.plot(f["t"], f["instructed"], lw=2, label=f"instructed {f['target']}")
        ax.plot(f["t"], f["imitative"], "--", lw=2, label=f"modified from {f['source']} (eq. 12–14)")
        ax.plot(f["source_t"], f["source_trajectory"], color="0.6", label=f"learned {f['source']} (ξ_recog)")
        ax.step(f["t_obs"], f["E"], where="mid", alpha=0.8, label="E_A (eq. 10)")
        ax.step(f["t_obs"], f["D"], where="mid", alpha=0.8, label="D_recog (eq. 11)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{f['joint']} angle (deg)")
        ax.legend(fontsize=7, ncol=3)
        ax.set_title(f"{f['source']}→{f['target']}, {f['joint']}: error {f['error_deg']:.2f}°")
        fig.tight_layout()
        return fig


class VariantPanel(_Panel):
    """Notebook 07: "make B faster: is it still familiar, and how close is the robot?"

    The imitation system learns ``order`` (A–G, Table II) once; each move of the tempo or amplitude
    slider imitates that variant of the chosen motion (:func:`imitlab.experiments.variant_motion`)
    on a copy of the knowledge, and draws the variant and what the robot performs for the chosen
    joint.  The status line says whether the joint is familiar, which learned motion it was modified
    from and its error (eq. 16), and how many of the motion's driving joints are familiar.

    Parameters
    ----------
    motions : dict of str to Motion
    motion, joint : str
        The first choice.
    config : ImitatorConfig or dict, optional
        Keywords override fields.
    """

    def __init__(self, motions, motion="B", joint="l_shoulder_roll", order=MOTIONS, config=None, **params):
        from ..imitator import Imitator
        super().__init__()
        self.motions = motions
        self.imitator = Imitator(config, **params)
        for m in order:
            self.imitator.imitate(motions[m], m)
        self.base = self.imitator.knowledge.copy()
        self.motion = W.Dropdown(options=list(order), value=motion, description="motion")
        self.joint = W.Dropdown(options=list(JOINT_NAMES), value=joint, description="joint")
        self.tempo = _slider(W.FloatSlider, "tempo ×", 1.25, 0.6, 1.6, 0.05)
        self.amplitude = _slider(W.FloatSlider, "amplitude ×", 1.0, 0.7, 1.3, 0.05)
        self._wire([self.motion, self.joint, self.tempo, self.amplitude])
        self.widget = W.VBox([W.HBox([self.motion, self.joint]), W.HBox([self.tempo, self.amplitude]),
                              self.status, self.out])

    def values(self) -> dict:
        return {"motion": self.motion.value, "joint": self.joint.value, "tempo": self.tempo.value,
                "amplitude": self.amplitude.value}

    def update(self, motion: str, joint: str, tempo: float, amplitude: float) -> dict:
        """Imitate the variant on a copy of the knowledge; also sets the status line."""
        from ..experiments import DRIVING_MIN_DEG, variant_motion

        m = self.motions[motion]
        if joint not in m.joint_names:
            raise KeyError(f"{motion} has no joint {joint!r}")
        v = variant_motion(m, tempo, amplitude)
        self.imitator.knowledge = self.base.copy()
        r = self.imitator.imitate(v, motion + "v")
        self.imitator.knowledge = self.base
        jr = r.joints[joint]
        driving = [j for j in m.joint_names if np.ptp(m.column(j)) >= DRIVING_MIN_DEG]
        familiar = [j for j in driving if not r.joints[j].learned]
        how = ("unfamiliar: learned" if jr.learned else
               f"familiar: modified from {jr.source}, error {jr.error_deg:.2f}°")
        show_ok(self.status, f"{motion} at tempo ×{tempo:g}, amplitude ×{amplitude:g} ({len(v) / v.rate_hz:.2f} s): "
                             f"{joint} {how} (score {jr.score:.0f}, Th {self.imitator.config.threshold:g}); "
                             f"{len(familiar)}/{len(driving)} driving joints familiar")
        k = m.joint_names.index(joint)
        return {"motion": motion, "joint": joint, "tempo": tempo, "amplitude": amplitude, "t": v.t,
                "instructed": v.q[:, k], "imitative": jr.trajectory, "familiar": not jr.learned,
                "source": jr.source, "error_deg": jr.error_deg, "score": jr.score,
                "driving": driving, "familiar_driving": familiar, "original_t": m.t - m.t[0],
                "original": m.q[:, k]}

    @staticmethod
    def draw(r):
        fig, ax = plt.subplots(figsize=(11, 3.6))
        ax.plot(r["original_t"], r["original"], color="0.7", label=f"{r['motion']} as learned")
        ax.plot(r["t"], r["instructed"], lw=2, label=f"variant (tempo ×{r['tempo']:g}, amplitude ×{r['amplitude']:g})")
        what = f"modified from {r['source']}" if r["familiar"] else "learned (unfamiliar)"
        ax.plot(r["t"], r["imitative"], "--", lw=2, label=f"robot: {what}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{r['joint']} angle (deg)")
        ax.legend(fontsize=8)
        ax.set_title(f"{r['motion']} {r['joint']}: error {r['error_deg']:.2f}°")
        fig.tight_layout()
        return fig


__all__ = ["MotionBrowser", "ModifyPanel", "VariantPanel", "ElementsPanel", "SymbolPanel", "RecognitionPanel",
           "ThresholdCurvePanel",
           "DMPPanel", "ExperimentPanel", "quantisation_summary", "grid_html", "show_error", "display", "HTML"]
