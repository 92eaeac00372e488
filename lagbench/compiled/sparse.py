"""Sparse-matrix loops of the pressure assembly (pressure.py holds the system it builds)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def csr_from_triplets(rows, cols, vals, n):
    """The CSR arrays (indptr, indices, data) of the n x n matrix with entries vals at
    (rows, cols): rows in order, columns sorted in each row, duplicates summed."""
    indptr = np.zeros(n + 1, dtype=np.int64)
    for k in range(len(rows)):
        indptr[rows[k] + 1] += 1
    for r in range(n):
        indptr[r + 1] += indptr[r]
    slot = indptr[:-1].copy()
    indices = np.empty(len(rows), dtype=np.int64)
    data = np.empty(len(rows))
    for k in range(len(rows)):
        at = slot[rows[k]]
        indices[at], data[at] = cols[k], vals[k]
        slot[rows[k]] += 1
    # Insertion sort of each row by column (a dozen entries), summing duplicates; entries
    # of equal column keep their triplet order, so the sum does not depend on the sort.
    out = 0
    start = 0
    for r in range(n):
        stop = indptr[r + 1]
        for k in range(start + 1, stop):
            c, v = indices[k], data[k]
            m = k - 1
            while m >= start and indices[m] > c:
                indices[m + 1], data[m + 1] = indices[m], data[m]
                m -= 1
            indices[m + 1], data[m + 1] = c, v
        row_start = out
        for k in range(start, stop):
            if out > row_start and indices[out - 1] == indices[k]:
                data[out - 1] += data[k]
            else:
                indices[out], data[out] = indices[k], data[k]
                out += 1
        start = stop
        indptr[r + 1] = out
    return indptr, indices[:out].copy(), data[:out].copy()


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


@njit(cache=True)
def pressure_matrix(st_row, st_col, st_offdiag, st_diag, laplacian_rows, extra_rows,
                    extra_col_row, extra_col, extra_coef, extra_rhs, source, scale, alpha,
                    extra_scale):
    """CSR arrays, right-hand side and unknowns of K p = b (pressure.assemble): Laplacian
    rows -scale (offdiag, diag) + alpha on the diagonal, wall-model rows extra_scale
    (p_r - sum coef p_col); entries in columns outside the system are dropped."""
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
    indptr, indices, data = csr_from_triplets(rows[:at], cols[:at], vals[:at], len(unknowns))
    return indptr, indices, data, rhs, unknowns
