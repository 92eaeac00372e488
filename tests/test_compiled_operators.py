"""The compiled per-particle operators on fields they must reproduce exactly."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.compiled.moments import smallest_eigenvalue
from lagbench.neighbors import find_neighbors
from lagbench.strategies.laplacian import moment_ratio
from lagbench.strategies.shifting import velocity_gradient

from .helpers import L0, RADIUS, interior_mask, jittered_lattice


@pytest.mark.parametrize("counts", [(14, 14), (7, 7, 7)])
def test_the_velocity_gradient_of_a_linear_field_is_exact(counts):
    dim = len(counts)
    points = jittered_lattice(counts, L0, jitter=0.2, seed=1)
    gradient = np.arange(1.0, dim * dim + 1).reshape(dim, dim) - 3.5
    velocity = points @ gradient.T + 0.25
    pairs = find_neighbors(points, RADIUS * L0)
    fitted = velocity_gradient(points, velocity, pairs, np.ones(len(points), bool), None)
    np.testing.assert_allclose(fitted, np.broadcast_to(gradient, fitted.shape), rtol=0,
                               atol=1e-11 * np.abs(gradient).max())


def test_the_velocity_gradient_is_zero_on_a_line_of_particles_and_ignores_solids():
    line = np.c_[np.arange(10) * L0, np.zeros(10)]
    pairs = find_neighbors(line, RADIUS * L0)
    velocity = line @ np.array([[1.0, 2.0], [3.0, 4.0]]).T
    fluid = np.ones(len(line), bool)
    np.testing.assert_array_equal(velocity_gradient(line, velocity, pairs, fluid, None), 0.0)
    points = jittered_lattice((10, 10), L0, jitter=0.1, seed=2)
    pairs = find_neighbors(points, RADIUS * L0)
    velocity = points @ np.array([[1.0, 2.0], [3.0, 4.0]]).T
    fluid = points[:, 0] < 5 * L0
    velocity[~fluid] = 100.0  # solids' velocities do not enter the fluid's fit
    fitted = velocity_gradient(points, velocity, pairs, fluid, None)
    inner = fluid & interior_mask(points, 2.5 * L0) & (points[:, 0] < 3 * L0)
    np.testing.assert_allclose(fitted[inner], np.broadcast_to([[1.0, 2.0], [3.0, 4.0]],
                                                              fitted[inner].shape), atol=1e-10)


def test_a_periodic_velocity_gradient_is_that_of_the_tiled_cloud():
    """The minimum image across the box's seams: the same fit as on the cloud repeated
    3 x 3 times, read in the middle copy."""
    points = jittered_lattice((12, 12), L0, jitter=0.15, seed=4)
    box = np.array([12 * L0, 12 * L0])
    velocity = np.c_[np.sin(2 * np.pi * points[:, 1] / box[1]), np.cos(points[:, 0] / L0)]
    periodic = velocity_gradient(points, velocity, find_neighbors(points, RADIUS * L0, box),
                                 np.ones(len(points), bool), box)
    shifts = [np.array([a, b]) * box for a in (-1, 0, 1) for b in (-1, 0, 1)]
    tiled = np.concatenate([points + s for s in shifts])
    tiled_velocity = np.concatenate([velocity] * len(shifts))
    fitted = velocity_gradient(tiled, tiled_velocity, find_neighbors(tiled, RADIUS * L0),
                               np.ones(len(tiled), bool), None)
    middle = fitted[4 * len(points): 5 * len(points)]
    np.testing.assert_allclose(periodic, middle, rtol=1e-9, atol=1e-9 * np.abs(middle).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_the_closed_form_smallest_eigenvalue_matches_lapack(dim):
    rng = np.random.default_rng(5)
    for _ in range(200):
        half = rng.normal(size=(dim, dim))
        M = half @ half.T + rng.uniform(0, 1) * np.eye(dim)
        lowest = np.linalg.eigvalsh(M)[0]
        assert smallest_eigenvalue(M) == pytest.approx(lowest, abs=1e-12 * np.abs(M).max())
    for M in (np.diag([3.0, 1.0, 2.0][:dim]), np.eye(dim), np.zeros((dim, dim))):
        assert smallest_eigenvalue(M) == np.linalg.eigvalsh(M)[0]


def test_the_moment_ratio_of_a_3d_lattice_is_one():
    points = jittered_lattice((9, 9, 9), L0)
    pairs = find_neighbors(points, RADIUS * L0)
    inner = interior_mask(points, 3 * L0)
    np.testing.assert_allclose(moment_ratio(pairs, L0)[inner], 1.0, rtol=1e-12)
