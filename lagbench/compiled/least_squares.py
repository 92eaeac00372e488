"""Weighted least-squares fits, one small moment system per particle
(strategies/approximation/mls.py holds the method and its equations)."""

from __future__ import annotations

import functools

import numpy as np
from numba import njit, prange

from . import DIM, per_particle


@njit(cache=True, inline="always")
def monomial_row(xi, recipe, out, row, m) -> None:
    """out[row, a] = out[row, recipe[a, 0]] * xi[row, recipe[a, 1]] for the m monomials of
    ``recipe``: each monomial is a lower one times a coordinate (``out[row, 0] = 1``), one
    product per monomial. (Rows are indexed, not passed as views: a view costs a reference
    count.)"""
    out[row, 0] = 1.0
    for a in range(1, m):
        out[row, a] = out[row, recipe[a, 0]] * xi[row, recipe[a, 1]]


@per_particle
def monomial_table(xi: np.ndarray, recipe: np.ndarray) -> np.ndarray:
    """P(xi) for every row of xi, one column per row of ``recipe``."""
    out = np.empty((xi.shape[0], recipe.shape[0]))
    for p in prange(xi.shape[0]):
        monomial_row(xi, recipe, out, p, recipe.shape[0])
    return out


@njit(cache=True, inline="always")
def conditioned_inverse(A, rcond, work, inverse, m) -> bool:
    """Invert the symmetric positive semi-definite m x m matrix A into ``inverse`` by its
    Cholesky factor (``work``: scratch of A's shape); False (and a zero inverse) when A is
    not numerically positive definite or its 1-norm reciprocal condition number
    1 / (|A|_1 |A^-1|_1) is not above ``rcond``. (m is an argument so that a caller
    compiled for one size, :func:`fitter`, makes it a constant.)"""
    inverse[:, :] = 0.0
    for col in range(m):  # work = L, A = L L^T
        total = A[col, col]
        for k in range(col):
            total -= work[col, k] * work[col, k]
        if not total > 0.0:
            return False
        pivot = np.sqrt(total)
        work[col, col] = pivot
        for row in range(col + 1, m):
            total = A[row, col]
            for k in range(col):
                total -= work[row, k] * work[col, k]
            work[row, col] = total / pivot
    # Column e of A^-1 from L y = e_e (y is zero above row e), then L^T x = y; A^-1 is
    # symmetric, so only its rows from e on are solved for and mirrored.
    for e in range(m):
        for row in range(e, m):
            total = 1.0 if row == e else 0.0
            for k in range(e, row):
                total -= work[row, k] * inverse[k, e]
            inverse[row, e] = total / work[row, row]
        for row in range(m - 1, e - 1, -1):
            total = inverse[row, e]
            for k in range(row + 1, m):
                total -= work[k, row] * inverse[k, e]
            inverse[row, e] = total / work[row, row]
    for e in range(m):
        for row in range(e + 1, m):
            inverse[e, row] = inverse[row, e]
    ratio = 1.0 / (_one_norm(A, m) * _one_norm(inverse, m))
    if not (np.isfinite(ratio) and ratio > rcond):
        inverse[:, :] = 0.0
        return False
    return True


@njit(cache=True, inline="always")
def _one_norm(M: np.ndarray, m) -> float:
    largest = 0.0
    for c in range(m):
        total = 0.0
        for r in range(m):
            total += abs(M[r, c])
        largest = max(largest, total)
    return largest


CHUNK = 256
"""Particles per task of the parallel fit: each task allocates its scratch arrays once."""


def fit_clouds(indptr, rij, w, h, w0, recipe, targets, rcond, keep_inverse):
    """Moments A_i = w0 e0 e0^T + sum_j w_ij P_j P_j^T of every cloud with at least as many
    points (itself included) as monomials, their conditioned inverses, and the operator
    coefficients w_ij P_j^T A_i^-1 T of every pair (T: ``targets``, one column per operator:
    the value, the d derivatives and, if T has a column more, the Laplacian).

    Returns (valid, value_self, value, grad, lap, inverse): the coefficients by operator,
    (npairs,), (npairs, d) and (npairs,) (zero without a Laplacian column); ``inverse`` is
    (n, m, m) when ``keep_inverse`` (the moving least squares needs it), else empty; pairs of
    clouds that were not fitted get zero coefficients.
    """
    return fitter(recipe.shape[0])(indptr, rij, w, h, w0, recipe, targets, rcond, keep_inverse)


@functools.cache
def fitter(m: int):
    """:func:`fit_clouds` and :func:`conditioned_inverse` compiled for a base of ``m``
    monomials. A literal size lets the compiler unroll the loops over the base (the moments,
    the Cholesky factor, the coefficients), which halves a fit against loops whose bounds
    are read at run time; Numba's cache keeps one build per size."""

    def fit(indptr, rij, w, h, w0, recipe, targets, rcond, keep_inverse):
        n, dim = len(indptr) - 1, DIM
        width = targets.shape[1]
        valid = np.zeros(n, dtype=np.bool_)
        value_self = np.zeros(n)
        value, grad, lap = np.zeros(len(w)), np.zeros((len(w), dim)), np.zeros(len(w))
        inverse = np.zeros((n if keep_inverse else 0, m, m))
        largest = 0
        for i in range(n):
            largest = max(largest, indptr[i + 1] - indptr[i])
        for chunk in prange((n + CHUNK - 1) // CHUNK):
            # One block for the three m x m matrices, so the compiler can tell that they do
            # not overlap, as separate arrays might: about 6 % off the fit.
            scratch = np.empty((3, m, m))
            A, work, inv = scratch[0], scratch[1], scratch[2]
            G = np.empty((m, width))
            P = np.empty((largest, m))  # the cloud's monomials, one row per pair
            xi = np.empty((largest, dim))
            for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
                start, stop = indptr[i], indptr[i + 1]
                count = stop - start
                if count + 1 < m:
                    continue
                for k in range(count):
                    for d in range(dim):  # one division per axis, not per monomial
                        xi[k, d] = rij[start + k, d] / h
                    monomial_row(xi, recipe, P, k, m)
                # One pass over the cloud, each moment still summed in pair order: its
                # m (m + 1) / 2 sums are independent, so their additions overlap, where a
                # loop per moment would wait on each one.
                for a in range(m):
                    for b in range(a, m):
                        A[a, b] = 0.0
                for k in range(count):
                    for a in range(m):
                        weighted = w[start + k] * P[k, a]
                        for b in range(a, m):
                            A[a, b] += weighted * P[k, b]
                for a in range(m):
                    for b in range(a + 1, m):
                        A[b, a] = A[a, b]
                A[0, 0] += w0
                if not conditioned_inverse(A, rcond, work, inv, m):
                    continue
                valid[i] = True
                value_self[i] = w0 * inv[0, 0]
                if keep_inverse:
                    inverse[i] = inv
                    continue
                for a in range(m):
                    for c in range(width):
                        total = 0.0
                        for b in range(m):
                            total += inv[a, b] * targets[b, c]
                        G[a, c] = total
                for k in range(count):
                    weight = w[start + k]
                    total = 0.0
                    for a in range(m):
                        total += P[k, a] * G[a, 0]
                    value[start + k] = weight * total
                    for d in range(dim):
                        total = 0.0
                        for a in range(m):
                            total += P[k, a] * G[a, d + 1]
                        grad[start + k, d] = weight * total
                    if width > dim + 1:
                        total = 0.0
                        for a in range(m):
                            total += P[k, a] * G[a, dim + 1]
                        lap[start + k] = weight * total
        return valid, value_self, value, grad, lap, inverse

    fit.__qualname__ = f"fit_clouds_{m}"
    return per_particle(fit, dimension_of=1)
