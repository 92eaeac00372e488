"""Neighbour search: the CSR pair list against a brute-force O(N^2) search."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.neighbors import find_neighbors


def brute_force_pairs(position, radius, box=None):
    """All ordered pairs (i, j), i != j, with |x_j - x_i| <= radius, and their rij."""
    rij = position[None, :, :] - position[:, None, :]
    if box is not None:
        rij -= box * np.round(rij / box)
    dist = np.sqrt((rij**2).sum(axis=2))
    np.fill_diagonal(dist, np.inf)
    i, j = np.nonzero(dist <= radius)
    return i, j, rij[i, j]


@pytest.fixture(params=[2, 3], ids=["2d", "3d"])
def cloud(request):
    dim = request.param
    rng = np.random.default_rng(1234 + dim)
    n = 300 if dim == 2 else 400
    return rng.uniform(0.0, 1.0, size=(n, dim)), 0.12 if dim == 2 else 0.2


def test_pairs_equal_brute_force(cloud):
    position, radius = cloud
    pairs = find_neighbors(position, radius)
    i, j, rij = brute_force_pairs(position, radius)
    assert len(pairs.i) == len(i) > 0
    # Both are sorted by (i, j): brute force by np.nonzero, the CSR list by construction.
    np.testing.assert_array_equal(pairs.i, i)
    np.testing.assert_array_equal(pairs.j, j)
    np.testing.assert_allclose(pairs.rij, rij, atol=1e-15)
    np.testing.assert_allclose(pairs.dist, np.linalg.norm(rij, axis=1), rtol=1e-14)
    assert pairs.n == len(position)
    assert pairs.radius == radius


def test_csr_offsets_slice_each_particle(cloud):
    position, radius = cloud
    pairs = find_neighbors(position, radius)
    assert pairs.indptr[0] == 0 and pairs.indptr[-1] == len(pairs.i)
    assert np.all(np.diff(pairs.indptr) >= 0)
    for k in range(pairs.n):
        assert np.all(pairs.i[pairs.indptr[k] : pairs.indptr[k + 1]] == k)
    np.testing.assert_array_equal(pairs.counts, np.bincount(pairs.i, minlength=pairs.n))


def test_pairs_symmetric_without_self(cloud):
    position, radius = cloud
    pairs = find_neighbors(position, radius)
    assert not np.any(pairs.i == pairs.j)
    forward = set(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True))
    backward = set(zip(pairs.j.tolist(), pairs.i.tolist(), strict=True))
    assert forward == backward
    assert len(forward) == len(pairs.i)  # no duplicates
    # rij is antisymmetric: the pair (j, i) carries -rij.
    index = {pair: k for k, pair in enumerate(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True))}
    reverse = np.array([index[(b, a)] for a, b in zip(pairs.i, pairs.j, strict=True)])
    np.testing.assert_allclose(pairs.rij[reverse], -pairs.rij, atol=1e-15)


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_box_minimum_image(dim):
    rng = np.random.default_rng(99 + dim)
    box = np.array([1.0, 0.7, 0.9][:dim])
    position = rng.uniform(0.0, 1.0, size=(250, dim)) * box
    # Some particles sit outside the primary box: positions are wrapped for the search only.
    position[:20] += box * rng.integers(-2, 3, size=(20, dim))
    radius = 0.15
    pairs = find_neighbors(position, radius, box=box)
    i, j, rij = brute_force_pairs(position, radius, box=box)
    np.testing.assert_array_equal(pairs.i, i)
    np.testing.assert_array_equal(pairs.j, j)
    np.testing.assert_allclose(pairs.rij, rij, atol=1e-12)
    assert np.all(np.abs(pairs.rij) <= box / 2 + 1e-12)
    assert np.all(pairs.dist <= radius)
    # The box must matter: some pairs only exist across a periodic face.
    plain = find_neighbors(position, radius)
    assert len(pairs.i) > len(plain.i)


def test_periodic_pair_across_the_face():
    box = np.array([1.0, 1.0])
    position = np.array([[0.02, 0.5], [0.97, 0.5], [0.5, 0.5]])
    pairs = find_neighbors(position, 0.1, box=box)
    np.testing.assert_array_equal(pairs.i, [0, 1])
    np.testing.assert_array_equal(pairs.j, [1, 0])
    np.testing.assert_allclose(pairs.rij, [[-0.05, 0.0], [0.05, 0.0]], atol=1e-15)
    np.testing.assert_allclose(pairs.dist, [0.05, 0.05])


def test_sum_per_particle(cloud):
    position, radius = cloud
    pairs = find_neighbors(position, radius)
    values = np.random.default_rng(5).normal(size=len(pairs.i))
    expected = np.bincount(pairs.i, weights=values, minlength=pairs.n)
    np.testing.assert_allclose(pairs.sum(values), expected, rtol=1e-12, atol=1e-12)
    # Vector-valued pair quantities are summed column by column.
    np.testing.assert_allclose(
        pairs.sum(pairs.rij),
        np.stack([np.bincount(pairs.i, weights=c, minlength=pairs.n) for c in pairs.rij.T], 1),
        atol=1e-12,
    )


def test_min_per_particle_with_isolated_particle():
    rng = np.random.default_rng(7)
    position = np.vstack([rng.uniform(0.0, 1.0, size=(120, 2)), [[10.0, 10.0]]])
    pairs = find_neighbors(position, 0.15)
    values = rng.normal(size=len(pairs.i))
    got = pairs.min(values)
    for k in range(pairs.n):
        mine = values[pairs.i == k]
        assert got[k] == (mine.min() if len(mine) else np.inf)
    assert got[-1] == np.inf and pairs.counts[-1] == 0


def test_subset_keeps_csr_structure(cloud):
    position, radius = cloud
    pairs = find_neighbors(position, radius)
    keep = pairs.dist < 0.5 * radius
    sub = pairs.subset(keep)
    np.testing.assert_array_equal(sub.i, pairs.i[keep])
    np.testing.assert_array_equal(sub.j, pairs.j[keep])
    np.testing.assert_array_equal(sub.counts, np.bincount(pairs.i[keep], minlength=pairs.n))
    np.testing.assert_allclose(sub.sum(np.ones(keep.sum())), sub.counts)


def test_no_neighbours_at_all():
    pairs = find_neighbors(np.array([[0.0, 0.0], [1.0, 1.0]]), 0.1)
    assert len(pairs.i) == 0
    np.testing.assert_array_equal(pairs.counts, [0, 0])
    np.testing.assert_array_equal(pairs.sum(np.zeros(0)), [0.0, 0.0])
    np.testing.assert_array_equal(pairs.min(np.zeros(0)), [np.inf, np.inf])
