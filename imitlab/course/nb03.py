"""Notebook 03 (motion elements): eq. 1 and eq. 7, over every range and alphabet size."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles, quantise
from .exercise import FLOAT_ARRAY, INT_ARRAY, Exercise, checker
from .feedback import num

__all__ = ["check_element_angles", "check_quantise", "ELEMENT_ANGLES", "QUANTISE"]


def _ranges(rng, k=40):
    """(θ_min, θ_max, N_q): the KHR-2HV's kinds of range (negative, asymmetric, narrow, wide) and
    N_q from 2 (the edge) to 30."""
    out = [(-5.0, 190.6, 10), (-90.0, 90.0, 3), (0.0, 1.0, 2), (-131.6, 0.0, 2), (10.0, 20.0, 30)]
    for _ in range(k):
        lo = float(rng.uniform(-180, 150))
        out.append((lo, float(lo + rng.uniform(0.5, 200)), int(rng.integers(2, 31))))
    return out


def _range_words(lo, hi, n) -> str:
    """A joint's range and alphabet size, as the feedback says them."""
    return f"θ_min = {num(lo)}, θ_max = {num(hi)}, N_q = {n}"


ELEMENT_ANGLES = Exercise(
    name="element_angles", kind=FLOAT_ARRAY, reference=element_angles, cases=_ranges,
    show=lambda a: _range_words(*a),
    mistakes=dict(short_of_max=lambda lo, hi, n: lo + (hi - lo) * np.arange(n) / n,
                  first_not_min=lambda lo, hi, n: lo + (hi - lo) * np.arange(1, n + 1) / (n - 1),
                  radians=lambda lo, hi, n: np.radians(element_angles(lo, hi, n)),
                  one_too_many=lambda lo, hi, n: np.linspace(lo, hi, n + 1)))


def _trajectories(rng):
    """Angles over a joint's range and a little beyond it (the ends map to the end elements), never
    within 1e-6 of a step of half-way between two elements (there eq. 7 is a tie)."""
    out = []
    for lo, hi, n in _ranges(rng, 25):
        step = (hi - lo) / (n - 1)
        q = rng.uniform(lo - step, hi + step, int(rng.integers(1, 300)))
        frac = (q - lo) / step - np.floor((q - lo) / step)
        q = np.where(np.abs(frac - 0.5) < 1e-6, q + 1e-3 * step, q)
        out.append((np.concatenate([q, [lo, hi]]), lo, hi, n))
    return out


QUANTISE = Exercise(
    name="quantise", kind=INT_ARRAY, reference=quantise, cases=_trajectories,
    show=lambda a: f"{_range_words(*a[1:])} and {len(a[0])} angles",
    mistakes=dict(angles=lambda q, lo, hi, n: element_angles(lo, hi, n)[quantise(q, lo, hi, n)],
                  from_one=lambda q, lo, hi, n: quantise(q, lo, hi, n) + 1,
                  below=lambda q, lo, hi, n: np.clip(np.floor((q - lo) / ((hi - lo) / (n - 1))), 0, n - 1).astype(int)))

check_element_angles = checker(ELEMENT_ANGLES)
check_quantise = checker(QUANTISE)
