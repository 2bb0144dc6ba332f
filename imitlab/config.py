"""One configuration of the imitation system: every parameter, its default, its check and its meaning.

:class:`ImitatorConfig` is the one place where a parameter of :class:`imitlab.imitator.Imitator` is
written.  The Imitator, the order search (:mod:`imitlab.experiments`), the notebook panels, the
knowledge manifest (:mod:`imitlab.knowledge`) and the command line (:mod:`imitlab.cli`) all read it:

* ``ImitatorConfig(**kw)`` validates every value and raises ``ValueError`` naming the parameter;
* :meth:`ImitatorConfig.to_dict` / :meth:`ImitatorConfig.from_dict` serialise it (JSON-safe), for the
  CLI's ``params`` and the knowledge manifest;
* :meth:`ImitatorConfig.knowledge_params` is the part that knowledge depends on (a knowledge base made
  with other values of these cannot be reused);
* :data:`CLI_OPTIONS` maps the command line's option names onto fields.

Every reading that the paper leaves open is a field here; ``docs/readings.md`` lists them together.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields

from .errors import ConfigError
from .joints import JOINT_NAMES
from .paper import FIG7_MAX_MODIFIED_DEG, N_LEVELS, N_STATES, PAPER_DEFAULTS, THRESHOLD

__all__ = ["ImitatorConfig", "CLI_OPTIONS", "PAPER_DEFAULTS", "OBS_RATE_HZ", "REFERENCE_FRAMES",
           "EMISSION_FLOOR", "EMISSION_BLUR_DEG", "EMISSION_SWEEP", "TRANSITION_FLOOR", "N_KERNELS",
           "KNOWLEDGE_FIELDS", "LEGACY_READINGS", "PAPER_READINGS", "PAPER_PRESET", "SHAPE_TOLERANCE",
           "HUMAN_EMISSION_FLOOR", "HUMAN_READINGS", "check_values"]

#: Default observation rate of the HMMs, frames per second (docs/results.md: why 10 Hz).
OBS_RATE_HZ = 10.0
#: Frames the length-normalised threshold refers to (5.6 s at 10 Hz).
REFERENCE_FRAMES = 56
#: Default emission floor: the least probability a state gives a motion element after training.  Only a
#: numerical guard: an element a state never emitted costs log(1e-10) ≈ −23 per frame, so it is
#: unfamiliar (docs/readings.md; the former 1e-3 made such frames cost only −6.9).
EMISSION_FLOOR = 1e-10
#: Default emission blur: the standard deviation, in degrees, of how far two performances of one
#: motion differ at the same phase (imitlab.elements.element_weights; docs/readings.md measures it).
EMISSION_BLUR_DEG = 0.5
#: Default relative emission blur: a further blur of this share of each angle's distance from the
#: joint's mean (a performance larger or smaller by a tenth moves an angle that far; docs/readings.md).
EMISSION_BLUR_REL = 0.1
#: Default emission sweep: the share of the angles a frame sweeps through (pos ± |v| Δt / 2) that a
#: state's emissions cover (imitlab.elements.element_weights; docs/readings.md measures it).
EMISSION_SWEEP = 0.5
#: The emission floor of imitlab before it read the paper's model faithfully (``legacy`` readings).
LEGACY_EMISSION_FLOOR = 1e-3
#: Default shape tolerance of recognition: a reuse must explain at least 80 % of the motion (the aligned
#: copy's mean absolute residual at most a fifth of A's mean absolute deviation; docs/readings.md).
SHAPE_TOLERANCE = 0.2
#: Default transition floor: the least probability of staying in a state and of moving on.
TRANSITION_FLOOR = 0.1
#: Default number of DMP kernels per joint.
N_KERNELS = 300
#: Upper bounds of the sizes (far beyond any useful value; they refuse a typo before it fills memory).
MAX_STATES = 1000
MAX_LEVELS = 1000
MAX_KERNELS = 10000
MAX_OBS_RATE_HZ = 1000.0


def _doc(text, *, cli=None, choices=None, knowledge=False):
    return {"doc": text, "cli": cli, "choices": choices, "knowledge": knowledge}


@dataclass(frozen=True)
class ImitatorConfig:
    """Every parameter of the imitation system (Fig. 2), validated.

    Parameters
    ----------
    n_states : int
        N, states of each left-to-right HMM (paper: 20).
    n_levels : int
        N_q, motion elements per joint (eq. 1; paper: 10).
    threshold : float
        Th_familiar (eq. 8 and §III-A; paper: −100).
    obs_rate_hz : float
        Observation rate of the HMMs, frames per second (10).  log P grows with the number of frames,
        so Th only means something together with this rate.
    n_kernels : int
        DMP kernels ψ_i per joint (eq. 5).
    emission_floor : float
        Least HMM emission probability after Baum-Welch, in (0, 1/N_q); rows are renormalised.
    transition_floor : float
        Least probability of staying in a state and of moving on, in [0, 0.5] (keeps the model
        elastic in time).
    emission_blur_deg : float
        One emission model for every instructor: after Baum-Welch each state emits the elements of
        the angles its frames stand for, blurred by a Gaussian of this many degrees
        (:func:`imitlab.elements.element_weights`); an element beyond the blur still costs the floor.
    emission_sweep : bool
        Those angles include all the joint sweeps through within the frame (pos ± |v| Δt / 2): a
        performance sampled at another phase of the frame reads one of them.  Off, with a blur of 0,
        the emissions are the plain HMM's.
    complete_pass : bool
        The Viterbi path must end in the last state S_N: a left-to-right HMM (Fig. 1) is traversed
        from S_1 to S_N (default True; False lets a path stop in any state, the former default).
    normalized_threshold : bool
        Compare log P · (reference_frames / T) with Th, so Th means the same for any length.
    reference_frames : int
        The length the normalised threshold refers to (56 = 5.6 s at 10 Hz).
    offset : {"additive", "literal"}
        Reading of eq. 13: Y_m^recog plus E_A − D_recog ("additive"), or E_A − D_recog alone.
    offset_window : float
        E_A − D_recog is averaged over this many HMM states' length (0: used raw).
    phase_align : bool
        Beyond the paper: the observation fixes A's phase only to within half an observation frame,
        so the modified primitive's phase is shifted within ± :data:`imitlab.imitator.PHASE_ALIGN_FRAMES`
        of a frame (a quarter; 11 steps) to where Pos_recog^imit is closest to Pos_A (the primitive's
        ``t0``).
    offset_median : bool
        Before the average, a running median over the same window: a difference of E_A and
        D_recog shorter than half the window — one Viterbi path changing state a frame before the
        other — is dropped, a lasting one is kept.
    offset_mode : {"output", "attractor"}
        A per-frame Y_m shifts the output directly, or is fed through eq. 4's attractor.
    reference : {"expected", "nearest", "recorded"}
        How D_recog is read.  ``"expected"``: Pos_recog^imit as modified by τ, r0 and the mean (eq. 11's
        trajectory), observed where A was, quantised (eq. 7) and decoded by λ_recog, its expected
        elements (eq. 10) — recog read exactly as A is read, so E_A − D_recog carries only what τ and
        r0 do not.  ``"nearest"``: eq. 11 as printed, the nearest elements of that trajectory.
        ``"recorded"``: the element vector λ_recog was trained on, stretched to T_A frames (the
        reading before D_recog was read from the modified trajectory).
    amplitude : {"observed", "keep", "spread"}
        ``"observed"`` (beyond eq. 12, which keeps r0): r0 scaled by A's spread against recog's (std of
        Pos_A / std of Pos_recog^imit at the observation rate, within [1/4, 4]) and the constant part
        of Y_m moved to A's mean — the paper names r0 the amplitude and Y_m the offset (§II-D).
        ``"keep"``: eq. 12 as printed.  ``"spread"``: r0 from std E_A / std D_recog (quantised).
    tau_from : {"seconds", "frames"}
        Eq. 14's T_A / T_recog from the two motions' durations in seconds (default), or from their
        frame counts at the observation rate (rounded: 56/45 = 1.244 for a true 1.249).
    cyclic_start : bool
        Beyond the paper: a rhythmic motion has no privileged start, so O_A is also scored as if it
        started where λ's cycle does (found by circular cross-correlation), and the better score is
        kept (:mod:`imitlab.recognising`).
    free_amplitude : bool
        Beyond the paper: O_A is also scored as observed at λ's own amplitude and mean (A's angles moved
        to λ's mean and scaled to its spread within [1/4, 4], as the modifying part may change r0 and Y_m),
        together with the start of ``cyclic_start``; the better score is kept.
    shape_tolerance : float
        Beyond the paper, the shape check of recognition: a joint is familiar only if the best affine
        copy of recog along λ_recog's alignment leaves at most this share of A's motion unexplained
        (mean absolute residual over A's mean absolute deviation, :func:`imitlab.alignment.aligned_residual`).
        0: off (the paper's Th alone).
    phase : {"alignment", "tempo"}
        How the modified primitive's phase runs: along λ_recog's alignment refined on the angles
        (``"alignment"``, beyond the paper: a late start, a pause or an uneven tempo are followed), or
        with the constant tempo of eq. 14 (``"tempo"``, the paper).
    verify : bool
        Verified reuse (beyond the paper): a modified joint whose imitative trajectory is more than
        ``tolerance_deg`` from the observation (eq. 16) is learned instead.
    tolerance_deg : float
        The per-joint tolerance of ``verify``, degrees (4, Fig. 7's bound).
    limits : tuple of (joint, lo, hi), optional
        θ_min, θ_max of eq. 1 per joint; None uses the model's joint ranges.
    random_state : int
        Seed of every HMM fit, in [0, 2**32 − 1].

    Every value is checked here, and only here: :class:`imitlab.symbols.MotionSymbol` validates its
    arguments through this class, so a value is refused with the same message wherever it is given
    (``Imitator(...)``, ``MotionSymbol(...)``, a knowledge manifest or a command-line option).  The
    upper bounds keep a value from exhausting the machine before anything is computed.
    """

    n_states: int = field(default=N_STATES, metadata=_doc("N, HMM states", cli="states", knowledge=True))
    n_levels: int = field(default=N_LEVELS, metadata=_doc("N_q, motion elements", cli="levels", knowledge=True))
    threshold: float = field(default=THRESHOLD, metadata=_doc("Th_familiar", cli="threshold"))
    obs_rate_hz: float = field(default=OBS_RATE_HZ, metadata=_doc("HMM observation rate, Hz", knowledge=True))
    n_kernels: int = field(default=N_KERNELS, metadata=_doc("DMP kernels per joint", knowledge=True))
    emission_floor: float = field(default=EMISSION_FLOOR, metadata=_doc("least emission probability",
                                                                         knowledge=True))
    transition_floor: float = field(default=TRANSITION_FLOOR, metadata=_doc("least transition probability",
                                                                             knowledge=True))
    emission_blur_deg: float = field(default=EMISSION_BLUR_DEG, metadata=_doc("emission blur, deg", knowledge=True))
    emission_blur_rel: float = field(default=EMISSION_BLUR_REL, metadata=_doc("emission blur per degree from the mean",
                                                                               knowledge=True))
    emission_sweep: float = field(default=EMISSION_SWEEP, metadata=_doc("share of a frame's sweep the emissions cover",
                                                              knowledge=True))
    complete_pass: bool = field(default=True, metadata=_doc("Viterbi path ends in S_N"))
    normalized_threshold: bool = field(default=True, metadata=_doc("length-normalised Th"))
    reference_frames: int = field(default=REFERENCE_FRAMES, metadata=_doc("frames the normalised Th refers to"))
    offset: str = field(default="additive", metadata=_doc("reading of eq. 13", choices=("additive", "literal")))
    offset_window: float = field(default=2.5, metadata=_doc("offset average, in states"))
    phase_align: bool = field(default=True, metadata=_doc("align recog's phase with A's within a quarter frame"))
    offset_median: bool = field(default=True, metadata=_doc("running median of E_A − D_recog before the average"))
    offset_mode: str = field(default="output", metadata=_doc("how a per-frame Y_m acts",
                                                             choices=("output", "attractor")))
    reference: str = field(default="expected", metadata=_doc("how D_recog is read",
                                                             choices=("expected", "nearest", "recorded")))
    amplitude: str = field(default="observed", metadata=_doc("r0 of eq. 12", choices=("observed", "keep", "spread")))
    tau_from: str = field(default="seconds", metadata=_doc("T_A / T_recog of eq. 14", choices=("seconds", "frames")))
    cyclic_start: bool = field(default=True, metadata=_doc("score O_A from where λ's cycle starts as well"))
    free_amplitude: bool = field(default=False, metadata=_doc("score O_A at λ's amplitude and mean as well"))
    shape_tolerance: float = field(default=SHAPE_TOLERANCE, metadata=_doc(
        "shape check: largest share of A's motion the aligned copy of recog may leave unexplained (0: off)"))
    phase: str = field(default="alignment", metadata=_doc("phase of the modified primitive",
                                                          choices=("alignment", "tempo")))
    verify: bool = field(default=True, metadata=_doc("verified reuse: learn a modified joint beyond the tolerance",
                                                     cli="verify"))
    tolerance_deg: float = field(default=FIG7_MAX_MODIFIED_DEG,
                                 metadata=_doc("per-joint tolerance of --verify, deg", cli="tolerance"))
    limits: tuple | None = field(default=None, metadata=_doc("θ_min, θ_max per joint (None: the model's)",
                                                             knowledge=True))
    random_state: int = field(default=0, metadata=_doc("seed of every HMM fit"))

    def __post_init__(self):
        for name, value in check_values(**{f.name: getattr(self, f.name) for f in fields(self)}).items():
            object.__setattr__(self, name, value)
        if self.offset_mode == "attractor" and (self.phase == "alignment" or self.cyclic_start):
            raise ConfigError("offset_mode='attractor' feeds Y_m through eq. 4 at the constant tempo: it needs "
                              "phase='tempo' and cyclic_start=False (a phase map or another start reads the "
                              "limit cycle at shifted times, which only offset_mode='output' does)")

    # -- construction and serialisation -----------------------------------------------------------
    def replace(self, **changes) -> ImitatorConfig:
        """A copy with some fields changed (validated again)."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-safe dict of every field (``limits`` as {joint: [lo, hi]} or None)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["limits"] = None if self.limits is None else {j: [lo, hi] for j, lo, hi in self.limits}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ImitatorConfig:
        """Inverse of :meth:`to_dict`; an unknown key is a ValueError naming it."""
        if not isinstance(d, dict):
            raise ConfigError(f"a configuration must be a dict, got {type(d).__name__}")
        _check_names(d)
        return cls(**d)

    @classmethod
    def make(cls, config: ImitatorConfig | dict | None = None, **overrides) -> ImitatorConfig:
        """A config from another config, a dict, or keywords (keywords win)."""
        if config is None:
            base = cls()
        elif isinstance(config, ImitatorConfig):
            base = config
        else:
            base = cls.from_dict(config)
        return base.replace(**overrides) if overrides else base

    def knowledge_params(self, resolved_limits: dict) -> dict:
        """The fields that learned knowledge depends on, with the limits actually used."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.metadata["knowledge"]}
        d["limits"] = {k: [float(lo), float(hi)] for k, (lo, hi) in sorted(resolved_limits.items())}
        return d

    @property
    def limits_dict(self) -> dict | None:
        """``limits`` as ``{joint: (lo, hi)}`` (None: the model's)."""
        return None if self.limits is None else {j: (lo, hi) for j, lo, hi in self.limits}

    @classmethod
    def paper(cls, **overrides) -> ImitatorConfig:
        """The paper's method as printed: N = 20, N_q = 10, Th = −100, the plain left-to-right HMM
        (Baum-Welch's emissions, no sweep or blur), eq. 11's nearest elements for D_recog, eq. 12's r0
        kept, eq. 13's E_A − D_recog raw, eq. 14's τ from frame counts, the constant tempo, no start
        search, no shape check, no verification — plus :data:`PAPER_READINGS`, imitlab's readings of
        what the paper leaves open (docs/readings.md)."""
        return cls(**{**PAPER_PRESET, **overrides})

    @classmethod
    def describe(cls) -> dict:
        """Field → one-line meaning (for help texts and docs)."""
        return {f.name: f.metadata["doc"] for f in fields(cls)}


#: What the paper leaves open, as the paper preset reads it: the Viterbi path ends in S_N (Fig. 1's
#: left-to-right traversal), emissions floored at 1e-10 and transitions at 0.1 (numerical guards that
#: keep the model elastic), HMMs at 10 Hz (Th = −100 needs a rate), eq. 13 added to y_m (replacing it
#: moves every joint to 0°), Y_m acting on the output.
PAPER_READINGS = {"complete_pass": True, "emission_floor": EMISSION_FLOOR, "transition_floor": TRANSITION_FLOOR,
                  "obs_rate_hz": OBS_RATE_HZ, "offset": "additive", "offset_mode": "output"}
#: The equations as printed (with :data:`PAPER_READINGS`): ``ImitatorConfig.paper()``.
PAPER_PRESET = {**PAPER_READINGS, "normalized_threshold": False, "emission_blur_deg": 0.0, "emission_sweep": 0.0,
                "emission_blur_rel": 0.0,
                "reference": "nearest", "amplitude": "keep", "offset_window": 0.0, "offset_median": False,
                "phase_align": False, "tau_from": "frames", "cyclic_start": False, "free_amplitude": False,
                "shape_tolerance": 0.0,
                "phase": "tempo", "verify": False}

#: imitlab's readings before the paper's model was read faithfully (path may end in any state, emission
#: floor 1e-3), for comparison:
#: ``ImitatorConfig(**LEGACY_READINGS)``.
LEGACY_READINGS = {"complete_pass": False, "emission_floor": LEGACY_EMISSION_FLOOR}

#: The human instructor's former emission floor (one emission model for every instructor
#: since): kept only as an option that nothing uses by default, ``ImitatorConfig(**HUMAN_READINGS)``.
HUMAN_EMISSION_FLOOR = 1e-4
#: The former human-instructor readings, an option (docs/results.md compares them).
HUMAN_READINGS = {"emission_floor": HUMAN_EMISSION_FLOOR}

#: Command-line option name → field (``--states`` is N, …); the CLI and the sweeps read this.
CLI_OPTIONS = {f.metadata["cli"]: f.name for f in fields(ImitatorConfig) if f.metadata["cli"]}
#: The fields learned knowledge depends on.
KNOWLEDGE_FIELDS = tuple(f.name for f in fields(ImitatorConfig) if f.metadata["knowledge"])
#: The configuration's fields by name (what :func:`check_values` checks against).
_FIELDS = {f.name: f for f in fields(ImitatorConfig)}


def _integer(least, most):
    def rule(v, _):
        if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v != int(v)
                or not least <= v <= most):
            return None, f"an integer from {least} to {most}"
        return int(v), None
    return rule


def _number(ok, want):
    def rule(v, n_levels):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v, n_levels):
            return None, want(n_levels) if callable(want) else want
        return float(v), None
    return rule


def _flag(v, _):
    if not isinstance(v, (bool, int)) or v not in (0, 1):
        return None, "True or False"
    return bool(v), None


def _seed(v, _):
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 2**32 - 1:
        return None, "an integer from 0 to 2**32 - 1"
    return v, None


#: Each field's rule: value, N_q → (the value as stored, or None and what it must be).  The one place a
#: parameter's check is written: :class:`ImitatorConfig` runs every rule once, when it is made, and a
#: function that takes one of these values from a user (``MotionSymbol(n_states=...)``,
#: ``element_angles(n_levels=...)``) runs that field's rule through :func:`check_values`.
_RULES = {
    "n_states": _integer(1, MAX_STATES),
    "n_levels": _integer(2, MAX_LEVELS),
    "threshold": _number(lambda v, q: True, "a finite number"),
    "obs_rate_hz": _number(lambda v, q: 0 < v <= MAX_OBS_RATE_HZ, f"a positive number up to {MAX_OBS_RATE_HZ:g}"),
    "n_kernels": _integer(1, MAX_KERNELS),
    "emission_floor": _number(lambda v, q: 0 < v < 1 / q, lambda q: f"in (0, 1/N_q = {1 / q:g})"),
    "transition_floor": _number(lambda v, q: 0 <= v <= 0.5, "in [0, 0.5]"),
    "emission_blur_deg": _number(lambda v, q: 0 <= v <= 90, "a number of degrees in [0, 90]"),
    "emission_blur_rel": _number(lambda v, q: 0 <= v <= 1, "a fraction in [0, 1]"),
    "emission_sweep": _number(lambda v, q: 0 <= v <= 1, "a fraction of a frame in [0, 1]"),
    "reference_frames": _integer(1, 10**6),
    "offset_window": _number(lambda v, q: v >= 0, "a number >= 0 (states)"),
    "tolerance_deg": _number(lambda v, q: v > 0, "a positive number of degrees"),
    "shape_tolerance": _number(lambda v, q: 0 <= v <= 10, "a share in [0, 10] (0: off)"),
    **{name: _flag for name in ("complete_pass", "normalized_threshold", "verify", "offset_median", "phase_align",
                                "cyclic_start", "free_amplitude")},
    "random_state": _seed,
}


def check_values(**values) -> dict:
    """The named fields' values checked by their rules (:data:`_RULES`, a field's ``choices``, the
    limits) and normalised (``int``, ``float``, ``bool``); a refused one raises :class:`ConfigError`
    naming the field, what it means and what it must be.  ``emission_floor`` is checked against the
    ``n_levels`` given with it (default N_q)."""
    spec = _FIELDS
    _check_names(values)
    out = {}
    for name, v in sorted(values.items(), key=lambda kv: kv[0] != "n_levels"):  # N_q first: the floor's bound
        f = spec[name]
        if name in _RULES:
            v, want = _RULES[name](v, out.get("n_levels", N_LEVELS))
        elif f.metadata.get("choices"):
            want = None if v in f.metadata["choices"] else " or ".join(repr(c) for c in f.metadata["choices"])
        elif name == "limits":
            v, want = _limits(v), None
        else:
            want = None
        if want is not None:
            raise ConfigError(f"{name} ({f.metadata['doc']}) must be {want}, got {values[name]!r}")
        out[name] = v
    return {name: out[name] for name in values}


def _check_names(d):
    names = _FIELDS.keys()
    unknown = sorted(set(d) - names)
    if unknown:
        raise ConfigError(f"unknown imitation parameter {unknown[0]!r}; the parameters are {sorted(names)}")


def _limits(limits):
    if limits is None:
        return None
    want = "limits (θ_min, θ_max per joint) must be {joint: (lo, hi)} or ((joint, lo, hi), ...)"
    try:
        items = limits.items() if isinstance(limits, dict) else [(j, (lo, hi)) for j, lo, hi in limits]
        items = [(j, float(lo), float(hi)) for j, (lo, hi) in items]
    except (TypeError, ValueError):
        raise ConfigError(f"{want}, got {limits!r}") from None
    out = []
    for j, lo, hi in sorted(items, key=lambda x: str(x[0])):
        if j not in JOINT_NAMES:
            raise ConfigError(f"limits name {j!r}, which is not a joint; the joints are {list(JOINT_NAMES)}")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"limits of {j!r} must be finite with lo < hi, got ({lo}, {hi})")
        out.append((str(j), lo, hi))
    return tuple(out)
