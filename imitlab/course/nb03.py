"""Notebook 03 (motion elements): eq. 1 and eq. 7."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles, quantise
from .feedback import Feedback, call_array, no, num, ok, vec

__all__ = ["check_element_angles", "check_quantise"]


def check_element_angles(fn) -> Feedback:
    """``fn(lo, hi, n_levels)`` -> the N_q element angles of eq. 1 (degrees)."""
    for lo, hi, n in [(-5.0, 190.6, 10), (-90.0, 90.0, 3), (0.0, 1.0, 2)]:
        got, bad = call_array(fn, lo, hi, n, what="the angles")
        if bad is not None:
            return bad
        want = element_angles(lo, hi, n)
        if got.shape != want.shape:
            return no(f"for N_q = {n} there should be {n} angles, got shape {got.shape}")
        if not np.allclose(got, want, atol=1e-9):
            if np.allclose(got, lo + (hi - lo) * np.arange(n) / n):
                return no("the last angle falls short of θ_max: how many steps lie between N_q angles?")
            if np.allclose(got, lo + (hi - lo) * np.arange(1, n + 1) / (n - 1)):
                return no("the first angle should be exactly θ_min: where does i start?")
            if np.allclose(got, np.radians(want)):
                return no("those are radians; eq. 1 works in the joint's own unit, degrees.")
            return no(f"for θ_min = {num(lo)}, θ_max = {num(hi)}, N_q = {n} your angles are {vec(got, 3)}; "
                      "they should start at θ_min, end at θ_max and be evenly spaced.")
    return ok("eq. 1: N_q evenly spaced angles from θ_min to θ_max.")


def check_quantise(fn) -> Feedback:
    """``fn(q, lo, hi, n_levels)`` -> the element index (0…N_q−1) nearest every angle (eq. 7)."""
    rng = np.random.default_rng(0)
    lo, hi, n = -30.0, 150.0, 10
    q = np.concatenate([rng.uniform(lo, hi, 200), [lo, hi, lo + 10.0, lo + 9.999]])
    got, bad = call_array(fn, q, lo, hi, n, what="the symbols")
    if bad is not None:
        return bad
    want = quantise(q, lo, hi, n)
    if got.shape != want.shape:
        return no(f"one symbol per frame: expected shape {want.shape}, got {got.shape}")
    if np.allclose(got, element_angles(lo, hi, n)[want]):
        return no("those are the element angles θ_u; eq. 7 gives the index of the element (the symbol o_i).")
    if np.array_equal(got, want + 1):
        return no("the symbols count from 0 here (hmmlearn's categories 0…N_q−1).")
    if not np.array_equal(got, want):
        k = int(np.flatnonzero(got != want)[0])
        below = np.floor((q[k] - lo) / ((hi - lo) / (n - 1)))
        hint = ("that is the element below the angle; eq. 7 takes the nearest one." if got[k] == below else
                "compare the angle with every element angle and take the closest.")
        return no(f"angle {num(q[k])}° became symbol {num(got[k])}: {hint}")
    return ok("eq. 7: every frame becomes the index of its nearest motion element.")
