"""What every motion-capture reader shares: the error type, the size limits and the checks of
lines, numbers, rates and frame counts (numpy only)."""

from __future__ import annotations

import math
import re
from pathlib import Path

from ...errors import FormatError
from ...motion import MAX_DURATION_S, MAX_FRAMES

__all__ = ["MAX_MOCAP_BYTES", "MAX_VALUE", "MAX_BONES", "MAX_FRAME_BONES", "FRAME_TIME_RANGE_S", "MocapFormatError",
           "read_lines"]

#: The largest motion-capture file read (ASF, AMC, BVH, labels), checked before reading: 600 s of a
#: 240 Hz capture fit (a CMU AMC takes about 0.1 MB per second at 120 Hz).
MAX_MOCAP_BYTES = 256 * 1024 * 1024
#: The largest magnitude of any number in a file (angles in degrees or radians, lengths, positions):
#: beyond it a rotation's sine has no correct digit left (1e308° read as a knee angle was off by 31°).
MAX_VALUE = 1e6
#: BVH ``Frame Time`` range (s), and the AMC ``rate_hz`` range as its inverse: 1 Hz to 10 kHz.
FRAME_TIME_RANGE_S = (1e-4, 1.0)
#: The most bones (ASF) or joints (BVH) a skeleton may have (CMU's have 31, Mixamo's 65 with fingers).
MAX_BONES = 1000
#: The most frames × bones read at once: each costs about 220 bytes of arrays (rotations, positions),
#: so this is about 0.9 GB; 600 s of a 31-bone CMU skeleton at 120 Hz is 2.2 million.
MAX_FRAME_BONES = 4_000_000
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


class MocapFormatError(FormatError):
    """A malformed ASF, AMC, BVH, labels or skeleton-map file; the message names the file and the line."""


def err(msg, source, line=None) -> MocapFormatError:
    return MocapFormatError(msg, source=source, line=line)


def floats(tokens, source, line, what) -> list:
    """The tokens as finite numbers within ±:data:`MAX_VALUE`, else the error naming the token."""
    out = []
    for tok in tokens:
        try:
            v = float(tok)
        except ValueError:
            raise err(f"{what}: {tok!r} is not a number", source, line) from None
        if not math.isfinite(v):
            raise err(f"{what}: {tok!r} is not a finite number", source, line)
        if abs(v) > MAX_VALUE:
            raise err(f"{what}: {tok!r} is beyond ±{MAX_VALUE:,.0f}", source, line)
        out.append(v)
    return out


def check_values(vals, tokens, source, line, what):
    """``vals`` (floats of ``tokens``) finite and within ±MAX_VALUE, else the error naming the token."""
    for v, tok in zip(vals, tokens, strict=True):
        if not (-MAX_VALUE <= v <= MAX_VALUE):
            floats([tok], source, line, what)


def read_lines(path):
    """The file's lines, split at LF, CRLF or CR only (``\\v``, ``\\f``, ``\\x85``, ``\\u2028`` … are
    not line breaks, so a line number is the one a text editor shows); the size is checked first."""
    path = Path(path)
    try:
        if path.is_dir():
            raise err("is a folder, not a file", path)
        size = path.stat().st_size
        if size > MAX_MOCAP_BYTES:
            raise err(f"{size} bytes: larger than the {MAX_MOCAP_BYTES} a motion-capture file may have", path)
        text = path.read_bytes().decode("utf-8-sig", errors="strict")
    except FileNotFoundError:
        raise err("file not found", path) from None
    except UnicodeDecodeError as exc:
        raise err(f"not a text file ({exc.reason} at byte {exc.start})", path) from None
    except OSError as exc:
        raise err(f"cannot read: {exc.strerror}", path) from None
    if "\x00" in text:
        raise err(f"not a text file (a NUL byte on line {text.count(chr(10), 0, text.index(chr(0))) + 1})", path)
    lines = _LINE_BREAK.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return path, lines


def check_rate(rate_hz, source, line=None, what="rate"):
    lo, hi = FRAME_TIME_RANGE_S
    if not (1.0 / hi <= rate_hz <= 1.0 / lo):
        raise err(f"{what} {rate_hz:g} Hz is outside {1 / hi:g}–{1 / lo:g} Hz", source, line)


def check_frames(n, dt, source, line, bones=1):
    """The frame count and duration within a motion's limits (imitlab.motion), and frames × bones
    within :data:`MAX_FRAME_BONES`."""
    if n > MAX_FRAMES:
        raise err(f"{n} frames: more than the {MAX_FRAMES} a motion may have", source, line)
    if n * bones > MAX_FRAME_BONES:
        raise err(f"{n} frames of {bones} bones: more than the {MAX_FRAME_BONES:,} frame-bones read at once "
                  f"(about 0.9 GB)", source, line)
    if (n - 1) * dt > MAX_DURATION_S:
        raise err(f"{n} frames of {dt:g} s last {(n - 1) * dt:g} s: longer than the {MAX_DURATION_S:g} s a "
                  f"motion may last", source, line)
