import logging

import numpy as np
import pytest
from hmmlearn.hmm import CategoricalHMM

from imitlab.elements import element_angles, quantise
from imitlab.symbols import MotionSymbol


def wave(T=60, periods=2.0, lo=-5, hi=190, nq=10, amp=1.0, phase=0.0):
    t = np.arange(T) / T
    x = 90 + amp * 85 * np.sin(2 * np.pi * periods * t + phase)
    return quantise(x, lo, hi, nq)


@pytest.fixture(scope="module")
def fitted():
    return MotionSymbol(20, 10, random_state=0).fit(wave())


def test_left_to_right_zeros_survive_training(fitted):
    A = fitted.transmat_
    i, j = np.indices(A.shape)
    assert np.all(A[(j != i) & (j != i + 1)] == 0)
    assert np.all(fitted.startprob_ == np.eye(20)[0])
    np.testing.assert_allclose(A.sum(1), 1)
    np.testing.assert_allclose(fitted.emissionprob_.sum(1), 1)
    assert fitted.emissionprob_.shape == (20, 10)


def test_own_sequence_scores_higher_than_another_motion(fitted):
    own = fitted.score(wave())
    other = fitted.score(wave(periods=5.0, phase=1.0))
    assert own > other + 50


def test_unseen_symbol_scores_finitely(fitted):
    o = wave().copy()
    o[10:15] = 9 if o[10] < 5 else 0
    assert np.isfinite(fitted.score(o))
    assert np.isfinite(fitted.score(np.full(60, 9)))


def test_viterbi_matches_hmmlearn(fitted):
    o = wave(periods=1.7)
    ref = CategoricalHMM(20, n_features=10)
    ref.startprob_, ref.transmat_, ref.emissionprob_ = fitted.startprob_, fitted.transmat_, fitted.emissionprob_
    lp, states = ref.decode(o.reshape(-1, 1), algorithm="viterbi")
    lp2, states2 = fitted.decode(o)
    assert lp2 == pytest.approx(lp)
    assert np.array_equal(states, states2)


def test_complete_pass_ends_in_last_state(fitted):
    lp, states = fitted.decode(np.full(60, 3), complete_pass=True)
    assert states[-1] == 19
    assert lp <= fitted.score(np.full(60, 3))
    assert np.all(np.diff(states) >= 0) and np.all(np.diff(states) <= 1)


def test_expected_elements_within_range(fitted):
    levels = element_angles(-5, 190, 10)
    _, states = fitted.decode(wave())
    E = fitted.expected_elements(states, levels)
    assert E.shape == (60,)
    assert np.all(E >= -5) and np.all(E <= 190)


def test_same_random_state_identical():
    a = MotionSymbol(random_state=7).fit(wave(periods=3))
    b = MotionSymbol(random_state=7).fit(wave(periods=3))
    np.testing.assert_array_equal(a.transmat_, b.transmat_)
    np.testing.assert_array_equal(a.emissionprob_, b.emissionprob_)


def test_constant_sequence_fits(caplog):
    s = MotionSymbol().fit(np.full(40, 4))
    assert np.isfinite(s.score(np.full(40, 4)))
    assert s.score(np.full(40, 4)) > s.score(np.full(40, 5))


def test_bad_input():
    with pytest.raises(ValueError, match="at least 20 frames"):
        MotionSymbol().fit(np.zeros(10, int))
    with pytest.raises(ValueError, match="0 … 9"):
        MotionSymbol().fit(np.full(30, 10))
    with pytest.raises(ValueError, match="1-D"):
        MotionSymbol().fit(np.zeros((30, 2), int))
    with pytest.raises(RuntimeError, match="not fitted"):
        MotionSymbol().score(np.zeros(30, int))
    with pytest.raises(ValueError, match="emission_floor"):
        MotionSymbol(emission_floor=0.5)


def test_hmmlearn_degenerate_warning_is_replaced(caplog):
    import imitlab.symbols as sym
    sym._said_degenerate = False
    with caplog.at_level(logging.INFO):
        MotionSymbol().fit(wave(T=40))
        MotionSymbol().fit(wave(T=41))
    msgs = [r.getMessage() for r in caplog.records]
    assert not any("degenerate solution" in m for m in msgs)
    assert sum("free parameters" in m for m in msgs) == 1


@pytest.mark.parametrize("complete_pass", [False, True])
def test_batched_viterbi_equals_one_by_one(complete_pass):
    from imitlab.symbols import decode_many

    syms = [MotionSymbol(20, 10, random_state=0).fit(wave(periods=p, phase=ph))
            for p, ph in ((1.0, 0.0), (2.0, 0.5), (3.0, 1.0))]
    obs = np.stack([wave(periods=2.0), wave(periods=1.0, amp=0.5), wave(periods=4.0, phase=2.0)])
    lp, paths = decode_many(syms, obs, complete_pass=complete_pass)
    for s, o, l_b, p_b in zip(syms, obs, lp, paths, strict=True):
        l1, p1 = s.decode(o, complete_pass=complete_pass)
        assert l1 == l_b
        np.testing.assert_array_equal(p1, p_b)
    with pytest.raises(ValueError, match="one sequence per symbol"):
        decode_many(syms, obs[:2])


def test_soft_emissions_share_only_where_the_angle_was_near_an_edge():
    """fit(obs, weights): a state that saw a joint moving through an element's edge also emits the
    neighbour; a state that saw it still mid-element emits only its element (the floor elsewhere)."""
    from imitlab.elements import element_weights, quantise
    lo, hi, n = -5.0, 190.6, 10
    pos = np.concatenate([np.full(30, 16.7), np.linspace(16.7, 60.0, 15), np.full(30, 60.2)])
    O = quantise(pos, lo, hi, n)
    plain = MotionSymbol(5, n).fit(O)
    soft = MotionSymbol(5, n).fit(O, weights=element_weights(pos, lo, hi, n, dt=0.1, blur_deg=0.5))
    first, last = soft.emissionprob_[0], soft.emissionprob_[-1]
    assert first[1] > 0.98 and last[3] > 0.98  # still, mid-element: (almost) no sharing
    assert first[0] < 0.01 and first[2] < 0.02
    moving = soft.emissionprob_[1:-1]
    assert (moving > 1e-3).sum() > (plain.emissionprob_[1:-1] > 1e-3).sum()  # the ramp's states share
    np.testing.assert_allclose(soft.emissionprob_.sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="weights"):
        MotionSymbol(5, n).fit(O, weights=np.ones((len(O), n + 1)))


def test_batched_posteriors_equal_hmmlearns():
    """symbols.posteriors (the soft M-step's γ) is hmmlearn's predict_proba, for several symbols at once."""
    from imitlab.symbols import posteriors
    rng = np.random.default_rng(3)
    seqs = [rng.integers(0, 10, 56), rng.integers(0, 10, 56), rng.integers(0, 10, 40)]
    syms = [MotionSymbol(20, 10).fit(o) for o in seqs]
    for s, o, g in zip(syms, seqs, posteriors(syms, seqs), strict=True):
        h = CategoricalHMM(n_components=20, n_features=10, init_params="", params="")
        h.startprob_, h.transmat_, h.emissionprob_ = s.startprob_, s.transmat_, s.emissionprob_
        np.testing.assert_allclose(g, h.predict_proba(o.reshape(-1, 1)), atol=1e-10)


def test_left_to_right_posteriors_equal_the_full_matrix_product():
    """posteriors' two-diagonal recursion equals the general one (any A), and an A that is not
    left-to-right takes the general one."""
    from imitlab.symbols import _posteriors_dense, _posteriors_left_to_right, posteriors

    rng = np.random.default_rng(5)
    G, N, Q, T = 6, 7, 5, 30
    stay = rng.uniform(0.2, 0.9, (G, N))
    stay[:, -1] = 1.0
    A = np.zeros((G, N, N))
    idx = np.arange(N)
    A[:, idx, idx] = stay
    A[:, idx[:-1], idx[:-1] + 1] = 1 - stay[:, :-1]
    E = rng.dirichlet(np.ones(Q), size=(G, N))
    pi = np.tile(np.eye(N)[0], (G, 1))
    O = rng.integers(0, Q, (G, T))
    Bt = np.ascontiguousarray(np.take_along_axis(E, O[:, None, :], axis=2).transpose(2, 1, 0))
    fast = _posteriors_left_to_right(pi, stay.T.copy(), (1 - stay[:, :-1]).T.copy(), Bt)
    assert np.allclose(fast, _posteriors_dense(pi, A, Bt), rtol=0, atol=1e-12)
    assert np.allclose(fast.sum(axis=1), 1)
    syms = []
    for g in range(G):
        s = MotionSymbol(N, Q)
        s.startprob_, s.transmat_, s.emissionprob_ = pi[g], A[g].copy(), E[g]
        s.transmat_[0, 2] = 0.1  # not left-to-right: a skip
        s.transmat_[0] /= s.transmat_[0].sum()
        syms.append(s)
    got = posteriors(syms, list(O))
    Aj = np.stack([s.transmat_ for s in syms])
    want = _posteriors_dense(pi, Aj, Bt)
    for g in range(G):
        assert np.allclose(got[g], want[:, :, g], atol=1e-12)


def test_viterbi_logs_follow_the_arrays_they_were_made_from():
    """decode_many reads each λ's logarithms made once; replacing an array (soften does) remakes them,
    and a bad batch is refused with the one-row message."""
    from imitlab.symbols import decode_many

    rng = np.random.default_rng(4)
    o = rng.integers(0, 10, 56)
    s = MotionSymbol(20, 10).fit(o)
    lp0, path0 = decode_many([s], o[None])
    assert lp0[0] == s.score(o) and np.array_equal(path0[0], s.decode(o)[1])
    s.emissionprob_ = np.full((20, 10), 0.1)  # a new array: new logarithms
    lp1, _ = decode_many([s], o[None])
    assert lp1[0] != lp0[0] and lp1[0] == pytest.approx(s.score(o))
    with pytest.raises(ValueError, match=r"in 0 … 9, got 10 … 10"):
        decode_many([s, s], np.stack([o, np.full(56, 10)]))
    with pytest.raises(ValueError, match="integer symbols"):
        decode_many([s], np.full((1, 56), 0.5))
    with pytest.raises(RuntimeError, match="not fitted"):
        decode_many([MotionSymbol(20, 10)], o[None])
