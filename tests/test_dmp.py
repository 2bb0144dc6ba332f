import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imitlab.dmp import PrimitiveData, RhythmicDMP, fit_primitives, rollout


def demo(T=280, dt=0.02):
    t = np.arange(T) * dt
    P = T * dt
    y = np.column_stack([40 + 60 * np.sin(2 * np.pi * t / P) + 20 * np.sin(6 * np.pi * t / P),
                         -30 * (1 - np.cos(4 * np.pi * t / P)),
                         np.full(T, 12.5)])
    return y, dt


def test_reproduces_training_trajectory():
    y, dt = demo()
    out = RhythmicDMP().fit(y, dt).rollout()
    assert np.abs(out - y).mean(axis=0).max() < 0.1


def test_r0_scales_the_oscillation_about_y_m():
    """Eq. 3–5: f is linear in ṽ = r [cos φ, sin φ], and the transformation system is linear, so
    r0 = 2 doubles the deviation from y_m at every frame (after the start transient)."""
    y, dt = demo()
    xis = fit_primitives(y, dt)
    one = rollout(xis, 3 * len(y), dt)[len(y):]
    two = rollout([x.replace(r0=2.0) for x in xis], 3 * len(y), dt)[len(y):]
    y_m = np.array([x.y_m for x in xis])
    np.testing.assert_allclose(two - y_m, 2 * (one - y_m), atol=0.05)


def test_doubling_tau_doubles_the_period():
    y, dt = demo()
    xis = fit_primitives(y, dt)
    slow = rollout(xis, 2 * len(y), dt, tau_scale=2.0)
    np.testing.assert_allclose(slow[::2], rollout(xis, len(y), dt), atol=0.5)
    # the period: the slowed trajectory repeats after 2 P
    two = rollout(xis, 4 * len(y), dt, tau_scale=2.0)
    assert np.abs(two[: 2 * len(y)] - two[2 * len(y):]).mean() < 0.2


def test_constant_offset_shifts_output():
    y, dt = demo()
    xis = fit_primitives(y, dt)
    base = rollout(xis, len(y), dt)
    for mode in ("output", "attractor"):
        shifted = rollout(xis, len(y), dt, y_m_shift=10.0, offset_mode=mode)
        np.testing.assert_allclose(shifted[20:] - base[20:], 10.0, atol=1e-6)


def test_per_frame_offset_followed():
    y, dt = demo()
    xis = fit_primitives(y, dt)
    base = rollout(xis, len(y), dt)
    seq = 15 * np.sin(2 * np.pi * np.arange(len(y)) / len(y))
    out = rollout(xis, len(y), dt, y_m_shift=seq[:, None], offset_mode="output")
    np.testing.assert_allclose(out - base, np.broadcast_to(seq[:, None] - seq[0], out.shape), atol=1e-6)
    lagged = rollout(xis, len(y), dt, y_m_shift=seq[:, None], offset_mode="attractor")
    # through eq. 4 the sequence is followed with the transformation system's lag: within 20 %
    assert np.abs(lagged - base - (seq[:, None] - seq[0])).max() < 0.2 * 15


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(-40, 40))
def test_property_amplitude_and_offset_scaling(r0, shift):
    y, dt = demo(T=120)
    xis = fit_primitives(y, dt)
    base = rollout(xis, len(y), dt)
    ym = np.array([x.y_m for x in xis])
    out = rollout(xis, len(y), dt, r0=r0, y_m_shift=shift)
    np.testing.assert_allclose(out - ym - shift, r0 * (base - ym), atol=1e-6 * (1 + r0) * 100)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.5, 3.0))
def test_property_tau_scales_time(k):
    y, dt = demo(T=100)
    xis = fit_primitives(y, dt)
    n = int(round(len(y) * k))
    slow = rollout(xis, n, dt, tau_scale=k)
    # sampling the slow rollout at k-stretched times gives back the original shape
    idx = np.arange(len(y))
    back = np.interp(idx * k, np.arange(n), slow[:, 0])
    assert np.abs(back[: int(len(y) * 0.95)] - rollout(xis, len(y), dt)[: int(len(y) * 0.95), 0]).mean() < 1.0


def test_primitive_data_round_trip():
    y, dt = demo()
    xi = fit_primitives(y, dt)[0].replace(y_m=np.linspace(0, 1, 10))
    back = PrimitiveData.from_arrays(xi.to_arrays())
    np.testing.assert_array_equal(back.weights, xi.weights)
    np.testing.assert_array_equal(back.y_m, xi.y_m)
    assert back.tau == xi.tau and back.period == pytest.approx(len(y) * dt)


def test_bad_input():
    with pytest.raises(ValueError, match="NaN"):
        fit_primitives(np.full((10, 2), np.nan), 0.02)
    with pytest.raises(ValueError, match="at least 4"):
        fit_primitives(np.zeros((3, 1)), 0.02)
    y, dt = demo()
    with pytest.raises(ValueError, match="positive"):
        rollout(fit_primitives(y, dt), 10, dt, tau_scale=-1)


def test_reproduces_every_joint_of_the_radio_gymnastics():
    import imitlab

    for name, m in imitlab.load_gymnastics().items():
        dt = 1.0 / m.rate_hz
        out = rollout(fit_primitives(m.q, dt), len(m), dt)
        err = np.abs(out - m.q).mean(axis=0)
        assert err.max() <= 0.1, f"{name} {m.joint_names[int(err.argmax())]}: {err.max():.3f} deg"


def test_kernel_band_equals_every_kernel():
    from imitlab.dmp import _kernel_band, _kernels

    phi = np.linspace(0, 4 * np.pi, 777)
    for n in (5, 17, 300):
        idx, psi = _kernel_band(phi, n)
        full = _kernels(phi, n)
        full /= full.sum(-1, keepdims=True)
        dense = np.zeros_like(full)
        np.put_along_axis(dense, idx, psi, axis=1)
        np.testing.assert_allclose(dense, full, atol=1e-10)


def test_kernel_rows_are_every_kernel_to_the_bit():
    """The regression tables' kernels, exp run only near each centre, are _kernels' numbers: to the bit
    above the floor e^-700, and the floor itself within its last bits (a scalar exp and a vector unit's
    may round e^-700 apart on another CPU; 1e-304 adds nothing to any sum)."""
    from imitlab.dmp import _LOG_PSI_FLOOR, _kernel_rows, _kernels

    floor = np.exp(_LOG_PSI_FLOOR)
    for T in (4, 7, 50, 282, 283, 1000):
        for n in (1, 5, 17, 300, 1200):
            full = _kernels(2 * np.pi * np.arange(T) / T, n).T
            rows = _kernel_rows(T, n)
            above = full > 2 * floor
            np.testing.assert_array_equal(rows[above], full[above], err_msg=f"T={T}, N={n}")
            np.testing.assert_allclose(rows[~above], full[~above], rtol=1e-14, atol=0, err_msg=f"T={T}, N={n}")


def test_substeps_converge():
    y, dt = demo()
    xis = fit_primitives(y, dt)
    e = [np.abs(rollout(xis, len(y), dt, substeps=s) - y).mean() for s in (1, 2, 4)]
    assert e[2] < e[1] < e[0]
    with pytest.raises(ValueError, match="substeps"):
        rollout(xis, len(y), dt, substeps=0)


def test_phase_shift_reads_the_limit_cycle_later():
    """t0 (the phase alignment): a rollout of ξ with t0 = s shows the unshifted rollout at t + s,
    with a constant or a per-frame Y_m; it survives to_arrays/from_arrays, and files without it read as 0."""
    from imitlab.dmp import PrimitiveData, fit_primitives, rollout
    dt = 0.02
    t = np.arange(250) * dt
    y = 30 + 20 * np.sin(2 * np.pi * t / 5.0) + 5 * np.cos(6 * np.pi * t / 5.0)
    xi = fit_primitives(y[:, None], dt, 60)[0]
    long = rollout([xi], 300, dt)[:, 0]
    for ym in (xi.y_m, xi.y_m + 3 * np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))):
        base = rollout([xi.replace(y_m=ym)], 300, dt)[:, 0]
        shifted = rollout([xi.replace(y_m=ym, t0=5 * dt)], 200, dt)[:, 0]
        np.testing.assert_allclose(shifted, base[5:205], atol=0.05)
    assert np.abs(long[5:205] - long[:200]).max() > 1.0  # the shift is visible
    back = PrimitiveData.from_arrays(xi.replace(t0=0.03).to_arrays())
    assert back.t0 == 0.03
    old = {k: v for k, v in xi.to_arrays().items() if k != "t0"}
    assert PrimitiveData.from_arrays(old).t0 == 0.0
    with pytest.raises(ValueError, match="offset_mode"):
        rollout([xi.replace(t0=0.01)], 10, dt, offset_mode="attractor")


def _reference_rollout(xis, n_frames, dt, offset_mode="output", substeps=2):
    """Eq. 3–5 frame by frame: dense kernels, np.interp for Y_m, one step of the exact first-order
    hold at a time (the slow way the vectorised rollout must equal)."""
    from imitlab.dmp import _discretise, _kernels

    n_fine = (n_frames - 1) * substeps + 1
    h = dt / substeps
    out = np.empty((n_fine, len(xis)))
    for j, x in enumerate(xis):
        t = np.arange(n_fine) * h
        phi = t / x.tau
        psi = _kernels(phi, x.n_kernels)
        psi /= psi.sum(axis=1, keepdims=True)
        f = x.r0 * (psi @ x.weights[:, 0] * np.cos(phi) + psi @ x.weights[:, 1] * np.sin(phi))
        if np.ndim(x.y_m) == 0:
            ym = np.full(n_fine, float(x.y_m))
        else:
            seq = np.asarray(x.y_m, float)
            ym = np.interp((phi / (2 * np.pi)) % 1.0 * len(seq), np.arange(len(seq)), seq, period=len(seq))
        direct = ym - ym[0] if offset_mode == "output" else np.zeros(n_fine)
        if offset_mode == "output":
            ym = np.full(n_fine, ym[0])
        Phi, G1, G2 = (a[0] for a in _discretise(np.array([x.tau]), x.alpha_z, x.beta_z, h))
        state = np.array([ym[0] + (x.y0 - (x.y_m if np.ndim(x.y_m) == 0 else x.y_m[0])), x.z0])
        out[0, j] = state[0]
        for k in range(1, n_fine):
            u0, u1 = np.array([f[k - 1], ym[k - 1]]), np.array([f[k], ym[k]])
            state = Phi @ state + G1 @ u0 + G2 @ (u1 - u0)
            out[k, j] = state[0]
        out[:, j] += direct
    return out[::substeps]


def test_vectorised_rollout_equals_the_frame_by_frame_system():
    """The rollout (closed-form phase, kernel band, joints in groups, prefix scan over time) equals
    the system integrated one step at a time to 1e-9 degrees: per-frame and constant offsets,
    several τ and kernel counts in one call, both offset modes."""
    y, dt = demo()
    xis = fit_primitives(y, dt) + fit_primitives(y[:, :2], dt, 12)
    rng = np.random.default_rng(1)
    xis = [xis[0], xis[1].replace(tau=xis[1].tau * 1.37, r0=0.6),
           xis[2].replace(y_m=xis[2].y_m + 8 * np.sin(np.arange(56) / 7.0)),
           xis[3].replace(y_m=rng.normal(0, 5, 31), tau=xis[3].tau * 0.8), xis[4]]
    for mode in ("output", "attractor"):
        np.testing.assert_allclose(rollout(xis, 301, dt, offset_mode=mode),
                                   _reference_rollout(xis, 301, dt, offset_mode=mode), rtol=0, atol=1e-9)


def test_period_table_is_one_period_of_the_rollout():
    """dmp.period_table (forced and free responses, kept in the owner's memo) equals a rollout over one
    period, whatever τ, r0, offset and start are, with a memo and without, and a kept part is not shared
    by ξ of other weights."""
    from imitlab.dmp import period_table
    from imitlab.memo import Memo, using

    y, dt = demo()
    xis = fit_primitives(y, dt) + fit_primitives(y[:, :2], dt, 12)
    mods = [xis[0], xis[1].replace(tau=xis[1].tau * 1.31, r0=0.7, y0=xis[1].y0 + 4.0),
            xis[2].replace(tau=xis[2].tau * 0.77, y_m=xis[2].y_m - 9.0, z0=xis[2].z0 * 0.3), xis[3], xis[4]]
    memo = Memo()
    for n in (400, 57):
        want = np.column_stack([rollout([x], n, x.period / n)[:, 0] for x in mods])
        np.testing.assert_allclose(period_table(mods, n_dense=n), want, rtol=0, atol=1e-9)
        with using(memo):
            first = period_table(mods, n_dense=n)
            np.testing.assert_array_equal(period_table(mods, n_dense=n), first)  # from the memo: the same bits
        np.testing.assert_array_equal(first, period_table(mods, n_dense=n))  # a memo changes only the time
    # overrides: the oscillation about 0 from another start, and another amplitude
    x = mods[1]
    got = period_table([x], r0=[1.9], y_m=[0.0], y_start=[2.5], z_start=[-1.0])[:, 0]
    want = rollout([x.replace(r0=1.9, y_m=0.0, y0=2.5, z0=-1.0)], 400, x.period / 400)[:, 0]
    np.testing.assert_allclose(got, want, atol=1e-9)
    # other weights get their own forced response, in the memo that holds the first one's
    other = xis[0].replace(weights=xis[0].weights * -1.0)
    with using(memo):
        got = period_table([other])[:, 0]
    np.testing.assert_allclose(got, rollout([other], 400, other.period / 400)[:, 0], atol=1e-9)
    assert memo.info()["hits"] > 0


def test_sample_periodic_is_np_interp_with_a_period():
    from imitlab.dmp import sample_periodic

    rng = np.random.default_rng(2)
    v = rng.normal(size=(37, 4))
    period = 2.9
    grid = np.arange(37) * period / 37
    x = rng.uniform(-10, 10, 200)
    want = np.column_stack([np.interp(x, grid, v[:, g], period=period) for g in range(4)])
    np.testing.assert_allclose(sample_periodic(v, period, x), want, atol=1e-12)
    X = rng.uniform(-3, 8, (50, 4))  # each column its own times
    want = np.column_stack([np.interp(X[:, g], grid, v[:, g], period=period) for g in range(4)])
    np.testing.assert_allclose(sample_periodic(v, period, X), want, atol=1e-12)


def test_the_rollout_integrates_eq_3_to_5_as_written():
    """The equations as written (canonical_system, forcing_term, transformation_system), integrated
    with small Euler steps, give the rollout's trajectory: the closed-form, batched rollout is eq. 3–5."""
    from imitlab.dmp import canonical_system, fit_primitives, forcing_term, rollout, transformation_system

    T, dt = 282, 0.02
    u = np.arange(T) / T
    y = 30 * np.sin(2 * np.pi * u) + 10 * np.cos(6 * np.pi * u) + 5
    xi = fit_primitives(y[:, None], dt, 100)[0]
    fine = 40
    h = dt / fine
    t = np.arange((T - 1) * fine + 1) * h
    phi, r = canonical_system(t, xi.tau, xi.r0)
    assert np.allclose(r, xi.r0) and np.allclose(np.diff(phi), h / xi.tau)
    f = forcing_term(phi, r, xi.weights)
    yy, zz = np.empty(len(t)), np.empty(len(t))
    yy[0], zz[0] = xi.y0, xi.z0
    for k in range(len(t) - 1):
        dy, dz = transformation_system(yy[k], zz[k], f[k], xi.y_m, xi.tau, xi.alpha_z, xi.beta_z)
        yy[k + 1], zz[k + 1] = yy[k] + h * dy, zz[k] + h * dz
    np.testing.assert_allclose(yy[::fine], rollout([xi], T, dt)[:, 0], atol=0.05)
