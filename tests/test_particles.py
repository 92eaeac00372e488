"""The particle set's helpers."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.particles import largest_norm, rows_where


def test_rows_where_is_a_slice_for_one_run_and_the_mask_otherwise():
    a = np.arange(20.0).reshape(10, 2)
    run = np.zeros(10, dtype=bool)
    run[3:7] = True
    assert rows_where(run) == slice(3, 7)
    np.testing.assert_array_equal(a[rows_where(run)], a[run])
    gaps = run.copy()
    gaps[9] = True
    assert rows_where(gaps) is gaps
    assert len(a[rows_where(np.zeros(10, dtype=bool))]) == 0
    # Updates through the selector land in the array, as with the mask.
    b, c = a.copy(), a.copy()
    b[rows_where(run)] += 1.0
    c[run] += 1.0
    np.testing.assert_array_equal(b, c)


@pytest.mark.parametrize("shape", [(0, 2), (1, 2), (997, 2), (501, 3)])
def test_largest_norm_is_numpys_to_the_bit(shape):
    # The Courant step, the collision search's shift, the step record and the tank's drift
    # read it.
    vectors = np.random.default_rng(shape[0]).standard_normal(shape) * 10.0 ** np.arange(
        shape[1]
    )
    expected = np.sqrt((vectors**2).sum(axis=1)).max() if len(vectors) else 0.0
    assert largest_norm(vectors) == expected
