"""How far every float decision of the experiments lies from flipping, at the defaults.

``python -m benchmarks margins`` prints, for each place where imitlab decides on floats (the table in
docs/developer.md, "Exact float decisions"), the smallest distance of any decision of Table II, the
order search's pieces (every joint of every motion under every learned λ: what Table III and all
5040 orders decide from) and the reuse variants from the value where it would flip.  A change of
machine moves these values by about 1e-12 (log P) and 1e-13° (errors): a margin far above that
cannot flip.
"""

import itertools

import numpy as np

from imitlab import Imitator
from imitlab.config import ImitatorConfig
from imitlab.experiments import DEFAULT_VARIANTS, evaluate_orders, precompute, variant_motion
from imitlab.gymnastics import load_gymnastics
from imitlab.imitator import observe
from imitlab.paper import MOTIONS
from imitlab.ties import DEG_TIE, LOG_P_TIE


def _viterbi_margins(sym, o):
    """Along the best complete path of ``o`` under ``sym``: the smallest distance of |come − stay| from
    the tie boundary LOG_P_TIE, and how many back pointers are tied (they stay)."""
    pi, A, B = (np.log(np.maximum(x, 1e-300)) for x in (sym.startprob_, sym.transmat_, sym.emissionprob_))
    T, N = len(o), len(pi)
    delta = np.empty((T, N))
    delta[0] = pi + B[:, o[0]]
    for t in range(1, T):
        stay = delta[t - 1] + np.diag(A)
        come = np.full(N, -np.inf)
        come[1:] = delta[t - 1, :-1] + np.diag(A, 1)
        delta[t] = np.maximum(stay, come) + B[:, o[t]]
    s, margin, ties = N - 1, np.inf, 0
    for t in range(T - 1, 0, -1):
        stay = delta[t - 1, s] + A[s, s]
        come = delta[t - 1, s - 1] + A[s - 1, s] if s else -np.inf
        gap = abs(come - stay)
        if np.isfinite(gap):
            ties += int(gap <= LOG_P_TIE)
            margin = min(margin, abs(gap - LOG_P_TIE))
        s -= int(come > stay + LOG_P_TIE)
    return margin, ties


def _gaps(values, tol):
    """Over neighbouring sorted values: the smallest distance of a gap from the tie boundary ``tol``
    (where a change of machine would have to move a gap to flip the decision), and the count of gaps
    within ``tol`` (ties, broken by the stated rule)."""
    v = np.sort(np.asarray(values, dtype=float)[np.isfinite(values)])
    d = np.diff(v)
    return (float(np.abs(d - tol).min()) if len(d) else np.inf), int((d <= tol).sum())


def _recording(pieces_fn):
    """Run ``pieces_fn`` with the phase alignment's candidate errors and the modified primitives'
    Pos_recog^imit recorded (what the modifying part decides on)."""
    from imitlab import experiments, imitator

    seen = {"phase": [], "pos_recog": []}
    first_min, modify_many = imitator.first_min, experiments.modify_many

    def rec_first_min(x, tol, axis=-1):
        seen["phase"].append(np.array(x, dtype=float))
        return first_min(x, tol, axis=axis)

    def rec_modify_many(entries, states, n_obs, joints, *a, **kw):
        out = modify_many(entries, states, n_obs, joints, *a, **kw)
        seen["pos_recog"] += [(j, st["pos_recog"]) for j, (_, st) in zip(joints, out, strict=True) if "pos_recog" in st]
        return out

    imitator.first_min, experiments.modify_many = rec_first_min, rec_modify_many
    try:
        return pieces_fn(), seen
    finally:
        imitator.first_min, experiments.modify_many = first_min, modify_many


def main():
    cfg = ImitatorConfig()
    M = load_gymnastics()
    pieces, seen = _recording(lambda: precompute(M))
    S = pieces.scores  # (J, X, A): every joint of A under every λ_X
    th = cfg.threshold
    rows = []
    finite = S[np.isfinite(S)]
    rows.append(("Th_familiar (eq. 8): |log P − Th| over every joint × λ × motion",
                 f"{np.abs(finite - th).min():.4g}", "—"))
    # λ_recog: the best against the second best of every joint of every motion, over every set of
    # known motions (the order search's subsets): the gap between any two scores of a (joint, motion)
    gaps, ties = [], 0
    for j, a in itertools.product(range(S.shape[0]), range(S.shape[2])):
        g, t = _gaps(S[j, :, a], LOG_P_TIE)
        gaps.append(g)
        ties += t
    rows.append(("λ_recog (eq. 8): gap between two λ's scores of one joint", f"{min(gaps):.4g}", str(ties)))
    # the Viterbi path's back pointers, on the paths of every joint under every λ of its own motion's
    # knowledge (all of A–G learned)
    im = Imitator(cfg)
    for s in MOTIONS:
        im.imitate(M[s], s)
    margin, vties = np.inf, 0
    for s in MOTIONS:
        _, O = observe(M[s], cfg, im.elements)
        for j, joint in enumerate(M[s].joint_names):
            for e in im.knowledge.db_k[joint].values():
                m, t = _viterbi_margins(e.symbol, O[:, j])
                margin, vties = min(margin, m), vties + t
    rows.append(("Viterbi back pointer (stay or come) on the best paths", f"{margin:.4g}", str(vties)))
    err = pieces.modified_err[np.isfinite(pieces.modified_err)]
    rows.append(("verified reuse: |eq. 16 error − 4°| of every modified pair", f"{np.abs(err - 4.0).min():.4g}",
                 "—"))
    for names in ("ABDG", MOTIONS):
        orders = np.array(list(itertools.permutations([pieces.names.index(c) for c in names])))
        cost, error = evaluate_orders(pieces, orders)
        g, t = np.inf, 0
        for c in np.unique(cost):
            gc, tc = _gaps(error[cost == c], DEG_TIE)
            g, t = min(g, gc), t + tc
        rows.append((f"order ranking and Pareto front, {len(orders)} orders of {names}: gap of summed errors",
                     f"{g:.4g}", str(t)))
    gains = []
    for joint in im.knowledge.db_k:
        for e in im.knowledge.db_k[joint].values():
            h = np.asarray(e.symbol.history_)
            if len(h) > 1:
                gains.append(np.abs(np.diff(h) - e.symbol.tol).min())
    rows.append(("Baum-Welch convergence: |gain − tol| of every iteration of A–G's λ", f"{min(gains):.4g}", "—"))
    edges = []
    for s in MOTIONS:
        pos, _ = observe(M[s], cfg, im.elements)
        for j, joint in enumerate(M[s].joint_names):
            th_u = im.elements.angles(joint)
            mid = (th_u[1:] + th_u[:-1]) / 2
            edges.append(np.abs(pos[:, j][:, None] - mid[None, :]).min())
    rows.append(("eq. 7 quantisation of Pos_A: distance of an observed angle from an element edge (°)",
                 f"{min(edges):.4g}", "—"))
    elements = im.elements
    rec = [np.abs(p[:, None] - ((elements.angles(j)[1:] + elements.angles(j)[:-1]) / 2)[None, :]).min()
           for j, p in seen["pos_recog"]]
    rows.append(("eq. 7 quantisation of Pos_recog^imit (D_recog): distance from an element edge (°)",
                 f"{min(rec):.4g}", "—"))
    ph = [_gaps(row, DEG_TIE) for x in seen["phase"] for row in np.atleast_2d(x)]
    rows.append(("phase alignment: gap between two candidates' eq. 16 errors (°)", f"{min(p[0] for p in ph):.4g}",
                 str(sum(p[1] for p in ph))))
    # the reuse variants: Th and λ_recog of every joint
    base = im.knowledge.copy()
    vm, vg = np.inf, np.inf
    for tempo, amp in DEFAULT_VARIANTS:
        for s in MOTIONS:
            im.knowledge = base.copy()
            r = im.imitate(variant_motion(M[s], tempo, amp), s + "v")
            for jr in r.joints.values():
                ll = np.array(list(jr.log_likelihoods.values()))
                vm = min(vm, float(np.abs(ll.max() - th)))
                vg = min(vg, _gaps(ll, LOG_P_TIE)[0])
    rows.append(("reuse variants: |best log P − Th|", f"{vm:.4g}", "—"))
    rows.append(("reuse variants: gap between two λ's scores", f"{vg:.4g}", "—"))
    width = max(len(r[0]) for r in rows)
    print(f"{'decision'.ljust(width)}  smallest margin  ties (within tolerance)")
    for name, m, t in rows:
        print(f"{name.ljust(width)}  {m:>15}  {t}")


if __name__ == "__main__":
    main()
