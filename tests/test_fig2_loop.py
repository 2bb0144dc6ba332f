"""Fig. 2 as a loop, and the batch engine beside it: ``Imitator.imitate(..., batched=False)`` walks the
joints one by one (observe, recognise under every λ, decide, learn or modify, store); the default runs
the same work through ``imitate_many``.  They must agree to the bit, at the defaults and under each
reading, on a sequence that learns, reuses, rejects and forces."""

import dataclasses

import numpy as np
import pytest

from imitlab.config import PAPER_PRESET
from imitlab.gymnastics import load_gymnastics
from imitlab.imitator import Imitator
from imitlab.variation import rest_before, sensor_noise, uneven_tempo


@pytest.fixture(scope="module")
def M():
    return load_gymnastics()


# each reading on top of the defaults, and the presets (docs/readings.md lists them)
READINGS = {
    "defaults": {},
    "paper": dict(PAPER_PRESET),
    "no check": {"verify": False},
    "no start search": {"cyclic_start": False},
    "no shape check": {"shape_tolerance": 0.0},
    "constant tempo": {"phase": "tempo"},
    "free amplitude": {"free_amplitude": True},
    "recorded D": {"reference": "recorded", "verify": False},
    "nearest D, literal offset": {"reference": "nearest", "offset": "literal", "verify": False},
    "spread amplitude, τ from frames": {"amplitude": "spread", "tau_from": "frames"},
    "any final state, raw Th": {"complete_pass": False, "normalized_threshold": False},
}


def _same(a, b, where=""):
    """a and b equal to the bit, through dicts, lists, dataclasses and arrays."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} vs {list(b)}"
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


def _knowledge(im):
    k = im.knowledge
    return ({j: {x: (e.symbol.startprob_, e.symbol.transmat_, e.symbol.emissionprob_, e.primitive, e.n_obs,
                     e.observations) for x, e in d.items()} for j, d in k.db_k.items()},
            [(m.joint, m.source, m.target, m.primitive) for m in k.db_m])


def _sequence(M):
    """B, then G (familiar to B in the arms), a late-started, unevenly performed, noisy copy of B, then A
    with two joints forced to be learned."""
    return [(M["B"], "B", ()), (M["G"], "G", ()),
            (sensor_noise(uneven_tempo(rest_before(M["B"], 0.2), 0.05), 0.3, seed=1), "Bv", ()),
            (M["A"], "A", ("l_shoulder_roll", "r_elbow"))]


@pytest.mark.parametrize("reading", list(READINGS))
def test_the_loop_and_the_engine_agree_to_the_bit(M, reading):
    loop, engine = Imitator(**READINGS[reading]), Imitator(**READINGS[reading])
    reused = 0
    for motion, name, forced in _sequence(M):
        a = loop.imitate(motion, name, learn=forced, batched=False)
        b = engine.imitate(motion, name, learn=forced)
        _same(a.joints, b.joints, f"{reading} {name}")
        _same(a.motion.q, b.motion.q, f"{reading} {name} trajectory")
        reused += sum(not r.learned for r in a.joints.values())
        for j in forced:
            assert a.joints[j].learned
    _same(_knowledge(loop), _knowledge(engine), f"{reading} knowledge")
    assert reused > 0  # the sequence reuses something under every reading


def test_the_loop_equals_one_batch_of_several_motions(M):
    """imitate_many of an order in one call (the order search's path) equals the loop motion by motion."""
    cfg = {"verify": False, "cyclic_start": False, "shape_tolerance": 0.0, "phase": "tempo"}  # batches across motions
    loop, engine = Imitator(**cfg), Imitator(**cfg)
    order = "BGAD"
    many = engine.imitate_many([M[x] for x in order], list(order))
    for x, b in zip(order, many, strict=True):
        a = loop.imitate(M[x], x, batched=False)
        _same(a.joints, b.joints, x)
    _same(_knowledge(loop), _knowledge(engine), "knowledge")


def test_the_loop_refuses_what_the_engine_refuses(M):
    im = Imitator()
    with pytest.raises(TypeError, match="Motion"):
        im.imitate(np.zeros((10, 17)), batched=False)
    from imitlab.errors import ConfigError
    with pytest.raises(ConfigError, match="learn="):
        im.imitate(M["A"], learn=("no_such_joint",), batched=False)
