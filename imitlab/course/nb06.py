"""Notebook 06 (rhythmic DMPs): the canonical system of eq. 3, phase and amplitude.

The hints never give the closed form: they say what the learner's curve gets wrong (its start,
its rate, its direction) and what to compare.  A numerical solution (Euler steps on the given
times, an ODE solver) is as right as the closed form, within a fraction of a percent.
"""

from __future__ import annotations

import numpy as np

from .exercise import FLOAT_ARRAY, Exercise, Mistake, checker, same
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
    name="phase", what="φ", kind=FLOAT_ARRAY, returns="phi",
    reference=lambda t, tau: t / tau, cases=_phase_cases, accept=_same_phase,
    show=lambda a: f"τ = {num(a[1])} and {len(a[0])} times from 0 to {num(a[0][-1])} s",
    hint="τ φ' = 1 says how fast φ grows; with φ(0) = 0 that fixes φ at every time.",
    passed="the phase grows at a constant rate set by τ: a larger τ runs the clock slower.",
    mistakes=(Mistake(lambda t, tau: t * tau, "your phase runs faster for a larger τ; τ φ' = 1 says the opposite."),
              Mistake(lambda t, tau: 2 * np.pi * t / tau, "eq. 3 fixes φ' itself, with no 2π: one period of the "
                      "motion is 2πτ seconds here."),
              Mistake(lambda t, tau: t / tau + 1, "φ(0) should be 0.")))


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
    name="amplitude", what="r", kind=FLOAT_ARRAY, returns="r",
    reference=_amplitude, cases=_amplitude_cases, accept=_close_to_r,
    show=lambda a: f"r_init = {num(a[1])}, r0 = {num(a[2])}, μ = {num(a[3])}, τ = {num(a[4])}",
    hint="τ r' = −μ (r − r0): the gap r − r0 changes at a rate proportional to itself. Check where your r starts, "
         "which way it goes and how fast it settles.",
    passed="r relaxes to r0, settling at a rate set by μ and τ: r0 sets the amplitude the oscillator settles to.",
    mistakes=(Mistake(lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t * tau),
                      "right shape, wrong speed: your r settles faster for a larger τ, and eq. 3's τ slows the clock "
                      "down."),
              Mistake(lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(-mu * t),
                      "right shape, wrong speed: the rate at which r − r0 shrinks has both μ and τ in it."),
              Mistake(lambda t, ri, r0, mu, tau: r0 + (ri - r0) * np.exp(mu * t / tau),
                      "your r moves away from r0; eq. 3 pulls r towards it (the minus sign)."),
              Mistake(lambda t, ri, r0, mu, tau: np.full_like(t, r0),
                      "your r is r0 from the start: r(0) should be r_init.")))

check_phase = checker(PHASE)
check_amplitude = checker(AMPLITUDE)
