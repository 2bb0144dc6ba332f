"""Notebook 06 (rhythmic DMPs): the canonical system of eq. 3, phase and amplitude.

The hints never give the closed form: they say what the learner's curve gets wrong (its start,
its rate, its direction) and what to compare.  A numerical solution (Euler steps on the given
times, an ODE solver) is as right as the closed form, within a fraction of a percent.
"""

from __future__ import annotations

import numpy as np

from .exercise import FLOAT_ARRAY, Exercise, checker, same
from .feedback import num

__all__ = ["check_phase", "check_amplitude", "PHASE", "AMPLITUDE"]


def _phase_cases(rng):
    """Times from 0 (φ(0) = 0), on fine and coarse grids, over several periods, and τ from 0.05 to 20."""
    out = [(np.linspace(0, 3, 31), 2.0), (np.array([0.0]), 1.0), (np.linspace(0, 50, 5001), 0.05)]
    for _ in range(30):
        out.append((np.linspace(0, rng.uniform(0.5, 20), int(rng.integers(2, 2000))), float(rng.uniform(0.05, 20))))
    return out


def _same_phase(args, got, want) -> bool:
    """φ is an angle: wrapping it to [0, 2π) (the kernels ψ_i are periodic) is the same phase."""
    if same(got, want, 1e-9, 1e-9):
        return True
    if got.shape != want.shape:
        return False
    with np.errstate(invalid="ignore"):
        d = np.mod(got - want + np.pi, 2 * np.pi) - np.pi
    return bool(np.all(np.abs(d) < 1e-9 * np.maximum(1.0, np.abs(want))))


PHASE = Exercise(
    name="phase", kind=FLOAT_ARRAY, reference=lambda t, tau: t / tau, cases=_phase_cases, accept=_same_phase,
    show=lambda a: f"τ = {num(a[1])} and {len(a[0])} times from 0 to {num(a[0][-1])} s",
    mistakes=dict(faster_for_larger_tau=lambda t, tau: t * tau,
                  two_pi=lambda t, tau: 2 * np.pi * t / tau,
                  start=lambda t, tau: t / tau + 1))


def _amplitude_cases(rng):
    """r from below and above r0 and from r0 itself, settling rates μ/τ of 0.1–10 per second, times on
    grids of 1 ms (fine enough for an Euler step)."""
    out = [(np.linspace(0, 2, 2001), 0.2, 1.0, 3.0, 0.5), (np.linspace(0, 1, 1001), 1.0, 1.0, 2.0, 1.0),
           (np.linspace(0, 3, 3001), 2.0, 0.5, 1.0, 2.0)]
    for _ in range(25):
        tau = float(rng.uniform(0.1, 5))
        mu = float(tau * rng.uniform(0.1, 10))
        T = float(rng.uniform(0.5, 4))
        out.append((np.linspace(0, T, int(T * 1000) + 1), float(rng.uniform(-2, 3)), float(rng.uniform(0.1, 2)),
                    mu, tau))
    return out


def _close_to_r(args, got, want) -> bool:
    """Within 1 % of how far r starts from r0 (an Euler step of 1 ms is within 0.5 %)."""
    scale = abs(args[1] - args[2]) + 1e-9
    return got.shape == want.shape and bool(np.all(np.abs(got - want) <= 1e-2 * scale + 1e-9))


def _amplitude(t, r_init, r0, mu, tau):
    return r0 + (r_init - r0) * np.exp(-mu * t / tau)


AMPLITUDE = Exercise(
    name="amplitude", kind=FLOAT_ARRAY, reference=_amplitude, cases=_amplitude_cases, accept=_close_to_r,
    show=lambda a: f"r_init = {num(a[1])}, r0 = {num(a[2])}, μ = {num(a[3])}, τ = {num(a[4])}",
    mistakes=dict(faster_for_larger_tau=lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t * tau),
                  rate=lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t),
                  away=lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(mu * t / tau),
                  no_start=lambda t, ri, r0, mu, tau: np.full_like(t, r0)))

check_phase = checker(PHASE)
check_amplitude = checker(AMPLITUDE)
