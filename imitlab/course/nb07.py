"""Notebook 07 (modifying): E_A (eq. 10), the offsets (eq. 13), τ (eq. 14) and a variant of a motion."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles
from .exercise import ARRAY_PAIR, FLOAT, FLOAT_ARRAY, Exercise, Mistake, checker
from .feedback import num

__all__ = ["check_expected_elements", "check_offset", "check_tau_scale", "check_variant", "EXPECTED_ELEMENTS",
           "OFFSET", "TAU_SCALE", "VARIANT"]


def _decodes(rng):
    """(B, states, θ): λ of 2–20 states over 2–14 elements (square ones too, where B and its transpose
    both fit), Viterbi paths that climb and paths that jump, one frame and hundreds."""
    out = []
    for k in range(30):
        N = int(rng.integers(2, 21))
        K = N if k % 5 == 0 else int(rng.integers(2, 15))
        B = rng.dirichlet(np.full(K, rng.uniform(0.2, 3)), N)
        T = 1 if k == 1 else int(rng.integers(2, 300))
        states = np.sort(rng.integers(0, N, T)) if k % 2 else rng.integers(0, N, T)
        lo = float(rng.uniform(-150, 50))
        out.append((B, states, element_angles(lo, lo + float(rng.uniform(10, 200)), K)))
    return out


EXPECTED_ELEMENTS = Exercise(
    name="expected_elements", what="E_A", kind=FLOAT_ARRAY, returns="E",
    reference=lambda B, s, th: B[s] @ th, cases=_decodes,
    show=lambda a: f"N = {a[0].shape[0]} states, N_q = {a[0].shape[1]} elements and {len(a[1])} frames",
    hint="Read eq. 10 in the introduction again: at frame i the Viterbi path is in state q_i; what angle does "
         "that state expect, given what it emits?",
    passed="E_A: at each frame, the mean angle that the Viterbi state emits.",
    mistakes=(Mistake(lambda B, s, th: th[np.argmax(B[s], axis=1)], "that is the most likely element; eq. 10 is "
                      "the expectation (a probability-weighted mean)."),
              Mistake(lambda B, s, th: np.full(len(s), (B @ th).mean()), "your E_A does not change with the state: "
                      "each frame i uses its own state q_i."),
              Mistake(lambda B, s, th: th[np.minimum(s, len(th) - 1)], "a state is not an element: the state's "
                      "emission probabilities say which elements it stands for."),
              Mistake(lambda B, s, th: B[s] @ th / B.shape[1], "the emission probabilities of a state already sum "
                      "to 1: an expectation needs no further division.")))


def _pairs(rng):
    out = [(np.array([10.0, 12.0, 30.0, 31.0]), np.array([0.0, 15.0, 20.0, 40.0]))]
    for _ in range(20):
        n = int(rng.integers(1, 300))
        out.append((rng.uniform(-150, 150, n), rng.uniform(-150, 150, n)))
    return out


OFFSET = Exercise(
    name="offset", what="Y_m", kind=FLOAT_ARRAY, returns="the offsets",
    reference=lambda E, D: E - D, cases=_pairs,
    show=lambda a: f"{len(a[0])} frames of E and D",
    hint="Eq. 13: one offset per frame, which moves what ξ_recog does (D) onto what λ_recog expects (E).",
    passed="eq. 13: the offset moves the learned trajectory towards the expected elements.",
    mistakes=(Mistake(lambda E, D: D - E, "the sign is reversed: the offset moves D (what ξ_recog does) towards E "
                      "(what A looks like)."),
              Mistake(lambda E, D: np.abs(E - D),
                      "keep the sign: the offset can move the trajectory down as well as up."),
              Mistake(lambda E, D: np.full(len(E), np.mean(E - D)), "one offset per frame: eq. 13 lets it change "
                      "along the motion.")))


def _durations(rng):
    """Durations of a shorter and a longer motion, equal ones (where any formula gives 1), 0.5–20 s."""
    out = [(5.62, 4.0), (3.0, 6.0), (2.5, 2.5)]
    return out + [(float(rng.uniform(0.5, 20)), float(rng.uniform(0.5, 20))) for _ in range(30)]


TAU_SCALE = Exercise(
    name="tau_scale", what="τ", kind=FLOAT, returns="tau",
    reference=lambda a, r: a / r, cases=_durations,
    show=lambda a: f"T_A = {num(a[0])} s and T_recog = {num(a[1])} s",
    hint="The modified motion must last T_A when it is generated with the learned motion's clock, and a larger τ "
         "runs that clock slower.",
    passed="τ stretches the learned motion (τ > 1) or speeds it up (τ < 1) to the instructed motion's length.",
    mistakes=(Mistake(lambda a, r: r / a, "upside down: when A lasts longer than recog, the learned motion must be "
                      "stretched, and a larger τ runs the DMP's clock slower."),
              Mistake(lambda a, r: a - r, "τ scales time: it compares the two lengths by a ratio, not a difference."),
              Mistake(lambda a, r: 1.0, "your τ is 1 whatever the durations: it should follow them.")))


def _variant_reference(t, q, rate_hz, tempo, amplitude):
    k = 1.0 / tempo
    t2 = np.arange(int(round(len(t) * k))) / rate_hz
    q2 = np.interp(t2 / k, t - t[0], q)
    return t2, q2.mean() + amplitude * (q2 - q2.mean())


def _signals(rng):
    """One joint at 20–120 Hz, 1–6 s, with a mean far from 0 (so that scaling about 0 shows), tempos
    0.5–2 and amplitudes 0.5–1.5, the one-factor cases included."""
    out = []
    for k in range(24):
        rate = float(rng.choice([20.0, 50.0, 60.0, 120.0]))
        t = rng.uniform(0, 3) + np.arange(int(rate * rng.uniform(1, 6))) / rate
        q = rng.uniform(-60, 60) + rng.uniform(5, 40) * np.sin(2 * np.pi * (t - t[0]) / rng.uniform(0.8, 3)) \
            + rng.uniform(0, 10) * np.sin(6 * np.pi * (t - t[0]) / 3.0)
        tempo = [1.25, 0.8, 1.0][k] if k < 3 else float(rng.uniform(0.5, 2))
        amp = [1.0, 1.0, 0.9][k] if k < 3 else float(rng.uniform(0.5, 1.5))
        out.append((t, q, rate, tempo, amp))
    return out


def _scaled_about_zero(t, q, rate, tempo, amp):
    t2, _ = _variant_reference(t, q, rate, tempo, 1.0)
    return t2, amp * np.interp(t2 * tempo, t - t[0], q)


VARIANT = Exercise(
    name="variant", what="the variant", kind=ARRAY_PAIR, returns="t2, q2",
    reference=_variant_reference, cases=_signals, atol=1e-6, rtol=1e-9,
    show=lambda a: f"{len(a[0])} frames at {num(a[2])} Hz, tempo ×{num(a[3], 3)}, amplitude ×{num(a[4], 3)}",
    hint="Three things to check: how many frames the variant has at the same rate, at which time of the motion "
         "each of its frames looks, and about which angle the swing is scaled.",
    passed="the variant: shorter for a faster tempo, the swing scaled about the mean. Now ask the robot whether it "
           "still "
           "knows it, and how close it gets.",
    mistakes=(Mistake(lambda t, q, r, s, a: _variant_reference(t, q, r, 1 / s, a), "tempo > 1 is faster: the "
                      "variant of a faster tempo is shorter than the motion, yours is longer."),
              Mistake(_scaled_about_zero, "scaled about 0: that moves the whole motion as well as its swing. Scale "
                      "about the joint's mean."),
              Mistake(lambda t, q, r, s, a: _variant_reference(t, q, r, s, 1.0), "the amplitude is missing: scale "
                      "the swing about the joint's mean."),
              Mistake(lambda t, q, r, s, a: (np.arange(int(round(len(t) / s))) / r,
                              np.interp(np.arange(int(round(len(t) / s))) / r, t - t[0], q)),
                      "the angles are not read at the faster clock: the variant's frame k shows the motion at a "
                      "later time than k / rate."),
              Mistake(lambda t, q, r, s, a: (t, q), "that is the motion itself: the variant has its own frames.")))

check_expected_elements = checker(EXPECTED_ELEMENTS)
check_offset = checker(OFFSET)
check_tau_scale = checker(TAU_SCALE)
check_variant = checker(VARIANT)
