"""Per-particle reductions over the CSR pair lists of a NeighborList."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import per_particle


@per_particle
def segment_sums(indptr: np.ndarray, values: np.ndarray, empty: float) -> np.ndarray:
    """out[i, c] = sum of values[indptr[i]:indptr[i+1], c] in pair order (``empty`` for
    a particle with no pair)."""
    n, width = len(indptr) - 1, values.shape[1]
    out = np.empty((n, width))
    for i in prange(n):
        start, stop = indptr[i], indptr[i + 1]
        for c in range(width):
            total = empty if start == stop else 0.0
            for k in range(start, stop):
                total += values[k, c]
            out[i, c] = total
    return out


@per_particle
def segment_minima(indptr: np.ndarray, values: np.ndarray) -> np.ndarray:
    """out[i, c] = min of values[indptr[i]:indptr[i+1], c] (+inf for no pair)."""
    n, width = len(indptr) - 1, values.shape[1]
    out = np.empty((n, width))
    for i in prange(n):
        for c in range(width):
            least = np.inf
            for k in range(indptr[i], indptr[i + 1]):
                if values[k, c] < least:
                    least = values[k, c]
            out[i, c] = least
    return out


@njit(cache=True)
def pair_subset(n, i, j, rij, dist, keep):
    """The pairs where ``keep``, in their order, with the per-particle counts and CSR
    offsets: (counts, indptr, i, j, rij, dist)."""
    counts = np.zeros(n, dtype=np.int64)
    total = 0
    for k in range(len(keep)):
        if keep[k]:
            counts[i[k]] += 1
            total += 1
    indptr = np.zeros(n + 1, dtype=np.int64)
    for p in range(n):
        indptr[p + 1] = indptr[p] + counts[p]
    out_i, out_j = np.empty(total, dtype=np.int64), np.empty(total, dtype=np.int64)
    out_rij, out_dist = np.empty((total, rij.shape[1])), np.empty(total)
    at = 0
    for k in range(len(keep)):
        if keep[k]:
            out_i[at], out_j[at], out_dist[at] = i[k], j[k], dist[k]
            for d in range(rij.shape[1]):  # not out_rij[at] = rij[k]: a view per pair
                out_rij[at, d] = rij[k, d]
            at += 1
    return counts, indptr, out_i, out_j, out_rij, out_dist
