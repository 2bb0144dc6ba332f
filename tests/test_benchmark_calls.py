"""The call-by-call benchmark worker (benchmarks/calls.py, `python -m benchmarks.compare --calls`): it
starts in a tree, times the figure it is asked for, refuses nothing silently and leaves no process."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.compare import Worker  # noqa: E402


@pytest.mark.slow
def test_the_worker_times_the_figures_it_is_asked_for_and_ends():
    w = Worker(ROOT / "benchmarks" / "calls.py", ROOT, {})
    try:
        assert "imitate A (17 joints learned) with a fresh Imitator" in w.labels
        assert "all 5040 orders from cached pieces (search, front, rules)" in w.labels
        t = [w.time("Th slider callback on A-G (decisions + grid, no browser)") for _ in range(3)]
        assert all(0 < x < 5 for x in t), t
        with pytest.raises(RuntimeError, match=r"could not time 'no such figure': no figure"):
            w.time("no such figure")
        assert w.time("Th slider callback on A-G (decisions + grid, no browser)") > 0  # still answering
    finally:
        w.close()
    assert w.proc.returncode == 0 and w.proc.poll() is not None  # nothing left running


def test_a_figure_that_fails_or_a_worker_that_ends_is_named(tmp_path):
    fake = tmp_path / "calls.py"
    fake.write_text("import sys, json\n"
                    "print('ready ' + json.dumps(['a', 'b']), flush=True)\n"
                    "for line in sys.stdin:\n"
                    "    print('error ValueError: broken' if line.strip() == 'a' else 'time 0.5', flush=True)\n"
                    "    if line.strip() == 'b': break\n")
    w = Worker(fake, ROOT, {})
    try:
        with pytest.raises(RuntimeError, match=r"could not time 'a': ValueError: broken"):
            w.time("a")
        assert w.time("b") == 0.5
        with pytest.raises(RuntimeError, match=r"could not time 'b': it ended"):
            w.time("b")
    finally:
        w.close()


def test_a_worker_that_cannot_start_is_named(tmp_path):
    broken = tmp_path / "calls.py"
    broken.write_text("raise SystemExit(3)\n")
    with pytest.raises(RuntimeError, match="did not start"):
        Worker(broken, ROOT, {})
    running = []
    for cmd in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            running.append(cmd.read_bytes())
        except OSError:  # a process that ended meanwhile
            pass
    assert not any(str(broken).encode() in c for c in running)
