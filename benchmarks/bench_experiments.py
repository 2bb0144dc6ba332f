"""The experiments: every learning order, ``experiment`` against hmmlearn alone, the Th slider."""

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import imitlab
from imitlab.experiments import all_orders, physics_column, precompute, table2
from imitlab.symbols import MotionSymbol

from .timing import median_time, report


def bench_orders(motions):
    def run():
        return all_orders(motions, "ABCDEFG")

    t = median_time(run, repeats=5)
    r = run()
    report("all 5040 orders of A-G: pieces + search, end to end", t, 1.0)
    print(f"  of which the search over 5040 orders from the pieces: {1000 * r['seconds']:.1f} ms; "
          f"least cost {min(o['cost'] for o in r['orders'])}, Pareto front {len(r['pareto'])} orders")


def _fit_alone(sequences, implementation):
    """hmmlearn's CategoricalHMM on the same sequences, from the same left-to-right start."""
    sym = MotionSymbol(20, 10)
    for o in sequences:
        sym.initial_hmm(o, implementation).fit(o.reshape(-1, 1))


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _paired(fns: dict, repeats: int) -> dict:
    """Time every function once per round, interleaved, so that a noisy spell of the machine hits
    all of them alike; returns each one's list of times."""
    for fn in fns.values():
        fn()  # warm up
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            times[k].append(_timed(fn))
    return times


def _ratio(times, a, b) -> float:
    """Median over rounds of time a / time b (paired, so the machine's noise mostly cancels)."""
    return float(np.median(np.array(times[a]) / np.array(times[b])))


def bench_experiment(motions):
    t2 = table2(motions)
    learned = [r.joints[j].steps["O"] for r in t2["results"] for j in r.joints if r.joints[j].learned]
    times = _paired({"scaling": lambda: _fit_alone(learned, "scaling"),
                     "log": lambda: _fit_alone(learned, "log"),
                     "table2": lambda: table2(motions),
                     "physics": lambda: physics_column(t2["results"])}, repeats=7)
    med = {k: float(np.median(v)) for k, v in times.items()}
    print(f"experiment A-G: {len(learned)} joints learned, so hmmlearn fits {len(learned)} sequences "
          "(timings interleaved, ratios are medians of paired rounds)")
    report("  hmmlearn alone, implementation='scaling' (what imitlab uses)", med["scaling"])
    report("  hmmlearn alone, implementation='log' (hmmlearn's default)", med["log"])
    report("  imitlab: recognise, learn, modify (Table II)", med["table2"])
    report("  the physics column alone (7 imitative motions in MuJoCo, 2 threads)", med["physics"], 0.6)
    print(f"  ratio Table II / hmmlearn alone: {_ratio(times, 'table2', 'scaling'):.2f}× (same implementation), "
          f"{_ratio(times, 'table2', 'log'):.2f}× (hmmlearn's default); budget 1.5× (the imitation: the "
          "physics column has its own budget)")
    # end to end, process against process: our command, and one that only imports hmmlearn and fits
    with tempfile.TemporaryDirectory() as d:
        seqs = Path(d) / "seqs.npz"
        np.savez(seqs, *learned)
        root = str(Path(__file__).parent.parent)
        code = (f"import sys, numpy as np; sys.path.insert(0, {root!r}); "
                "from benchmarks.bench_experiments import _fit_alone; "
                f"z = np.load({str(seqs)!r}); _fit_alone([z[k] for k in z.files], 'scaling')")
        out = {}

        def ours():
            out["json"] = subprocess.run([sys.executable, "-m", "imitlab", "experiment", "--json"],
                                         capture_output=True, text=True, check=True).stdout

        procs = _paired({"ours": ours, "alone": lambda: subprocess.run([sys.executable, "-c", code], check=True)},
                        repeats=3)
    report("`python -m imitlab experiment --json`, wall clock with start-up", float(np.median(procs["ours"])), 3.0)
    print(f"  of which inside the command: {1000 * json.loads(out['json'])['seconds']:.0f} ms")
    report("  a process that only imports hmmlearn and fits those sequences", float(np.median(procs["alone"])))
    print(f"  ratio, process against process: {_ratio(procs, 'ours', 'alone'):.2f}×")


def bench_threshold(motions):
    from imitlab.viz.panels import RecognitionPanel

    panel = RecognitionPanel(precompute(motions, min_threshold=-300))
    ths = iter(np.linspace(-300, 0, 1000))
    report("Th slider callback on A-G (decisions + grid, no browser)", median_time(lambda: panel.update(next(ths)),
                                                                                repeats=51), 0.1)


def main():
    motions = imitlab.load_gymnastics()
    bench_orders(motions)
    bench_experiment(motions)
    bench_threshold(motions)
