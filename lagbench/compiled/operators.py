"""The pair loops of the discrete operators: applying pair coefficients to a field
(strategies/approximation/operators.py) and building the kernel family's coefficients
(strategies/approximation/kernel.py holds their equations).

Every particle sums its own pairs in pair order and writes its own rows, so the results do
not depend on the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import DIM, per_particle
from .weights import weight_slope, weight_value


@per_particle
def value_rows(indptr, j, value, value_self, f):
    """out[i] = value_self[i] f[i] + sum_k value[k] f[j[k]] over the pairs k of i."""
    n = len(indptr) - 1
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            total += value[k] * f[j[k]]
        out[i] = value_self[i] * f[i] + total
    return out


@per_particle
def gradient_rows(indptr, j, grad, f, reference):
    """out[i, d] = sum_k grad[k, d] (f[j[k]] - reference[i]) over the pairs k of i."""
    n, dim = len(indptr) - 1, grad.shape[1]
    out = np.zeros((n, dim))
    for i in prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            diff = f[j[k]] - reference[i]
            for d in range(dim):
                out[i, d] += grad[k, d] * diff
    return out


@per_particle
def laplacian_rows(indptr, j, lap, f):
    """out[i] = sum_k lap[k] (f[j[k]] - f[i]) over the pairs k of i."""
    n = len(indptr) - 1
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            total += lap[k] * (f[j[k]] - f[i])
        out[i] = total
    return out


@per_particle
def divergence_rows(indptr, j, grad, v):
    """out[i] = sum_k grad[k] . (v[j[k]] - v[i]) over the pairs k of i."""
    n, dim = len(indptr) - 1, grad.shape[1]
    out = np.empty(n)
    for i in prange(n):
        total = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            dot = 0.0
            for d in range(dim):
                dot += grad[k, d] * (v[j[k], d] - v[i, d])
            total += dot
        out[i] = total
    return out


@njit(cache=True, inline="always")
def _cloud_weights(start, stop, dist, radius, kind, parameter, out):
    """out[k] = w(dist[k]) of the weight ``kind`` for the pairs start:stop; returns their
    sum, in pair order."""
    total = 0.0
    for k in range(start, stop):
        out[k] = weight_value(kind, parameter, dist[k], radius)
        total += out[k]
    return total


@per_particle(dimension_of=1)
def mps_coefficients(indptr, rij, dist, radius, kind, parameter, n0, lam):
    """The MPS kernel operators (approximation.kernel.KernelMPS) of every pair, w the weight
    ``kind`` evaluated in the loop: (value, value_self, grad, lap, total), total the number
    density sum_j w_ij of each particle."""
    n, dim = len(indptr) - 1, DIM
    value, lap = np.empty(len(dist)), np.empty(len(dist))
    grad = np.empty((len(dist), dim))
    value_self, total = np.empty(n), np.empty(n)
    floor = 1e-12 * radius
    for i in prange(n):
        start, stop = indptr[i], indptr[i + 1]
        density = _cloud_weights(start, stop, dist, radius, kind, parameter, value)
        total[i] = density
        value_self[i] = 0.0 if density > 0.0 else 1.0
        safe = density if density > 0.0 else 1.0
        for k in range(start, stop):
            w = value[k]
            r = max(dist[k], floor)
            scaled = w / (r * r)
            for d in range(dim):
                grad[k, d] = (dim / n0) * scaled * rij[k, d]
            lap[k] = (2.0 * dim / (lam * n0)) * w
            value[k] = w / safe
    return value, value_self, grad, lap, total


@per_particle
def sph_coefficients(indptr, rij, dist, radius, kind, parameter, volume, w0):
    """The SPH kernel operators (approximation.kernel.KernelSPH) of every pair, w and w'
    of the weight ``kind`` evaluated in the loop: (value, value_self, grad, lap)."""
    n, dim = len(indptr) - 1, rij.shape[1]
    value, lap = np.empty(len(dist)), np.empty(len(dist))
    grad = np.empty((len(dist), dim))
    value_self = np.empty(n)
    floor = 1e-12 * radius
    for i in prange(n):
        start, stop = indptr[i], indptr[i + 1]
        total = _cloud_weights(start, stop, dist, radius, kind, parameter, value) + w0
        value_self[i] = w0 / total
        for k in range(start, stop):
            r = max(dist[k], floor)
            # -w'(r) / r >= 0 for a non-increasing kernel: the Laplacian row is an M-matrix row.
            radial = -volume * weight_slope(kind, parameter, r, radius) / r
            for d in range(dim):
                grad[k, d] = radial * rij[k, d]
            lap[k] = 2.0 * radial
            value[k] = value[k] / total
    return value, value_self, grad, lap
