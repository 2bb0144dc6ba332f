"""Rhythmic dynamical movement primitives (paper §II-D, eq. 3–6; used by eq. 12–14).

Canonical system (eq. 3), a limit-cycle oscillator with phase φ and amplitude r::

    τ φ' = 1,        τ r' = −μ (r − r0)

imitlab starts r at r0, so r ≡ r0 for all time and μ (the rate at which r would settle) never acts:
φ(t) = t / τ and r(t) = r0 in closed form.  Eq. 4's α_z, β_z are :data:`ALPHA_Z`, :data:`BETA_Z`.

Transformation system (eq. 4), whose output y is the joint trajectory::

    τ z' = α_z (β_z (y_m − y) − z),        τ y' = z + f(ṽ, φ)

Forcing term (eq. 5), N locally linear models on ṽ = [r cos φ, r sin φ] weighted by von Mises
(periodic Gaussian) kernels ψ_i = exp(h (cos(φ − c_i) − 1))::

    f(ṽ, φ) = Σ_i ψ_i w_iᵀ ṽ / Σ_i ψ_i

The primitive data ξ = {W, r0, τ, Y_m} (eq. 6) is :class:`PrimitiveData`.

Learning.  One period is the whole instructed motion of duration P (T frames at dt, P = T·dt),
so τ = P / 2π.  y_m is the mean angle.  With periodic derivatives (FFT over the period), the
periodic steady state z(t) of the z-equation driven by the demonstration is exact, and
f_target = τ y' − z; each w_i is then the locally weighted least-squares fit of f_target on ṽ
(r0 = 1 while learning).  Because the system is linear in (y − y_m, z, f), scaling r0 scales
the oscillation about y_m, and doubling τ doubles the period.

Rolling out.  φ and r have closed forms; the (y, z) system is linear with inputs f and y_m and is
integrated exactly between frames with a first-order hold (matrix exponential), vectorised over
joints.  y_m may be a per-frame sequence Y_m = {y_m_i} (eq. 13).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .config import N_KERNELS as DEFAULT_N_KERNELS
from .errors import ConfigError
from .memo import current, lookup

__all__ = ["PrimitiveData", "RhythmicDMP", "canonical_system", "forcing_term", "transformation_system",
           "kernel_centres", "kernel_width", "fit_primitives", "rollout",
           "sample_periodic", "period_table", "N_DENSE", "ALPHA_Z", "BETA_Z", "DEFAULT_N_KERNELS"]

#: α_z of eq. 4 (1/s, scaled by τ).
ALPHA_Z = 25.0
#: β_z of eq. 4: α_z / 4 makes the transformation system critically damped.
BETA_Z = ALPHA_Z / 4.0
#: Integration steps per output frame in :func:`rollout`: f is held first-order between
#: substeps, so the rollout follows the continuous system more closely (see :func:`rollout`).
SUBSTEPS = 2


# -- the equations, as written (the rollout below integrates them in closed form, batched) ------------
def canonical_system(t, tau: float, r0: float = 1.0):
    """Eq. 3, τ φ' = 1 and τ r' = −μ (r − r0), started on the limit cycle (r(0) = r0): ``(φ(t), r(t))``
    = (t / τ, r0) for times ``t`` (so μ never acts)."""
    t = np.asarray(t, dtype=float)
    return t / float(tau), np.full(t.shape, float(r0))


def forcing_term(phi, r, weights) -> np.ndarray:
    """Eq. 5, f(ṽ, φ) = Σ_i ψ_i w_iᵀ ṽ / Σ_i ψ_i with ṽ = [r cos φ, r sin φ] and von Mises kernels
    ψ_i = exp(h (cos(φ − c_i) − 1)), for phases ``phi`` (T,) and amplitudes ``r`` (T,); ``weights`` (N, 2)."""
    phi = np.asarray(phi, dtype=float)
    W = np.asarray(weights, dtype=float)
    psi = _kernels(phi, len(W))  # (T, N)
    v = np.asarray(r, dtype=float)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)  # (T, 2)
    return (psi * (v @ W.T)).sum(axis=1) / psi.sum(axis=1)


def transformation_system(y, z, f, y_m, tau: float, alpha_z: float = None, beta_z: float = None):
    """Eq. 4, τ z' = α_z (β_z (y_m − y) − z) and τ y' = z + f: ``(y', z')``."""
    a = ALPHA_Z if alpha_z is None else alpha_z
    b = BETA_Z if beta_z is None else beta_z
    return (z + f) / tau, a * (b * (y_m - y) - z) / tau


def kernel_centres(n_kernels: int) -> np.ndarray:
    """Kernel centres c_i evenly over one cycle of phase, [0, 2π)."""
    return 2 * np.pi * np.arange(n_kernels) / n_kernels


def kernel_width(n_kernels: int, overlap: float = 0.7) -> float:
    """Von Mises concentration h so that a kernel's width is ``overlap`` times the spacing."""
    spacing = 2 * np.pi / n_kernels
    return 1.0 / (overlap * spacing) ** 2


def _kernels(phi, n_kernels):
    """ψ_i(φ) = exp(h (cos(φ − c_i) − 1)) for every phase and kernel, shape (T, N)."""
    c = kernel_centres(n_kernels)
    h = kernel_width(n_kernels)
    phi = np.asarray(phi, dtype=float)[..., None]
    # cos(φ − c) = cos φ cos c + sin φ sin c: two outer products instead of T·N cosines
    arg = np.cos(phi) * (h * np.cos(c)) + np.sin(phi) * (h * np.sin(c))
    arg -= h
    np.maximum(arg, _LOG_PSI_FLOOR, out=arg)  # e^-700, not an underflow to 0 (_LOG_PSI_FLOOR)
    return np.exp(arg, out=arg)


#: The floor of a kernel's log activation in :func:`_kernels` (e^-700: the same as 0 to double
#: precision in every sum, and exp of a normal number is far faster than of one that underflows).
_LOG_PSI_FLOOR = -700.0


def _kernel_rows(T: int, n_kernels: int) -> np.ndarray:
    """``_kernels(2π t / T, n_kernels).T`` for t = 0 … T − 1, the kernels as rows: (N, T).

    The same numbers, but exp runs only where a kernel is above :data:`_LOG_PSI_FLOOR`: within
    arccos(1 + floor / h) of its centre (a frame more on each side); every other entry is e^floor
    (one exp of the floor, which may differ from a vector unit's in its last bit: 1e-304 adds nothing)."""
    c = kernel_centres(n_kernels)
    h = kernel_width(n_kernels)
    phi = 2 * np.pi * np.arange(T) / T
    reach = np.arccos(max(-1.0, 1.0 + _LOG_PSI_FLOOR / h))  # radians
    half = int(np.ceil(reach * T / (2 * np.pi))) + 1  # frames each side of the frame nearest c_i
    if 2 * half + 1 >= T:
        return np.ascontiguousarray(_kernels(phi, n_kernels).T)
    cols = (np.rint(c * T / (2 * np.pi)).astype(np.int64)[:, None] + np.arange(-half, half + 1)) % T
    arg = np.cos(phi)[cols] * (h * np.cos(c))[:, None] + np.sin(phi)[cols] * (h * np.sin(c))[:, None]
    arg -= h  # the steps of _kernels, element by element
    np.maximum(arg, _LOG_PSI_FLOOR, out=arg)
    out = np.full((n_kernels, T), np.exp(_LOG_PSI_FLOOR))
    np.put_along_axis(out, cols, np.exp(arg), axis=1)
    return out


def _kernel_band(phi, n_kernels, reach: float = 7.0):
    """Normalised kernel activations where they matter: ``(idx (T, B), ψ/Σψ (T, B))``.

    A von Mises kernel of :func:`kernel_width` falls below e^-24 of its peak ``reach`` spacings
    from its centre (h (1 − cos d) ≈ d² / (2 (0.7 s)²)), so each phase needs only the 2·reach + 1
    kernels nearest it; the rest changes f by less than 1e-10 of itself.  With few kernels the
    band is all of them.
    """
    phi = np.asarray(phi, dtype=float)
    half = int(np.ceil(reach))
    if 2 * half + 1 >= n_kernels:
        idx = np.broadcast_to(np.arange(n_kernels), phi.shape + (n_kernels,))
    else:
        nearest = np.rint(phi / (2 * np.pi) * n_kernels).astype(np.int64)
        idx = (nearest[:, None] + np.arange(-half, half + 1)) % n_kernels
    c = kernel_centres(n_kernels)[idx]
    psi = np.exp(kernel_width(n_kernels) * (np.cos(phi[:, None] - c) - 1.0))
    psi /= psi.sum(-1, keepdims=True)
    return idx, psi


@dataclass(frozen=True)
class PrimitiveData:
    """Primitive data ξ = {W, r0, τ, Y_m} of one joint (eq. 6).

    Attributes
    ----------
    weights : ndarray, shape (N, 2)
        W = {w_i}, the local models of eq. 5.
    r0 : float
        Amplitude (1 when learned).
    tau : float
        Temporal scale in seconds per radian of phase: the period is 2π τ.
    y_m : float or ndarray
        Offset in degrees: one value, or a per-frame sequence Y_m = {y_m_i} (eq. 13) spread over
        one period.
    y0, z0 : float
        Initial state of the transformation system, so that a rollout starts where the learned
        motion starts (an imitlab addition; the paper does not say how the system starts).
    t0 : float
        Phase shift in seconds: a rollout at time t shows the limit cycle at time t + t0 (0 when
        learned; the modifying part aligns a modified primitive's phase with the instructed motion
        within a quarter of an observation frame, see :func:`imitlab.imitator.modify`).
    warp : ndarray or None
        A phase that follows the instruction (beyond the paper): a per-frame phase shift in seconds
        spread over one period like a per-frame Y_m, so that a rollout at time t shows the limit cycle
        at t + t0 + warp(t) — a tempo that changes within the motion (:mod:`imitlab.alignment`); a
        per-frame Y_m is still read at t + t0.  None: the constant tempo of eq. 3, φ = t / τ.
    """

    weights: np.ndarray
    r0: float
    tau: float
    y_m: float | np.ndarray
    y0: float
    z0: float
    alpha_z: float = ALPHA_Z
    beta_z: float = BETA_Z
    t0: float = 0.0
    warp: np.ndarray | None = field(default=None, compare=False)
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def period(self) -> float:
        """2π τ, seconds."""
        return 2 * np.pi * self.tau

    @property
    def n_kernels(self) -> int:
        return len(self.weights)

    def replace(self, **changes) -> PrimitiveData:
        """A copy with some fields changed (e.g. the modified τ and Y_m of eq. 12)."""
        unknown = set(changes) - _PRIMITIVE_FIELDS
        if unknown:
            raise TypeError(f"PrimitiveData has no field {sorted(unknown)[0]!r}")
        new = object.__new__(PrimitiveData)  # (a frozen dataclass: its fields set as __init__ sets them)
        new.__dict__.update(self.__dict__)
        new.__dict__["meta"] = dict(self.meta)
        new.__dict__.update(changes)
        return new

    def to_arrays(self) -> dict:
        out = {"weights": np.asarray(self.weights), "r0": np.array(self.r0), "tau": np.array(self.tau),
               "y_m": np.asarray(self.y_m, dtype=float), "y0": np.array(self.y0), "z0": np.array(self.z0),
               "gains": np.array([self.alpha_z, self.beta_z]), "t0": np.array(self.t0)}
        if self.warp is not None:
            out["warp"] = np.asarray(self.warp, dtype=float)
        return out

    @classmethod
    def from_arrays(cls, a: dict, meta=None) -> PrimitiveData:
        ym = np.asarray(a["y_m"], dtype=float)
        g = np.asarray(a["gains"], dtype=float)
        t0 = float(a["t0"]) if "t0" in a else 0.0  # older files have no phase shift
        warp = np.asarray(a["warp"], dtype=float) if "warp" in a else None
        return cls(np.asarray(a["weights"], dtype=float), float(a["r0"]), float(a["tau"]),
                   float(ym) if ym.ndim == 0 else ym, float(a["y0"]), float(a["z0"]),
                   float(g[0]), float(g[1]), t0, warp, meta=dict(meta or {}))  # a third gain (μ) in old files is unused


_PRIMITIVE_FIELDS = frozenset(f.name for f in dataclasses.fields(PrimitiveData))


# -- learning --------------------------------------------------------------------------------------
def fit_primitives(y, dt: float, n_kernels: int = DEFAULT_N_KERNELS, *, alpha_z: float = ALPHA_Z,
                   beta_z: float = BETA_Z, ridge: float = 1e-8) -> list[PrimitiveData]:
    """Learn ξ for every column of a trajectory whose whole length is one period.

    Parameters
    ----------
    y : array_like, shape (T, J)
        Joint angles in degrees, time-major.
    dt : float
        Sample step in seconds.
    n_kernels : int
        N, the number of local models.

    Returns
    -------
    list of PrimitiveData, one per joint.
    """
    Y = np.asarray(y, dtype=float)
    if Y.ndim == 1:
        Y = Y[:, None]
    T, J = Y.shape
    if T < 4:
        raise ConfigError(f"a rhythmic DMP needs at least 4 frames of one period, got {T}")
    if not np.all(np.isfinite(Y)):
        raise ConfigError("the trajectory contains NaN or infinity")
    if not (dt > 0):
        raise ConfigError(f"dt must be positive, got {dt}")
    if int(n_kernels) != n_kernels or n_kernels < 1:
        raise ConfigError(f"n_kernels must be a positive integer, got {n_kernels!r}")
    period = T * dt
    tau = period / (2 * np.pi)
    y_m = Y.mean(axis=0)
    spec = np.fft.rfft(Y - y_m, axis=0)  # (K, J)
    k = np.arange(spec.shape[0])[:, None]
    # τ ω_k = k because τ = P / 2π: periodic derivative and steady-state z, exactly
    dyspec = 1j * k * spec  # spectrum of τ y'
    zspec = -alpha_z * beta_z * spec / (alpha_z + 1j * k)
    tau_dy = np.fft.irfft(dyspec, n=T, axis=0)
    z = np.fft.irfft(zspec, n=T, axis=0)
    f_target = tau_dy - z  # (T, J)
    # Locally weighted regression for every kernel i and joint j (2×2 normal equations):
    #   w_ij = (Σ_t ψ_ti ṽ_t ṽ_tᵀ)^-1 Σ_t ψ_ti ṽ_t f_tj
    N = int(n_kernels)
    Scc, Scs, Sss, psi, c, s = lookup(("dmp.regression", T, N), lambda: _regression_tables(T, N))
    Scc, Sss = Scc + ridge, Sss + ridge
    b = _columns_product(psi, np.concatenate([c[:, None] * f_target, s[:, None] * f_target], axis=1))
    bc, bs = b[:, :J], b[:, J:]  # Σ_t ψ_ti (c_t, s_t) f_tj: (N, J) each
    det = Scc * Sss - Scs * Scs
    W = np.stack([(Sss[:, None] * bc - Scs[:, None] * bs) / det[:, None],
                  (Scc[:, None] * bs - Scs[:, None] * bc) / det[:, None]], axis=-1)  # (N, J, 2)
    y0 = Y[0]
    z0 = z[0]
    return [PrimitiveData(W[:, j].copy(), 1.0, float(tau), float(y_m[j]), float(y0[j]), float(z0[j]),
                          alpha_z, beta_z) for j in range(J)]


#: Columns per matrix product of :func:`_columns_product`.
_PRODUCT_COLUMNS = 16


def _column_chunks(B) -> np.ndarray:
    """B (T, J) as its columns taken :data:`_PRODUCT_COLUMNS` at a time, the last chunk padded with
    zeros: (chunks, T, width), each chunk contiguous.

    BLAS sums a column of a product in another order when it falls in a matrix's last, narrower block
    of columns, so a joint's ξ would depend on how many joints were fitted with it; products of one
    width (:func:`_chunked_product`) give every column the same arithmetic (a motion fitted alone or
    with every other one gets the same ξ, to the bit)."""
    T, J = B.shape
    w = _PRODUCT_COLUMNS
    chunks = np.zeros((-(-J // w), T, w))
    for c in range(len(chunks)):
        chunks[c, :, :min(w, J - c * w)] = B[:, c * w:(c + 1) * w]
    return chunks


def _chunked_product(A, chunks, take=slice(None)) -> np.ndarray:
    """A @ B[take] from B's :func:`_column_chunks`, one product per chunk: (A's rows, chunks × width)."""
    return np.concatenate([A @ chunk[take] for chunk in chunks], axis=1)


def _columns_product(A, B) -> np.ndarray:
    """A @ B in products of one width (:func:`_column_chunks`)."""
    return _chunked_product(A, _column_chunks(B))[:, :B.shape[1]]


def _regression_tables(T: int, n_kernels: int):
    """The parts of :func:`fit_primitives`'s normal equations that depend only on T and N, with
    r = r0 = 1 and φ_t = 2π t / T: Σ_t ψ_ti (c², cs, s²)_t (N,), the kernels ψ (N, T) and c, s (T,)
    (c = cos φ, s = sin φ).  Kept per (T, N) in the running memo (:mod:`imitlab.memo`): every
    motion of one length shares them."""
    phi = 2 * np.pi * np.arange(T) / T
    psi = _kernel_rows(T, n_kernels)  # (N, T)
    c, s_ = np.cos(phi), np.sin(phi)
    Scc, Scs, Sss = (psi @ np.stack([c * c, c * s_, s_ * s_], axis=1)).T
    for a in (Scc, Scs, Sss, psi, c, s_):
        a.flags.writeable = False
    return Scc, Scs, Sss, psi, c, s_


# -- rolling out -----------------------------------------------------------------------------------
def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a batch (…, n, n) by scaling and squaring with a Taylor series.

    Each matrix is scaled by its own power of two (not the batch's largest), so that its exponential
    does not depend on what else is in the batch."""
    M = np.asarray(M, dtype=float)
    norm = np.abs(M).sum(axis=-1).max(axis=-1)  # (…,)
    with np.errstate(divide="ignore"):
        s = np.where(norm > 0, np.maximum(0, np.ceil(np.log2(np.where(norm > 0, norm, 1.0))) + 1), 0).astype(int)
    A = M / (2.0 ** s)[..., None, None]
    E = np.broadcast_to(np.eye(M.shape[-1]), M.shape).copy()
    term = E.copy()
    for i in range(1, 14):
        term = term @ A / i
        E = E + term
    for k in range(int(s.max()) if s.size else 0):
        more = s > k
        E[more] = E[more] @ E[more]
    return E


def _discretise(tau, alpha_z, beta_z, dt):
    """First-order-hold discretisation of x = [y, z] with input u = [f, y_m], per joint."""
    J = len(tau)
    M = np.zeros((J, 6, 6))
    it = 1.0 / np.asarray(tau)
    M[:, 0, 1] = it
    M[:, 1, 0] = -alpha_z * beta_z * it
    M[:, 1, 1] = -alpha_z * it
    M[:, 0, 2] = it
    M[:, 1, 3] = alpha_z * beta_z * it
    M[:, :4, :] *= dt
    M[:, 2, 4] = 1.0
    M[:, 3, 5] = 1.0
    E = _expm(M)
    return E[:, :2, :2], E[:, :2, 2:4], E[:, :2, 4:6]


def rollout(xis, n_frames: int, dt: float, *, tau_scale: float | np.ndarray = 1.0,
            r0: float | np.ndarray | None = None, y_m_shift=0.0, offset_mode: str = "output",
            substeps: int = SUBSTEPS) -> np.ndarray:
    """Generate trajectories from primitive data, one column per ξ.

    Parameters
    ----------
    xis : sequence of PrimitiveData
        One per joint; they may differ in τ, r0, offsets and kernel count.
    n_frames : int
        Number of output frames at times k·dt, k = 0 … n_frames − 1.
    dt : float
        Output step in seconds.
    tau_scale : float or (J,)
        Multiplies every ξ's τ (2 doubles the period).
    r0 : float or (J,), optional
        Replaces the amplitude.
    y_m_shift : float, (J,) or (n_frames, J)
        Added to the offset; per frame when 2-D.
    offset_mode : {"output", "attractor"}
        How a per-frame offset acts.  ``"output"`` (default): the attractor centre follows y_m
        at once, so the output is shifted frame by frame by y_m(t) − y_m(0) — exactly what a
        constant offset does, extended to a sequence.  ``"attractor"``: y_m(t) is fed through the
        transformation system (eq. 4) and reaches the output with its second-order lag.

    Returns
    -------
    ndarray, shape (n_frames, J), degrees.

    Notes
    -----
    A per-frame y_m inside a ξ (eq. 13) is spread evenly over one (scaled) period and linearly
    interpolated at the output times; past the period it repeats.

    The system is integrated at dt / ``substeps`` (exact for f linear between substeps) and
    returned at every frame (docs/results.md measures the error against the number of substeps).
    """
    if int(substeps) != substeps or substeps < 1:
        raise ConfigError(f"substeps must be a positive integer, got {substeps!r}")
    substeps = int(substeps)
    xis = list(xis)
    if any(x.t0 != 0 or x.warp is not None for x in xis):
        return _rollout_shifted(xis, n_frames, dt, tau_scale, r0, y_m_shift, offset_mode, substeps)
    if substeps > 1 and n_frames > 1:
        n_fine = (n_frames - 1) * substeps + 1
        shift = np.asarray(y_m_shift, float)
        if shift.ndim == 2:
            k = np.arange(n_fine) / substeps
            shift = np.column_stack([np.interp(k, np.arange(len(shift)), col) for col in shift.T])
        return _rollout(xis, n_fine, dt / substeps, tau_scale, r0, shift, offset_mode)[::substeps]
    return _rollout(xis, n_frames, dt, tau_scale, r0, y_m_shift, offset_mode)


def sample_periodic(values, period: float, x) -> np.ndarray:
    """Periodic linear interpolation of columns sampled on a uniform grid, all columns at once.

    ``values[i, g]`` is column g at time i · period / n (n = ``len(values)``); the result at x is
    what ``np.interp(x, grid, values[:, g], period=period)`` gives, to rounding.

    Parameters
    ----------
    values : array_like (n, G)
    period : float
    x : array_like (M,) or (M, G)
        Times, any real numbers (they wrap around); 2-D gives each column its own times.

    Returns
    -------
    ndarray (M, G)
    """
    v = np.asarray(values, dtype=float)
    n = len(v)
    u = np.asarray(x, dtype=float) * (n / period)
    i0 = np.floor(u)
    frac = u - i0
    i0 = i0.astype(np.int64) % n
    i1 = (i0 + 1) % n
    if u.ndim == 1:
        lo, hi = v[i0], v[i1]
        return lo + (hi - lo) * frac[:, None]
    cols = np.arange(v.shape[1])[None, :]
    lo, hi = v[i0, cols], v[i1, cols]
    return lo + (hi - lo) * frac


#: Samples per period of the dense tables a phase shift reads (:func:`period_table`).
N_DENSE = 400

def _band(n_frames: int, dt: float, tau: float, n_kernels: int):
    """:func:`_phase_band`, kept in the running memo."""
    return lookup(("dmp.band", n_frames, dt, tau, n_kernels), lambda: _phase_band(n_frames, dt, tau, n_kernels))


def _cycle_parts(xis, n_dense: int, substeps: int):
    """The two parts of a rollout over one period that depend on ξ only through W, sampled at
    ``n_dense`` phases 2π k / n_dense: ``(F (n, J), H (n, 2))``.

    The transformation system is linear in its state and in f, and a rollout whose step is a fixed
    fraction of the period is the same in phase whatever τ is (the discretisation depends on
    dt / τ only).  So one period of any ξ is ``y_m + r0 F + (y_start − y_m) H[:, 0] + z_start H[:, 1]``:
    F is the response to f with r0 = 1 from rest, H the free responses to a unit initial y and z.
    In the running memo (:mod:`imitlab.memo`) F is kept per weights (their bytes: a learned ξ and every
    ξ modified from it share W), H per gains."""
    memo = current()
    a, b = xis[0].alpha_z, xis[0].beta_z
    key_h = ("dmp.H", a, b, n_dense, substeps)
    keys = [("dmp.F", x.weights.tobytes(), x.weights.shape, x.alpha_z, x.beta_z, n_dense, substeps) for x in xis]
    H = memo.find(key_h) if memo is not None else None
    out = [memo.find(k) if memo is not None else None for k in keys]
    todo = list(dict.fromkeys(k for k, o in zip(keys, out, strict=True) if o is None))  # each weights once
    first = {k: keys.index(k) for k in todo}
    tau = 1.0 / (2 * np.pi)  # a period of 1 s: every period is the same in phase
    extra = []
    if H is None:  # free responses: no forcing (zero weights), unit initial y, then unit initial z
        extra = [PrimitiveData(np.zeros((1, 2)), 1.0, tau, 0.0, 1.0, 0.0, a, b),
                 PrimitiveData(np.zeros((1, 2)), 1.0, tau, 0.0, 0.0, 1.0, a, b)]
    if todo or extra:
        forced = [xis[first[k]].replace(r0=1.0, tau=tau, y_m=0.0, y0=0.0, z0=0.0, t0=0.0, warp=None) for k in todo]
        # kernels of one count share a rollout; the free responses have their own (one kernel)
        table = np.empty((n_dense, len(forced) + len(extra)))
        groups: dict = {}
        for i, x in enumerate(forced + extra):
            groups.setdefault(x.n_kernels, []).append(i)
        allx = forced + extra
        for idx in groups.values():
            table[:, idx] = rollout([allx[i] for i in idx], n_dense, 1.0 / n_dense, substeps=substeps)
        made = {}
        for i, k in enumerate(todo):
            col = table[:, i].copy()
            col.flags.writeable = False
            made[k] = col
            if memo is not None:
                memo.put(k, col)
        out = [made[k] if o is None else o for k, o in zip(keys, out, strict=True)]
        if extra:
            H = table[:, len(forced):].copy()
            H.flags.writeable = False
            if memo is not None:
                memo.put(key_h, H)
    return np.column_stack(out), H


def period_table(xis, *, r0=None, y_m=None, y_start=None, z_start=None, n_dense: int = N_DENSE,
                 substeps: int = SUBSTEPS) -> np.ndarray:
    """One period of each ξ at ``n_dense`` evenly spaced phases from phase 0: what
    ``rollout([x], n_dense, x.period / n_dense)`` gives (to rounding), from cached parts.

    Parameters
    ----------
    xis : sequence of PrimitiveData
        One constant offset each (a learned ξ), unless ``y_m`` is given.
    r0, y_m, y_start, z_start : array_like (J,), optional
        Replace each ξ's amplitude, constant offset and starting state (default: its own, the start
        being y0 and z0 as a rollout starts them).

    Returns
    -------
    ndarray (n_dense, J), degrees.
    """
    xis = list(xis)
    if len({(x.alpha_z, x.beta_z) for x in xis}) > 1:
        raise ConfigError("all primitives in one table must share α_z and β_z")
    F, H = _cycle_parts(xis, int(n_dense), int(substeps))
    ym = np.array([float(x.y_m) for x in xis]) if y_m is None else np.asarray(y_m, float)
    amp = np.array([x.r0 for x in xis]) if r0 is None else np.asarray(r0, float)
    ys = np.array([x.y0 for x in xis]) if y_start is None else np.asarray(y_start, float)
    zs = np.array([x.z0 for x in xis]) if z_start is None else np.asarray(z_start, float)
    return ym + amp * F + (ys - ym) * H[:, :1] + zs * H[:, 1:]


def _ym_many(xs, t, period) -> np.ndarray:
    """The offsets of several ξ at times ``t`` (M,) or (M, G): each one's y_m, or its per-frame Y_m
    spread over one period (eq. 13), those of one length interpolated together; (M, G)."""
    return _per_frame_many([x.y_m for x in xs], t, period)


def _per_frame_many(values, t, period) -> np.ndarray:
    """Several per-frame quantities at times ``t`` (M,) or (M, G): each a constant, or a sequence spread
    over one period and read with wrap-around, those of one length interpolated together; (M, G)."""
    t = np.asarray(t, dtype=float)
    out = np.empty((t.shape[0], len(values)))
    by_length: dict = {}
    for g, v in enumerate(values):
        if np.ndim(v) == 0:
            out[:, g] = float(v)
        else:
            by_length.setdefault(len(v), []).append(g)
    for L, gs in by_length.items():
        seqs = np.stack([np.asarray(values[g], dtype=float) for g in gs], axis=1)  # (L, G')
        tg = t if t.ndim == 1 else t[:, gs]
        out[:, gs] = sample_periodic(seqs, L, (tg / period) % 1.0 * L)
    return out


def _rollout_shifted(xis, n_frames, dt, tau_scale, r0, y_m_shift, offset_mode, substeps):
    """:func:`rollout` when some ξ have a phase shift t0 or a warp: those are rolled out over one period
    densely from their start on the limit cycle and read at t + t0 (+ warp(t)); the offset acts on the
    output, read at the same phase."""
    if offset_mode != "output":
        raise ConfigError("a phase-shifted primitive (t0 != 0) needs offset_mode='output'")
    J = len(xis)
    ts = np.broadcast_to(np.asarray(tau_scale, float), (J,))
    amp = None if r0 is None else np.broadcast_to(np.asarray(r0, float), (J,))
    xis = [x.replace(tau=x.tau * ts[k], r0=x.r0 if amp is None else float(amp[k])) for k, x in enumerate(xis)]
    out = np.empty((n_frames, J))
    plain = [k for k, x in enumerate(xis) if x.t0 == 0 and x.warp is None]
    if plain:
        out[:, plain] = rollout([xis[k] for k in plain], n_frames, dt, offset_mode=offset_mode, substeps=substeps)
    t = np.arange(n_frames) * dt
    by_period: dict = {}
    for k, x in enumerate(xis):
        if x.t0 != 0 or x.warp is not None:
            by_period.setdefault(float(x.period), []).append(k)
    for period, ks in by_period.items():  # one table per period (a motion's joints share it)
        group = [xis[k] for k in ks]
        ym0 = np.array([float(x.y_m) if np.ndim(x.y_m) == 0 else float(np.asarray(x.y_m)[0]) for x in group])
        # the oscillation about 0 over one period, from its start (y0 − y_m(0), z0) (period_table)
        dense = period_table(group, y_m=np.zeros(len(ks)), y_start=np.array([x.y0 for x in group]) - ym0,
                             substeps=substeps)
        ts_k = t[:, None] + np.array([x.t0 for x in group])[None, :]  # (T, G): each read at t + t0
        ts_y = ts_k.copy()  # Y_m is read there too: a warp moves the limit cycle, not the offsets
        warped = [g for g, x in enumerate(group) if x.warp is not None]
        if warped:  # + warp(t), the per-frame phase shift spread over one period
            ts_k[:, warped] += _per_frame_many([group[g].warp for g in warped], t, period)
        out[:, ks] = sample_periodic(dense, period, ts_k) + _ym_many(group, ts_y, period)
    return out + np.asarray(y_m_shift, float)


#: Kernels per block of the forcing term's banded product (:func:`_phase_band`).
_BAND_BLOCK = 32


def _phase_band(n_frames: int, dt: float, tau: float, n_kernels: int):
    """The forcing term's kernels at the phases φ_k = k dt / τ, laid out for :func:`_forcing`.

    Row k of the (T, 2N) matrix S holds ψ_i(φ_k) (cos φ_k, sin φ_k) / Σψ for the kernels of
    :func:`_kernel_band` (columns 2i and 2i + 1), so that f / r0 = S W for W of shape (2N, J).  S is
    banded: the frames whose nearest kernel falls in one block of :data:`_BAND_BLOCK` kernels use only
    the block and the band around it, so it is kept as dense blocks ``(rows, first kernel, kernels,
    M (rows, 2 kernels))``.  Kept per (T, dt, τ, N) in the running memo: a rollout's phases depend on
    nothing else, and every motion of one length, learned or modified with τ unchanged, shares them."""
    phi = np.arange(n_frames) * dt / tau
    idx, psi = _kernel_band(phi, n_kernels)  # the kernels that matter at each phase
    pv = psi[:, :, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)[:, None, :]  # (T, K, 2)
    K = idx.shape[1]
    if K >= n_kernels:  # few kernels: one dense block of all of them
        M = np.zeros((n_frames, n_kernels, 2))
        np.put_along_axis(M, idx[:, :, None].repeat(2, axis=2), pv, axis=1)
        M.flags.writeable = False
        return ((slice(0, n_frames), 0, n_kernels, M.reshape(n_frames, -1)),)
    half = K // 2
    start = idx[:, half] // _BAND_BLOCK  # the block of each frame's nearest kernel
    blocks = []
    for s in np.unique(start):
        rows = np.flatnonzero(start == s)
        lo, width = int(s) * _BAND_BLOCK - half, _BAND_BLOCK + 2 * half
        M = np.zeros((len(rows), width, 2))
        M[np.arange(len(rows))[:, None], (idx[rows] - lo) % n_kernels] = pv[rows]
        M.flags.writeable = False
        contiguous = rows[-1] - rows[0] + 1 == len(rows)
        blocks.append((slice(int(rows[0]), int(rows[-1]) + 1) if contiguous else rows, lo, width,
                       M.reshape(len(rows), -1)))
    return tuple(blocks)


def _forcing(blocks, W, n_frames: int) -> np.ndarray:
    """Σ_i ψ̃_i (w_i1 cos φ + w_i2 sin φ) at every frame for W (N, 2, J): the banded product of
    :func:`_phase_band`, block by block, in products of one width (:func:`_column_chunks`, so that a
    joint's forcing does not depend on the others)."""
    N, _, J = W.shape
    chunks = _column_chunks(W.reshape(2 * N, J))  # the joints in chunks of one width, each contiguous
    out = np.empty((n_frames, chunks.shape[0] * chunks.shape[2]))
    for rows, lo, width, M in blocks:
        if lo >= 0 and lo + width <= N:
            take = slice(2 * lo, 2 * (lo + width))
        else:  # the band wraps around the period
            take = (2 * (np.arange(lo, lo + width) % N)[:, None] + np.arange(2)).ravel()
        out[rows] = _chunked_product(M, chunks, take)
    return out[:, :J]


def _linear_scan(Phi, c0, c1):
    """x_k = Φ x_(k−1) + c_k for k ≥ 1 and x_0 = c_0, every column at once, on the y and z components
    ``c0``, ``c1`` (T, J); Φ is (J, 2, 2).  Returns the y component (T, J).

    A parallel prefix scan in log2(T) numpy steps, over a few columns at a time: the columns are
    independent, and a group small enough to stay in the processor's cache runs several times
    faster than the whole (the same arithmetic, column by column, to the bit)."""
    T, J = c0.shape
    out = np.empty((T, J))
    width = max(4, 16384 // max(T, 1))  # ~130 kB per array
    for s in range(0, J, width):
        a, b, P = np.array(c0[:, s:s + width]), np.array(c1[:, s:s + width]), Phi[s:s + width]
        offset = 1
        while offset < T:
            a0, a1 = a[:-offset], b[:-offset]
            n0 = P[:, 0, 0] * a0 + P[:, 0, 1] * a1
            n1 = P[:, 1, 0] * a0 + P[:, 1, 1] * a1
            a[offset:] += n0
            b[offset:] += n1
            P = P @ P
            offset *= 2
        out[:, s:s + width] = a
    return out


def _rollout(xis, n_frames, dt, tau_scale, r0, y_m_shift, offset_mode):
    """:func:`rollout` at one step per frame."""
    xis = list(xis)
    J = len(xis)
    if n_frames < 1:
        raise ConfigError(f"n_frames must be >= 1, got {n_frames}")
    t = np.arange(n_frames) * dt
    tau = np.array([x.tau for x in xis]) * np.broadcast_to(np.asarray(tau_scale, float), (J,))
    if np.any(tau <= 0) or not np.all(np.isfinite(tau)):
        raise ConfigError(f"τ must be positive and finite, got {tau}")
    amp = np.array([x.r0 for x in xis]) if r0 is None else np.broadcast_to(np.asarray(r0, float), (J,))
    f = np.empty((n_frames, J))
    ym = np.empty((n_frames, J))
    # Joints that share τ and kernel count share the phase and the kernel activations.
    groups: dict = {}
    for j, x in enumerate(xis):
        groups.setdefault((float(tau[j]), x.n_kernels), []).append(j)
    for (tau_g, n_k), js in groups.items():
        phi = t / tau_g
        W = np.stack([xis[j].weights for j in js], axis=-1)  # (N, 2, G)
        # The oscillator starts on its limit cycle, r(0) = r0, so r stays r0 (eq. 3); eq. 5 with
        # the normalised ψ of the band: f = r0 Σ_k ψ_k (w_k,1 cos φ + w_k,2 sin φ)
        f[:, js] = amp[js] * _forcing(_band(n_frames, float(dt), tau_g, n_k), W, n_frames)
        # Y_m spread over one period, linearly interpolated with wrap-around (eq. 13), for all the
        # group's per-frame offsets of one length at once
        seqs: dict = {}
        for j in js:
            if np.ndim(xis[j].y_m) == 0:
                ym[:, j] = xis[j].y_m
            else:
                seqs.setdefault(len(xis[j].y_m), []).append(j)
        for L, jl in seqs.items():
            Y = np.stack([np.asarray(xis[j].y_m, dtype=float) for j in jl], axis=1)  # (L, G)
            frac = (phi / (2 * np.pi)) % 1.0 * L
            i0 = np.minimum(np.floor(frac).astype(np.int64), L - 1)
            w = (frac - i0)[:, None]
            lo, hi = Y[i0], Y[(i0 + 1) % L]
            ym[:, jl] = lo + (hi - lo) * w
    ym += np.asarray(y_m_shift, float)
    if offset_mode not in ("output", "attractor"):
        raise ConfigError(f"offset_mode must be 'output' or 'attractor', got {offset_mode!r}")
    direct = None
    if offset_mode == "output":
        direct = ym - ym[:1]
        ym = np.broadcast_to(ym[:1], ym.shape).copy()
    az = np.array([x.alpha_z for x in xis])
    bz = np.array([x.beta_z for x in xis])
    if np.ptp(az) > 0 or np.ptp(bz) > 0:
        raise ConfigError("all primitives in one rollout must share α_z and β_z")
    Phi, G1, G2 = _discretise(tau, az[0], bz[0], dt)
    # drive d_k = G1 u_(k−1) + G2 (u_k − u_(k−1)), u = [f, y_m], as y and z components (T − 1, J)
    df = np.diff(f, axis=0)
    if direct is not None:  # y_m held at y_m(0): its terms are constants (the same sums, fewer of them)
        d = [G1[:, r, 0] * f[:-1] + G1[:, r, 1] * ym[0] + G2[:, r, 0] * df for r in (0, 1)]
    else:
        dym = np.diff(ym, axis=0)
        d = [G1[:, r, 0] * f[:-1] + G1[:, r, 1] * ym[:-1] + G2[:, r, 0] * df + G2[:, r, 1] * dym for r in (0, 1)]
    # Start on the learned state, moved with the offset and scaled with the amplitude, so that a
    # modified primitive starts on its own limit cycle instead of with a transient.
    gain = amp / np.array([xx.r0 for xx in xis])
    learned_ym0 = np.array([xx.y_m if np.ndim(xx.y_m) == 0 else np.asarray(xx.y_m)[0] for xx in xis])
    y_start = ym[0] + (np.array([xx.y0 for xx in xis]) - learned_ym0) * gain
    z_start = np.array([xx.z0 for xx in xis]) * gain
    # x_k = Φ x_(k−1) + d_k for all k at once (a parallel prefix scan), on the y and z components
    # separately.
    c0 = np.concatenate([y_start[None], d[0]], axis=0)  # (T, J)
    c1 = np.concatenate([z_start[None], d[1]], axis=0)
    y = _linear_scan(Phi, c0, c1)
    return y + direct if direct is not None else y


class RhythmicDMP:
    """Rhythmic DMPs for several joints at once: a thin class over :func:`fit_primitives` and
    :func:`rollout`.

    Parameters
    ----------
    n_kernels : int
        N local models per joint.

    Attributes
    ----------
    primitives_ : list of PrimitiveData
        ξ of each joint after :meth:`fit`.
    dt_ : float
        The training sample step.
    n_frames_ : int
        The training length (one period).
    """

    def __init__(self, n_kernels: int = DEFAULT_N_KERNELS, *, alpha_z: float = ALPHA_Z, beta_z: float = BETA_Z):
        self.n_kernels = n_kernels
        self.alpha_z, self.beta_z = alpha_z, beta_z

    def fit(self, y, dt: float) -> RhythmicDMP:
        """Learn ξ from a (T, J) trajectory (the whole trajectory is one period)."""
        self.primitives_ = fit_primitives(y, dt, self.n_kernels, alpha_z=self.alpha_z, beta_z=self.beta_z)
        self.dt_ = float(dt)
        self.n_frames_ = int(np.shape(y)[0])
        return self

    @property
    def weights_(self) -> np.ndarray:
        """W of every joint, shape (J, N, 2)."""
        return np.stack([p.weights for p in self.primitives_])

    def rollout(self, n_frames: int | None = None, dt: float | None = None, **kw) -> np.ndarray:
        """Generate (n_frames, J); defaults reproduce the training period at the training rate."""
        return rollout(self.primitives_, self.n_frames_ if n_frames is None else n_frames,
                       self.dt_ if dt is None else dt, **kw)
