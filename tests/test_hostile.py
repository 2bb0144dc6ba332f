"""Issue 13, the hostile user's cases: every one gives the right result or one line and exit code 2.

Each case names the file, the line or the option, and nothing computes before its inputs are
checked (the expensive step is replaced by one that fails the test if it is reached).
"""

import json
import tracemalloc

import numpy as np
import pytest

from imitlab import cli
from imitlab.cli import main
from imitlab.io.mocap import MocapFormatError
from imitlab.io.rcb import RCBFormatError, parse_rcb, read_rcb
from imitlab.knowledge import KnowledgeError, MotionKnowledge
from imitlab.motion import MAX_DURATION_S, MAX_FRAMES, Motion, MotionFormatError, load_motion
from imitlab.paths import data_dir

M = data_dir() / "radio_gymnastics"
HEADER = "time_s," + ",".join(__import__("imitlab").JOINT_NAMES)


def one_line_error(capsys, args, *needles):
    """Run the CLI in-process: exit code 2 and one line on stderr that holds every needle."""
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("imitlab: error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, (n, err)
    return err


def csv_text(rows, header=HEADER):
    return header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"


@pytest.fixture
def never(monkeypatch):
    """Make a function fail the test if it is called: the option must be refused before it."""
    def patch(obj, name):
        def boom(*a, **k):
            raise AssertionError(f"{name} ran although an option was bad")
        monkeypatch.setattr(obj, name, boom)
    return patch


# -- 4. tracebacks where one line was promised --------------------------------------------------------
@pytest.mark.parametrize("rate", ["0", "-1", "nan", "inf", "1e7", "1_0"])
def test_import_rcb_rate(capsys, tmp_path, rate):
    one_line_error(capsys, ["import-rcb", str(tmp_path / "x.RCB"), "--rate", rate], "--rate")


@pytest.mark.parametrize("args, needle", [
    (["experiment", "--states", "300", "--no-physics"], "300"),
    (["orders", "--states", "300"], "300"),
    (["experiment", "--levels", "-3", "--no-physics"], "--levels"),
    (["experiment", "--levels", "2.5", "--no-physics"], "--levels must be an integer"),
    (["sweep", "--param", "levels", "--values", "6", "--jobs", "0"], "--jobs"),
    (["sweep", "--param", "levels", "--values", "6", "--jobs", "-3"], "--jobs"),
    (["orders", "--motions", ""], "--motions is empty"),
    (["orders", "--top", "-1"], "--top"),
    (["orders", "--top", "0"], "--top"),
    (["experiment", "--threshold", "-inf"], "--threshold must be a finite number"),
    (["experiment", "--threshold", "1_0"], "--threshold must be a number"),
    (["experiment", "--threshold", "\uff11\uff10"], "--threshold must be a number"),  # full-width 10
])
def test_model_options(capsys, args, needle):
    one_line_error(capsys, args, needle)


@pytest.mark.parametrize("first", ["", "\v", "\f", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", " "])
def test_csv_first_line_blank_or_odd_whitespace(tmp_path, capsys, first):
    p = tmp_path / "odd.csv"
    p.write_text(first + "\n" + csv_text([[0] + [0] * 17, [0.1] + [0] * 17]), encoding="utf-8")
    with pytest.raises(MotionFormatError, match="line 1") as err:
        load_motion(p)
    assert "odd.csv" in str(err.value)
    one_line_error(capsys, ["export-rcb", str(p), "--out", str(tmp_path / "o.RCB")], "odd.csv", "line 1")


def test_csv_line_breaks_are_lf_cr_crlf_only(tmp_path):
    rows = [[0] + [0] * 17, [0.1] + [1] * 17, [0.2] + [2] * 17]
    for nl in ("\n", "\r\n", "\r"):
        p = tmp_path / "nl.csv"
        p.write_text(csv_text(rows).replace("\n", nl), encoding="utf-8", newline="")
        assert len(load_motion(p)) == 3
    # a vertical tab inside a row is not a line break: line 3 is one bad row
    p.write_text(csv_text(rows).replace("0.1,", "0.1\v,"), encoding="utf-8")
    with pytest.raises(MotionFormatError, match=r"nl.csv, line 3, column 1 \('time_s'\): not a number"):
        load_motion(p)


def test_csv_huge_field(tmp_path, capsys):
    p = tmp_path / "wide.csv"
    p.write_text(csv_text([[0] + [0] * 17, ["1" * 200_000] + [0] * 17]), encoding="utf-8")
    with pytest.raises(MotionFormatError, match=r"wide.csv, line 3") as err:
        load_motion(p)
    assert len(str(err.value)) < 300
    one_line_error(capsys, ["imitate", str(p)], "wide.csv", "line 3")


def test_imitate_out_is_a_folder_refused_before_computing(tmp_path, capsys, never):
    from imitlab import imitator
    never(imitator.Imitator, "imitate")
    one_line_error(capsys, ["imitate", str(M / "B.csv"), "--out", str(tmp_path)], "--out", str(tmp_path))


def test_imitate_knowledge_is_a_file_refused_before_computing(tmp_path, capsys, never):
    from imitlab import imitator
    never(imitator.Imitator, "imitate")
    f = tmp_path / "kb"
    f.write_text("not a folder")
    one_line_error(capsys, ["imitate", str(M / "B.csv"), "--knowledge", str(f)], "--knowledge", "kb")
    assert f.read_text() == "not a folder"


def test_make_motions_out_is_a_file(tmp_path, capsys, never):
    from imitlab import gymnastics
    never(gymnastics, "make_all")
    f = tmp_path / "file"
    f.write_text("x")
    one_line_error(capsys, ["make-motions", "--out", str(f)], "--out", "not a folder")


def test_export_rcb_into_a_missing_folder_makes_it(tmp_path, capsys):
    out = tmp_path / "missing_dir" / "B.RCB"
    assert main(["export-rcb", str(M / "B.csv"), "--out", str(out)]) == 0
    assert read_rcb(out).duration == pytest.approx(load_motion(M / "B.csv").duration, rel=0.01)
    one_line_error(capsys, ["export-rcb", str(M / "B.csv"), "--out", str(tmp_path)], "is a folder")
    (tmp_path / "f").write_text("x")
    one_line_error(capsys, ["export-rcb", str(M / "B.csv"), "--out", str(tmp_path / "f" / "x.RCB")], "is a file")


@pytest.mark.parametrize("tol", ["nan", "inf", "0", "-1", "x"])
def test_export_rcb_tolerance(tmp_path, capsys, tol):
    one_line_error(capsys, ["export-rcb", str(M / "B.csv"), "--out", str(tmp_path / "o.RCB"), "--tolerance", tol],
                   "--tolerance")
    assert not (tmp_path / "o.RCB").exists()


@pytest.mark.parametrize("arrays", [5, None, [], {"a": 1}, "../../etc/passwd", "arrays-zz.npz"])
def test_manifest_arrays_of_the_wrong_type(kb_dir, arrays):
    man = json.loads((kb_dir / "manifest.json").read_text())
    man["arrays"] = arrays
    (kb_dir / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(KnowledgeError, match="manifest.json: arrays must name"):
        MotionKnowledge.load(kb_dir)


@pytest.mark.parametrize("edit, match", [
    (lambda m: m.pop("params"), "has no params"),
    (lambda m: m.update(params=[1]), "params must be an object"),
    (lambda m: m.update(params={}), "params is empty"),
    (lambda m: m.update(db_k=5), "db_k must be a list"),
    (lambda m: m["db_k"][0].update(joint=7), r"db_k\[0\].joint must be a string"),
    (lambda m: m["db_k"][0].update(n_obs=-2), r"db_k\[0\].n_obs must be a positive integer"),
    (lambda m: m["db_k"][0].update(symbol_params=None), "symbol_params must be an object"),
    (lambda m: m["db_k"][1].update(key=m["db_k"][0]["key"]), "is repeated"),
    (lambda m: m.update(sha256=None), "sha256 must be"),
    (lambda m: m.update(schema_version=True), "schema version True"),
])
def test_manifest_fields_checked(kb_dir, edit, match):
    man = json.loads((kb_dir / "manifest.json").read_text())
    edit(man)
    (kb_dir / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(KnowledgeError, match=match) as err:
        MotionKnowledge.load(kb_dir)
    assert "manifest.json" in str(err.value)


def test_bad_manifest_through_the_cli(kb_dir, capsys):
    man = json.loads((kb_dir / "manifest.json").read_text())
    man["arrays"] = None
    (kb_dir / "manifest.json").write_text(json.dumps(man))
    one_line_error(capsys, ["imitate", str(M / "B.csv"), "--knowledge", str(kb_dir)], "manifest.json")


@pytest.fixture
def kb_dir(tmp_path):
    """A real knowledge directory (two joints of a short motion learned)."""
    from imitlab.imitator import Imitator
    m = load_motion(M / "A.csv").select(["l_elbow", "r_elbow"]).slice(0, 2.5)
    im = Imitator()
    im.imitate(m)
    return im.knowledge.save(tmp_path / "kb")


# -- 5. small files that demand huge memory or come out silently wrong --------------------------------
def test_two_rows_a_million_seconds_apart(tmp_path, capsys):
    p = tmp_path / "long.csv"
    p.write_text(csv_text([[0] + [0] * 17, [1e6] + [0] * 17]), encoding="utf-8")
    tracemalloc.start()
    try:
        with pytest.raises(MotionFormatError, match=f"long.csv: lasts 1e\\+06 s: longer than the {MAX_DURATION_S:g} s"):
            load_motion(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5e6
    one_line_error(capsys, ["imitate", str(p)], "long.csv", "longer than")


def test_too_many_frames_refused_before_parsing(tmp_path):
    text = HEADER + "\n" + "\n".join(f"{k},{','.join(['0'] * 17)}" for k in range(MAX_FRAMES + 1))
    with pytest.raises(MotionFormatError, match=f"{MAX_FRAMES + 1} frames: more than"):
        Motion.from_csv_text(text, source="big.csv")
    with pytest.raises(MotionFormatError, match="frames: more than"):
        load_motion(M / "A.csv").resample(1e9)


def _rcb(items, links=(), start=0, ctrl=1):
    lines = ["[GraphicalEdit]", "Type=0", f"Items={len(items)}", f"Links={len(links)}", f"Start={start}",
             "Name=test", f"Ctrl={ctrl}", ""]
    for i, (typ, prm) in enumerate(items):
        lines += [f"[Item{i}]", f"Name=item{i}", f"Type={typ}", "Prm=" + ",".join(map(str, prm)), ""]
    for k, (m, o, f) in enumerate(links):
        lines += [f"[Link{k}]", f"Main={m}", f"Origin={o}", f"Final={f}", ""]
    return "\r\n".join(lines)


def pose(speed=30, **channels):
    prm = [speed] + [32768] * 24
    for ch, v in channels.items():
        prm[1 + int(ch[1:])] = v
    return (0, prm)


@pytest.mark.parametrize("value", [-2**31, -10**30, 65536, 10**30])
def test_rcb_channel_out_of_range(tmp_path, value):
    p = tmp_path / "big.RCB"
    p.write_text(_rcb([pose(c1=value)]))
    tracemalloc.start()
    try:
        with pytest.raises(RCBFormatError, match=r"big.RCB: \[Item0\] Prm value 3 is .*outside 0…65535"):
            read_rcb(p)
        assert tracemalloc.get_traced_memory()[1] < 5e6
    finally:
        tracemalloc.stop()


def test_rcb_clipped_channel_times_the_clipped_angle(tmp_path):
    # channel 1 (l_shoulder_pitch, range −5…190.6 deg) = 0 is −5760 deg: clipped to −5 deg, so the
    # step lasts 5/v(30) + a tick, not 5760/v(30) (the Bow's 2.78 s became 56.4 s this way)
    from imitlab.io.rcb import TICK_S, speed_to_velocity
    from imitlab.joints import JOINT_LIMITS_DEG
    p = tmp_path / "zero.RCB"
    p.write_text(_rcb([pose(c1=0), pose(c1=16384)], [(0, 0, 1)]))
    m = read_rcb(p)
    lo = JOINT_LIMITS_DEG["l_shoulder_pitch"][0]
    expected = 2 * (abs(lo) / speed_to_velocity(30) + TICK_S)
    assert m.duration == pytest.approx(expected, abs=0.011)
    assert m.column("l_shoulder_pitch").min() == pytest.approx(lo)


# -- 6. negative option values ------------------------------------------------------------------------
def test_negative_values_reach_the_sweep(monkeypatch, capsys):
    from imitlab import experiments
    seen = {}

    def fake_sweep(param, values, **kw):
        seen.update(param=param, values=values, kw=kw)
        return []

    monkeypatch.setattr(experiments, "sweep", fake_sweep)
    assert main(["sweep", "--param", "threshold", "--values", "-50,-100,-200", "--jobs", "1", "--json"]) == 0
    assert seen["values"] == [-50.0, -100.0, -200.0]
    assert main(["sweep", "--param", "states", "--values", "10", "--threshold", "-1e2", "--json"]) == 0
    assert seen["kw"]["threshold"] == -100.0


@pytest.mark.parametrize("argv, joined", [
    (["experiment", "--threshold", "-1e2"], ["experiment", "--threshold=-1e2"]),
    (["experiment", "--threshold", "-.5"], ["experiment", "--threshold=-.5"]),
    (["experiment", "--threshold", "-inf"], ["experiment", "--threshold=-inf"]),
    (["experiment", "--no-physics", "--json"], ["experiment", "--no-physics", "--json"]),
    (["x", "--order", "--json"], ["x", "--order", "--json"]),
])
def test_negative_values_joined_to_their_option(argv, joined):
    assert cli._join_negative(argv) == joined


# -- 8. minor -----------------------------------------------------------------------------------------
def test_rcb_parse_errors_are_one_line_naming_the_file(tmp_path, capsys):
    p = tmp_path / "junk.RCB"
    p.write_text("garbage before any section\r\n[GraphicalEdit]\r\nItems=0\r\n")
    with pytest.raises(RCBFormatError) as err:
        parse_rcb(p)
    msg = str(err.value)
    assert "\n" not in msg and "<string>" not in msg and "junk.RCB: line 1" in msg
    p.write_text(_rcb([pose(c1=16384)]) + "\r\nno equals sign here\r\n")
    with pytest.raises(RCBFormatError, match=r"junk.RCB: line \d+: not a \[section\] or key=value line") as err:
        parse_rcb(p)
    assert "\n" not in str(err.value)
    one_line_error(capsys, ["import-rcb", str(p), "--out", str(tmp_path / "o.csv")], "junk.RCB", "line")


@pytest.mark.parametrize("cell", ["1_0.5", "\uff11.\uff15", "\u0661", "1,5", "0x10", "1e", "--1", "1.2.3"])
def test_csv_numbers_are_plain_ascii(tmp_path, cell):
    p = tmp_path / "num.csv"
    rows = [[0] + [0] * 17, [0.1] + [0] * 17]
    rows[1][3] = f'"{cell}"' if "," in cell else cell
    p.write_text(csv_text(rows), encoding="utf-8")
    with pytest.raises(MotionFormatError, match=r"num.csv, line 3, column 4 \('l_shoulder_roll'\): not a number"):
        load_motion(p)


@pytest.mark.parametrize("prm0, typ, match", [
    (0, 0, r"\[Item0\] speed 0 is outside 1"),
    (-5, 0, r"\[Item0\] Prm value 1 is -5"),
    (256, 0, r"\[Item0\] speed 256 is outside"),
    (30, 7, r"\[Item0\] Type=7 \(play another motion"),
    (30, 3, r"\[Item0\] Type=3 is not a pose"),
])
def test_rcb_speed_and_type(tmp_path, prm0, typ, match):
    p = tmp_path / "item.RCB"
    p.write_text(_rcb([(typ, [prm0] + [16384] * 24)]))
    with pytest.raises(RCBFormatError, match=match):
        read_rcb(p)


@pytest.mark.parametrize("text", ["1_0", "\uff11"])
def test_rcb_integers_are_plain_ascii(tmp_path, text):
    p = tmp_path / "int.RCB"
    p.write_text(_rcb([pose(c1=16384)]).replace("Items=1", f"Items={text}"))
    with pytest.raises(RCBFormatError, match="is not an integer"):
        parse_rcb(p)


@pytest.mark.parametrize("hold", ["nan", "-1", "inf"])
def test_button_hold(tmp_path, capsys, hold):
    one_line_error(capsys, ["import-rcb", str(tmp_path / "x.RCB"), "--button-hold", hold], "--button-hold")
    p = tmp_path / "ok.RCB"
    p.write_text(_rcb([pose(c1=16384)]))
    with pytest.raises(ValueError, match="button_hold_s"):
        read_rcb(p, button_hold_s=float(hold))


def test_length_errors_name_the_file(tmp_path, capsys):
    p = tmp_path / "short.csv"
    p.write_text(csv_text([[0] + [0] * 17]), encoding="utf-8")
    with pytest.raises(MotionFormatError, match="short.csv: a motion needs at least 2 frames"):
        load_motion(p)
    p.write_text(csv_text([[k / 50] + [0] * 17 for k in range(20)]), encoding="utf-8")  # 0.4 s: too short
    one_line_error(capsys, ["imitate", str(p)], "short.csv")


def test_orphan_temporary_files_go_at_the_next_save(tmp_path):
    import os
    import subprocess
    import sys

    from imitlab.paths import write_atomic
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    from imitlab import paths
    orphan = tmp_path / f".B.csv.imitlab-{paths._HOST}-{pid}-{'0' * 16}.tmp"
    orphan.write_bytes(b"half a file")
    live = tmp_path / f".C.csv.imitlab-{paths._HOST}-{os.getppid()}-{'1' * 16}.tmp"  # a live writer's
    live.write_bytes(b"in flight")
    other = tmp_path / ".notes.tmp"  # not imitlab's
    other.write_bytes(b"x")
    old = tmp_path / ".A.csv.abcdefgh.tmp"  # an earlier imitlab's, over an hour old
    old.write_bytes(b"x")
    os.utime(old, (1, 1))
    write_atomic(tmp_path / "A.csv", b"data")
    assert not orphan.exists() and not old.exists()
    assert live.exists() and other.exists()
    assert (tmp_path / "A.csv").read_bytes() == b"data"


def test_fresh_rcb_export_of_a_tiny_motion_is_not_stretched(tmp_path):
    # a 2 s motion that moves 0.5 deg: the old writer ran to 1,000 one-tick parts (32 s)
    t = np.arange(0, 2.0 + 1e-9, 0.02)
    q = np.zeros((len(t), 17))
    q[:, 3] = 0.5 * t / 2
    m = Motion("tiny", t, q)
    from imitlab.io.rcb import write_rcb
    back = read_rcb(write_rcb(m, tmp_path / "tiny.RCB"), rate_hz=50)
    assert back.duration == pytest.approx(2.0, abs=0.02 + 0.02)  # 1 %, and read back at 50 Hz
    assert np.abs(back.q[: len(m)] - m.q[: len(back)]).max() < 0.5


def test_export_of_a_motion_shorter_than_a_tick(tmp_path, capsys):
    p = tmp_path / "blink.csv"
    p.write_text(csv_text([[0] + [0] * 17, [0.01] + [1] * 17]), encoding="utf-8")
    one_line_error(capsys, ["export-rcb", str(p), "--out", str(tmp_path / "b.RCB")], "blink.csv", "32 ms")
    assert not (tmp_path / "b.RCB").exists()


# -- human motion input that cannot go silently wrong -----------------------------------------------
def _synth(tmp_path, name="p.bvh", **kw):
    from tests.test_mocap import synth_bvh

    return synth_bvh(tmp_path / name, **kw)


def _edit_bvh(path, fn):
    lines = path.read_text().split("\n")
    path.write_text("\n".join(fn(lines)))
    return path


def _line_of(path, prefix):
    return next(k + 1 for k, s in enumerate(path.read_text().split("\n")) if s.startswith(prefix))


@pytest.mark.parametrize("frames, needle", [("0", "at least one frame"), ("-5", "at least one frame"),
                                            ("10000000000", "more than the 200000"), ("1200", "frame 1200 starts here"),
                                            ("400", "(truncated?)")])
def test_bvh_frames_line_checked_against_the_data(tmp_path, capsys, frames, needle):
    p = _edit_bvh(_synth(tmp_path), lambda ls: [f"Frames: {frames}" if s.startswith("Frames:") else s for s in ls])
    if frames == "1200":  # a longer file: 1,200 frames declared, 1,440 there
        p = _edit_bvh(_synth(tmp_path, seconds=12.0), lambda ls: [f"Frames: {frames}" if s.startswith("Frames:")
                                                                   else s for s in ls])
    tracemalloc.start()
    try:
        with pytest.raises(MocapFormatError, match="line ") as exc:
            __import__("imitlab.io.mocap").io.mocap.read_bvh(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6  # never the 6.98 TiB a declared 10^10 frames asked for
    msg = str(exc.value)
    assert needle in msg and "p.bvh" in msg
    if frames in ("0", "-5", "10000000000"):
        assert f"line {_line_of(p, 'Frames:')}" in msg
    if frames == "1200":
        assert f"line {_line_of(p, 'Frame Time:') + 1201}" in msg  # the first frame past the declared ones
    one_line_error(capsys, ["import-mocap", str(p), "--out", str(tmp_path / "o.csv")], "p.bvh", needle)
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("text, needle", [("1e-300", "outside 0.0001–1 s"), ("0", "outside"), ("nan", "finite"),
                                          ("5", "outside")])
def test_bvh_frame_time_range(tmp_path, capsys, text, needle):
    p = _edit_bvh(_synth(tmp_path),
                  lambda ls: [f"Frame Time: {text}" if s.startswith("Frame Time:") else s for s in ls])
    one_line_error(capsys, ["import-mocap", str(p)], "p.bvh", f"line {_line_of(p, 'Frame Time:')}", needle)


def test_slow_capture_is_reported_and_cutoff_can_change(tmp_path, capsys):
    """Frame Time: 1 (1 Hz): the 8 Hz low-pass cannot serve it; it says so, and --cutoff serves it."""
    p = _edit_bvh(_synth(tmp_path, seconds=2.0, rate=120.0),
                  lambda ls: [("Frame Time: 1" if s.startswith("Frame Time:") else s) for s in ls])
    one_line_error(capsys, ["import-mocap", str(p), "--out", str(tmp_path / "o.csv")], "p.bvh", "captured at 1 Hz",
                   "--cutoff")
    assert main(["import-mocap", str(p), "--cutoff", "0.4", "--out", str(tmp_path / "o.csv"), "--json",
                 "--no-balance"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["frames"] == 239 * 50 + 1  # 240 frames of 1 s, at 50 Hz
    one_line_error(capsys, ["import-mocap", str(p), "--cutoff", "30"], "--cutoff")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e308", "1e400"])
def test_amc_values_finite_and_bounded(tmp_path, capsys, value):
    from tests.test_mocap import AMC, ASF

    (tmp_path / "t.asf").write_text(ASF)
    (tmp_path / "t.amc").write_text(AMC.replace("ltibia 40", f"ltibia {value}"))
    with pytest.raises(MocapFormatError, match=r"t\.amc, line 10: bone 'ltibia'"):
        __import__("imitlab.io.mocap").io.mocap.read_amc(tmp_path / "t.amc", tmp_path / "t.asf")
    one_line_error(capsys, ["import-mocap", str(tmp_path / "t.amc"), "--asf", str(tmp_path / "t.asf")],
                   "t.amc", "line 10", "ltibia")


@pytest.mark.parametrize("value", ["nan", "1e308", "-1e7"])
def test_bvh_values_finite_and_bounded(tmp_path, capsys, value):
    p = _synth(tmp_path)
    k = _line_of(p, "Frame Time:") + 5  # frame 4
    p = _edit_bvh(p, lambda ls: ls[:k - 1] + [" ".join(ls[k - 1].split()[:-1] + [value])] + ls[k:])
    one_line_error(capsys, ["import-mocap", str(p)], "p.bvh", f"line {k}", "frame 4")


def test_one_frame_amc_names_the_file(tmp_path, capsys):
    from tests.test_mocap import AMC, ASF

    (tmp_path / "t.asf").write_text(ASF)
    (tmp_path / "one.amc").write_text(AMC.split("2\n")[0])
    one_line_error(capsys, ["import-mocap", str(tmp_path / "one.amc"), "--asf", str(tmp_path / "t.asf")],
                   "one.amc", "at least 2")
    p = _edit_bvh(_synth(tmp_path), lambda ls: [("Frames: 1" if s.startswith("Frames:") else s) for s in ls])
    p.write_text("\n".join(p.read_text().split("\n")[: _line_of(p, "Frame Time:") + 1]))
    one_line_error(capsys, ["import-mocap", str(p)], "p.bvh", "1 frame; a motion needs at least 2")


@pytest.mark.parametrize("kind", ["bvh", "amc"])
def test_a_gigabyte_file_is_refused_before_it_is_read(tmp_path, capsys, kind):
    """Sparse: no disk time.  Refused on its size, before a byte is read (the time is in the report)."""
    p = tmp_path / f"huge.{kind}"
    p.write_text("HIERARCHY\n" if kind == "bvh" else ":FULLY-SPECIFIED\n")
    with open(p, "r+b") as f:
        f.truncate(1 << 30)
    from tests.test_mocap import ASF

    (tmp_path / "t.asf").write_text(ASF)
    tracemalloc.start()
    try:
        with pytest.raises(MocapFormatError, match="larger than the"):
            __import__("imitlab.io.mocap").io.mocap.load_mocap(p, tmp_path / "t.asf")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5e6
    args = ["import-mocap", str(p)] + (["--asf", str(tmp_path / "t.asf")] if kind == "amc" else [])
    one_line_error(capsys, args, f"huge.{kind}", "1073741824 bytes")


@pytest.mark.parametrize("where", ["folder", "below a file", "unwritable"])
def test_import_mocap_out_checked_before_computing(tmp_path, capsys, never, where):
    import imitlab.io.mocap
    import imitlab.retarget

    p = _synth(tmp_path)
    (tmp_path / "afile").write_text("x")
    out = {"folder": tmp_path, "below a file": tmp_path / "afile" / "o.csv",
           "unwritable": "/proc/imitlab-nowhere/o.csv"}[where]
    never(imitlab.retarget, "retarget")
    never(imitlab.io.mocap, "load_mocap")
    one_line_error(capsys, ["import-mocap", str(p), "--out", str(out)], "--out", str(out))


def test_asf_with_a_bvh_is_an_error(tmp_path, capsys, never):
    import imitlab.io.mocap

    never(imitlab.io.mocap, "load_mocap")
    one_line_error(capsys, ["import-mocap", str(_synth(tmp_path)), "--asf", str(tmp_path / "missing.asf")],
                   "--asf", "missing.asf", "only an AMC file")


def test_label_segment_after_the_motion_ends(tmp_path, capsys):
    """A JumpJack run after the motion ends (the 3 s BVH): the real one, inside the motion, is cut."""
    p = _synth(tmp_path, seconds=6.0)
    labels = tmp_path / "l.txt"
    labels.write_text(" ".join(["1"] * 50 + ["2"] * 20 + ["1"] * 10) + "\n")  # JumpJack 0-5 s, Jog, JumpJack 7-8 s
    assert main(["import-mocap", str(p), "--labels", str(labels), "--segment", "JumpJack", "--out",
                 str(tmp_path / "o.csv"), "--json", "--no-balance"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["cycles"] == 3 and rep["period_s"] == pytest.approx(1.5, rel=0.01)
    labels.write_text(" ".join(["2"] * 60 + ["1"] * 30) + "\n")  # JumpJack only at 6-9 s, after the end
    one_line_error(capsys, ["import-mocap", str(p), "--labels", str(labels), "--segment", "JumpJack"],
                   "l.txt", "no JumpJack segment inside the motion", "after the motion ends")


def test_bvh_line_endings(tmp_path):
    """LF, CRLF and CR read alike; \\v, \\x85 and \\u2028 are not line breaks (the line numbers are an editor's)."""
    from imitlab.io.mocap import read_bvh

    ref = read_bvh(_synth(tmp_path, "lf.bvh"))
    for nl in ("\r\n", "\r"):
        c = read_bvh(_synth(tmp_path, "x.bvh", newline=nl))
        assert np.allclose(c.local, ref.local)
    p = _synth(tmp_path, "u.bvh")
    k = _line_of(p, "Frame Time:") + 3
    text = p.read_text().split("\n")
    text[k - 1] = text[k - 1] + "\u2028" + text[k]
    del text[k]
    p.write_text("\n".join(text))
    with pytest.raises(MocapFormatError, match=f"u.bvh, line {k}: frame 2 has"):
        read_bvh(p)


@pytest.mark.shared
def test_human_data_lacking_a_segment_is_one_line(shared, tmp_path, capsys):
    d = shared / "mocap" / "cmu"
    for f in d.iterdir():
        (tmp_path / f.name).symlink_to(f)
    lab = tmp_path / "14_14_labels10fps.txt"
    lab.unlink()
    lab.write_text((d / lab.name).read_text().replace("4", "5"))  # KneeRaise (4) becomes ArmCircle (5)
    one_line_error(capsys, ["human", "--data", str(tmp_path), "--no-physics", "--json"], str(tmp_path),
                   "KneeRaise_14_14", "no KneeRaise segment in 14_14_labels10fps.txt")


def _flat_bvh(n_joints, frames, data_lines=0):
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0", "CHANNELS 3 Zrotation Yrotation Xrotation"]
    for k in range(n_joints - 1):
        lines += [f"JOINT J{k}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Yrotation Xrotation", "End Site", "{",
                  "OFFSET 0 1 0", "}", "}"]
    lines += ["}", "MOTION", f"Frames: {frames}", "Frame Time: 0.01"]
    lines += [" ".join(["0"] * (3 * n_joints))] * data_lines
    return "\n".join(lines) + "\n"


def test_bvh_joints_and_frame_bones_are_bounded(tmp_path):
    """A skeleton of 1,001 joints, and 5,000 frames of 1,000 joints (22 GB of arrays had they been made),
    are refused at the line that says so, before anything is allocated."""
    from imitlab.io.mocap import MAX_BONES, read_bvh

    p = tmp_path / "wide.bvh"
    p.write_text(_flat_bvh(MAX_BONES + 1, 2))
    with pytest.raises(MocapFormatError, match=f"wide.bvh, line \\d+: more than the {MAX_BONES} joints"):
        read_bvh(p)
    p.write_text(_flat_bvh(MAX_BONES, 5000))
    tracemalloc.start()
    try:
        with pytest.raises(MocapFormatError, match="wide.bvh, line \\d+: 5000 frames of 1000 bones: more than"):
            read_bvh(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6
    p.write_text(_flat_bvh(MAX_BONES, 3, data_lines=3))  # within the bounds it reads
    assert read_bvh(p).n_frames == 3
