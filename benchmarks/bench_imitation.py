"""Imitating one motion, and the rhythmic DMP beside pydmps' (issue: the imitation system)."""

import numpy as np

import imitlab
from imitlab.dmp import DEFAULT_N_KERNELS, fit_primitives, rollout
from imitlab.imitator import Imitator, motion_error
from imitlab.memo import Memo, using

from .timing import CONFIG, median_time, report


def bench_imitate(motions):
    A, G = motions["A"], motions["G"]
    report("imitate A (17 joints learned) with a fresh Imitator",
           median_time(lambda: Imitator(**CONFIG).imitate(A, "A")), 0.3)
    im = Imitator(**CONFIG)
    for m in "ABCDEF":
        im.imitate(motions[m], m)
    snapshot = im.knowledge

    def modify_g(cache):
        im2 = Imitator(knowledge=snapshot.copy(), cache=cache, **CONFIG)
        im2.imitate(G, "G")

    # the Imitator that learned A-F lends its memo (the DMP tables of A-F's ξ), as one owner would keep it
    report("imitate G after A-F (recognise against 6, modify most)", median_time(lambda: modify_g(im.cache)), 0.3)
    report("  the same, each time with an empty memo", median_time(lambda: modify_g(None)), 0.3)


def bench_dmp(motions):
    errs = []
    for m in motions.values():
        dt = 1.0 / m.rate_hz
        traj = rollout(fit_primitives(m.q, dt), len(m), dt)
        errs.append(max(motion_error(m.q[:, j], traj[:, j]) for j in range(m.q.shape[1])))
    A = motions["A"]
    dt = 1.0 / A.rate_hz

    def ours():
        return rollout(fit_primitives(A.q, dt), len(A), dt)

    memo = Memo()  # the tables of one length and kernel count, kept by their owner (imitlab.memo)

    def ours_kept():
        with using(memo):
            return ours()

    t_ours = median_time(ours_kept, repeats=21)
    report(f"DMP fit + rollout, 17 joints of A ({DEFAULT_N_KERNELS} kernels)", t_ours, 0.015)
    report("  the same, the tables made each time (no memo)", median_time(ours, repeats=21))
    print(f"  worst joint's mean reproduction error over A-G: {max(errs):.4f} deg (test bound 0.1)")
    try:
        from pydmps.dmp_rhythmic import DMPs_rhythmic
    except ImportError:
        print("  pydmps is not installed: `make bench` installs it (benchmark only, never a dependency)")
        return
    y = A.q.T  # pydmps is (n_dmps, T)
    T = y.shape[1]

    def theirs():
        d = DMPs_rhythmic(n_dmps=y.shape[0], n_bfs=DEFAULT_N_KERNELS, dt=2 * np.pi / T)  # one period in T steps
        d.imitate_path(y_des=y.copy())
        return d.rollout(timesteps=T)[0]

    t_theirs = median_time(theirs, repeats=3)
    out, mine = theirs(), ours()
    err_theirs = np.mean([motion_error(A.q[:, j], out[: len(A), j]) for j in range(y.shape[0])])
    err_ours = np.mean([motion_error(A.q[:, j], mine[:, j]) for j in range(y.shape[0])])
    report(f"pydmps DMPs_rhythmic, same trajectory, {DEFAULT_N_KERNELS} basis functions", t_theirs)
    print(f"  speed: imitlab is {t_theirs / t_ours:.0f}× faster than pydmps; mean error imitlab "
          f"{err_ours:.4f} deg, pydmps {err_theirs:.4f} deg (pydmps/imitlab error ratio {err_theirs / err_ours:.0f}×)")


def main():
    motions = imitlab.load_gymnastics()
    bench_imitate(motions)
    bench_dmp(motions)
