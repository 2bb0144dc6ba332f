"""What the dispatch check compares: the experiments' decisions and their errors, unrounded.

Run as a script (``python tests/dispatch_probe.py``) by tests/test_dispatch.py, once with numpy's
dispatch as the machine has it and once limited to the baseline; prints one JSON object."""

import itertools
import json
import sys

import numpy as np


def probe() -> dict:
    from imitlab import Imitator
    from imitlab.experiments import (
        DEFAULT_VARIANTS,
        DRIVING_MIN_DEG,
        evaluate_orders,
        precompute,
        run_order,
        variant_motion,
    )
    from imitlab.gymnastics import load_gymnastics
    from imitlab.paper import MOTIONS

    M = load_gymnastics()
    out = {}
    results = run_order(MOTIONS, M)  # Table II and Fig. 7
    out["table2"] = {r.name: {j: d.notation for j, d in r.decisions.items()} for r in results}
    out["table2_errors"] = {r.name: dict(r.errors_deg) for r in results}
    out["table2_scores"] = {r.name: {j: jr.score for j, jr in r.joints.items()} for r in results}
    pieces = precompute(M)
    for names in ("ABDG", MOTIONS):  # Table III, and all 5040 orders
        orders = np.array(list(itertools.permutations([pieces.names.index(c) for c in names])))
        cost, error = evaluate_orders(pieces, orders)
        out[f"orders_{names}_cost"] = cost.tolist()
        out[f"orders_{names}_error"] = error.tolist()
    im = Imitator()
    for s in MOTIONS:
        im.imitate(M[s], s)
    base = im.knowledge.copy()
    for tempo, amp in DEFAULT_VARIANTS:  # the reuse variants
        dec, err = {}, {}
        for s in MOTIONS:
            im.knowledge = base.copy()
            r = im.imitate(variant_motion(M[s], tempo, amp), s + "v")
            for j in M[s].joint_names:
                if np.ptp(M[s].column(j)) >= DRIVING_MIN_DEG:
                    dec[f"{s} {j}"] = r.joints[j].decision.notation
                    err[f"{s} {j}"] = r.joints[j].error_deg
        out[f"variant_{tempo:g}_{amp:g}"] = dec
        out[f"variant_{tempo:g}_{amp:g}_errors"] = err
    return out


if __name__ == "__main__":
    json.dump(probe(), sys.stdout)
