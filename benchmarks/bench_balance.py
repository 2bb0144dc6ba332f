"""The balance step against what it sits between: retargeting the three CMU trials plus physics.

Paired in one run: each repeat times (a) ``load_exercises`` from the files (read, retarget, cut
the segments) plus performing the eight exercises in MuJoCo as retargeted, and (b) the balance step
on the same eight (:func:`imitlab.balance.balance`, the default settings, no physics).  The ratio
b / a of each repeat is printed; its median must stay at most 2 (docs/developer.md).
"""

import statistics
import time

from .timing import report

BUDGET_RATIO = 2.0


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main(repeats: int = 3):
    from imitlab.balance import Robot, balance
    from imitlab.human import STUDENT, TEACHER, load_exercises
    from imitlab.paths import shared_dir
    from imitlab.sim import perform_many

    if shared_dir() is None:
        print("  ../shared is absent: the balance benchmark needs the CMU trials")
        return
    order = list(TEACHER) + list(STUDENT)
    rob = Robot()
    state = {}

    def retarget_and_physics():
        motions, infos, *_ = load_exercises(cache=False)
        state["m"], state["i"] = motions, infos
        perform_many([(motions[n].t, motions[n].q) for n in order], record_hz=50.0)

    def balance_step():
        m, i = state["m"], state["i"]
        for n in order:
            balance(m[n].t, m[n].q, i[n]["person"], robot=rob)

    retarget_and_physics()  # warm: imports, the model, the caches of numpy and MuJoCo
    balance_step()
    base, bal, ratios = [], [], []
    for _ in range(repeats):
        a = _timed(retarget_and_physics)
        b = _timed(balance_step)
        base.append(a)
        bal.append(b)
        ratios.append(b / a)
    frames = sum(len(state["m"][n]) for n in order)
    report("retarget 13_29, 13_30, 14_14 + perform the 8 exercises", statistics.median(base))
    report(f"balance step on the 8 exercises ({frames} frames)", statistics.median(bal))
    r = statistics.median(ratios)
    verdict = "within" if r <= BUDGET_RATIO else "OVER"
    print(f"  paired ratio balance / (retarget + physics): {', '.join(f'{x:.2f}' for x in ratios)}; "
          f"median {r:.2f} (budget {BUDGET_RATIO:g}: {verdict}); "
          f"{1000 * statistics.median(bal) / frames:.2f} ms a frame")
