"""All pairs closer than a radius, by a cell list (neighbors.py holds the pair-list format).

The points are sorted into a grid of cells of side >= radius (a counting sort), and each
point looks into the 3^d cells around its own. Along the last axis three neighbouring
cells are one run of the sorted points, so a point scans 3^(d-1) runs. The run lengths
bound each point's neighbour count, which sizes a scratch list packed after the scan.
A grid with far more cells than points (a splash far from the tank) gets larger cells
instead. Periodic axes wrap their cells and take the minimum image.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import DIM, per_particle

CHUNK = 256
"""Points per task of the parallel loops: each task allocates its scratch arrays once
(an allocation costs about as much as scanning a point's cells)."""

CELLS_PER_POINT = 4
"""Largest grid, in cells per point, before the cells are made larger than the radius."""


@njit(cache=True)
def _grid(position, radius, box):
    """Per axis: the origin, the cell size and the cell count; each point's cell, and the
    points sorted by cell with the offsets of each cell's run (a counting sort)."""
    n, dim = position.shape
    periodic = len(box) > 0
    lower, extent = np.zeros(dim), np.zeros(dim)
    for d in range(dim):
        if periodic:
            extent[d] = box[d]
        elif n:
            low, high = np.inf, -np.inf
            for p in range(n):
                low = min(low, position[p, d])
                high = max(high, position[p, d])
            lower[d], extent[d] = low, high - low
    size = radius
    while True:
        count = np.empty(dim, dtype=np.int64)
        cells = 1
        for d in range(dim):
            count[d] = max(1, int(np.floor(extent[d] / size)) + (0 if periodic else 1))
            cells *= count[d]
        if cells <= CELLS_PER_POINT * n + 64:
            break
        size *= 2.0
    sizes = np.empty(dim)
    for d in range(dim):
        sizes[d] = box[d] / count[d] if periodic else size
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(cells + 1, dtype=np.int64)
    for p in range(n):
        linear = 0
        for d in range(dim):
            c = int(np.floor((position[p, d] - lower[d]) / sizes[d]))
            linear = linear * count[d] + min(max(c, 0), count[d] - 1)
        cell[p] = linear
        start[linear + 1] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    order = np.empty(n, dtype=np.int64)
    slot = start[:-1].copy()
    for p in range(n):
        order[slot[cell[p]]] = p
        slot[cell[p]] += 1
    return lower, sizes, count, cell, order, start


@njit(cache=True, inline="always")
def _runs(home, count, periodic, runs):
    """The runs of sorted points to scan around cell ``home``: rows (start cell, stop
    cell) of ``runs``, one per neighbouring cell row along the last axis; returns how many."""
    dim = len(count)
    last = count[dim - 1]
    coords = runs[len(runs) - 1]  # a spare row: at most 3^d runs are written
    code = home
    for d in range(dim - 1, -1, -1):
        coords[d] = code % count[d]
        code //= count[d]
    total = 0
    for offset in range(3 ** (dim - 1)):
        base, code, skip = 0, offset, False
        for d in range(dim - 1):
            step = code % 3 - 1
            code //= 3
            c = coords[d] + step
            if periodic:
                if count[d] < 3 and step != 0 and (count[d] == 1 or step == -1):
                    skip = True  # fewer than three cells on the axis: each cell once
                c %= count[d]
            elif c < 0 or c >= count[d]:
                skip = True
            base = base * count[d] + c
        if skip:
            continue
        base *= last
        x = coords[dim - 1]
        if not periodic:
            runs[total, 0], runs[total, 1] = base + max(x - 1, 0), base + min(x + 1, last - 1) + 1
            total += 1
        else:
            for step in (-1, 0, 1):
                if last < 3 and step != 0 and (last == 1 or step == -1):
                    continue
                c = base + (x + step) % last
                runs[total, 0], runs[total, 1] = c, c + 1
                total += 1
    return total


@per_particle(dimension_of=3)
def _scan(order, start, cell_count, position, sorted_position, box, radius, offset, out_j,
          fill):
    """Cell by cell (the runs around a cell are found once for all its points): per point,
    how many points its runs hold (``fill`` False: a bound on its neighbour count), or its
    neighbours, written from offset[p] of ``out_j`` in increasing order (``fill`` True)."""
    n, dim = position.shape[0], DIM
    periodic = len(box) > 0
    found = np.zeros(n, dtype=np.int64)
    radius2 = radius * radius
    cells = len(start) - 1
    for chunk in prange((cells + CHUNK - 1) // CHUNK):
        runs = np.empty((3**dim + 1, max(dim, 2)), dtype=np.int64)
        for c in range(chunk * CHUNK, min(cells, (chunk + 1) * CHUNK)):
            if start[c] == start[c + 1]:
                continue
            count = _runs(c, cell_count, periodic, runs)
            for home in range(start[c], start[c + 1]):
                p = order[home]
                if not fill:
                    for r in range(count):
                        found[p] += start[runs[r, 1]] - start[runs[r, 0]]
                    continue
                at = offset[p]
                for r in range(count):
                    for q in range(start[runs[r, 0]], start[runs[r, 1]]):
                        j = order[q]
                        dist2 = 0.0
                        for d in range(dim):
                            delta = sorted_position[q, d] - position[p, d]
                            if periodic:
                                delta -= box[d] * np.rint(delta / box[d])
                            dist2 += delta * delta
                        # Every candidate is written and only a neighbour advances the end:
                        # the list has room for all candidates (the counting pass), and no
                        # branch on the distance is left to be mispredicted.
                        out_j[at] = j
                        at += (dist2 <= radius2) & (j != p)
                _insertion_sort(out_j, offset[p], at)
                found[p] = at - offset[p]
    return found


@njit(cache=True)
def _insertion_sort(values, begin, end):
    """Sort values[begin:end] in place (a dozen or so neighbours: no quicksort needed)."""
    for k in range(begin + 1, end):
        v = values[k]
        m = k - 1
        while m >= begin and values[m] > v:
            values[m + 1] = values[m]
            m -= 1
        values[m + 1] = v


@per_particle(dimension_of=3)
def _packed_pairs(indptr, bound_offset, scratch, position, box):
    """The neighbour lists of the scan's scratch packed one after the other (point p's
    from indptr[p]), with i of every pair, rij = x_j - x_i (minimum image) and |rij|:
    (j, i, rij, dist)."""
    n, dim = position.shape[0], DIM
    periodic = len(box) > 0
    npairs = indptr[n]
    j = np.empty(npairs, dtype=np.int64)
    i_of = np.empty(npairs, dtype=np.int64)
    rij = np.empty((npairs, dim))
    dist = np.empty(npairs)
    for i in prange(n):
        source = bound_offset[i] - indptr[i]
        for k in range(indptr[i], indptr[i + 1]):
            other = scratch[source + k]
            j[k] = other
            i_of[k] = i
            total = 0.0
            for d in range(dim):
                delta = position[other, d] - position[i, d]
                if periodic:
                    delta -= box[d] * np.rint(delta / box[d])
                rij[k, d] = delta
                total += delta * delta
            dist[k] = np.sqrt(total)
    return j, i_of, rij, dist


def neighbour_pairs(position: np.ndarray, radius: float, box: np.ndarray):
    """The pairs (i, j), i != j, |x_j - x_i| <= radius, sorted by i then j, as
    (counts, indptr, i, j, rij, dist). ``box``: periodic lengths, or an empty array; the
    points are then binned wrapped into it, and rij is the minimum image."""
    binned = position if len(box) == 0 else wrapped(position, box)
    _, _, count, _, order, start = _grid(binned, radius, box)
    args = (order, start, count, binned, binned[order], box, radius)
    empty = np.empty(0, dtype=np.int64)
    bound_offset = np.zeros(len(position) + 1, dtype=np.int64)
    np.cumsum(_scan(*args, empty, empty, False), out=bound_offset[1:])
    scratch = np.empty(bound_offset[-1], dtype=np.int64)
    found = _scan(*args, bound_offset, scratch, True)
    indptr = np.zeros(len(position) + 1, dtype=np.int64)
    np.cumsum(found, out=indptr[1:])
    j, i, rij, dist = _packed_pairs(indptr, bound_offset, scratch, position, box)
    return found, indptr, i, j, rij, dist


def wrapped(position: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Positions brought into [0, box) per axis. np.mod alone can return box itself for a
    tiny negative coordinate (round-off)."""
    inside = np.mod(position, box)
    return np.where(inside >= box, 0.0, inside)
