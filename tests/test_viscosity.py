"""The viscous term (strategies/viscosity.py): the fields it reproduces exactly, what it
conserves and dissipates, its viscosity and its stable step, and a run with it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.neighbors import find_neighbors
from lagbench.simulation import simulate
from lagbench.strategies.viscosity import (
    VISCOSITY,
    Artificial,
    Laminar,
    kernel_normalisation,
    morris_laplacian,
)

from .helpers import interior_mask, jittered_lattice

L0 = 0.01
RADIUS = 3.0 * L0


def cloud(jitter=0.0, seed=0, counts=(24, 24)):
    points = jittered_lattice(counts, L0, jitter, seed)
    return points, find_neighbors(points, RADIUS)


def test_a_uniform_velocity_has_no_viscous_term_on_any_cloud():
    points, pairs = cloud(jitter=0.3, seed=1)
    fluid = np.ones(len(points), bool)
    velocity = np.tile([1.5, -0.7], (len(points), 1))
    assert np.abs(morris_laplacian(velocity, pairs, fluid, L0)).max() == 0.0


def test_a_linear_velocity_has_none_where_the_cloud_is_point_symmetric():
    points, pairs = cloud()
    fluid = np.ones(len(points), bool)
    velocity = points @ np.array([[0.3, -1.2], [2.0, 0.5]])
    lap = morris_laplacian(velocity, pairs, fluid, L0)
    inner = interior_mask(points, RADIUS)
    scale = np.abs(velocity).max() / L0**2
    assert np.abs(lap[inner]).max() < 1e-12 * scale


def test_a_quadratic_velocity_has_its_laplacian_in_a_lattice():
    # u = (x^2 + y^2, x y): lap u = (4, 0).
    points, pairs = cloud()
    fluid = np.ones(len(points), bool)
    x, y = points.T
    velocity = np.column_stack([x**2 + y**2, x * y])
    lap = morris_laplacian(velocity, pairs, fluid, L0)[interior_mask(points, RADIUS)]
    assert np.allclose(lap[:, 0], 4.0, rtol=0.02)
    assert np.abs(lap[:, 1]).max() < 1e-9


def test_the_pair_forces_keep_momentum_and_only_dissipate():
    rng = np.random.default_rng(7)
    points, pairs = cloud(jitter=0.4, seed=3)
    fluid = rng.random(len(points)) < 0.8  # solids among them: they take no part
    velocity = rng.normal(size=points.shape)
    lap = morris_laplacian(velocity, pairs, fluid, L0)
    assert np.abs(lap[~fluid]).max() == 0.0
    total = np.abs(lap[fluid]).sum()
    assert np.abs(lap[fluid].sum(axis=0)).max() < 1e-12 * total
    assert float((velocity[fluid] * lap[fluid]).sum()) < 0.0


def test_a_wall_particles_velocity_does_not_enter():
    points, pairs = cloud(jitter=0.2, seed=5)
    fluid = points[:, 1] > 4 * L0
    rng = np.random.default_rng(11)
    velocity = rng.normal(size=points.shape)
    moved = velocity.copy()
    moved[~fluid] += 10.0
    assert np.array_equal(morris_laplacian(velocity, pairs, fluid, L0),
                          morris_laplacian(moved, pairs, fluid, L0))


def test_the_kernel_is_normalised():
    r = np.linspace(0.0, RADIUS, 20001)
    from lagbench.strategies.weights import WendlandWeight

    w = WendlandWeight()(r, RADIUS) * kernel_normalisation(2, RADIUS)
    area = float(np.sum(0.5 * (w[1:] * r[1:] + w[:-1] * r[:-1]) * np.diff(r))) * 2 * math.pi
    assert area == pytest.approx(1.0, rel=1e-6)


def test_the_viscosities_and_their_stable_steps():
    artificial = Artificial(epsilon=0.1)
    assert artificial.kinematic_viscosity(RADIUS, 2.0) == pytest.approx(0.1 * RADIUS * 2.0)
    assert artificial.step_limit(RADIUS, 2.0) == pytest.approx(
        0.125 * (RADIUS / 2) ** 2 / (0.1 * RADIUS * 2.0))
    assert Laminar(nu=1e-6).step_limit(RADIUS, 2.0) == pytest.approx(
        0.125 * (RADIUS / 2) ** 2 / 1e-6)
    assert VISCOSITY.resolve("none").step_limit(RADIUS, 2.0) == math.inf
    assert VISCOSITY.resolve("none").acceleration(None, None, None, L0, 2.0) is None


@pytest.mark.parametrize("spec", ["artificial:epsilon=0", "artificial:epsilon=-1",
                                  "laminar:nu=0"])
def test_a_viscosity_that_is_not_positive_is_refused(spec):
    with pytest.raises(ConfigError, match="must be > 0"):
        build_config("hydrostatic", {"viscosity": spec})


def test_a_run_with_a_viscosity_books_what_it_dissipates():
    config = build_config("dam_break", {
        "method": "sph_viscous", "l0": 0.0146, "t_end": 0.05,
    })
    result = simulate(config)
    assert result.status == "ok"
    series = result.timeseries
    assert (series["energy_viscosity"] <= 0.0).all()
    assert series["energy_viscosity"].sum() < 0.0
    inviscid = simulate(build_config("dam_break", {
        "method": "sph_viscous", "l0": 0.0146, "t_end": 0.05, "viscosity": "none",
    }))
    assert (inviscid.timeseries["energy_viscosity"] == 0.0).all()
