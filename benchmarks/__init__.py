"""imitlab's benchmarks: ``make bench`` (or ``python -m benchmarks [name …]``) prints the figures.

They measure; they do not assert.  The machine is shared and noisy, so each figure is the median
of several repeats, and comparisons are printed as ratios.
"""

import imitlab  # noqa: E402,F401  first, so that its one-BLAS-thread default applies before numpy loads
