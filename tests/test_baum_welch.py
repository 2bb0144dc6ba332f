"""The batched Baum-Welch against hmmlearn, the reference: same histories, same λ, same decisions."""

import itertools

import numpy as np
import pytest

from imitlab.baum_welch import fit_left_to_right, left_to_right_diagonals
from imitlab.symbols import MotionSymbol, apply_floors, fit_symbols, left_to_right_transmat

from .tolerances import assert_same_decisions, assert_same_path_or_tie

pytest.importorskip("hmmlearn")
pytestmark = pytest.mark.precision

REL = 1e-9


def _hmmlearn(sym: MotionSymbol, o):
    hmm = sym.initial_hmm(o)
    hmm.fit(np.asarray(o).reshape(-1, 1))
    return hmm


def _batched(sym: MotionSymbol, seqs):
    init = [sym.initial_params(o) for o in seqs]
    return fit_left_to_right(seqs, np.stack([i[0] for i in init]), np.stack([i[1] for i in init]),
                             np.stack([i[2] for i in init]), n_iter=sym.n_iter, tol=sym.tol)


def _same_history(h_ref, h):
    """Within 1e-9 relative at every iteration (1e-9 absolute where log P is ~0: a constant
    sequence scores log P = −1.8e-8, and there rounding alone is 1e-15 of 1)."""
    h_ref, h = np.asarray(h_ref), np.asarray(h)
    assert h.shape == h_ref.shape
    np.testing.assert_array_less(np.abs(h - h_ref), REL * np.maximum(np.abs(h_ref), 1.0))


def _compare(sym, seqs):
    res = _batched(sym, seqs)
    for b, o in enumerate(seqs):
        ref = _hmmlearn(sym, o)
        _same_history(ref.monitor_.history, res.history[b])
        assert res.n_iter[b] == ref.monitor_.iter
        assert res.converged[b] == ref.monitor_.converged
        np.testing.assert_allclose(res.transmat[b], ref.transmat_, rtol=0, atol=REL)
        np.testing.assert_allclose(res.emissionprob[b], ref.emissionprob_, rtol=0, atol=REL)
        np.testing.assert_allclose(res.startprob[b], ref.startprob_, rtol=0, atol=REL)
    return res


@pytest.fixture(scope="module")
def table2_sequences():
    """Every joint of every motion A–G at the observation rate (what Table II may learn)."""
    import imitlab
    from imitlab.config import ImitatorConfig
    from imitlab.elements import MotionElements
    from imitlab.imitator import observe

    m = imitlab.load_gymnastics()
    cfg = ImitatorConfig()
    el = MotionElements(cfg.n_levels, cfg.limits_dict)
    return [observe(m[x], cfg, el)[1][:, j] for x in "ABCDEFG" for j in range(17)]


def test_table2_sequences_match_hmmlearn(table2_sequences):
    res = _compare(MotionSymbol(20, 10), table2_sequences)
    assert res.n_iter.max() > 20 and res.n_iter.min() <= 3  # slow and quick fits both in the batch


def test_random_sequences_of_different_lengths_match_hmmlearn():
    rng = np.random.default_rng(3)
    seqs = [rng.integers(0, 6, size=int(n)) for n in rng.integers(12, 70, size=12)]
    seqs.append(np.repeat(rng.integers(0, 6, size=8), 5))  # long runs of one element
    _compare(MotionSymbol(8, 6, n_iter=30, tol=1e-4), seqs)


def test_iteration_cap_and_zero_tolerance_match_hmmlearn():
    rng = np.random.default_rng(5)
    seqs = [rng.integers(0, 4, size=40) for _ in range(3)]
    res = _compare(MotionSymbol(5, 4, n_iter=7, tol=0.0), seqs)
    assert (res.n_iter == 7).all() and res.converged.all()  # hmmlearn counts reaching the cap as converged


def test_rows_with_zero_counts_stay_zero_as_in_hmmlearn():
    """T = N frames: the last state is reached only in the last frame, so its transition counts are
    all zero and hmmlearn leaves its row all zero (normalize divides it by 1); so does the batched
    fit, and apply_floors gives it back its left-to-right row."""
    o = np.array([0, 1, 2, 3, 3, 3])
    sym = MotionSymbol(6, 4, n_iter=20)
    res = _compare(sym, [o])
    assert (res.transmat[0].sum(axis=1) == 0).any()
    # fewer frames than states (MotionSymbol refuses them; Baum-Welch itself does not): the states
    # never reached have no posterior mass, so their emission rows stay all zero too, as in hmmlearn
    short = _compare(sym, [np.array([0, 1, 2, 3])])
    assert (short.emissionprob[0].sum(axis=1) == 0).sum() == 2
    A, B = apply_floors(res.transmat[0], res.emissionprob[0], initial_stay=0.5, transition_floor=0.1,
                        emission_floor=1e-10)
    np.testing.assert_allclose(A.sum(axis=1), 1)
    np.testing.assert_allclose(B.sum(axis=1), 1)


def test_motion_symbol_backends_give_the_same_symbol(table2_sequences):
    seqs = table2_sequences[::9]
    a = fit_symbols([MotionSymbol() for _ in seqs], seqs, backend="batched")
    b = fit_symbols([MotionSymbol() for _ in seqs], seqs, backend="hmmlearn")
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x.transmat_, y.transmat_, rtol=0, atol=REL)
        np.testing.assert_allclose(x.emissionprob_, y.emissionprob_, rtol=0, atol=REL)
        assert x.n_iter_ == y.n_iter_
        _same_history(y.history_, x.history_)
        lx, px = x.decode(seqs[0])
        ly, py = y.decode(seqs[0])
        assert abs(lx - ly) <= REL * abs(ly)
        assert_same_path_or_tie(y, seqs[0], px, py)


def test_initial_emissions_are_the_even_split_histograms():
    o = np.array([3, 3, 1, 0, 2, 2, 2, 1, 0, 0, 3])
    sym = MotionSymbol(4, 5, emission_floor=1e-3)
    bounds = np.linspace(0, len(o), 5).round().astype(int)
    ref = np.full((4, 5), 1e-3)
    for k in range(4):
        ref[k] += np.bincount(o[bounds[k]:bounds[k + 1]], minlength=5)
    np.testing.assert_allclose(sym.initial_params(o)[2], ref / ref.sum(axis=1, keepdims=True), rtol=1e-15, atol=0)


def test_bad_input_is_refused():
    A = left_to_right_transmat(3, 0.5)
    B = np.full((3, 2), 0.5)
    with pytest.raises(ValueError, match="left-to-right"):
        fit_left_to_right([np.zeros(5, int)], np.eye(3)[0], np.full((3, 3), 1 / 3), B)
    with pytest.raises(ValueError, match="0 … 1"):
        fit_left_to_right([np.array([0, 2, 1])], np.eye(3)[0], A, B)
    with pytest.raises(ValueError, match="sum to 1"):
        fit_left_to_right([np.zeros(5, int)], np.eye(3)[0], A, B * 2)
    with pytest.raises(ValueError, match="backend"):
        fit_symbols([MotionSymbol()], [np.zeros(30, int)], backend="cuda")
    stay, nxt = left_to_right_diagonals(A)
    np.testing.assert_allclose(stay, [0.5, 0.5, 1.0], rtol=1e-15, atol=0)
    np.testing.assert_allclose(nxt, [0.5, 0.5], rtol=1e-15, atol=0)


def test_underflow_is_an_error_as_in_hmmlearn():
    """An element the model gives probability 0 in the first frame: hmmlearn's forward pass stops."""
    B = np.array([[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match="underflow"):
        fit_left_to_right([np.array([1, 0, 0])], np.eye(2)[0], left_to_right_transmat(2, 0.5), B)
    hmm = MotionSymbol(2, 2).initial_hmm(np.array([1, 0, 0]))
    hmm.emissionprob_ = B
    with pytest.raises(ValueError, match="underflow"):
        hmm.fit(np.array([[1], [0], [0]]))


@pytest.fixture(scope="module")
def both_pieces():
    from imitlab import symbols
    from imitlab.experiments import precompute

    out = {}
    for backend in symbols.FIT_BACKENDS:
        old = symbols.FIT_BACKEND
        symbols.FIT_BACKEND = backend
        try:
            out[backend] = precompute(min_threshold=-300)
        finally:
            symbols.FIT_BACKEND = old
    return out


def test_table2_table3_and_every_order_decide_the_same(both_pieces):
    from imitlab.experiments import decisions_at, evaluate_orders

    a, b = both_pieces["batched"], both_pieces["hmmlearn"]
    np.testing.assert_allclose(a.scores, b.scores, rtol=REL)
    assert decisions_at(a, "ABCDEFG")["table"] == decisions_at(b, "ABCDEFG")["table"]
    for th in (-300, -150, -100, -60):
        assert decisions_at(a, "ABCDEFG", th)["table"] == decisions_at(b, "ABCDEFG", th)["table"]
    for names in ("ABDG", "ABCDEFG"):
        idx = [a.names.index(c) for c in names]
        orders = np.array(list(itertools.permutations(idx)))
        ca, ea = evaluate_orders(a, orders)
        cb, eb = evaluate_orders(b, orders)
        assert_same_decisions(ca, cb)
        np.testing.assert_allclose(ea, eb, rtol=1e-9)


def test_table2_run_by_the_imitator_matches_the_pieces(both_pieces):
    """Table II through the Imitator (which fits a motion's joints in one batch) decides as the
    hmmlearn pieces do."""
    from imitlab.experiments import decisions_at, table2

    assert table2()["table"] == decisions_at(both_pieces["hmmlearn"], "ABCDEFG")["table"]


def test_the_default_fit_imports_neither_hmmlearn_nor_scikit_learn():
    """`python -m imitlab experiment --no-physics` learns Table II's joints and imports no scikit-learn
    (hmmlearn needs it; the batched fit does not), and no scipy.special or scipy.sparse."""
    import subprocess
    import sys

    from imitlab.paths import REPO_ROOT

    run = subprocess.run([sys.executable, "-X", "importtime", "-m", "imitlab", "experiment", "--no-physics",
                          "--json"], capture_output=True, text=True, cwd=REPO_ROOT, timeout=300, check=True)
    import json

    from imitlab.experiments import table2

    assert json.loads(run.stdout)["total_cost"] == table2()["total_cost"]
    imported = {line.split("|")[-1].strip() for line in run.stderr.splitlines() if line.startswith("import time:")}
    assert "imitlab.experiments" in imported
    assert not any(m.split(".")[0] in ("sklearn", "hmmlearn") for m in imported)
    # nor scipy.special or scipy.sparse (a quarter of a second to import, through scipy._lib): the
    # rollout's banded product and the Gaussian CDF of the soft elements are numpy
    assert not any(m.startswith(("scipy.special", "scipy.sparse", "scipy._lib._util")) for m in imported)


def _compare_from(sym: MotionSymbol, seqs, B0):
    """_compare, both fits starting from the emissions ``B0`` (the same for every sequence)."""
    init = [sym.initial_params(o) for o in seqs]
    res = fit_left_to_right(seqs, np.stack([i[0] for i in init]), np.stack([i[1] for i in init]),
                            np.broadcast_to(B0, (len(seqs),) + B0.shape), n_iter=sym.n_iter, tol=sym.tol)
    for b, o in enumerate(seqs):
        ref = sym.initial_hmm(o)
        ref.emissionprob_ = B0.copy()
        ref.fit(np.asarray(o).reshape(-1, 1))
        _same_history(ref.monitor_.history, res.history[b])
        assert res.n_iter[b] == ref.monitor_.iter
        np.testing.assert_allclose(res.transmat[b], ref.transmat_, rtol=0, atol=REL)
        np.testing.assert_allclose(res.emissionprob[b], ref.emissionprob_, rtol=0, atol=REL)
    return res


def _hostile(p):
    """40 frames of an element every state gives probability p, then 20 ordinary ones: hmmlearn's
    scale factors are p there (fine while p ≥ 1e-300), but a block of unnormalised frames
    multiplies them."""
    o = np.r_[np.zeros(40, int), np.tile([1, 2, 2, 1, 2], 4)]
    B0 = np.tile([p, 0.5, 0.5 - p], (4, 1))
    return o, B0


def test_tiny_emissions_inside_a_block_still_match_hmmlearn(monkeypatch):
    """The block scaling's guard: a block whose product of scale factors falls near the underflow
    (here about 1e-321, a subnormal) is run again with every frame normalised, so the fit stays
    hmmlearn's.  Without the guard the same fit loses precision and differs."""
    from imitlab import baum_welch

    o, B0 = _hostile(10.0 ** (-321 / baum_welch.BLOCK))
    rng = np.random.default_rng(11)
    seqs = [o, rng.integers(0, 3, size=37), rng.integers(0, 3, size=50)]  # ragged, with ordinary ones
    sym = MotionSymbol(4, 3, n_iter=20, tol=1e-6)
    blocks = []
    step = baum_welch._em_step

    def spy(*args, block=baum_welch.BLOCK):
        blocks.append(block)
        return step(*args, block=block)

    monkeypatch.setattr(baum_welch, "_em_step", spy)
    res = _compare_from(sym, seqs, B0)
    assert res.history[0][0] < -1500  # the first iteration scores 40 frames of p
    assert blocks[:2] == [baum_welch.BLOCK, 1]  # the first iteration fell back to per-frame scaling
    assert blocks[2:] and set(blocks[2:]) == {baum_welch.BLOCK}  # and only that one
    # without the guard the first iteration runs on subnormal sums: its λ is not hmmlearn's (here
    # not even finite, so that the next forward pass fails)
    monkeypatch.setattr(baum_welch, "MIN_BLOCK_SUM", 0.0)
    with pytest.raises((AssertionError, ValueError)), np.errstate(all="ignore"):
        _compare_from(sym, seqs, B0)


def test_underflow_inside_a_block_is_an_error_where_hmmlearn_raises_one():
    """A frame whose scale factor is below 1e-300 stops hmmlearn's forward pass; in the middle of a
    block it stops the batched fit too, naming that frame.  Two frames of 1e-200 each (1e-400
    together, below the smallest double) do not stop hmmlearn, nor the batched fit."""
    sym = MotionSymbol(4, 3, n_iter=10)
    o = np.tile([1, 2, 2, 1, 2], 8)
    o[5] = 0
    bad = np.tile([1e-305, 0.5, 0.5 - 1e-305], (4, 1))
    init = sym.initial_params(o)
    with pytest.raises(ValueError, match="underflow.*frame 5 "):
        fit_left_to_right([o], init[0], init[1], bad)
    ref = sym.initial_hmm(o)
    ref.emissionprob_ = bad
    with pytest.raises(ValueError, match="underflow"):
        ref.fit(o.reshape(-1, 1))
    o[6] = 0
    _compare_from(sym, [o], np.tile([1e-200, 0.5, 0.5 - 1e-200], (4, 1)))


def test_lengths_around_the_block_match_hmmlearn():
    """Sequences that end on, just before and just after a normalised frame, one frame long, and
    shorter than the model, in one ragged batch."""
    from imitlab.baum_welch import BLOCK

    rng = np.random.default_rng(7)
    lengths = [1, 2, 3, BLOCK - 1, BLOCK, BLOCK + 1, 2 * BLOCK, 2 * BLOCK + 1, 3 * BLOCK + 5]
    seqs = [rng.integers(0, 4, size=n) for n in lengths]
    _compare(MotionSymbol(3, 4, n_iter=25, tol=1e-5), seqs)


def test_work_arrays_kept_between_fits_change_no_result():
    """The work arrays are kept per thread between fits: a small batch gives the same bits before
    and after a larger one, and in another thread."""
    import threading

    rng = np.random.default_rng(2)
    sym = MotionSymbol(6, 5, n_iter=15)
    small = [rng.integers(0, 5, size=n) for n in (30, 41)]
    large = [rng.integers(0, 5, size=n) for n in rng.integers(20, 90, size=20)]
    first = _batched(sym, small)
    _batched(sym, large)
    again = _batched(sym, small)
    other = {}
    th = threading.Thread(target=lambda: other.setdefault("res", _batched(sym, small)))
    th.start()
    th.join()
    for r in (again, other["res"]):
        np.testing.assert_array_equal(r.transmat, first.transmat)
        np.testing.assert_array_equal(r.emissionprob, first.emissionprob)
        for h, h0 in zip(r.history, first.history, strict=True):
            np.testing.assert_array_equal(h, h0)


def test_a_fit_does_not_depend_on_the_rest_of_the_batch(table2_sequences):
    """Each sequence's λ is the same to the bit alone, in a batch of its motion, and in the batch of
    every motion (and of ragged others): the sums over states run in one order whatever the batch
    holds, so a motion imitated alone (the CLI) and inside Table II's prefit learn the same λ."""
    seqs = list(table2_sequences)
    rng = np.random.default_rng(8)
    extra = [rng.integers(0, 10, n) for n in (30, 71, 56)]
    batch = fit_symbols([MotionSymbol() for _ in seqs + extra], seqs + extra)
    for k in (0, 7, len(seqs) // 2, len(seqs) - 1):
        alone = fit_symbols([MotionSymbol()], [seqs[k]])[0]
        assert np.array_equal(alone.transmat_, batch[k].transmat_)
        assert np.array_equal(alone.emissionprob_, batch[k].emissionprob_)
        assert np.array_equal(alone.history_, batch[k].history_)
