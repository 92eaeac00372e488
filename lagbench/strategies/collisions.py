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

from ..compiled.collisions import collision_impulses
from ..neighbors import NeighborList, find_neighbors, periodic_lengths
from ..particles import FLUID, ParticleSet, rows_where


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
    walls_only: bool = False,
) -> int:
    """Apply collisions in place; return how many pairs collided. ``box``: periodic lengths
    (pairs across the box faces collide too, with the minimum-image normal).
    ``candidates``: pairs (i, j), i < j, known to hold every pair now closer than
    ``distance`` x l0 (the stepper's neighbour list, when no particle has moved far since
    it was built); without them a fresh search is made. ``walls_only``: only pairs of a
    fluid and a solid particle collide."""
    if distance <= 0:
        return 0
    if candidates is None:
        pairs = find_neighbors(ps.position, distance * l0, box)
        upper = pairs.i < pairs.j
        candidates = pairs.i[upper], pairs.j[upper]
    i, j = candidates
    fluid = ps.kind == FLUID
    if walls_only:
        mixed = fluid[i] != fluid[j]
        i, j = i[mixed], j[mixed]
    if len(i) == 0:
        return 0
    du, hits = collision_impulses(
        np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64), fluid, ps.position,
        ps.velocity, periodic_lengths(box),
        distance * l0, 1e-12 * l0, restitution,
    )
    if hits:
        rows = rows_where(fluid)
        ps.velocity[rows] += du[rows]
        ps.position[rows] += dt * du[rows]
    return hits


def reflect_at_faces(ps: ParticleSet, lower: np.ndarray, upper: np.ndarray,
                     below: float) -> int:
    """Mirror every fluid particle that has crossed a tank's bound back across it, with
    the normal part of its velocity reversed (an elastic bounce: the kinetic energy is
    kept); return how many were mirrored. ``lower`` / ``upper``: the bounds per axis (the
    centre lines of the walls' first particle layer; +-inf for none). A side wall bounds
    only the particles below ``below``, its top: a particle above it leaves the tank
    (Stepper.check). It guards the gaps between wall particles, which pair collisions
    from 0.5 l0 or less leave open (a particle crossing the line midway between two wall
    particles, l0 apart, is 0.5 l0 from each)."""
    fluid = ps.kind == FLUID
    x = ps.position[rows_where(fluid)]  # read only: the hits are written through ``index``
    index = np.flatnonzero(fluid)
    mirrored = np.zeros(len(index), dtype=bool)
    for axis in range(ps.dim):
        bounded = np.ones(len(index), dtype=bool) if axis == ps.dim - 1 else x[:, -1] < below
        for bound, outward in ((lower[axis], -1.0), (upper[axis], 1.0)):
            if not np.isfinite(bound):
                continue
            out = bounded & (outward * (x[:, axis] - bound) > 0)
            if not out.any():
                continue
            hit = index[out]
            ps.position[hit, axis] = 2 * bound - ps.position[hit, axis]
            u = ps.velocity[hit, axis]
            ps.velocity[hit, axis] = np.where(outward * u > 0, -u, u)
            mirrored |= out
    return int(np.count_nonzero(mirrored))
