"""Neighbour search on ``scipy.spatial.cKDTree``, stored as CSR pair lists.

Every step does one search, at r*. Pairs (i, j), i != j, are sorted by i so that
``indptr[i]:indptr[i+1]`` slices the neighbours of i; pair quantities live in flat arrays
and are reduced per particle over those slices (``NeighborList.sum``, ``min``).

Rows of 2-D arrays are gathered with ``np.take`` / ``np.compress`` rather than
``a[index]`` / ``a[mask]``: the same values, and in NumPy 2 about ten times faster for an
(n, d) array (0.035 against 0.42 ms for the 30,000 pairs of a seed dam-break step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass
class NeighborList:
    """All ordered pairs closer than ``radius``.

    ``i``, ``j``: pair indices; ``rij``: x_j - x_i (minimum image in periodic boxes);
    ``dist``: |rij|; ``indptr``: CSR offsets into the pairs, by i; ``position``: the
    points searched (a Laplacian that triangulates the cloud needs them).
    """

    n: int
    radius: float
    i: np.ndarray
    j: np.ndarray
    rij: np.ndarray
    dist: np.ndarray
    indptr: np.ndarray
    counts: np.ndarray
    """Neighbours of each particle: np.diff(indptr)."""
    position: np.ndarray | None = None

    def sum(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle sums of pair values (shape (npairs,) or (npairs, k))."""
        return self._reduce(np.add, pair_values, 0.0)

    def min(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle minimum of pair values; +inf for a particle with no neighbour."""
        return self._reduce(np.minimum, pair_values, np.inf)

    def _reduce(self, ufunc: np.ufunc, pair_values: np.ndarray, empty: float) -> np.ndarray:
        out = np.full((self.n, *pair_values.shape[1:]), empty)
        has = self.counts > 0
        if len(pair_values):
            # Rows with pairs start at strictly increasing offsets, and each slice runs to
            # the next such start: empty rows in between hold no pair.
            out[has] = ufunc.reduceat(pair_values, self.indptr[:-1][has], axis=0)
        return out

    def subset(self, keep: np.ndarray) -> NeighborList:
        """The pairs for which ``keep`` (a boolean pair mask) is true."""
        return _from_sorted_pairs(
            self.n, self.radius, self.i[keep], self.j[keep], np.compress(keep, self.rij, axis=0),
            self.dist[keep], self.position,
        )


def find_neighbors(
    position: np.ndarray, radius: float, box: np.ndarray | None = None
) -> NeighborList:
    """All pairs within ``radius``; ``box`` gives periodic lengths per axis (or None)."""
    n = len(position)
    # Sliding-midpoint splits (balanced_tree=False) build faster than medians and find the
    # same pairs: 0.37 against 0.45 ms for build and search on a seed dam-break step.
    if box is not None:
        box = np.asarray(box, dtype=float)
        tree = cKDTree(wrap(position, box), boxsize=box, balanced_tree=False)
    else:
        tree = cKDTree(position, balanced_tree=False)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    # By i, then j: the pairs are distinct, so sorting the one integer key i n + j orders
    # them as an argsort would, at a third of its cost; i runs through its counts.
    counts = np.bincount(a, minlength=n)
    i = np.repeat(np.arange(n), counts)
    j = np.sort(a * n + b) - i * n
    rij = np.take(position, j, axis=0) - np.take(position, i, axis=0)
    if box is not None:
        rij -= box * np.round(rij / box)
    dist = np.sqrt(np.einsum("kd,kd->k", rij, rij))
    return _from_sorted_pairs(n, radius, i, j, rij, dist, position, counts)


def wrap(position: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Positions brought into [0, box) per axis. np.mod alone can return box itself for a
    tiny negative coordinate (round-off), which cKDTree's periodic search refuses."""
    box = np.asarray(box, dtype=float)
    wrapped = np.mod(position, box)
    return np.where(wrapped >= box, 0.0, wrapped)


def _from_sorted_pairs(n, radius, i, j, rij, dist, position=None, counts=None) -> NeighborList:
    counts = np.bincount(i, minlength=n) if counts is None else counts
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return NeighborList(n, radius, i, j, rij, dist, indptr, counts, position)
