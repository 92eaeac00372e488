"""The sensors' pressure readings at points on a wall (scenes/sensors.py holds the methods).

The linear fit: one pass per point over the fluid particles near the points accumulates
the Shepard sums and the normal equations of the weighted linear fit; the fit is read where
its normal matrix is well conditioned. The kernel reading: the Shepard average alone, of
the pressures clipped at zero. The sums run in particle order, serially: a sensor reads a
few points.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .weights import WENDLAND, weight_value


@njit(cache=True)
def _near_points(points, position, fluid, radius):
    """The fluid particles in the points' bounding box grown by ``radius``, in particle
    order, and their count: no other particle is within the radius of a point, so sums over
    them are those over every particle, at the cost of one pass over the particles instead
    of one per point."""
    dim = points.shape[1]
    low, high = np.empty(dim), np.empty(dim)
    for a in range(dim):
        low[a], high[a] = points[:, a].min() - radius, points[:, a].max() + radius
    candidates = np.empty(len(position), dtype=np.int64)
    count = 0
    for m in range(len(position)):
        inside = fluid[m]
        for a in range(dim):
            inside = inside and low[a] <= position[m, a] <= high[a]
        if inside:
            candidates[count] = m
            count += 1
    return candidates, count


@njit(cache=True, inline="always")
def _weight(position, m, points, k, radius):
    """The Wendland C2 weight of |x_m - point_k| for the support ``radius`` (0 beyond it)."""
    squared = 0.0
    for a in range(points.shape[1]):
        offset = position[m, a] - points[k, a]
        squared += offset * offset
    distance = np.sqrt(squared)
    return weight_value(WENDLAND, 0.0, distance, radius) if distance < radius else 0.0


@njit(cache=True)
def kernel_average_at(points, position, pressure, fluid, support):
    """Per point: the Shepard average sum_j max(p_j, 0) W_j / sum_j W_j over the fluid
    particles closer than ``support``, W the Wendland C2 weight of support ``support`` (all
    particles carry the same volume, so the volumes cancel); 0 with no fluid particle that
    close (a dry point)."""
    out = np.zeros(points.shape[0])
    if points.shape[0] == 0:
        return out
    candidates, count = _near_points(points, position, fluid, support)
    for k in range(points.shape[0]):
        weights = weighted = 0.0
        for c in range(count):
            m = candidates[c]
            w = _weight(position, m, points, k, support)
            weights += w
            weighted += w * max(pressure[m], 0.0)
        if weights > 0.0:
            out[k] = weighted / weights
    return out


@njit(cache=True)
def reconstruct_at(points, position, pressure, fluid, radius, condition_limit):
    """Per point: 0 with no fluid particle closer than ``radius``; else the weighted linear
    fit's value at the point where at least three particles are near and the fit's normal
    matrix has a condition number below ``condition_limit``, else the Shepard average.
    Wendland C2 weights of the distance."""
    n_points, dim = points.shape
    out = np.zeros(n_points)
    if n_points == 0:
        return out
    basis = np.empty(dim + 1)
    candidates, count = _near_points(points, position, fluid, radius)
    for k in range(n_points):
        normal = np.zeros((dim + 1, dim + 1))
        rhs = np.zeros(dim + 1)
        weights = weighted = 0.0
        near = 0
        for c in range(count):
            m = candidates[c]
            w = _weight(position, m, points, k, radius)
            if w == 0.0:
                continue
            weights += w
            weighted += w * pressure[m]
            near += 1
            basis[0] = 1.0
            for a in range(dim):
                basis[a + 1] = (position[m, a] - points[k, a]) / radius
            for a in range(dim + 1):
                rhs[a] += w * pressure[m] * basis[a]
                for b in range(dim + 1):
                    normal[a, b] += w * basis[a] * basis[b]
        if near == 0:
            continue
        out[k] = weighted / weights
        if near >= 3 and np.linalg.cond(normal) < condition_limit:
            out[k] = np.linalg.solve(normal, rhs)[0]
    return out
