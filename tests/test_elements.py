import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imitlab.elements import MotionElements, element_angles, quantise, quantised_angles


@pytest.mark.parametrize("nq", [2, 3, 10, 17, 50])
def test_eq1_endpoints_exact_and_even(nq):
    th = element_angles(-5.0, 190.6, nq)
    assert th[0] == -5.0 and th[-1] == 190.6
    assert len(th) == nq
    np.testing.assert_allclose(np.diff(th), (190.6 + 5.0) / (nq - 1))


@pytest.mark.parametrize("bad", [1, 0, -3, 2.5])
def test_bad_levels_rejected(bad):
    with pytest.raises(ValueError, match="N_q"):
        element_angles(0, 1, bad)


def test_bad_range_rejected():
    with pytest.raises(ValueError, match="theta_min < theta_max"):
        element_angles(5, 5, 10)
    with pytest.raises(ValueError, match="NaN"):
        quantise([np.nan], 0, 1, 10)


def test_quantise_nearest_and_clipped():
    # levels 0, 5, 10
    assert list(quantise([0, 2.4, 2.6, 4.9, 7.6, 10, 100, -50], 0, 10, 3)) == [0, 0, 1, 1, 2, 2, 2, 0]
    # exactly half-way goes to the lower element
    assert quantise(2.5, 0, 10, 3) == 0 and quantise(2.5000001, 0, 10, 3) == 1
    assert quantise(7.5, 0, 10, 3) == 1


@settings(max_examples=200, deadline=None)
@given(st.floats(-300, 300), st.floats(-100, 0), st.floats(1, 200), st.integers(2, 50))
def test_property_quantise_is_the_nearest_element(x, lo, width, nq):
    hi = lo + width
    k = int(quantise(x, lo, hi, nq))
    levels = element_angles(lo, hi, nq)
    d = np.abs(levels - x)
    assert 0 <= k < nq
    assert d[k] <= d.min() + 1e-9
    assert quantised_angles(x, lo, hi, nq) == pytest.approx(levels[k])


def test_motion_elements_per_joint_limits_and_override():
    me = MotionElements(10)
    q = np.array([[0.0, 0.0], [190.0, -190.0]])
    o = me.quantise(q, ["l_shoulder_pitch", "r_shoulder_pitch"])
    assert o.tolist() == [[0, 9], [9, 0]]
    me2 = MotionElements(4, limits={"l_knee": (-90, 0)})
    np.testing.assert_allclose(me2.angles("l_knee"), [-90, -60, -30, 0])
    with pytest.raises(KeyError, match="unknown joint"):
        MotionElements(4, limits={"tail": (0, 1)})
