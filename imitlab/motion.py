"""The Motion type: a named, time-stamped joint trajectory in degrees, and its CSV format.

A :class:`Motion` holds times ``t`` in seconds, shape (T,), sampled at a regular rate, and angles
``q`` in degrees, shape (T, n_joints), time-major, with one column per joint of ``joint_names``
(a subset of :data:`imitlab.JOINT_NAMES`, in any order).

CSV format (``data/motions/README.md``): a header ``time_s,<joint>,<joint>,...`` then one row per
frame, comma-separated, '.' decimal point, UTF-8 (a BOM is accepted).  Lines end with LF, CRLF or
CR; numbers are plain ASCII decimals (``-1.5``, ``2e-3``), so ``1_0.5`` or full-width digits are
errors, not numbers.

Size limits (checked before anything large is allocated): a motion lasts at most
:data:`MAX_DURATION_S` seconds and has at most :data:`MAX_FRAMES` frames; a CSV file is at most
:data:`MAX_CSV_BYTES` bytes.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from .errors import ConfigError, FormatError
from .joints import JOINT_NAMES, limit_arrays, mirror_partner, mirror_sign
from .paths import write_atomic

__all__ = ["Motion", "MotionFormatError", "load_motion", "MAX_DURATION_S", "MAX_FRAMES", "MAX_CSV_BYTES"]

#: Relative jitter allowed between consecutive time steps before the sampling counts as irregular.
RATE_TOLERANCE = 0.01
#: Longest motion accepted, in seconds (the longest Kondo scenario, demo_all, lasts 90 s).
MAX_DURATION_S = 600.0
#: Most frames accepted (10 minutes at 333 Hz); a (T, 17) float array of this size takes 27 MB.
MAX_FRAMES = 200_000
#: Largest CSV file accepted, in bytes.
MAX_CSV_BYTES = 128 * 1024 * 1024

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def parse_number(text: str) -> float:
    """A plain ASCII decimal number (``-1.5``, ``2e-3``, ``nan``, ``inf``) as a float.

    Python's ``float`` also reads ``1_0.5`` as 10.5 and full-width or other Unicode digits; a data
    file with those is wrong, so they raise ValueError here.  Spaces and tabs around the number
    are allowed.
    """
    s = text.strip(" \t")
    if _NUMBER.fullmatch(s) or _NONFINITE.fullmatch(s):
        return float(s)
    raise ConfigError(f"not a number: {text!r}")


def _check_size(n_frames, duration, source=None):
    if n_frames > MAX_FRAMES:
        raise MotionFormatError(f"{n_frames} frames: more than the {MAX_FRAMES} a motion may have",
                                source=source)
    if duration > MAX_DURATION_S:
        raise MotionFormatError(f"lasts {duration:.6g} s: longer than the {MAX_DURATION_S:g} s a motion may last",
                                source=source)


class MotionFormatError(FormatError):
    """Bad motion data; the message names the source, and where known the line and the column."""


def _check_names(names, source=None):
    seen = {}
    for i, n in enumerate(names):
        col = f"{i + 2} ({n!r})" if source is not None else repr(n)
        if n not in JOINT_NAMES:
            raise MotionFormatError(f"unknown joint {n!r}; KHR-2HV joints are {list(JOINT_NAMES)}",
                                    source=source, line=1 if source else None, column=col)
        if n in seen:
            raise MotionFormatError(f"duplicate joint column {n!r}", source=source,
                                    line=1 if source else None, column=col)
        seen[n] = i


def _line(first_line, k):
    """File line of row k: ``first_line`` is the first row's line, or every row's line."""
    return int(first_line[k]) if isinstance(first_line, (list, tuple, np.ndarray)) else first_line + k


def _check_times(t, source=None, first_line=2):
    if len(t) < 2:
        raise MotionFormatError(f"a motion needs at least 2 frames, got {len(t)}", source=source)
    _check_size(len(t), float(t[-1] - t[0]), source)
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise MotionFormatError(f"times must increase: {t[k]:.6g} s follows {t[k - 1]:.6g} s",
                                source=source, line=_line(first_line, k) if source else None, column="time_s")
    step = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - step) > RATE_TOLERANCE * step)
    if off.size:
        k = int(off[0]) + 1
        raise MotionFormatError(
            f"irregular sampling: step {dt[k - 1]:.6g} s at {t[k]:.6g} s, expected {step:.6g} s "
            "(resample the motion to a constant rate)",
            source=source, line=_line(first_line, k) if source else None, column="time_s")


def _check_range(q, names, clip, source=None, first_line=2):
    lo, hi = limit_arrays(names)
    if clip:
        return np.clip(q, lo, hi)
    out = (q < lo) | (q > hi)
    if out.any():
        r, c = (int(x[0]) for x in np.nonzero(out))
        n = names[c]
        raise MotionFormatError(
            f"{n} = {q[r, c]:.4g} deg is outside the joint's range [{lo[c]:.4g}, {hi[c]:.4g}] "
            "(pass clip=True to clip)",
            source=source, line=_line(first_line, r) if source else None,
            column=f"{c + 2} ({n!r})" if source else None)
    return q


class Motion:
    """A named joint trajectory, time-major, in degrees.

    Parameters
    ----------
    name : str
        Label, e.g. ``"A"`` or a file stem.
    t : array_like, shape (T,)
        Times in seconds, strictly increasing at a regular step.
    q : array_like, shape (T, n_joints)
        Joint angles in degrees.
    joint_names : sequence of str, optional
        Column names, KHR-2HV joints without repeats; default all 17 in model order.
    clip : bool
        Clip angles outside the joints' ranges instead of raising.

    Attributes
    ----------
    name, t, q, joint_names, rate_hz

    Raises
    ------
    MotionFormatError
        On wrong shapes, NaN or infinity, unknown or repeated joints, fewer than 2 frames,
        non-increasing or irregular times, or angles outside a joint's range.
    """

    def __init__(self, name, t, q, joint_names=JOINT_NAMES, *, clip: bool = False, _source=None):
        try:
            t = np.array(t, dtype=float).reshape(-1)
            q = np.array(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise MotionFormatError(f"t and q must be arrays of numbers: {exc}", source=_source) from None
        names = tuple(joint_names)
        if q.ndim == 1:
            q = q[:, None]
        if q.ndim != 2 or q.shape != (len(t), len(names)):
            raise MotionFormatError(
                f"q must have shape (T, n_joints) = ({len(t)}, {len(names)}), got {q.shape}", source=_source)
        _check_names(names)
        if len(t) > MAX_FRAMES:
            _check_size(len(t), 0.0, _source)
        if not np.all(np.isfinite(t)):
            raise MotionFormatError("times contain NaN or infinity", source=_source)
        bad = ~np.isfinite(q)
        if bad.any():
            r, c = (int(x[0]) for x in np.nonzero(bad))
            raise MotionFormatError(f"{names[c]} is {q[r, c]} at frame {r} (t = {t[r]:.4g} s)", source=_source)
        _check_times(t, _source)
        q = _check_range(q, names, clip)
        self.name = str(name)
        self.t = t
        self.q = q
        self.joint_names = names
        self.t.setflags(write=False)
        self.q.setflags(write=False)

    # -- basic properties -------------------------------------------------------------------------
    @property
    def rate_hz(self) -> float:
        """Sample rate in Hz."""
        return (len(self.t) - 1) / (self.t[-1] - self.t[0])

    @property
    def duration(self) -> float:
        """t[-1] - t[0] in seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def n_frames(self) -> int:
        return len(self.t)

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return (f"Motion({self.name!r}, {len(self)} frames, {self.duration:.2f} s at {self.rate_hz:.4g} Hz, "
                f"{len(self.joint_names)} joints)")

    def __eq__(self, other) -> bool:
        return (isinstance(other, Motion) and self.name == other.name
                and self.joint_names == other.joint_names
                and np.array_equal(self.t, other.t) and np.array_equal(self.q, other.q))

    __hash__ = None

    def column(self, joint: str) -> np.ndarray:
        """Angles of one joint in degrees, shape (T,)."""
        if joint not in self.joint_names:
            raise KeyError(f"motion {self.name!r} has no joint {joint!r}; it has {list(self.joint_names)}")
        return self.q[:, self.joint_names.index(joint)]

    def full(self) -> np.ndarray:
        """(T, 17) angles in JOINT_NAMES order; joints this motion lacks are 0 (the zero pose)."""
        out = np.zeros((len(self), len(JOINT_NAMES)))
        for i, n in enumerate(self.joint_names):
            out[:, JOINT_NAMES.index(n)] = self.q[:, i]
        return out

    # -- transformations --------------------------------------------------------------------------
    def copy(self, *, name=None, t=None, q=None, joint_names=None) -> Motion:
        """A new Motion with some fields replaced (validated again)."""
        return Motion(self.name if name is None else name, self.t if t is None else t,
                      self.q if q is None else q, self.joint_names if joint_names is None else joint_names)

    def resample(self, rate_hz: float) -> Motion:
        """Linear interpolation onto a regular grid at ``rate_hz`` starting at ``t[0]``."""
        if not (rate_hz > 0 and math.isfinite(rate_hz)):
            raise ConfigError(f"rate_hz must be a positive number, got {rate_hz!r}")
        n_float = self.duration * rate_hz
        if n_float + 1 > MAX_FRAMES:
            raise MotionFormatError(f"{self.duration:.4g} s at {rate_hz:g} Hz gives {n_float + 1:.0f} frames: "
                                    f"more than the {MAX_FRAMES} a motion may have")
        n = int(math.floor(n_float + 1e-9)) + 1
        if n < 2:
            raise MotionFormatError(
                f"{self.duration:.4g} s at {rate_hz} Hz gives {n} frame; a motion needs at least 2")
        t = self.t[0] + np.arange(n) / rate_hz
        q = np.column_stack([np.interp(t, self.t, self.q[:, j]) for j in range(self.q.shape[1])])
        return Motion(self.name, t, q, self.joint_names)

    def select(self, joints) -> Motion:
        """Only the given joints, in the given order."""
        joints = [joints] if isinstance(joints, str) else list(joints)
        cols = [self.joint_names.index(j) if j in self.joint_names else None for j in joints]
        missing = [j for j, c in zip(joints, cols, strict=False) if c is None]
        if missing:
            raise KeyError(f"motion {self.name!r} has no joints {missing}")
        return Motion(self.name, self.t, self.q[:, cols], joints)

    def mirror(self) -> Motion:
        """Left-right mirror: each joint takes its partner's angle with FACTS' sign (all flip)."""
        q = np.empty_like(self.q)
        for i, n in enumerate(self.joint_names):
            p = mirror_partner(n)
            if p not in self.joint_names:
                raise KeyError(f"cannot mirror {n!r}: its partner {p!r} is not in the motion")
            q[:, i] = mirror_sign(p) * self.q[:, self.joint_names.index(p)]
        return Motion(f"{self.name}_mirrored", self.t, q, self.joint_names, clip=False)

    def slice(self, t0: float | None = None, t1: float | None = None) -> Motion:
        """Frames with t0 <= t <= t1, times kept as they were."""
        t0 = self.t[0] if t0 is None else t0
        t1 = self.t[-1] if t1 is None else t1
        keep = (self.t >= t0 - 1e-9) & (self.t <= t1 + 1e-9)
        return Motion(self.name, self.t[keep], self.q[keep], self.joint_names)

    # -- CSV -------------------------------------------------------------------------------------
    def to_csv(self) -> str:
        """The CSV text; floats are written in shortest round-trip form, so loading is exact."""
        buf = io.StringIO()
        buf.write(",".join(["time_s", *self.joint_names]) + "\n")
        for k in range(len(self.t)):
            buf.write(",".join([repr(float(self.t[k]))] + [repr(float(v)) for v in self.q[k]]) + "\n")
        return buf.getvalue()

    def save_csv(self, path) -> Path:
        """Write the CSV atomically (temporary file, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        return write_atomic(path, self.to_csv().encode("utf-8"))

    @classmethod
    def from_csv_text(cls, text: str, *, name="motion", source="<string>", joints=JOINT_NAMES,
                      clip: bool = False) -> Motion:
        """Parse CSV text; see :func:`load_motion`."""
        if text.startswith("\ufeff"):
            text = text[1:]
        lines = _LINE_BREAK.split(text)
        if lines and lines[-1] == "":
            lines.pop()
        if not any(line.strip() for line in lines):
            raise MotionFormatError("empty file: expected a header 'time_s,<joints>' and rows", source=source)
        n_rows = sum(1 for line in lines[1:] if line.strip())
        if n_rows > MAX_FRAMES:
            _check_size(n_rows, 0.0, source)
        header_line = lines[0]
        if not header_line.strip():
            raise MotionFormatError("the header is empty: expected 'time_s,<joints>'", source=source, line=1)
        header = [h.strip() for h in _cells(header_line, source, 1)]
        if len(header) == 1:
            for d in (";", "\t", "|", " "):
                if d in header_line.strip():
                    raise MotionFormatError(f"wrong delimiter {d!r}: columns must be separated by ','",
                                            source=source, line=1)
        if header[0] != "time_s":
            raise MotionFormatError(f"the first column must be 'time_s', got {header[0]!r}",
                                    source=source, line=1, column="1")
        names = header[1:]
        if not names:
            raise MotionFormatError("no joint columns after 'time_s'", source=source, line=1)
        _check_names(names, source)
        if joints is not None:
            missing = [j for j in joints if j not in names]
            extra = [n for n in names if n not in joints]
            if missing:
                raise MotionFormatError(f"missing joint columns {missing}", source=source, line=1)
            if extra:
                raise MotionFormatError(f"extra joint columns {extra}", source=source, line=1)
        t = np.empty(n_rows)
        q = np.empty((n_rows, len(names)))
        r, row_lines = 0, []
        for ln, line in enumerate(lines[1:], start=2):
            if not line.strip():
                continue
            row_lines.append(ln)
            cells = _cells(line, source, ln)
            if len(cells) != len(header):
                raise MotionFormatError(f"expected {len(header)} cells, got {len(cells)}", source=source, line=ln)
            for c, cell in enumerate(cells):
                try:
                    v = parse_number(cell)
                except ValueError:
                    col = "1 ('time_s')" if c == 0 else f"{c + 1} ({header[c]!r})"
                    shown = cell if len(cell) <= 40 else cell[:40] + "..."
                    raise MotionFormatError(f"not a number: {shown!r}", source=source, line=ln, column=col) from None
                if not math.isfinite(v):
                    col = "1 ('time_s')" if c == 0 else f"{c + 1} ({header[c]!r})"
                    raise MotionFormatError(f"{cell.strip()} is not a finite number", source=source,
                                            line=ln, column=col)
                if c == 0:
                    t[r] = v
                else:
                    q[r, c - 1] = v
            r += 1
        _check_times(t, source, first_line=row_lines)
        q = _check_range(q, names, clip, source, first_line=row_lines)
        return cls(name, t, q, names, _source=source)


def _cells(line: str, source, ln: int) -> list[str]:
    try:
        return next(csv.reader([line]), [])
    except csv.Error as exc:
        raise MotionFormatError(f"not CSV: {exc}", source=source, line=ln) from None


def load_motion(path, *, joints=JOINT_NAMES, clip: bool = False, name: str | None = None) -> Motion:
    """Load a Motion from a CSV file.

    Parameters
    ----------
    path : path-like
        The CSV file (format in ``data/motions/README.md``).
    joints : sequence of str or None
        Joint columns the file must have (default all 17).  ``None`` accepts any subset of the
        KHR-2HV joints.
    clip : bool
        Clip out-of-range angles to the joint limits instead of raising.
    name : str, optional
        Motion name; default the file stem.

    Raises
    ------
    MotionFormatError
        Naming the file, the line and the column of what is wrong.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_CSV_BYTES:
            raise MotionFormatError(f"{size} bytes: larger than the {MAX_CSV_BYTES} a motion file may have",
                                    source=path)
        raw = path.read_bytes()
    except OSError as exc:
        raise MotionFormatError(f"cannot read: {exc.strerror}", source=path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MotionFormatError(f"not UTF-8 text (byte {exc.start})", source=path) from None
    return Motion.from_csv_text(text, name=name or path.stem, source=path, joints=joints, clip=clip)
