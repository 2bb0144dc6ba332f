"""Notebook 07 (modifying): E_A (eq. 10), the offsets (eq. 13) and τ (eq. 14)."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles
from .feedback import Feedback, call, call_array, call_float, no, num, ok

__all__ = ["check_expected_elements", "check_offset", "check_tau_scale", "check_variant"]


def check_expected_elements(fn) -> Feedback:
    """``fn(B, states, theta)`` -> E_A of eq. 10: e_i = Σ_j b_{q_i}(u_j) θ_{u_j}."""
    rng = np.random.default_rng(2)
    B = rng.dirichlet(np.ones(6), 4)
    states = np.repeat(np.array([0, 1, 2, 3, 2]), 5)
    theta = element_angles(-30.0, 120.0, 6)
    got, bad = call_array(fn, B, states, theta, what="E_A")
    if bad is not None:
        return bad
    want = B[states] @ theta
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
    got, bad = call_array(fn, E, D, what="Y_m")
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
        v, bad = call_float(fn, T_A, T_recog, what="τ", returns="tau")
        if bad is not None:
            return bad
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


def _variant_reference(t, q, rate_hz, tempo, amplitude):
    k = 1.0 / tempo
    t2 = np.arange(int(round(len(t) * k))) / rate_hz
    q2 = np.interp(t2 / k, t - t[0], q)
    return t2, q2.mean() + amplitude * (q2 - q2.mean())


def check_variant(fn) -> Feedback:
    """``fn(t, q, rate_hz, tempo, amplitude)`` -> ``(t2, q2)``: one joint played ``tempo`` times
    faster (it lasts 1 / tempo as long, same frame rate, linear interpolation) and scaled by
    ``amplitude`` about its own mean (:func:`imitlab.experiments.variant_motion` without the limits)."""
    rate = 50.0
    t = np.arange(150) / rate
    q = 40.0 + 25.0 * np.sin(2 * np.pi * t / 3.0) + 8.0 * np.sin(6 * np.pi * t / 3.0)
    for tempo, amp in ((1.25, 1.0), (0.8, 1.0), (1.0, 0.9), (1.25, 1.1)):
        got, bad = call(fn, t.copy(), q.copy(), rate, tempo, amp, returns="t2, q2")
        if bad is not None:
            return bad
        try:
            t2, q2 = (np.asarray(x, dtype=float) for x in got)
        except (TypeError, ValueError):
            return no("return two arrays: the times t2 and the angles q2")
        want_t, want_q = _variant_reference(t, q, rate, tempo, amp)
        slow_n = int(round(len(t) * tempo))
        if len(t2) == slow_n and slow_n != len(want_t):
            return no(f"tempo ×{num(tempo)} is faster when tempo > 1: the variant lasts 1/tempo as long "
                      f"({len(want_t)} frames here), yours lasts tempo times as long ({len(t2)}).")
        if t2.shape != want_t.shape or q2.shape != want_q.shape:
            return no(f"for tempo ×{num(tempo)} the variant has {len(want_t)} frames at the same rate; "
                      f"got {t2.shape} times and {q2.shape} angles")
        if not np.allclose(t2, want_t, atol=1e-9):
            return no("the variant's frames keep the motion's rate: t2 = k / rate_hz for k = 0, 1, …")
        if np.allclose(q2, want_q, atol=1e-6):
            continue
        plain = np.interp(want_t * tempo, t - t[0], q)
        if amp != 1 and np.allclose(q2, amp * plain, atol=1e-6):
            return no("scaled about 0: that moves the whole motion as well as its swing. Scale about the "
                      "joint's mean, mean + amplitude · (q − mean).")
        if np.allclose(q2, plain, atol=1e-6):
            return no(f"the amplitude ×{num(amp)} is missing: scale the swing about the joint's mean.")
        if np.allclose(q2, np.interp(want_t / tempo, t - t[0], q, period=t[-1] + 1 / rate), atol=1e-6) or \
                np.allclose(q2, np.interp(want_t, t - t[0], q), atol=1e-6):
            return no("the angles are not read at the faster clock: frame k of the variant shows the motion "
                      "at time k / rate · tempo.")
        return no(f"for tempo ×{num(tempo)} and amplitude ×{num(amp)} your angles differ from the variant's "
                  f"by up to {num(float(np.abs(q2 - want_q).max()))}°.")
    return ok("the variant: 1/tempo as long, the swing scaled about the mean. Now ask the robot whether it "
              "still knows it, and how close it gets.")
