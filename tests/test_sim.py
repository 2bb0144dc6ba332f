"""The robot in physics: several performances at once equal one by one."""

import numpy as np
import pytest

from imitlab.gymnastics import load_gymnastics
from imitlab.sim import perform, perform_many


def test_perform_many_equals_one_by_one():
    M = load_gymnastics()
    a, g = M["A"].slice(0.0, 1.5), M["G"].slice(0.0, 1.0)  # different lengths: padding must not leak
    both = perform_many([(a.t, a.q), (g.t, g.q)], noise_deg=0.3, seed=4)
    for res, m, seed in zip(both, (a, g), (4, 5), strict=True):
        one = perform(m.t, m.q, noise_deg=0.3, seed=seed)
        np.testing.assert_array_equal(res.q, one.q)
        np.testing.assert_array_equal(res.torso_height, one.torso_height)
        np.testing.assert_allclose(res.tilt_deg, one.tilt_deg, atol=1e-9)
        assert len(res.t) == len(m.t)


def test_bad_performance_input():
    with pytest.raises(ValueError, match="angles"):
        perform(np.arange(5) * 0.02, np.zeros((5, 3)))
    with pytest.raises(ValueError, match="settle_s"):
        perform(np.arange(5) * 0.02, np.zeros((5, 17)), settle_s=0)
