"""Collisions: the candidate pairs taken from an earlier neighbour list change nothing."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.neighbors import find_neighbors
from lagbench.particles import FLUID, WALL, ParticleSet
from lagbench.simulation import simulate
from lagbench.strategies.collisions import collide, collision_candidates


def _particles(seed: int) -> ParticleSet:
    rng = np.random.default_rng(seed)
    n = 400
    position = rng.uniform(0.0, 1.0, size=(n, 2))
    kind = np.where(rng.uniform(size=n) < 0.8, FLUID, WALL)
    velocity = np.where(kind[:, None] == FLUID, rng.normal(0.0, 1.0, size=(n, 2)), 0.0)
    return ParticleSet(position, velocity, kind, np.where(kind == FLUID, -1, 0))


def _copy(ps: ParticleSet) -> ParticleSet:
    return ParticleSet(ps.position.copy(), ps.velocity.copy(), ps.kind, ps.layer)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_candidates_from_an_earlier_list_collide_as_a_fresh_search(seed):
    l0, radius, distance = 0.05, 0.105, 0.8
    before = _particles(seed)
    pairs = find_neighbors(before.position, radius)
    # Every particle moves a little after the list was built, as between r* and r^{n+1}.
    rng = np.random.default_rng(seed + 100)
    moved = _copy(before)
    fluid = moved.kind == FLUID
    moved.position[fluid] += rng.uniform(-0.1, 0.1, size=(np.count_nonzero(fluid), 2)) * l0
    shift = np.sqrt(((moved.position - before.position) ** 2).sum(axis=1)).max()
    candidates = collision_candidates(pairs, shift, distance * l0)
    assert candidates is not None and 0 < len(candidates[0]) < np.count_nonzero(pairs.i < pairs.j)

    upper = pairs.i < pairs.j
    every, near, fresh = _copy(moved), _copy(moved), _copy(moved)
    hits = collide(every, l0, 1e-3, distance, 0.2, candidates=(pairs.i[upper], pairs.j[upper]))
    assert hits > 0
    assert collide(near, l0, 1e-3, distance, 0.2, candidates=candidates) == hits
    assert collide(fresh, l0, 1e-3, distance, 0.2) == hits
    # The same pairs in the same order: the same bits.
    np.testing.assert_array_equal(near.velocity, every.velocity)
    np.testing.assert_array_equal(near.position, every.position)
    # A fresh search finds them in another order: the same up to the order of the sums.
    np.testing.assert_allclose(fresh.velocity, every.velocity, rtol=1e-12, atol=1e-15)


def test_no_candidates_when_the_particles_moved_too_far():
    pairs = find_neighbors(_particles(4).position, 0.105)
    assert collision_candidates(pairs, 0.04, 0.04) is None


def test_wall_only_collisions_leave_fluid_pairs_alone():
    l0 = 0.05
    # An approaching fluid pair and a fluid particle approaching a wall particle, each
    # 0.5 l0 apart, far from each other.
    position = np.array([[0.0, 0.0], [0.5 * l0, 0.0], [1.0, 0.0], [1.0 + 0.5 * l0, 0.0]])
    velocity = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    kind = np.array([FLUID, FLUID, FLUID, WALL])
    every = ParticleSet(position.copy(), velocity.copy(), kind, np.array([-1, -1, -1, 0]))
    walls = _copy(every)
    assert collide(every, l0, 1e-3, 0.8, 0.2) == 2
    assert collide(walls, l0, 1e-3, 0.8, 0.2, walls_only=True) == 1
    # The fluid pair keeps its velocities; the particle at the wall is stopped to 0.2 of
    # its approach speed, as in a collision of all pairs.
    np.testing.assert_array_equal(walls.velocity[:2], velocity[:2])
    np.testing.assert_allclose(walls.velocity[2], every.velocity[2], rtol=1e-15)
    assert every.velocity[0, 0] < 1.0


def test_an_elastic_collision_with_a_wall_reverses_the_normal_velocity_and_keeps_the_energy():
    l0 = 0.05
    # A fluid particle 0.4 l0 from a wall particle along (3, 4) / 5, approaching it.
    normal = np.array([0.6, 0.8])
    position = np.array([[0.0, 0.0], 0.4 * l0 * normal])
    velocity = np.array([[1.0, 0.5], [0.0, 0.0]])
    ps = ParticleSet(position.copy(), velocity.copy(), np.array([FLUID, WALL]), np.array([-1, 0]))
    assert collide(ps, l0, 1e-3, 0.5, 1.0, walls_only=True) == 1
    u, u0 = ps.velocity[0], velocity[0]
    np.testing.assert_allclose(u @ normal, -(u0 @ normal), rtol=1e-14)
    tangent = np.array([-0.8, 0.6])
    np.testing.assert_allclose(u @ tangent, u0 @ tangent, rtol=1e-14)
    np.testing.assert_allclose(u @ u, u0 @ u0, rtol=1e-14)
    np.testing.assert_array_equal(ps.velocity[1], 0.0)


def test_a_particle_past_the_wall_line_is_mirrored_back_elastically():
    """reflect_at_faces: past a side bound below the wall's top, or past the floor at any
    height, a fluid particle is mirrored across the bound with its normal velocity reversed
    (its speed kept); above a side wall's top it is left to leave; inside, untouched."""
    from lagbench.strategies.collisions import reflect_at_faces

    position = np.array([[-0.03, 0.10],   # past the left bound, below the top
                         [1.02, 0.20],    # past the right bound, below the top
                         [-0.05, 0.60],   # past the left bound, above the top: leaves
                         [0.40, -0.04],   # through the floor
                         [0.50, 0.30],    # inside
                         [-0.20, 0.10]])  # a wall particle
    velocity = np.array([[-1.0, 0.5], [2.0, -1.0], [-1.0, 1.0], [0.3, -2.0], [1.0, 1.0],
                         [0.0, 0.0]])
    kind = np.array([FLUID] * 5 + [WALL])
    ps = ParticleSet(position.copy(), velocity.copy(), kind, np.zeros(6, int), np.zeros(6),
                     np.arange(6))
    lower, upper = np.array([0.0, 0.0]), np.array([1.0, np.inf])
    assert reflect_at_faces(ps, lower, upper, below=0.5) == 3
    np.testing.assert_allclose(ps.position[:4], [[0.03, 0.10], [0.98, 0.20], [-0.05, 0.60],
                                                 [0.40, 0.04]], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(ps.velocity[:4], [[1.0, 0.5], [-2.0, -1.0], [-1.0, 1.0],
                                                    [0.3, 2.0]])
    np.testing.assert_array_equal(ps.position[4:], position[4:])
    np.testing.assert_array_equal(ps.velocity[4:], velocity[4:])


def test_wall_reflection_carries_a_run_that_would_leak_and_changes_no_other():
    """sph_surface_ls at Courant 0.5 and radius 2.1 l0: a particle passes between two wall
    particles at 0.394 s; mirrored back, the run reaches 0.4 s. At radius 3.0 l0 nothing
    crosses (to 0.1 s here), and the run is the same to the bit with the reflection or
    without."""
    def run(**extra):
        return simulate(build_config("dam_break", {
            "method": "sph_surface_ls", "courant": 0.5, "t_end": 0.4} | extra))

    assert run(radius=2.1, wall_reflection="false").reason == "particle_escaped"
    mirrored = run(radius=2.1)  # the preset mirrors
    assert mirrored.ok and mirrored.metrics["wall_reflections"] >= 1
    plain = run(radius=3.0, t_end=0.1, wall_reflection="false")
    guarded = run(radius=3.0, t_end=0.1)
    assert plain.ok and guarded.metrics["wall_reflections"] == 0
    np.testing.assert_array_equal(plain.particles.position, guarded.particles.position)
