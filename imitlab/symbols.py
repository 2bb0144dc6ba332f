"""Motion symbols: left-to-right discrete HMMs (paper §II-A, §II-C eq. 2; §III-A eq. 8; §III-C eq. 10).

A motion symbol λ = {A, B} (eq. 2) is an HMM with N states S_1 … S_N over the N_q motion
elements.  It is *left-to-right* (Fig. 1): it starts in S_1 and moves only to itself or to the
next state.  It is learned from one motion element vector O by Baum-Welch, scored by Viterbi
(eq. 8), and its emission means along the Viterbi path give the expected motion element vector E
(eq. 10).

Two Baum-Welch implementations
------------------------------
``"batched"`` (:func:`imitlab.baum_welch.fit_left_to_right`, the default, :data:`FIT_BACKEND`)
fits many symbols in one pass of numpy (:func:`fit_symbols`: every joint of a motion, every motion
of a sweep); ``"hmmlearn"`` fits each with hmmlearn's :class:`~hmmlearn.hmm.CategoricalHMM`, set
up by :meth:`MotionSymbol.initial_hmm`.  Both start from the same λ and run the same EM with the
same stopping rule; tests/test_baum_welch.py checks that their log-likelihood histories and
parameters agree to 1e-9 and that Table II, Table III and every order decide the same.  The batched
one serves by default because it is several times faster (the benchmarks measure it) and it does
not import scikit-learn, which hmmlearn needs; hmmlearn stays the reference it is checked against.
Both hand their λ to :func:`apply_floors`, imitlab's step after Baum-Welch.

Why log P depends on T
----------------------
The Viterbi log-likelihood is a sum over frames, log P = log b_{q1}(o_1) + Σ_t [log a_{q(t-1)q(t)}
+ log b_{qt}(o_t)], so it grows more negative roughly in proportion to the number of frames T: a
motion observed at twice the rate, or twice as long, scores about twice as low.  The paper's
Th_familiar = −100 therefore only means something together with an observation rate and a motion
length.  A left-to-right model with N states spends about (T − N) log a + (N − 1) log(1 − a)
on transitions alone (a ≈ 1 − N/T), and each frame adds the emission's entropy.
:class:`imitlab.imitator.Imitator` observes at 10 Hz by default (docs/results.md gives the scores
this rate yields on the Radio Gymnastics motions); it offers a length-normalised threshold as an
option.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from .baum_welch import fit_left_to_right
from .config import EMISSION_FLOOR, TRANSITION_FLOOR, ImitatorConfig, check_values
from .errors import ConfigError
from .ties import LOG_P_TIE, first_max

__all__ = ["MotionSymbol", "left_to_right_transmat", "viterbi", "viterbi_batch", "decode_many", "expected_elements",
           "fit_symbols", "apply_floors", "FIT_BACKEND", "FIT_BACKENDS", "posteriors", "soften_many"]

#: The Baum-Welch that :meth:`MotionSymbol.fit` and :func:`fit_symbols` use unless told otherwise:
#: ``"batched"`` (numpy, many symbols at once; equal to hmmlearn to 1e-9, faster, no scikit-learn
#: import) or ``"hmmlearn"`` (the reference).  See the module docstring.
#: Baum-Welch's most iterations and its tolerance on log P (hmmlearn's meaning), the defaults of every λ.
N_ITER = 50
TOL = 1e-3
FIT_BACKEND = "batched"
FIT_BACKENDS = ("batched", "hmmlearn")

_log = logging.getLogger("imitlab.symbols")


class _ExpectedZeroRows(logging.Filter):
    """Drops hmmlearn's one warning that is expected here: "Some rows of transmat_ have zero sum" is
    a state the data never left, which a left-to-right model has whenever the motion ends before
    its last states (:meth:`MotionSymbol.fit` restores those rows).  Every other record passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Some rows of transmat_ have zero sum")


_HMMLEARN_LOG = logging.getLogger("hmmlearn.base")
_said_degenerate = False

# The default floors live in imitlab.config.  EMISSION_FLOOR: the least probability any state gives
# any motion element after training (then rows are renormalised); an element never seen in training
# then costs log(floor) per frame instead of making the whole score −∞.  TRANSITION_FLOOR: the least
# probability of staying in a state and of moving on.  Baum-Welch drives a_ii to 0 for a state the
# training sequence passes in one frame, and then a slower performance of the same motion (two
# frames there) costs log(0): −∞.  The floor keeps a left-to-right model elastic in time; it never
# creates transitions the topology forbids.


class _DropHmmlearnDegenerate(logging.Filter):
    """hmmlearn counts a full N×N transition matrix (N(N−1) free scalars) when it warns that a fit
    is degenerate.  A left-to-right model has only N−1 free transitions, so the warning does not
    apply as worded; imitlab says its own version once instead."""

    def filter(self, record):
        return "degenerate solution" not in record.getMessage()


logging.getLogger("hmmlearn.base").addFilter(_DropHmmlearnDegenerate())


def apply_floors(transmat, emissionprob, *, initial_stay, transition_floor: float,
                 emission_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """imitlab's step after Baum-Welch: (A, B) as a motion symbol keeps them.

    Rows of states the data never left (all zero, or not finite) get back the left-to-right row
    they started from (a_ii = ``initial_stay``; Baum-Welch cannot create non-zeros); every stay and
    next-state probability is at least ``transition_floor``; every emission probability at least
    ``emission_floor``; then every row is renormalised.  Separate from Baum-Welch so that another
    emission model or floor composes with either implementation.

    Parameters
    ----------
    transmat : ndarray (…, N, N)
    emissionprob : ndarray (…, N, N_q)
        As Baum-Welch left them (zero rows allowed); leading axes stack several symbols.
    initial_stay : float or ndarray (…)
        The a_ii each symbol started from.
    """
    A = np.array(transmat, dtype=float)
    N = A.shape[-1]
    stay = np.asarray(initial_stay, dtype=float)[..., None]  # (…, 1)
    dead = ~np.isfinite(A).all(axis=-1) | (A.sum(axis=-1) <= 0)  # (…, N)
    if dead.any():
        idx = np.arange(N)
        fresh = np.zeros(A.shape)
        fresh[..., idx[:-1], idx[:-1]] = stay
        fresh[..., idx[:-1], idx[:-1] + 1] = 1.0 - stay
        fresh[..., N - 1, N - 1] = 1.0
        A = np.where(dead[..., None], fresh, A)
    idx = np.arange(N - 1)
    A[..., idx, idx] = np.maximum(A[..., idx, idx], transition_floor)
    A[..., idx, idx + 1] = np.maximum(A[..., idx, idx + 1], transition_floor)
    B = np.maximum(np.nan_to_num(np.array(emissionprob, dtype=float)), emission_floor)
    return A / A.sum(axis=-1, keepdims=True), B / B.sum(axis=-1, keepdims=True)


def left_to_right_transmat(n_states: int, stay: float = 0.5) -> np.ndarray:
    """Transition matrix with a_ii = stay, a_i,i+1 = 1 − stay, and the last state absorbing."""
    A = np.zeros((n_states, n_states))
    idx = np.arange(n_states - 1)
    A[idx, idx] = stay
    A[idx, idx + 1] = 1.0 - stay
    A[-1, -1] = 1.0
    return A


def _initial_stay(n_states: int, n_frames: int) -> float:
    """a_ii that passes N states in T frames on average: 1 − (N − 1)/(T − 1)."""
    return max(0.0, 1.0 - (n_states - 1) / max(n_frames - 1, 1))


def _safe_log(x):
    with np.errstate(divide="ignore"):
        return np.log(x)


def viterbi(obs, startprob, transmat, emissionprob, *, complete_pass: bool = False):
    """Viterbi for a left-to-right HMM (self and next-state transitions only), eq. 8.

    Parameters
    ----------
    obs : array_like of int, shape (T,)
    startprob, transmat, emissionprob : ndarray
        π (N,), A (N, N), B (N, N_q).
    complete_pass : bool
        Require the path to end in the last state S_N (a full left-to-right pass).  Off: the path
        may end anywhere, as in the paper.

    Returns
    -------
    log_prob : float
        log P(O, Q* | λ) of the best path; −inf if no path is possible.
    states : ndarray of int, shape (T,)
    """
    lp, states = viterbi_batch(np.asarray(obs)[None], np.asarray(startprob)[None], np.asarray(transmat)[None],
                               np.asarray(emissionprob)[None], complete_pass=complete_pass)
    return float(lp[0]), states[0]


def viterbi_batch(obs, startprob, transmat, emissionprob, *, complete_pass: bool = False):
    """:func:`viterbi` for B sequences of equal length under B models at once.

    Parameters
    ----------
    obs : array_like of int, shape (B, T)
    startprob, transmat, emissionprob : ndarray, shapes (B, N), (B, N, N), (B, N, N_q)

    Returns
    -------
    log_prob : ndarray (B,)
    states : ndarray of int, shape (B, T)
    """
    o = np.asarray(obs, dtype=np.int64)
    return _viterbi_logs(o, _safe_log(startprob), _safe_log(np.diagonal(transmat, axis1=1, axis2=2)),
                         _safe_log(np.diagonal(transmat, 1, axis1=1, axis2=2)), _safe_log(emissionprob),
                         complete_pass=complete_pass)


def _viterbi_logs(o, log_pi, log_stay, log_next, log_emission, *, complete_pass: bool):
    """:func:`viterbi_batch` from the logarithms: π (B, N), a_ii (B, N), a_i,i+1 (B, N − 1), B (B, N, N_q).

    Each state's back pointer **stays unless coming from the previous state is better by more than**
    :data:`imitlab.ties.LOG_P_TIE`, and a path that may end anywhere ends in the first state within it
    of the best: two equally likely predecessors give the same path on every machine
    (:mod:`imitlab.ties`).  log P is the exact maximum either way.
    """
    B, T = o.shape
    N = log_pi.shape[-1]
    # state-major layout (…, N, B): every slice of the recursion is contiguous
    log_stay = np.ascontiguousarray(log_stay.T)  # (N, B)
    log_next = np.ascontiguousarray(log_next.T)  # (N − 1, B)
    logB = np.ascontiguousarray(np.take_along_axis(log_emission, o[:, None, :], axis=2).transpose(2, 1, 0))
    delta = log_pi.T + logB[0]  # (N, B)
    back = np.zeros((T, N, B), dtype=bool)  # True: came from the previous state
    stay = np.empty((N, B))
    stay_tied = np.empty((N, B))
    move = np.full((N, B), -np.inf)
    for t in range(1, T):
        np.add(delta, log_stay, out=stay)
        np.add(delta[:-1], log_next, out=move[1:])
        np.add(stay, LOG_P_TIE, out=stay_tied)
        np.greater(move, stay_tied, out=back[t])  # ties (within LOG_P_TIE) stay
        np.maximum(move, stay, out=delta)
        delta += logB[t]
    rows = np.arange(B)
    end = np.full(B, N - 1) if complete_pass else first_max(delta, LOG_P_TIE, axis=0)
    log_prob = delta[end, rows] if complete_pass else np.max(delta, axis=0)
    states = np.empty((B, T), dtype=np.int64)
    s = end.copy()
    for t in range(T - 1, -1, -1):
        states[:, t] = s
        s = s - back[t, s, rows]
    return log_prob, states


def expected_elements(emissionprob, states, element_angles) -> np.ndarray:
    """Eq. 10: e_i = Σ_j b_{q_i}(u_j) θ_u_j, the expected element angle along a state path."""
    means = np.asarray(emissionprob) @ np.asarray(element_angles, dtype=float)
    return means[np.asarray(states)]


class _Parameter:
    """A fitted parameter of λ (π, A or B): setting it drops the Viterbi logarithms made from the old one."""

    def __set_name__(self, owner, name):
        self.name = "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        try:
            return obj.__dict__[self.name]
        except KeyError:
            raise AttributeError(self.name[1:]) from None

    def __set__(self, obj, value):
        obj.__dict__[self.name] = value
        obj.__dict__["_logs"] = None


class MotionSymbol:
    """A motion symbol λ = {A, B} (eq. 2): a left-to-right HMM over N_q motion elements.

    Parameters
    ----------
    n_states : int
        N (paper: 20).
    n_levels : int
        N_q, the number of motion elements (paper: 10).
    emission_floor : float
        Least emission probability after training (default :data:`EMISSION_FLOOR`).
    transition_floor : float
        Least self and next-state transition probability after training (default
        :data:`TRANSITION_FLOOR`).
    n_iter, tol : int, float
        Baum-Welch iterations and convergence tolerance.
    random_state : int
        Passed to hmmlearn.  With the deterministic initialisation used here the fit does not
        draw random numbers, but the seed is explicit so that it never silently varies.

    Attributes
    ----------
    startprob_, transmat_, emissionprob_ : ndarray
        π (always S_1), A (left-to-right), B (floored), after :meth:`fit`.
    n_frames_ : int
        Length of the training sequence.
    converged_ : bool
        hmmlearn's meaning: the tolerance was met or ``n_iter`` was reached.
    n_iter_ : int
        Baum-Welch iterations run.
    history_ : ndarray
        log P(O | λ) of each iteration, computed before its M-step.
    """

    def __init__(self, n_states: int = 20, n_levels: int = 10, *, emission_floor: float = EMISSION_FLOOR,
                 transition_floor: float = TRANSITION_FLOOR, n_iter: int = N_ITER, tol: float = TOL,
                 random_state: int = 0):
        # the configuration's rules are the one check of these values (same rule, same message everywhere)
        c = check_values(n_states=n_states, n_levels=n_levels, emission_floor=emission_floor,
                         transition_floor=transition_floor, random_state=random_state)
        if isinstance(n_iter, bool) or not isinstance(n_iter, int) or n_iter < 1:
            raise ConfigError(f"n_iter (Baum-Welch iterations) must be an integer >= 1, got {n_iter!r}")
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
            raise ConfigError(f"tol (Baum-Welch tolerance) must be a finite number >= 0, got {tol!r}")
        self._set(c["n_states"], c["n_levels"], c["emission_floor"], c["transition_floor"], int(n_iter), float(tol),
                  c["random_state"])

    startprob_ = _Parameter()
    transmat_ = _Parameter()
    emissionprob_ = _Parameter()

    def _set(self, n_states, n_levels, emission_floor, transition_floor, n_iter, tol, random_state):
        self._logs = None  # the Viterbi's logarithms of π, A and B (:meth:`_log_params`), made once
        self.n_states = n_states
        self.n_levels = n_levels
        self.emission_floor = emission_floor
        self.transition_floor = transition_floor
        self.n_iter = n_iter
        self.tol = tol
        self.random_state = random_state

    @classmethod
    def from_config(cls, config: ImitatorConfig) -> MotionSymbol:
        """The (unfitted) motion symbol of a configuration: N, N_q, the floors and the seed.

        The one place where the library turns an :class:`~imitlab.config.ImitatorConfig` into a
        motion symbol (the Imitator, the order search and the panels call it).  The configuration
        checked its values when it was made, so they are not checked again.
        """
        if not isinstance(config, ImitatorConfig):
            raise ConfigError(f"from_config takes an ImitatorConfig, got {type(config).__name__}")
        sym = cls.__new__(cls)
        sym._set(config.n_states, config.n_levels, config.emission_floor, config.transition_floor, N_ITER, TOL,
                 config.random_state)
        return sym

    # -- training --------------------------------------------------------------------------------
    def _initial_emissions(self, o):
        """Even split of the sequence over the states: state k starts from the histogram of its
        share of the frames (plus the floor)."""
        N, Q = self.n_states, self.n_levels
        bounds = np.linspace(0, len(o), N + 1).round().astype(int)
        state = np.searchsorted(bounds[1:], np.arange(len(o)), side="right")  # bounds[k] <= t < bounds[k+1]
        B = self.emission_floor + np.bincount(state * Q + o, minlength=N * Q).reshape(N, Q)
        return B / B.sum(axis=1, keepdims=True)

    def fit(self, obs, weights=None, *, backend: str | None = None) -> MotionSymbol:
        """Learn λ from one motion element vector by Baum-Welch (:func:`fit_symbols` of one).

        Parameters
        ----------
        obs : array_like of int, shape (T,)
            Symbols 0 … N_q − 1, T >= N.
        weights : array_like (T, N_q), optional
            Soft elements (:func:`imitlab.elements.element_weights`): after Baum-Welch the
            emissions are softened (:meth:`soften`).  None: the plain HMM.
        backend : {"batched", "hmmlearn"}, optional
            Default :data:`FIT_BACKEND`.

        Raises
        ------
        ValueError
            For symbols out of range, or fewer frames than states.
        """
        fit_symbols([self], [obs], backend=backend)
        if weights is not None:
            self.soften(obs, weights)
        return self

    def soften(self, obs, weights) -> MotionSymbol:
        """One soft M-step of the emissions after Baum-Welch (the soft emission model).

        Each state's emissions become the soft elements of the frames it holds, weighted by the
        state posteriors γ_t(k) under the fitted λ: b_k(u) = Σ_t γ_t(k) w_t(u) / Σ_t γ_t(k), then the
        emission floor and renormalised.  The elements are ordered angles, so a state that saw an
        angle near its element's edge also emits the neighbour.  A new emission array replaces the
        old one (a λ shared with a cache is not changed).
        """
        soften_many([self], [obs], [weights])
        return self

    def initial_params(self, obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(π, A, B) that Baum-Welch starts from: start in S_1, a_ii = 1 − (N − 1)/(T − 1), and
        emissions from an even split of ``obs`` over the states (plus the floor)."""
        o = self._check_obs(obs)
        N = self.n_states
        return np.eye(N)[0], left_to_right_transmat(N, _initial_stay(N, len(o))), self._initial_emissions(o)

    def initial_hmm(self, obs, implementation: str = "scaling"):
        """The unfitted hmmlearn model the ``"hmmlearn"`` backend starts Baum-Welch from.

        :meth:`initial_params`, and only ``t`` and ``e`` trained, so the zeros survive.
        ``"scaling"`` (Rabiner's scaled forward-backward) gives the same λ as hmmlearn's default
        ``"log"`` to 1e-13 on A–G and is about 3× faster here.  Imports hmmlearn (and scikit-learn).
        """
        from hmmlearn.hmm import CategoricalHMM

        pi, A, B = self.initial_params(obs)
        hmm = CategoricalHMM(n_components=self.n_states, n_features=self.n_levels, n_iter=self.n_iter,
                             tol=self.tol, params="te", init_params="", random_state=self.random_state,
                             implementation=implementation)
        hmm.startprob_, hmm.transmat_, hmm.emissionprob_ = pi, A, B
        return hmm

    def _check_length(self, o) -> None:
        global _said_degenerate
        N = self.n_states
        if len(o) < N:
            raise ConfigError(f"a left-to-right HMM with N = {N} states needs at least {N} frames, got {len(o)}")
        free = (N - 1) + N * (self.n_levels - 1)
        if len(o) < free and not _said_degenerate:
            _said_degenerate = True
            _log.info("a left-to-right HMM with N=%d, N_q=%d has %d free parameters, more than the %d "
                      "frames it learns from; the emission floor (%.0e) keeps unseen elements finite. "
                      "(Said once.)", N, self.n_levels, free, len(o), self.emission_floor)

    def _set_fitted(self, o, transmat, emissionprob, *, converged, n_iter, history, floored=False) -> None:
        """Keep Baum-Welch's λ after :func:`apply_floors` (``floored``: already applied)."""
        self.startprob_ = np.eye(self.n_states)[0]
        if not floored:
            transmat, emissionprob = apply_floors(
                transmat, emissionprob, initial_stay=_initial_stay(self.n_states, len(o)),
                transition_floor=self.transition_floor, emission_floor=self.emission_floor)
        self.transmat_, self.emissionprob_ = transmat, emissionprob
        self.n_frames_ = len(o)
        self.converged_ = bool(converged)
        self.n_iter_ = int(n_iter)
        self.history_ = np.asarray(history, dtype=float)

    def _check_obs(self, obs) -> np.ndarray:
        o = np.asarray(obs)
        if o.ndim != 1:
            raise ConfigError(f"a motion element vector is 1-D (T,), got shape {o.shape}")
        return _check_obs_batch(o[None], np.array([self.n_levels]))[0]

    def _fitted(self):
        if not hasattr(self, "emissionprob_"):
            raise RuntimeError("this MotionSymbol is not fitted; call fit(obs) first")

    @staticmethod
    def prepare_logs(symbols) -> None:
        """:meth:`_log_params` of many fitted symbols, those of one shape with one logarithm per array
        kind (the same numbers as one by one)."""
        groups: dict = {}
        for s in symbols:
            s._fitted()
            groups.setdefault((np.shape(s.transmat_), np.shape(s.emissionprob_)), []).append(s)
        for members in groups.values():
            arrays = [(s.startprob_, s.transmat_, s.emissionprob_) for s in members]
            A = np.stack([np.asarray(a[1], dtype=float) for a in arrays])
            logs = (_safe_log(np.stack([np.asarray(a[0], dtype=float) for a in arrays])),
                    _safe_log(np.diagonal(A, axis1=1, axis2=2)), _safe_log(np.diagonal(A, 1, axis1=1, axis2=2)),
                    _safe_log(np.stack([np.asarray(a[2], dtype=float) for a in arrays])))
            for i, s in enumerate(members):
                s._logs = tuple(np.ascontiguousarray(x[i]) for x in logs)

    def _logs_current(self) -> bool:
        return self._logs is not None

    def _log_params(self):
        """(log π, log a_ii, log a_i,i+1, log B) for the Viterbi recursion, made once per fitted λ
        (made again when π, A or B is set; the arrays of a fitted λ are not changed in place)."""
        if self._logs is not None:
            return self._logs
        self._fitted()
        pi, A, E = (np.asarray(a, dtype=float) for a in (self.startprob_, self.transmat_, self.emissionprob_))
        self._logs = (_safe_log(pi), _safe_log(np.diagonal(A).copy()), _safe_log(np.diagonal(A, 1).copy()),
                      _safe_log(E))
        return self._logs

    # -- recognition -----------------------------------------------------------------------------
    def decode(self, obs, *, complete_pass: bool = False):
        """Viterbi (eq. 8): ``(log P, state path)``."""
        self._fitted()
        return viterbi(self._check_obs(obs), self.startprob_, self.transmat_, self.emissionprob_,
                       complete_pass=complete_pass)

    def score(self, obs, *, complete_pass: bool = False) -> float:
        """Viterbi log-likelihood log P(O | λ) (eq. 8)."""
        return self.decode(obs, complete_pass=complete_pass)[0]

    def expected_elements(self, states, element_angles) -> np.ndarray:
        """Eq. 10 along a state path."""
        self._fitted()
        return expected_elements(self.emissionprob_, states, element_angles)

    # -- persistence -----------------------------------------------------------------------------
    def get_params(self) -> dict:
        return {"n_states": self.n_states, "n_levels": self.n_levels, "emission_floor": self.emission_floor,
                "transition_floor": self.transition_floor, "n_iter": self.n_iter, "tol": self.tol,
                "random_state": self.random_state}

    def to_arrays(self) -> dict:
        self._fitted()
        return {"startprob": self.startprob_, "transmat": self.transmat_, "emissionprob": self.emissionprob_,
                "n_frames": np.array(self.n_frames_)}

    @classmethod
    def from_arrays(cls, params: dict, arrays: dict) -> MotionSymbol:
        s = cls(**params)
        s.startprob_ = np.asarray(arrays["startprob"], dtype=float)
        s.transmat_ = np.asarray(arrays["transmat"], dtype=float)
        s.emissionprob_ = np.asarray(arrays["emissionprob"], dtype=float)
        s.n_frames_ = int(arrays["n_frames"])
        s.converged_ = True
        if s.transmat_.shape != (s.n_states, s.n_states) or s.emissionprob_.shape != (s.n_states, s.n_levels):
            raise ConfigError("stored HMM arrays do not match n_states / n_levels")
        return s


def decode_many(symbols, obs, *, complete_pass: bool = False):
    """Viterbi (eq. 8) of ``obs[b]`` under ``symbols[b]`` for every b at once.

    Parameters
    ----------
    symbols : sequence of fitted MotionSymbol (same N)
    obs : array_like of int, shape (B, T)

    Returns
    -------
    log_prob : ndarray (B,)
    states : ndarray (B, T)
    """
    symbols = list(symbols)
    o = np.asarray(obs)
    if o.ndim != 2 or len(o) != len(symbols):
        raise ConfigError(f"decode_many needs one sequence per symbol: {len(symbols)} symbols, obs shape {o.shape}")
    if not symbols:
        return np.zeros(0), np.zeros((0, o.shape[1]), dtype=np.int64)
    o = _check_obs_batch(o, np.array([s.n_levels for s in symbols]))
    logs = [s._log_params() for s in symbols]  # each λ's logarithms, made once per fitted λ
    return _viterbi_logs(o, *(np.stack(part) for part in zip(*logs, strict=True)), complete_pass=complete_pass)


def _check_obs_batch(o, n_levels) -> np.ndarray:
    """:meth:`MotionSymbol._check_obs` of every row of ``o`` (B, T) at once, row b against ``n_levels[b]``."""
    if o.size == 0:
        raise ConfigError("empty motion element vector")
    if not np.issubdtype(o.dtype, np.integer):
        if not np.all(np.isfinite(o)) or np.any(o != np.round(o)):
            raise ConfigError("motion elements must be integer symbols")
    o = o.astype(np.int64)
    lo, hi = o.min(axis=1), o.max(axis=1)
    bad = np.flatnonzero((lo < 0) | (hi >= n_levels))
    if bad.size:
        b = bad[0]
        raise ConfigError(f"motion elements must be in 0 … {n_levels[b] - 1}, got {lo[b]} … {hi[b]}")
    return o


def posteriors(symbols, obs) -> list:
    """γ_t(k) = P(q_t = S_k | O, λ) of each sequence under its fitted symbol (Rabiner's scaled
    forward-backward, batched over the symbols that share N and T).

    Left-to-right symbols (every one :meth:`MotionSymbol.fit` makes) take the two diagonals of A
    (a state moves only to itself or the next one, Fig. 1), laid out state-major ``(T, N, G)`` so
    that each frame of the recursion is a few contiguous numpy calls for the whole group; any
    other A takes the full matrix product."""
    out = [None] * len(symbols)
    groups: dict = {}
    for b, (sym, o) in enumerate(zip(symbols, obs, strict=True)):
        groups.setdefault((sym.n_states, len(o)), []).append(b)
    for (N, _), members in groups.items():
        # a lone sequence goes with a copy of itself: numpy sums a lone column of (N, 1) in another
        # order than the columns of (N, G), and a λ must not depend on what else was in the batch
        members = members * 2 if len(members) == 1 else members
        O = np.stack([np.asarray(obs[b], dtype=np.int64) for b in members])  # (G, T)
        A = np.stack([symbols[b].transmat_ for b in members])  # (G, N, N)
        pi = np.stack([symbols[b].startprob_ for b in members])  # (G, N)
        E = np.stack([symbols[b].emissionprob_ for b in members])  # (G, N, Q)
        Bt = np.ascontiguousarray(np.take_along_axis(E, O[:, None, :], axis=2).transpose(2, 1, 0))  # (T, N, G)
        band = np.eye(N, dtype=bool) | np.eye(N, k=1, dtype=bool)
        if np.any(A[:, ~band] != 0):
            gamma = _posteriors_dense(pi, A, Bt)
        else:
            gamma = _posteriors_left_to_right(pi, np.diagonal(A, axis1=1, axis2=2).T.copy(),
                                              np.diagonal(A, 1, axis1=1, axis2=2).T.copy(), Bt)
        for k, b in enumerate(members):
            out[b] = np.ascontiguousarray(gamma[:, :, k])
    return out


def _posteriors_left_to_right(pi, stay, nxt, Bt):
    """γ (T, N, G) from π (G, N), a_ii (N, G), a_i,i+1 (N − 1, G) and b_n(o_t) laid out (T, N, G)."""
    T, N, G = Bt.shape
    CS = Bt * stay  # a_nn b_n(o_t)
    CN = Bt[:, 1:] * nxt  # a_n−1,n b_n(o_t)
    alpha = np.empty((T, N, G))
    c = np.empty((T, G))
    np.multiply(pi.T, Bt[0], out=alpha[0])
    tmp = np.empty((N - 1, G))
    for t in range(T):
        a = alpha[t]
        if t:
            np.multiply(alpha[t - 1], CS[t], out=a)
            np.multiply(alpha[t - 1, :-1], CN[t], out=tmp)
            a[1:] += tmp
        a.sum(axis=0, out=c[t])
        a /= c[t]
    beta = np.empty((T, N, G))
    beta[T - 1] = 1.0
    u = np.empty((N, G))
    for t in range(T - 2, -1, -1):
        np.multiply(Bt[t + 1], beta[t + 1], out=u)
        np.multiply(stay, u, out=beta[t])
        np.multiply(nxt, u[1:], out=tmp)
        beta[t, :-1] += tmp
        beta[t] /= c[t + 1]
    gamma = alpha * beta
    gamma /= gamma.sum(axis=1, keepdims=True)
    return gamma


def _posteriors_dense(pi, A, Bt):
    """γ (T, N, G) for any transition matrices A (G, N, N)."""
    T, N, G = Bt.shape
    alpha = np.empty((T, N, G))
    c = np.empty((T, G))
    a = pi.T * Bt[0]
    for t in range(T):
        if t:
            a = np.einsum("ig,gij->jg", alpha[t - 1], A) * Bt[t]
        c[t] = a.sum(axis=0)
        alpha[t] = a / c[t]
    beta = np.ones((T, N, G))
    for t in range(T - 2, -1, -1):
        beta[t] = np.einsum("gij,jg->ig", A, Bt[t + 1] * beta[t + 1]) / c[t + 1]
    gamma = alpha * beta
    gamma /= gamma.sum(axis=1, keepdims=True)
    return gamma


def soften_many(symbols, obs, weights) -> list:
    """:meth:`MotionSymbol.soften` of many fitted symbols at once (the posteriors batched)."""
    symbols = list(symbols)
    seqs = [s._check_obs(o) for s, o in zip(symbols, obs, strict=True)]
    for s in symbols:
        s._fitted()
    ws = []
    for s, o, w in zip(symbols, seqs, weights, strict=True):
        w = np.asarray(w, dtype=float)
        if w.shape != (len(o), s.n_levels) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ConfigError(f"weights must be finite, >= 0 and of shape ({len(o)}, {s.n_levels}), "
                             f"got shape {w.shape}")
        ws.append(w)
    gammas = posteriors(symbols, seqs)
    groups: dict = {}
    for b, (s, o) in enumerate(zip(symbols, seqs, strict=True)):
        groups.setdefault((s.n_states, s.n_levels, len(o)), []).append(b)
    for members in groups.values():  # b_k(u) = Σ_t γ_t(k) w_t(u) / Σ_t γ_t(k), the group at once
        gamma = np.stack([gammas[b] for b in members])  # (G, T, N)
        occ = gamma.sum(axis=1)  # (G, N)
        held = occ > 1e-12
        soft = np.matmul(gamma.transpose(0, 2, 1), np.stack([ws[b] for b in members]))  # (G, N, N_q)
        B = np.stack([symbols[b].emissionprob_ for b in members]).astype(float)
        B[held] = soft[held] / occ[held][:, None]
        floor = np.array([symbols[b].emission_floor for b in members])[:, None, None]
        B = np.maximum(B, floor)
        B /= B.sum(axis=2, keepdims=True)
        for i, b in enumerate(members):
            symbols[b].emissionprob_ = B[i]
    return symbols


def _initial_params_many(symbols, seqs):
    """:meth:`MotionSymbol.initial_params` of symbols that share N and N_q, stacked: (π, A, B), the
    sequences of one length at once (the same numbers, one bincount per length)."""
    N, Q = symbols[0].n_states, symbols[0].n_levels
    G = len(symbols)
    pi = np.broadcast_to(np.eye(N)[0], (G, N))
    A = np.empty((G, N, N))
    B = np.empty((G, N, Q))
    by_length: dict = {}
    for k, o in enumerate(seqs):
        by_length.setdefault(len(o), []).append(k)
    for T, ks in by_length.items():
        A[ks] = left_to_right_transmat(N, _initial_stay(N, T))
        bounds = np.linspace(0, T, N + 1).round().astype(int)
        state = np.searchsorted(bounds[1:], np.arange(T), side="right")  # bounds[k] <= t < bounds[k+1]
        O = np.stack([seqs[k] for k in ks])
        cells = (np.arange(len(ks))[:, None] * N + state[None, :]) * Q + O
        counts = np.bincount(cells.ravel(), minlength=len(ks) * N * Q).reshape(len(ks), N, Q)
        floors = np.array([symbols[k].emission_floor for k in ks])[:, None, None]
        Bk = floors + counts
        B[ks] = Bk / Bk.sum(axis=2, keepdims=True)
    return pi, A, B


def fit_symbols(symbols, obs, *, backend: str | None = None) -> list:
    """Baum-Welch for many motion symbols at once: ``symbols[b].fit(obs[b])`` for every b.

    With the ``"batched"`` backend the symbols that share N, N_q, ``n_iter`` and ``tol`` are fitted
    in one call of :func:`imitlab.baum_welch.fit_left_to_right`; ``"hmmlearn"`` fits them one by one.
    Either way each symbol then gets :func:`apply_floors`.

    Parameters
    ----------
    symbols : sequence of MotionSymbol
        Unfitted (or to be refitted), fitted in place.
    obs : sequence of array_like of int
        One motion element vector per symbol.
    backend : {"batched", "hmmlearn"}, optional
        Default :data:`FIT_BACKEND`.

    Returns
    -------
    list of MotionSymbol
        ``symbols``, fitted.
    """
    symbols = list(symbols)
    backend = FIT_BACKEND if backend is None else backend
    if backend not in FIT_BACKENDS:
        raise ConfigError(f"backend must be one of {FIT_BACKENDS}, got {backend!r}")
    if len(obs) != len(symbols):
        raise ConfigError(f"fit_symbols needs one sequence per symbol: {len(symbols)} symbols, {len(obs)} sequences")
    seqs = [s._check_obs(o) for s, o in zip(symbols, obs, strict=True)]
    for s, o in zip(symbols, seqs, strict=True):
        s._check_length(o)
    if backend == "hmmlearn":
        for s, o in zip(symbols, seqs, strict=True):
            hmm = s.initial_hmm(o)
            expected = _ExpectedZeroRows()
            _HMMLEARN_LOG.addFilter(expected)
            try:
                hmm.fit(o.reshape(-1, 1))
            finally:
                _HMMLEARN_LOG.removeFilter(expected)
            s._set_fitted(o, hmm.transmat_, hmm.emissionprob_, converged=hmm.monitor_.converged,
                          n_iter=hmm.monitor_.iter, history=list(hmm.monitor_.history))
        return symbols
    groups: dict = {}
    for b, s in enumerate(symbols):
        groups.setdefault((s.n_states, s.n_levels, s.n_iter, s.tol), []).append(b)
    for (_, _, n_iter, tol), members in groups.items():
        res = fit_left_to_right([seqs[b] for b in members], *_initial_params_many([symbols[b] for b in members],
                                                                                   [seqs[b] for b in members]),
                                n_iter=n_iter, tol=tol)
        # imitlab's floors for the whole group at once (the same floors: the group shares a symbol's
        # parameters only if they are equal, so split by them)
        floors: dict = {}
        for k, b in enumerate(members):
            floors.setdefault((symbols[b].transition_floor, symbols[b].emission_floor), []).append(k)
        for (tf, ef), ks in floors.items():
            A, B = apply_floors(res.transmat[ks], res.emissionprob[ks], transition_floor=tf, emission_floor=ef,
                                initial_stay=[_initial_stay(symbols[members[k]].n_states, len(seqs[members[k]]))
                                              for k in ks])
            for i, k in enumerate(ks):
                b = members[k]
                symbols[b]._set_fitted(seqs[b], A[i], B[i], converged=res.converged[k], n_iter=res.n_iter[k],
                                       history=res.history[k], floored=True)
    return symbols
