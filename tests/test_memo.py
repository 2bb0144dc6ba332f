"""imitlab.memo: one kind of cache, owned, keyed by content; results are the same with or without one."""

import copy
import pickle
import threading

import numpy as np
import pytest

from imitlab.dmp import fit_primitives, rollout
from imitlab.errors import ConfigError
from imitlab.imitator import Imitator
from imitlab.memo import Memo, current, lookup, using


def test_a_memo_keeps_by_key_drops_the_oldest_and_forgets_on_clear():
    m = Memo(maxsize=2)
    calls = []
    make = lambda v: (lambda: calls.append(v) or v)  # noqa: E731
    assert m.get("a", make(1)) == 1 and m.get("a", make(99)) == 1 and calls == [1]
    m.get("b", make(2))
    m.get("a", make(99))  # a is now the most recently used
    m.get("c", make(3))  # b goes
    assert m.find("b") is None and m.find("a") == 1 and m.find("c") == 3
    m.clear()
    assert len(m) == 0 and m.info()["hits"] == 0 and m.get("a", make(5)) == 5
    with pytest.raises(ConfigError, match="maxsize"):
        Memo(maxsize=0)


def test_lookup_uses_the_running_owners_memo_only():
    m = Memo()
    assert current() is None and lookup("k", lambda: 1) == 1 and len(m) == 0
    with using(m):
        assert current() is m and lookup("k", lambda: 2) == 2 and lookup("k", lambda: 3) == 2
        with using(None):
            assert lookup("k", lambda: 4) == 4
    assert current() is None and m.find("k") == 2
    seen = []
    t = threading.Thread(target=lambda: seen.append(current()))
    with using(m):
        t.start()
        t.join()
    assert seen == [None]  # another thread does not read this owner's memo


def test_a_rollout_is_the_same_with_a_memo_without_one_and_from_it(M):
    A = M["A"]
    dt = 1.0 / A.rate_hz
    plain = rollout(fit_primitives(A.q, dt), len(A), dt)
    m = Memo()
    with using(m):
        first = rollout(fit_primitives(A.q, dt), len(A), dt)
        again = rollout(fit_primitives(A.q, dt), len(A), dt)
    np.testing.assert_array_equal(plain, first)
    np.testing.assert_array_equal(first, again)
    assert m.info()["hits"] > 0


def test_an_imitator_owns_its_memo_and_shares_it_when_asked(M):
    a = Imitator()
    ra = a.imitate(M["A"], "A")
    b = Imitator(cache=a.cache)
    rb = b.imitate(M["A"], "A")
    assert b.cache is a.cache and Imitator().cache is not a.cache
    np.testing.assert_array_equal(ra.motion.q, rb.motion.q)
    a.cache.clear()
    np.testing.assert_array_equal(Imitator(cache=a.cache).imitate(M["A"], "A").motion.q, ra.motion.q)
    with pytest.raises(ConfigError, match="Memo"):
        Imitator(cache={})


def test_an_imitator_with_its_memo_copies_and_pickles(M):
    im = Imitator()
    im.imitate(M["B"], "B")
    twin = copy.deepcopy(im)
    assert twin.cache is not im.cache and len(twin.cache) == len(im.cache)
    np.testing.assert_array_equal(twin.imitate(M["G"], "G").motion.q, im.imitate(M["G"], "G").motion.q)
    back = pickle.loads(pickle.dumps(im.cache))
    assert len(back) == len(im.cache) and back.get("new", lambda: 7) == 7
