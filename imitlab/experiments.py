"""The paper's experiments (§IV) and the steps beyond them.

* :func:`table2` — Table II and Fig. 7: imitate A…G in order; decisions, learning cost, and the
  motion error of every driving joint, modified and (for comparison) learned.
* :func:`table3` — Table III: the 24 orders of A, B, D, G with learning cost and summed error.
* :func:`all_orders` — every order of the seven motions (7! = 5040) from order-independent
  pieces computed once (:func:`precompute`), the Pareto front of cost against error, and what the
  best orders have in common.
* :func:`variants` — Table II under each option of the imitation system.
* :func:`reuse_variants` — after Table II, a faster, slower, larger or smaller performance of every
  motion (:func:`variant_motion`): familiar joints, their sources and the modified errors.
* :func:`sweep` — cost and error as functions of N, N_q or Th, in parallel over cores.
* :func:`physics_column` — each imitative motion performed by the simulated KHR-2HV.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from dataclasses import dataclass

import numpy as np

from .config import CLI_OPTIONS, LEGACY_READINGS, PAPER_PRESET, ImitatorConfig
from .dmp import rollout
from .errors import ConfigError
from .gymnastics import driving_joints, load_gymnastics
from .imitator import (
    Decision,
    Imitator,
    aligns,
    decide,
    familiarity,
    judge,
    modify_many,
    motion_error,
    motion_errors,
    observe,
    performed,
    prefill_references,
)
from .joints import JOINT_NAMES
from .memo import Memo, lookup, using
from .paper import MOTIONS, PAPER, paper_agreement, table2_grid
from .recognising import align_rate_angles, phase_maps, read_best
from .reports import (
    ExperimentReport,
    OrderEvaluation,
    OrdersReport,
    RecomputeReport,
    Table2Report,
    Table3Report,
)
from .ties import DEG_TIE, LOG_P_TIE, rank_stable, tied_with

__all__ = ["experiment", "table2", "table3", "precompute", "Pieces", "recompute", "at_threshold", "evaluate_orders",
           "decisions_at", "fig6", "all_orders", "pareto_front",
           "order_rules", "variants", "sweep", "physics_column", "run_order", "PAPER", "variant_motion",
           "reuse_variants", "DEFAULT_VARIANTS", "DRIVING_MIN_DEG"]



def _motions(motions):
    return load_gymnastics() if motions is None else motions


def run_order(order, motions=None, config=None, *, stand: bool = False, **params) -> list:
    """Imitate the motions in ``order`` from scratch; returns the ImitationResults.

    With ``stand`` (and ``config.verify``) every imitative motion is also performed in physics and made
    to stand (:func:`imitate_verified`); the physics reports are in each result's ``verification``."""
    motions = _motions(motions)
    im = Imitator(config, **params)
    im.prefit([motions[m] for m in dict.fromkeys(order)])  # every λ one order could learn, in one batch
    if stand and im.config.verify:
        return [imitate_verified(im, motions[m], m) for m in order]
    return im.imitate_many([motions[m] for m in order], list(order))  # one after another, batched


def imitate_verified(im: Imitator, motion, name: str):
    """Verified reuse (beyond the paper), the physics step.

    ``im.config.verify`` already learns every modified joint beyond the tolerance (eq. 16, in
    :func:`imitlab.imitator.decide`).  Then the imitative motion is performed in MuJoCo; while it falls,
    the knowledge is rolled back and the motion imitated again with one more of its modified joints
    learned, largest error first, until it stands or nothing is left to learn.  The result carries
    ``verification = {"stands", "rounds", "relearned" (joints learned for physics), "tilt_deg"}``.
    """
    from .sim import perform_many

    before = im.knowledge.copy()
    forced: list[str] = []
    rounds = 0
    while True:
        rounds += 1
        r = im.imitate(motion, name, learn=forced)
        sim = perform_many([(r.motion.t, r.motion.q)], joint_names=r.motion.joint_names,
                           record_hz=r.motion.rate_hz)[0]
        modified = sorted((j for j, jr in r.joints.items() if not jr.learned),
                          key=lambda j: (-r.joints[j].error_deg, j))
        if sim.upright or not modified:
            r.verification = {"stands": bool(sim.upright), "rounds": rounds, "relearned": list(forced),
                              "tilt_deg": float(sim.tilt_deg.max())}
            return r
        im.knowledge = before.copy()
        forced.append(modified[0])


def table2(motions=None, order=MOTIONS, config=None, *, stand: bool = False, **params) -> Table2Report:
    """Table II and Fig. 7 for one learning order: a :class:`~imitlab.reports.Table2Report`."""
    motions = _motions(motions)
    t0 = time.perf_counter()
    cfg = ImitatorConfig.make(config, **params)
    results = run_order(order, motions, cfg, stand=stand)
    out = {"order": order, "params": cfg.to_dict(), "joints": list(JOINT_NAMES)}
    out["decisions"] = {r.name: [r.decisions[j] for j in JOINT_NAMES] for r in results}
    out["table"] = {m: [d.notation for d in ds] for m, ds in out["decisions"].items()}
    out["learning_cost"] = {r.name: r.learning_cost for r in results}
    out["total_cost"] = sum(out["learning_cost"].values())
    out["errors_deg"] = {r.name: {j: round(r.errors_deg[j], 6) for j in JOINT_NAMES} for r in results}
    out["learned_errors_deg"] = {r.name: {j: round(r.learned_errors_deg[j], 6) for j in JOINT_NAMES}
                                 for r in results}
    out["driving"] = {m: driving_joints(m) for m in order if m in MOTIONS}
    fig7 = []
    for r in results:
        for j in out["driving"].get(r.name, []):
            fig7.append({"motion": r.name, "joint": j, "joint_number": JOINT_NAMES.index(j) + 1,
                         "modified": not r.joints[j].learned, "decision": r.decisions[j].notation,
                         "error_deg": r.errors_deg[j], "learned_error_deg": r.learned_errors_deg[j]})
    out["fig7"] = fig7
    out["summed_error"] = float(sum(sum(e.values()) for e in out["errors_deg"].values()))
    out["paper_table"] = table2_grid(order)
    out["paper_agreement"] = paper_agreement(out["table"], order)
    if stand and cfg.verify:
        out["verification"] = {r.name: r.verification for r in results}
    out["seconds"] = time.perf_counter() - t0
    out["results"] = results
    return Table2Report(out)


def experiment(order=MOTIONS, motions=None, config=None, *, stand: bool = False, physics: bool = True,
               **params) -> ExperimentReport:
    """The paper's experiment (§IV-A) in one run, as ``python -m imitlab experiment`` prints it: Table II
    and Fig. 7 (:func:`table2`); with the check (``verify``) what it costs against the same run without
    it and the largest modified error; the physics column (:func:`physics_column`) unless ``physics`` is
    False.  ``stand`` adds the physics step of verified reuse (it needs the check)."""
    t0 = time.perf_counter()
    cfg = ImitatorConfig.make(config, **params)
    if stand and not cfg.verify:
        raise ConfigError("stand relearns modified joints until the motion stands: it needs the check (verify)")
    t = table2(motions, order, cfg, stand=stand)
    out = {k: t[k] for k in ("order", "params", "joints", "table", "learning_cost", "total_cost", "errors_deg",
                             "driving", "paper_table", "paper_agreement")}
    if cfg.verify:
        plain = table2(motions, order, cfg.replace(verify=False))
        if stand:
            out["verification"] = t["verification"]
        out["unverified_cost"] = plain["total_cost"]
        out["extra_cost"] = t["total_cost"] - plain["total_cost"]
        out["max_modified_error_deg"] = max((r.errors_deg[j] for r in t["results"] for j in r.joints
                                             if not r.joints[j].learned), default=0.0)
    if physics:
        phys = physics_column(t["results"])
        out["upright"] = {m: v["upright"] for m, v in phys.items()}
        out["tracking_error_deg"] = {m: round(v["tracking_error_deg"], 6) for m, v in phys.items()}
    else:
        out["upright"] = {m: None for m in order}
    return ExperimentReport(out, seconds=time.perf_counter() - t0, table2=t)


# -- every order -------------------------------------------------------------------------------
@dataclass
class Pieces:
    """The order-independent pieces of every learning order.

    Attributes
    ----------
    names : list of str
        The motions, in index order.
    scores : ndarray (J, X, A)
        The value compared with Th for O_A under λ_X (log P, or normalised), per joint.
    learned_err : ndarray (J, A)
        err of joint j of A when learned.
    modified_err : ndarray (J, X, A)
        err of joint j of A when modified from X (NaN where X is not familiar to A, never used).
    config : ImitatorConfig
        The configuration the pieces were made with (its threshold is the default one).
    min_threshold : float
        Modifications are precomputed for scores at least this.
    """

    names: list
    scores: np.ndarray
    learned_err: np.ndarray
    modified_err: np.ndarray
    config: ImitatorConfig
    min_threshold: float = -np.inf

    @property
    def threshold(self) -> float:
        return self.config.threshold


def precompute(motions=None, names=MOTIONS, *, min_threshold: float | None = None, config=None,
               **params) -> Pieces:
    """λ_X, ξ_X of every motion, every log P(O_A | λ_X), and every modified X→A with its error.

    ``min_threshold``: also compute the modified motions of pairs scoring at least this (for a
    threshold slider that goes below the Imitator's Th); default the Imitator's Th."""
    cfg = ImitatorConfig.make(config, **params)
    shared = Imitator(cfg)
    with using(shared.cache):  # every λ_X, ξ_X and DMP table, kept once for the whole search
        return _precompute(_motions(motions), list(names), min_threshold, cfg, shared)


def _precompute(motions, names, min_threshold, cfg, shared) -> Pieces:
    """:func:`precompute`'s work, in ``shared``'s memo."""
    n, J = len(names), len(JOINT_NAMES)
    scores = np.full((J, n, n), -np.inf)
    learned = np.zeros((J, n))
    modified = np.full((J, n, n), np.nan)
    solo = {}
    shared.prefit([motions[name] for name in names])  # λ_X of every joint of every motion, one batch
    for a, name in enumerate(names):  # each motion learned alone: λ_X and ξ_X of every joint
        im = Imitator(cfg, cache=shared.cache)
        r = im.imitate(motions[name], name)
        solo[name] = im
        learned[:, a] = [r.errors_deg[j] for j in JOINT_NAMES]
    elements = solo[names[0]].elements
    lowest = cfg.threshold if min_threshold is None else min(min_threshold, cfg.threshold)
    entries = [[solo[names[x]].knowledge.db_k[JOINT_NAMES[j]][names[x]] for j in range(J)] for x in range(n)]
    pairs = [(x, j) for x in range(n) for j in range(J)]
    observed = [observe(motions[name], cfg, elements) for name in names]
    decoded = _decode_every_pair(observed, entries, pairs, elements, cfg)  # eq. 8 of every joint × λ × motion
    for a, name in enumerate(names):
        m = motions[name]
        pos_obs, O = observed[a]
        n_obs, dt = len(O), 1.0 / m.rate_hz
        lp, paths, lags, rescale = decoded[a]
        sc = familiarity(lp, n_obs, cfg)  # in the order of pairs
        todo = [p for p, f in zip(range(len(pairs)), sc >= lowest, strict=True) if f]
        phases = {}
        if aligns(cfg) and todo:  # the shape check of every pair Th may accept, and its phase map
            ph, residual = phase_maps([entries[pairs[i][0]][pairs[i][1]] for i in todo], [paths[i] for i in todo],
                                      [lags[i] for i in todo], align_rate_angles(m, [pairs[i][1] for i in todo]),
                                      n_obs, cfg.n_states, complete_pass=cfg.complete_pass)
            for t, i in enumerate(todo):
                phases[i] = ph[t]
            if cfg.shape_tolerance > 0:
                refused = [i for t, i in enumerate(todo) if not residual[t] <= cfg.shape_tolerance]
                sc[refused] = -np.inf
                todo = [i for i in todo if i not in set(refused)]
        scores[:, :, a] = sc.reshape(n, J).T
        # every modified X→A that some threshold >= lowest can ask for, rolled out together
        sel = [pairs[i] for i in todo]
        prefill_references([entries[x][j] for x, j in sel], [JOINT_NAMES[j] for _, j in sel], n_obs, cfg,
                           elements)
        ph = [phases.get(i) if cfg.phase == "alignment" else None for i in todo]
        xis = [xi for xi, _ in modify_many([entries[x][j] for x, j in sel], [_in_frame_order(paths[i], lags[i])
                                                                           for i in todo],
                                           n_obs, [JOINT_NAMES[j] for _, j in sel], cfg, elements,
                                           pos=[pos_obs[:, j] for _, j in sel], duration_s=len(m) / m.rate_hz,
                                           phases=ph, lags=[lags[i] for i in todo],
                                           rescales=[rescale[i] for i in todo])]
        if xis:
            traj = performed(rollout(xis, len(m), dt, offset_mode=cfg.offset_mode), [JOINT_NAMES[j] for _, j in sel],
                             m.rate_hz)
            xs, js = np.array([x for x, _ in sel]), np.array([j for _, j in sel])
            modified[js, xs, a] = motion_errors(m.q[:, js], traj)  # eq. 16 of every pair
    return Pieces(names, scores, learned, modified, cfg, lowest)


def _decode_every_pair(observed, entries, pairs, elements, cfg) -> dict:
    """Eq. 8 of every joint of every motion A under every λ_X, those of one observation length in one batch
    (from the better start, as the Imitator reads them): A → (log P, paths, lags, rescales), in the order
    of ``pairs``."""
    decoded = {}
    by_length: dict = {}
    for a, (_, O) in enumerate(observed):
        by_length.setdefault(len(O), []).append(a)
    joint_of = [JOINT_NAMES[j] for _, j in pairs]
    for group in by_length.values():
        syms = [entries[x][j].symbol for _ in group for x, j in pairs]
        obs = np.concatenate([observed[a][1].T[[j for _, j in pairs]] for a in group])
        lp, paths, lags, rescale = read_best(  # (A read from where λ_X's cycle starts as well)
            syms, obs, cfg, entries=[entries[x][j] for _ in group for x, j in pairs], joints=joint_of * len(group),
            pos=np.concatenate([observed[a][0].T[[j for _, j in pairs]] for a in group]), elements=elements)
        P = len(pairs)
        for i, a in enumerate(group):
            sl = slice(i * P, (i + 1) * P)
            decoded[a] = (lp[sl], paths[sl], lags[sl], rescale[sl])
    return decoded


def _in_frame_order(path, lag):
    """Q_A^recog of an observation scored from λ's start (rolled by ``lag``), back in A's frame order."""
    return np.roll(path, -int(lag)) if lag else path


def decisions_at(pieces: Pieces, order: str, threshold: float | None = None) -> OrderEvaluation:
    """Decisions, learning cost and errors of one order at any threshold, from the pieces: an
    :class:`~imitlab.reports.OrderEvaluation` (``scores``: the best score over the motions each joint
    knew before, the value compared with Th)."""
    cfg = pieces.config if threshold is None else pieces.config.replace(threshold=threshold)
    idx = [pieces.names.index(c) for c in order]
    J = pieces.scores.shape[0]
    known = [[] for _ in range(J)]  # per joint, the motions it learned, in learning order
    decisions, cost, errs, best_scores = {}, {}, {}, {}
    for a in idx:
        name = pieces.names[a]
        row, e, sc, c = [], [], [], 0
        table = np.full((J, max([len(k) for k in known] + [1])), -np.inf)  # every joint at once (−inf: unknown)
        for j in range(J):
            table[j, :len(known[j])] = pieces.scores[j, known[j], a]
        best, best_score, familiar = judge(table, cfg)  # eq. 8 and Th
        src = [known[j][int(best[j])] if known[j] else a for j in range(J)]
        learn = decide(familiar, cfg, pieces.modified_err[np.arange(J), src, a])
        for j in range(J):
            sc.append(float(best_score[j]) if known[j] else float("nan"))
            if learn[j]:
                known[j].append(a)
                row.append(Decision(True, name, name))
                e.append(float(pieces.learned_err[j, a]))
                c += 1
            else:
                row.append(Decision(False, pieces.names[src[j]], name))
                e.append(float(pieces.modified_err[j, src[j], a]))
        decisions[name], cost[name], errs[name], best_scores[name] = row, c, e, sc
    return OrderEvaluation(decisions=decisions, table={m: [d.notation for d in r] for m, r in decisions.items()},
                           learning_cost=cost, total_cost=sum(cost.values()), errors_deg=errs, scores=best_scores)


def fig6(src: str = "B", dst: str = "G", joint: str = "l_shoulder_roll", motions=None, **params) -> dict:
    """The paper's Fig. 6: joint ``joint`` of ``dst`` made by modifying the learned ``src``.

    The modification is forced (whatever the threshold says), so the steps of eq. 10–14 can be
    shown for any pair.  Returns the instructed and imitative trajectories and the intermediate
    vectors E_A, D_recog, Y_m and τ at the observation rate.
    """
    motions = _motions(motions)
    im = Imitator(**params)
    im.imitate(motions[src], src)
    entry = im.knowledge.db_k[joint][src]
    m = motions[dst]
    j = m.joint_names.index(joint)
    lp, xi_mod, steps, traj = im.modify(joint, src, m)
    return {"t": m.t, "instructed": m.q[:, j], "imitative": traj, "log_p": lp, "states": steps["states"],
            "t_obs": np.arange(len(steps["E"])) / im.config.obs_rate_hz, "E": steps["E"], "D": steps["D"],
            "offset": steps["offset"], "offset_raw": steps["offset_raw"], "tau_scale": steps["tau_scale"],
            "y_m": np.atleast_1d(xi_mod.y_m), "error_deg": motion_error(m.q[:, j], traj),
            "source_trajectory": rollout([entry.primitive], len(motions[src]), 1.0 / motions[src].rate_hz)[:, 0],
            "source_t": motions[src].t}


def evaluate_orders(pieces: Pieces, orders) -> tuple[np.ndarray, np.ndarray]:
    """Learning cost and summed error of many orders at once.

    Parameters
    ----------
    orders : array_like of int, shape (K, L)
        Motion indices into ``pieces.names``.

    Returns
    -------
    cost : ndarray (K,) of int
    error : ndarray (K,)
        Sum of all joint errors over the motions of the order (Table III's "Error").
    """
    orders = np.asarray(orders)
    if pieces.scores.shape[1] <= _SUBSET_TABLE_MAX and orders.size:
        return _evaluate_orders_by_subsets(pieces, orders)
    return _evaluate_orders_direct(pieces, orders)


#: Up to this many motions, evaluate_orders judges from a table over every subset of known motions.
_SUBSET_TABLE_MAX = 10


def _evaluate_orders_by_subsets(pieces: Pieces, orders):
    """:func:`evaluate_orders` from tables over every set of known motions.

    What eq. 8 and Th decide for joint j of motion a depends only on the set of motions j knows (its
    best score and whether that is familiar), except which of several motions tied for the best score
    is λ_recog: the one learned first (:func:`imitlab.imitator.judge`), read from each order at run
    time.  So the judge runs once per (joint, motion, set), 2^X sets, instead of once per order and
    position; each position of every order is then a few table look-ups (the same results as
    :func:`_evaluate_orders_direct`, checked in the tests)."""
    K, L = orders.shape
    J, X = pieces.scores.shape[:2]
    cfg = pieces.config
    S, Lerr, Merr = pieces.scores, pieces.learned_err, pieces.modified_err  # (J, X, A), (J, A), (J, X, A)
    member = ((np.arange(1 << X)[:, None] >> np.arange(X)) & 1).astype(bool)  # (sets, X)
    safe = np.where(np.isnan(S), -np.inf, S).transpose(0, 2, 1)  # (J, A, X)
    table = np.where(member[None, None], safe[:, :, None, :], -np.inf)  # (J, A, sets, X)
    _, best_score, familiar = judge(table, cfg, recog=False)  # (J, A, sets); λ_recog is read per order below
    tied = member[None, None] & tied_with(table, best_score[..., None], LOG_P_TIE)  # as judge ties them
    tie_bits = (tied * (1 << np.arange(X))).sum(axis=-1)  # the motions sharing the best score, as bits
    lone = np.full(1 << X, -1)
    lone[1 << np.arange(X)] = np.arange(X)  # the motion of a one-bit set
    first = np.full((K, X), L)  # where each motion first comes in each order
    for q in range(L - 1, -1, -1):
        first[np.arange(K), orders[:, q]] = q
    A = S.shape[2]
    familiar, tie_bits, merr = familiar.ravel(), tie_bits.ravel(), Merr.ravel()  # looked up by flat index
    jj = np.arange(J)[:, None]
    known = np.zeros((J, K), dtype=np.int64)  # per joint and order, the motions learned so far (bits)
    cost = np.zeros(K, dtype=int)
    error = np.zeros(K)
    for p in range(L):
        a = orders[:, p]
        if p:
            at = (jj * A + a[None, :]) * (1 << X) + known
            fam = familiar[at]
            bits = tie_bits[at]
            src = lone[bits]
            ties = np.flatnonzero(src < 0)
            if ties.size:  # several motions tied for the best score: the one learned first
                k_t = ties % K
                has = (bits.ravel()[ties][:, None] >> np.arange(X)) & 1
                src.ravel()[ties] = np.argmin(np.where(has, first[k_t], L + 1), axis=1)
        else:  # nothing known yet: every joint is learned
            fam = np.zeros((J, K), dtype=bool)
            src = np.broadcast_to(a, (J, K))
        mod_err = merr[(jj * X + src) * A + a[None, :]]
        learn = decide(fam, cfg, mod_err)
        cost += learn.sum(axis=0)
        error += np.where(learn, Lerr[:, a], mod_err).sum(axis=0)
        known |= learn.astype(np.int64) << a[None, :]
    return cost, error


def _evaluate_orders_direct(pieces: Pieces, orders):
    """:func:`evaluate_orders` position by position, judging every order's known motions (any number
    of motions)."""
    K, L = orders.shape
    J = pieces.scores.shape[0]
    cfg = pieces.config
    S, Lerr, Merr = pieces.scores, pieces.learned_err, pieces.modified_err  # (J, X, A), (J, A), (J, X, A)
    jj = np.arange(J)[:, None]
    rows = np.arange(K)[None, :]
    learned = np.zeros((J, K, L), dtype=bool)  # joint j learned position p of order k
    cost = np.zeros(K, dtype=int)
    error = np.zeros(K)
    for p in range(L):
        a = orders[:, p]
        # every joint's scores of A under the motions learned so far, in learning order (as the Imitator)
        sc = np.where(learned[:, :, :p], S[:, orders[:, :p], a[:, None]], -np.inf)  # (J, K, p)
        best, _, familiar = judge(sc, cfg)
        src = orders[rows, best] if p else np.broadcast_to(a, (J, K))  # (J, K)
        mod_err = Merr[jj, src, a[None, :]]
        learn = decide(familiar, cfg, mod_err)
        cost += learn.sum(axis=0)
        error += np.where(learn, Lerr[:, a], mod_err).sum(axis=0)
        learned[:, :, p] = learn
    return cost, error


def pareto_front(cost, error) -> np.ndarray:
    """Indices of the orders that no other order beats in both cost and error (the Pareto front).

    An order is on the front when no other order has a lower-or-equal cost and a lower-or-equal
    error, one of them strictly lower.  **Ties:** orders with the same cost and the same error
    (within :data:`imitlab.ties.DEG_TIE`) are one point of the front, and the first of them in the
    input stands for it, so the front has one order per point.  The indices come in order of increasing cost (and
    decreasing error).  This is the one definition: ``all_orders`` and notebook 09's exercise
    (:func:`imitlab.course.nb09.check_pareto`) use it.
    """
    cost, error = np.asarray(cost), np.asarray(error, dtype=float)
    # by cost, then by error, errors within the tie tolerance in input order (imitlab.ties): a last-digit
    # difference of a float sum does not reorder tied orders
    return _front(rank_stable(cost, error, DEG_TIE), error)


def _front(ranked, error) -> np.ndarray:
    """:func:`pareto_front` from the orders' ranking (:func:`imitlab.ties.rank_stable`)."""
    front, best = [], np.inf
    for i, e in zip(ranked.tolist(), np.asarray(error, dtype=float)[ranked].tolist(), strict=True):
        if e < best - DEG_TIE:
            front.append(i)
            best = e
    return np.array(front, dtype=int)


def order_rules(orders: list[str], universe: str) -> list[str]:
    """Pairwise precedences ('B before G') that hold in every one of ``orders`` (as §IV-C reasons)."""
    rules = []
    for x, y in itertools.permutations(universe, 2):
        if all(o.index(x) < o.index(y) for o in orders):
            rules.append(f"{x} before {y}")
    return rules


def _permutations(universe: tuple, names: tuple) -> tuple:
    """Every order of ``names`` as indices into ``universe`` (K, L) and as labels (kept in the running
    memo, :mod:`imitlab.memo`)."""
    def make():  # itertools gives the orders of the indices and of the names in one sequence
        perms = np.array(list(itertools.permutations([universe.index(c) for c in names])))
        perms.flags.writeable = False
        return perms, tuple(map("".join, itertools.permutations(names)))
    return lookup(("experiments.orders", universe, names), make)


def all_orders(motions=None, names=MOTIONS, pieces: Pieces | None = None, top: int = 10, **params) -> OrdersReport:
    """Every order of ``names``: cost and summed error, the Pareto front and the best orders.

    Returns an :class:`~imitlab.reports.OrdersReport`: ``motions``, ``orders`` (list of {order, cost,
    error}), ``pareto`` (orders on the front), ``best_cost`` (the orders of least cost), ``top``,
    ``rules`` (precedences shared by the least-cost orders) and ``seconds`` (search time; the pieces are
    timed separately as ``seconds_pieces``).
    """
    t0 = time.perf_counter()
    pieces = pieces or precompute(motions, names, **params)
    t1 = time.perf_counter()
    perms, labels = _permutations(tuple(pieces.names), tuple(names))
    cost, error = evaluate_orders(pieces, perms)
    t2 = time.perf_counter()
    least = cost.min()
    best = [labels[i] for i in np.flatnonzero(cost == least)]
    ranked = rank_stable(cost, error, DEG_TIE)
    front, rank = _front(ranked, error), ranked[:top]  # (pareto_front, from the one ranking)
    return OrdersReport(
        motions="".join(names),
        orders=[{"order": lab, "cost": c, "error": round(e, 6)}
                for lab, c, e in zip(labels, cost.tolist(), error.tolist(), strict=True)],
        pareto=[{"order": labels[i], "cost": int(cost[i]), "error": round(float(error[i]), 6)} for i in front],
        best_cost=best,
        top=[{"order": labels[i], "cost": int(cost[i]), "error": round(float(error[i]), 6)} for i in rank],
        rules=order_rules(best, "".join(names)),
        seconds=t2 - t1,
        seconds_pieces=t1 - t0,
    )


def table3(motions=None, pieces: Pieces | None = None, **params) -> Table3Report:
    """Table III: the 24 orders of A, B, D and G, beside the paper's.

    Adds to :func:`all_orders` ``rows`` (the paper's patterns 1–24 in its order, each with ``paper_cost``),
    ``rank_correlation`` (Spearman's ρ between our costs and the paper's over the 24 patterns; None
    where either is constant) and ``paper_rules`` (each of the paper's rules, "B before A" …, → whether
    every least-cost order obeys it)."""
    from .paper import TABLE3, TABLE3_RULES

    res = all_orders(motions, "ABDG", pieces=pieces, top=24, **params)
    by = {o["order"]: o for o in res["orders"]}
    rows = [{"pattern": k, **by[o], "paper_cost": c} for k, (o, c, _) in sorted(TABLE3.items())]
    ours = np.array([r["cost"] for r in rows], dtype=float)
    theirs = np.array([r["paper_cost"] for r in rows], dtype=float)
    return Table3Report(res, rows=rows, rank_correlation=_spearman(ours, theirs),
                        paper_rules={rule: rule in res["rules"] for rule in TABLE3_RULES})


def _spearman(x, y) -> float | None:
    """Spearman's rank correlation (average ranks for ties); None when either is constant."""
    def ranks(v):
        order = np.argsort(v, kind="stable")
        r = np.empty(len(v))
        r[order] = np.arange(len(v), dtype=float)
        for u in np.unique(v):  # ties share their mean rank
            r[v == u] = r[v == u].mean()
        return r
    if np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(np.corrcoef(ranks(x), ranks(y))[0, 1])


def at_threshold(pieces: Pieces, threshold: float) -> Pieces:
    """The same pieces judged with another Th (no recomputation; modifications are there down to
    ``pieces.min_threshold``)."""
    if threshold < pieces.min_threshold:
        raise ConfigError(f"Th = {threshold:g} is below {pieces.min_threshold:g}, the lowest threshold the "
                         "precomputed modifications cover")
    return dataclasses.replace(pieces, config=pieces.config.replace(threshold=threshold))


def recompute(motions=None, config=None, *, threshold: float | None = None, min_threshold: float | None = None,
              cache: Memo | None = None, **params) -> RecomputeReport:
    """Everything the live N, N_q and Th sliders show, for one configuration.

    The pieces (:func:`precompute`) are the only costly part; they are kept in ``cache`` (a
    :class:`~imitlab.memo.Memo` the caller owns, e.g. a panel's) per
    (N, N_q, the rest of the configuration, ``min_threshold``), so moving back to a value already
    seen, or moving Th, recomputes nothing but the decisions.  Then Table II (the paper's order,
    :func:`decisions_at`), Table III (:func:`table3`) and all 5040 orders with their Pareto front
    (:func:`all_orders`), at ``threshold`` (default the configuration's).

    Returns a :class:`~imitlab.reports.RecomputeReport`: ``pieces``, ``table2``, ``table3``, ``orders``,
    ``cached`` (bool), ``seconds`` ({"pieces", "table2", "table3", "orders", "total"}).
    """
    motions = _motions(motions)
    cfg = ImitatorConfig.make(config, **params)
    t0 = time.perf_counter()
    key = ("experiments.pieces", repr((tuple(sorted(cfg.to_dict().items(), key=lambda kv: kv[0])), min_threshold)),
           tuple((name, motions[name].q.tobytes(), float(motions[name].rate_hz)) for name in MOTIONS))
    pieces = None if cache is None else cache.find(key)
    cached = pieces is not None
    if pieces is None:
        pieces = precompute(motions, min_threshold=min_threshold, config=cfg)
        if cache is not None:
            cache.put(key, pieces)
    t1 = time.perf_counter()
    if threshold is not None:
        pieces = at_threshold(pieces, threshold)
    t2 = decisions_at(pieces, MOTIONS)
    t2 = t2.replace(paper_table=table2_grid(MOTIONS), paper_agreement=paper_agreement(t2["table"], MOTIONS))
    t_t2 = time.perf_counter()
    t3 = table3(motions, pieces=pieces)
    t_t3 = time.perf_counter()
    orders = all_orders(motions, MOTIONS, pieces=pieces)
    t_end = time.perf_counter()
    return RecomputeReport(pieces=pieces, table2=t2, table3=t3, orders=orders, cached=cached,
                           seconds={"pieces": t1 - t0, "table2": t_t2 - t1, "table3": t_t3 - t_t2,
                                    "orders": t_end - t_t3, "total": t_end - t0})


# -- options and sweeps ------------------------------------------------------------------------
#: Table II under each reading of what the paper leaves open, and the steps beyond it (docs/readings.md).
#: Each reading is measured on top of the defaults without the check (verified reuse would relearn the
#: joints a reading gets wrong, and hide the reading's errors); the first three rows are the presets.
VARIANTS = {
    "imitlab defaults": {},
    "the paper's method (ImitatorConfig.paper())": dict(PAPER_PRESET),
    "defaults without the check (verify off)": {"verify": False},
    "path may end in any state": {"complete_pass": False, "verify": False},
    "emission floor 1e-3": {"emission_floor": LEGACY_READINGS["emission_floor"], "verify": False},
    "legacy readings (both of the above)": {**LEGACY_READINGS, "verify": False},
    "Th not length-normalised": {"normalized_threshold": False, "verify": False},
    "eq. 11 nearest D_recog": {"reference": "nearest", "verify": False},
    "eq. 13 literal": {"offset": "literal", "verify": False},
    "Y_m through eq. 4's attractor (constant tempo)": {"offset_mode": "attractor", "phase": "tempo",
                                                        "cyclic_start": False, "verify": False},
    "one 50 Hz rate (HMM and DMP)": {"obs_rate_hz": 50.0, "verify": False},
    "30 kernels (paper-like learned error)": {"n_kernels": 30, "verify": False},
    "amplitude from the spread (beyond eq. 12)": {"amplitude": "spread", "verify": False},
    "constant tempo (eq. 14, no phase map)": {"phase": "tempo", "verify": False},
    "no start search": {"cyclic_start": False, "verify": False},
    "no shape check": {"shape_tolerance": 0.0, "verify": False},
    "plain HMM emissions (no sweep or blur)": {"emission_sweep": 0.0, "emission_blur_deg": 0.0,
                                               "emission_blur_rel": 0.0, "verify": False},
}


def variants(motions=None, *, physics: bool = True, names=None, **params) -> list[dict]:
    """Table II under each option: cost per motion, total, agreement with the paper's Table II, the
    driving joints' errors (modified and learned) and, with ``physics``, how many imitative motions stand."""
    motions = _motions(motions)
    rows = []
    for label, opt in VARIANTS.items():
        if names is not None and label not in names:
            continue
        t = table2(motions, **{**params, **opt})
        mods = [f["error_deg"] for f in t["fig7"] if f["modified"]]
        learned = [f["error_deg"] for f in t["fig7"] if not f["modified"]]
        row = {"variant": label, "options": opt, "learning_cost": t["learning_cost"],
               "total_cost": t["total_cost"], "summed_error": t["summed_error"],
               "paper_agreement": t["paper_agreement"], "modified_driving": len(mods),
               "modified_driving_over_4": sum(e > PAPER["fig7_max_modified_deg"] for e in mods),
               "mean_modified_error_deg": float(np.mean(mods)) if mods else 0.0,
               "max_modified_error_deg": float(np.max(mods)) if mods else 0.0,
               "max_learned_error_deg": float(np.max(learned)) if learned else 0.0}
        if physics:
            row["upright"] = sum(v["upright"] for v in physics_column(t["results"]).values())
        rows.append(row)
    return rows


#: The swept parameters: the command line's names for the numeric config fields.
PARAM_NAMES = {k: v for k, v in CLI_OPTIONS.items()
               if not isinstance(getattr(ImitatorConfig(), v), bool)}


def _sweep_point(param, value, motions, params):
    t = table2(motions, **{**params, PARAM_NAMES[param]: value})
    mods = [f["error_deg"] for f in t["fig7"] if f["modified"]]
    return {"param": param, "value": value, "total_cost": t["total_cost"], "summed_error": t["summed_error"],
            "mean_modified_error_deg": float(np.mean(mods)) if mods else 0.0,
            "learning_cost": t["learning_cost"]}


def sweep(param: str, values, motions=None, *, n_jobs: int = 2, progress: bool = True, **params) -> list[dict]:
    """Table II's total cost and summed error for each value of N ("states"), N_q ("levels") or
    Th ("threshold"), in parallel over cores (joblib), with a progress bar (tqdm)."""
    if param not in PARAM_NAMES:
        raise ConfigError(f"param must be one of {sorted(PARAM_NAMES)}, got {param!r}")
    values = list(values)
    motions = _motions(motions)
    from joblib import Parallel, delayed
    from tqdm.auto import tqdm

    it = tqdm(values, desc=f"sweep {param}", disable=not progress or len(values) < 3)
    return Parallel(n_jobs=n_jobs)(delayed(_sweep_point)(param, v, motions, params) for v in it)


def physics_column(results) -> dict:
    """Each imitative motion performed in MuJoCo: motion → {tracking_error_deg, upright, …}.

    The performances run in parallel (MuJoCo's rollout, two threads)."""
    from .sim import perform_many

    if not results:
        return {}
    first = results[0].motion
    for r in results:
        if r.motion.joint_names != first.joint_names or r.motion.rate_hz != first.rate_hz:
            raise ConfigError(f"physics_column needs imitative motions with the same joints and rate; "
                             f"{r.name!r} differs from {results[0].name!r}")
    sims = perform_many([(r.motion.t, r.motion.q) for r in results], joint_names=first.joint_names,
                        record_hz=first.rate_hz)
    return {r.name: {"upright": res.upright, "tracking_error_deg": res.tracking_error_deg,
                     "min_height_m": float(res.torso_height.min()), "max_tilt_deg": float(res.tilt_deg.max())}
            for r, res in zip(results, sims, strict=False)}


# -- variants of the learned motions: reuse of a faster, slower, larger or smaller motion ----------
#: The named reuse variants: tempo ×0.8 and ×1.25 (durations ×1.25 and ×0.8), amplitude ×0.9 and ×1.1.
DEFAULT_VARIANTS = ((0.8, 1.0), (1.25, 1.0), (1.0, 0.9), (1.0, 1.1))
#: A driving joint moves at least this much in the instructed motion (Fig. 7's joints).
DRIVING_MIN_DEG = 10.0


def variant_motion(motion, tempo: float = 1.0, amplitude: float = 1.0, name: str | None = None):
    """A faster or slower, larger or smaller performance of ``motion``: :func:`imitlab.variation.tempo_amplitude`."""
    from .variation import tempo_amplitude

    return tempo_amplitude(motion, tempo, amplitude, name)


def _learned_in_order(motions, order, config, params):
    """The motions, an Imitator that learned them in ``order``, and a copy of its knowledge."""
    motions = _motions(motions)
    im = Imitator(config, **params)
    for m in order:
        im.imitate(motions[m], m)
    return motions, im, im.knowledge.copy()


def reuse_variants(motions=None, variants=DEFAULT_VARIANTS, order=MOTIONS, config=None, **params) -> dict:
    """Learn ``order`` (Table II), then imitate a tempo or amplitude variant of every motion on a copy
    of that knowledge: is each driving joint still familiar, from which motion, and how close?

    Parameters
    ----------
    variants : sequence of (tempo, amplitude)
        Factors of :func:`variant_motion`.

    Returns
    -------
    dict
        ``order``, ``params``, ``variants``: one row per variant with ``tempo``, ``amplitude``,
        ``label``, ``driving`` (count), ``familiar`` (driving joints not learned), ``familiar_fraction``,
        ``modified_errors_deg`` (eq. 16 of each modified driving joint, on the trajectory the robot
        performs), ``max_error_deg``, ``median_error_deg``, ``over_4`` (modified driving joints beyond
        Fig. 7's 4°), ``sources`` ("motion joint" → the motion it was modified from, or "learned") and
        ``duration_s`` (motion → seconds); ``seconds``.
    """
    t0 = time.perf_counter()
    motions, im, base = _learned_in_order(motions, order, config, params)
    bound = PAPER["fig7_max_modified_deg"]
    rows = []
    for tempo, amp in variants:
        errs, sources, dur = {}, {}, {}
        driving = familiar = 0
        for s in order:
            m = motions[s]
            v = variant_motion(m, tempo, amp)
            dur[s] = round(len(v) / v.rate_hz, 6)
            im.knowledge = base.copy()
            r = im.imitate(v, s + "v")
            for j in m.joint_names:
                if np.ptp(m.column(j)) < DRIVING_MIN_DEG:
                    continue
                driving += 1
                jr = r.joints[j]
                key = f"{s} {j}"
                if jr.learned:
                    sources[key] = "learned"
                else:
                    familiar += 1
                    sources[key] = jr.source
                    errs[key] = round(float(jr.error_deg), 6)
        e = np.array(list(errs.values()))
        rows.append({"tempo": float(tempo), "amplitude": float(amp), "label": _variant_label(tempo, amp),
                     "driving": driving, "familiar": familiar,
                     "familiar_fraction": familiar / driving if driving else float("nan"),
                     "modified_errors_deg": errs, "max_error_deg": float(e.max()) if len(e) else 0.0,
                     "median_error_deg": float(np.median(e)) if len(e) else 0.0,
                     "over_4": int((e > bound).sum()), "sources": sources, "duration_s": dur})
    im.knowledge = base
    return {"order": order, "params": im.get_params(), "variants": rows, "seconds": time.perf_counter() - t0}


def _variant_label(tempo, amp) -> str:
    parts = ([f"tempo ×{tempo:g}"] if tempo != 1 else []) + ([f"amplitude ×{amp:g}"] if amp != 1 else [])
    return ", ".join(parts) or "the motion itself"


# -- natural variation: real performances, and motions that resemble none ------------------------
#: The natural variants of A–G: (label, function of :mod:`imitlab.variation` or "performed", parameters).
NATURAL_VARIANTS = (
    ("rest before 0.1 s", "rest_before", {"seconds": 0.1}),
    ("rest before 0.2 s", "rest_before", {"seconds": 0.2}),
    ("rest after 0.2 s", "rest_after", {"seconds": 0.2}),
    ("a quarter later (cyclic shift)", "cyclic_shift", {"fraction": 0.25}),
    ("half a cycle later (cyclic shift)", "cyclic_shift", {"fraction": 0.5}),
    ("uneven tempo 0.01·T", "uneven_tempo", {"depth": 0.01}),
    ("uneven tempo 0.05·T", "uneven_tempo", {"depth": 0.05}),
    ("amplitude ×0.8", "tempo_amplitude", {"amplitude": 0.8}),
    ("amplitude ×1.2", "tempo_amplitude", {"amplitude": 1.2}),
    ("tempo ×0.7", "tempo_amplitude", {"tempo": 0.7}),
    ("tempo ×1.6", "tempo_amplitude", {"tempo": 1.6}),
    ("offset +5°", "offset", {"degrees": 5.0}),
    ("sensor noise 1°", "sensor_noise", {"sd_deg": 1.0, "seed": 1}),
    ("recorded at 25 Hz", "resample", {"rate_hz": 25.0}),
    ("recorded at 200 Hz", "resample", {"rate_hz": 200.0}),
    ("performed again, seed 1", "performed", {"jitter": 1}),
    ("performed again, seed 2", "performed", {"jitter": 2}),
    ("performed again, seed 3", "performed", {"jitter": 3}),
)
#: Random motions shown after A–G (seeds 0 … n − 1 of :func:`imitlab.variation.random_motion`).
N_RANDOM_MOTIONS = 20


def _natural_motion(kind: str, params: dict, motion, symbol: str):
    from . import variation
    from .gymnastics import make_motion

    if kind == "performed":  # in physics again: jittered keyframes, another draw of the sensor noise
        return make_motion(symbol, jitter=params["jitter"], seed_offset=1000 + params["jitter"])[0]
    return getattr(variation, kind)(motion, **params)


def _imitate_rows(im, base, shown) -> dict:
    """Imitate each ``(key, instructed, reference)`` on a copy of ``base``; per driving joint of the
    reference: what recognition and the check decided, and the modified error."""
    rec = {"driving": 0, "familiar": 0, "reused": 0, "rejected": 0, "missed": 0, "modified_errors_deg": {},
           "reused_errors_deg": {}, "sources": {}, "scores": {}, "shape_residuals": {}}
    for key, motion, ref in shown:
        im.knowledge = base.copy()
        r = im.imitate(motion, key + "v")
        for j in ref.joint_names:
            if np.ptp(ref.column(j)) < DRIVING_MIN_DEG:
                continue
            jr, name = r.joints[j], f"{key} {j}"
            rec["driving"] += 1
            rec["scores"][name] = jr.score
            if "shape_residual" in jr.steps:
                rec["shape_residuals"][name] = round(float(jr.steps["shape_residual"]), 6)
            elif jr.log_likelihoods and im.config.shape_tolerance > 0:  # unfamiliar by Th: its shape all the same
                best = max(jr.log_likelihoods, key=jr.log_likelihoods.get)
                rec["shape_residuals"][name] = round(im.alignment(motion, j, best)["shape_residual"], 6)
            rejected = jr.steps.get("rejected_modification")
            if not jr.learned:
                rec["familiar"] += 1
                rec["reused"] += 1
                rec["sources"][name] = jr.source
                rec["modified_errors_deg"][name] = rec["reused_errors_deg"][name] = round(float(jr.error_deg), 6)
            elif rejected:
                rec["familiar"] += 1
                rec["rejected"] += 1
                rec["sources"][name] = rejected["source"]
                rec["modified_errors_deg"][name] = round(float(rejected["error_deg"]), 6)
            else:
                rec["missed"] += 1
                rec["sources"][name] = "learned"
    e = np.array(list(rec["reused_errors_deg"].values()))
    m = np.array(list(rec["modified_errors_deg"].values()))
    d = max(rec["driving"], 1)
    rec.update({"familiar_fraction": rec["familiar"] / d, "reused_fraction": rec["reused"] / d,
                "max_reused_error_deg": float(e.max()) if len(e) else 0.0,
                "max_modified_error_deg": float(m.max()) if len(m) else 0.0,
                "modified_over_4": int((m > PAPER["fig7_max_modified_deg"]).sum())})
    return rec


def natural_variants(motions=None, order=MOTIONS, config=None, *, variants=NATURAL_VARIANTS,
                     n_random: int = N_RANDOM_MOTIONS, leave_one_out: bool = True, **params) -> dict:
    """Learn ``order`` (Table II), then show the imitator natural variants of every motion, random
    motions and (``leave_one_out``) each motion against knowledge that lacks it.

    Returns ``order``, ``params``, ``variants`` (one row per entry of ``variants``: ``label``, ``kind``,
    ``parameters``, ``driving`` (the original's driving joints, ≥ 10°), ``familiar`` (recognised),
    ``reused`` (familiar and kept after the check), ``rejected`` (familiar, relearned by the check),
    ``missed`` (unfamiliar), their fractions, ``modified_errors_deg`` ("motion joint" → eq. 16 of the
    modified trajectory, before the check), ``reused_errors_deg``, ``max_reused_error_deg``,
    ``modified_over_4``, ``sources``, ``scores`` (the value compared with Th)), ``random`` (the same for
    ``n_random`` random motions: there ``familiar`` counts joints familiar when they should not be),
    ``leave_one_out`` (motion → the same, imitated after the others), ``totals`` and ``seconds``.
    """
    t0 = time.perf_counter()
    motions, im, base = _learned_in_order(motions, order, config, params)
    rows = []
    for label, kind, p in variants:
        shown = [(s, _natural_motion(kind, p, motions[s], s), motions[s]) for s in order]
        rows.append({"label": label, "kind": kind, "parameters": dict(p), **_imitate_rows(im, base, shown)})
    from .variation import random_motion
    randoms = [random_motion(k) for k in range(n_random)]
    random = {"seeds": list(range(n_random)), **_imitate_rows(im, base, [(r.name, r, r) for r in randoms])}
    loo = {}
    if leave_one_out:
        for s in order:
            other = Imitator(im.config)
            for x in order:
                if x != s:
                    other.imitate(motions[x], x)
            loo[s] = _imitate_rows(other, other.knowledge.copy(), [(s, motions[s], motions[s])])
    drv = sum(r["driving"] for r in rows)
    totals = {"driving": drv, "familiar": sum(r["familiar"] for r in rows), "reused": sum(r["reused"] for r in rows),
              "familiar_fraction": sum(r["familiar"] for r in rows) / max(drv, 1),
              "reused_fraction": sum(r["reused"] for r in rows) / max(drv, 1),
              "max_reused_error_deg": max([r["max_reused_error_deg"] for r in rows] + [0.0]),
              "random_familiar_fraction": random["familiar_fraction"],
              "random_reused_over_4": int(sum(e > PAPER["fig7_max_modified_deg"]
                                              for e in random["reused_errors_deg"].values()))}
    im.knowledge = base
    return {"order": order, "params": im.get_params(), "variants": rows, "random": random, "leave_one_out": loo,
            "totals": totals, "seconds": time.perf_counter() - t0}


def threshold_curve(report: dict, thresholds) -> list[dict]:
    """Over Th: the share of the natural variants' driving joints whose score reaches Th and the share
    of the random motions' (familiar when they should not be), from :func:`natural_variants`' scores.

    The knowledge is the one learned at the report's own Th; beyond Th, the imitator's other checks
    (the shape check) are applied as they were: a joint counts where its score reaches Th and it was not
    refused by the shape check.  Returns one ``{threshold, variants, random}`` per threshold."""
    tol = report["params"].get("shape_tolerance", 0.0)

    def share(rows, th):
        n = hit = 0
        for rec in rows:
            for name, sc in rec["scores"].items():
                n += 1
                shape_ok = not tol or rec["shape_residuals"].get(name, np.inf) <= tol
                hit += sc is not None and sc >= th and shape_ok
        return hit / max(n, 1)

    return [{"threshold": float(th), "variants": share(report["variants"], th), "random": share([report["random"]], th)}
            for th in thresholds]
