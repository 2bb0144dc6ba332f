"""Notebook 07 (modifying): E_A (eq. 10), the offsets (eq. 13), τ (eq. 14) and a variant of a motion."""

from __future__ import annotations

import numpy as np

from ..elements import element_angles
from .exercise import ARRAY_PAIR, FLOAT, FLOAT_ARRAY, Exercise, checker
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
    name="expected_elements", kind=FLOAT_ARRAY, reference=lambda B, s, th: B[s] @ th, cases=_decodes,
    show=lambda a: f"N = {a[0].shape[0]} states, N_q = {a[0].shape[1]} elements and {len(a[1])} frames",
    mistakes=dict(most_likely=lambda B, s, th: th[np.argmax(B[s], axis=1)],
                  one_state=lambda B, s, th: np.full(len(s), (B @ th).mean()),
                  state_as_element=lambda B, s, th: th[np.minimum(s, len(th) - 1)],
                  divided=lambda B, s, th: B[s] @ th / B.shape[1]))


def _pairs(rng):
    out = [(np.array([10.0, 12.0, 30.0, 31.0]), np.array([0.0, 15.0, 20.0, 40.0]))]
    for _ in range(20):
        n = int(rng.integers(1, 300))
        out.append((rng.uniform(-150, 150, n), rng.uniform(-150, 150, n)))
    return out


OFFSET = Exercise(
    name="offset", kind=FLOAT_ARRAY, reference=lambda E, D: E - D, cases=_pairs,
    show=lambda a: f"{len(a[0])} frames of E and D",
    mistakes=dict(reversed=lambda E, D: D - E,
                  size=lambda E, D: np.abs(E - D),
                  one_offset=lambda E, D: np.full(len(E), np.mean(E - D))))


def _durations(rng):
    """Durations of a shorter and a longer motion, equal ones (where any formula gives 1), 0.5–20 s."""
    out = [(5.62, 4.0), (3.0, 6.0), (2.5, 2.5)]
    return out + [(float(rng.uniform(0.5, 20)), float(rng.uniform(0.5, 20))) for _ in range(30)]


TAU_SCALE = Exercise(
    name="tau_scale", kind=FLOAT, reference=lambda a, r: a / r, cases=_durations,
    show=lambda a: f"T_A = {num(a[0])} s and T_recog = {num(a[1])} s",
    mistakes=dict(upside_down=lambda a, r: r / a,
                  difference=lambda a, r: a - r,
                  constant=lambda a, r: 1.0))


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
    name="variant", kind=ARRAY_PAIR, reference=_variant_reference, cases=_signals, atol=1e-6, rtol=1e-9,
    show=lambda a: f"{len(a[0])} frames at {num(a[2])} Hz, tempo ×{num(a[3], 3)}, amplitude ×{num(a[4], 3)}",
    mistakes=dict(longer=lambda t, q, r, s, a: _variant_reference(t, q, r, 1 / s, a),
                  about_zero=_scaled_about_zero,
                  no_amplitude=lambda t, q, r, s, a: _variant_reference(t, q, r, s, 1.0),
                  clock=lambda t, q, r, s, a: (np.arange(int(round(len(t) / s))) / r,
                              np.interp(np.arange(int(round(len(t) / s))) / r, t - t[0], q)),
                  itself=lambda t, q, r, s, a: (t, q)))

check_expected_elements = checker(EXPECTED_ELEMENTS)
check_offset = checker(OFFSET)
check_tau_scale = checker(TAU_SCALE)
check_variant = checker(VARIANT)
