"""The particle set's helpers."""

from __future__ import annotations

import numpy as np

from lagbench.particles import rows_where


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
