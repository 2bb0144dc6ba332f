"""``python -m benchmarks [imitation] [experiments] [balance] [video] [natural] [margins]``: print every figure
(all by default)."""

import os
import platform
import sys

from . import bench_balance, bench_experiments, bench_imitation, bench_natural, bench_video, margins

SUITES = {"imitation": bench_imitation.main, "experiments": bench_experiments.main, "balance": bench_balance.main,
          "video": bench_video.main, "natural": bench_natural.main, "margins": margins.main}


def main(argv):
    names = argv or list(SUITES)
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        sys.exit(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(SUITES)}")
    print(f"imitlab benchmarks on {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()} (medians of repeats; the machine may be noisy)")
    for n in names:
        print(f"\n== {n}")
        SUITES[n]()


if __name__ == "__main__":
    main(sys.argv[1:])
