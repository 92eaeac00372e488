"""Weighting functions: compact support, positivity, monotonicity, the guarded MPS singularity."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.strategies.weights import WEIGHTS

RE = 0.0153  # 2.1 l0 of the seed paper


@pytest.fixture(params=WEIGHTS.names())
def weight(request):
    return WEIGHTS.resolve(request.param)


def test_zero_at_and_beyond_support(weight):
    r = RE * np.array([1.0, 1.0 + 1e-12, 1.01, 1.5, 3.0, 1e6])
    np.testing.assert_array_equal(weight(r, RE), 0.0)


def test_positive_inside_support(weight):
    r = RE * np.linspace(0.0, 1.0, 2001)[:-1]
    w = weight(r, RE)
    assert np.all(np.isfinite(w))
    assert np.all(w > 0)


def test_nonincreasing(weight):
    r = RE * np.linspace(0.0, 1.2, 5001)
    w = weight(r, RE)
    assert np.all(np.diff(w) <= 1e-14 * np.abs(w).max())


def test_scales_with_support(weight):
    """w(r; re) depends on r / re only: the same shape at every resolution."""
    q = np.linspace(0.01, 1.1, 300)
    np.testing.assert_allclose(weight(q * RE, RE), weight(q * 7.0, 7.0), rtol=1e-12, atol=1e-15)


def test_self_weight_is_the_value_at_zero(weight):
    assert weight.self_weight(RE) == pytest.approx(float(weight(np.array([0.0]), RE)[0]))
    assert np.isfinite(weight.self_weight(RE)) and weight.self_weight(RE) > 0


def test_accepts_scalars_and_arrays(weight):
    assert np.shape(weight(0.5 * RE, RE)) == ()
    assert weight(np.full((3, 4), 0.5 * RE), RE).shape == (3, 4)


def test_mps_weight_is_guarded_at_zero():
    mps = WEIGHTS.resolve("mps")
    w0 = mps(np.array([0.0, 1e-300, mps.r_min * RE]), RE)
    assert np.all(np.isfinite(w0))
    np.testing.assert_allclose(w0, 1.0 / mps.r_min - 1.0)
    # Outside the guard it is the Koshizuka & Oka weight re/r - 1.
    r = RE * np.array([0.1, 0.5, 0.9])
    np.testing.assert_allclose(mps(r, RE), RE / r - 1.0)


def test_mps_guard_is_a_parameter():
    w = WEIGHTS.resolve("mps:r_min=0.2")
    assert w.self_weight(RE) == pytest.approx(4.0)


def test_derivative_matches_finite_differences(weight):
    """dw/dr, used by the SPH operators and the divergence test, is the slope of w."""
    r = RE * np.linspace(0.1, 0.95, 40)
    step = 1e-7 * RE
    slope = (weight(r + step, RE) - weight(r - step, RE)) / (2 * step)
    np.testing.assert_allclose(weight.derivative(r, RE), slope, rtol=1e-5)
    np.testing.assert_array_equal(weight.derivative(RE * np.array([1.0, 2.0]), RE), 0.0)
