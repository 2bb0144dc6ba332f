"""Numbers in the prose come from the library: every phrase of imitlab.course.facts, worked out from
the library, stands in its notebook's prose, and every number with a unit in any notebook's prose
(a notebook added later too) lies inside one of those phrases or of a Definition."""

import re

import pytest

from imitlab.course.facts import DEFINITIONS, FACTS, Sources
from imitlab.course.notebooks import course_notebooks, read_cells, source

NUMBER = re.compile(r"(?<![\w.])[−-]?\d+(?:\.\d+)?\s*(?:°/s|°|ms\b|mm\b|m\b|s\b|Hz\b|kg\b|rad/s|%|cm\b)")
PROSE = {p.name[:2]: "\n".join(source(c) for c in read_cells(p) if c["cell_type"] == "markdown")
         for p in course_notebooks()}


def _phrase(fact, shared_dir, sources):
    if fact.shared and shared_dir is None:
        pytest.skip("needs ../shared")
    return fact.phrase(sources)


@pytest.fixture(scope="module")
def sources():
    """The data the phrases read, loaded once for this file."""
    return Sources()


@pytest.fixture(scope="module")
def shared_dir():
    from imitlab.paths import shared_dir
    d = shared_dir()
    return d if d is not None and (d / "mocap" / "cmu").is_dir() else None


@pytest.mark.parametrize("k", range(len(FACTS)), ids=[f"{f.notebook}-{f.source[:30]}" for f in FACTS])
def test_each_fact_stands_in_its_notebook_as_the_library_says_it(k, shared_dir, sources):
    fact = FACTS[k]
    text = _phrase(fact, shared_dir, sources)
    assert fact.notebook in PROSE, f"no notebook {fact.notebook}"
    assert text in PROSE[fact.notebook], f"notebook {fact.notebook} does not say {text!r} ({fact.source})"


@pytest.mark.parametrize("nb", sorted(PROSE))
def test_every_number_in_the_prose_is_a_fact_or_a_definition(nb, sources):
    prose = PROSE[nb]
    covered = []
    for f in FACTS:
        if f.notebook == nb:
            phrase = f.phrase(sources) if not f.shared else None
            if phrase is None:  # a fact of the full data: its place in the prose, found by its number's pattern
                continue
            covered += [(m.start(), m.end()) for m in re.finditer(re.escape(phrase), prose)]
    covered += [(m.start(), m.end()) for d in DEFINITIONS if d.notebook == nb
                for m in re.finditer(re.escape(d.phrase), prose)]
    shared_spans = _shared_spans(nb, prose, sources)
    loose = [m.group(0) for m in NUMBER.finditer(prose)
             if not any(a <= m.start() and m.end() <= b for a, b in covered + shared_spans)]
    assert not loose, f"notebook {nb}: numbers the facts table does not check: {loose}"


def _shared_spans(nb, prose, sources):
    """Where a fact of the full data stands (its phrase with the number as a pattern), so that a clone
    without ../shared still checks every other number."""
    spans = []
    for f in FACTS:
        if f.notebook == nb and f.shared:
            try:
                phrase = f.phrase(sources)
                spans += [(m.start(), m.end()) for m in re.finditer(re.escape(phrase), prose)]
            except FileNotFoundError:
                pattern = _SHARED_PATTERNS.get(f.source)
                if pattern:
                    spans += [(m.start(), m.end()) for m in re.finditer(pattern, prose)]
    return spans


_SHARED_PATTERNS = {"the full trials' rate": r"filmed\nat \d+ Hz",
                    "reader_disagreement, extrinsic BVH": r"by [\d.]+° RMS",
                    "reader_disagreement": r"(agree to|about) [\d.]+°",
                    "the trials' rate and the excerpt's": r"\d+ Hz for the full CMU trials, \d+ Hz for"}


def test_sources_load_each_data_set_once_until_cleared():
    src = Sources()
    motions = src.motions()
    assert src.motions() is motions  # a second phrase reads the same load
    src.clear()
    again = src.motions()
    assert again is not motions and list(again) == list(motions)
    assert all(abs(again[n].duration - motions[n].duration) < 1e-12 for n in motions)
