"""The sensors' pressure reconstruction at points on a wall (scenes/sensors.py holds the method).

One pass per point over the fluid particles near the points accumulates the Shepard sums
and the normal equations of the weighted linear fit; the fit is read where its normal
matrix is well conditioned. The sums run in particle order, serially: a sensor reads a
few points.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .weights import WENDLAND, weight_value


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
    # The fluid particles in the points' bounding box grown by the radius, in particle
    # order: no other particle is within the radius of a point, so the sums are those over
    # every particle, at the cost of one pass over the particles instead of one per point.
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
    for k in range(n_points):
        normal = np.zeros((dim + 1, dim + 1))
        rhs = np.zeros(dim + 1)
        weights = weighted = 0.0
        near = 0
        for c in range(count):
            m = candidates[c]
            squared = 0.0
            for a in range(dim):
                offset = position[m, a] - points[k, a]
                squared += offset * offset
            distance = np.sqrt(squared)
            if not distance < radius:
                continue
            w = weight_value(WENDLAND, 0.0, distance, radius)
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
