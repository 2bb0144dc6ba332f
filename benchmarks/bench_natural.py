"""Natural variation: real performances reused, random motions refused — the paper's method beside
imitlab's defaults (``python -m benchmarks natural``).

For each preset: learn A–G, then every natural variant of :data:`imitlab.experiments.NATURAL_VARIANTS`,
20 random motions and each motion against knowledge that lacks it (:func:`natural_variants`); and the
curve over Th of the variants' and the random motions' driving joints that reach it (:func:`threshold_curve`).
"""

import time

from imitlab.config import ImitatorConfig
from imitlab.experiments import natural_variants, threshold_curve

from .timing import load

THRESHOLDS = (-400, -300, -200, -150, -120, -100, -80, -60, -40, -20)


def main():
    for name, cfg in (("imitlab defaults", ImitatorConfig()), ("the paper's method", ImitatorConfig.paper())):
        t0 = time.perf_counter()
        res = natural_variants(config=cfg)
        print(f"\n-- {name} ({time.perf_counter() - t0:.1f} s; load {load()})")
        print(f"{'variant':<40} {'familiar':>9} {'reused':>8} {'max reused (deg)':>17}")
        for v in res["variants"] + [{"label": "20 random motions (should be unfamiliar)", **res["random"]}]:
            print(f"{v['label']:<40} {v['familiar']:>4}/{v['driving']:<4} {v['reused_fraction']:>8.1%} "
                  f"{v['max_reused_error_deg']:>17.2f}")
        t = res["totals"]
        print(f"all variants: familiar {t['familiar_fraction']:.1%}, reused {t['reused_fraction']:.1%}; random motions "
              f"familiar {t['random_familiar_fraction']:.1%}, reused above 4 deg {t['random_reused_over_4']}")
        print("Th:        " + " ".join(f"{th:>6}" for th in THRESHOLDS))
        curve = threshold_curve(res, THRESHOLDS)
        print("variants:  " + " ".join(f"{c['variants']:>6.1%}" for c in curve))
        print("random:    " + " ".join(f"{c['random']:>6.1%}" for c in curve))


if __name__ == "__main__":
    main()
