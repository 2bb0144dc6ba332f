"""The configuration is the one validator: every field, hostile values, the same message everywhere."""

import math
from dataclasses import fields

import numpy as np
import pytest

from imitlab.cli import main
from imitlab.config import CLI_OPTIONS, ImitatorConfig
from imitlab.gymnastics import load_gymnastics
from imitlab.imitator import Imitator
from imitlab.symbols import MotionSymbol

#: field → (values the config must refuse, boundary values it accepts; with those, A must be imitated).
CASES = {
    "n_states": ([0, -1, 1.5, True, "20", math.nan, 1001], [1, 2]),
    "n_levels": ([1, 0, 2.5, None, 1001], [2]),
    "threshold": ([math.nan, math.inf, -math.inf, "x", None], [-1e300, 0.0]),
    "obs_rate_hz": ([0, -1.0, math.inf, math.nan, 1001.0, False], [4.0]),
    "n_kernels": ([0, 10001, 2.5], [1, 2000]),
    "emission_floor": ([0, 0.0, -1e-3, 0.1, 1.0, math.nan, "1e-4"], [1e-300, 0.0999]),
    "transition_floor": ([-0.1, 0.51, math.inf, None], [0.0, 0.5]),
    "emission_blur_deg": ([-0.1, 91.0, math.nan, "0.5"], [0.0, 90.0]),
    "emission_blur_rel": ([-0.1, 1.5, math.inf], [0.0, 1.0]),
    "emission_sweep": ([-0.1, 1.01, math.nan, None], [0.0, 1.0]),
    "complete_pass": ([2, "yes", None, 0.5], [False]),
    "normalized_threshold": ([2, "no", None], [True]),
    "reference_frames": ([0, -5, 10**7, 1.5], [1]),
    "offset": (["x", None, 3], ["literal"]),
    "offset_window": ([-1.0, math.nan, math.inf], [0.0, 1e6]),
    "offset_median": ([2, "yes", None], [False]),
    "phase_align": ([2, "no", None], [False]),
    "offset_mode": (["x", "", "attractor"], []),  # attractor needs phase="tempo", cyclic_start=False (below)
    "reference": (["x"], ["nearest", "recorded"]),
    "amplitude": (["x"], ["spread", "keep"]),
    "tau_from": (["x", "minutes", None], ["frames"]),
    "verify": ([2, "True"], [False]),
    "cyclic_start": ([2, "yes", None], [False]),
    "free_amplitude": ([2, "no", None], [True]),
    "shape_tolerance": ([-0.1, math.nan, math.inf, "x", 11], [0.0, 0.5]),
    "phase": (["x", None, ""], ["tempo"]),
    "tolerance_deg": ([0, -1.0, math.nan], [1e-9, 1e9]),
    "limits": ([5, "neck", {"foo": (0, 1)}, {"neck_yaw": (1, 0)}, {"neck_yaw": (0, math.inf)},
                {"neck_yaw": (None, 1)}], [{"neck_yaw": (-10.0, 10.0)}]),
    "random_state": ([-1, 2**32, 1.5, True, None], [0, 2**32 - 1]),
}


def test_every_field_has_cases():
    """A field added to the config must be added here too (so nothing escapes the test below)."""
    assert set(CASES) == {f.name for f in fields(ImitatorConfig)}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_field_is_refused_by_the_config_or_imitates_A(name):
    """Every value either is refused by the config, with the one message the Imitator and the CLI
    show too, or the Imitator imitates A with it."""
    A = load_gymnastics()["A"]
    refused, accepted = CASES[name]
    for v in refused:
        with pytest.raises(ValueError) as cfg_err:
            ImitatorConfig(**{name: v})
        msg = str(cfg_err.value)
        assert name in msg and "\n" not in msg, msg
        with pytest.raises(ValueError) as imi_err:
            Imitator(**{name: v})
        assert str(imi_err.value) == msg
    for v in accepted:
        im = Imitator(**{name: v})
        r = im.imitate(A)
        assert r.learning_cost == 17 and np.all(np.isfinite(r.motion.q)), (name, v)


@pytest.mark.parametrize("name", ["n_states", "n_levels", "emission_floor", "transition_floor", "random_state"])
def test_motion_symbol_is_validated_by_the_config(name):
    """MotionSymbol refuses exactly what the config refuses, with the same message."""
    base = {"n_states": 20, "n_levels": 10, "emission_floor": 1e-10, "transition_floor": 0.1, "random_state": 0}
    for v in CASES[name][0]:
        with pytest.raises(ValueError) as cfg_err:
            ImitatorConfig(**{name: v})
        with pytest.raises(ValueError) as sym_err:
            MotionSymbol(**{**base, name: v})
        assert str(sym_err.value) == str(cfg_err.value)
    for v in CASES[name][1]:
        MotionSymbol(**{**base, name: v})
    cfg = ImitatorConfig(n_states=7, n_levels=5, emission_floor=1e-3, transition_floor=0.2, random_state=3)
    s = MotionSymbol.from_config(cfg)
    assert (s.n_states, s.n_levels, s.emission_floor, s.transition_floor, s.random_state) == (7, 5, 1e-3, 0.2, 3)


@pytest.mark.parametrize("opt", sorted(o for o, f in CLI_OPTIONS.items() if f != "verify"))
def test_cli_prints_the_config_message(opt, capsys):
    """A refused value given on the command line: one line, exit 2, the config's own message."""
    name = CLI_OPTIONS[opt]
    for v in CASES[name][0]:
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            continue
        if ImitatorConfig.__dataclass_fields__[name].type == "int" and v != int(v):
            continue
        with pytest.raises(ValueError) as cfg_err:
            ImitatorConfig(**{name: v})
        assert main(["experiment", "--no-physics", "--order", "A", f"--{opt}", repr(v)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and str(cfg_err.value) in err, err


def test_attractor_offsets_need_the_constant_tempo():
    """Y_m through eq. 4's attractor is integrated at the constant tempo: with a phase map or a start
    search it is refused in one line; with both off it imitates."""
    with pytest.raises(ValueError, match="attractor.*phase='tempo'"):
        ImitatorConfig(offset_mode="attractor")
    r = Imitator(offset_mode="attractor", phase="tempo", cyclic_start=False).imitate(load_gymnastics()["A"])
    assert r.learning_cost == 17 and np.all(np.isfinite(r.motion.q))
