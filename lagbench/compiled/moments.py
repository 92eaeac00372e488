"""Per-particle moment matrices of a cloud and their smallest eigenvalue in closed form
(strategies/laplacian/moment.py holds the moment test that reads them)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import per_particle
from .weights import weight_value

CHUNK = 256
"""Particles per task of the parallel loop: each task allocates its scratch matrix once."""


@njit(cache=True)
def smallest_eigenvalue(M) -> float:
    """The smallest eigenvalue of the symmetric 1x1, 2x2 or 3x3 matrix M, in closed form:
    the 2x2 one as mean - radius of its eigenvalue circle; the 3x3 one by the trigonometric
    solution of the characteristic cubic (Smith 1961), the diagonal's least entry when M is
    diagonal.

    References
    ----------
    .. [1] Smith, O. K. (1961). Eigenvalues of a symmetric 3 x 3 matrix. Communications of
       the ACM 4, 168.
    """
    dim = M.shape[0]
    if dim == 1:
        return M[0, 0]
    if dim == 2:
        mean = 0.5 * (M[0, 0] + M[1, 1])
        half = 0.5 * (M[0, 0] - M[1, 1])
        return mean - np.sqrt(half * half + M[0, 1] * M[0, 1])
    off = M[0, 1] * M[0, 1] + M[0, 2] * M[0, 2] + M[1, 2] * M[1, 2]
    if off == 0.0:
        return min(M[0, 0], min(M[1, 1], M[2, 2]))
    q = (M[0, 0] + M[1, 1] + M[2, 2]) / 3.0
    a, b, c = M[0, 0] - q, M[1, 1] - q, M[2, 2] - q
    p = np.sqrt((a * a + b * b + c * c + 2.0 * off) / 6.0)
    # det(B) / 2 with B = (M - q I) / p: cos(3 phi) of the cubic's trigonometric form.
    det = (a * (b * c - M[1, 2] * M[1, 2]) - M[0, 1] * (M[0, 1] * c - M[1, 2] * M[0, 2])
           + M[0, 2] * (M[0, 1] * M[1, 2] - b * M[0, 2]))
    half_det = min(1.0, max(-1.0, det / (2.0 * p * p * p)))
    phi = np.arccos(half_det) / 3.0
    return q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)


@per_particle
def smallest_moment_eigenvalues(indptr, rij, dist, radius, kind, parameter):
    """lambda_min(sum_j w(r_ij) r_ij r_ij^T) of every particle, w the weight ``kind``
    (compiled/weights.py) of radius ``radius``."""
    n, dim = len(indptr) - 1, rij.shape[1]
    out = np.empty(n)
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        M = np.empty((dim, dim))
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            M[:, :] = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                w = weight_value(kind, parameter, dist[k], radius)
                for a in range(dim):
                    for b in range(a, dim):
                        M[a, b] += w * rij[k, a] * rij[k, b]
            for a in range(dim):
                for b in range(a):
                    M[a, b] = M[b, a]
            out[i] = smallest_eigenvalue(M)
    return out
