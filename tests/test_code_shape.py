"""The shape of the code stays as docs/developer.md states it (counted by tests/code_counts.py), and the
counter finds what it counts (on code made to have it)."""

import textwrap

from tests import code_counts


def test_the_counts_hold():
    assert len(code_counts.long_functions()) <= 3, code_counts.long_functions()
    caches, registries = code_counts.module_state()
    assert caches == [], caches
    assert {(f, n) for f, n, _ in registries} <= set(code_counts.REGISTRIES)
    assert code_counts.bare_value_errors() == []
    assert code_counts.issue_numbers() == []


def test_the_counter_sees_a_cache_a_long_function_and_a_bare_value_error(tmp_path, monkeypatch):
    pkg = tmp_path / "imitlab"
    pkg.mkdir()
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "x.md").write_text("fixed in issue 12\n")
    (pkg / "m.py").write_text(textwrap.dedent('''
        import functools
        import threading
        _SEEN = {}
        CONSTANT = {"a": 1}
        _LOCAL = threading.local()
        _UNUSED = threading.local()
        _DEEP = threading.local()
        _SET = threading.local()
        _VIA = threading.local()
        _TABLE = {}

        def keep(v):
            _LOCAL.value = v
            _DEEP.cache[v] = v
            setattr(_SET, "x", v)
            _VIA.__dict__.setdefault("t", {})[v] = v
            _TABLE.get("a")[0] = v

        @functools.lru_cache(maxsize=8)
        def f(x):
            return x

        def g(k):
            if k not in _SEEN:
                _SEEN[k] = k * 2
            raise ValueError("bad")
    ''') + "def h():\n" + "    x = 1\n" * 85)
    monkeypatch.setattr(code_counts, "ROOT", tmp_path)
    caches, _ = code_counts.module_state()
    assert sorted(name for _, name, _ in caches) == ["_DEEP", "_LOCAL", "_SEEN", "_SET", "_TABLE", "_VIA", "f"]
    # (CONSTANT and _UNUSED are never filled: not caches)
    assert [name for _, name, _ in code_counts.long_functions()] == ["h"]
    assert len(code_counts.bare_value_errors()) == 1
    assert len(code_counts.issue_numbers()) == 1
