"""The per-particle loops of the Lind shifting (strategies/shifting.py holds the method and its
equations): the displacement with its free-surface correction and cap, the linear
least-squares velocity gradient, and the Taylor correction of the velocity.

Each particle reads its own pairs at the current positions and writes only its own rows,
so the results do not depend on the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import DIM, per_particle
from .weights import WENDLAND, weight_slope, weight_value

CHUNK = 256
"""Particles per task of the parallel loops: each task allocates its scratch arrays once."""

TINY = np.finfo(np.float64).tiny


@njit(cache=True, inline="always")
def _separation(position, i, j, box, out, dim):
    """out = x_j - x_i (minimum image in a periodic box); returns |x_j - x_i|."""
    total = 0.0
    for d in range(dim):
        delta = position[j, d] - position[i, d]
        if len(box) > 0:
            delta -= box[d] * np.rint(delta / box[d])
        out[d] = delta
        total += delta * delta
    return np.sqrt(total)


@njit(cache=True, inline="always")
def _symmetric_inverse(M, inverse, dim):
    """inverse = M^-1 of the symmetric 1x1, 2x2 or 3x3 matrix M (its upper triangle is read)
    by the adjugate over the determinant; returns det M (inverse is not written when it is
    zero)."""
    if dim == 1:
        det = M[0, 0]
        if det != 0.0:
            inverse[0, 0] = 1.0 / det
        return det
    if dim == 2:
        det = M[0, 0] * M[1, 1] - M[0, 1] * M[0, 1]
        if det != 0.0:
            inverse[0, 0], inverse[1, 1] = M[1, 1] / det, M[0, 0] / det
            inverse[0, 1] = inverse[1, 0] = -M[0, 1] / det
        return det
    c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[1, 2]
    c01 = M[0, 2] * M[1, 2] - M[0, 1] * M[2, 2]
    c02 = M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]
    det = M[0, 0] * c00 + M[0, 1] * c01 + M[0, 2] * c02
    if det != 0.0:
        inverse[0, 0], inverse[1, 1] = c00 / det, (M[0, 0] * M[2, 2] - M[0, 2] * M[0, 2]) / det
        inverse[2, 2] = (M[0, 0] * M[1, 1] - M[0, 1] * M[0, 1]) / det
        inverse[0, 1] = inverse[1, 0] = c01 / det
        inverse[0, 2] = inverse[2, 0] = c02 / det
        inverse[1, 2] = inverse[2, 1] = (M[0, 1] * M[0, 2] - M[0, 0] * M[1, 2]) / det
    return det


@njit(cache=True, inline="always")
def _gradient_at(i, indptr, j, position, velocity, fluid, box, radius, rij, moment, rhs,
                 inverse, gradient, dim):
    """gradient[k, d] = du_k/dx_d at particle i: the linear least-squares fit of u over its
    fluid neighbours with the Wendland weight; zero where the moment matrix is singular
    (|det| <= 1e-8 trace^d); by the inverse of the symmetric moment matrix, which passes the
    guard only well conditioned. rij, moment, rhs, inverse: scratch."""
    moment[:, :] = 0.0
    rhs[:, :] = 0.0
    for k in range(indptr[i], indptr[i + 1]):
        q = j[k]
        if fluid[q]:
            dist = _separation(position, i, q, box, rij, dim)
            _add_to_fit(i, q, velocity, rij, dist, radius, moment, rhs, dim)
    _gradient_from(moment, rhs, inverse, gradient, dim)


@njit(cache=True, inline="always")
def _add_to_fit(i, q, velocity, rij, dist, radius, moment, rhs, dim):
    """Add neighbour q (rij = x_q - x_i, at distance dist) to the moments of the velocity
    fit at i: moment[a, b] += w rij_a rij_b, rhs[k, d] += w du_k rij_d."""
    w = weight_value(WENDLAND, 0.0, dist, radius)
    for a in range(dim):
        wr = w * rij[a]
        for b in range(a, dim):
            moment[a, b] += wr * rij[b]
        for c in range(dim):
            rhs[c, a] += (velocity[q, c] - velocity[i, c]) * wr


@njit(cache=True, inline="always")
def _gradient_from(moment, rhs, inverse, gradient, dim):
    """The gradient of the fit from its moments (_gradient_at); zero where the moment
    matrix fails the singularity guard."""
    trace = 0.0
    for a in range(dim):
        trace += moment[a, a]
    scale = max(trace**dim, TINY)
    det = _symmetric_inverse(moment, inverse, dim)
    good = abs(det) > 1e-8 * scale
    for c in range(dim):
        for a in range(dim):
            total = 0.0
            if good:
                for b in range(dim):
                    total += rhs[c, b] * inverse[b, a]
            gradient[c, a] = total


@per_particle(dimension_of=2)
def velocity_gradients(indptr, j, position, velocity, fluid, box, radius):
    """grad u of every particle, (n, d, d) with [i, k, d] = du_k/dx_d (_gradient_at)."""
    n, dim = position.shape[0], DIM
    out = np.zeros((n, dim, dim))
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        rij, moment = np.empty(dim), np.empty((dim, dim))
        rhs, inverse = np.empty((dim, dim)), np.empty((dim, dim))
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            _gradient_at(i, indptr, j, position, velocity, fluid, box, radius, rij, moment,
                         rhs, inverse, out[i], dim)
    return out


@per_particle(dimension_of=2)
def lind_shift(indptr, j, position, velocity, surface, fluid, box, radius, l0, coefficient,
               cap):
    """The shift delta r and the carried velocity u + (delta r . grad) u of every particle
    (shifting.LindShifting: delta r = -coefficient h^2 grad C, h = radius / 2, with the
    free-surface correction and the cap ``cap`` on |delta r|); solid particles keep
    delta r = 0 and their velocity. Returns (delta, velocity)."""
    n, dim = position.shape[0], DIM
    h = radius / 2.0
    norm = 7.0 / (4.0 * np.pi * h**2) if dim == 2 else 21.0 / (16.0 * np.pi * h**3)
    volume_slope = norm * l0**dim
    delta = np.zeros((n, dim))
    carried = velocity.copy()
    for chunk in prange((n + CHUNK - 1) // CHUNK):
        rij, grad_c = np.empty(dim), np.empty(dim)
        moment, rhs = np.empty((dim, dim)), np.empty((dim, dim))
        inverse, gradient = np.empty((dim, dim)), np.empty((dim, dim))
        for i in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            if not fluid[i]:
                continue
            grad_c[:] = 0.0
            moment[:, :] = 0.0
            rhs[:, :] = 0.0
            near = surface[i]
            # One pass over the pairs for the concentration gradient and the velocity fit.
            for k in range(indptr[i], indptr[i + 1]):
                q = j[k]
                dist = _separation(position, i, q, box, rij, dim)
                near = near or surface[q]
                if dist > 0.0:
                    slope = -weight_slope(WENDLAND, 0.0, dist, radius)  # >= 0
                    for d in range(dim):
                        grad_c[d] += volume_slope * slope * rij[d] / dist
                if fluid[q]:
                    _add_to_fit(i, q, velocity, rij, dist, radius, moment, rhs, dim)
            size = 0.0
            for d in range(dim):
                size += grad_c[d] * grad_c[d]
            size = np.sqrt(size)
            along = 0.0
            for d in range(dim):
                delta[i, d] = -coefficient * h * h * grad_c[d]
                if size > 0.0:
                    along += delta[i, d] * grad_c[d] / size
            if near and size > 0.0:
                for d in range(dim):
                    delta[i, d] -= along * grad_c[d] / size
            length = 0.0
            for d in range(dim):
                length += delta[i, d] * delta[i, d]
            length = np.sqrt(length)
            if length > cap:
                for d in range(dim):
                    delta[i, d] *= cap / length
            _gradient_from(moment, rhs, inverse, gradient, dim)
            for c in range(dim):
                total = 0.0
                for d in range(dim):
                    total += delta[i, d] * gradient[c, d]
                carried[i, c] = velocity[i, c] + total
    return delta, carried
