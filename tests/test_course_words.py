"""The course's words (imitlab/course/words.json): every exercise says what its entry says, every entry
belongs to an exercise, a teacher's edit reaches the feedback, and a broken file is named in one line."""

import json

import numpy as np
import pytest

from imitlab.course import catalog, words
from imitlab.course.exercise import Exercise, check
from imitlab.errors import DataError, FormatError


def _again(spec, **changes):
    """The exercise made anew from its code (its words read again)."""
    parts = dict(name=spec.name, kind=spec.kind, reference=spec.reference, cases=spec.cases, show=spec.show,
                 mistakes={m.name: m.fn for m in spec.mistakes}, atol=spec.atol, rtol=spec.rtol, accept=spec.accept)
    if callable(spec.hint):
        parts["hint"] = spec.hint
    return Exercise(**{**parts, **changes})


def test_every_exercise_says_its_entry_and_every_entry_has_an_exercise():
    said = words.load()
    specs = catalog.function_exercises()
    assert set(said) == set(specs), (sorted(set(said) ^ set(specs)))
    for name, spec in specs.items():
        entry = said[name]
        for field in words.FIELDS:
            if field in entry:
                assert getattr(spec, field) == entry[field], (name, field)
        assert {m.name: m.message for m in spec.mistakes} == entry["mistakes"], name
        assert all(m.name for m in spec.mistakes), name


def test_a_teachers_edit_reaches_the_feedback(tmp_path, monkeypatch):
    spec = catalog.function_exercises()["quantise"]
    said = words.load()
    committed = said["quantise"]["passed"]
    said["quantise"]["passed"] = "Well done: eq. 7, read by your teacher."
    said["quantise"]["mistakes"]["from_one"] = "Count from zero, as your teacher says."
    said["quantise"]["hint"] = "Ask your teacher about eq. 7."
    edited = tmp_path / "words.json"
    edited.write_text(json.dumps(said, ensure_ascii=False), encoding="utf-8")
    monkeypatch.setattr(words, "WORDS_FILE", edited)
    ex = _again(spec)
    assert check(spec.reference, ex).message == "Well done: eq. 7, read by your teacher."
    off_by_one = next(m.fn for m in spec.mistakes if m.name == "from_one")
    assert check(off_by_one, ex).message == "Count from zero, as your teacher says."
    assert check(lambda q, lo, hi, n: np.zeros(len(q), dtype=int), ex).message.endswith("Ask your teacher about eq. 7.")
    # the exercise made before the edit keeps the words it was made with
    assert check(spec.reference, spec).message == committed


@pytest.mark.parametrize("text, error, says", [
    ('{"quantise": {"what": "the symbols",,}}', FormatError, "line 1"),
    ('["quantise"]', FormatError, "one object"),
    ('{"quantise": {"wat": "x"}}', FormatError, "unknown field 'wat'"),
    ('{"quantise": {"hint": 3}}', FormatError, "hint must be a sentence"),
    ('{"quantise": {"mistakes": {"from_one": ""}}}', FormatError, "the mistake 'from_one' must have a message"),
    ('{"quantise": {"mistakes": ["x"]}}', FormatError, "mistakes must map"),
    ('{"quantise": {"passed": "a",\n "passed": "b"}}', FormatError, "the key 'passed' is given twice"),
])
def test_a_broken_words_file_is_named_in_one_line(tmp_path, text, error, says):
    bad = tmp_path / "words.json"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(error) as info:
        words.load(bad)
    msg = str(info.value)
    assert str(bad) in msg and says in msg and "\n" not in msg, msg


def test_an_editors_byte_order_mark_is_read_and_bad_bytes_are_named_by_line(tmp_path):
    said = words.load()
    bom = tmp_path / "bom.json"
    bom.write_bytes(b"\xef\xbb\xbf" + json.dumps(said, ensure_ascii=False).encode())
    assert words.load(bom) == said
    latin = tmp_path / "latin.json"
    latin.write_bytes(b'{"quantise":\n {"what": "\xe9l\xe9ments"}}')
    with pytest.raises(FormatError, match=r"line 2: not UTF-8") as info:
        words.load(latin)
    assert str(latin) in str(info.value)


def test_an_exercise_without_its_words_is_named(tmp_path, monkeypatch):
    spec = catalog.function_exercises()["quantise"]
    said = words.load()
    edited = tmp_path / "words.json"
    monkeypatch.setattr(words, "WORDS_FILE", edited)
    edited.write_text(json.dumps({k: v for k, v in said.items() if k != "quantise"}), encoding="utf-8")
    with pytest.raises(DataError, match="no words for the exercise 'quantise'"):
        _again(spec)
    del said["quantise"]["mistakes"]["below"]
    edited.write_text(json.dumps(said), encoding="utf-8")
    with pytest.raises(DataError, match=r"the mistakes \['below'\] are not in the words"):
        _again(spec)
    said["quantise"]["mistakes"]["below"] = "x"
    said["quantise"]["mistakes"]["extra"] = "a mistake the code does not make"
    edited.write_text(json.dumps(said), encoding="utf-8")
    with pytest.raises(DataError, match=r"the mistakes \['extra'\] are not in the code"):
        _again(spec)
    del said["quantise"]["mistakes"]["extra"]
    said["quantise"]["mistakes"]["from_on"] = said["quantise"]["mistakes"].pop("from_one")  # a teacher's typo
    edited.write_text(json.dumps(said), encoding="utf-8")
    with pytest.raises(DataError, match=r"\['from_one'\] are not in the words and \['from_on'\] are not in the code"):
        _again(spec)
    squat = catalog.function_exercises()["squat_pose"]  # its hint measures the answer: it is in its code
    said = words.load()
    said["squat_pose"]["hint"] = "a hint the check would never say"
    edited.write_text(json.dumps(said), encoding="utf-8")
    with pytest.raises(DataError, match=r"'squat_pose': its hint is written in its code"):
        _again(squat)
    missing = tmp_path / "gone.json"
    with pytest.raises(DataError, match="cannot read the course's words") as info:
        words.load(missing)
    assert str(missing) in str(info.value)
