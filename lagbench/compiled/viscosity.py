"""The per-particle loop of the viscous term (strategies/viscosity.py holds the method and
its equation): each fluid particle sums the Morris pair terms of its fluid neighbours.

Each particle reads its own pairs, in pair order, and writes only its own row, so the
result does not depend on the thread count.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from . import DIM, per_particle
from .weights import WENDLAND, weight_slope


@per_particle(dimension_of=2)
def morris_sums(indptr, j, velocity, fluid, dist, radius, scale, eta):
    """sum_j scale w'(r_ij) r_ij / (r_ij^2 + eta^2) (u_i - u_j) over the fluid pairs of each
    fluid particle (zero rows for solids); w the Wendland C2 function of support radius."""
    out = np.zeros((len(indptr) - 1, DIM))
    for i in prange(len(indptr) - 1):
        if not fluid[i]:
            continue
        for k in range(indptr[i], indptr[i + 1]):
            other = j[k]
            if not fluid[other] or other == i:
                continue
            r = dist[k]
            coefficient = scale * weight_slope(WENDLAND, 0.0, r, radius) * r / (r * r + eta * eta)
            for d in range(DIM):
                out[i, d] += coefficient * (velocity[i, d] - velocity[other, d])
    return out
