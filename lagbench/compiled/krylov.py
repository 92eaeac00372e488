"""BiCGStab preconditioned by an incomplete LU factorisation without fill, ILU(0), on a
CSR matrix (strategies/solver/solvers.py holds the solver strategies that call it).

ILU(0) keeps the sparsity pattern of A: L and U share A's entries, and the factorisation
costs about one sweep over A's rows per off-diagonal entry. BiCGStab is van der Vorst's
(1992), preconditioned on the right as in Saad, Iterative Methods for Sparse Linear
Systems (2003), Algorithm 9.6/7.7. Its recursive residual drifts from the true one, so a
solve that reaches the tolerance on the recursive residual checks the true one and, if it
misses, restarts from where it is. The products with A and the vector updates run on the
threads (one row or entry each), the triangular solves and every dot product serially, in
index order, so the iterates do not depend on the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import per_particle


@njit(cache=True)
def ilu0(indptr, indices, data):
    """The ILU(0) factors of a CSR matrix with sorted column indices, in one array of A's
    pattern (L below the diagonal, with a unit diagonal not stored; U on and above it; one
    scratch entry after them), and the position of each row's diagonal. Returns (factors,
    diagonal, ok): ok is False when a row has no diagonal entry or a zero pivot."""
    n, trash = len(indptr) - 1, len(data)
    factors = np.empty(trash + 1)
    factors[:trash] = data
    diagonal = np.full(n, -1, dtype=np.int64)
    # where[c]: the entry of column c in the current row, or the scratch entry: an update
    # outside the pattern lands there, without a branch the processor would mispredict.
    where = np.full(n, trash, dtype=np.int64)
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == i:
                diagonal[i] = k
        if diagonal[i] < 0:
            return factors, diagonal, False
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            where[indices[k]] = k
        for k in range(indptr[i], diagonal[i]):
            col = indices[k]
            pivot = factors[diagonal[col]]
            if pivot == 0.0:
                return factors, diagonal, False
            factor = factors[k] / pivot
            factors[k] = factor
            for m in range(diagonal[col] + 1, indptr[col + 1]):
                factors[where[indices[m]]] -= factor * factors[m]
        for k in range(indptr[i], indptr[i + 1]):
            where[indices[k]] = trash
        if factors[diagonal[i]] == 0.0:
            return factors, diagonal, False
    return factors, diagonal, True


@njit(cache=True)
def _precondition(indptr, indices, factors, diagonal, rhs, out):
    """out = (LU)^-1 rhs: forward substitution with unit L, then backward with U."""
    n = len(rhs)
    for i in range(n):
        total = rhs[i]
        for k in range(indptr[i], diagonal[i]):
            total -= factors[k] * out[indices[k]]
        out[i] = total
    for i in range(n - 1, -1, -1):
        total = out[i]
        for k in range(diagonal[i] + 1, indptr[i + 1]):
            total -= factors[k] * out[indices[k]]
        out[i] = total / factors[diagonal[i]]


@njit(cache=True, inline="always")
def _multiply(indptr, indices, data, x, out):
    for i in prange(len(out)):
        total = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            total += data[k] * x[indices[k]]
        out[i] = total


@njit(cache=True)
def _dot(a, b):
    total = 0.0
    for k in range(len(a)):
        total += a[k] * b[k]
    return total


@per_particle
def bicgstab_ilu0(indptr, indices, data, rhs, x0, tol, maxiter):
    """Solve A x = rhs from x0 to relative residual ``tol`` (true residual); returns
    (x, iterations, converged). Not converged: no ILU(0) (a zero pivot), a breakdown that
    a restart does not cure, or ``maxiter`` iterations."""
    n = len(rhs)
    x = x0.copy()
    target = tol * np.sqrt(_dot(rhs, rhs))
    factors, diagonal, ok = ilu0(indptr, indices, data)
    if not ok:
        return x, 0, False
    r, r_hat, p, v = np.empty(n), np.empty(n), np.zeros(n), np.zeros(n)
    p_hat, s_hat, t = np.empty(n), np.empty(n), np.empty(n)
    iterations, restarts = 0, 0
    while iterations < maxiter and restarts < 5:
        _multiply(indptr, indices, data, x, r)
        for k in prange(n):
            r[k] = rhs[k] - r[k]
        if np.sqrt(_dot(r, r)) <= target:
            return x, iterations, True
        r_hat[:] = r
        p[:] = 0.0
        v[:] = 0.0
        rho, alpha, omega = 1.0, 1.0, 1.0
        while iterations < maxiter:
            iterations += 1
            rho_next = _dot(r_hat, r)
            if rho_next == 0.0 or omega == 0.0:
                break  # breakdown: restart from the true residual
            beta = (rho_next / rho) * (alpha / omega)
            rho = rho_next
            for k in prange(n):
                p[k] = r[k] + beta * (p[k] - omega * v[k])
            _precondition(indptr, indices, factors, diagonal, p, p_hat)
            _multiply(indptr, indices, data, p_hat, v)
            denominator = _dot(r_hat, v)
            if denominator == 0.0:
                break
            alpha = rho / denominator
            for k in prange(n):
                r[k] -= alpha * v[k]  # r is now s
            if np.sqrt(_dot(r, r)) <= target:
                for k in prange(n):
                    x[k] += alpha * p_hat[k]
                break
            _precondition(indptr, indices, factors, diagonal, r, s_hat)
            _multiply(indptr, indices, data, s_hat, t)
            tt = _dot(t, t)
            omega = _dot(t, r) / tt if tt > 0.0 else 0.0
            for k in prange(n):
                x[k] += alpha * p_hat[k] + omega * s_hat[k]
                r[k] -= omega * t[k]
            if np.sqrt(_dot(r, r)) <= target:
                break
        restarts += 1
    _multiply(indptr, indices, data, x, r)
    for k in range(n):
        r[k] = rhs[k] - r[k]
    return x, iterations, bool(np.sqrt(_dot(r, r)) <= target)
