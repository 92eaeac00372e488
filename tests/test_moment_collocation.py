"""Collocation with kernel rows chosen by the cloud's moment matrix (collocation_moment)."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.neighbors import find_neighbors
from lagbench.simulation import simulate
from lagbench.strategies.laplacian import LAPLACIANS, moment_ratio
from lagbench.verification.orders import observed_order

from .helpers import L0, RADIUS, interior_mask, jittered_lattice


def ratios(points, l0=L0):
    pairs = find_neighbors(points, RADIUS * l0, None)
    return moment_ratio(pairs, l0), pairs


def test_a_lattice_cloud_has_ratio_one_and_a_jittered_one_stays_above_the_threshold():
    lattice, _ = ratios(jittered_lattice((16, 16), L0))
    inner = interior_mask(jittered_lattice((16, 16), L0), 3 * L0)
    np.testing.assert_allclose(lattice[inner], 1.0, rtol=1e-12)
    for seed in range(3):
        points = jittered_lattice((24, 24), L0, jitter=0.2, seed=seed)
        jittered, _ = ratios(points)
        inner = interior_mask(points, 3 * L0)
        assert jittered[inner].min() > LAPLACIANS.resolve("collocation_moment").kernel_below


def test_a_free_surface_halves_the_ratio_and_a_thin_jet_has_almost_none():
    points = jittered_lattice((16, 16), L0)
    ratio, _ = ratios(points)
    top = np.isclose(points[:, 1], points[:, 1].max())
    middle = np.abs(points[:, 0] - 8 * L0) < 0.5 * L0
    assert ratio[top & middle] == pytest.approx(0.5, abs=0.1)
    jet = np.c_[np.arange(12) * L0, np.zeros(12)]
    jet_ratio, _ = ratios(jet)
    assert jet_ratio.max() < 1e-12  # no extent across a line of particles


def test_collocation_moment_hands_no_interior_row_to_the_kernel_on_a_jittered_cloud():
    errors = []
    for n in (16, 32):
        overrides = {"method": "paper_remedied", "laplacian": "collocation_moment",
                     "l0": 1 / n, "jitter": 0.2}
        result = simulate(build_config("poisson_mms", overrides))
        assert result.ok, result.status
        assert result.metrics["n_kernel_rows"] == 0
        errors.append(result.metrics["error_l2"])
    # Measured with 1/l0 = 16..128: order 2.03 (the count test: 0.11).
    assert observed_order([1 / 16, 1 / 32], errors) >= 1.5


def test_collocation_moment_keeps_the_count_tests_other_behaviour():
    chosen = LAPLACIANS.resolve("collocation_moment:kernel_below=0")
    points = jittered_lattice((8, 8), L0)
    pairs = find_neighbors(points, RADIUS * L0, None)
    assert chosen.kernel_rows(pairs, 12, None, L0) is None  # 0 turns it off
    forced = np.zeros(len(points), bool)
    forced[0] = True
    rows = LAPLACIANS.resolve("collocation_moment").kernel_rows(pairs, 12, forced, L0)
    assert rows[0] and rows.sum() > 1  # the forced row, and the edge clouds
