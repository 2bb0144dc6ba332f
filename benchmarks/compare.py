"""``python -m benchmarks.compare BASE [HEAD] [--suites imitation experiments] [--rounds 2] [--calls]``: two
commits' benchmarks in one run, interleaved, and their ratios.

Each commit is exported from this repository (``git archive``: nothing is fetched) into a temporary
folder and its own ``python -m benchmarks SUITES`` runs there, in this environment, round after round:
BASE, HEAD, and HEAD again doing BASE's work: BASE's configuration (``IMITLAB_BENCH_CONFIG``: BASE's
defaults, and the readings BASE did not have set as the paper's preset sets them, i.e. off) on BASE's
motion data (``IMITLAB_DATA_DIR``).  The first two say
what a user of each commit's defaults waits; the last says whether the code got slower for the same
work.  Every figure is the median over the rounds; the ratio is HEAD ÷ BASE.

``--calls`` times the same figures one call at a time instead (:mod:`benchmarks.calls`): a worker
process per commit, BASE and HEAD at BASE's configuration alternating call by call, so that the ratio
compares calls made seconds apart; a whole suite takes minutes, over which the shared machine's speed
can change by a third.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"^(?P<label>\S.*?)\s+(?P<value>-?\d+(?:\.\d+)?) (?P<unit>ms|×)\b")
CONFIG_PROBE = "import json; from imitlab.config import ImitatorConfig as C; print(json.dumps(C().to_dict()))"
PRESET_PROBE = "import json; from imitlab.config import PAPER_PRESET as P; print(json.dumps(P))"


def export(rev: str, into: Path) -> Path:
    """The tree of ``rev`` in ``into/rev`` (git archive of this repository)."""
    out = into / re.sub(r"[^A-Za-z0-9_.-]", "_", rev)
    out.mkdir()
    tar = into / f"{out.name}.tar"
    with open(tar, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev], stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(out, filter="data")
    tar.unlink()
    return out


def run_python(tree: Path, args, env_extra=None) -> str:
    env = {**os.environ, "PYTHONPATH": str(tree), **(env_extra or {})}
    return subprocess.run([sys.executable, *args], cwd=tree, env=env, capture_output=True, text=True,
                          check=True).stdout


def start_config(base: Path, head: Path) -> dict:
    """BASE's defaults for HEAD's fields; a field BASE did not have takes the paper preset's value."""
    base_cfg = json.loads(run_python(base, ["-c", CONFIG_PROBE]))
    head_cfg = json.loads(run_python(head, ["-c", CONFIG_PROBE]))
    preset = json.loads(run_python(head, ["-c", PRESET_PROBE]))
    return {k: base_cfg[k] if k in base_cfg else preset.get(k, v) for k, v in head_cfg.items()
            if base_cfg.get(k, preset.get(k, v)) != v}


def figures(text: str) -> dict:
    """label → (value, unit) of every figure line of a benchmark's output."""
    out = {}
    for line in text.splitlines():
        m = LINE.match(line.strip())
        if m:
            out[m["label"].strip()] = (float(m["value"]), m["unit"])
    return out


class Worker:
    """A process of one commit's tree that times a figure per request (:mod:`benchmarks.calls`)."""

    def __init__(self, script: Path, tree: Path, env_extra: dict):
        env = {**os.environ, "PYTHONPATH": str(tree), **env_extra}
        self.proc = subprocess.Popen([sys.executable, str(script)], cwd=tree, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)
        self.tree = tree
        line = self.proc.stdout.readline()
        if not line.startswith("ready "):
            self.close()
            raise RuntimeError(f"the worker of {tree} did not start (it said {line.strip()!r}, "
                               f"exit status {self.proc.returncode})")
        self.labels = json.loads(line[len("ready "):])

    def time(self, label: str) -> float:
        """The seconds of one call of the figure ``label`` (a RuntimeError naming the tree and the figure
        if the worker refuses it, fails in it or has ended)."""
        try:
            self.proc.stdin.write(label + "\n")
            self.proc.stdin.flush()
        except OSError:
            pass  # the worker has ended: said below
        line = self.proc.stdout.readline()
        if line.startswith("time "):
            return float(line[len("time "):])
        ended = f"it ended (exit status {self.proc.poll()})"
        said = line[len("error "):].strip() if line.startswith("error ") else ended
        raise RuntimeError(f"the worker of {self.tree} could not time {label!r}: {said}")

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def compare_calls(base: Path, head: Path, cfg: dict, rounds: int, warmup: int) -> None:
    """Every figure timed call by call, BASE and HEAD@BASE cfg alternating within each round (seconds
    apart, not minutes: the shared machine's slow spells hit both alike); the ratio is the median of
    the per-call ratios, with their quartiles."""
    script = head / "benchmarks" / "calls.py"
    workers: dict = {}
    try:  # (a worker that fails to start, or an interruption, closes the ones started)
        workers["base"] = Worker(script, base, {})
        workers["head"] = Worker(script, head, {"IMITLAB_BENCH_CONFIG": json.dumps(cfg),
                                                "IMITLAB_DATA_DIR": str(base / "data" / "motions")})
        labels = workers["base"].labels
        times = {(w, label): [] for w in workers for label in labels}
        for r in range(warmup + rounds):
            for i, label in enumerate(labels):
                order = ["base", "head"] if (r + i) % 2 == 0 else ["head", "base"]
                got = {w: workers[w].time(label) for w in order}
                if r >= warmup:
                    for w, t in got.items():
                        times[(w, label)].append(t)
            print(f"round {r + 1} of {warmup + rounds}{' (warm-up)' if r < warmup else ''}", flush=True)
    finally:
        for w in workers.values():
            w.close()
    print(f"\n{'figure':<62} {'BASE':>9} {'HEAD@BASE cfg':>14} {'ratio':>6} {'quartiles':>11}")
    print(f"(medians over {rounds} rounds of one call each, the two commits alternating call by call)")
    for label in labels:
        b, h = times[("base", label)], times[("head", label)]
        ratios = sorted(y / x for x, y in zip(b, h, strict=True))
        q1, med, q3 = (statistics.quantiles(ratios, n=4, method="inclusive") if len(ratios) > 1
                       else (ratios[0],) * 3)  # (inclusive: quartiles within the ratios seen)
        flag = "  over 10%" if med > 1.10 else ""
        print(f"{label[:62]:<62} {1000 * statistics.median(b):>8.1f}m {1000 * statistics.median(h):>13.1f}m "
              f"{med:>6.2f} {q1:>5.2f}-{q3:<5.2f}{flag}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.compare", description=__doc__.split("\n\n")[0])
    ap.add_argument("base")
    ap.add_argument("head", nargs="?", default="HEAD")
    ap.add_argument("--suites", nargs="+", default=["imitation", "experiments"])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--no-head-defaults", action="store_true",
                    help="time HEAD only at BASE's configuration (the like-for-like comparison)")
    ap.add_argument("--calls", action="store_true",
                    help="time the figures call by call in two worker processes, alternating (benchmarks/calls.py), "
                         "instead of whole suites")
    ap.add_argument("--warmup", type=int, default=2, help="with --calls: rounds run before the timed ones")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="imitlab-compare-") as d:
        base, head = export(a.base, Path(d)), export(a.head, Path(d))
        cfg = start_config(base, head)
        print(f"BASE {a.base}, HEAD {a.head}; HEAD at BASE's configuration changes {json.dumps(cfg)}")
        if a.calls:
            compare_calls(base, head, cfg, a.rounds, a.warmup)
            return 0
        # the same work: BASE's configuration and BASE's motion data (a later commit may have regenerated it)
        runs = {"base": (base, {}), "head_at_base_config": (head, {"IMITLAB_BENCH_CONFIG": json.dumps(cfg),
                                                                   "IMITLAB_DATA_DIR": str(base / "data" / "motions")})}
        if not a.no_head_defaults:
            runs["head"] = (head, {})
        got: dict = {k: [] for k in runs}
        for r in range(a.rounds):
            names = list(runs) if r % 2 == 0 else list(runs)[::-1]  # who goes first alternates
            for name in names:
                tree, env = runs[name]
                print(f"round {r + 1}: {name} ...", flush=True)
                got[name].append(figures(run_python(tree, ["-m", "benchmarks", *a.suites], env)))
    print(f"\n{'figure':<62} {'BASE':>9} {'HEAD':>9} {'HEAD@BASE cfg':>14} {'ratio':>6}")
    print("(medians over the rounds; the ratio is the median over the rounds of HEAD@BASE cfg ÷ BASE in the same "
          "round)")
    def med(name, label):
        vals = [x[label][0] for x in got.get(name, []) if label in x]
        return statistics.median(vals) if vals else float("nan")

    for label, (_, unit) in got["base"][0].items():
        paired = [h[label][0] / b[label][0] for b, h in zip(got["base"], got["head_at_base_config"], strict=True)
                  if label in b and label in h and b[label][0]]
        ratio = statistics.median(paired) if paired else float("nan")
        flag = "" if unit == "×" or not paired or ratio <= 1.10 else "  over 10%"
        cells = "".join(f" {v:>8.1f}{unit[0]}" if v == v else f" {'—':>9}"
                        for v in (med("base", label), med("head", label)))
        hb = med("head_at_base_config", label)
        cells += f" {hb:>13.1f}{unit[0]}" if hb == hb else f" {'—':>14}"
        print(f"{label[:62]:<62}{cells} {ratio:>6.2f}{flag}" if paired else f"{label[:62]:<62}{cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
