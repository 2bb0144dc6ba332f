"""Issue 13: a hypothesis fuzz of every reader.  Whatever the input, a reader returns its result or
raises its documented error (MotionFormatError, RCBFormatError, KnowledgeError, MocapFormatError),
in one line that names the file.

Derandomized (the same examples on every run, no example database), a few thousand in all.
"""

import hashlib
import importlib.util
import io
import json
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imitlab import JOINT_NAMES
from imitlab.io.rcb import RCBFormatError, read_rcb
from imitlab.knowledge import KnowledgeError, MotionKnowledge
from imitlab.motion import Motion, MotionFormatError

FUZZ = settings(derandomize=True, database=None, deadline=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
WORK = Path(tempfile.mkdtemp(prefix="imitlab-fuzz-"))


@pytest.fixture(scope="module", autouse=True)
def _remove_work():
    yield
    shutil.rmtree(WORK, ignore_errors=True)


def documented(exc, source: str):
    msg = str(exc)
    assert "\n" not in msg, msg
    assert source in msg, msg


# -- CSV -------------------------------------------------------------------------------------------
TOKENS = ["0", "1", "-1.5", "2e-3", "1e400", "-0", ".5", "5.", "nan", "-inf", "Infinity", "", " ", "1_0.5",
          "\uff11", "\u0661", "0x10", "1,5", '"1"', '"', "abc", "\x00", "\v", "\x85", "\u2028", "1e", "+", "--1",
          "9" * 400, "0.02", "0.04", "time_s", "l_elbow"]
NAMES = ["time_s", *JOINT_NAMES[:4], "l_elbow", "bogus", "", " time_s", "TIME_S", "\ufefftime_s"]
NEWLINES = ["\n", "\r\n", "\r", "\v", "\x1c", "\x85", "\u2028", "\n\n"]


@st.composite
def csv_texts(draw):
    """Mostly a valid motion CSV with a few mutations; sometimes any text."""
    if draw(st.integers(0, 5)) == 0:
        return draw(st.text(max_size=300))
    cols = ["time_s", *draw(st.lists(st.sampled_from(JOINT_NAMES), min_size=1, max_size=4, unique=True))]
    n = draw(st.sampled_from([1, 2, 3, 5, 8, 10]))
    dt = draw(st.sampled_from([0.02, 0.01, 1.0, 1e-7, 250.0]))
    rows = [[repr(k * dt)] + [repr(round(draw(st.floats(-15, 15)), 3)) for _ in cols[1:]] for k in range(n)]
    lines = [cols, *rows]
    nl = "\n"
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["cell", "cell", "name", "newline", "blank", "drop", "extra", "swap", "bom"]))
        r = draw(st.integers(0, len(lines) - 1))
        c = draw(st.integers(0, len(lines[r]) - 1)) if lines[r] else 0
        if op == "cell" and lines[r]:
            lines[r][c] = draw(st.sampled_from(TOKENS))
        elif op == "name":
            lines[0][draw(st.integers(0, len(lines[0]) - 1))] = draw(st.sampled_from(NAMES))
        elif op == "newline":
            nl = draw(st.sampled_from(NEWLINES))
        elif op == "blank":
            lines.insert(r, [draw(st.sampled_from(["", " ", "\t", "\v"]))])
        elif op == "drop" and lines[r]:
            del lines[r][c]
        elif op == "extra":
            lines[r].append(draw(st.sampled_from(TOKENS)))
        elif op == "swap" and len(lines) > 2:
            lines[1], lines[-1] = lines[-1], lines[1]
        elif op == "bom":
            lines[0][0] = "\ufeff" + lines[0][0]
    return nl.join(",".join(line) for line in lines) + draw(st.sampled_from(["", "\n", "\n\n"]))


@settings(FUZZ, max_examples=800)
@given(text=csv_texts(), subset=st.booleans())
def test_csv_reader(text, subset):
    try:
        m = Motion.from_csv_text(text, source="fuzz.csv", joints=None if subset else JOINT_NAMES)
    except MotionFormatError as exc:
        documented(exc, "fuzz.csv")
    else:
        assert len(m) >= 2 and np.isfinite(m.q).all() and np.all(np.diff(m.t) > 0)


# -- RCB -------------------------------------------------------------------------------------------
INTS = st.one_of(st.integers(-3, 70000), st.sampled_from([0, 1, 255, 16384, 32768, 33290, 33545, 39430, 39686,
                                                        40966, 35846, 37382, 65535, -2**31, 10**30]))


COMMANDS = [33290, 33545, 39430, 39686, 40966, 35846, 37382, 33031, 65268]


@st.composite
def rcb_texts(draw):
    """Mostly a valid RCB graph (poses, commands, branches, loops) with a few mutations; sometimes any bytes."""
    if draw(st.integers(0, 5)) == 0:
        return draw(st.binary(max_size=300))
    n = draw(st.integers(1, 6))
    items = []
    for _ in range(n):
        typ = draw(st.sampled_from([0, 0, 0, 1, 2]))
        if typ == 0:
            prm = [draw(st.integers(1, 255))] + [draw(st.sampled_from([32768, 16384, 16384 + 300, 16384 - 300, 0,
                                                                       draw(st.integers(15800, 17000))]))
                                                 for _ in range(24)]
        else:
            prm = [1] + [draw(st.sampled_from(COMMANDS))] * 24
        items.append([typ, prm])
    links = [[0, i, i + 1] for i in range(n - 1)]
    for _ in range(draw(st.integers(0, 3))):  # branches and loops
        links.append([draw(st.sampled_from([0, 1, 255])), draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))])
    head = {"Items": n, "Links": len(links), "Start": 0, "Ctrl": draw(st.sampled_from([1, 65535, 16]))}
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["prm", "prm", "type", "head", "link", "len"]))
        i = draw(st.integers(0, n - 1))
        if op == "prm" and items[i][1]:
            items[i][1][draw(st.integers(0, len(items[i][1]) - 1))] = draw(INTS)
        elif op == "type":
            items[i][0] = draw(st.sampled_from([0, 1, 2, 7, 9, -1]))
        elif op == "head":
            head[draw(st.sampled_from(sorted(head)))] = draw(st.sampled_from([-1, 0, n, n + 1, "x", "1_0", 10**9]))
        elif op == "link" and links:
            links[draw(st.integers(0, len(links) - 1))][draw(st.integers(0, 2))] = draw(st.integers(-1, n + 1))
        elif op == "len":
            items[i][1] = items[i][1][: draw(st.integers(0, 24))]
    lines = ["[GraphicalEdit]", "Type=0", *(f"{k}={v}" for k, v in head.items()), "Name=fuzz"]
    for i, (typ, prm) in enumerate(items):
        lines += [f"[Item{i}]", f"Name=item{i}", f"Type={typ}", "Prm=" + ",".join(map(str, prm))]
    for k, (m, o, f) in enumerate(links):
        lines += [f"[Link{k}]", f"Main={m}", f"Origin={o}", f"Final={f}"]
    if draw(st.integers(0, 4)) == 0:
        k = draw(st.integers(0, len(lines)))
        lines.insert(k, draw(st.sampled_from(["garbage", "=", "[", "[Item0]", "Prm", "%(x)s=1", "\x00", "\uff1b"])))
    return draw(st.sampled_from(["\r\n", "\n"])).join(lines).encode(draw(st.sampled_from(["utf-8", "cp932"])),
                                                                       errors="replace")


@settings(FUZZ, max_examples=500)
@given(data=rcb_texts(), hold=st.sampled_from([0.0, 0.5, 2.0]))
def test_rcb_reader(data, hold):
    p = WORK / "fuzz.RCB"
    p.write_bytes(data)
    try:
        m = read_rcb(p, button_hold_s=hold, max_duration_s=20.0, rate_hz=25.0)
    except RCBFormatError as exc:
        documented(exc, "fuzz.RCB")
    else:
        assert m.joint_names == JOINT_NAMES and np.isfinite(m.q).all()


# -- knowledge ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def knowledge_files():
    from imitlab.imitator import Imitator
    from imitlab.motion import load_motion
    from imitlab.paths import data_dir
    m = load_motion(data_dir() / "radio_gymnastics" / "A.csv").select(["l_elbow", "r_knee"]).slice(0, 2.5)
    im = Imitator()
    im.imitate(m)
    im.imitate(m, "A2")
    d = im.knowledge.save(WORK / "kb")
    man = json.loads((d / "manifest.json").read_text())
    with np.load(d / man["arrays"], allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return man, arrays


JSON = st.recursive(st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats() | st.text(max_size=12),
                    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=6), c, max_size=3),
                    max_leaves=6)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for k, v in enumerate(obj):
            yield from _paths(v, (*prefix, k))


@settings(FUZZ, max_examples=400)
@given(data=st.data())
def test_knowledge_reader(knowledge_files, data):
    man, arrays = json.loads(json.dumps(knowledge_files[0])), dict(knowledge_files[1])
    kind = data.draw(st.sampled_from(["manifest", "manifest", "arrays", "bytes"]))
    raw_manifest = None
    if kind == "manifest":
        paths = [p for p in _paths(man) if p]
        for _ in range(data.draw(st.integers(1, 3))):
            path = data.draw(st.sampled_from(paths))
            parent = man
            try:
                for k in path[:-1]:
                    parent = parent[k]
                if data.draw(st.booleans()):
                    parent[path[-1]] = data.draw(JSON)
                elif isinstance(parent, dict):
                    parent.pop(path[-1], None)
            except (KeyError, IndexError, TypeError):
                pass
    elif kind == "arrays":
        key = data.draw(st.sampled_from(sorted(arrays)))
        arrays[key] = data.draw(st.sampled_from([
            np.zeros(0), np.zeros((3, 3)), np.array(np.nan), np.array([1e308, -1e308]), np.array(["x"]),
            np.arange(4, dtype=np.int8), np.ones((2, 2, 2)), np.array(object(), dtype=object), np.array(10**9)]))
        if data.draw(st.booleans()):
            arrays.pop(data.draw(st.sampled_from(sorted(arrays))), None)
    else:
        raw_manifest = data.draw(st.binary(max_size=200))
    d = WORK / "fuzzkb"
    d.mkdir(exist_ok=True)
    for f in d.iterdir():
        f.unlink()
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    blob = buf.getvalue()
    if kind == "arrays":  # a consistent checksum, so that the arrays themselves are read
        digest = hashlib.sha256(blob).hexdigest()
        man["sha256"], man["arrays"] = digest, f"arrays-{digest[:16]}.npz"
    name = man["arrays"] if isinstance(man.get("arrays"), str) and "/" not in man["arrays"] else "arrays-x.npz"
    if name not in ("", ".", ".."):
        (d / name).write_bytes(blob)
    (d / "manifest.json").write_bytes(raw_manifest if raw_manifest is not None else json.dumps(man).encode())
    try:
        kb = MotionKnowledge.load(d)
    except KnowledgeError as exc:
        documented(exc, str(d))
    else:
        assert isinstance(kb.params, dict) and kb.params


# -- mocap -------------------------------------------------------------------------------------------
HAVE_MOCAP = importlib.util.find_spec("imitlab.io.mocap") is not None
BVH_LINES = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation "
             "Yrotation Xrotation", "JOINT Leg", "{", "OFFSET 0 -2 0", "CHANNELS 3 Zrotation Yrotation Xrotation",
             "End Site", "{", "OFFSET 0 -1.5 0", "}", "}", "}", "MOTION", "Frames: 2", "Frame Time: 0.0083333",
             "0 10 0 0 0 0 0 0 30", "0 10 0 0 0 0 0 0 40"]
BVH_BAD = ["", "{", "}", "CHANNELS 99 X", "CHANNELS 3 Qrotation Yrotation Xrotation", "OFFSET a b c", "Frames: -1",
           "Frames: 10", "Frame Time: 0", "Frame Time: nan", "0 1", "1e400 0 0 0 0 0 0 0 0", "JOINT", "End Site",
           "ROOT", "MOTION", "nan nan nan nan nan nan nan nan nan", "\x00", "Frames: 99999999999",
           # wrong and huge frame counts, frame times the filter cannot serve, values out of range
           "Frames: 0", "Frames: -5", "Frames: 10000000000", "Frames: 1", "Frames: 3", "Frame Time: 1e-300",
           "Frame Time: 1", "Frame Time: 1e300", "Frame Time: -0.01", "0 10 0 0 0 0 0 0 1e308",
           "0 10 0 0 0 0 0 0 -1e7", "0 10 0 inf 0 0 0 0 0", "0 10 0 0 0 0 0 0 30 0", "OFFSET 0 0 0",
           "CHANNELS 3 Xrotation Zrotation Yrotation", "CHANNELS 0", "OFFSET 1e308 0 0", "0 10 0 0 0 0 0 0 30\v1"]
MOCAP_NEWLINES = ["\n", "\r\n", "\r", "\n\r", "\x85", "\u2028", "\v", "\n\n"]


def _mutate(draw, lines, bad, ops=(1, 4), newlines=MOCAP_NEWLINES, truncate=4):
    for _ in range(draw(st.integers(*ops))):
        k = draw(st.sampled_from(range(len(lines))))  # any line alike (integers() favours the first)
        op = draw(st.sampled_from(["replace", "insert", "delete", "duplicate"]))
        tok = draw(st.sampled_from(bad))
        if op == "replace":
            lines[k] = tok
        elif op == "insert":
            lines.insert(k, tok)
        elif op == "duplicate":
            lines.insert(k, lines[k])
        elif len(lines) > 1:
            del lines[k]
    text = draw(st.sampled_from(newlines)).join(lines)
    if draw(st.integers(0, truncate - 1)) == 0:  # truncated anywhere, even inside a number
        text = text[: len(text) * draw(st.sampled_from(range(1000))) // 1000]  # sampled: integers favour 0
    return text


@st.composite
def bvh_texts(draw):
    if draw(st.integers(0, 4)) == 0:
        return draw(st.text(max_size=300))
    return _mutate(draw, list(BVH_LINES), BVH_BAD)


def _read_mocap(read, p, data, sparse):
    """Write, maybe grow sparse past the size limit, and read: the result or the documented error."""
    from imitlab.io.mocap import MAX_MOCAP_BYTES, MocapFormatError

    p.write_text(data, encoding="utf-8")
    if sparse:
        with open(p, "r+b") as f:
            f.truncate(MAX_MOCAP_BYTES + 1)
    try:
        clip = read(p)
    except MocapFormatError as exc:
        documented(exc, p.name)
        if sparse:
            assert "larger than" in str(exc)
        return None
    assert not sparse
    assert clip.n_frames >= 1 and np.isfinite(clip.rotations).all() and np.isfinite(clip.ends).all()
    return clip


@pytest.mark.skipif(not HAVE_MOCAP, reason="imitlab.io.mocap is not there yet")
@settings(FUZZ, max_examples=400)
@given(text=bvh_texts(), sparse=st.sampled_from([False] * 19 + [True]))
def test_mocap_bvh_reader(text, sparse):
    from imitlab.io.mocap import read_bvh

    clip = _read_mocap(read_bvh, WORK / "fuzz.bvh", text, sparse)
    if clip is not None:  # Frames: agrees with the data lines (LF, CR, CRLF only), the rate in range
        lines = re.split(r"\r\n|\r|\n", text)
        m = next(k for k, s in enumerate(lines) if s.split() and s.split()[0].upper() == "MOTION")
        assert clip.n_frames == sum(1 for s in lines[m + 1:] if s.strip()) - 2
        assert 1.0 <= clip.rate_hz <= 1e4


AMC_LINES = [":FULLY-SPECIFIED", ":DEGREES", "1", "root 0 10 0 0 0 0", "lfemur 10 0 0", "ltibia 30", "2",
             "root 0 10 0 0 0 0", "lfemur 20 0 0", "ltibia 40", "3", "root 0 10 0 0 0 5", "lfemur 25 0 0",
             "ltibia 45"]
AMC_BAD = ["", "4", "1", "0", "99", "root 0 10 0 0 0", "root 0 10 0 0 0 0 0", "lfemur nan 0 0", "lfemur inf 0 0",
           "ltibia 1e308", "ltibia -1e400", "ltibia 1e7", "ltibia 3O", "lknee 3", ":RADIANS", ":DEGREES", "ltibia",
           "lfemur 1 2", "\x00", "# comment", "ltibia 30 40", "root 1e308 0 0 0 0 0"]


@st.composite
def amc_texts(draw):
    if draw(st.integers(0, 5)) == 0:
        return draw(st.text(max_size=200))
    return _mutate(draw, list(AMC_LINES), AMC_BAD)


@pytest.mark.skipif(not HAVE_MOCAP, reason="imitlab.io.mocap is not there yet")
@settings(FUZZ, max_examples=300)
@given(text=amc_texts(), sparse=st.sampled_from([False] * 19 + [True]))
def test_mocap_amc_reader(text, sparse):
    from imitlab.io.mocap import read_amc, read_asf
    from tests.test_mocap import ASF

    asf = WORK / "fuzz.asf"
    if not asf.exists():
        asf.write_text(ASF)
    sk = read_asf(asf)
    _read_mocap(lambda p: read_amc(p, sk), WORK / "fuzz.amc", text, sparse)


def _person_lines():
    """A whole person (tests.test_mocap's synthetic CMU-named skeleton), 0.2 s at 30 Hz: it retargets."""
    from tests.test_mocap import synth_bvh

    return synth_bvh(WORK / "person.bvh", seconds=0.2, rate=30.0).read_text().split("\n")[:-1]


@st.composite
def person_texts(draw, base):
    bad = BVH_BAD + ["JOINT LeftArm", "End Site", "Frames: 7", "0 " * 66, "CHANNELS 3 Zrotation Zrotation Xrotation"]
    return _mutate(draw, list(base), bad, ops=(0, 2), newlines=["\n", "\r\n", "\r"], truncate=8)


@pytest.mark.skipif(not HAVE_MOCAP, reason="imitlab.io.mocap is not there yet")
@settings(FUZZ, max_examples=60)
@given(data=st.data())
def test_mocap_cli_never_exits_1(data):
    """A person's BVH, mutated: the command line retargets it (exit 0) or refuses it in one line naming the
    file (exit 2); never a traceback or exit 1."""
    import contextlib

    from imitlab.cli import main

    text = data.draw(person_texts(_person_lines()))
    p = WORK / "cli.bvh"
    p.write_text(text, encoding="utf-8")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["import-mocap", str(p), "--out", str(WORK / "cli.csv"), "--no-balance"])
    if code == 0:
        assert err.getvalue() == "" and np.isfinite(Motion.from_csv_text((WORK / "cli.csv").read_text()).q).all()
    else:
        assert code == 2 and err.getvalue().count("\n") == 1 and "cli.bvh" in err.getvalue(), (code, err.getvalue())


# -- the RCB exporter ------------------------------------------------------------------------------
@st.composite
def small_motions(draw):
    joints = draw(st.lists(st.sampled_from(["l_elbow", "r_elbow", "l_knee", "neck_yaw"]), min_size=1, max_size=3,
                           unique=True))
    rate = draw(st.sampled_from([10.0, 50.0, 100.0, 30.0]))
    n = draw(st.integers(2, 60))
    t = np.arange(n) / rate + draw(st.sampled_from([0.0, 3.0]))
    knots = draw(st.lists(st.floats(-50, 50), min_size=2, max_size=6))
    q = np.column_stack([np.interp(np.linspace(0, 1, n), np.linspace(0, 1, len(knots)), np.roll(knots, k))
                         for k in range(len(joints))])
    return Motion("fuzz", t, q, joints)


@settings(FUZZ, max_examples=40)
@given(m=small_motions(), tol=st.sampled_from([0.1, 1.0, 5.0]))
def test_rcb_exporter(m, tol):
    from imitlab.io.rcb import TICK_S, V_MAX, parse_rcb_text, plan_rcb, speed_bound
    try:
        plan = plan_rcb(m, tol_deg=tol)
    except ValueError as exc:
        assert m.duration < TICK_S and "RCB step" in str(exc)
        return
    rcb = parse_rcb_text(plan.text, "fuzz")
    assert len(rcb.items) == plan.steps >= 1
    # the player starts at the zero pose: reaching the first frame may take longer than the motion
    reach = np.abs(m.q[0]).max() / V_MAX + TICK_S
    assert abs(plan.duration_s - m.duration) <= max(0.01 * m.duration, TICK_S) or plan.duration_s <= reach + 1e-9
    assert plan.max_error_deg >= speed_bound(m)[0] - 1e-6
    assert plan.max_error_deg >= plan.bound_deg - 1e-6  # the step bound (with its holds) is a bound too


@pytest.mark.skipif(not HAVE_MOCAP, reason="imitlab.io.mocap is not there yet")
def test_mocap_bvh_end_site_after_unbalanced_braces():
    """Found by a 4,000-example run of the fuzz: an End Site after unbalanced braces was an IndexError."""
    from imitlab.io.mocap import MocapFormatError, read_bvh
    lines = list(BVH_LINES)
    lines[0] = ""
    lines[6] = ""  # JOINT Leg's "{"
    lines[10], lines[11] = "}", "{"
    p = WORK / "unbalanced.bvh"
    p.write_text("\n".join(lines), encoding="utf-8")
    with pytest.raises(MocapFormatError) as err:
        read_bvh(p)
    documented(err.value, "unbalanced.bvh")
