"""What the course's exercises say, kept apart from their checks: ``words.json`` beside this module.

One entry per exercise, by the exercise's name: ``what`` its answer is called ("the symbols"),
``returns`` (what a ``return`` should give back), the ``hint`` when no known mistake matches, the
words a right answer hears (``passed``), and each known mistake's message under the name the
exercise's code gives the mistake (``mistakes``).  A teacher changes the feedback there, without
touching the checks; :func:`imitlab.course.exercise.Exercise` reads its entry when it is made.

Example (the file's shape)::

    {"quantise": {"what": "the symbols", "returns": "the symbols",
                  "hint": "Eq. 7: each angle becomes the index of the element angle nearest to it ...",
                  "passed": "eq. 7: every frame becomes the index of its nearest motion element.",
                  "mistakes": {"from_one": "the symbols count from 0 here ...", ...}}}
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import DataError, FormatError

__all__ = ["WORDS_FILE", "FIELDS", "load", "words_of"]

#: The course's words (a teacher's edits go here).
WORDS_FILE = Path(__file__).with_name("words.json")

#: The sentences an entry may give besides ``mistakes``.
FIELDS = ("what", "returns", "hint", "passed")


def load(path=None) -> dict:
    """Every exercise's words: ``{name: {"what": …, …, "mistakes": {mistake: message}}}``.

    Raises :class:`~imitlab.errors.FormatError` (naming the file, and the line where JSON breaks) for
    a file that is not JSON or whose entries are not sentences, :class:`~imitlab.errors.DataError`
    for a file that cannot be read."""
    path = Path(WORDS_FILE if path is None else path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DataError(f"cannot read the course's words: {exc.strerror or exc}", source=path) from None
    try:
        text = raw.decode("utf-8-sig")  # (an editor's byte-order mark is allowed)
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise FormatError("not UTF-8 text", source=path, line=line) from None
    try:
        data = json.loads(text, object_pairs_hook=_no_repeats)
    except json.JSONDecodeError as exc:
        raise FormatError(f"not JSON: {exc.msg}", source=path, line=exc.lineno, column=exc.colno) from None
    except _Repeated as exc:
        raise FormatError(f"the key {exc.args[0]!r} is given twice in one object (the second would win)",
                          source=path) from None
    if not isinstance(data, dict):
        raise FormatError("the course's words must be one object, {exercise: {...}}", source=path)
    for name, entry in data.items():
        _check_entry(path, name, entry)
    return data


class _Repeated(Exception):
    pass


def _no_repeats(pairs) -> dict:
    out = {}
    for key, value in pairs:
        if key in out:
            raise _Repeated(key)
        out[key] = value
    return out


def _check_entry(path, name, entry) -> None:
    if not isinstance(entry, dict):
        raise FormatError(f"exercise {name!r}: its words must be an object", source=path)
    for key, value in entry.items():
        if key == "mistakes":
            if not isinstance(value, dict):
                raise FormatError(f"exercise {name!r}: mistakes must map each mistake's name to its message",
                                  source=path)
            for mistake, message in value.items():
                if not isinstance(message, str) or not message.strip():
                    raise FormatError(f"exercise {name!r}: the mistake {mistake!r} must have a message (a "
                                      f"sentence), got {message!r}", source=path)
        elif key not in FIELDS:
            raise FormatError(f"exercise {name!r}: unknown field {key!r}; the fields are {[*FIELDS, 'mistakes']}",
                              source=path)
        elif not isinstance(value, str) or not value.strip():
            raise FormatError(f"exercise {name!r}: {key} must be a sentence, got {value!r}", source=path)


def words_of(name: str, path=None) -> dict:
    """The words of one exercise (see :func:`load`); :class:`~imitlab.errors.DataError` if it has none."""
    data = load(path)
    if name not in data:
        raise DataError(f"no words for the exercise {name!r}", source=Path(WORDS_FILE if path is None else path))
    return data[name]
