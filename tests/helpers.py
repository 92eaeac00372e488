"""Shared test helpers: the seed paper's spacing and radius, lattices, interior particles."""

from __future__ import annotations

import numpy as np

from lagbench.particles import lattice

L0 = 0.0073
"""The seed paper's particle spacing (m)."""
RADIUS = 2.1
"""The seed paper's weighting radius, in l0."""


def jittered_lattice(counts, l0, jitter=0.0, seed=0):
    """A lattice of ``counts`` points of spacing ``l0`` at the origin, each point displaced
    uniformly by up to ``jitter`` l0 along every axis."""
    points = lattice(tuple(counts), l0, (0.0,) * len(counts))
    if jitter:
        rng = np.random.default_rng(seed)
        points += jitter * l0 * rng.uniform(-1.0, 1.0, size=points.shape)
    return points


def interior_mask(points, margin):
    """Particles at least ``margin`` inside the bounding box: their cloud is complete."""
    lower = points.min(axis=0) + margin
    upper = points.max(axis=0) - margin
    return np.all((points >= lower) & (points <= upper), axis=1)


def beta_surface(pairs, weight, beta=0.95, l0=L0, **params):
    """The ``beta`` free-surface detector on a neighbour list, n0 from the lattice calibration
    of ``weight``: the one place the tests call ``detect``."""
    from lagbench.strategies.approximation import Calibration
    from lagbench.strategies.density_weight import number_density
    from lagbench.strategies.free_surface import BetaNumberDensity

    calib = Calibration.of_lattice(pairs.rij.shape[1], l0, pairs.radius, weight)
    return BetaNumberDensity(beta=beta, **params).detect(
        number_density(pairs, weight), pairs, calib
    )


def step_context(pairs, l0=L0, dt=0.0, dt_max=0.0):
    """A StepContext on ``pairs`` (all rows used), its lattice count from the MPS weight."""
    from lagbench.context import StepContext
    from lagbench.strategies.approximation import Calibration
    from lagbench.strategies.weights import WEIGHTS

    calib = Calibration.of_lattice(pairs.rij.shape[1], l0, pairs.radius, WEIGHTS.resolve("mps"))
    return StepContext(pairs, l0, calib.neighbours, dt=dt, dt_max=dt_max)
