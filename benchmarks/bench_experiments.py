"""The experiments: Table II against hmmlearn alone, the live N and N_q sliders, every learning order,
the Th slider, the physics column and the command line's start-up.

Two things compared are timed in the same rounds, interleaved (``_paired``), and their ratio is the
median over rounds of the paired ratios, so that a busy spell of the shared machine hits both alike.
"""

import itertools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import imitlab
from imitlab import symbols
from imitlab.experiments import all_orders, physics_column, precompute, recompute, table2
from imitlab.memo import Memo, using
from imitlab.symbols import MotionSymbol, fit_symbols

from .timing import CONFIG, load, median_time, report, report_ratio


def _fit_alone(sequences, implementation="scaling"):
    """hmmlearn's CategoricalHMM on the same sequences, from the same left-to-right start."""
    sym = MotionSymbol(20, 10)
    for o in sequences:
        sym.initial_hmm(o, implementation).fit(o.reshape(-1, 1))


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _paired(fns: dict, repeats: int, warmup: bool = True) -> dict:
    """Time every function once per round, interleaved, so that a noisy spell of the machine hits
    all of them alike; returns each one's list of times."""
    if warmup:
        for fn in fns.values():
            fn()
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            times[k].append(_timed(fn))
    return times


def _ratio(times, a, b) -> float:
    """Median over rounds of time a / time b (paired, so the machine's noise mostly cancels)."""
    return float(np.median(np.array(times[a]) / np.array(times[b])))


def _with_backend(backend, fn):
    def run():
        old = symbols.FIT_BACKEND
        symbols.FIT_BACKEND = backend
        try:
            return fn()
        finally:
            symbols.FIT_BACKEND = old
    return run


def learned_sequences(motions):
    """The motion element vectors Table II learns (one per learned joint)."""
    t2 = table2(motions, **CONFIG)
    return t2, [r.joints[j].steps["O"] for r in t2["results"] for j in r.joints if r.joints[j].learned]


def bench_experiment(motions):
    t2, learned = learned_sequences(motions)
    times = _paired({"hmmlearn": lambda: _fit_alone(learned),
                     "batched": lambda: fit_symbols([MotionSymbol() for _ in learned], learned),
                     "table2": lambda: table2(motions, **CONFIG),
                     "table2_hmmlearn": _with_backend("hmmlearn", lambda: table2(motions, **CONFIG)),
                     "physics": lambda: physics_column(t2["results"])}, repeats=7)
    med = {k: float(np.median(v)) for k, v in times.items()}
    print(f"experiment A-G: {len(learned)} joints learned, so hmmlearn alone fits {len(learned)} sequences "
          "(timings interleaved, ratios are medians of paired rounds)")
    report("  hmmlearn alone, implementation='scaling', those sequences", med["hmmlearn"])
    report("  the batched Baum-Welch, the same sequences", med["batched"])
    report("  Table II (recognise, learn, modify), batched fit (default)", med["table2"])
    report("  Table II with the hmmlearn fit (the reference)", med["table2_hmmlearn"])
    report("  the physics column alone (7 imitative motions in MuJoCo)", med["physics"], 0.6)
    report_ratio("  ratio batched fit / hmmlearn alone", _ratio(times, "batched", "hmmlearn"))
    report_ratio("  ratio Table II / hmmlearn alone", _ratio(times, "table2", "hmmlearn"), 0.5)
    report_ratio("  ratio Table II (hmmlearn fit) / hmmlearn alone", _ratio(times, "table2_hmmlearn", "hmmlearn"))
    return learned


def bench_live(motions, learned, rounds: int = 5):
    """A full recompute (pieces + Table II + Table III + all 5040 orders) for every (N, N_q) the
    live sliders of notebook 09 offer, each paired with hmmlearn alone fitting Table II's sequences."""
    from imitlab.viz.panels import LiveParametersPanel as P

    ns = range(P.N_RANGE[0], P.N_RANGE[1] + 1, P.N_RANGE[2])
    qs = range(P.NQ_RANGE[0], P.NQ_RANGE[1] + 1, P.NQ_RANGE[2])
    print(f"live sliders: a full recompute for each of the {len(ns) * len(qs)} (N, N_q), no cache, Th slider "
          f"down to {P.TH_RANGE[0]:g}; paired with hmmlearn alone on the {len(learned)} sequences; budget 1.5×")
    print(f"  {'N':>3} {'N_q':>4} {'recompute ms':>13} {'hmmlearn ms':>12} {'ratio':>6}  [{load()}]")
    worst = (0.0, None)
    for n, q in itertools.product(ns, qs):
        times = _paired({"recompute": lambda n=n, q=q: recompute(motions, min_threshold=P.TH_RANGE[0],
                                                                 **{**CONFIG, "n_states": n, "n_levels": q}),
                         "hmmlearn": lambda: _fit_alone(learned)}, repeats=rounds, warmup=False)
        r = _ratio(times, "recompute", "hmmlearn")
        worst = max(worst, (r, (n, q)))
        print(f"  {n:>3} {q:>4} {1000 * np.median(times['recompute']):>13.0f} "
              f"{1000 * np.median(times['hmmlearn']):>12.0f} {r:>6.2f}" + ("" if r <= 1.5 else "  OVER"), flush=True)
    report_ratio(f"  the slowest: N = {worst[1][0]}, N_q = {worst[1][1]}, recompute / hmmlearn alone", worst[0], 1.5)


def bench_orders(motions):
    t = median_time(lambda: all_orders(motions, "ABCDEFG", **CONFIG), repeats=5)
    report("all 5040 orders of A-G: pieces + search, end to end", t, 1.0)
    pieces = precompute(motions, **CONFIG)
    r = all_orders(motions, "ABCDEFG", pieces=pieces)
    memo = Memo()  # as the live panel keeps it: the order tables of the motions, made once

    def search():
        with using(memo):
            return all_orders(motions, "ABCDEFG", pieces=pieces)

    report("all 5040 orders from cached pieces (search, front, rules)", median_time(search, repeats=11), 0.2)
    report("  the same, the 5040 permutations made each time (no memo)",
           median_time(lambda: all_orders(motions, "ABCDEFG", pieces=pieces), repeats=11))
    print(f"  least cost {min(o['cost'] for o in r['orders'])}, Pareto front {len(r['pareto'])} orders")


def bench_threshold(motions):
    from imitlab.viz.panels import RecognitionPanel

    panel = RecognitionPanel(precompute(motions, min_threshold=-300, **CONFIG))
    ths = iter(np.linspace(-300, 0, 1000))
    report("Th slider callback on A-G (decisions + grid, no browser)", median_time(lambda: panel.update(next(ths)),
                                                                                repeats=51), 0.1)


def bench_startup(learned):
    """The command line against a process that only imports what it runs on, process against process."""
    if CONFIG:  # the command line cannot be given every field: its figures would be of other work
        print("  (the command line's figures are left out: it runs its own defaults, not IMITLAB_BENCH_CONFIG)")
        return
    root = str(Path(__file__).parent.parent)
    imports = [sys.executable, "-c", "import numpy, scipy, mujoco"]
    cli = [sys.executable, "-m", "imitlab", "experiment", "--no-physics", "--json"]
    trace = subprocess.run([sys.executable, "-X", "importtime", *cli[1:]], capture_output=True, text=True,
                           check=True)
    sklearn = "sklearn" in trace.stderr
    out = {}

    def ours():
        out["json"] = subprocess.run(cli, capture_output=True, text=True, check=True).stdout

    procs = _paired({"cli": ours, "imports": lambda: subprocess.run(imports, check=True)}, repeats=5)
    report("`python -m imitlab experiment --no-physics --json`, wall", float(np.median(procs["cli"])))
    print(f"  of which inside the command: {1000 * json.loads(out['json'])['seconds']:.0f} ms; "
          f"imports scikit-learn: {'yes' if sklearn else 'no'}")
    report("  `python -c \"import numpy, scipy, mujoco\"`, wall", float(np.median(procs["imports"])))
    report_ratio("  ratio command / those imports", _ratio(procs, "cli", "imports"), 2.0)
    with tempfile.TemporaryDirectory() as d:  # with the physics, against hmmlearn alone in a process
        seqs = Path(d) / "seqs.npz"
        np.savez(seqs, *learned)
        code = (f"import sys; sys.path.insert(0, {root!r}); import numpy as np; "
                "from benchmarks.bench_experiments import _fit_alone; "
                f"z = np.load({str(seqs)!r}); _fit_alone([z[k] for k in z.files])")
        full = _paired({"cli": lambda: subprocess.run(cli[:-2] + ["--json"], capture_output=True, check=True),
                        "alone": lambda: subprocess.run([sys.executable, "-c", code], check=True)}, repeats=3)
    report("`python -m imitlab experiment --json` (with physics), wall", float(np.median(full["cli"])), 3.0)
    report("  a process that imports hmmlearn and fits Table II's sequences", float(np.median(full["alone"])))
    report_ratio("  ratio, process against process", _ratio(full, "cli", "alone"))


def main():
    motions = imitlab.load_gymnastics()
    learned = bench_experiment(motions)
    bench_orders(motions)
    bench_threshold(motions)
    bench_startup(learned)
    bench_live(motions, learned)
