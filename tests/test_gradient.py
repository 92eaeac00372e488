"""Step V gradients: what each registered gradient reproduces, and the SPH form's
conservation and repulsion."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.errors import ConfigError
from lagbench.neighbors import find_neighbors
from lagbench.strategies.gradient import GRADIENTS

from .helpers import L0, RADIUS, interior_mask, jittered_lattice, step_context


@pytest.mark.parametrize("name", GRADIENTS.names())
def test_gradient_of_a_linear_field_on_a_lattice(name):
    """Interior of a perfect lattice: mls is exact, and so is the MPS gradient (calibrated
    by d / n0; its reference min p_j cancels on a symmetric cloud); the SPH form gives
    0.949 of the slope (the Wendland kernel sum at 2.1 l0; measured)."""
    points = jittered_lattice((14, 14), L0)
    pairs = find_neighbors(points, RADIUS * L0)
    slope = np.array([3.0, -2.0])
    p = 1000.0 + points @ slope / L0
    grad = GRADIENTS.resolve(name)(step_context(pairs), p) * L0
    inside = interior_mask(points, RADIUS * L0)
    factor, tolerance = {"sph": (0.949, 1e-3)}.get(name, (1.0, 1e-9))
    np.testing.assert_allclose(grad[inside], np.broadcast_to(factor * slope, grad[inside].shape),
                               rtol=tolerance, atol=tolerance)


def test_sph_gradient_conserves_momentum():
    points = jittered_lattice((10, 10), L0, 0.2, seed=4)
    pairs = find_neighbors(points, RADIUS * L0)
    p = np.random.default_rng(1).uniform(0.0, 5000.0, len(points))
    grad = GRADIENTS.resolve("sph")(step_context(pairs), p)
    total = grad.sum(axis=0)
    np.testing.assert_allclose(total, 0.0, atol=1e-10 * np.abs(grad).sum())


def test_sph_gradient_pushes_a_close_pair_apart():
    """Two particles at 0.3 l0 with the same positive pressure: -grad p points away."""
    points = np.array([[0.0, 0.0], [0.3 * L0, 0.0]])
    grad = GRADIENTS.resolve("sph")(
        step_context(find_neighbors(points, RADIUS * L0)), np.full(2, 100.0)
    )
    assert grad[0, 0] > 0 > grad[1, 0]  # u -= dt/rho grad p: particle 0 moves left


@pytest.mark.parametrize("name", GRADIENTS.names())
def test_weight_with_parameters_accepted_unknown_refused(name):
    assert GRADIENTS.resolve((name, {"weight": "gaussian:shape=0.3"})).weight
    with pytest.raises(ConfigError, match="unknown weight"):
        GRADIENTS.resolve((name, {"weight": "nope"}))


def test_sph_gradient_gives_the_flagged_rows_the_exact_least_squares_gradient():
    """``sph:surface=least_squares``: on a block whose top row is flagged, a linear field's
    gradient is exact on that one-sided row, where the symmetric form reads well below the
    slope; every other row keeps the symmetric form's value."""
    import dataclasses

    points = jittered_lattice((12, 12), L0, 0.1, seed=3)
    pairs = find_neighbors(points, 3.0 * L0)
    slope = np.array([1.5, -4.0])
    p = 2000.0 + points @ slope / L0
    top = np.rint(points[:, 1] / L0).astype(int) == 11
    context = dataclasses.replace(step_context(pairs), surface=top)
    symmetric = GRADIENTS.resolve("sph")(context, p) * L0
    corrected = GRADIENTS.resolve("sph:surface=least_squares")(context, p) * L0
    np.testing.assert_allclose(corrected[top], np.broadcast_to(slope, corrected[top].shape),
                               rtol=1e-9, atol=1e-9)
    assert np.abs(symmetric[top] - slope).max() > 1.0
    np.testing.assert_array_equal(corrected[~top], symmetric[~top])


def test_sph_gradient_refuses_an_unknown_surface_gradient():
    with pytest.raises(ConfigError, match="surface must be one of symmetric, least_squares"):
        GRADIENTS.resolve("sph:surface=kernel")
