"""Neighbour search on ``scipy.spatial.cKDTree``, stored as CSR pair lists.

Every step does one search, at r*. Pairs (i, j), i != j, are sorted by i so that
``indptr[i]:indptr[i+1]`` slices the neighbours of i; pair quantities live in flat arrays
and are summed per particle with one sparse product (``NeighborList.sum``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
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
    _summer: sp.csr_matrix
    position: np.ndarray | None = None

    @property
    def counts(self) -> np.ndarray:
        return np.diff(self.indptr)

    def sum(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle sums of pair values (shape (npairs,) or (npairs, k))."""
        return self._summer @ pair_values

    def min(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle minimum of pair values; +inf for a particle with no neighbour."""
        out = np.full(self.n, np.inf)
        has = self.counts > 0
        if len(pair_values):
            out[has] = np.minimum.reduceat(pair_values, self.indptr[:-1][has])
        return out

    def subset(self, keep: np.ndarray) -> NeighborList:
        """The pairs for which ``keep`` (a boolean pair mask) is true."""
        return _from_sorted_pairs(
            self.n, self.radius, self.i[keep], self.j[keep], self.rij[keep], self.dist[keep],
            self.position,
        )


def find_neighbors(
    position: np.ndarray, radius: float, box: np.ndarray | None = None
) -> NeighborList:
    """All pairs within ``radius``; ``box`` gives periodic lengths per axis (or None)."""
    n = len(position)
    if box is not None:
        box = np.asarray(box, dtype=float)
        tree = cKDTree(np.mod(position, box), boxsize=box)
    else:
        tree = cKDTree(position)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    a = np.concatenate([pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([pairs[:, 1], pairs[:, 0]])
    order = np.lexsort((b, a))
    i, j = a[order], b[order]
    rij = position[j] - position[i]
    if box is not None:
        rij -= box * np.round(rij / box)
    dist = np.sqrt(np.einsum("kd,kd->k", rij, rij))
    return _from_sorted_pairs(n, radius, i, j, rij, dist, position)


def _from_sorted_pairs(n, radius, i, j, rij, dist, position=None) -> NeighborList:
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(i, minlength=n), out=indptr[1:])
    npairs = len(i)
    summer = sp.csr_matrix((np.ones(npairs), np.arange(npairs), indptr), shape=(n, npairs))
    return NeighborList(n, radius, i, j, rij, dist, indptr, summer, position)
