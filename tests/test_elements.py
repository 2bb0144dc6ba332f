import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imitlab.elements import MotionElements, element_angles, quantise, quantised_angles

from .tolerances import assert_ulp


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


def test_element_weights_soft_eq7():
    """Issue 17's emission model: a frame stands for the angles it sweeps through and a blur.  With
    neither it is eq. 7's one-hot; a still angle mid-element stays in its element; a fast frame near
    an edge shares with the neighbour, never with an element two away."""
    from imitlab.elements import element_weights, quantise
    lo, hi, n = -5.0, 190.6, 10  # a shoulder: elements 21.7 deg apart, edges at 5.9, 27.6, ...
    rng = np.random.default_rng(0)
    pos = rng.uniform(lo, hi, 40)
    hard = element_weights(pos, lo, hi, n, dt=0.1, blur_deg=0.0, sweep=0.0)
    np.testing.assert_array_equal(hard, np.eye(n)[quantise(pos, lo, hi, n)])
    still = element_weights(np.full(20, 16.7), lo, hi, n, dt=0.1, blur_deg=0.5)
    assert np.allclose(still[:, 1], 1.0)  # 16.7 deg is an element: 11 deg from either edge
    up = np.linspace(0.0, 60.0, 21)  # 3 deg a frame, through the 5.9, 27.6 and 49.4 deg edges
    ramp = np.concatenate([up, up[-2:0:-1]])  # and back: one period (it wraps around)
    w = element_weights(ramp, lo, hi, n, dt=0.1, blur_deg=0.5, sweep=1.0)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    near = int(np.argmin(np.abs(ramp - 27.0)))  # 0.6 deg below an edge, moving 3 deg a frame
    assert 0.05 < w[near, 2] < 0.95 and w[near, 1] > 0.05
    assert np.all(w[:, 4:] < 1e-6)  # nothing two elements beyond the ramp's 60 deg (element 3)
    for bad in (dict(blur_deg=-1.0), dict(blur_deg=0.5, sweep=1.5)):
        with pytest.raises(ValueError):
            element_weights(ramp, lo, hi, n, dt=0.1, **bad)


def test_element_weights_many_equals_one_by_one_to_the_bit():
    """The batched soft elements (every joint of every motion at once, in cache-sized chunks) are the
    one-joint function's, bit for bit: moving and still joints, blurred and hard ones, relative blur."""
    from imitlab.elements import element_weights, element_weights_many

    rng = np.random.default_rng(3)
    T, K = 56, 40
    lo, hi = rng.uniform(-120, 0, K), rng.uniform(10, 150, K)
    pos = np.column_stack([rng.uniform(a, b) + 30 * np.sin(np.linspace(0, 2 * np.pi, T, endpoint=False)
                                                            * rng.integers(1, 3)) for a, b in zip(lo, hi, strict=True)])
    pos[:, 5] = 12.5  # a joint that never moves
    pos[:, 7] = (lo[7] + hi[7]) / 2  # exactly on an element
    for kw in ({"blur_deg": 0.5, "sweep": 0.5}, {"blur_deg": 0.0, "sweep": 1.0}, {"blur_deg": 0.0, "sweep": 0.0},
               {"blur_deg": 0.3, "sweep": 0.5, "blur_rel": 0.05}, {"blur_deg": 0.0, "sweep": 0.5, "blur_rel": 0.1}):
        many = element_weights_many(pos, lo, hi, 10, dt=0.04, **kw)
        assert many.shape == (K, T, 10)
        for k in range(K):
            one = element_weights(pos[:, k], lo[k], hi[k], 10, dt=0.04, **kw)
            assert np.array_equal(many[k], one), (kw, k)
        assert np.allclose(many.sum(axis=-1), 1)
    with pytest.raises(ValueError, match="one range per trajectory"):
        element_weights_many(pos, lo[:3], hi[:3], 10, dt=0.04, blur_deg=0.5)


@pytest.mark.precision
def test_ndtr_saturates_where_element_weights_stops_evaluating_it():
    """element_weights' own Gaussian CDF (numpy only: scipy.special takes a third of a second to import)
    gives scipy.special.ndtr's values within a few units in the last place (numpy's exp differs from
    the one scipy uses by that much on some CPUs), and is 1, or below 1e-29, where it is not evaluated."""
    from scipy.special import ndtr

    from imitlab.elements import _NDTR_LOW, _NDTR_ONE, _ndtr

    z = np.concatenate([np.linspace(-45, 12, 400001), [-np.inf, np.inf, 0.0, -0.0, 1e-300, -1e-300]])
    assert_ulp(_ndtr(z), ndtr(z))
    up = np.concatenate([np.linspace(_NDTR_ONE, 60, 200001), np.geomspace(60, 1e300, 2000), [np.inf]])
    assert_ulp(ndtr(up), np.ones_like(up))
    assert ndtr(_NDTR_LOW) < 1e-29 and ndtr(_NDTR_ONE - 0.5) < 1.0  # the bounds are not loose by much
