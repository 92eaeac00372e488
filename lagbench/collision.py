"""Particle collisions: a guard against near-coincident particle pairs (Lee et al. 2011).

With the MPS weight a pair closer than a fraction of l0 inflates the number density of
both particles (w grows like 1/r) and sets off a pressure spike of ~1e5 Pa that shoots
them apart. After step VI, every pair closer than ``distance`` x l0 that is still
approaching has the normal part of its relative velocity reduced as in an inelastic
collision of equal masses with restitution ``restitution``; a solid partner is immovable.
The positions move by the velocity change times dt. ``distance = 0`` turns it off.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .neighbors import NeighborList, wrap
from .particles import FLUID, ParticleSet, rows_where


def collision_candidates(
    pairs: NeighborList, shift: float, distance: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The pairs (i, j), i < j, of a neighbour list that can now be closer than
    ``distance``, when no particle has moved more than ``shift`` since the list was built;
    None when the list cannot vouch for every such pair (distance + 2 shift reaches its
    radius), and ``collide`` must search afresh.

    A pair now closer than ``distance`` was closer than distance + 2 shift when the list
    was built, so only those need a look (about a third of the seed dam break's pairs);
    the margin covers the round-off of the distances.
    """
    reach = distance + 2 * shift
    if reach >= pairs.radius:
        return None
    near = (pairs.i < pairs.j) & (pairs.dist < reach + 1e-9 * pairs.radius)
    return pairs.i[near], pairs.j[near]


def collide(
    ps: ParticleSet, l0: float, dt: float, distance: float, restitution: float,
    box: np.ndarray | None = None, candidates: tuple[np.ndarray, np.ndarray] | None = None,
) -> int:
    """Apply collisions in place; return how many pairs collided. ``box``: periodic lengths
    (pairs across the box faces collide too, with the minimum-image normal).
    ``candidates``: pairs (i, j), i < j, known to hold every pair now closer than
    ``distance`` x l0 (the stepper's neighbour list, when no particle has moved far since
    it was built); without them a fresh search is made."""
    if distance <= 0:
        return 0
    if candidates is None:
        if box is not None:
            tree = cKDTree(wrap(ps.position, box), boxsize=box)
        else:
            tree = cKDTree(ps.position)
        pairs = tree.query_pairs(distance * l0, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
    else:
        i, j = candidates
    if len(i) == 0:
        return 0
    fluid_i, fluid_j = ps.kind[i] == FLUID, ps.kind[j] == FLUID
    keep = fluid_i | fluid_j
    i, j, fluid_i, fluid_j = i[keep], j[keep], fluid_i[keep], fluid_j[keep]
    rij = np.take(ps.position, j, axis=0) - np.take(ps.position, i, axis=0)  # see neighbors.py
    if box is not None:
        rij -= box * np.round(rij / box)
    dist = np.maximum(np.linalg.norm(rij, axis=1), 1e-12 * l0)
    if candidates is not None:
        close = dist < distance * l0
        i, j, fluid_i, fluid_j, rij, dist = (
            a[close] for a in (i, j, fluid_i, fluid_j, rij, dist)
        )
    normal = rij / dist[:, None]
    du_ij = np.take(ps.velocity, j, axis=0) - np.take(ps.velocity, i, axis=0)
    approach = np.einsum("kd,kd->k", du_ij, normal)
    hit = approach < 0
    if not hit.any():
        return 0
    i, j, normal, approach = i[hit], j[hit], normal[hit], approach[hit]
    fluid_i, fluid_j = fluid_i[hit], fluid_j[hit]
    # Equal masses share the impulse; against a wall the fluid particle takes all of it.
    share = np.where(fluid_i & fluid_j, 0.5, 1.0) * (1.0 + restitution) * approach
    impulse = share[:, None] * normal
    dim = ps.dim
    du = np.zeros_like(ps.velocity)
    for axis in range(dim):
        du[:, axis] += np.bincount(i[fluid_i], impulse[fluid_i, axis], minlength=ps.n)
        du[:, axis] -= np.bincount(j[fluid_j], impulse[fluid_j, axis], minlength=ps.n)
    fluid = rows_where(ps.kind == FLUID)
    ps.velocity[fluid] += du[fluid]
    ps.position[fluid] += dt * du[fluid]
    return int(hit.sum())
