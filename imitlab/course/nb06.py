"""Notebook 06 (rhythmic DMPs): the canonical system of eq. 3, phase and amplitude.

The hints never give the closed form: they say what the learner's curve gets wrong (its start,
its rate, its direction) and what to compare.
"""

from __future__ import annotations

import numpy as np

from .feedback import Feedback, call_array, no, ok

__all__ = ["check_phase", "check_amplitude"]


def check_phase(fn) -> Feedback:
    """``fn(t, tau)`` -> the phase φ(t) of eq. 3 (τ φ' = 1, φ(0) = 0), radians."""
    t = np.linspace(0, 3, 31)
    tau = 2.0
    got, bad = call_array(fn, t, tau, what="φ", shape=t.shape)
    if bad is not None:
        return bad
    if np.allclose(got, t / tau):
        return ok("φ = t/τ: a larger τ makes the motion slower.")
    if np.allclose(got, np.mod(t / tau, 2 * np.pi)):
        return ok("φ = t/τ (wrapped to 2π, which the kernels ψ_i do anyway).")
    if np.allclose(got, t * tau):
        return no("your phase runs faster for a larger τ; τ φ' = 1 says the opposite. What is φ' ?")
    if np.allclose(got, 2 * np.pi * t / tau):
        return no("eq. 3 fixes φ' itself, with no 2π: one period of the motion is 2πτ seconds here.")
    if abs(got[0]) > 1e-9:
        return no("φ(0) should be 0.")
    return no("τ φ' = 1 gives φ a constant slope; check that your φ grows at that slope.")


def check_amplitude(fn) -> Feedback:
    """``fn(t, r_init, r0, mu, tau)`` -> r(t) solving eq. 3: τ r' = −μ (r − r0)."""
    t = np.linspace(0, 2, 41)
    r_init, r0, mu, tau = 0.2, 1.0, 3.0, 0.5
    got, bad = call_array(fn, t, r_init, r0, mu, tau, what="r", shape=t.shape)
    if bad is not None:
        return bad
    want = r0 + (r_init - r0) * np.exp(-mu * t / tau)
    if np.allclose(got, want, atol=1e-6):
        return ok("r relaxes exponentially to r0 with time constant τ/μ: r0 sets the amplitude.")
    if abs(got[0] - r_init) > 1e-6:
        return no(f"r(0) should be r_init = {r_init}; yours starts at {got[0]:.4g}.")
    if abs(got[-1] - r0) > 1e-3 and np.all(np.diff(np.abs(got - r0)) >= -1e-12):
        return no("your r moves away from r0; eq. 3 pulls r towards it (the minus sign).")
    # compare the rates: r − r0 shrinks by exp(−rate·t)
    d = np.abs((got - r0) / (r_init - r0))
    k = np.flatnonzero((d > 1e-6) & (d < 1))
    if k.size:
        rate = -np.log(d[k[0]]) / t[k[0]]
        if np.isclose(rate, mu * tau, rtol=1e-3):
            return no("right shape, wrong speed: your r settles faster for a larger τ, and eq. 3's τ slows "
                      "the clock down. Divide eq. 3 by τ and read off the rate.")
        if np.isclose(rate, mu, rtol=1e-3) or np.isclose(rate, 1 / tau, rtol=1e-3):
            return no("right shape, wrong speed: the rate at which r − r0 shrinks has both μ and τ in it.")
    return no("at t = 0 you are right; now check how r − r0 shrinks over time: in eq. 3 its rate of "
              "change is proportional to itself.")
