"""A worker that times the benchmark suites' figures one call at a time, for
``python -m benchmarks.compare BASE HEAD --calls``.

Run as a script with ``PYTHONPATH`` set to one commit's tree (it imports nothing from ``benchmarks``, so
the same file serves an older commit): it prints ``ready`` and the figures' labels, then reads a label
per line on stdin and answers ``time SECONDS`` of one call (``error …`` if the figure is unknown or
raises; the figures' own output goes to stderr).  The figures are what ``python -m benchmarks
imitation experiments`` times, through the API both commits have (where an older commit lacks a newer
feature, its process-wide caches stand in for the owned memo, as they did in its own suite).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time


def _setup() -> dict:
    import numpy as np

    import imitlab
    from imitlab import symbols
    from imitlab.dmp import fit_primitives, rollout
    from imitlab.experiments import all_orders, physics_column, precompute, table2
    from imitlab.imitator import Imitator
    from imitlab.symbols import MotionSymbol, fit_symbols

    try:
        from imitlab.memo import Memo, using
    except ImportError:  # a commit from before the owned memo: its module caches keep the tables
        Memo, using = None, None

    def kept():
        memo = Memo() if Memo else None
        return (lambda: using(memo)) if memo is not None else contextlib.nullcontext

    cfg = json.loads(os.environ.get("IMITLAB_BENCH_CONFIG") or "{}")
    motions = imitlab.load_gymnastics()
    A, G = motions["A"], motions["G"]
    im = Imitator(**cfg)
    for m in "ABCDEF":
        im.imitate(motions[m], m)
    snapshot = im.knowledge
    lend = {"cache": im.cache} if hasattr(im, "cache") else {}  # as the suite: the learner lends its memo
    t2 = table2(motions, **cfg)
    learned = [r.joints[j].steps["O"] for r in t2["results"] for j in r.joints if r.joints[j].learned]
    dt = 1.0 / A.rate_hz
    in_dmp_memo, in_panel_memo = kept(), kept()
    pieces = precompute(motions, **cfg)

    def hmmlearn_alone():
        sym = MotionSymbol(20, 10)
        for o in learned:
            sym.initial_hmm(o, "scaling").fit(o.reshape(-1, 1))

    def with_backend(backend, fn):
        def run():
            old, symbols.FIT_BACKEND = symbols.FIT_BACKEND, backend
            try:
                return fn()
            finally:
                symbols.FIT_BACKEND = old
        return run

    def dmp():
        with in_dmp_memo():
            return rollout(fit_primitives(A.q, dt), len(A), dt)

    def search():
        with in_panel_memo():
            return all_orders(motions, "ABCDEFG", pieces=pieces)

    from imitlab.viz.panels import RecognitionPanel

    panel = RecognitionPanel(precompute(motions, min_threshold=-300, **cfg))
    ths = iter(np.tile(np.linspace(-300, 0, 1000), 1000))
    return {
        "imitate A (17 joints learned) with a fresh Imitator": lambda: Imitator(**cfg).imitate(A, "A"),
        "imitate G after A-F (recognise against 6, modify most)":
            lambda: Imitator(knowledge=snapshot.copy(), **lend, **cfg).imitate(G, "G"),
        "DMP fit + rollout, 17 joints of A (300 kernels)": dmp,
        "hmmlearn alone, implementation='scaling', those sequences": hmmlearn_alone,
        "the batched Baum-Welch, the same sequences": lambda: fit_symbols([MotionSymbol() for _ in learned], learned),
        "Table II (recognise, learn, modify), batched fit (default)": lambda: table2(motions, **cfg),
        "Table II with the hmmlearn fit (the reference)": with_backend("hmmlearn", lambda: table2(motions, **cfg)),
        "the physics column alone (7 imitative motions in MuJoCo)": lambda: physics_column(t2["results"]),
        "all 5040 orders of A-G: pieces + search, end to end": lambda: all_orders(motions, "ABCDEFG", **cfg),
        "all 5040 orders from cached pieces (search, front, rules)": search,
        "Th slider callback on A-G (decisions + grid, no browser)": lambda: panel.update(next(ths)),
    }


def main() -> int:
    answer, sys.stdout = sys.stdout, sys.stderr  # the figures' own prints go to stderr, not into the answers
    try:
        figures = _setup()
    except Exception as exc:  # noqa: BLE001 - said to the parent, which names the tree
        print(f"setup failed: {type(exc).__name__}: {exc}", file=answer, flush=True)
        return 1
    print("ready " + json.dumps(list(figures)), file=answer, flush=True)
    for line in sys.stdin:
        label = line.strip()
        if not label:
            break
        if label not in figures:
            print(f"error no figure {label!r}", file=answer, flush=True)
            continue
        try:
            t0 = time.perf_counter()
            figures[label]()
            print(f"time {time.perf_counter() - t0!r}", file=answer, flush=True)
        except Exception as exc:  # noqa: BLE001
            print(f"error {type(exc).__name__}: {exc}".replace("\n", " "), file=answer, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
