"""What a check returns: :class:`Feedback`, shown in a notebook as a coloured verdict.

A message says what is wrong and where to look, never the solution; numbers in it are plain
(``-0.7071``, not ``np.float64(-0.7071067811865476)``).
"""

from __future__ import annotations

import html
from dataclasses import dataclass

import numpy as np

__all__ = ["Feedback", "num", "vec"]


@dataclass
class Feedback:
    """The outcome of a check: ``passed`` and a message for the learner."""

    passed: bool
    message: str

    def __bool__(self) -> bool:
        return self.passed

    def __repr__(self) -> str:
        return ("✔ " if self.passed else "✘ ") + self.message

    def _repr_html_(self) -> str:
        colour, mark = ("#1a7f37", "✔ Correct.") if self.passed else ("#b35900", "✘ Not yet.")
        return (f'<div style="border-left:4px solid {colour};padding:4px 10px;margin:4px 0">'
                f'<b style="color:{colour}">{mark}</b> {html.escape(self.message)}</div>')


def num(x, digits: int = 4) -> str:
    """A number as a learner reads it: ``0.7071``, ``282``, ``-inf``; anything else as ``str``."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:.{digits}g}"


def vec(x, digits: int = 4) -> str:
    """A vector as ``(0, -0.7071, 0.7071)``, an array of any shape as nested brackets of plain numbers."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return num(a, digits)
    if a.ndim == 1:
        return "(" + ", ".join(num(v, digits) for v in a) + ")"
    return "[" + ", ".join(vec(row, digits) for row in a) + "]"


def ok(msg: str) -> Feedback:
    return Feedback(True, msg)


def no(msg: str) -> Feedback:
    return Feedback(False, msg)


def call(fn, *args, returns: str | None = None):
    """Run the learner's function; an exception becomes feedback, not a traceback.

    With ``returns`` (the name its ``return`` should give back), a ``None`` result is feedback too.
    """
    if not callable(fn):
        return None, no(f"pass your function itself (its name, without brackets), got {type(fn).__name__}")
    try:
        got = fn(*args)
    except Exception as exc:  # noqa: BLE001 - the learner's code may raise anything
        return None, no(f"your function raised {type(exc).__name__}: {exc}")
    if returns is not None and got is None:
        return None, no(f"your function returns None: end it with return {returns}")
    return got, None


def call_float(fn, *args, what: str, returns: str):
    """Run the learner's function and read its result as one float (inf and nan included: the check
    says what they mean), or the feedback that says why not."""
    got, bad = call(fn, *args, returns=returns)
    if bad is not None:
        return None, bad
    try:
        return float(got), None
    except (TypeError, ValueError):
        return None, no(f"{what} is one number, got {type(got).__name__}")


def call_number(fn, *args, what: str):
    """Run the learner's function and read its result with :func:`number` (a finite float)."""
    got, bad = call(fn, *args)
    return (None, bad) if bad is not None else number(got, what)


def call_array(fn, *args, what: str, shape: tuple | None = None):
    """Run the learner's function and read its result with :func:`array`."""
    got, bad = call(fn, *args)
    return (None, bad) if bad is not None else array(got, what, shape)


def number(x, what: str):
    """``x`` as a finite float, or the feedback that says why it is not one."""
    if x is None:
        return None, no(f"{what} is still None: replace the None with your code")
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None, no(f"{what} should be a number, got {type(x).__name__} {x!r}")
    if not np.isfinite(v):
        return None, no(f"{what} should be a finite number, got {num(v)}")
    return v, None


def array(x, what: str, shape: tuple | None = None):
    """``x`` as a float array (of ``shape`` if given), or the feedback that says why not."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return None, no(f"{what} should be an array of numbers, got {type(x).__name__}")
    if shape is not None and a.shape != shape:
        return None, no(f"{what}: expected shape {shape}, got {a.shape}")
    return a, None
