"""Neighbour search by a compiled cell list (compiled/cell_list.py), stored as CSR pair
lists.

Every step does one search, at r*. Pairs (i, j), i != j, are sorted by i so that
``indptr[i]:indptr[i+1]`` slices the neighbours of i; pair quantities live in flat arrays
and are reduced per particle over those slices (``NeighborList.sum``, ``min``), by the
compiled loops of compiled/reductions.py.

The cell list replaces ``scipy.spatial.cKDTree``: at the density of these clouds it finds
the pairs faster than the tree is built and queried, and writes them sorted by (i, j) in
the same pass (tests/benchmarks/speed_figures.py measures the step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compiled.cell_list import neighbour_pairs, wrapped
from .compiled.reductions import pair_subset, segment_minima, segment_sums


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
    box: np.ndarray | None = None
    """The periodic lengths per axis (None: no periodic box)."""

    def sum(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle sums of pair values (shape (npairs,) or (npairs, k)), in pair order."""
        return self._reduce(segment_sums, pair_values, 0.0)

    def min(self, pair_values: np.ndarray) -> np.ndarray:
        """Per-particle minimum of pair values; +inf for a particle with no neighbour."""
        return self._reduce(segment_minima, pair_values)

    def _reduce(self, reduction, pair_values: np.ndarray, *args) -> np.ndarray:
        width = int(np.prod(pair_values.shape[1:]))
        columns = np.ascontiguousarray(pair_values, dtype=float).reshape(len(pair_values), width)
        out = reduction(self.indptr, columns, *args)
        return out.reshape((self.n, *pair_values.shape[1:]))

    def subset(self, keep: np.ndarray) -> NeighborList:
        """The pairs for which ``keep`` (a boolean pair mask) is true."""
        counts, indptr, i, j, rij, dist = pair_subset(
            self.n, self.i, self.j, self.rij, self.dist, keep
        )
        return NeighborList(self.n, self.radius, i, j, rij, dist, indptr, counts, self.position,
                            self.box)


def find_neighbors(
    position: np.ndarray, radius: float, box: np.ndarray | None = None
) -> NeighborList:
    """All pairs within ``radius``; ``box`` gives periodic lengths per axis (or None)."""
    position = np.ascontiguousarray(position, dtype=float)
    counts, indptr, i, j, rij, dist = neighbour_pairs(position, radius, periodic_lengths(box))
    lengths = None if box is None else np.asarray(box, dtype=float)
    return NeighborList(len(position), radius, i, j, rij, dist, indptr, counts, position,
                        lengths)


def periodic_lengths(box: np.ndarray | None) -> np.ndarray:
    """The periodic lengths per axis as the compiled loops take them (empty: no box)."""
    return np.empty(0) if box is None else np.asarray(box, dtype=float)


def wrap(position: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Positions brought into [0, box) per axis."""
    return wrapped(position, np.asarray(box, dtype=float))
