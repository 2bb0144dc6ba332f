"""Values computed once and kept: one explicit cache, owned by whoever makes it.

Much of the work of imitation repeats: every motion of one length shares the DMP's regression tables,
every ξ modified from one learned ξ shares its forced response over a period, a λ fitted to one element
vector is the same λ whoever asks.  imitlab keeps such values in a :class:`Memo`, an object that its
owner makes and can :meth:`~Memo.clear`:

* an :class:`~imitlab.imitator.Imitator` owns one (``Imitator(cache=...)`` shares it between
  Imitators, as the order search does); the notebook panels own theirs;
* keys are contents (numbers, strings, the bytes of arrays), never ``id()`` of an object;
* a pure function deep in the library (:func:`imitlab.dmp.rollout`, …) asks :func:`lookup`, which
  reads the memo of the owner whose work is running (:func:`using`: a :mod:`contextvars` scope, like
  :func:`numpy.errstate`) and, with none, simply computes.  The results are the same either way, to
  the bit: a memo changes only the time.

No module keeps a cache of its own.
"""

from __future__ import annotations

import contextlib
import contextvars
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable

from .errors import ConfigError

__all__ = ["Memo", "using", "lookup", "current"]

#: Values a :class:`Memo` keeps by default before the least recently used goes.
DEFAULT_SIZE = 4096


_MISSING = object()  # what find gives for a key it does not hold (None may be a kept value)


class Memo:
    """A bounded store of computed values, keyed by content; thread-safe.

    Parameters
    ----------
    maxsize : int, optional
        Values kept; beyond it the least recently used is dropped.

    Examples
    --------
    >>> memo = Memo()
    >>> memo.get(("square", 3), lambda: 9)
    9
    >>> memo.info()["misses"], memo.get(("square", 3), lambda: 0), memo.info()["hits"]
    (1, 9, 1)
    >>> memo.clear(); len(memo)
    0
    """

    def __init__(self, maxsize: int = DEFAULT_SIZE):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
            raise ConfigError(f"maxsize must be an integer >= 1, got {maxsize!r}")
        self.maxsize = maxsize
        self._values: OrderedDict = OrderedDict()
        self._lock = threading.RLock()
        self._hits = self._misses = 0

    def get(self, key: Hashable, make: Callable[[], object]):
        """The value kept under ``key``, or ``make()`` kept under it."""
        found = self.find(key, _MISSING)
        if found is not _MISSING:
            return found
        value = make()  # outside the lock: a value may be made from other kept values
        self.put(key, value)
        return value

    def find(self, key: Hashable, default=None):
        """The value kept under ``key`` (counted as a hit), or ``default`` (not counted)."""
        with self._lock:
            value = self._values.get(key, _MISSING)
            if value is _MISSING:
                return default
            self._values.move_to_end(key)
            self._hits += 1
            return value

    def put(self, key: Hashable, value) -> None:
        """Keep ``value`` under ``key`` (a value made in a batch with others)."""
        with self._lock:
            self._misses += 1
            self._values[key] = value
            self._values.move_to_end(key)
            while len(self._values) > self.maxsize:
                self._values.popitem(last=False)

    def clear(self) -> None:
        """Forget every value (and the counts)."""
        with self._lock:
            self._values.clear()
            self._hits = self._misses = 0

    def info(self) -> dict:
        """``{"hits", "misses", "size", "maxsize"}``: how much the memo saved."""
        with self._lock:
            return {"hits": self._hits, "misses": self._misses, "size": len(self._values), "maxsize": self.maxsize}

    def __len__(self) -> int:
        return len(self._values)

    # a copy (``copy.deepcopy`` of an Imitator, a pickle to a worker process) keeps the values, which are
    # never changed once kept, and gets a lock of its own
    def __getstate__(self) -> dict:
        with self._lock:
            return {"maxsize": self.maxsize, "values": OrderedDict(self._values)}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["maxsize"])
        self._values.update(state["values"])

    def __deepcopy__(self, memodict) -> Memo:
        new = Memo.__new__(Memo)
        new.__setstate__(self.__getstate__())
        return new

    def __repr__(self) -> str:
        i = self.info()
        return f"Memo(size={i['size']}, maxsize={i['maxsize']}, hits={i['hits']}, misses={i['misses']})"


_CURRENT: contextvars.ContextVar = contextvars.ContextVar("imitlab_memo", default=None)


@contextlib.contextmanager
def using(memo: Memo | None):
    """Within the block, :func:`lookup` keeps its values in ``memo`` (None: keeps nothing)."""
    token = _CURRENT.set(memo)
    try:
        yield memo
    finally:
        _CURRENT.reset(token)


def current() -> Memo | None:
    """The memo of the work now running (:func:`using`), or None."""
    return _CURRENT.get()


def lookup(key: Hashable, make: Callable[[], object]):
    """``make()``, kept in the running owner's memo under ``key`` if there is one."""
    memo = _CURRENT.get()
    return make() if memo is None else memo.get(key, make)
