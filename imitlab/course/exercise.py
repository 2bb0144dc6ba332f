"""An exercise the course checks over its whole domain, not on one example.

An :class:`Exercise` is the learner's function held against the library's answer on inputs that
cover what the exercise is about (generated from a fixed seed, the edges always included: angles
beyond 90°, unequal stay probabilities, ties, long sequences), with a strict type for the result
(a count is an ``int``, an angle a ``float``).  When the answer is wrong, the feedback names the
mistake if it is a known one (:class:`Mistake`: the wrong answer's outputs on every input), else it
points to the idea (the equation, the concept) on the first input where the answer goes wrong.
Neither ever shows the answer's code or formula.

One exercise is one spec; :func:`checker` turns it into the ``check_…`` function a notebook calls,
and the tests and the teacher's edition read the same spec.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import DataError
from .feedback import Feedback, no, num, ok, vec
from .words import FIELDS

__all__ = ["Exercise", "Mistake", "Kind", "FLOAT", "INT", "STR", "FLOAT_ARRAY", "INT_ARRAY", "INDICES",
           "FLOAT_PAIR", "ARRAY_PAIR", "checker", "run", "SEED"]

#: The seed of every exercise's inputs: a check gives the same verdict every time.
SEED = 20261224


class Kind:
    """What an answer must be: ``read(x)`` gives the value, or a sentence saying why ``x`` is not one."""

    def __init__(self, name: str, read: Callable):
        self.name, self._read = name, read

    def read(self, x, what: str):
        try:
            return self._read(x, what)
        except (TypeError, ValueError, OverflowError):
            return None, f"{what} should be {self.name}, got {_type(x)}"


def _type(x) -> str:
    if isinstance(x, np.ndarray):
        return f"an array of {x.dtype} with shape {x.shape}"
    if isinstance(x, str):
        return f"the string {x!r}"
    return type(x).__name__ + ("" if x is None or isinstance(x, (list, tuple, dict)) else f" {num(x)}")


def _float(x, what):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (float, np.floating)):
        if isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.floating):
            return float(x), None
        return None, f"{what} should be a real number (a float), got {_type(x)}"
    return float(x), None


def _int(x, what):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
        return None, f"{what} should be a count, a whole number (an int), got {_type(x)}"
    return int(x), None


def _str(x, what):
    if not isinstance(x, str):
        return None, f"{what} should be a word (a str), got {_type(x)}"
    return x, None


def _array(integer: bool):
    def read(x, what):
        if isinstance(x, (str, dict, set)) or x is None or np.isscalar(x):
            return None, f"{what} should be an array, got {_type(x)}"
        a = np.asarray(x)
        if a.dtype == bool or not np.issubdtype(a.dtype, np.number):
            return None, f"{what} should be an array of numbers, got {_type(a)}"
        if integer and not np.issubdtype(a.dtype, np.integer):
            return None, f"{what} should be indices, whole numbers (an integer array), got {_type(a)}"
        return (a if integer else a.astype(float)), None
    return read


def _indices(x, what):
    a, bad = _array(True)(x, what)
    if bad is not None:
        return None, bad
    if a.ndim != 1:
        return None, f"{what} should be a flat list of indices, got shape {a.shape}"
    return sorted(int(i) for i in a), None


def _pair(element: Kind):
    def read(x, what):
        if not isinstance(x, (tuple, list)) or len(x) != 2:
            return None, f"{what} should be a pair of two values (a tuple), got {_type(x)}"
        out = []
        for part in x:
            v, bad = element.read(part, what)
            if bad is not None:
                return None, bad
            out.append(v)
        return tuple(out), None
    return read


FLOAT = Kind("a float", _float)
INT = Kind("an int", _int)
STR = Kind("a str", _str)
FLOAT_ARRAY = Kind("an array of numbers", _array(False))
INT_ARRAY = Kind("an integer array", _array(True))
INDICES = Kind("a list of indices", _indices)
FLOAT_PAIR = Kind("a pair of floats", _pair(Kind("a number", lambda x, w: _number(x, w))))
ARRAY_PAIR = Kind("a pair of arrays", _pair(FLOAT_ARRAY))


def _number(x, what):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
        return None, f"{what} should be numbers, got {_type(x)}"
    return float(x), None


@dataclass(frozen=True)
class Mistake:
    """A typical wrong answer (``fn``, written as a learner would) and what the feedback says about
    it: the mistake and where to look, never the answer.  ``name`` is the mistake's name in the
    course's words (:mod:`imitlab.course.words`), where its message is kept."""

    fn: Callable
    message: str
    name: str = ""


def same(got, want, atol: float = 1e-9, rtol: float = 1e-9) -> bool:
    """The default comparison: equal shapes and values within the tolerance (nan equals nan)."""
    if isinstance(want, tuple):
        return isinstance(got, tuple) and len(got) == len(want) and all(
            same(g, w, atol, rtol) for g, w in zip(got, want, strict=True))
    if isinstance(want, (str, list)):
        return got == want
    g, w = np.asarray(got), np.asarray(want)
    if g.shape != w.shape:
        return False
    with np.errstate(invalid="ignore"):
        return bool(np.allclose(g, w, atol=atol, rtol=rtol, equal_nan=True))


@dataclass(frozen=True)
class Exercise:
    """One exercise: the learner writes ``fn(*args)``; the library's ``reference`` is the answer.

    ``cases(rng)`` lists the inputs (tuples of arguments) the check tries; ``accept(args, got, want)``
    says whether an answer is right on one input (by default :func:`same` with ``atol``).  ``show``
    says an input in words for the feedback.  ``mistakes`` names the known wrong answers,
    ``{name: fn}``.

    What the feedback says is the exercise's entry in the course's words (:mod:`imitlab.course.words`,
    read when the exercise is made): ``what`` the answer is called, ``returns``, the ``hint`` when
    no :class:`Mistake` matches, ``passed`` (what a right answer hears) and each mistake's message.
    A value given here is used instead (a ``hint(args, got)`` that measures the answer is given here).
    """

    name: str
    kind: Kind
    reference: Callable
    cases: Callable[[np.random.Generator], list]
    show: Callable[[tuple], str]
    mistakes: Mapping | tuple = ()
    hint: str | Callable | None = None
    what: str | None = None
    passed: str | None = None
    returns: str | None = None
    atol: float = 1e-9
    rtol: float = 1e-9
    accept: Callable | None = None

    def __post_init__(self):
        from .words import WORDS_FILE, words_of

        words = words_of(self.name)
        for field in FIELDS:
            if getattr(self, field) is None:
                if field not in words and field != "returns":
                    raise DataError(f"exercise {self.name!r} has no {field!r}", source=WORDS_FILE)
                object.__setattr__(self, field, words.get(field, "the result"))
            elif field in words:  # the code's own (a hint that measures the answer): the words would be unread
                raise DataError(f"exercise {self.name!r}: its {field} is written in its code "
                                f"({type(self).__name__}({field}=...)), not in the words", source=WORDS_FILE)
        said = words.get("mistakes", {})
        if not isinstance(self.mistakes, Mapping):
            if said:
                raise DataError(f"exercise {self.name!r}: its mistakes have no names in its code, so the "
                                f"words' mistakes {sorted(said)} would be unread", source=WORDS_FILE)
        else:
            unsaid, unknown = sorted(set(self.mistakes) - set(said)), sorted(set(said) - set(self.mistakes))
            if unsaid or unknown:
                sides = ([f"{unsaid} are not in the words"] if unsaid else []) + (
                    [f"{unknown} are not in the code"] if unknown else [])
                raise DataError(f"exercise {self.name!r}: the mistakes {' and '.join(sides)}", source=WORDS_FILE)
            known = tuple(Mistake(fn, said[key], key) for key, fn in self.mistakes.items())
            object.__setattr__(self, "mistakes", known)

    def inputs(self, seed: int = SEED) -> list:
        """The check's inputs (the same for the same seed)."""
        return list(self.cases(np.random.default_rng(seed)))

    def wants(self, inputs=None) -> list:
        """The reference's answer on each input (default :meth:`inputs`)."""
        return [self.reference(*_copy(a)) for a in (self.inputs() if inputs is None else inputs)]

    def right(self, args, got, want) -> bool:
        if self.accept is not None:
            return bool(self.accept(args, got, want))
        return same(got, want, self.atol, self.rtol)


def _copy(args):
    return tuple(a.copy() if isinstance(a, (np.ndarray, list, dict)) else a for a in args)


def run(fn, args, ex: Exercise):
    """``fn(*args)`` read as the exercise's kind: (value, None) or (None, feedback sentence)."""
    try:
        with np.errstate(all="ignore"):
            got = fn(*_copy(args))
    except Exception as exc:  # noqa: BLE001 - the learner's code may raise anything
        return None, f"for {ex.show(args)} your function raised {type(exc).__name__}: {exc}"
    if got is None:
        return None, f"your function returns None: end it with return {ex.returns}"
    return ex.kind.read(got, ex.what)


def _outputs(fn, ex: Exercise, inputs):
    out = []
    for args in inputs:
        v, bad = run(fn, args, ex)
        if bad is not None:
            return None
        out.append(v)
    return out


def _diagnose(got: list, ex: Exercise, inputs) -> str | None:
    """The message of the known mistake whose outputs are the learner's on every input."""
    for m in ex.mistakes:
        theirs = _outputs(m.fn, ex, inputs)
        if theirs is not None and all(same(g, t, ex.atol, ex.rtol) for g, t in zip(got, theirs, strict=True)):
            return m.message
    return None


def _raw(fn, inputs):
    """``fn``'s outputs on every input as plain values (no type read), or None if it raises."""
    out = []
    for args in inputs:
        try:
            with np.errstate(all="ignore"):
                out.append(fn(*_copy(args)))
        except Exception:  # noqa: BLE001
            return None
    return out


def _loosely_same(a, b) -> bool:
    try:
        return same(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    except (TypeError, ValueError):
        return False


def _diagnose_type(fn, ex: Exercise, inputs) -> str | None:
    """A known mistake in the wrong type (element angles where indices are asked, say)."""
    got = _raw(fn, inputs)
    if got is None:
        return None
    for m in ex.mistakes:
        theirs = _raw(m.fn, inputs)
        if theirs is not None and all(_loosely_same(g, t) for g, t in zip(got, theirs, strict=True)):
            return m.message
    return None


def _shown(v) -> str:
    if isinstance(v, tuple):
        return "(" + ", ".join(_shown(x) for x in v) + ")"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, np.ndarray) and v.ndim == 0:
        return num(float(v), 6)
    if isinstance(v, list) or (isinstance(v, np.ndarray) and v.size <= 8):
        return vec(v, 4) if len(v) else "[]"
    if isinstance(v, np.ndarray):
        return f"an array of shape {v.shape}"
    return num(v, 6)


def _count(shape) -> str:
    if len(shape) == 1:
        return f"{shape[0]} value{'s' if shape[0] != 1 else ''} (shape {shape})"
    return f"shape {shape}"


def check(fn, ex: Exercise) -> Feedback:
    """The verdict on the learner's ``fn`` over every input of ``ex``."""
    if not callable(fn):
        return no(f"pass your function itself (its name, without brackets), got {_type(fn)}")
    got, first_wrong = [], None
    inputs = ex.inputs()  # made once per check (an exercise object keeps no state)
    for args, want in zip(inputs, ex.wants(inputs), strict=True):
        v, bad = run(fn, args, ex)
        if bad is not None:
            return no(_diagnose_type(fn, ex, inputs) or bad)
        got.append(v)
        if first_wrong is None and not ex.right(args, v, want):
            first_wrong = (args, v)
    if first_wrong is None:
        return ok(ex.passed)
    known = _diagnose(got, ex, inputs)
    if known is not None:
        return no(known)
    args, v = first_wrong
    want = np.asarray(ex.reference(*_copy(args))) if ex.kind in (FLOAT_ARRAY, INT_ARRAY) else None
    if want is not None and np.shape(v) != want.shape:
        return no(f"for {ex.show(args)} {ex.what} should have {_count(want.shape)}, got shape {np.shape(v)}")
    if callable(ex.hint):  # a diagnosis that measures the answer (the squat's tilt, say)
        return no(ex.hint(args, v))
    return no(f"for {ex.show(args)} you get {_shown(v)}, which is not right. {ex.hint}")


def checker(ex: Exercise) -> Callable[..., Feedback]:
    """The ``check_…`` function of ``ex``, as a notebook calls it: ``check(fn) -> Feedback``."""

    def check_fn(fn) -> Feedback:
        return check(fn, ex)

    check_fn.__name__ = f"check_{ex.name}"
    check_fn.__qualname__ = check_fn.__name__
    check_fn.exercise = ex
    check_fn.__doc__ = f"Check ``{ex.name}`` ({ex.what}) on every input of the exercise's domain."
    return check_fn
