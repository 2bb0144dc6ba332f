"""Notebook 07 (modifying): E_A (eq. 10), the offsets (eq. 13) and τ (eq. 14)."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles
from .feedback import Feedback, array, call, no, num, ok

__all__ = ["check_expected_elements", "check_offset", "check_tau_scale"]


def check_expected_elements(fn) -> Feedback:
    """``fn(B, states, theta)`` -> E_A of eq. 10: e_i = Σ_j b_{q_i}(u_j) θ_{u_j}."""
    rng = np.random.default_rng(2)
    B = rng.dirichlet(np.ones(6), 4)
    states = np.repeat(np.array([0, 1, 2, 3, 2]), 5)
    theta = element_angles(-30.0, 120.0, 6)
    got, bad = call(fn, B, states, theta)
    if bad is not None:
        return bad
    want = B[states] @ theta
    got, bad = array(got, "E_A")
    if bad is not None:
        return bad
    if got.shape != want.shape:
        return no(f"one expected angle per frame: expected shape {want.shape}, got {got.shape}")
    if np.allclose(got, want):
        return ok("E_A: at each frame, the mean angle the Viterbi state emits.")
    if np.allclose(got, theta[np.argmax(B[states], axis=1)]):
        return no("that is the most likely element; eq. 10 is the expectation (probability-weighted mean).")
    if np.allclose(got, np.mean(theta) * np.ones_like(want)) or np.allclose(got, (B @ theta).mean()):
        return no("your E_A does not change with the state: each frame i uses the row of its own state q_i.")
    if got.shape == states.shape and np.allclose(got, theta[states]):
        return no("a state is not an element: weight the angles θ by the state's emission row.")
    return no("for frame i take row B[states[i]] and weight the element angles θ by it.")


def check_offset(fn) -> Feedback:
    """``fn(E, D)`` -> the literal eq. 13 offsets y_m,i = e_i − d_i (degrees)."""
    E = np.array([10.0, 12.0, 30.0, 31.0])
    D = np.array([0.0, 15.0, 20.0, 40.0])
    got, bad = call(fn, E, D)
    if bad is not None:
        return bad
    got, bad = array(got, "Y_m")
    if bad is not None:
        return bad
    if got.shape == E.shape and np.allclose(got, E - D):
        return ok("eq. 13: the offset moves the learned trajectory towards the expected elements.")
    if got.shape == E.shape and np.allclose(got, D - E):
        return no("the sign is reversed: the offset moves D (what ξ_recog does) towards E (what A looks like).")
    if got.shape == E.shape and np.allclose(got, np.abs(E - D)):
        return no("keep the sign: the offset can move the trajectory down as well as up.")
    if got.shape != E.shape:
        return no(f"one offset per frame: expected shape {E.shape}, got {got.shape}")
    return no("eq. 13 is one subtraction per frame.")


def check_tau_scale(fn) -> Feedback:
    """``fn(T_A, T_recog)`` -> τ_recog→A of eq. 14, T_A / T_recog, for durations in seconds.

    Checked on motions of different lengths (a shorter and a longer instructed motion), since
    for two motions of one length every formula gives 1.
    """
    cases = [(5.62, 4.0), (3.0, 6.0), (2.5, 2.5)]
    for T_A, T_recog in cases:
        got, bad = call(fn, T_A, T_recog)
        if bad is not None:
            return bad
        if got is None:
            return no("your function returns None: end it with return tau")
        try:
            v = float(got)
        except (TypeError, ValueError):
            return no(f"τ is one number, got {type(got).__name__}")
        want = T_A / T_recog
        if abs(v - want) < 1e-9:
            continue
        if abs(v - T_recog / T_A) < 1e-9:
            return no(f"upside down: with T_A = {num(T_A)} s and T_recog = {num(T_recog)} s, the learned motion "
                      "must be stretched to last longer, and a larger τ runs the DMP's clock slower.")
        if abs(v - (T_A - T_recog)) < 1e-9:
            return no("τ scales time: it is a ratio of the two lengths, not their difference.")
        return no(f"for T_A = {num(T_A)} s and T_recog = {num(T_recog)} s your τ is {num(v)}: the modified "
                  "motion must last T_A when it is generated with the learned motion's clock.")
    return ok("τ = T_A / T_recog: the learned motion is stretched (τ > 1) or sped up (τ < 1) to the "
              "instructed motion's length.")
