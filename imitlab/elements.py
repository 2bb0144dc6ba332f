"""Motion elements: quantised joint angles (paper §II-B, eq. 1; §III-A eq. 7; §III-C eq. 11).

A joint's range of motion [θ_min, θ_max] is divided into N_q evenly spaced *motion element*
angles (eq. 1).  A trajectory becomes a *motion element vector* O by taking, at every frame, the
nearest element (eq. 7); the same nearest-element rule gives the quantised angle vector D of a
generated trajectory (eq. 11).

Eq. 1 as printed, θ_u_i = θ_min + (θ_max − θ_min)·i/(N_q − 1) for i = 1…N_q, overshoots θ_max at
i = N_q; imitlab counts i = 0…N_q − 1 so that the first element is θ_min and the last θ_max
exactly.  Symbols are returned 0-based (u_1 is symbol 0).
"""

from __future__ import annotations

import numpy as np

from .config import check_values
from .errors import ConfigError
from .joints import JOINT_LIMITS_DEG
from .ties import DEG_TIE

__all__ = ["element_angles", "quantise", "quantised_angles", "element_weights", "element_weights_many",
           "MotionElements"]


def element_angles(theta_min: float, theta_max: float, n_levels: int) -> np.ndarray:
    """The motion element angles D = {θ_u_1, …, θ_u_Nq} of eq. 1, in degrees.

    Parameters
    ----------
    theta_min, theta_max : float
        The joint's range of motion, degrees, ``theta_min < theta_max``.
    n_levels : int
        N_q >= 2.

    Returns
    -------
    ndarray, shape (n_levels,)
        ``theta_min`` first and ``theta_max`` last, evenly spaced.
    """
    n_levels = check_values(n_levels=n_levels)["n_levels"]  # the config's rule and message
    _check_range(theta_min, theta_max)
    return _angles(theta_min, theta_max, n_levels)


def _check_range(theta_min, theta_max) -> None:
    if not (np.isfinite(theta_min) and np.isfinite(theta_max)) or not theta_min < theta_max:
        raise ConfigError(f"need a finite range theta_min < theta_max, got [{theta_min}, {theta_max}]")


def _angles(theta_min, theta_max, n_levels: int) -> np.ndarray:
    """Eq. 1 for ranges and N_q already checked: (N_q,) for one range, (K, N_q) for K ranges."""
    lo, hi = np.asarray(theta_min, dtype=float)[..., None], np.asarray(theta_max, dtype=float)[..., None]
    out = lo + (hi - lo) * np.arange(int(n_levels)) / (n_levels - 1)
    out[..., -1:] = hi  # θ_max itself, not its last bits from the sum
    return out


def quantise(angles, theta_min, theta_max, n_levels: int) -> np.ndarray:
    """Eq. 7: the index of the nearest motion element for each angle.

    Angles outside the range map to the end elements.  Ties (an angle half-way, or above it by at most
    :data:`imitlab.ties.DEG_TIE`) go to the lower element, so that an angle on an element's edge — a
    still joint's 0° often is — gets one element on every machine, whatever the last bits of the
    computation that made it.  Broadcasts: ``angles`` of shape (T, J) with per-joint ``theta_min``/``max`` of
    shape (J,).

    Returns
    -------
    ndarray of int
        Symbols 0 … n_levels − 1, same shape as ``angles``.
    """
    a = np.asarray(angles, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ConfigError("cannot quantise NaN or infinite angles")
    lo = np.asarray(theta_min, dtype=float)
    hi = np.asarray(theta_max, dtype=float)
    step = (hi - lo) / (n_levels - 1)
    x = (a - lo) / step
    idx = np.ceil(x - 0.5 - DEG_TIE / step)  # nearest; half-way (within the tie tolerance) rounds down
    return np.clip(idx, 0, n_levels - 1).astype(np.int64)


def quantised_angles(angles, theta_min, theta_max, n_levels: int) -> np.ndarray:
    """Eq. 11: the nearest element *angle* for each angle (D_recog)."""
    lo = np.asarray(theta_min, dtype=float)
    hi = np.asarray(theta_max, dtype=float)
    k = quantise(angles, lo, hi, n_levels)
    return lo + (hi - lo) * k / (n_levels - 1)


#: Where element_weights evaluates the Gaussian CDF: _NDTR_LOW < z < _NDTR_ONE.  ndtr(z) is exactly 1.0
#: from z = 8.5 on, and below 1e-29 for z <= −11.3, where it is taken as 0: 1e-19 of the emission floor,
#: it changes no λ (checked in the tests).
_NDTR_LOW, _NDTR_ONE = -11.3, 8.5
_NDTR_MID, _NDTR_HALF = (_NDTR_ONE + _NDTR_LOW) / 2, (_NDTR_ONE - _NDTR_LOW) / 2  # |z − mid| < half


# The Gaussian CDF, numpy only (scipy.special costs a third of a second to import, more than the
# command-line experiment may take): Cephes' ndtr (S. L. Moshier), the algorithm of
# scipy.special.ndtr, with its rational approximations of erf and erfc.
_ERF_T = (9.60497373987051638749e0, 9.00260197203842689217e1, 2.23200534594684319226e3, 7.00332514112805075473e3,
          5.55923013010394962768e4)
_ERF_U = (3.35617141647503099647e1, 5.21357949780152679795e2, 4.59432382970980127987e3, 2.26290000613890934246e4,
          4.92673942608635921086e4)
_ERFC_P = (2.46196981473530512524e-10, 5.64189564831068821977e-1, 7.46321056442269912687e0, 4.86371970985681366614e1,
           1.96520832956077098242e2, 5.26445194995477358631e2, 9.34528527171957607540e2, 1.02755188689515710272e3,
           5.57535335369399327526e2)
_ERFC_Q = (1.32281951154744992508e1, 8.67072140885989742329e1, 3.54937778887819891062e2, 9.75708501743205489753e2,
           1.82390916687909736289e3, 2.24633760818710981792e3, 1.65666309194161350182e3, 5.57535340817727675546e2)
_ERFC_R = (5.64189583547755073984e-1, 1.27536670759978104416e0, 5.01905042251180477414e0, 6.16021097993053585195e0,
           7.40974269950448939160e0, 2.97886665372100240670e0)
_ERFC_S = (2.26052863220117276590e0, 9.39603524938001434673e0, 1.20489539808096656605e1, 1.70814450747565897222e1,
           9.60896809063285878198e0, 3.36907645100081516050e0)


def _polevl(x, coef, monic=False):
    """Horner's rule: Σ c_i x^(n−i), with a leading coefficient 1 if ``monic`` (Cephes' p1evl)."""
    y = x + coef[0] if monic else np.full_like(x, coef[0])
    for c in coef[1:]:
        y = y * x + c
    return y


def _erf_small(x):
    """erf(x) for |x| <= 1."""
    z = x * x
    return x * _polevl(z, _ERF_T) / _polevl(z, _ERF_U, monic=True)


def _ndtr(a) -> np.ndarray:
    """Φ(a), the standard normal CDF, elementwise: scipy.special.ndtr's values (the same bits on the
    tests' grid of 2 million points)."""
    a = np.asarray(a, dtype=float)
    x = a * np.sqrt(0.5)
    z = np.abs(x)
    out = np.empty_like(a)
    small = z < np.sqrt(0.5)
    out[small] = 0.5 + 0.5 * _erf_small(x[small])
    erfc = np.empty(np.count_nonzero(~small))
    big = np.flatnonzero(~small)
    zb = z[big]
    mid = zb < 1.0
    erfc[mid] = 1.0 - _erf_small(zb[mid])
    with np.errstate(under="ignore", over="ignore", invalid="ignore"):
        for lo, hi, P, Q in ((1.0, 8.0, _ERFC_P, _ERFC_Q), (8.0, np.inf, _ERFC_R, _ERFC_S)):
            part = (zb >= lo) & (zb < hi) if hi < np.inf else zb >= lo
            if np.any(part):
                zt = zb[part]
                y = np.exp(-zt * zt) * _polevl(zt, P) / _polevl(zt, Q, monic=True)
                erfc[part] = np.where(-zt * zt < -7.09782712893383996843e2, 0.0, y)  # (±inf: 0 and 1)
    y = 0.5 * erfc
    out[big] = np.where(x[big] > 0, 1.0 - y, y)
    return out


def element_weights(pos, theta_min: float, theta_max: float, n_levels: int, *, dt: float, blur_deg: float,
                    sweep: float = 1.0, blur_rel: float = 0.0, n_points: int = 9) -> np.ndarray:
    """How much each frame of a trajectory stands for each motion element: soft eq. 7.

    A frame observed at angle pos_t stands for every angle the joint could have shown there: the
    angles it sweeps through within the frame, pos_t ± |v_t| dt / 2 (``sweep``; another performance
    sampled at another phase of the frame reads one of them), each blurred by a Gaussian of
    ``blur_deg`` (how much two performances differ at the same phase).  The weight of element u is
    the probability that such an angle falls in u's cell of eq. 7 (the angles nearest θ_u; the end
    cells reach past the range).  With ``blur_deg = 0`` and no sweep it is the one-hot of eq. 7.

    Parameters
    ----------
    pos : array_like (T,)
        One period of the joint at the observation rate, degrees (it wraps around).
    theta_min, theta_max, n_levels
        Eq. 1.
    dt : float
        The observation step, seconds.
    blur_deg : float
        Standard deviation of the Gaussian, degrees (>= 0).

    Returns
    -------
    ndarray (T, n_levels), rows summing to 1.
    """
    p = np.asarray(pos, dtype=float)
    if p.ndim != 1 or len(p) == 0:
        raise ConfigError(f"pos must be a non-empty 1-D trajectory, got shape {p.shape}")
    return element_weights_many(p[:, None], [theta_min], [theta_max], n_levels, dt=dt, blur_deg=blur_deg,
                                sweep=sweep, blur_rel=blur_rel, n_points=n_points)[0]


def element_weights_many(pos, theta_min, theta_max, n_levels: int, *, dt: float, blur_deg: float,
                         sweep: float = 1.0, blur_rel: float = 0.0, n_points: int = 9) -> np.ndarray:
    """:func:`element_weights` of K trajectories at once, each over its own range.

    Parameters
    ----------
    pos : array_like (T, K)
        K trajectories of one length, time-major, degrees.
    theta_min, theta_max : array_like (K,)
        Each one's range (eq. 1).

    Returns
    -------
    ndarray (K, T, n_levels), rows summing to 1.
    """
    ndtr = _ndtr
    P = np.asarray(pos, dtype=float)
    if P.ndim != 2 or P.shape[0] == 0:
        raise ConfigError(f"pos must be a non-empty (T, K) array of trajectories, got shape {P.shape}")
    if not blur_deg >= 0:
        raise ConfigError(f"blur_deg must be >= 0, got {blur_deg!r}")
    if not 0 <= sweep <= 1:
        raise ConfigError(f"sweep must be a fraction of a frame in [0, 1], got {sweep!r}")
    lo, hi = np.atleast_1d(np.asarray(theta_min, float)), np.atleast_1d(np.asarray(theta_max, float))
    K = P.shape[1]
    if lo.shape != (K,) or hi.shape != (K,):
        raise ConfigError(f"need one range per trajectory: {K} trajectories, ranges of shape {lo.shape}, {hi.shape}")
    n_levels = check_values(n_levels=n_levels)["n_levels"]  # N_q once, then each range, with their messages
    for a, b in {(a, b) for a, b in zip(lo, hi, strict=True)}:
        _check_range(a, b)
    ang = _angles(lo, hi, n_levels)  # (K, N_q): eq. 1
    edges = (ang[:, :-1] + ang[:, 1:]) / 2  # cell boundaries of eq. 7, (K, N_q − 1)
    p = np.ascontiguousarray(P.T)  # (K, T): each row reduced as a 1-D trajectory is
    if sweep > 0 and p.shape[1] > 2:
        half = sweep * np.abs(np.roll(p, -1, axis=1) - np.roll(p, 1, axis=1)) / 4  # sweep·|v| dt / 2, periodic
    else:
        half = np.zeros_like(p)
    sigma = blur_deg + blur_rel * np.abs(p - p.mean(axis=1, keepdims=True))  # (K, T): amplitudes vary about the mean
    hard = ~np.any(sigma > 0, axis=1)  # trajectories with no blur at all: eq. 7's cells exactly
    sigma = np.maximum(sigma, 1e-9)
    w = np.empty((K, p.shape[1], int(n_levels)))
    moving = np.any(half > 0, axis=1)  # a joint that never moves stands for its one angle per frame
    for group, u in ((np.flatnonzero(moving), np.linspace(-1, 1, int(n_points))),
                     (np.flatnonzero(~moving), np.zeros(1))):
        step = max(1, 50000 // (p.shape[1] * len(u) * edges.shape[1]))  # a few joints at a time: in cache
        for k in range(0, len(group), step):
            s = group[k:k + step]
            pts = p[s, :, None] + half[s, :, None] * u  # (k, T, n) angles the frame stands for
            z = edges[s, None, None, :] - pts[..., None]  # (k, T, n, N_q − 1): how far each edge is above
            hs = hard[s]
            hard_cdf = z[hs] > 0 if np.any(hs) else None  # eq. 7's cells exactly where there is no blur
            np.divide(z, sigma[s][:, :, None, None], out=z)
            # P(angle < edge), evaluated where it is neither 1 nor below 1e-29 (_NDTR_LOW, _NDTR_ONE)
            near = np.abs(z - _NDTR_MID) < _NDTR_HALF
            cdf = (z >= _NDTR_ONE).astype(float)
            cdf[near] = ndtr(z[near])
            if hard_cdf is not None:
                cdf[hs] = hard_cdf
            # the mean over the swept angles of each cell's probability: the swept CDFs' mean, differenced
            w[s] = np.diff(cdf.mean(axis=2), axis=-1, prepend=0.0, append=1.0)
    return w / w.sum(axis=-1, keepdims=True)


class MotionElements:
    """Motion elements of every joint: N_q levels over each joint's range of motion.

    Parameters
    ----------
    n_levels : int
        N_q, the number of quantisation levels (paper: 10).
    limits : dict of str to (float, float), optional
        ``{joint: (θ_min, θ_max)}`` in degrees; default the model's joint limits
        (:data:`imitlab.JOINT_LIMITS_DEG`).  Joints not listed use the default.
    """

    def __init__(self, n_levels: int = 10, limits: dict | None = None):
        self.n_levels = check_values(n_levels=n_levels)["n_levels"]
        self.limits = dict(JOINT_LIMITS_DEG)
        for name, (lo, hi) in (limits or {}).items():
            if name not in JOINT_LIMITS_DEG:
                raise KeyError(f"unknown joint {name!r} in limits")
            _check_range(lo, hi)
            self.limits[name] = (float(lo), float(hi))
        for lo, hi in self.limits.values():  # (the model's own too: every range is checked once, here)
            _check_range(lo, hi)
        self._angles: dict = {}  # joint → its element angles, made on first use

    def angles(self, joint: str) -> np.ndarray:
        """The element angles of one joint (eq. 1); made once per joint (read-only)."""
        if joint not in self._angles:
            lo, hi = self.limits[joint]
            self._angles[joint] = _angles(lo, hi, self.n_levels)
            self._angles[joint].flags.writeable = False
        return self._angles[joint]

    def _bounds(self, joints):
        lo = np.array([self.limits[j][0] for j in joints])
        hi = np.array([self.limits[j][1] for j in joints])
        return lo, hi

    def quantise(self, q, joints) -> np.ndarray:
        """Eq. 7 for a (T, J) array whose columns are ``joints``; returns int symbols (T, J)."""
        lo, hi = self._bounds(joints)
        return quantise(q, lo, hi, self.n_levels)

    def weights(self, pos, joint: str, *, dt: float, blur_deg: float, sweep: float = 1.0,
                blur_rel: float = 0.0) -> np.ndarray:
        """:func:`element_weights` of one joint's trajectory."""
        lo, hi = self.limits[joint]
        return element_weights(pos, lo, hi, self.n_levels, dt=dt, blur_deg=blur_deg, sweep=sweep, blur_rel=blur_rel)

    def weights_many(self, pos, joints, *, dt: float, blur_deg: float, sweep: float = 1.0,
                     blur_rel: float = 0.0) -> np.ndarray:
        """:func:`element_weights_many` of a (T, K) array whose columns are ``joints``: (K, T, N_q)."""
        lo, hi = self._bounds(joints)
        return element_weights_many(pos, lo, hi, self.n_levels, dt=dt, blur_deg=blur_deg, sweep=sweep,
                                    blur_rel=blur_rel)

    def quantised_angles(self, q, joints) -> np.ndarray:
        """Eq. 11 for a (T, J) array: nearest element angles."""
        lo, hi = self._bounds(joints)
        return quantised_angles(q, lo, hi, self.n_levels)
