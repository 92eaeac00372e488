"""The pair loop of the particle collisions (strategies/collisions.py holds the model)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def collision_impulses(i, j, fluid, position, velocity, box, distance, floor, restitution):
    """Velocity changes of the pairs (i, j) closer than ``distance`` and approaching: the
    normal relative velocity times (1 + restitution), shared equally between two fluid
    particles and taken whole by the fluid one against a solid. Distances are floored at
    ``floor``; ``box``: periodic lengths (minimum image) or empty. Returns (du, hits)."""
    dim = position.shape[1]
    du = np.zeros_like(velocity)
    normal = np.empty(dim)
    hits = 0
    for k in range(len(i)):
        a, b = i[k], j[k]
        if not (fluid[a] or fluid[b]):
            continue
        total = 0.0
        for d in range(dim):
            delta = position[b, d] - position[a, d]
            if len(box) > 0:
                delta -= box[d] * np.rint(delta / box[d])
            normal[d] = delta
            total += delta * delta
        dist = max(np.sqrt(total), floor)
        if not dist < distance:
            continue
        approach = 0.0
        for d in range(dim):
            normal[d] /= dist
            approach += (velocity[b, d] - velocity[a, d]) * normal[d]
        if not approach < 0.0:
            continue
        share = (0.5 if fluid[a] and fluid[b] else 1.0) * (1.0 + restitution) * approach
        for d in range(dim):
            if fluid[a]:
                du[a, d] += share * normal[d]
            if fluid[b]:
                du[b, d] -= share * normal[d]
        hits += 1
    return du, hits
