"""Sparse-matrix loops of the pressure assembly
(strategies/pressure/equations.py holds the system it builds)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import per_particle


def csr_from_triplets(rows, cols, vals, n):
    """The CSR arrays (indptr, indices, data) of the n x n matrix with entries vals at
    (rows, cols): rows in order, columns sorted in each row, duplicates summed. Entries of
    equal column keep their triplet order, so their sum does not depend on the sort."""
    indptr, indices, data = _bucketed(rows, cols, vals, n)
    length = _sorted_rows(indptr, indices, data)
    if length.sum() == len(rows):  # no duplicates: nothing to pack
        return indptr, indices, data
    return _packed(indptr, indices, data, length)


@njit(cache=True)
def _bucketed(rows, cols, vals, n):
    """The triplets grouped by row (a counting sort, stable): (indptr, indices, data)."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for k in range(len(rows)):
        indptr[rows[k] + 1] += 1
    for r in range(n):
        indptr[r + 1] += indptr[r]
    slot = indptr[:-1].copy()
    indices = np.empty(len(rows), dtype=np.int64)
    data = np.empty(len(rows))
    # The triplets come in runs of one row (a stencil row, then the next): the next slot of
    # the current run stays in a register instead of a store and a load per entry.
    previous, at = -1, 0
    for k in range(len(rows)):
        if rows[k] != previous:
            if previous >= 0:
                slot[previous] = at
            previous = rows[k]
            at = slot[previous]
        indices[at], data[at] = cols[k], vals[k]
        at += 1
    return indptr, indices, data


@per_particle
def _sorted_rows(indptr, indices, data):
    """Each row sorted by column in place (insertion sort: a dozen entries), duplicates
    summed into its first entries; returns each row's entry count."""
    n = len(indptr) - 1
    length = np.empty(n, dtype=np.int64)
    for r in prange(n):
        start, stop = indptr[r], indptr[r + 1]
        for k in range(start + 1, stop):
            c, v = indices[k], data[k]
            m = k - 1
            while m >= start and indices[m] > c:
                indices[m + 1], data[m + 1] = indices[m], data[m]
                m -= 1
            indices[m + 1], data[m + 1] = c, v
        out = start
        for k in range(start, stop):
            if out > start and indices[out - 1] == indices[k]:
                data[out - 1] += data[k]
            else:
                indices[out], data[out] = indices[k], data[k]
                out += 1
        length[r] = out - start
    return length


@per_particle
def _packed(indptr, indices, data, length):
    """The first length[r] entries of every row, packed one row after the other."""
    n = len(indptr) - 1
    packed = np.zeros(n + 1, dtype=np.int64)
    for r in range(n):
        packed[r + 1] = packed[r] + length[r]
    out_indices, out_data = np.empty(packed[n], dtype=np.int64), np.empty(packed[n])
    for r in prange(n):
        for k in range(length[r]):
            out_indices[packed[r] + k] = indices[indptr[r] + k]
            out_data[packed[r] + k] = data[indptr[r] + k]
    return packed, out_indices, out_data


@njit(cache=True)
def merged_entries(base_row, base_col, base_val, other_row, other_col, other_val, use_other):
    """The entries (row, col, val) of ``base`` in rows where ``use_other`` is false, then
    those of ``other`` in rows where it is true, each in its own order."""
    count = 0
    for k in range(len(base_row)):
        count += not use_other[base_row[k]]
    for k in range(len(other_row)):
        count += use_other[other_row[k]]
    row, col = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    val = np.empty(count)
    at = 0
    for k in range(len(base_row)):
        if not use_other[base_row[k]]:
            row[at], col[at], val[at] = base_row[k], base_col[k], base_val[k]
            at += 1
    for k in range(len(other_row)):
        if use_other[other_row[k]]:
            row[at], col[at], val[at] = other_row[k], other_col[k], other_val[k]
            at += 1
    return row, col, val


@njit(cache=True)
def _root(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True)
def anchored(indptr, indices, data, alpha):
    """Per unknown: whether its connected group (entries as undirected edges) holds a row
    whose sum exceeds alpha (a row that reaches a Dirichlet particle), by union-find."""
    n = len(indptr) - 1
    parent = np.arange(n)
    anchored_row = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        total, diagonal = 0.0, 0.0
        a = _root(parent, i)  # the root of i's group, kept through the row's unions
        for k in range(indptr[i], indptr[i + 1]):
            total += data[k]
            if indices[k] == i:
                diagonal = data[k]
            b = _root(parent, indices[k])
            if a != b:
                parent[max(a, b)] = min(a, b)
                a = min(a, b)
        anchored_row[i] = total > alpha + 1e-9 * abs(diagonal)
    group = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if anchored_row[i]:
            group[_root(parent, i)] = True
    keep = np.empty(n, dtype=np.bool_)
    for i in range(n):
        keep[i] = group[_root(parent, i)]
    return keep


def pressure_matrix(st_row, st_col, st_offdiag, st_diag, laplacian_rows, extra_rows,
                    extra_col_row, extra_col, extra_coef, extra_rhs, source, scale, alpha,
                    extra_scale):
    """CSR arrays, right-hand side and unknowns of K p = b (pressure.assemble): Laplacian
    rows -scale (offdiag, diag) + alpha on the diagonal, wall-model rows extra_scale
    (p_r - sum coef p_col); entries in columns outside the system are dropped."""
    rows, cols, vals, rhs, unknowns = _pressure_triplets(
        st_row, st_col, st_offdiag, st_diag, laplacian_rows, extra_rows, extra_col_row,
        extra_col, extra_coef, extra_rhs, source, scale, alpha, extra_scale,
    )
    indptr, indices, data = csr_from_triplets(rows, cols, vals, len(unknowns))
    return indptr, indices, data, rhs, unknowns


@njit(cache=True)
def _pressure_triplets(st_row, st_col, st_offdiag, st_diag, laplacian_rows, extra_rows,
                       extra_col_row, extra_col, extra_coef, extra_rhs, source, scale, alpha,
                       extra_scale):
    """The entries of :func:`pressure_matrix` as triplets (rows, cols, vals), with the
    right-hand side and the unknowns."""
    n = len(laplacian_rows)
    in_system = laplacian_rows.copy()
    for r in extra_rows:
        in_system[r] = True
    index = np.full(n, -1, dtype=np.int64)
    unknowns = np.flatnonzero(in_system)
    for u in range(len(unknowns)):
        index[unknowns[u]] = u
    size = len(st_row) + n + 2 * len(extra_rows) + len(extra_col)
    rows, cols = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
    vals = np.empty(size)
    rhs = np.zeros(len(unknowns))
    # The order of the triplets is that of the entries of a row in the sum of duplicates.
    at = 0
    for k in range(len(st_row)):
        if laplacian_rows[st_row[k]] and in_system[st_col[k]]:
            rows[at], cols[at] = index[st_row[k]], index[st_col[k]]
            vals[at] = -scale * st_offdiag[k]
            at += 1
    for i in range(n):
        if laplacian_rows[i]:
            rows[at], cols[at], vals[at] = index[i], index[i], -scale * st_diag[i] + alpha
            rhs[index[i]] = source[i]
            at += 1
    for k in range(len(extra_rows)):
        u = index[extra_rows[k]]
        rows[at], cols[at], vals[at] = u, u, extra_scale
        rhs[u] = extra_scale * extra_rhs[k]
        at += 1
    for k in range(len(extra_col)):
        if in_system[extra_col[k]]:
            rows[at], cols[at] = index[extra_col_row[k]], index[extra_col[k]]
            vals[at] = -extra_scale * extra_coef[k]
            at += 1
    return rows[:at], cols[:at], vals[:at], rhs, unknowns
