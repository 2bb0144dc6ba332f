"""Issue 13, defects 2 and 7: SIGKILL during saves, and two processes sharing one knowledge directory.

* Kill: a forked child saves, and is killed with SIGKILL at a random moment of the save.  The
  directory (file) then loads as the old or the new one, and the next save leaves no orphan.
* Two writers: two processes run ``python -m imitlab imitate --knowledge DIR`` on different motions
  at the same moment, 20 times; both motions are in the knowledge every time.
"""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from imitlab.imitator import Imitator
from imitlab.knowledge import LearnedMotion, MotionKnowledge, knowledge_lock
from imitlab.motion import Motion, load_motion
from imitlab.paths import data_dir

M = data_dir() / "radio_gymnastics"
pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork and SIGKILL")


def short(name, seconds=1.2, joints=None):
    m = load_motion(M / f"{name}.csv")
    m = m.slice(0, seconds)
    return m.select(joints) if joints else m


def signature(kb: MotionKnowledge):
    return (frozenset((j, x) for j, d in kb.db_k.items() for x in d),
            frozenset((m.joint, m.source, m.target) for m in kb.db_m), len(kb.db_m))


def temporaries(d):
    return sorted(p.name for p in d.iterdir() if p.name.endswith(".tmp"))


def kill_during(fn, delay):
    """Run fn in a forked child, SIGKILL it ``delay`` s after it starts; True if it had finished."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            os.close(r)
            os.write(w, b"s")
            fn()
            os.write(w, b"d")
        finally:
            os._exit(0)
    os.close(w)
    try:
        assert os.read(r, 1) == b"s"
        time.sleep(delay)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        return os.read(r, 1) == b"d"
    finally:
        os.close(r)


def child_seconds(fn):
    """How long fn takes in a forked child (as the killed children run it)."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            os.close(r)
            t0 = time.perf_counter()
            fn()
            os.write(w, repr(time.perf_counter() - t0).encode())
        finally:
            os._exit(0)
    os.close(w)
    os.waitpid(pid, 0)
    out = float(os.read(r, 100))
    os.close(r)
    return out


@pytest.fixture(scope="module")
def two_knowledges():
    """An old and a new knowledge (the new one learned one more motion), each with 5 MB of arrays
    so that a save takes long enough to be killed in the middle."""
    im = Imitator()
    im.imitate(short("A", 2.5, ["l_elbow", "r_elbow"]))
    old = im.knowledge.copy()
    bulk = np.arange(300_000, dtype=np.int64) % 10
    for d in old.db_k.values():
        d.update({x: LearnedMotion(e.symbol, e.primitive, e.n_obs, bulk) for x, e in d.items()})
    im.knowledge = old.copy()
    im.imitate(short("B", 2.5, ["l_elbow", "r_elbow"]))
    return old, im.knowledge


def test_sigkill_during_knowledge_saves(tmp_path, two_knowledges):
    old, new = two_knowledges
    d = tmp_path / "kb"
    old.save(d, merge=False)
    old.save(tmp_path / "timing", merge=False)
    t_save = child_seconds(lambda: new.save(tmp_path / "timing"))  # as the children will: read, merge, write
    rng = random.Random(13)
    seen = {"old": 0, "new": 0, "killed mid-save": 0}
    for trial in range(20):
        # half the kills anywhere in the save, half around its end (before and after the rename)
        delay = rng.uniform(0.0, t_save) if trial % 2 else rng.uniform(0.7 * t_save, 1.5 * t_save)
        finished = kill_during(lambda: new.save(d), delay)
        seen["killed mid-save"] += not finished
        got = signature(MotionKnowledge.load(d))
        assert got in (signature(old), signature(new))
        seen["old" if got == signature(old) else "new"] += 1
        old.save(d, merge=False)  # the next save: back to the old knowledge, and no orphan left
        names = sorted(p.name for p in d.iterdir())
        manifest = json.loads((d / "manifest.json").read_text())
        assert names == sorted([".lock", "manifest.json", manifest["arrays"]]), names
        assert signature(MotionKnowledge.load(d)) == signature(old)
    print(f"knowledge kills: {seen}, save {t_save * 1000:.0f} ms")
    assert seen["old"] >= 1 and seen["new"] >= 1 and seen["killed mid-save"] >= 5, seen


def test_sigkill_of_two_writers_at_once(tmp_path, two_knowledges):
    """Two children save different knowledge into one directory and both are killed: it still loads,
    as the old knowledge, either writer's, or both merged (the old code lost it in 2 of 20)."""
    old, new = two_knowledges
    other = old.copy()
    other.db_k = {j: {f"{x}_other": e for x, e in d.items()} | d for j, d in old.db_k.items()}
    d = tmp_path / "kb"
    old.save(d, merge=False)
    t0 = time.perf_counter()
    new.save(tmp_path / "timing", merge=False)
    t_save = time.perf_counter() - t0
    allowed = {signature(old), signature(new), signature(other)}
    both = new.copy()
    both._merge_from(other, d)
    allowed.add(signature(both))
    rng = random.Random(5)
    for _ in range(10):
        pids = []
        for kb in (new, other):
            pid = os.fork()
            if pid == 0:  # pragma: no cover - the child
                try:
                    kb.copy().save(d)
                finally:
                    os._exit(0)
            pids.append(pid)
        time.sleep(rng.uniform(0.0, 2.5 * t_save))
        for pid in pids:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        assert signature(MotionKnowledge.load(d)) in allowed
        old.save(d, merge=False)
        assert sorted(p.name for p in d.iterdir() if p.name != ".lock")[1:] == ["manifest.json"]


def _big_motion(offset):
    t = np.arange(2_000) / 100.0
    q = np.column_stack([offset + 2 * np.sin(t + k) for k in range(17)])
    return Motion("big", t, q)


def test_sigkill_during_csv_and_rcb_writes(tmp_path):
    from imitlab.io.rcb import write_rcb
    a, b = _big_motion(0.0), _big_motion(1.0)
    csv_path = tmp_path / "csv" / "m.csv"
    a.save_csv(csv_path)
    old_bytes, new_bytes = a.to_csv().encode(), b.to_csv().encode()
    t0 = time.perf_counter()
    b.save_csv(tmp_path / "timing.csv")
    t_save = time.perf_counter() - t0
    rng = random.Random(7)
    for _ in range(10):
        kill_during(lambda: b.save_csv(csv_path), rng.uniform(0.0, 1.2 * t_save))
        assert csv_path.read_bytes() in (old_bytes, new_bytes)
        a.save_csv(csv_path)
        assert temporaries(csv_path.parent) == []
    small_a = Motion("s", np.arange(50) / 50, np.zeros((50, 17)))
    small_b = Motion("s", np.arange(50) / 50, np.full((50, 17), 3.0))
    rcb_path = tmp_path / "rcb" / "m.RCB"
    rcb_path.parent.mkdir()
    write_rcb(small_a, rcb_path)
    old_rcb = rcb_path.read_bytes()
    t0 = time.perf_counter()
    write_rcb(small_b, tmp_path / "timing.RCB")
    t_save = time.perf_counter() - t0
    new_rcb = (tmp_path / "timing.RCB").read_bytes()
    for _ in range(10):
        kill_during(lambda: write_rcb(small_b, rcb_path), rng.uniform(0.0, 1.2 * t_save))
        assert rcb_path.read_bytes() in (old_rcb, new_rcb)
        write_rcb(small_a, rcb_path)
        assert temporaries(rcb_path.parent) == []


def test_readers_never_see_a_half_state(tmp_path, two_knowledges):
    """Loads in this process while a child saves old and new alternately, as fast as it can."""
    old, new = two_knowledges
    d = tmp_path / "kb"
    old.save(d, merge=False)
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            for k in range(200):
                (new if k % 2 else old).save(d, merge=False)
        finally:
            os._exit(0)
    loads, deadline = 0, time.monotonic() + 3.0
    try:
        while time.monotonic() < deadline:
            assert signature(MotionKnowledge.load(d)) in (signature(old), signature(new))
            loads += 1
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert loads >= 5


def _try_lock_in_child(d) -> bytes:
    from imitlab.knowledge import KnowledgeError
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            try:
                with knowledge_lock(d, timeout=0.3):
                    os.write(w, b"got it")
            except KnowledgeError as exc:
                os.write(w, b"refused: " + str(exc).encode())
        finally:
            os._exit(0)
    os.close(w)
    os.waitpid(pid, 0)
    out = os.read(r, 1000)
    os.close(r)
    return out


def test_lock_serialises_and_is_reentrant(tmp_path):
    d = tmp_path / "kb"
    with knowledge_lock(d):
        with knowledge_lock(d):  # the same thread again: no deadlock
            pass
        out = _try_lock_in_child(d)
        assert out.startswith(b"refused:") and b"locked by another process" in out
    assert _try_lock_in_child(d) == b"got it"


def test_save_merges_what_another_writer_added(tmp_path):
    """Without the lock around the cycle (library use), a save still keeps the other's entries."""
    d = tmp_path / "kb"
    im0 = Imitator()
    im0.imitate(short("A", 2.5, ["l_elbow"]))
    im0.knowledge.save(d)
    one, two = Imitator(knowledge=MotionKnowledge.load(d)), Imitator(knowledge=MotionKnowledge.load(d))
    one.imitate(short("B", 2.5, ["l_elbow"]), "B")
    two.imitate(short("C", 2.5, ["l_elbow"]), "C")
    one.knowledge.save(d)
    two.knowledge.save(d)
    kb = MotionKnowledge.load(d)
    for name in "BC":
        assert name in kb.db_k["l_elbow"] or any(m.target == name for m in kb.db_m), name
    assert "A" in kb.db_k["l_elbow"]


WORKER = r"""
import contextlib, io, json, sys
from imitlab.cli import main
for line in sys.stdin:
    with contextlib.redirect_stdout(io.StringIO()):
        rc = main(json.loads(line))
    print(json.dumps(rc), flush=True)
"""


def test_two_writers_lose_nothing(tmp_path):
    """Two processes imitate B and C into a directory that holds A, at the same moment, 20 times."""
    for s in "ABC":  # short, and three joints: the test is about the directory, not the imitation
        short(s, 1.2, ["l_elbow", "r_elbow", "l_knee"]).save_csv(tmp_path / f"{s}.csv")
    opts = ["--states", "5", "--json"]
    template = tmp_path / "template"
    from imitlab.cli import main
    assert main(["imitate", str(tmp_path / "A.csv"), "--knowledge", str(template), *opts]) == 0
    workers = [subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True) for _ in range(2)]
    try:
        for w in workers:  # warm up: imports done before the trials
            w.stdin.write(json.dumps(["imitate", str(tmp_path / "A.csv"), *opts]) + "\n")
            w.stdin.flush()
        assert [json.loads(w.stdout.readline()) for w in workers] == [0, 0]
        for trial in range(20):
            d = tmp_path / f"kb{trial}"
            shutil.copytree(template, d)
            for w, s in zip(workers, "BC", strict=True):
                w.stdin.write(json.dumps(["imitate", str(tmp_path / f"{s}.csv"), "--knowledge", str(d), *opts]) + "\n")
            for w in workers:
                w.stdin.flush()
            assert [json.loads(w.stdout.readline()) for w in workers] == [0, 0]
            kb = MotionKnowledge.load(d)
            for s in "ABC":
                for joint in kb.db_k:
                    assert s in kb.db_k[joint] or any(m.joint == joint and m.target == s for m in kb.db_m), \
                        (trial, s, joint)
            assert temporaries(d) == []
    finally:
        for w in workers:
            w.stdin.close()
            w.wait(timeout=30)
            w.stdout.close()
